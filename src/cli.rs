//! The command line's task argument: a task or a Gymnasium id, with its help written once for
//! every subcommand (a typo gets clap's list of the tasks and the closest one). Algorithms and
//! physics backends need nothing here: their `clap::ValueEnum`s (`learn::algos::AlgoId`,
//! `sim::Physics`) list and check their names.

use clap::builder::{EnumValueParser, PossibleValue, TypedValueParser};
use clap::ValueEnum;
use sim::{GymVersion, TaskId, TaskSpec};

/// The help of every option that names a task (a literal, so that an option can add to it with
/// `concat!`); clap lists the tasks after it.
macro_rules! task_help {
    () => {
        "Task, or its Gymnasium id (`Hopper-v5`; a v4 id such as `Hopper-v4` gives v4's semantics)."
    };
}
pub(crate) use task_help;

/// Parses a task option: a task's name (v5) or a Gymnasium id, v5 or v4 ([`TaskSpec::parse`]).
/// Anything else gets clap's error for the tasks' names, which lists them and suggests the closest.
#[derive(Clone)]
pub struct TaskSpecParser;

impl TypedValueParser for TaskSpecParser {
    type Value = TaskSpec;

    fn parse_ref(&self, cmd: &clap::Command, arg: Option<&clap::Arg>, value: &std::ffi::OsStr) -> Result<TaskSpec, clap::Error> {
        if let Some(spec) = value.to_str().and_then(|v| TaskSpec::parse(v).ok()) {
            return Ok(spec);
        }
        EnumValueParser::<TaskId>::new().parse_ref(cmd, arg, value).map(|task| TaskSpec { task, version: GymVersion::V5 })
    }

    fn possible_values(&self) -> Option<Box<dyn Iterator<Item = PossibleValue> + '_>> {
        Some(Box::new(TaskId::value_variants().iter().filter_map(ValueEnum::to_possible_value)))
    }
}

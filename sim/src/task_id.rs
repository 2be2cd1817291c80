//! The registry of the six tasks: names, Gymnasium ids and space sizes (`docs/TASKS.md#summary`).

use crate::error::{Error, Result};

/// One of the six Gymnasium MuJoCo locomotion tasks.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum), value(rename_all = "snake_case"))]
pub enum TaskId {
    /// Hopper-v5.
    Hopper,
    /// Walker2d-v5.
    Walker2d,
    /// HalfCheetah-v5.
    HalfCheetah,
    /// Ant-v5.
    Ant,
    /// Humanoid-v5.
    Humanoid,
    /// InvertedDoublePendulum-v5.
    InvertedDoublePendulum,
}

impl TaskId {
    /// All six tasks.
    pub const ALL: [TaskId; 6] =
        [TaskId::Hopper, TaskId::Walker2d, TaskId::HalfCheetah, TaskId::Ant, TaskId::Humanoid, TaskId::InvertedDoublePendulum];

    /// The short name of the command line (`hopper`, `half_cheetah`, …).
    pub fn name(self) -> &'static str {
        match self {
            TaskId::Hopper => "hopper",
            TaskId::Walker2d => "walker2d",
            TaskId::HalfCheetah => "half_cheetah",
            TaskId::Ant => "ant",
            TaskId::Humanoid => "humanoid",
            TaskId::InvertedDoublePendulum => "inverted_double_pendulum",
        }
    }

    /// Gymnasium's id of the v5 task.
    pub fn gym_id(self) -> &'static str {
        match self {
            TaskId::Hopper => "Hopper-v5",
            TaskId::Walker2d => "Walker2d-v5",
            TaskId::HalfCheetah => "HalfCheetah-v5",
            TaskId::Ant => "Ant-v5",
            TaskId::Humanoid => "Humanoid-v5",
            TaskId::InvertedDoublePendulum => "InvertedDoublePendulum-v5",
        }
    }

    /// Observation size of the v5 task with default options.
    pub fn observation_dim(self) -> usize {
        match self {
            TaskId::Hopper => 11,
            TaskId::Walker2d | TaskId::HalfCheetah => 17,
            TaskId::Ant => 105,
            TaskId::Humanoid => 348,
            TaskId::InvertedDoublePendulum => 9,
        }
    }

    /// Action size (the number of actuators).
    pub fn action_dim(self) -> usize {
        match self {
            TaskId::Hopper => 3,
            TaskId::Walker2d | TaskId::HalfCheetah => 6,
            TaskId::Ant => 8,
            TaskId::Humanoid => 17,
            TaskId::InvertedDoublePendulum => 1,
        }
    }

    /// Parses a short name or a Gymnasium id (`hopper`, `Hopper-v5`); the error lists the valid names.
    pub fn parse(name: &str) -> Result<Self> {
        Self::ALL
            .into_iter()
            .find(|t| t.name() == name || t.gym_id() == name)
            .ok_or_else(|| Error::UnknownTask { name: name.to_string(), known: Self::ALL.map(TaskId::name).join(", ") })
    }
}

/// The version of Gymnasium's task semantics (`docs/TASKS.md#v4-and-v5`; v5 unless asked for).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum GymVersion {
    /// `…-v4`: the healthy bonus on every step, v4's observations and info keys.
    V4,
    /// `…-v5`, the default.
    #[default]
    V5,
}

/// A task and the version of its semantics: what `sim::make` builds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct TaskSpec {
    /// Which task.
    pub task: TaskId,
    /// Which version.
    pub version: GymVersion,
}

impl TaskSpec {
    /// Parses a short name (v5), a v5 id (`Hopper-v5`) or a v4 id (`Hopper-v4`); the error lists
    /// the valid names.
    pub fn parse(name: &str) -> Result<Self> {
        if let Some(v5) = name.strip_suffix("-v4").map(|base| format!("{base}-v5")) {
            if let Some(task) = TaskId::ALL.into_iter().find(|t| t.gym_id() == v5) {
                return Ok(Self { task, version: GymVersion::V4 });
            }
        }
        TaskId::parse(name).map(|task| Self { task, version: GymVersion::V5 }).map_err(|_| Error::UnknownTask {
            name: name.to_string(),
            known: format!(
                "{} (or a Gymnasium id, v5 or v4: {})",
                TaskId::ALL.map(TaskId::name).join(", "),
                TaskId::ALL.map(TaskId::gym_id).join(", ")
            ),
        })
    }

    /// The name that parses back to this spec: the short name for v5, the Gymnasium id for v4.
    pub fn name(self) -> String {
        match self.version {
            GymVersion::V5 => self.task.name().to_string(),
            GymVersion::V4 => self.gym_id(),
        }
    }

    /// Gymnasium's id (`Hopper-v4`, `Hopper-v5`).
    pub fn gym_id(self) -> String {
        let v5 = self.task.gym_id();
        match self.version {
            GymVersion::V5 => v5.to_string(),
            GymVersion::V4 => format!("{}-v4", v5.strip_suffix("-v5").expect("v5 ids end in -v5")),
        }
    }
}

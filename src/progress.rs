//! What a training run shows while it goes: the time left, estimated per phase (the warm-up's
//! random steps are much faster than the learning steps, and evaluations cost time of their own),
//! and rates and durations rounded for reading.

/// Seconds per step of one phase, measured.
#[derive(Clone, Copy, Default)]
struct Phase {
    steps: u64,
    secs: f64,
}

impl Phase {
    fn per_step(self) -> Option<f64> {
        (self.steps > 0).then(|| self.secs / self.steps as f64)
    }
}

/// Learning steps measured before the time left is estimated from them.
const MIN_MEASURED: u64 = 100;

/// Estimates the time a run has left from what its steps and evaluations took so far.
pub struct Eta {
    warmup: u64,
    total: u64,
    eval_every: u64,
    step: u64,
    clock: f64,
    warm: Phase,
    learn: Phase,
    evals: Phase,
}

impl Eta {
    /// A run of `total` steps, `warmup` of them random, evaluated every `eval_every`, at `step` at
    /// time `now` (seconds on any clock).
    pub fn new(warmup: u64, total: u64, eval_every: u64, step: u64, now: f64) -> Self {
        Self {
            warmup,
            total,
            eval_every: eval_every.max(1),
            step,
            clock: now,
            warm: Phase::default(),
            learn: Phase::default(),
            evals: Phase::default(),
        }
    }

    /// The run is at `step` at time `now`, `eval_secs` of the time since the last call spent
    /// evaluating.
    pub fn observe(&mut self, step: u64, now: f64, eval_secs: f64) {
        let steps = step.saturating_sub(self.step);
        let secs = (now - self.clock - eval_secs).max(0.0);
        if eval_secs > 0.0 {
            self.evals.steps += 1;
            self.evals.secs += eval_secs;
        }
        // Of an interval across the warm-up's end, the warm-up steps get the time they took
        // before (in proportion, when nothing is known yet); the learning steps the rest.
        let warm = self.warmup.saturating_sub(self.step).min(steps);
        if steps > 0 {
            let warm_secs = match self.warm.per_step() {
                Some(per_step) if warm < steps => (warm as f64 * per_step).min(secs),
                _ => secs * warm as f64 / steps as f64,
            };
            self.warm.steps += warm;
            self.warm.secs += warm_secs;
            self.learn.steps += steps - warm;
            self.learn.secs += secs - warm_secs;
        }
        self.step = step;
        self.clock = now;
    }

    /// Seconds left, once enough learning steps have been measured (during the warm-up they have
    /// not: the warm-up's speed says nothing about the learning's).
    pub fn remaining(&self) -> Option<f64> {
        let learn = if self.learn.steps >= MIN_MEASURED { self.learn.per_step()? } else { return None };
        let warm_left = self.warmup.saturating_sub(self.step);
        let learn_left = self.total.saturating_sub(self.step.max(self.warmup));
        let warm = if warm_left > 0 { self.warm.per_step().unwrap_or(learn) } else { 0.0 };
        let evals_left = self.total.div_ceil(self.eval_every).saturating_sub(self.step / self.eval_every);
        Some(warm_left as f64 * warm + learn_left as f64 * learn + evals_left as f64 * self.evals.per_step().unwrap_or(0.0))
    }

    /// Steps per second of the current phase (evaluations left out), once measured.
    pub fn rate(&self) -> Option<f64> {
        let phase = if self.step < self.warmup { self.warm } else { self.learn };
        phase.per_step().filter(|s| *s > 0.0).map(|s| 1.0 / s)
    }
}

/// A rate with three significant digits at most: `0.123`, `12.3`, `812`, `1.2k`, `15k`.
pub fn rate(x: f64) -> String {
    match x {
        x if !x.is_finite() => "–".to_string(),
        x if x >= 1e4 => format!("{:.0}k", x / 1e3),
        x if x >= 1e3 => format!("{:.1}k", x / 1e3),
        x if x >= 100.0 => format!("{x:.0}"),
        x if x >= 10.0 => format!("{x:.1}"),
        x => format!("{x:.2}"),
    }
}

/// A duration to the second below an hour, to the minute above: `45s`, `8m 31s`, `2h 05m`.
pub fn duration(secs: f64) -> String {
    let s = secs.max(0.0).round() as u64;
    match s {
        s if s < 60 => format!("{s}s"),
        s if s < 3600 => format!("{}m {:02}s", s / 60, s % 60),
        s => format!("{}h {:02}m", s / 3600, (s % 3600) / 60),
    }
}

/// A number for a progress line, `–` where there is none yet (NaN).
pub fn value(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.1}")
    } else {
        "–".to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Simulates a run: warm-up steps of `warm` s, learning steps of `learn` s, evaluations of
    /// `eval` s every `every` steps; the relative error of the estimate at every tenth of the run
    /// from the first on, and that of the overall average rate's estimate.
    fn estimate_errors(total: u64, warmup: u64, every: u64, warm: f64, learn: f64, eval: f64) -> (Vec<f64>, Vec<f64>) {
        let (mut now, mut eta) = (0.0, Eta::new(warmup, total, every, 0, 0.0));
        let (mut checks, mut naive) = (Vec::new(), Vec::new());
        let true_time = |from: u64| {
            (from..total).map(|s| if s < warmup { warm } else { learn }).sum::<f64>()
                + ((from / every + 1)..=total.div_ceil(every)).count() as f64 * eval
        };
        for step in 1..=total {
            now += if step <= warmup { warm } else { learn };
            let mut eval_secs = 0.0;
            if step % every == 0 {
                now += eval;
                eval_secs = eval;
            }
            if step % 100 == 0 || eval_secs > 0.0 {
                eta.observe(step, now, eval_secs);
            }
            if step % (total / 10) == 0 && step < total {
                let left = true_time(step);
                checks.push(eta.remaining().map_or(f64::INFINITY, |e| (e - left).abs() / left));
                naive.push((now / step as f64 * (total - step) as f64 - left).abs() / left);
            }
        }
        (checks, naive)
    }

    #[test]
    fn the_time_left_is_right_within_30_percent_from_a_tenth_of_the_run() {
        // The protocol's run: a 2.5% warm-up 100 times faster than learning, evaluations of 4 s.
        let (errors, _) = estimate_errors(1_000_000, 25_000, 5_000, 5e-5, 5e-3, 4.0);
        assert!(errors.iter().all(|e| *e < 0.3), "{errors:?}");
        // The README's short run: the warm-up is the whole first tenth; from 20% on it is known.
        // The overall average rate, blind to the phases, is off by more than 30% there.
        let (errors, naive) = estimate_errors(50_000, 5_000, 5_000, 5e-5, 5e-3, 4.0);
        assert!(errors[1..].iter().all(|e| *e < 0.3), "{errors:?}");
        assert!(naive[1] > 0.3, "{naive:?}");
    }

    #[test]
    fn during_the_warm_up_there_is_no_estimate_and_after_it_one_that_counts_the_learning() {
        let mut eta = Eta::new(1000, 10_000, 5000, 0, 0.0);
        eta.observe(500, 0.05, 0.0);
        assert_eq!(eta.remaining(), None, "the warm-up's rate says nothing about learning's");
        assert_eq!(rate(eta.rate().unwrap()), "10k");
        eta.observe(1100, 0.1 + 100.0 * 0.01, 0.0);
        let left = eta.remaining().unwrap();
        assert!((left - 8900.0 * 0.01).abs() < 1.0, "{left}");
    }

    #[test]
    fn rates_and_durations_are_rounded_for_reading() {
        assert_eq!([rate(1234.5678), rate(812.34), rate(12.345), rate(0.1234), rate(f64::NAN)], ["1.2k", "812", "12.3", "0.12", "–"]);
        assert_eq!([duration(3.4), duration(511.0), duration(7500.0)], ["3s", "8m 31s", "2h 05m"]);
        assert_eq!([value(f64::NAN), value(12.34)], ["–", "12.3"]);
    }
}

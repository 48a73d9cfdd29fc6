//! When a function object runs and writes: v1912's `timeControl` (`executeControl`/`executeInterval`,
//! `writeControl`/`writeInterval`, the deprecated `outputControl`/`outputInterval`, `timeStart`,
//! `timeEnd`).
//!
//! | keyword | default | accepted |
//! |---|---|---|
//! | `executeControl`, `writeControl` | `timeStep` | `none always timeStep writeTime outputTime runTime adjustable adjustableRunTime onEnd` |
//! | `executeInterval`, `writeInterval` | 0 (every step / write) | steps for `timeStep`/`writeTime`, seconds for `runTime` |
//! | `timeStart`, `timeEnd` | unbounded | s |
//!
//! `clockTime` and `cpuTime` are refused: what they write would depend on the machine's speed,
//! and coarsefoam's output does not. `adjustableRunTime` is `runTime` when the time step is
//! fixed; with `adjustTimeStep yes` v1912 also shortens the step to hit its times, which coarsefoam
//! does not do, so it is refused there.

use crate::foam::{Dict, FoamError, FoamResult};

/// One of v1912's time controls with its interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Control {
    /// Never.
    None,
    /// Every call.
    Always,
    /// Every `n`-th time index (every step for n <= 1).
    TimeStep(i64),
    /// Every `n`-th write time (every write time for n <= 1).
    WriteTime(i64),
    /// Each time `(t - start + dt/2) / interval` passes a whole number.
    RunTime(f64),
    /// The last step.
    OnEnd,
}

/// The run's time as a control sees it.
#[derive(Clone, Copy, Debug)]
pub struct Now {
    /// The time (s) after the step.
    pub t: f64,
    /// The step (s).
    pub dt: f64,
    /// The time index after the step.
    pub index: u64,
    /// The run's start time (s).
    pub start: f64,
    /// controlDict's endTime (s).
    pub end: f64,
    /// True if the step is a write time of the run.
    pub write_time: bool,
}

/// A control and its counter of executions (`writeTime`, `runTime`).
#[derive(Clone, Debug)]
pub struct TimeControl {
    /// The control.
    pub control: Control,
    executions: i64,
}

const NAMES: &str =
    "none always timeStep writeTime outputTime runTime adjustable adjustableRunTime onEnd";

impl TimeControl {
    /// Reads `<prefix>Control` and `<prefix>Interval` (`prefix` `execute` or `write`; `write` also
    /// accepts the deprecated `outputControl`/`outputInterval`). `adjustable` is controlDict's
    /// `adjustTimeStep`.
    pub fn read(dict: &Dict, prefix: &str, adjustable: bool) -> FoamResult<TimeControl> {
        let (mut key, mut interval_key) = (format!("{prefix}Control"), format!("{prefix}Interval"));
        if prefix == "write" && dict.contains("outputControl") {
            key = "outputControl".into();
            interval_key = "outputInterval".into();
        }
        let word = dict.word_or(&key, "timeStep")?;
        let pos = || dict.get(&key).map(|e| e.pos.clone()).unwrap_or_default();
        let steps = || dict.label_or(&interval_key, 0);
        let control = match word {
            "none" => Control::None,
            "always" => Control::Always,
            "timeStep" => Control::TimeStep(steps()?),
            "writeTime" | "outputTime" => Control::WriteTime(steps()?),
            "runTime" | "adjustable" | "adjustableRunTime" => {
                if adjustable && word != "runTime" {
                    return Err(FoamError::at(
                        &pos(),
                        format!(
                            "{key} {word}: with adjustTimeStep yes v1912 shortens the time step to \
                             reach the function object's times, which coarsefoam does not do; use \
                             runTime or writeTime"
                        ),
                    ));
                }
                let interval = dict.scalar(&interval_key)?;
                if !(interval > 0.0) {
                    let p = dict.get(&interval_key).map(|e| e.pos.clone());
                    return Err(FoamError::at(
                        &p.unwrap_or_else(pos),
                        format!("{interval_key} {interval}: must be positive for {key} {word}"),
                    ));
                }
                Control::RunTime(interval)
            }
            "onEnd" => Control::OnEnd,
            "clockTime" | "cpuTime" => {
                return Err(FoamError::at(
                    &pos(),
                    format!(
                        "{key} {word}: not supported (its output would depend on the machine's \
                         speed); accepted: {NAMES}"
                    ),
                ));
            }
            other => {
                return Err(FoamError::at(
                    &pos(),
                    format!("{key} '{other}': unknown time control; accepted: {NAMES}"),
                ));
            }
        };
        Ok(TimeControl {
            control,
            executions: 0,
        })
    }

    /// v1912's `timeControl::execute()`: whether the control fires now (it counts write times
    /// and run-time intervals, so it is asked once per step).
    pub fn fires(&mut self, now: &Now) -> bool {
        match self.control {
            Control::None => false,
            Control::Always => true,
            Control::TimeStep(n) => n <= 1 || now.index as i64 % n == 0,
            Control::WriteTime(n) => {
                if !now.write_time {
                    return false;
                }
                self.executions += 1;
                n <= 1 || self.executions % n == 0
            }
            Control::RunTime(interval) => {
                let k = ((now.t - now.start + 0.5 * now.dt) / interval) as i64;
                if k > self.executions {
                    self.executions = k;
                    return true;
                }
                false
            }
            Control::OnEnd => now.t > now.end - 0.5 * now.dt,
        }
    }
}

/// A function object's time window and its two controls.
#[derive(Clone, Debug)]
pub struct Controls {
    /// `timeStart` (s).
    pub start: f64,
    /// `timeEnd` (s).
    pub end: f64,
    /// `executeControl`.
    pub execute: TimeControl,
    /// `writeControl`.
    pub write: TimeControl,
}

impl Controls {
    /// Reads the controls of function object `dict`.
    pub fn read(dict: &Dict, adjustable: bool) -> FoamResult<Controls> {
        Ok(Controls {
            start: dict.scalar_or("timeStart", -crate::constants::VGREAT)?,
            end: dict.scalar_or("timeEnd", crate::constants::VGREAT)?,
            execute: TimeControl::read(dict, "execute", adjustable)?,
            write: TimeControl::read(dict, "write", adjustable)?,
        })
    }

    /// v1912's `timeControl::active()`: inside [timeStart, timeEnd] to half a step.
    pub fn active(&self, now: &Now) -> bool {
        now.t >= self.start - 0.5 * now.dt && now.t <= self.end + 0.5 * now.dt
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dict(s: &str) -> Dict {
        crate::foam::parse_str(s, None).expect("parse").body
    }

    fn now(index: u64, t: f64, write_time: bool) -> Now {
        Now {
            t,
            dt: 0.1,
            index,
            start: 0.0,
            end: 1.0,
            write_time,
        }
    }

    #[test]
    fn time_step_write_time_and_run_time_fire_as_v1912() {
        let mut c = TimeControl::read(
            &dict("executeControl timeStep; executeInterval 3;"),
            "execute",
            false,
        )
        .expect("read");
        let fired: Vec<u64> = (1..=9)
            .filter(|&i| c.fires(&now(i, i as f64 * 0.1, false)))
            .collect();
        assert_eq!(fired, vec![3, 6, 9]);
        // Every second write time.
        let mut c = TimeControl::read(
            &dict("writeControl writeTime; writeInterval 2;"),
            "write",
            false,
        )
        .expect("read");
        let fired: Vec<u64> = (1..=8)
            .filter(|&i| c.fires(&now(i, i as f64 * 0.1, i % 2 == 0)))
            .collect();
        assert_eq!(fired, vec![4, 8]);
        let mut c = TimeControl::read(
            &dict("writeControl runTime; writeInterval 0.25;"),
            "write",
            false,
        )
        .expect("read");
        let fired: Vec<u64> = (1..=10)
            .filter(|&i| c.fires(&now(i, i as f64 * 0.1, false)))
            .collect();
        // (t + 0.05) / 0.25 passes 1, 2, 3, 4 at t = 0.2, 0.5, 0.7, 1.0.
        assert_eq!(fired, vec![2, 5, 7, 10]);
        // The default: every step.
        let mut c = TimeControl::read(&dict(""), "write", false).expect("read");
        assert!((1..=3).all(|i| c.fires(&now(i, 0.1, false))));
    }

    #[test]
    fn machine_dependent_and_unknown_controls_are_refused() {
        let e = TimeControl::read(
            &dict("writeControl clockTime; writeInterval 1;"),
            "write",
            false,
        )
        .expect_err("clockTime");
        assert!(e.to_string().contains("machine's speed"), "{e}");
        let e = TimeControl::read(&dict("executeControl sometimes;"), "execute", false)
            .expect_err("unknown");
        assert!(
            e.to_string().contains("accepted: none always timeStep"),
            "{e}"
        );
        let e = TimeControl::read(
            &dict("writeControl adjustableRunTime; writeInterval 0.1;"),
            "write",
            true,
        )
        .expect_err("adjustable");
        assert!(e.to_string().contains("adjustTimeStep yes"), "{e}");
        // Deprecated names still read.
        let c =
            TimeControl::read(&dict("outputControl outputTime;"), "write", false).expect("read");
        assert_eq!(c.control, Control::WriteTime(0));
    }
}

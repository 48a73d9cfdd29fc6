//! The run's time step: controlDict's fixed `deltaT`, or pimpleFoam's adjustTimeStep (v1912's
//! `setInitialDeltaT` before the loop and `setDeltaT` before each step, both fitted to the next
//! write time by `Time::adjustDeltaT`).

use crate::case::{Case, Control, WriteControl};
use crate::constants::SMALL;
use crate::flow::{Flow, Form};
use crate::foam::{FoamError, FoamResult};

/// The step length of the coming steps.
pub(super) struct TimeStep {
    /// The current step (s).
    pub dt: f64,
    /// adjustTimeStep: the step follows maxCo (pimpleFoam form only).
    adjust: bool,
}

impl TimeStep {
    /// controlDict's step; with adjustTimeStep and a pimpleFoam flow, v1912's initial step from
    /// the start flux's Courant number. adjustTimeStep with a DPMFoam/MPPICFoam carrier is
    /// refused (not checked against OpenFOAM yet); icoFoam and a frozen carrier keep `deltaT`.
    pub fn new(
        case: &Case,
        flow: Option<&Flow>,
        fv: &crate::field::FvMesh,
    ) -> FoamResult<TimeStep> {
        let control = &case.control;
        let mut ts = TimeStep {
            dt: control.delta_t,
            adjust: false,
        };
        let Some(flow) = flow.filter(|_| control.adjust_time_step) else {
            return Ok(ts);
        };
        match flow.form {
            Form::Dpm => {
                return Err(FoamError::file(
                    &case.root.join("system").join("controlDict"),
                    "adjustTimeStep yes: coarsefoam adjusts the time step for pimpleFoam cases \
                     only so far; set adjustTimeStep no (fixed deltaT) for a DPMFoam/MPPICFoam \
                     case",
                ));
            }
            Form::Ico => return Ok(ts),
            Form::Pimple => ts.adjust = true,
        }
        let (_, co) = flow.courant(fv, ts.dt);
        if co > SMALL {
            let new = (control.max_co * ts.dt / co).min(ts.dt.min(control.max_delta_t));
            ts.dt = fit_to_write(control, new, 0.0, 0);
        }
        Ok(ts)
    }

    /// The next step (s) before time `elapsed` (s since the start) is advanced, `write_index` the
    /// last write interval passed: adjustTimeStep's change from the current flux's Courant number
    /// (logged as `deltaT = `), else the same step.
    pub fn next(
        &mut self,
        control: &Control,
        flow: Option<&Flow>,
        fv: &crate::field::FvMesh,
        elapsed: f64,
        write_index: i64,
        say: &dyn Fn(&str),
    ) -> f64 {
        if let (true, Some(flow)) = (self.adjust, flow) {
            let (_, co) = flow.courant(fv, self.dt);
            let max_fact = control.max_co / (co + SMALL);
            let fact = max_fact.min(1.0 + 0.1 * max_fact).min(1.2);
            self.dt = fit_to_write(
                control,
                (fact * self.dt).min(control.max_delta_t),
                elapsed,
                write_index,
            );
            say(&format!("deltaT = {}", crate::flow::g6(self.dt)));
        }
        self.dt
    }
}

/// v1912's `Time::adjustDeltaT` after `setDeltaT(dt)`: with `writeControl adjustableRunTime`,
/// the step is made a whole fraction (rounded, at least 1) of the time to the next write, within
/// a factor 2 up and 5 down of `dt`; other write controls keep `dt` (s). `elapsed` is the time since
/// the start (s), `write_index` the index of the last write interval passed.
fn fit_to_write(control: &Control, dt: f64, elapsed: f64, write_index: i64) -> f64 {
    let WriteControl::AdjustableRunTime(w) = control.write_control else {
        return dt;
    };
    let to_next = ((write_index + 1) as f64 * w - elapsed).max(0.0);
    let n_steps = to_next / dt;
    if n_steps >= i32::MAX as f64 {
        return dt;
    }
    let n = n_steps.round().max(1.0);
    let new = to_next / n;
    if new >= dt {
        new.min(2.0 * dt)
    } else {
        new.max(0.2 * dt)
    }
}

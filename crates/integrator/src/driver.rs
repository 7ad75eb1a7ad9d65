//! The one time loop: steps, checks, records, stops. Steppers stay short and interchangeable
//! because everything around the step lives here.

use std::sync::atomic::{AtomicBool, Ordering};

use crate::error::StepError;
use crate::recorder::Recorder;
use crate::state::State;
use crate::stepper::Stepper;
use crate::system::System;

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StopReason {
    /// All requested steps were taken.
    Completed,
    /// The state held a non-finite value at time `t`, first at DOF `dof` (the state is left with
    /// the non-finite values, for inspection).
    NonFinite { t: f64, dof: usize },
    /// A step was refused because Newton on the coupling forces did not converge (the state is
    /// left at the last accepted step, time `t − dt`).
    CouplingNotConverged {
        t: f64,
        coupling: usize,
        residual: f64,
        iterations: usize,
    },
    /// The cancel flag was raised; the state is at the last completed step.
    Cancelled,
}

/// The outcome of [`run`]: why it stopped and how many steps were completed and recorded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunReport {
    pub stop: StopReason,
    pub steps: usize,
}

impl From<StepError> for StopReason {
    fn from(e: StepError) -> Self {
        match e {
            StepError::CouplingNotConverged {
                t,
                coupling,
                residual,
                iterations,
            } => StopReason::CouplingNotConverged {
                t,
                coupling,
                residual,
                iterations,
            },
        }
    }
}

/// Runs `n_steps` steps of `stepper` from `state`, which must already be initialised
/// ([`Stepper::initialise`]).
///
/// Each recorder sees the initial state as step 0, then the state after every completed step
/// k = 1 ..= n_steps. After every step the state is checked for non-finite values; `cancel` is
/// polled before every step. Before a step, a [`System::dof_shift`] is applied to the state and
/// the stepper. Allocates nothing itself (the recorders and steppers of this crate
/// do not either).
pub fn run<S, T>(
    sys: &S,
    stepper: &mut T,
    state: &mut State,
    n_steps: usize,
    recorders: &mut [&mut dyn Recorder],
    cancel: Option<&AtomicBool>,
) -> RunReport
where
    S: System + ?Sized,
    T: Stepper<S> + ?Sized,
{
    let report = |stop, steps| RunReport { stop, steps };
    if let Some(dof) = state.first_non_finite() {
        return report(StopReason::NonFinite { t: state.t, dof }, 0);
    }
    for r in recorders.iter_mut() {
        r.record(0, &state.view());
    }
    for k in 1..=n_steps {
        if cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
            return report(StopReason::Cancelled, k - 1);
        }
        // A moving mesh re-anchors its DOFs between steps (System::dof_shift); `state.t + dt`
        // is the steppers' own expression for the next time.
        if let Some(shift) = sys.dof_shift(state.t, state.t + stepper.dt()) {
            state.shift(&shift);
            stepper.shift(&shift);
        }
        if let Err(e) = stepper.step(sys, state) {
            return report(e.into(), k - 1);
        }
        if let Some(dof) = state.first_non_finite() {
            return report(StopReason::NonFinite { t: state.t, dof }, k - 1);
        }
        for r in recorders.iter_mut() {
            r.record(k, &state.view());
        }
    }
    report(StopReason::Completed, n_steps)
}

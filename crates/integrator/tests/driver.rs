//! The driver: what recorders see, cancellation, non-finite states, and the stop reasons.
use crate::common;

use std::sync::atomic::{AtomicBool, Ordering};

use common::{band, chain, linear};
use railsweep_integrator::{
    run, Newmark, NewtonOptions, Recorder, State, StateView, Stepper, StopReason, Zhai, ZhaiOptions,
};

/// Remembers `(step, t)` of every call and raises `cancel` after step `cancel_after`.
struct Log<'a> {
    seen: Vec<(usize, f64)>,
    cancel: &'a AtomicBool,
    cancel_after: usize,
}

impl Recorder for Log<'_> {
    fn record(&mut self, step: usize, state: &StateView<'_>) {
        self.seen.push((step, state.t));
        if step == self.cancel_after {
            self.cancel.store(true, Ordering::Relaxed);
        }
    }
}

#[test]
fn recorders_see_step_zero_then_every_step() {
    let sys = chain(5, 1.0, 100.0, true);
    let dt = 1e-2;
    let mut nm = Newmark::new(&sys, dt, NewtonOptions::with_force_scale(1.0)).unwrap();
    let mut state = State::for_system(&sys);
    state.x[2] = 0.1;
    nm.initialise(&sys, &mut state);
    let flag = AtomicBool::new(false);
    let mut log = Log {
        seen: Vec::new(),
        cancel: &flag,
        cancel_after: usize::MAX,
    };
    let report = run(&sys, &mut nm, &mut state, 7, &mut [&mut log], Some(&flag));
    assert_eq!(report.stop, StopReason::Completed);
    assert_eq!(report.steps, 7);
    let steps: Vec<usize> = log.seen.iter().map(|s| s.0).collect();
    assert_eq!(steps, (0..=7).collect::<Vec<_>>());
    for &(k, t) in &log.seen {
        // t accumulates dt once per step: k roundings of a sum of at most 7 dt.
        assert!(
            (t - k as f64 * dt).abs() <= 8.0 * f64::EPSILON * 7.0 * dt,
            "step {k}: t = {t}"
        );
    }
}

#[test]
fn cancellation_stops_before_the_next_step() {
    let sys = chain(5, 1.0, 100.0, false);
    let dt = 1e-2;
    let mut state = State::for_system(&sys);
    state.v[0] = 1.0;
    let mut zhai = Zhai::new(&sys, dt, &state, ZhaiOptions::default()).unwrap();
    zhai.initialise(&sys, &mut state);
    let flag = AtomicBool::new(false);
    let mut log = Log {
        seen: Vec::new(),
        cancel: &flag,
        cancel_after: 5,
    };
    let report = run(&sys, &mut zhai, &mut state, 100, &mut [&mut log], Some(&flag));
    assert_eq!(report.stop, StopReason::Cancelled);
    assert_eq!(report.steps, 5);
    assert_eq!(log.seen.len(), 6);
    assert!((state.t - 5.0 * dt).abs() <= 1e-15);
}

#[test]
fn non_finite_state_is_reported_with_time_and_dof() {
    // Three uncoupled oscillators (diagonal matrices), a NaN force on DOF 1 from t = 0.05: the
    // NaN stays in DOF 1, so that is the DOF reported, at the first step with t ≥ 0.05.
    let diag = |v: f64| band(3, 0, &[(0, 0, v), (1, 1, v), (2, 2, v)]);
    let mut sys = linear(diag(1.0), diag(0.1), diag(50.0));
    sys.nan_after = Some((0.05 - 1e-12, 1));
    let dt = 0.01;
    for stepper in ["Newmark", "Zhai"] {
        let mut state = State::for_system(&sys);
        state.x = vec![0.1, 0.2, 0.3];
        let report = if stepper == "Newmark" {
            let mut s = Newmark::new(&sys, dt, NewtonOptions::with_force_scale(1.0)).unwrap();
            s.initialise(&sys, &mut state);
            run(&sys, &mut s, &mut state, 100, &mut [], None)
        } else {
            let mut s = Zhai::new(&sys, dt, &state, ZhaiOptions::default()).unwrap();
            s.initialise(&sys, &mut state);
            run(&sys, &mut s, &mut state, 100, &mut [], None)
        };
        match report.stop {
            StopReason::NonFinite { t, dof } => {
                assert_eq!(dof, 1, "{stepper}");
                assert!((t - 0.05).abs() < 1e-12, "{stepper}: t = {t}");
                assert_eq!(report.steps, 4, "{stepper}");
            }
            other => panic!("{stepper}: expected NonFinite, got {other:?}"),
        }
    }
}

#[test]
fn non_finite_initial_state_is_refused_before_any_step() {
    let sys = chain(3, 1.0, 1.0, false);
    let mut nm = Newmark::new(&sys, 0.1, NewtonOptions::with_force_scale(1.0)).unwrap();
    let mut state = State::for_system(&sys);
    state.v[2] = f64::INFINITY;
    let flag = AtomicBool::new(false);
    let mut log = Log {
        seen: Vec::new(),
        cancel: &flag,
        cancel_after: usize::MAX,
    };
    let report = run(&sys, &mut nm, &mut state, 10, &mut [&mut log], None);
    assert_eq!(report.stop, StopReason::NonFinite { t: 0.0, dof: 2 });
    assert_eq!(report.steps, 0);
    assert!(log.seen.is_empty());
}

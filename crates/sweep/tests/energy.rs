//! docs/model.md §9.4: on an undamped coupled job the energy balance must include the work of the
//! moving contacts. With the total energy `E = ½vᵀMv + ½xᵀKx + Σ_j U(δ_j) − f·x` (U the Hertz
//! potential, `U′ = P`, f gravity), the only power entering the system is that of the contacts'
//! explicit time dependence: `dE/dt = Σ_j P_j ∂δ_j/∂t = −Σ_j P_j V (w_r′(x_j) + η′(x_j))`.
//! Newmark integrates the balance to second order: the residual `E(t) − E(0) − W(t)` must be
//! small against the energy exchanged and fall ≈ 4× when dt is halved.

use crate::support;

use railsweep_integrator::{run, Newmark, NewtonOptions, Recorder, State, StateView, Stepper, System};
use railsweep_model::coupled::CoupledSystem;
use railsweep_model::vehicle::N_VEHICLE_DOF;
use railsweep_sweep::job::prepare::prepare;
use serde_json::{json, Value};

/// Integrates the contact power by the trapezoidal rule and tracks the balance residual.
struct Balance<'a> {
    sys: &'a CoupledSystem,
    dt: f64,
    e0: f64,
    work: f64,
    last_power: f64,
    worst_residual: f64,
    max_abs_work: f64,
}

fn energy(sys: &CoupledSystem, s: &State) -> f64 {
    let n = s.x.len();
    let mut mv = vec![0.0; n];
    sys.mass().mul_vec_add(1.0, &s.v, &mut mv);
    let mut kx = vec![0.0; n];
    sys.stiffness().mul_vec_add(1.0, &s.x, &mut kx);
    let mut f = vec![0.0; n];
    sys.add_external_force(s.t, &mut f);
    let g = sys.contact().g();
    let mut e = 0.0;
    for i in 0..n {
        e += 0.5 * s.v[i] * mv[i] + 0.5 * s.x[i] * kx[i] - f[i] * s.x[i];
    }
    for j in 0..sys.n_couplings() {
        let d = sys.gap(j, s.t).eval(&s.x);
        if d > 0.0 {
            // U(δ) = ∫ (δ/G)^{3/2} dδ = (2/5) G^{-3/2} δ^{5/2}.
            e += 0.4 * d.powf(2.5) / g.powf(1.5);
        }
    }
    e
}

fn power(sys: &CoupledSystem, s: &State) -> f64 {
    let v = sys.speed_m_per_s();
    let mut p = 0.0;
    for j in 0..sys.n_couplings() {
        let xj = sys.wheel_x(j, s.t);
        let rp = sys.track().rail_point(xj).unwrap();
        let slope_rail: f64 = (0..4)
            .map(|i| rp.dn_dx[i] * s.x[N_VEHICLE_DOF + rp.dofs[i]])
            .sum();
        let slope_eta = sys.profile_at(xj).1;
        p -= s.coupling_force[j] * v * (slope_rail + slope_eta);
    }
    p
}

impl Recorder for Balance<'_> {
    fn record(&mut self, step: usize, s: &StateView<'_>) {
        let s = &s.to_state();
        let p = power(self.sys, s);
        if step == 0 {
            self.e0 = energy(self.sys, s);
        } else {
            self.work += 0.5 * self.dt * (self.last_power + p);
            let r = energy(self.sys, s) - self.e0 - self.work;
            self.worst_residual = self.worst_residual.max(r.abs());
            self.max_abs_work = self.max_abs_work.max(self.work.abs());
        }
        self.last_power = p;
    }
}

/// Runs the undamped job at `dt` and returns (worst residual, largest |W|) in J.
fn balance(dt: f64) -> (f64, f64) {
    // A 1.5 m, 0.5 mm dip under crh380a at 300 km/h on crts2, every damper removed.
    let raw = json!({
        "vehicle": "crh380a", "track": "crts2", "speed_kmh": 300, "dt_s": dt,
        "irregularity": {"dip": {"start_m": 75.0, "length_m": 1.5, "depth_m": 0.5e-3}},
        "layout": {"track_length_m": 130.0}
    });
    let zero: Vec<(&str, Value)> = [
        "vehicle.primary_damping_ns_per_m",
        "vehicle.secondary_damping_ns_per_m",
        "track.rail_pad.damping_ns_per_m",
        "track.ca_mortar.damping_ns_per_m2",
        "track.subgrade.damping_ns_per_m2",
    ]
    .iter()
    .map(|p| (*p, json!(0.0)))
    .collect();
    let spec = support::typed_job_with(&raw, &zero);
    let mut prepared = prepare(&spec).unwrap();
    let sys = &prepared.system;
    let mut newmark = Newmark::new(sys, dt, NewtonOptions::with_force_scale(sys.p0_n())).unwrap();
    newmark.initialise(sys, &mut prepared.initial);
    let mut rec = Balance {
        sys,
        dt,
        e0: 0.0,
        work: 0.0,
        last_power: 0.0,
        worst_residual: 0.0,
        max_abs_work: 0.0,
    };
    let report = run(
        sys,
        &mut newmark,
        &mut prepared.initial,
        prepared.n_steps,
        &mut [&mut rec],
        None,
    );
    assert_eq!(report.steps, prepared.n_steps);
    (rec.worst_residual, rec.max_abs_work)
}

#[test]
fn the_energy_balance_includes_the_work_of_the_moving_contacts() {
    // dt 1e-4 is not yet in the asymptotic range of the balance error (measured ratio 2.65 from
    // 1e-4 to 5e-5, 4.21 from 5e-5 to 2.5e-5), so the order is measured on the finer pair.
    let (r1, w1) = balance(5e-5);
    let (r2, w2) = balance(2.5e-5);
    eprintln!(
        "energy balance: dt 5e-5 residual {r1:.3e} J of |W| {w1:.3e} J; dt 2.5e-5 residual {r2:.3e} J of {w2:.3e} J; ratio {:.2}",
        r1 / r2
    );
    // The contacts exchange real energy with the system (the dip and the fastener-rate
    // stiffness variation), so the balance is not a trivial 0 = 0.
    assert!(w1 > 1.0, "the moving contacts did almost no work: {w1} J");
    // Second order: halving dt divides the residual by ≈ 4 (3 leaves room for the next-order
    // terms).
    assert!(r1 / r2 > 3.0, "residual {r1} → {r2}: not second order");
    // Without the contacts' work the balance would be off by |W| itself; with it, it closes to
    // well under 0.1 % of the energy exchanged (measured 3.6e-5).
    assert!(r2 < 1e-3 * w2, "residual {r2} J against |W| {w2} J");
}

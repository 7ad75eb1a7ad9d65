//! The energy balance of an undamped coupled job (docs/model.md §9.4), shared by the energy and
//! wheel tests. With the total energy `E = ½vᵀMv + ½xᵀKx + Σ_j U(δ_j) − f·x` (U the Hertz
//! potential, `U′ = P`, f gravity), the only power entering the system is that of the contacts'
//! explicit time dependence: `dE/dt = Σ_j P_j ∂δ_j/∂t = −Σ_j P_j V (w_r′(x_j) + η′(x_j) +
//! r_j′(V t))` (`r_j` the wheel's radial deviation, 0 on a round wheel). The recorder integrates
//! that power by the trapezoidal rule and tracks the residual `E(t) − E(0) − W(t)`.

use railsweep_integrator::{run, Newmark, NewtonOptions, Recorder, State, StateView, Stepper, System};
use railsweep_model::coupled::CoupledSystem;
use railsweep_model::vehicle::N_VEHICLE_DOF;
use railsweep_sweep::job::prepare::prepare;
use serde_json::{json, Value};

/// The total energy `E` of the state.
pub fn energy(sys: &CoupledSystem, s: &State) -> f64 {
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

/// The power of the contacts' explicit time dependence, `Σ_j P_j ∂δ_j/∂t`, and the leading
/// wheel's share of it through its own deviation, `−P_1 V r_1′`.
fn power(sys: &CoupledSystem, s: &State) -> (f64, f64) {
    let v = sys.speed_m_per_s();
    let (mut p, mut leading_wheel) = (0.0, 0.0);
    for j in 0..sys.n_couplings() {
        let xj = sys.wheel_x(j, s.t);
        let rp = sys.track().rail_point(xj).unwrap();
        let slope_rail: f64 = (0..4)
            .map(|i| rp.dn_dx[i] * s.x[N_VEHICLE_DOF + rp.dofs[i]])
            .sum();
        let slope_eta = sys.profile_at(xj).1;
        let slope_wheel = sys.wheel_deviation(j, s.t).1;
        p -= s.coupling_force[j] * v * (slope_rail + slope_eta + slope_wheel);
        if j == 0 {
            leading_wheel = -s.coupling_force[0] * v * slope_wheel;
        }
    }
    (p, leading_wheel)
}

/// What a run of [`balance`] measured, J.
pub struct Measured {
    /// The largest `|E(t) − E(0) − W(t)|`.
    pub worst_residual: f64,
    /// The largest `|W(t)|`, the energy the contacts exchanged.
    pub max_abs_work: f64,
    /// `∫ |P_1 V r_1′| dt`: the work exchanged through the leading wheel's own deviation.
    pub wheel_work: f64,
}

struct Balance<'a> {
    sys: &'a CoupledSystem,
    dt: f64,
    e0: f64,
    work: f64,
    last_power: f64,
    last_wheel_power: f64,
    measured: Measured,
}

impl Recorder for Balance<'_> {
    fn record(&mut self, step: usize, s: &StateView<'_>) {
        let s = &s.to_state();
        let (p, pw) = power(self.sys, s);
        if step == 0 {
            self.e0 = energy(self.sys, s);
        } else {
            let m = &mut self.measured;
            self.work += 0.5 * self.dt * (self.last_power + p);
            m.wheel_work += (0.5 * self.dt * (self.last_wheel_power + pw)).abs();
            let r = energy(self.sys, s) - self.e0 - self.work;
            m.worst_residual = m.worst_residual.max(r.abs());
            m.max_abs_work = m.max_abs_work.max(self.work.abs());
        }
        self.last_power = p;
        self.last_wheel_power = pw;
    }
}

/// Runs the job `raw` with every damper removed at `dt` (Newmark) and measures its balance.
pub fn balance(raw: &Value, dt: f64) -> Measured {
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
    let mut raw = raw.clone();
    raw["dt_s"] = json!(dt);
    let spec = super::typed_job_with(&raw, &zero);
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
        last_wheel_power: 0.0,
        measured: Measured {
            worst_residual: 0.0,
            max_abs_work: 0.0,
            wheel_work: 0.0,
        },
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
    rec.measured
}

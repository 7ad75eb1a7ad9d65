//! Out-of-round wheels through the whole job (docs/model.md §13) against independent answers:
//! (a) a small polygon's contact force against the coupled linear receptance model of the same
//! system (the track's frequency response solved from its assembled matrices, not by the time
//! stepper); (b) a small rounded flat at low speed against the same receptance model summed
//! over the flat's harmonics, and the speed at which a 0.2 mm flat first loses contact against
//! its linear estimate; (c) the energy balance with a flat; (d) a flat on one wheel against the
//! same cosine dip placed under that wheel alone at every revolution.
//!
//! Every run is a few seconds: short tracks (100–200 m), n_sub 4 (the job's default).

use std::f64::consts::TAU;
use std::path::Path;

use nalgebra::{Complex, DMatrix, DVector};
use railsweep_integrator::{
    run, DofShift, Gap, Newmark, NewtonOptions, Recorder, State, StateView, Stepper, SymBand, System,
};
use railsweep_model::coupled::CoupledSystem;
use railsweep_model::irregularity::Dip;
use railsweep_model::vehicle::{VehicleMatrices, N_VEHICLE_DOF, WHEELSET_Z};
use railsweep_sweep::job::prepare::{prepare, PreparedJob};
use railsweep_sweep::job::resolve::{canonical_job, typed};
use railsweep_sweep::job::spec::JobSpec;
use serde_json::{json, Value};

type C64 = Complex<f64>;

fn job(raw: Value) -> JobSpec {
    typed(&canonical_job(&raw, Path::new("."), "test").unwrap(), "test").unwrap()
}

/// The contact force of every wheel at every step.
#[derive(Default)]
struct Forces {
    t: Vec<f64>,
    p: Vec<Vec<f64>>,
}

impl Recorder for Forces {
    fn record(&mut self, _step: usize, s: &StateView<'_>) {
        self.t.push(s.t);
        if self.p.is_empty() {
            self.p = vec![Vec::new(); s.coupling_force.len()];
        }
        for (j, &f) in s.coupling_force.iter().enumerate() {
            self.p[j].push(f);
        }
    }
}

fn simulate<S: System>(sys: &S, initial: &mut State, n_steps: usize, dt: f64, p0: f64) -> Forces {
    let mut newmark = Newmark::new(sys, dt, NewtonOptions::with_force_scale(p0)).unwrap();
    newmark.initialise(sys, initial);
    let mut rec = Forces::default();
    let report = run(sys, &mut newmark, initial, n_steps, &mut [&mut rec], None);
    assert_eq!(report.steps, n_steps, "{:?}", report.stop);
    rec
}

fn simulate_job(p: &mut PreparedJob, dt: f64) -> Forces {
    let p0 = p.system.p0_n();
    let PreparedJob {
        system,
        initial,
        n_steps,
        ..
    } = p;
    simulate(&*system, initial, *n_steps, dt, p0)
}

// ---------------------------------------------------------------------------------------------
// (d) A flat on one wheel is the cosine dip under that wheel alone at every revolution.

/// The coupled system with a sum of cosine dips added to the gap of one wheel only: the track
/// dip's own code (irregularity::Dip), placed at every revolution of the wheel by hand.
struct DipUnderWheel<'a> {
    sys: &'a CoupledSystem,
    wheel: usize,
    dips: Vec<Dip>,
}

impl System for DipUnderWheel<'_> {
    fn mass(&self) -> &SymBand {
        self.sys.mass()
    }
    fn damping(&self) -> &SymBand {
        self.sys.damping()
    }
    fn stiffness(&self) -> &SymBand {
        self.sys.stiffness()
    }
    fn n_dof(&self) -> usize {
        self.sys.n_dof()
    }
    fn add_external_force(&self, t: f64, f: &mut [f64]) {
        self.sys.add_external_force(t, f)
    }
    fn external_force_dofs(&self) -> std::ops::Range<usize> {
        self.sys.external_force_dofs()
    }
    fn n_couplings(&self) -> usize {
        self.sys.n_couplings()
    }
    fn gap(&self, j: usize, t: f64) -> Gap {
        let mut g = self.sys.gap(j, t);
        if j == self.wheel {
            let x = self.sys.wheel_x(j, t);
            for d in &self.dips {
                g.offset += d.eval(x).0;
            }
        }
        g
    }
    fn coupling_force(&self, j: usize, g: f64) -> (f64, f64) {
        self.sys.coupling_force(j, g)
    }
    fn coupling_dofs(&self) -> Vec<usize> {
        self.sys.coupling_dofs()
    }
    fn block_partition(&self) -> Option<Vec<usize>> {
        self.sys.block_partition()
    }
    fn dof_shift(&self, t: f64, t_next: f64) -> Option<DofShift<'_>> {
        self.sys.dof_shift(t, t_next)
    }
    fn shifts_dofs(&self) -> bool {
        self.sys.shifts_dofs()
    }
}

#[test]
fn a_flat_is_the_cosine_dip_under_its_wheel_at_every_revolution() {
    // 100 km/h and dt 2.5e-5 s: 72 steps over the 50 mm flat (the job asks 40).
    let (dt, length, depth, x0) = (2.5e-5, 0.05, 0.2e-3, 40.0);
    let base = json!({
        "vehicle": "crh380a", "track": "crts2", "speed_kmh": 100, "dt_s": dt,
        "layout": {"track_length_m": 70.0, "rear_wheel_start_m": 2.0, "lead_in_m": 5.0, "end_margin_m": 10.0}
    });
    let mut with_flat = base.clone();
    with_flat["wheels"] = json!([{"car": 1, "wheel": 2,
        "flat": {"length_m": length, "depth_m": depth, "first_contact_m": x0}}]);
    let mut a = prepare(&job(with_flat)).unwrap();
    let mut b = prepare(&job(base)).unwrap();
    let j = 1;
    assert_eq!(
        a.system.wheel_deviation(j, 0.0),
        (0.0, 0.0),
        "the wheel starts off its flat"
    );
    let c = TAU * a.system.vehicle().wheel_radius_m;
    let t_end = b.n_steps as f64 * dt;
    let (x_start, x_end) = (b.system.wheel_x(j, 0.0), b.system.wheel_x(j, t_end));
    let dips: Vec<Dip> = (-100..100)
        .map(|k| Dip {
            start_m: x0 + k as f64 * c,
            length_m: length,
            depth_m: depth,
        })
        .filter(|d| d.start_m + d.length_m >= x_start && d.start_m <= x_end)
        .collect();
    assert!(dips.len() >= 10, "{} revolutions", dips.len());
    let fa = simulate_job(&mut a, dt);
    let p0 = b.system.p0_n();
    let PreparedJob {
        system,
        initial,
        n_steps,
        ..
    } = &mut b;
    let dipped = DipUnderWheel {
        sys: system,
        wheel: j,
        dips,
    };
    let fb = simulate(&dipped, initial, *n_steps, dt, p0);
    let mut worst: f64 = 0.0;
    for w in 0..4 {
        for (pa, pb) in fa.p[w].iter().zip(&fb.p[w]) {
            worst = worst.max((pa - pb).abs());
        }
    }
    let peak = fa.p[j].iter().copied().fold(0.0, f64::max);
    eprintln!(
        "flat vs dips: {} steps, peak {:.1} kN, worst difference {worst:.3e} N",
        fa.t.len(),
        peak / 1e3
    );
    assert!(
        peak > 1.5 * p0,
        "the flat struck: peak {peak} N against P0 {p0} N"
    );
    // The two place the flat by different arithmetic (a remainder of the rolled distance
    // against a difference of track coordinates), so they agree to the round-off of the phase
    // carried through the Newton solves of the contacts, not to the bit: measured 1.0e-4 N
    // (1.5e-9 P0) over 54 073 steps and 14 impacts.
    assert!(worst < 1e-8 * p0, "worst difference {worst} N");
}

// ---------------------------------------------------------------------------------------------
// (c) The energy balance with a flat.

/// The undamped job with a flat on the leading wheel at `dt` (crate::support::energy): (worst
/// residual, largest |W|, the work exchanged through the flat alone), J.
fn balance(dt: f64) -> (f64, f64, f64) {
    // A 60 mm × 0.1 mm rounded flat under crh380a at 80 km/h on crts2, every damper removed:
    // 54 steps over the flat at dt 5e-5 s.
    let raw = json!({
        "vehicle": "crh380a", "track": "crts2", "speed_kmh": 80,
        "layout": {"track_length_m": 70.0, "rear_wheel_start_m": 2.0, "lead_in_m": 5.0, "end_margin_m": 10.0},
        "wheels": [{"wheel": 1, "flat": {"length_m": 0.06, "depth_m": 0.1e-3, "first_contact_m": 45.0}}]
    });
    let m = crate::support::energy::balance(&raw, dt);
    (m.worst_residual, m.max_abs_work, m.wheel_work)
}

#[test]
fn the_energy_balance_includes_the_work_done_through_a_flat() {
    let (r1, w1, f1) = balance(5e-5);
    let (r2, w2, f2) = balance(2.5e-5);
    eprintln!(
        "energy balance with a flat: dt 5e-5 residual {r1:.3e} J of |W| {w1:.3e} J (flat {f1:.3e} J); dt 2.5e-5 residual {r2:.3e} J of {w2:.3e} J (flat {f2:.3e} J); ratio {:.2}",
        r1 / r2
    );
    // The flat exchanges real energy with the system: leaving its term out of the power
    // would open the balance by that much.
    assert!(f2 > 1.0, "the flat did almost no work: {f2} J");
    assert!(r1 / r2 > 3.0, "residual {r1} → {r2}: not second order");
    assert!(r2 < 1e-3 * f2, "residual {r2} J against the flat's work {f2} J");
}

// ---------------------------------------------------------------------------------------------
// (a), (b) The linear receptance model of the same system.

/// `LDLᵀ` of a complex symmetric band matrix without pivoting (the dynamic stiffness of a
/// damped track is complex symmetric, not Hermitian, and its band is narrow). A test oracle:
/// written out here so that the track's frequency response owes nothing to the time stepper's
/// real band solvers; every solve is checked by its residual.
struct ComplexBandLdl {
    n: usize,
    kd: usize,
    l: Vec<C64>,
    d: Vec<C64>,
}

impl ComplexBandLdl {
    fn factor(n: usize, kd: usize, z: impl Fn(usize, usize) -> C64) -> Self {
        let w = kd + 1;
        let mut l = vec![C64::new(0.0, 0.0); n * w];
        let mut d = vec![C64::new(0.0, 0.0); n];
        for i in 0..n {
            let lo_i = i.saturating_sub(kd);
            for j in lo_i..i {
                let lo = lo_i.max(j.saturating_sub(kd));
                let mut s = z(i, j);
                for k in lo..j {
                    s -= l[i * w + (i - k)] * l[j * w + (j - k)] * d[k];
                }
                l[i * w + (i - j)] = s / d[j];
            }
            let mut s = z(i, i);
            for k in lo_i..i {
                let lik = l[i * w + (i - k)];
                s -= lik * lik * d[k];
            }
            d[i] = s;
        }
        ComplexBandLdl { n, kd, l, d }
    }

    fn solve(&self, b: &[C64]) -> Vec<C64> {
        let (n, kd, w) = (self.n, self.kd, self.kd + 1);
        let mut y = b.to_vec();
        for i in 0..n {
            for k in i.saturating_sub(kd)..i {
                let v = self.l[i * w + (i - k)] * y[k];
                y[i] -= v;
            }
        }
        for (yi, di) in y.iter_mut().zip(&self.d) {
            *yi /= di;
        }
        for i in (0..n).rev() {
            for k in i + 1..(i + kd + 1).min(n) {
                let v = self.l[k * w + (k - i)] * y[k];
                y[i] -= v;
            }
        }
        y
    }
}

/// `(K − ω²M + iωC) x` for band matrices.
fn dynamic_times(k: &SymBand, m: &SymBand, c: &SymBand, omega: f64, x: &[C64]) -> Vec<C64> {
    let (re, im): (Vec<f64>, Vec<f64>) = x.iter().map(|v| (v.re, v.im)).unzip();
    let n = x.len();
    let mut out = vec![C64::new(0.0, 0.0); n];
    for (part, scale) in [(&re, C64::new(1.0, 0.0)), (&im, C64::new(0.0, 1.0))] {
        let mut kx = vec![0.0; n];
        k.mul_vec_add(1.0, part, &mut kx);
        let mut mx = vec![0.0; n];
        m.mul_vec_add(1.0, part, &mut mx);
        let mut cx = vec![0.0; n];
        c.mul_vec_add(1.0, part, &mut cx);
        for (o, ((k, m), c)) in out.iter_mut().zip(kx.iter().zip(&mx).zip(&cx)) {
            *o += scale * C64::new(k - omega * omega * m, omega * c);
        }
    }
    out
}

/// The track's and the vehicle's receptances at angular frequency `omega`, and the contact
/// forces of the linear coupled model for a unit radial deviation on wheel `excited`:
/// `(I/k_H + H_v + H_r) P = −e_excited`, with `H_r` the rail receptances between the four wheels
/// (each wheel at its place when the leading wheel stands at `x_lead`), `H_v` the vehicle's
/// receptance at its wheelsets. Returns `P` (N per m of deviation).
struct Receptance<'a> {
    sys: &'a CoupledSystem,
    ldl: ComplexBandLdl,
    omega: f64,
    hv: DMatrix<C64>,
}

impl<'a> Receptance<'a> {
    fn new(sys: &'a CoupledSystem, omega: f64) -> Self {
        let track = sys.track();
        let (k, m, c) = (track.stiffness(), track.mass(), track.damping());
        let kd = k.kd().max(m.kd()).max(c.kd());
        let ldl = ComplexBandLdl::factor(k.n(), kd, |i, j| {
            C64::new(k.get(i, j) - omega * omega * m.get(i, j), omega * c.get(i, j))
        });
        let vm = VehicleMatrices::new(sys.vehicle());
        let zv = DMatrix::<C64>::from_fn(N_VEHICLE_DOF, N_VEHICLE_DOF, |i, j| {
            C64::new(
                vm.stiffness[(i, j)] - omega * omega * vm.mass[(i, j)],
                omega * vm.damping[(i, j)],
            )
        });
        let zv_inv = zv
            .try_inverse()
            .expect("the vehicle's dynamic stiffness is regular at ω > 0");
        let hv = DMatrix::<C64>::from_fn(4, 4, |a, b| zv_inv[(WHEELSET_Z[a], WHEELSET_Z[b])]);
        Receptance { sys, ldl, omega, hv }
    }

    fn forces(&self, x_lead: f64, excited: usize) -> DVector<C64> {
        let track = self.sys.track();
        let starts = self.sys.wheel_start_m();
        let points: Vec<_> = (0..4)
            .map(|w| track.rail_point(x_lead - (starts[0] - starts[w])).unwrap())
            .collect();
        let n = track.n_dof();
        let mut hr = DMatrix::<C64>::zeros(4, 4);
        for (b, pb) in points.iter().enumerate() {
            let mut rhs = vec![C64::new(0.0, 0.0); n];
            for (&dof, &shape) in pb.dofs.iter().zip(&pb.n) {
                rhs[dof] += C64::new(shape, 0.0);
            }
            let u = self.ldl.solve(&rhs);
            let back = dynamic_times(track.stiffness(), track.mass(), track.damping(), self.omega, &u);
            let res: f64 = back
                .iter()
                .zip(&rhs)
                .map(|(a, r)| (a - r).norm())
                .fold(0.0, f64::max);
            assert!(res < 1e-9, "band solve residual {res}");
            for (a, pa) in points.iter().enumerate() {
                hr[(a, b)] = (0..4).map(|i| u[pa.dofs[i]] * pa.n[i]).sum::<C64>();
            }
        }
        let kh = self.sys.contact().linear_stiffness_n_per_m();
        let s = DMatrix::<C64>::identity(4, 4) * C64::new(1.0 / kh, 0.0) + &self.hv + hr;
        let mut e = DVector::<C64>::zeros(4);
        e[excited] = C64::new(-1.0, 0.0);
        s.lu().solve(&e).expect("regular")
    }
}

/// Newmark's (trapezoidal) frequency warping: the discrete system at step `dt` answers a
/// harmonic of `ω` as the continuous one answers `(2/dt)·tan(ω dt/2)`.
fn warped(omega: f64, dt: f64) -> f64 {
    2.0 / dt * (0.5 * omega * dt).tan()
}

/// Least-squares amplitude of `y` at `omega` over samples `t` (with a constant).
fn amplitude_at(t: &[f64], y: &[f64], omega: f64) -> f64 {
    let a = DMatrix::<f64>::from_fn(t.len(), 3, |i, k| match k {
        0 => 1.0,
        1 => (omega * t[i]).cos(),
        _ => (omega * t[i]).sin(),
    });
    let b = DVector::<f64>::from_column_slice(y);
    let x = a.clone().svd(true, true).solve(&b, 1e-12).unwrap();
    x[1].hypot(x[2])
}

#[test]
fn a_small_polygon_drives_the_contact_force_of_the_linear_receptance_model() {
    let dt = 1e-4;
    let amplitude = 1e-6;
    let mut worst_warped: f64 = 0.0;
    let mut worst_plain: f64 = 0.0;
    let mut worst_single: f64 = 0.0;
    // Orders 6–24 over 185–864 Hz: 10 to 54 steps a period at dt 1e-4 s.
    for &(speed_kmh, orders) in &[
        (300.0, &[6u32, 12, 20][..]),
        (250.0, &[18u32][..]),
        (350.0, &[24u32][..]),
    ] {
        let base = json!({
            "vehicle": "crh380a", "track": "crts2", "speed_kmh": speed_kmh, "dt_s": dt,
            "layout": {"track_length_m": 200.0}
        });
        let mut round = prepare(&job(base.clone())).unwrap();
        let (open, close) = (round.times.window_open_s, round.times.window_close_s);
        let fr = simulate_job(&mut round, dt);
        for &order in orders {
            let mut raw = base.clone();
            raw["wheels"] = json!([{"wheel": 1,
                "polygon": [{"order": order, "amplitude_m": amplitude, "phase_rad": 0.3}]}]);
            let mut poly = prepare(&job(raw)).unwrap();
            let fp = simulate_job(&mut poly, dt);
            let sys = &poly.system;
            let v = sys.speed_m_per_s();
            let radius = sys.vehicle().wheel_radius_m;
            let omega = order as f64 * v / radius;
            let (t, y): (Vec<f64>, Vec<f64>) =
                fp.t.iter()
                    .zip(fp.p[0].iter().zip(&fr.p[0]))
                    .filter(|(t, _)| **t >= open && **t <= close)
                    .map(|(t, (a, b))| (*t, a - b))
                    .unzip();
            let measured = amplitude_at(&t, &y, omega);
            // The leading wheel's place in a fastener bay changes along the run: average the
            // answer over 16 places in the bay at mid-track.
            let spacing = sys.track().params().fastener_spacing_m;
            let x_ref = (100.0 / spacing).round() * spacing;
            let predict = |w: f64, coupled: bool| {
                let rec = Receptance::new(sys, w);
                (0..16)
                    .map(|k| {
                        let x = x_ref + (k as f64 + 0.5) / 16.0 * spacing;
                        if coupled {
                            rec.forces(x, 0)[0].norm() * amplitude
                        } else {
                            single_wheel(&rec, x) * amplitude
                        }
                    })
                    .sum::<f64>()
                    / 16.0
            };
            let plain = predict(omega, true);
            let warp = predict(warped(omega, dt), true);
            let single = predict(warped(omega, dt), false);
            let rel = |p: f64| (measured - p).abs() / p;
            eprintln!(
                "polygon order {order} at {speed_kmh} km/h ({:.1} Hz): measured {measured:.2} N; coupled receptance {plain:.2} N ({:+.2} %), at the warped frequency {warp:.2} N ({:+.2} %); single wheel {single:.2} N ({:+.2} %)",
                omega / TAU,
                100.0 * (measured - plain) / plain,
                100.0 * (measured - warp) / warp,
                100.0 * (measured - single) / single
            );
            worst_warped = worst_warped.max(rel(warp));
            worst_plain = worst_plain.max(rel(plain));
            worst_single = worst_single.max(rel(single));
        }
    }
    eprintln!("worst: warped {worst_warped:.4}, plain {worst_plain:.4}, single wheel {worst_single:.4}");
    // Measured (VALIDATION.md, "Wheel out-of-roundness"): within 0.91 % at the warped
    // frequency (−0.91 % at order 24, 864 Hz, 11.6 steps a period; +0.84 % at order 6, where
    // the fastener-bay average of the rail receptance — fastener and mid-bay values differ by
    // 1–3 % — and the fit's time average over the bays differ most); 2 % is twice that. At the
    // unwarped frequency the error grows with ω dt to 4.6 % at order 24, and the single-wheel
    // formula, which leaves out the neighbouring wheelset's force through the rail, is off by
    // up to 11.6 %.
    assert!(
        worst_warped < 0.02,
        "coupled receptance at the warped frequency: {worst_warped}"
    );
    assert!(
        worst_single > 0.05,
        "the single-wheel formula came within {worst_single}"
    );
}

/// The single-wheel answer `1 / |1/k_H + α_wheel + α_rail|` (the leading wheel alone on the
/// rail, the vehicle's direct receptance at its wheelset).
fn single_wheel(rec: &Receptance<'_>, x_lead: f64) -> f64 {
    let track = rec.sys.track();
    let p = track.rail_point(x_lead).unwrap();
    let mut rhs = vec![C64::new(0.0, 0.0); track.n_dof()];
    for (&dof, &shape) in p.dofs.iter().zip(&p.n) {
        rhs[dof] += C64::new(shape, 0.0);
    }
    let u = rec.ldl.solve(&rhs);
    let ar: C64 = (0..4).map(|i| u[p.dofs[i]] * p.n[i]).sum();
    let kh = rec.sys.contact().linear_stiffness_n_per_m();
    1.0 / (C64::new(1.0 / kh, 0.0) + rec.hv[(0, 0)] + ar).norm()
}

/// The Fourier coefficients `c_m`, m = 1..=M, of a rounded flat (length `l`, depth `d`) over a
/// revolution of `circumference`, `r(u') = Σ c_m e^{i m κ u'}` with `κ = 2π/C` and `u'` from the
/// leading edge: trapezoidal quadrature over the flat (the rest of the revolution is 0).
fn flat_coefficients(l: f64, d: f64, circumference: f64, m_max: usize) -> Vec<C64> {
    let n = 4000;
    let h = l / n as f64;
    let kappa = TAU / circumference;
    (1..=m_max)
        .map(|m| {
            let mut sum = C64::new(0.0, 0.0);
            for i in 0..=n {
                let s = i as f64 * h;
                let w = if i == 0 || i == n { 0.5 } else { 1.0 };
                let r = 0.5 * d * (1.0 - (TAU * s / l).cos());
                sum += C64::from_polar(w * r * h, -(m as f64) * kappa * s);
            }
            sum / circumference
        })
        .collect()
}

/// The linear answer for the contact force change of the leading wheel with a rounded flat,
/// `ΔP(t) = Σ_m 2 Re(c_m T(ω_m) e^{i ω_m (t − t_lead)})`, `ω_m = m V/R`, `T` the coupled
/// receptance model's force per metre of deviation at the wheel's place at the impact (the
/// static term is 0: each car is statically determinate on its wheels), evaluated at Newmark's
/// warped frequencies of `dt`.
struct FlatAnswer {
    coefficients: Vec<C64>,
    transfer: Vec<C64>,
    omega0: f64,
    t_lead: f64,
}

impl FlatAnswer {
    fn new(sys: &CoupledSystem, l: f64, d: f64, x_lead: f64, dt: f64) -> Self {
        let v = sys.speed_m_per_s();
        let radius = sys.vehicle().wheel_radius_m;
        let c = TAU * radius;
        // Harmonics up to 5 C/L: the raised cosine's coefficients fall as m⁻³ beyond 2 C/L,
        // and those left out are below 1e-4 of the largest.
        let m_max = (5.0 * c / l).ceil() as usize;
        let coefficients = flat_coefficients(l, d, c, m_max);
        let omega0 = v / radius;
        let transfer = (1..=m_max)
            .map(|m| Receptance::new(sys, warped(m as f64 * omega0, dt)).forces(x_lead + 0.5 * l, 0)[0])
            .collect();
        let t_lead = (x_lead - sys.wheel_start_m()[0]) / v;
        FlatAnswer {
            coefficients,
            transfer,
            omega0,
            t_lead,
        }
    }

    fn delta_p(&self, t: f64) -> f64 {
        self.coefficients
            .iter()
            .zip(&self.transfer)
            .enumerate()
            .map(|(k, (c, tr))| {
                let w = (k + 1) as f64 * self.omega0;
                2.0 * (c * tr * C64::from_polar(1.0, w * (t - self.t_lead))).re
            })
            .sum()
    }
}

fn flat_job(speed_kmh: f64, dt: f64, l: f64, d: f64, x0: f64, contact: &str) -> Value {
    json!({
        "vehicle": "crh380a", "track": "crts2", "speed_kmh": speed_kmh, "dt_s": dt, "contact": contact,
        "layout": {"track_length_m": 60.0, "rear_wheel_start_m": 2.0, "lead_in_m": 5.0, "end_margin_m": 10.0},
        "wheels": [{"wheel": 1, "flat": {"length_m": l, "depth_m": d, "first_contact_m": x0}}]
    })
}

#[test]
fn a_flat_at_low_speed_follows_the_quasi_static_answer_and_loses_contact_where_estimated() {
    let (l, d, x0) = (0.05, 0.2e-3, 40.0);
    // 1. 5 km/h: the wheel follows the dip and the contact force stays near P0 (a statically
    //    determinate car keeps P0 under any quasi-static dip); what is left is the dynamics of
    //    following it (the unsprung mass, the primary spring against the bogie's inertia, the
    //    rail), which the linear receptance model gives.
    let v_kmh = 5.0;
    let dt = 4e-4; // 90 steps over the flat
    let raw = flat_job(v_kmh, dt, l, d, x0, "worn");
    let mut round_raw = raw.clone();
    round_raw.as_object_mut().unwrap().remove("wheels");
    let mut flat = prepare(&job(raw)).unwrap();
    let mut round = prepare(&job(round_raw)).unwrap();
    let ff = simulate_job(&mut flat, dt);
    let fr = simulate_job(&mut round, dt);
    let sys = &flat.system;
    let p0 = sys.p0_n();
    let v = sys.speed_m_per_s();
    let answer = FlatAnswer::new(sys, l, d, x0, dt);
    let (t0, t1) = (answer.t_lead - 0.5 * l / v, answer.t_lead + 2.0 * l / v);
    let mut worst: f64 = 0.0;
    let mut peak: f64 = 0.0;
    let mut peak_answer: f64 = 0.0;
    for (i, &t) in ff.t.iter().enumerate() {
        if t < t0 || t > t1 {
            continue;
        }
        let dp = ff.p[0][i] - fr.p[0][i];
        let want = answer.delta_p(t);
        worst = worst.max((dp - want).abs());
        peak = peak.max(dp.abs());
        peak_answer = peak_answer.max(want.abs());
    }
    eprintln!(
        "flat at {v_kmh} km/h: |ΔP| peak {:.3} kN ({:.2} % of P0), linear answer {:.3} kN, worst difference {:.3} kN ({:.2} %)",
        peak / 1e3,
        100.0 * peak / p0,
        peak_answer / 1e3,
        worst / 1e3,
        100.0 * worst / peak_answer
    );
    assert!(
        peak < 0.1 * p0,
        "the force follows the static contact: |ΔP| {peak} N"
    );
    // Measured 2.9 %: the Hertz law's curvature over ΔP/P0 = 7.6 % (≈ 1.2 % of ΔP), the rail
    // receptance taken at the impact's place in the bay, the steady state of the harmonics
    // against the run's start from rest. 6 % is twice that.
    assert!(
        worst < 0.06 * peak_answer,
        "linear answer: worst {worst} N of {peak_answer} N"
    );

    // 2. The speed at which contact is first lost: the linear answer's minimum force reaches
    //    zero (estimate), against the Hertz model's first loss in 10 km/h steps.
    let speeds = [60.0, 80.0, 100.0, 120.0, 140.0, 160.0];
    let mut estimate = f64::NAN;
    let mut measured = f64::NAN;
    let mut last: Option<(f64, f64)> = None;
    let mut peaks = Vec::new();
    for &s in &speeds {
        // At least 45 steps over the flat.
        let dt = (l / (s / 3.6) / 45.0).min(1e-4);
        let mut p = prepare(&job(flat_job(s, dt, l, d, x0, "worn"))).unwrap();
        let f = simulate_job(&mut p, dt);
        let sys = &p.system;
        let v = sys.speed_m_per_s();
        let answer = FlatAnswer::new(sys, l, d, x0, dt);
        let (t0, t1) = (answer.t_lead - 0.5 * l / v, answer.t_lead + 3.0 * l / v);
        let mut min_p = f64::INFINITY;
        let mut min_lin = f64::INFINITY;
        let mut max_p: f64 = 0.0;
        for (i, &t) in f.t.iter().enumerate() {
            if t >= t0 && t <= t1 {
                min_p = min_p.min(f.p[0][i]);
                max_p = max_p.max(f.p[0][i]);
                min_lin = min_lin.min(sys.p0_n() + answer.delta_p(t));
            }
        }
        eprintln!(
            "flat at {s} km/h (dt {dt:.2e} s): peak {:.1} kN, minimum {:.1} kN; linear minimum {:.1} kN",
            max_p / 1e3,
            min_p / 1e3,
            min_lin / 1e3
        );
        if let Some((s_prev, lin_prev)) = last {
            if estimate.is_nan() && min_lin <= 0.0 {
                estimate = s_prev + (s - s_prev) * lin_prev / (lin_prev - min_lin);
            }
        }
        if measured.is_nan() && min_p <= 0.0 {
            measured = s;
        }
        peaks.push((s, max_p / 1e3));
        last = Some((s, min_lin));
    }
    eprintln!("contact first lost at {measured} km/h (20 km/h steps); linear estimate {estimate:.1} km/h");
    // Measured: first lost at 120 km/h (kept at 100), the linear estimate 95.9 km/h. The
    // estimate is low because the Hertz contact softens as it unloads (dP/dδ ∝ P^{1/3}) where
    // the linear model keeps the tangent stiffness at P0, so the real force falls less. The
    // independent peer implementation loses contact from 120 km/h too.
    assert!(measured == 120.0, "first contact loss at {measured} km/h");
    assert!(
        estimate > 80.0 && estimate < measured,
        "linear estimate {estimate} km/h"
    );
    // Its peak forces (the peer implementation: 112, 181, 237 kN at 80, 120, 160 km/h); measured here 110.7,
    // 178.5, 234.2 kN, 1.2–1.4 % lower. 4 % allows for the two codes' numerics.
    for (s, want) in [(80.0, 112.0), (120.0, 181.0), (160.0, 237.0)] {
        let got = peaks.iter().find(|(v, _)| *v == s).unwrap().1;
        assert!(
            (got - want).abs() < 0.04 * want,
            "{s} km/h: {got} kN against {want} kN"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Seeded phases: common random numbers, and the track's profile untouched.

#[test]
fn a_polygon_phase_left_out_is_drawn_from_the_seed_and_leaves_the_track_alone() {
    let raw = |speed: f64, wheels: Value| {
        json!({
            "vehicle": "crh380a", "track": "crts2", "speed_kmh": speed, "dt_s": 1e-4, "seed": 42,
            "irregularity": {"spectrum": "german_low", "band_m": [1, 50]},
            "layout": {"track_length_m": 70.0, "rear_wheel_start_m": 2.0, "lead_in_m": 5.0, "end_margin_m": 10.0}, "wheels": wheels
        })
    };
    let polygon = json!([{"car": 1, "wheel": 3, "polygon": [{"order": 20, "amplitude_m": 1e-5}]}]);
    let plain = prepare(&job(raw(300.0, json!([])))).unwrap();
    let a = prepare(&job(raw(300.0, polygon.clone()))).unwrap();
    let b = prepare(&job(raw(250.0, polygon))).unwrap();
    for k in 0..2000 {
        let x = 5.0 + 60.0 * k as f64 / 2000.0;
        assert_eq!(plain.system.profile_at(x), a.system.profile_at(x), "x = {x}");
    }
    let phase = railsweep_model::wheel::drawn_phase_rad(42, 2, 20);
    for p in [&a, &b] {
        let got = p
            .system
            .wheel_out_of_roundness(2)
            .unwrap()
            .polygon
            .as_ref()
            .unwrap()
            .orders()[0]
            .phase_rad;
        assert_eq!(got, phase, "the same phase at every speed");
    }
    for j in [0, 1, 3] {
        assert!(a.system.wheel_out_of_roundness(j).is_none());
    }
    // The wheel's deviation at t: A cos(n V t / R + φ).
    let (v, r) = (a.system.speed_m_per_s(), a.system.vehicle().wheel_radius_m);
    let t = 0.0123;
    let want = 1e-5 * (20.0 * v * t / r + phase).cos();
    assert!((a.system.wheel_deviation(2, t).0 - want).abs() < 1e-18);
}

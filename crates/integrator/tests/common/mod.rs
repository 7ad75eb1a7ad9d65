//! Test systems with exact answers, and the one harness that runs any stepper on them.
#![allow(dead_code)] // each test binary uses a different part of this module

pub mod counting_alloc;
pub mod slab_track;

use railsweep_integrator::{
    run, Gap, HistoryRecorder, Newmark, NewtonOptions, Probe, Recorder, RunReport, State, StateView, Stepper,
    SymBand, System, Zhai, ZhaiOptions, MAX_GAP_DOFS,
};

/// How a coupling force depends on its gap.
#[derive(Debug, Clone, Copy)]
pub enum Law {
    /// `P = k g` on both sides (a linear spring written as a coupling).
    Linear { k: f64 },
    /// `P = (g / G)^{3/2}` for `g > 0`, else 0 (Hertz; one-sided).
    Hertz { g_const: f64 },
    /// `P = p0` for `g > 0`, else 0: discontinuous, so Newton cannot converge on it.
    Step { p0: f64 },
}

impl Law {
    pub fn force(&self, g: f64) -> (f64, f64) {
        match *self {
            Law::Linear { k } => (k * g, k),
            Law::Hertz { g_const } => {
                if g > 0.0 {
                    let r = (g / g_const).sqrt();
                    (r * r * r, 1.5 * r / g_const)
                } else {
                    (0.0, 0.0)
                }
            }
            Law::Step { p0 } => (if g > 0.0 { p0 } else { 0.0 }, 0.0),
        }
    }
}

/// Where a coupling's gap is taken.
#[derive(Debug, Clone)]
pub enum Path {
    /// `g = Σ coeffs·x[dofs] − offset`, fixed in time.
    Fixed {
        dofs: Vec<usize>,
        coeffs: Vec<f64>,
        offset: f64,
    },
    /// A mass DOF riding over a chain of DOFs `chain0 .. chain0 + n_chain` at unit spacing:
    /// `g = x[mass] − ((1−ξ) x[c_i] + ξ x[c_{i+1}]) − a sin(κ s)`, `s = s0 + speed·t`,
    /// `i = ⌊s⌋`, `ξ = s − i` (linear interpolation between chain nodes).
    Moving {
        mass: usize,
        chain0: usize,
        n_chain: usize,
        s0: f64,
        speed: f64,
        rough_amp: f64,
        rough_k: f64,
    },
    /// As `Moving`, over the DOFs `nodes[0], nodes[1], …` at unit spacing (nodes that need not
    /// be consecutive DOFs, e.g. the rail of a layered chain).
    MovingOver {
        mass: usize,
        nodes: Vec<usize>,
        s0: f64,
        speed: f64,
        rough_amp: f64,
        rough_k: f64,
    },
}

#[derive(Debug, Clone)]
pub struct Coupling {
    pub law: Law,
    pub path: Path,
}

/// `M ẍ + C ẋ + K x = f0 + f1 sin(Ω t) + f_nan(t) − Σ P_j b_j`.
#[derive(Debug, Clone)]
pub struct TestSystem {
    pub m: SymBand,
    pub c: SymBand,
    pub k: SymBand,
    pub f0: Vec<f64>,
    pub f1: Vec<f64>,
    pub omega_f: f64,
    pub couplings: Vec<Coupling>,
    /// From this time on, the force on DOF `.1` is NaN (to test the driver's check).
    pub nan_after: Option<(f64, usize)>,
    /// What [`System::block_partition`] returns.
    pub partition: Option<Vec<usize>>,
}

impl System for TestSystem {
    fn mass(&self) -> &SymBand {
        &self.m
    }
    fn damping(&self) -> &SymBand {
        &self.c
    }
    fn stiffness(&self) -> &SymBand {
        &self.k
    }
    fn add_external_force(&self, t: f64, f: &mut [f64]) {
        let s = (self.omega_f * t).sin();
        for ((fi, f0), f1) in f.iter_mut().zip(&self.f0).zip(&self.f1) {
            *fi += f0 + f1 * s;
        }
        if let Some((t_nan, dof)) = self.nan_after {
            if t >= t_nan {
                f[dof] = f64::NAN;
            }
        }
    }
    fn n_couplings(&self) -> usize {
        self.couplings.len()
    }
    fn gap(&self, j: usize, t: f64) -> Gap {
        let mut gap = Gap {
            len: 0,
            dofs: [0; MAX_GAP_DOFS],
            coeffs: [0.0; MAX_GAP_DOFS],
            offset: 0.0,
        };
        match &self.couplings[j].path {
            Path::Fixed { dofs, coeffs, offset } => {
                gap.len = dofs.len();
                gap.dofs[..dofs.len()].copy_from_slice(dofs);
                gap.coeffs[..dofs.len()].copy_from_slice(coeffs);
                gap.offset = *offset;
            }
            &Path::Moving {
                mass,
                chain0,
                n_chain,
                s0,
                speed,
                rough_amp,
                rough_k,
            } => {
                let s = s0 + speed * t;
                let i = (s.floor().max(0.0) as usize).min(n_chain - 2);
                let xi = s - i as f64;
                gap.len = 3;
                gap.dofs[..3].copy_from_slice(&[mass, chain0 + i, chain0 + i + 1]);
                gap.coeffs[..3].copy_from_slice(&[1.0, -(1.0 - xi), -xi]);
                gap.offset = rough_amp * (rough_k * s).sin();
            }
            Path::MovingOver {
                mass,
                nodes,
                s0,
                speed,
                rough_amp,
                rough_k,
            } => {
                let s = s0 + speed * t;
                let i = (s.floor().max(0.0) as usize).min(nodes.len() - 2);
                let xi = s - i as f64;
                gap.len = 3;
                gap.dofs[..3].copy_from_slice(&[*mass, nodes[i], nodes[i + 1]]);
                gap.coeffs[..3].copy_from_slice(&[1.0, -(1.0 - xi), -xi]);
                gap.offset = rough_amp * (rough_k * s).sin();
            }
        }
        gap
    }
    fn coupling_force(&self, j: usize, g: f64) -> (f64, f64) {
        self.couplings[j].law.force(g)
    }
    fn coupling_dofs(&self) -> Vec<usize> {
        let mut dofs = Vec::new();
        for c in &self.couplings {
            match &c.path {
                Path::Fixed { dofs: d, .. } => dofs.extend_from_slice(d),
                &Path::Moving {
                    mass,
                    chain0,
                    n_chain,
                    ..
                } => {
                    dofs.push(mass);
                    dofs.extend(chain0..chain0 + n_chain);
                }
                Path::MovingOver { mass, nodes, .. } => {
                    dofs.push(*mass);
                    dofs.extend_from_slice(nodes);
                }
            }
        }
        dofs
    }
    fn block_partition(&self) -> Option<Vec<usize>> {
        self.partition.clone()
    }
}

/// A band matrix from a dense lower triangle given as `(i, j, value)` triples.
pub fn band(n: usize, kd: usize, entries: &[(usize, usize, f64)]) -> SymBand {
    let mut a = SymBand::zeros(n, kd);
    for &(i, j, v) in entries {
        a.add(i, j, v);
    }
    a
}

/// A linear system without couplings or forcing.
pub fn linear(m: SymBand, c: SymBand, k: SymBand) -> TestSystem {
    let n = m.n();
    TestSystem {
        m,
        c,
        k,
        f0: vec![0.0; n],
        f1: vec![0.0; n],
        omega_f: 0.0,
        couplings: Vec::new(),
        nan_after: None,
        partition: None,
    }
}

/// The 1-DOF oscillator `m ẍ + c ẋ + k x = f0 + f1 sin(Ω t)`.
#[derive(Debug, Clone, Copy)]
pub struct Oscillator {
    pub m: f64,
    pub c: f64,
    pub k: f64,
    pub f0: f64,
    pub f1: f64,
    pub omega_f: f64,
}

impl Oscillator {
    pub fn system(&self) -> TestSystem {
        let mut s = linear(
            band(1, 0, &[(0, 0, self.m)]),
            band(1, 0, &[(0, 0, self.c)]),
            band(1, 0, &[(0, 0, self.k)]),
        );
        s.f0[0] = self.f0;
        s.f1[0] = self.f1;
        s.omega_f = self.omega_f;
        s
    }

    pub fn omega(&self) -> f64 {
        (self.k / self.m).sqrt()
    }

    /// The exact displacement from `x(0) = x0`, `ẋ(0) = v0` (underdamped, non-resonant).
    ///
    /// Particular solution of the harmonic force: `x_p = X_s sin Ωt + X_c cos Ωt` with
    /// `(k − mΩ²) X_s − cΩ X_c = f1`, `cΩ X_s + (k − mΩ²) X_c = 0`; of the constant force: `f0/k`.
    /// The homogeneous part `e^{−ζωt}(A cos ω_d t + B sin ω_d t)` takes the remaining initial values.
    pub fn exact(&self, x0: f64, v0: f64, t: f64) -> f64 {
        let w = self.omega();
        let zeta = self.c / (2.0 * self.m * w);
        assert!(zeta < 1.0, "underdamped only");
        let wd = w * (1.0 - zeta * zeta).sqrt();
        let (km, cw) = (self.k - self.m * self.omega_f.powi(2), self.c * self.omega_f);
        let det = km * km + cw * cw;
        let (xs, xc) = (self.f1 * km / det, -self.f1 * cw / det);
        let xst = self.f0 / self.k;
        let xp = |t: f64| xst + xs * (self.omega_f * t).sin() + xc * (self.omega_f * t).cos();
        let vp0 = xs * self.omega_f;
        let a = x0 - xp(0.0);
        let b = (v0 - vp0 + zeta * w * a) / wd;
        xp(t) + (-zeta * w * t).exp() * (a * (wd * t).cos() + b * (wd * t).sin())
    }
}

/// Two DOFs with a consistent (non-diagonal) mass and Rayleigh damping `C = α M + β K`; free
/// vibration has the exact modal solution below.
#[derive(Debug, Clone, Copy)]
pub struct TwoDof {
    pub m: [[f64; 2]; 2],
    pub k: [[f64; 2]; 2],
    pub alpha: f64,
    pub beta: f64,
}

impl TwoDof {
    pub fn system(&self) -> TestSystem {
        let tri = |a: [[f64; 2]; 2], s: f64, t: f64, b: [[f64; 2]; 2]| {
            band(
                2,
                1,
                &[
                    (0, 0, s * a[0][0] + t * b[0][0]),
                    (1, 0, s * a[1][0] + t * b[1][0]),
                    (1, 1, s * a[1][1] + t * b[1][1]),
                ],
            )
        };
        linear(
            tri(self.m, 1.0, 0.0, self.k),
            tri(self.m, self.alpha, self.beta, self.k),
            tri(self.k, 1.0, 0.0, self.m),
        )
    }

    /// `(ω_i², φ_i)` of `K φ = ω² M φ`, from `det(K − λM) = 0`, a quadratic in λ.
    pub fn modes(&self) -> [(f64, [f64; 2]); 2] {
        let (m, k) = (self.m, self.k);
        let a = m[0][0] * m[1][1] - m[0][1] * m[0][1];
        let b = -(k[0][0] * m[1][1] + k[1][1] * m[0][0] - 2.0 * k[0][1] * m[0][1]);
        let c = k[0][0] * k[1][1] - k[0][1] * k[0][1];
        let disc = (b * b - 4.0 * a * c).sqrt();
        [(-b - disc) / (2.0 * a), (-b + disc) / (2.0 * a)].map(|l| {
            // First row of (K − λM) φ = 0.
            (l, [k[0][1] - l * m[0][1], -(k[0][0] - l * m[0][0])])
        })
    }

    pub fn omega_max(&self) -> f64 {
        self.modes()[1].0.sqrt()
    }

    /// Exact free response from `x0`, `v0`: each modal coordinate is a damped oscillator with
    /// `ζ_i = α/(2ω_i) + βω_i/2`.
    pub fn exact(&self, x0: [f64; 2], v0: [f64; 2], t: f64) -> [f64; 2] {
        let m = self.m;
        let mdot = |u: [f64; 2], w: [f64; 2]| {
            u[0] * (m[0][0] * w[0] + m[0][1] * w[1]) + u[1] * (m[1][0] * w[0] + m[1][1] * w[1])
        };
        let mut x = [0.0; 2];
        for (l, phi) in self.modes() {
            let norm = mdot(phi, phi);
            let (q0, qd0) = (mdot(phi, x0) / norm, mdot(phi, v0) / norm);
            let osc = Oscillator {
                m: 1.0,
                c: self.alpha + self.beta * l,
                k: l,
                f0: 0.0,
                f1: 0.0,
                omega_f: 0.0,
            };
            let q = osc.exact(q0, qd0, t);
            x[0] += q * phi[0];
            x[1] += q * phi[1];
        }
        x
    }
}

/// A fixed–fixed chain of `n` nodes: springs `k` between neighbours and to the walls, masses
/// lumped (`m` per node) or consistent (`m/6 · [[2, 1], [1, 2]]` per spring, walls included).
pub fn chain(n: usize, m: f64, k: f64, consistent: bool) -> TestSystem {
    let mut mm = SymBand::zeros(n, 1);
    let mut kk = SymBand::zeros(n, 1);
    for i in 0..n {
        kk.add(i, i, 2.0 * k);
        if i > 0 {
            kk.add(i, i - 1, -k);
        }
        if consistent {
            mm.add(i, i, 2.0 * m / 3.0);
            if i > 0 {
                mm.add(i, i - 1, m / 6.0);
            }
        } else {
            mm.add(i, i, m);
        }
    }
    linear(mm, SymBand::zeros(n, 0), kk)
}

/// Exact ω_max of the lumped fixed–fixed chain: `2 √(k/m) sin(nπ / (2(n+1)))`.
pub fn chain_omega_max(n: usize, m: f64, k: f64) -> f64 {
    2.0 * (k / m).sqrt() * (n as f64 * std::f64::consts::PI / (2.0 * (n as f64 + 1.0))).sin()
}

/// A rail on a slab on the ground, numbered station by station like a slab track, carrying a
/// two-mass vehicle (DOFs 0 and 1, coupled by a spring) on Hertz contacts over a rough rail.
///
/// Station s has a rail DOF and a slab DOF; every `joint_every`-th interior station is a slab
/// joint with a second slab DOF (the start of the next slab), so the station blocks have 2 or 3
/// DOFs. Rail and slab are chains of springs with consistent masses between neighbouring
/// stations; a pad (spring and dashpot) joins rail and slab at each station, a foundation
/// (spring and dashpot) holds each slab DOF; Rayleigh damping on top. M, C and K are then block
/// tridiagonal for `[2, one block per station]`, which `partition` holds; the result's second
/// value lists the rail DOFs.
pub fn layered_track(n_stations: usize, joint_every: usize) -> (TestSystem, Vec<usize>) {
    let joint = |s: usize| s > 0 && s + 1 < n_stations && s.is_multiple_of(joint_every);
    let mut sizes = vec![2];
    let (mut rail, mut slab_left, mut slab_right) = (Vec::new(), Vec::new(), Vec::new());
    let mut next = 2;
    for s in 0..n_stations {
        rail.push(next);
        slab_left.push(next + 1);
        slab_right.push(if joint(s) { next + 2 } else { next + 1 });
        let size = if joint(s) { 3 } else { 2 };
        sizes.push(size);
        next += size;
    }
    let n = next;
    let (mut m, mut c, mut k) = (SymBand::zeros(n, 3), SymBand::zeros(n, 3), SymBand::zeros(n, 3));
    // The vehicle: a body (2000) on a spring (2e6) over a wheel (300).
    m.add(0, 0, 2000.0);
    m.add(1, 1, 300.0);
    for (i, j, v) in [(0, 0, 2e6), (1, 1, 2e6), (1, 0, -2e6)] {
        k.add(i, j, v);
    }
    c.add(0, 0, 4e3);
    c.add(1, 1, 4e3);
    c.add(1, 0, -4e3);
    let element = |m: &mut SymBand, k: &mut SymBand, a: usize, b: usize, mass: f64, stiff: f64| {
        for (i, j, mv, kv) in [
            (a, a, 2.0, 1.0),
            (b, b, 2.0, 1.0),
            (b.max(a), b.min(a), 1.0, -1.0),
        ] {
            m.add(i, j, mass / 6.0 * mv);
            k.add(i, j, stiff * kv);
        }
    };
    for s in 0..n_stations - 1 {
        element(&mut m, &mut k, rail[s], rail[s + 1], 60.0, 4e7);
        element(&mut m, &mut k, slab_right[s], slab_left[s + 1], 900.0, 2e8);
    }
    for s in 0..n_stations {
        let (r, l) = (rail[s], slab_left[s]);
        k.add(r, r, 6e7);
        k.add(l, l, 6e7);
        k.add(l, r, -6e7);
        c.add(r, r, 5e4);
        c.add(l, l, 5e4);
        c.add(l, r, -5e4);
        // The foundation under each slab DOF of the station (two at a joint).
        let second = (slab_right[s] != l).then_some(slab_right[s]);
        for d in std::iter::once(l).chain(second) {
            k.add(d, d, 1e8);
            c.add(d, d, 8e4);
        }
    }
    c.add_scaled(1.0, &SymBand::lin_comb(0.5, &m, 2e-5, &k));
    let mut sys = linear(m, c, k);
    sys.f0[0] = 2000.0 * 9.81;
    sys.f0[1] = 300.0 * 9.81;
    sys.partition = Some(sizes);
    (sys, rail)
}

/// The wheel of [`layered_track`] (DOF 1) rolling over its rail nodes `rail` from node 6 at
/// `speed` nodes/s on a Hertz contact whose static compression under `force_scale` is 1e-4,
/// over a roughness of amplitude `rough_amp` at 15 rad per node.
pub fn rolling_wheel(rail: &[usize], speed: f64, rough_amp: f64, force_scale: f64) -> Coupling {
    Coupling {
        law: Law::Hertz {
            g_const: 1e-4 / force_scale.powf(2.0 / 3.0),
        },
        path: Path::MovingOver {
            mass: 1,
            nodes: rail.to_vec(),
            s0: 6.0,
            speed,
            rough_amp,
            rough_k: 15.0,
        },
    }
}

/// Merges neighbouring blocks of a partition pairwise (a coarser partition for which a block
/// tridiagonal matrix stays block tridiagonal).
pub fn merge_pairs(sizes: &[usize]) -> Vec<usize> {
    sizes.chunks(2).map(|p| p.iter().sum()).collect()
}

/// One mass on a Hertz spring to a rigid ground, with a dashpot `c` to ground and a constant
/// force `f` (towards compression): `m ẍ + c ẋ = f − P(x)`, `P = (x/G)^{3/2}` for x > 0.
pub fn hertz_mass(m: f64, c: f64, g_const: f64, f: f64) -> TestSystem {
    let mut s = linear(
        band(1, 0, &[(0, 0, m)]),
        band(1, 0, &[(0, 0, c)]),
        SymBand::zeros(1, 0),
    );
    s.f0[0] = f;
    s.couplings.push(Coupling {
        law: Law::Hertz { g_const },
        path: Path::Fixed {
            dofs: vec![0],
            coeffs: vec![1.0],
            offset: 0.0,
        },
    });
    s
}

/// Every displacement, velocity, acceleration, coupling force and gap, in that order.
pub struct Everything {
    pub n: usize,
    pub m: usize,
}

impl Probe for Everything {
    fn n_channels(&self) -> usize {
        3 * self.n + 2 * self.m
    }
    fn eval(&self, s: &StateView<'_>, out: &mut [f64]) {
        let n = self.n;
        s.x.copy_to(&mut out[..n]);
        s.v.copy_to(&mut out[n..2 * n]);
        s.a.copy_to(&mut out[2 * n..3 * n]);
        out[3 * n..3 * n + self.m].copy_from_slice(s.coupling_force);
        out[3 * n + self.m..].copy_from_slice(s.gap);
    }
}

/// The recorded run of a stepper: every state at steps 0, stride, 2·stride, …
pub struct Run {
    pub report: RunReport,
    pub times: Vec<f64>,
    pub rows: Vec<Vec<f64>>,
    pub n: usize,
    pub m: usize,
    pub final_state: State,
}

impl Run {
    pub fn x(&self, r: usize) -> &[f64] {
        &self.rows[r][..self.n]
    }
    pub fn v(&self, r: usize) -> &[f64] {
        &self.rows[r][self.n..2 * self.n]
    }
    pub fn a(&self, r: usize) -> &[f64] {
        &self.rows[r][2 * self.n..3 * self.n]
    }
    pub fn force(&self, r: usize) -> &[f64] {
        &self.rows[r][3 * self.n..3 * self.n + self.m]
    }
    pub fn gap(&self, r: usize) -> &[f64] {
        &self.rows[r][3 * self.n + self.m..]
    }
}

/// The harness: initialises `stepper` at `(x0, v0, t = 0)`, runs `n_steps` and records at `stride`.
pub fn simulate<T: Stepper<TestSystem> + ?Sized>(
    sys: &TestSystem,
    stepper: &mut T,
    x0: &[f64],
    v0: &[f64],
    n_steps: usize,
    stride: usize,
) -> Run {
    let mut state = initial_state(sys, x0, v0);
    stepper.initialise(sys, &mut state);
    let (n, m) = (sys.n_dof(), sys.n_couplings());
    let mut hist = HistoryRecorder::new(Everything { n, m }, n_steps, stride);
    let report = run(
        sys,
        stepper,
        &mut state,
        n_steps,
        &mut [&mut hist as &mut dyn Recorder],
        None,
    );
    Run {
        report,
        times: hist.times().to_vec(),
        rows: (0..hist.len()).map(|r| hist.row(r).to_vec()).collect(),
        n,
        m,
        final_state: state,
    }
}

/// A state at t = 0 with the given displacements and velocities (the rest zero).
pub fn initial_state(sys: &TestSystem, x0: &[f64], v0: &[f64]) -> State {
    let mut state = State::for_system(sys);
    state.x.copy_from_slice(x0);
    state.v.copy_from_slice(v0);
    state
}

/// The two methods, so that one harness runs both.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    Newmark,
    Zhai,
}

pub const METHODS: [Method; 2] = [Method::Newmark, Method::Zhai];

/// A stepper of `method` at `dt`: Newmark with Newton to 1e-12 · `force_scale`, Zhai (1/2, 1/2)
/// with its stability check at the initial state.
pub fn stepper(
    method: Method,
    sys: &TestSystem,
    dt: f64,
    x0: &[f64],
    v0: &[f64],
    force_scale: f64,
) -> Box<dyn Stepper<TestSystem>> {
    match method {
        Method::Newmark => {
            let mut opts = NewtonOptions::with_force_scale(force_scale);
            opts.rel_tol = 1e-12;
            Box::new(Newmark::new(sys, dt, opts).unwrap())
        }
        Method::Zhai => {
            let s0 = initial_state(sys, x0, v0);
            Box::new(Zhai::new(sys, dt, &s0, ZhaiOptions::default()).unwrap())
        }
    }
}

/// `simulate` with a fresh [`stepper`].
#[allow(clippy::too_many_arguments)]
pub fn simulate_with(
    method: Method,
    sys: &TestSystem,
    dt: f64,
    x0: &[f64],
    v0: &[f64],
    n_steps: usize,
    stride: usize,
    force_scale: f64,
) -> Run {
    let mut s = stepper(method, sys, dt, x0, v0, force_scale);
    simulate(sys, s.as_mut(), x0, v0, n_steps, stride)
}

/// `½ vᵀ M v + ½ xᵀ K x`.
pub fn energy(sys: &TestSystem, x: &[f64], v: &[f64]) -> f64 {
    let quad = |a: &SymBand, z: &[f64]| {
        let mut y = vec![0.0; z.len()];
        a.mul_vec_add(1.0, z, &mut y);
        0.5 * y.iter().zip(z).map(|(p, q)| p * q).sum::<f64>()
    };
    quad(&sys.m, v) + quad(&sys.k, x)
}

/// A tiny linear congruential generator (Knuth's MMIX constants) for seeded test data.
pub struct Lcg(pub u64);

impl Lcg {
    /// Uniform in [0, 1).
    pub fn next_f64(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }
}

/// The time at which `g` crosses zero between rows `r` and `r + 1`, by linear interpolation.
pub fn crossing(t0: f64, g0: f64, t1: f64, g1: f64) -> f64 {
    t0 + (t1 - t0) * g0 / (g0 - g1)
}

//! A vehicle on a slab track, numbered like the real one: a dense-ish 10-DOF vehicle block
//! (car body bounce and pitch, two bogies' bounce and pitch, four wheelsets), then one block per
//! station: rail, slab and base beams (Hermite elements: w and θ per node), 6 DOFs, 8 at a slab
//! joint (the next slab's first node). Four wheels ride over the rail on Hertz contacts over a
//! rough profile; M, C and K are block tridiagonal for the station partition.
//!
//! Used by the batch tests and by `examples/batch_bench.rs` (which includes this file).
#![allow(dead_code)] // each user needs a different part

use railsweep_integrator::{Gap, State, SymBand, System, MAX_GAP_DOFS};

/// Vehicle DOFs: body z, body pitch, bogie 1 z, pitch, bogie 2 z, pitch, wheelsets 1–4 z.
pub const N_VEHICLE: usize = 10;
/// The wheelset DOFs (front to rear).
pub const WHEELS: [usize; 4] = [6, 7, 8, 9];
/// Offsets of the wheelsets behind the front one (m).
pub const AXLES: [f64; 4] = [0.0, 2.5, 18.0, 20.5];
const GRAVITY: f64 = 9.81;
const M_BODY: f64 = 20_000.0;
const M_BOGIE: f64 = 1_600.0;
const M_WHEEL: f64 = 900.0;

/// What the matrices are built from (lanes of a batch share these).
#[derive(Debug, Clone, Copy)]
pub struct TrackSpec {
    pub n_stations: usize,
    /// A slab joint at every `joint_every`-th interior station.
    pub joint_every: usize,
    /// Element length (m).
    pub le: f64,
    /// Lumped (diagonal) track masses instead of consistent ones.
    pub lumped: bool,
}

/// How a wheel's contact force depends on its compression.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Contact {
    /// `P = (g / G)^{3/2}` for `g > 0`, else 0.
    Hertz,
    /// `P = p0` for `g > 0`, else 0: discontinuous, so Newton fails when a contact opens or
    /// closes.
    Step { p0: f64 },
}

/// The vehicle–track system of one job.
#[derive(Debug, Clone)]
pub struct SlabTrack {
    pub m: SymBand,
    pub c: SymBand,
    pub k: SymBand,
    pub partition: Vec<usize>,
    /// `(w, θ)` rail DOFs of every station.
    pub rail: Vec<(usize, usize)>,
    pub le: f64,
    gravity: [f64; N_VEHICLE],
    /// Position of the front wheel at t = 0 (m).
    pub x_front: f64,
    /// Speed (m/s).
    pub speed: f64,
    /// Run length, for `coupling_dofs` (s).
    pub t_end: f64,
    /// Roughness `amp · sin(2π x / wavelength + phase)` plus a third of it at a third of the
    /// wavelength.
    pub rough_amp: f64,
    pub rough_wavelength: f64,
    pub rough_phase: f64,
    /// Hertz constant G (m/N^{2/3}).
    pub g_const: f64,
    pub contact: Contact,
    /// An extra force `amp · sin(ω t)` on a DOF.
    pub extra_force: Option<(usize, f64, f64)>,
    /// From this time on, the force on the DOF is NaN.
    pub nan_after: Option<(f64, usize)>,
    /// The range `external_force_dofs` declares, when set; otherwise the narrowest range that
    /// holds the gravity, the extra force and the NaN.
    pub force_dofs: Option<std::ops::Range<usize>>,
}

/// The static wheel load (N).
pub fn p0() -> f64 {
    (M_BODY / 4.0 + M_BOGIE / 2.0 + M_WHEEL) * GRAVITY
}

/// Adds `k b bᵀ` for the sparse vector `b` given as `(dof, coefficient)` pairs.
fn add_outer(a: &mut SymBand, k: f64, b: &[(usize, f64)]) {
    for &(i, bi) in b {
        for &(j, bj) in b {
            if j <= i {
                a.add(i, j, k * bi * bj);
            }
        }
    }
}

/// Adds a Hermite beam element between nodes `(wa, ta)` and `(wb, tb)`.
fn beam(m: &mut SymBand, k: &mut SymBand, nodes: [usize; 4], le: f64, ei: f64, mu: f64, lumped: bool) {
    let l = le;
    let ke = [
        [12.0, 6.0 * l, -12.0, 6.0 * l],
        [6.0 * l, 4.0 * l * l, -6.0 * l, 2.0 * l * l],
        [-12.0, -6.0 * l, 12.0, -6.0 * l],
        [6.0 * l, 2.0 * l * l, -6.0 * l, 4.0 * l * l],
    ];
    let me = [
        [156.0, 22.0 * l, 54.0, -13.0 * l],
        [22.0 * l, 4.0 * l * l, 13.0 * l, -3.0 * l * l],
        [54.0, 13.0 * l, 156.0, -22.0 * l],
        [-13.0 * l, -3.0 * l * l, -22.0 * l, 4.0 * l * l],
    ];
    for r in 0..4 {
        for s in 0..4 {
            let (i, j) = (nodes[r], nodes[s]);
            if j > i {
                continue;
            }
            k.add(i, j, ei / (l * l * l) * ke[r][s]);
            if lumped {
                if r == s {
                    // Half the element's mass on each node; a small rotary inertia.
                    let v = if r % 2 == 0 {
                        mu * l / 2.0
                    } else {
                        mu * l * l * l / 420.0
                    };
                    m.add(i, j, v);
                }
            } else {
                m.add(i, j, mu * l / 420.0 * me[r][s]);
            }
        }
    }
}

impl SlabTrack {
    /// The matrices of `spec` and a default job: 50 m/s from the front wheel at 24 m, 0.3 mm
    /// roughness of 0.8 m wavelength, Hertz contacts.
    pub fn new(spec: TrackSpec) -> SlabTrack {
        let ns = spec.n_stations;
        let joint = |s: usize| s > 0 && s + 1 < ns && s.is_multiple_of(spec.joint_every);
        let mut partition = vec![N_VEHICLE];
        let mut rail = Vec::with_capacity(ns);
        let (mut slab_left, mut slab_right, mut base) = (Vec::new(), Vec::new(), Vec::new());
        let mut next = N_VEHICLE;
        for s in 0..ns {
            // Rail w, θ; slab w, θ; base w, θ; at a joint the next slab's w, θ.
            rail.push((next, next + 1));
            slab_left.push((next + 2, next + 3));
            base.push((next + 4, next + 5));
            let size = if joint(s) { 8 } else { 6 };
            slab_right.push(if joint(s) {
                (next + 6, next + 7)
            } else {
                (next + 2, next + 3)
            });
            partition.push(size);
            next += size;
        }
        let n = next;
        let kd = 15;
        let (mut m, mut c, mut k) = (
            SymBand::zeros(n, kd),
            SymBand::zeros(n, kd),
            SymBand::zeros(n, kd),
        );

        // The vehicle (half of a car, over one rail): secondary suspension between body and
        // bogies at ±9 m, primary between bogies and wheelsets at ±1.25 m.
        for (d, mass) in [
            (0, M_BODY / 2.0),
            (2, M_BOGIE),
            (4, M_BOGIE),
            (6, M_WHEEL),
            (7, M_WHEEL),
            (8, M_WHEEL),
            (9, M_WHEEL),
        ] {
            m.add(d, d, mass);
        }
        m.add(1, 1, 1.2e6);
        m.add(3, 3, 1.0e3);
        m.add(5, 5, 1.0e3);
        let (ks, cs, kp, cp) = (3.0e5, 6.0e4, 1.0e6, 2.0e4);
        for (bogie, arm) in [(2, -9.0), (4, 9.0)] {
            let b = [(0, -1.0), (1, -arm), (bogie, 1.0)];
            add_outer(&mut k, ks, &b);
            add_outer(&mut c, cs, &b);
            for (w, arm_w) in [(0, -1.25), (1, 1.25)] {
                let wheel = if bogie == 2 { 6 + w } else { 8 + w };
                let b = [(bogie, -1.0), (bogie + 1, -arm_w), (wheel, 1.0)];
                add_outer(&mut k, kp, &b);
                add_outer(&mut c, cp, &b);
            }
        }

        // The track: rail (EI 6.6e6, 60 kg/m), slab (EI 5.8e7, 600 kg/m), base (EI 1.2e8,
        // 1500 kg/m); pads, CA mortar and subgrade as springs and dashpots at the nodes.
        let le = spec.le;
        for s in 0..ns - 1 {
            let (r0, r1) = (rail[s], rail[s + 1]);
            beam(
                &mut m,
                &mut k,
                [r0.0, r0.1, r1.0, r1.1],
                le,
                6.6e6,
                60.0,
                spec.lumped,
            );
            let (a, b) = (slab_right[s], slab_left[s + 1]);
            beam(
                &mut m,
                &mut k,
                [a.0, a.1, b.0, b.1],
                le,
                5.8e7,
                600.0,
                spec.lumped,
            );
            let (a, b) = (base[s], base[s + 1]);
            beam(
                &mut m,
                &mut k,
                [a.0, a.1, b.0, b.1],
                le,
                1.2e8,
                1500.0,
                spec.lumped,
            );
        }
        for s in 0..ns {
            let (r, sl, sr, b) = (rail[s].0, slab_left[s].0, slab_right[s].0, base[s].0);
            add_outer(&mut k, 6.0e7, &[(r, 1.0), (sl, -1.0)]);
            add_outer(&mut c, 5.0e4, &[(r, 1.0), (sl, -1.0)]);
            let slab_nodes: &[usize] = if sr != sl { &[sl, sr] } else { &[sl] };
            for &d in slab_nodes {
                add_outer(&mut k, 9.0e8 / slab_nodes.len() as f64, &[(d, 1.0), (b, -1.0)]);
                add_outer(&mut c, 1.0e5, &[(d, 1.0), (b, -1.0)]);
            }
            k.add(b, b, 2.0e8);
            c.add(b, b, 1.5e5);
        }
        // Rayleigh damping of the track on top (mass- and stiffness-proportional).
        let mut rayleigh = SymBand::lin_comb(1.0, &m, 2e-6, &k);
        for i in 0..N_VEHICLE {
            for j in i.saturating_sub(kd)..=i {
                let v = rayleigh.get(i, j);
                if v != 0.0 {
                    rayleigh.add(i, j, -v);
                }
            }
        }
        c.add_scaled(1.0, &rayleigh);

        let mut gravity = [0.0; N_VEHICLE];
        for (d, g) in gravity.iter_mut().enumerate() {
            *g = m.get(d, d) * GRAVITY;
        }
        gravity[1] = 0.0;
        gravity[3] = 0.0;
        gravity[5] = 0.0;
        SlabTrack {
            m,
            c,
            k,
            partition,
            rail,
            le,
            gravity,
            x_front: 24.0,
            speed: 50.0,
            t_end: 0.3,
            rough_amp: 3e-4,
            rough_wavelength: 0.8,
            rough_phase: 0.0,
            g_const: 5.0e-8,
            contact: Contact::Hertz,
            extra_force: None,
            nan_after: None,
            force_dofs: None,
        }
    }

    /// Position of wheel `j` at time `t`.
    pub fn wheel_x(&self, j: usize, t: f64) -> f64 {
        self.x_front - AXLES[j] + self.speed * t
    }

    /// The roughness at `x`.
    pub fn roughness(&self, x: f64) -> f64 {
        let w = std::f64::consts::TAU / self.rough_wavelength;
        self.rough_amp
            * ((w * x + self.rough_phase).sin() + (3.0 * w * x + 2.0 * self.rough_phase).sin() / 3.0)
    }

    /// The vehicle settled on its wheels (static compression of the contacts and suspensions,
    /// the track undeformed), at rest, at t = 0.
    pub fn start(&self) -> State {
        let mut s = State::for_system(self);
        let g0 = self.g_const * p0().powf(2.0 / 3.0);
        for &w in &WHEELS {
            s.x[w] = g0;
        }
        let bogie = g0 + (M_BODY / 4.0 + M_BOGIE) * GRAVITY / (2.0 * 1.0e6);
        s.x[2] = bogie;
        s.x[4] = bogie;
        s.x[0] = bogie + M_BODY / 4.0 * GRAVITY / 3.0e5;
        s
    }
}

impl System for SlabTrack {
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
        for (fi, g) in f.iter_mut().zip(self.gravity) {
            *fi += g;
        }
        if let Some((dof, amp, omega)) = self.extra_force {
            f[dof] += amp * (omega * t).sin();
        }
        if let Some((t_nan, dof)) = self.nan_after {
            if t >= t_nan {
                f[dof] = f64::NAN;
            }
        }
    }
    fn external_force_dofs(&self) -> std::ops::Range<usize> {
        if let Some(r) = &self.force_dofs {
            return r.clone();
        }
        let extra = self.extra_force.map_or(0, |(dof, _, _)| dof + 1);
        let nan = self.nan_after.map_or(0, |(_, dof)| dof + 1);
        0..N_VEHICLE.max(extra).max(nan)
    }
    fn n_couplings(&self) -> usize {
        4
    }
    fn gap(&self, j: usize, t: f64) -> Gap {
        let x = self.wheel_x(j, t);
        let last = self.rail.len() - 2;
        let e = ((x / self.le).floor().max(0.0) as usize).min(last);
        let xi = (x / self.le - e as f64).clamp(0.0, 1.0);
        let (xi2, xi3) = (xi * xi, xi * xi * xi);
        let l = self.le;
        let n = [
            1.0 - 3.0 * xi2 + 2.0 * xi3,
            l * (xi - 2.0 * xi2 + xi3),
            3.0 * xi2 - 2.0 * xi3,
            l * (xi3 - xi2),
        ];
        let (a, b) = (self.rail[e], self.rail[e + 1]);
        let mut gap = Gap {
            len: 5,
            dofs: [0; MAX_GAP_DOFS],
            coeffs: [0.0; MAX_GAP_DOFS],
            offset: self.roughness(x),
        };
        gap.dofs[..5].copy_from_slice(&[WHEELS[j], a.0, a.1, b.0, b.1]);
        gap.coeffs[..5].copy_from_slice(&[1.0, -n[0], -n[1], -n[2], -n[3]]);
        gap
    }
    fn coupling_force(&self, _j: usize, g: f64) -> (f64, f64) {
        match self.contact {
            Contact::Hertz => {
                if g > 0.0 {
                    let r = (g / self.g_const).sqrt();
                    (r * r * r, 1.5 * r / self.g_const)
                } else {
                    (0.0, 0.0)
                }
            }
            Contact::Step { p0 } => (if g > 0.0 { p0 } else { 0.0 }, 0.0),
        }
    }
    fn coupling_dofs(&self) -> Vec<usize> {
        // The rail DOFs of every element a wheel crosses in [0, t_end], and the wheelsets.
        let mut dofs = WHEELS.to_vec();
        let lo = self.wheel_x(3, 0.0);
        let hi = self.wheel_x(0, self.t_end);
        let last = self.rail.len() - 2;
        let e0 = ((lo / self.le).floor().max(0.0) as usize).min(last);
        let e1 = ((hi / self.le).floor().max(0.0) as usize).min(last);
        for e in e0..=e1 + 1 {
            dofs.push(self.rail[e].0);
            dofs.push(self.rail[e].1);
        }
        dofs
    }
    fn block_partition(&self) -> Option<Vec<usize>> {
        Some(self.partition.clone())
    }
}

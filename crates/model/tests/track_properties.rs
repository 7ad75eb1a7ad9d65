//! Property tests of the assembled track (docs/model.md §3): band structure, energy forms against
//! independent quadrature, rigid-body motions, total mass, unit-slab joints, definiteness and
//! the position → DOF maps.

use crate::support;

use faer::Side;
use railsweep_model::params::{SlabKind, TrackParams};
use railsweep_model::presets;
use railsweep_model::track::elements::{apply4, beam_stiffness};
use railsweep_model::track::{hermite, hermite_dx2, Track};
use support::*;

const EPS: f64 = f64::EPSILON;

/// crts1 with `n` slabs.
fn crts1_slabs(n: usize, n_sub: usize) -> Track {
    let p = presets::crts1();
    Track::new(&p, n_sub, n as f64 * p.period_m()).unwrap()
}

fn crts2_bays(n: usize, n_sub: usize) -> Track {
    let p = presets::crts2();
    Track::new(&p, n_sub, n as f64 * p.fastener_spacing_m).unwrap()
}

fn sample_tracks() -> Vec<(&'static str, Track)> {
    vec![
        ("crts2 n_sub 1", crts2_bays(40, 1)),
        ("crts2 n_sub 4", crts2_bays(40, 4)),
        ("crts1 n_sub 1", crts1_slabs(3, 1)),
        ("crts1 n_sub 3", crts1_slabs(3, 3)),
        ("crts1 n_sub 4", crts1_slabs(3, 4)),
    ]
}

#[test]
fn stations_and_dof_numbering_follow_the_layout() {
    for (name, t) in sample_tracks() {
        let p = t.params();
        let (ls, n_sub) = (p.fastener_spacing_m, t.n_sub());
        let n_f = t.n_fasteners();
        assert!((n_f as f64 * ls - t.length_m()).abs() < 1e-9, "{name}");
        let xs = t.stations_x();
        assert_eq!(xs[0], 0.0);
        assert_eq!(*xs.last().unwrap(), t.length_m());
        assert!(
            xs.windows(2).all(|w| w[1] > w[0]),
            "{name}: stations not increasing"
        );
        for i in 0..n_f {
            // Fastener i at (i + ½) l_s; station x is m·l_s/(2 n_sub), a few ulps from it.
            assert!(
                (t.fastener_x(i) - (i as f64 + 0.5) * ls).abs() < 1e-12 * t.length_m(),
                "{name}"
            );
            assert_eq!(t.stations_x()[t.fastener_station(i)], t.fastener_x(i));
        }
        // Station count: the sub-grid inside (0, L) has n_f n_sub points; the ends are on it for
        // even n_sub only; the joints (n_slabs − 1 of them) likewise.
        let joints = match p.slab.kind {
            SlabKind::Unit => n_f / p.slab.fasteners_per_slab as usize - 1,
            SlabKind::Connected => 0,
        };
        let expected = if n_sub % 2 == 0 {
            n_f * n_sub + 1
        } else {
            n_f * n_sub + 2 + joints
        };
        assert_eq!(t.n_stations(), expected, "{name}");
        // Element lengths: l_e = l_s/n_sub, or l_e/2 beside ends and joints when n_sub is odd.
        let le = ls / n_sub as f64;
        for w in xs.windows(2) {
            let l = w[1] - w[0];
            let half_ok = n_sub % 2 == 1 && (l - le / 2.0).abs() < 1e-12;
            assert!((l - le).abs() < 1e-12 || half_ok, "{name}: element of {l} m");
        }
        // DOFs of a station are consecutive, stations follow each other, 8 DOFs at a joint.
        let mut next = 0;
        let mut n_joints = 0;
        for (s, &x) in xs.iter().enumerate() {
            let d = t.station_dofs(s);
            assert_eq!(
                (d.rail_w, d.rail_theta, d.slab_w, d.slab_theta),
                (next, next + 1, next + 2, next + 3)
            );
            if let (Some(rw), Some(rt)) = (d.slab_right_w, d.slab_right_theta) {
                n_joints += 1;
                assert_eq!((rw, rt), (next + 4, next + 5), "{name}");
                let k = (x / p.period_m()).round();
                assert!(
                    (x - k * p.period_m()).abs() < 1e-9,
                    "{name}: joint off a slab end"
                );
                next += 2;
            } else {
                assert!(d.slab_right_theta.is_none());
            }
            assert_eq!((d.base_w, d.base_theta), (next + 4, next + 5), "{name}");
            next += 6;
        }
        assert_eq!(n_joints, joints, "{name}");
        assert_eq!(t.n_dof(), next, "{name}");
        let rail = t.rail_dofs();
        assert_eq!(rail.len(), 2 * t.n_stations());
        for s in 0..t.n_stations() {
            assert_eq!(
                [rail[2 * s], rail[2 * s + 1]],
                [t.station_dofs(s).rail_w, t.station_dofs(s).rail_theta]
            );
        }
    }
}

#[test]
fn matrices_are_symmetric_with_the_derived_bandwidth() {
    // Derived from the numbering (module docs), station s starting at DOF a with n_s DOFs:
    // - rail–rail: w_r(s) = a to θ_r(s+1) = a + n_s + 1: 7, or 9 leaving a joint (n_s = 8);
    // - base–base: w_b(s) = a + n_s − 2 to θ_b(s+1) = a + n_s + n_{s+1} − 1: 7, or 9 into a joint;
    // - slab–base (CA mortar): w_s(s) = a + 2 to θ_b(s+1): n_s + n_{s+1} − 3 = 9, or 11 into a
    //   joint (leaving one, the right slab node at a + 4 gives 8 + 6 − 5 = 9);
    // - pads: w_r to w_s of one station: 2.
    // So K and C (pads, CA and subgrade dashpots) have 9 (connected) / 11 (unit), M (beams only)
    // 7 / 9. Every entry on those diagonals is non-zero (−13l k_ca l/420, 6l EI/l³ …).
    for (name, t) in sample_tracks() {
        let unit = t.params().slab.kind == SlabKind::Unit;
        let (k_expect, m_expect) = if unit { (11, 9) } else { (9, 7) };
        assert_eq!(t.stiffness().occupied_bandwidth(), k_expect, "{name} K");
        assert_eq!(t.damping().occupied_bandwidth(), k_expect, "{name} C");
        assert_eq!(t.mass().occupied_bandwidth(), m_expect, "{name} M");
        for a in [t.mass(), t.damping(), t.stiffness()] {
            assert_eq!(a.n(), t.n_dof());
            assert_eq!(a.kd(), k_expect, "{name}: allocated band");
            // Symmetric by storage: one number per pair.
            for i in 0..a.n() {
                for j in i.saturating_sub(a.kd() + 2)..(i + a.kd() + 2).min(a.n()) {
                    assert_eq!(a.get(i, j), a.get(j, i));
                }
            }
        }
    }
}

/// `uᵀ K u`, `uᵀ C u`, `uᵀ M u` as integrals over the elements plus the pads, by Gauss
/// quadrature of the Hermite fields (exact for these polynomial integrands).
fn energies(t: &Track, u: &[f64]) -> (f64, f64, f64) {
    let q = props(t.params());
    let (mut ek, mut ec, mut em) = (0.0, 0.0, 0.0);
    for e in elements(t) {
        let l = e.l;
        let f = |xi: f64| {
            let (n, d2) = (hermite(xi, l), hermite_dx2(xi, l));
            let (wr, ws, wb) = (
                interp(n, &e.rail, u),
                interp(n, &e.slab, u),
                interp(n, &e.base, u),
            );
            let (cr, cs, cb) = (
                interp(d2, &e.rail, u),
                interp(d2, &e.slab, u),
                interp(d2, &e.base, u),
            );
            let k = q.ei_r * cr * cr
                + q.ei_s * cs * cs
                + q.ei_b * cb * cb
                + q.k_ca * (ws - wb).powi(2)
                + q.k_sg * wb * wb;
            let c = q.c_ca * (ws - wb).powi(2) + q.c_sg * wb * wb;
            let m = q.m_r * wr * wr + q.m_s * ws * ws + q.m_b * wb * wb;
            [k, c, m]
        };
        ek += l * gauss5(|xi| f(xi)[0]);
        ec += l * gauss5(|xi| f(xi)[1]);
        em += l * gauss5(|xi| f(xi)[2]);
    }
    for i in 0..t.n_fasteners() {
        let d = t.station_dofs(t.fastener_station(i));
        let rel = u[d.rail_w] - u[d.slab_w];
        ek += q.k_p * rel * rel;
        ec += q.c_p * rel * rel;
    }
    (ek, ec, em)
}

#[test]
fn energy_forms_match_independent_quadrature() {
    // A seeded random state: every DOF ~ U(−1, 1) mm (θ likewise in mrad).
    for (name, t) in sample_tracks() {
        let mut rng = Rng(0x7261_696c_7377_6565);
        let u: Vec<f64> = (0..t.n_dof()).map(|_| 1e-3 * rng.next()).collect();
        let (ek, ec, em) = energies(&t, &u);
        // Both sides sum O(n) positive terms of similar size; rounding is ~ n·ε relative
        // (n ≤ 1000 here: 2e-13), so 1e-11.
        let tol = 1e-11;
        for (what, a, b) in [
            ("K", quad_form(t.stiffness(), &u), ek),
            ("C", quad_form(t.damping(), &u), ec),
            ("M", quad_form(t.mass(), &u), em),
        ] {
            assert!(
                (a - b).abs() <= tol * b.abs(),
                "{name} {what}: {a:e} vs {b:e} ({:e})",
                a / b - 1.0
            );
        }
    }
}

#[test]
fn unit_translation_carries_the_whole_track_mass() {
    for (name, t) in sample_tracks() {
        let p = t.params();
        // Independently of half_section: rail, half slab and half base per metre.
        let per_m = p.rail.mass_per_length_kg_per_m
            + p.slab.density_kg_per_m3 * p.slab.width_m / 2.0 * p.slab.thickness_m
            + p.base.density_kg_per_m3 * p.base.width_m / 2.0 * p.base.thickness_m;
        let expect = per_m * t.length_m();
        let mut u = vec![0.0; t.n_dof()];
        for s in 0..t.n_stations() {
            let d = t.station_dofs(s);
            u[d.rail_w] = 1.0;
            u[d.slab_w] = 1.0;
            u[d.base_w] = 1.0;
            if let Some(r) = d.slab_right_w {
                u[r] = 1.0;
            }
        }
        let m = quad_form(t.mass(), &u);
        // Sum of ~n positive products, rounding ≤ n·ε ≈ 1e-13 relative.
        assert!((m - expect).abs() <= 1e-12 * expect, "{name}: {m} vs {expect} kg");
    }
}

/// Consistent load `∫ k (a + b x) N dx` of a distributed layer on the DOFs `dofs` of each element.
fn add_layer_load(
    t: &Track,
    k: f64,
    w: impl Fn(f64) -> f64,
    pick: impl Fn(&ElementDofs) -> Option<[usize; 4]>,
    f: &mut [f64],
) {
    for e in elements(t) {
        if let Some(dofs) = pick(&e) {
            for i in 0..4 {
                f[dofs[i]] += e.l * gauss5(|xi| k * w(e.x0 + xi * e.l) * hermite(xi, e.l)[i]);
            }
        }
    }
}

fn rigid(u: &mut [f64], w: usize, th: usize, x: f64, a: f64, b: f64) {
    u[w] = a + b * x;
    u[th] = b;
}

#[test]
fn rigid_motion_of_the_whole_track_loads_only_the_subgrade() {
    // w = a + b x, θ = b on all three beams: pads and CA mortar see no relative motion and no
    // beam bends, so K u is exactly the subgrade's consistent load ∫ k_sg w N dx on the base
    // (and C u the subgrade dashpot's).
    let (a, b) = (1.0e-3, -2.0e-5);
    for (name, t) in sample_tracks() {
        let q = props(t.params());
        let mut u = vec![0.0; t.n_dof()];
        for (s, &x) in t.stations_x().iter().enumerate() {
            let d = t.station_dofs(s);
            rigid(&mut u, d.rail_w, d.rail_theta, x, a, b);
            rigid(&mut u, d.slab_w, d.slab_theta, x, a, b);
            rigid(&mut u, d.base_w, d.base_theta, x, a, b);
            if let (Some(w), Some(th)) = (d.slab_right_w, d.slab_right_theta) {
                rigid(&mut u, w, th, x, a, b);
            }
        }
        for (what, mat, k) in [("K", t.stiffness(), q.k_sg), ("C", t.damping(), q.c_sg)] {
            let mut expect = vec![0.0; t.n_dof()];
            add_layer_load(&t, k, |x| a + b * x, |e| Some(e.base), &mut expect);
            let got = apply(mat, &u);
            // The beam and layer terms cancel in exact arithmetic; what is left is rounding of
            // products of size ‖K‖∞‖u‖∞: 1e-13 of that is ~500 ε.
            let tol = 1e-13 * norm_inf_matrix(mat) * u.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            for i in 0..t.n_dof() {
                assert!(
                    (got[i] - expect[i]).abs() <= tol,
                    "{name} {what} row {i}: {} vs {}",
                    got[i],
                    expect[i]
                );
            }
        }
    }
}

#[test]
fn a_free_slab_element_has_rigid_body_modes() {
    // Element level, for every element length in the meshes (full and half length): a free
    // slab beam element (no layers) moved rigidly, w = a + b x, θ = b, has no elastic force.
    for (name, t) in sample_tracks() {
        let ei = props(t.params()).ei_s;
        for e in elements(&t) {
            let (a, b) = (2.0e-3, 3.0e-4);
            let u = [a + b * e.x0, b, a + b * (e.x0 + e.l), b];
            let f = apply4(&beam_stiffness(ei, e.l), &u);
            // Entries ~12 EI/l³, nodal values ~|a| + |b| x: rounding 1e-13 of that scale.
            let scale = 12.0 * ei / e.l.powi(3) * (a.abs() + b.abs() * (e.x0 + e.l));
            assert!(f.iter().all(|v| v.abs() <= 1e-13 * scale), "{name}: {f:?}");
        }
    }
}

/// Which unit slab a slab DOF belongs to: interior and left-of-joint nodes by position.
fn slab_dofs_by_slab(t: &Track) -> Vec<Vec<usize>> {
    let period = t.params().period_m();
    let n_slabs = (t.length_m() / period).round() as usize;
    let mut by = vec![Vec::new(); n_slabs];
    for (s, &x) in t.stations_x().iter().enumerate() {
        let d = t.station_dofs(s);
        let j = ((x / period - 1e-9).floor().max(0.0) as usize).min(n_slabs - 1);
        by[j].extend([d.slab_w, d.slab_theta]);
        if let (Some(w), Some(th)) = (d.slab_right_w, d.slab_right_theta) {
            by[j + 1].extend([w, th]);
        }
    }
    by
}

#[test]
fn rigid_motion_of_one_unit_slab_bends_nothing() {
    // crts1, 3 slabs: move the middle slab alone rigidly (its nodes at both joints included) and
    // keep everything else still. If the slab is one free–free beam, not tied to its
    // neighbours, the only forces are the pads' and the CA mortar's:
    //   slab rows: +∫ k_ca w_s N, +K_p w_s at its fasteners; base rows: −∫ k_ca w_s N;
    //   rail rows: −K_p w_s at its fasteners.
    for n_sub in [1, 3, 4] {
        let t = crts1_slabs(3, n_sub);
        let q = props(t.params());
        let period = t.params().period_m();
        let (x0, x1) = (period, 2.0 * period);
        let (a, b) = (1.0e-3, 4.0e-4);
        let w = |x: f64| a + b * (x - 1.5 * period);
        let mut u = vec![0.0; t.n_dof()];
        let middle = &slab_dofs_by_slab(&t)[1];
        for (s, &x) in t.stations_x().iter().enumerate() {
            let d = t.station_dofs(s);
            for (wd, td) in [
                (d.slab_w, d.slab_theta),
                (
                    d.slab_right_w.unwrap_or(usize::MAX),
                    d.slab_right_theta.unwrap_or(usize::MAX),
                ),
            ] {
                if middle.contains(&wd) {
                    u[wd] = w(x);
                    u[td] = b;
                }
            }
        }
        let mut expect = vec![0.0; t.n_dof()];
        let inside = |e: &ElementDofs| e.x0 >= x0 - 1e-9 && e.x0 + e.l <= x1 + 1e-9;
        add_layer_load(&t, q.k_ca, w, |e| inside(e).then_some(e.slab), &mut expect);
        let mut neg = vec![0.0; t.n_dof()];
        add_layer_load(&t, q.k_ca, w, |e| inside(e).then_some(e.base), &mut neg);
        for (e, n) in expect.iter_mut().zip(&neg) {
            *e -= n;
        }
        for i in 0..t.n_fasteners() {
            let x = t.fastener_x(i);
            if x > x0 && x < x1 {
                let d = t.station_dofs(t.fastener_station(i));
                expect[d.slab_w] += q.k_p * w(x);
                expect[d.rail_w] -= q.k_p * w(x);
            }
        }
        let got = apply(t.stiffness(), &u);
        let tol = 1e-13 * norm_inf_matrix(t.stiffness()) * (a.abs() + b.abs() * period);
        for i in 0..t.n_dof() {
            assert!(
                (got[i] - expect[i]).abs() <= tol,
                "n_sub {n_sub} row {i}: {} vs {}",
                got[i],
                expect[i]
            );
        }
    }
}

#[test]
fn joints_decouple_unit_slabs_and_slabs_are_continuous_within() {
    for n_sub in [1, 3, 4] {
        let t = crts1_slabs(3, n_sub);
        let by = slab_dofs_by_slab(&t);
        assert_eq!(by.len(), 3);
        // No matrix couples a DOF of one slab with a DOF of another.
        for (ja, da) in by.iter().enumerate() {
            for db in by.iter().skip(ja + 1) {
                for &i in da {
                    for &j in db {
                        for (what, m) in [("K", t.stiffness()), ("C", t.damping()), ("M", t.mass())] {
                            assert_eq!(m.get(i, j), 0.0, "n_sub {n_sub} {what}({i},{j})");
                        }
                    }
                }
            }
        }
        // In particular the two nodes of each joint.
        for s in 0..t.n_stations() {
            let d = t.station_dofs(s);
            if let (Some(rw), Some(rt)) = (d.slab_right_w, d.slab_right_theta) {
                for (i, j) in [
                    (d.slab_w, rw),
                    (d.slab_w, rt),
                    (d.slab_theta, rw),
                    (d.slab_theta, rt),
                ] {
                    assert_eq!(t.stiffness().get(i, j), 0.0);
                }
            }
        }
        // Within a slab, consecutive slab nodes are one beam: K(w_s(s), w_s(s+1)) is the beam's
        // −12 EI/l³ plus the CA layer's 54 k l/420 (independent section values).
        let q = props(t.params());
        for e in elements(&t) {
            let expect = -12.0 * q.ei_s / e.l.powi(3) + 54.0 * q.k_ca * e.l / 420.0;
            let got = t.stiffness().get(e.slab[0], e.slab[2]);
            assert!(
                (got - expect).abs() <= 1e-12 * expect.abs(),
                "n_sub {n_sub}: {got} vs {expect}"
            );
        }
    }
}

#[test]
fn a_load_over_a_joint_kinks_the_slab_not_the_rail() {
    // crts1, 4 slabs, 70 kN on the rail right above the middle joint (x = 2 periods, the mirror
    // plane of the mesh). By symmetry the two slab ends deflect equally and rotate oppositely:
    // the slab rotation jumps by 2θ, while the rail is one node with one slope.
    let p = presets::crts1();
    let t = Track::new(&p, 4, 4.0 * p.period_m()).unwrap();
    let xj = 2.0 * p.period_m();
    let s = (0..t.n_stations())
        .find(|&s| (t.stations_x()[s] - xj).abs() < 1e-9)
        .unwrap();
    let d = t.station_dofs(s);
    let (rw, rt) = (d.slab_right_w.unwrap(), d.slab_right_theta.unwrap());
    let mut f = vec![0.0; t.n_dof()];
    f[d.rail_w] = 70e3;
    let u = solve(t.stiffness(), &f).u;
    let (wl, wr, tl, tr) = (u[d.slab_w], u[rw], u[d.slab_theta], u[rt]);
    println!(
        "joint: slab w {wl:e} / {wr:e} m, θ {tl:e} / {tr:e} rad, rail w {:e} θ {:e}",
        u[d.rail_w], u[d.rail_theta]
    );
    // The mesh is mirror-symmetric to rounding (station x to ~1e-15 relative); the solve's
    // forward error is ~cond·ε ≈ 1e-10: so symmetric to 1e-8 of the values.
    assert!((wl - wr).abs() <= 1e-8 * wl.abs(), "slab w {wl} vs {wr}");
    assert!((tl + tr).abs() <= 1e-8 * tl.abs(), "slab θ {tl} vs {tr}");
    // The jump is real: the slab ends tip towards the load (left end slopes down towards +x).
    assert!(tl > 0.0 && tr < 0.0, "θ {tl} {tr}");
    // Rail: one slope at the joint, and by symmetry zero; w_r continuous through the joint
    // (both elements meet at the same DOF; check through rail_point just left and right).
    assert!(u[d.rail_theta].abs() <= 1e-8 * tl.abs());
    let h = 1e-7;
    let (left, right) = (t.rail_point(xj - h).unwrap(), t.rail_point(xj + h).unwrap());
    assert_ne!(left.dofs, right.dofs, "different elements either side");
    let (wa, wb) = (interp(left.n, &left.dofs, &u), interp(right.n, &right.dofs, &u));
    // |w(x ± h) − w(x)| ≤ h |w′| + h²|w″|/2 ≈ 1e-7 · 1e-3: continuity to 1e-9 of w.
    assert!((wa - wb).abs() <= 1e-9 * u[d.rail_w].abs(), "rail w {wa} vs {wb}");

    // A load on the last fastener of the left slab: the slab deflection itself jumps at the
    // joint (only the left slab is pushed down at its end), the rail stays one curve.
    let i = (0..t.n_fasteners())
        .rev()
        .find(|&i| t.fastener_x(i) < xj)
        .unwrap();
    let mut f = vec![0.0; t.n_dof()];
    f[t.station_dofs(t.fastener_station(i)).rail_w] = 70e3;
    let u = solve(t.stiffness(), &f).u;
    println!("fastener next to joint: slab w {:e} / {:e} m", u[d.slab_w], u[rw]);
    // What is tested is the sign of the jump and that it is far above the solve's rounding
    // (~1e-10 relative, see above): 1e-3 of w. (Measured: 4.9 % of w.)
    let jump = u[d.slab_w] - u[rw];
    assert!(
        jump > 1e-3 * u[d.slab_w],
        "left slab end {} vs right {}",
        u[d.slab_w],
        u[rw]
    );
}

#[test]
fn stiffness_and_mass_are_positive_definite() {
    // Long tracks: faer's sparse Cholesky must succeed (it fails on a non-positive pivot).
    let long = [
        crts1_slabs(40, 4),
        crts2_bays(308, 4),
        crts1_slabs(10, 1),
        crts2_bays(100, 1),
    ];
    for t in &long {
        for (what, m) in [("K", t.stiffness()), ("M", t.mass())] {
            assert!(
                to_sparse(m).sp_cholesky(Side::Lower).is_ok(),
                "{what} not positive definite, L = {}",
                t.length_m()
            );
        }
    }
    // A small track (2 unit slabs, n_sub 1: 116 DOFs): every eigenvalue positive, and clearly
    // so: a backward-stable eigensolver errs by ≲ n·ε·λ_max, so demand λ_min > 100·n·ε·λ_max.
    let t = crts1_slabs(2, 1);
    for (what, m) in [("K", t.stiffness()), ("M", t.mass())] {
        let ev = to_dense(m).self_adjoint_eigenvalues(Side::Lower).unwrap();
        let (lo, hi) = (ev[0], *ev.last().unwrap());
        println!("{what}: λ_min {lo:e}, λ_max {hi:e}");
        assert!(
            lo > 100.0 * ev.len() as f64 * EPS * hi,
            "{what}: λ_min {lo:e}, λ_max {hi:e}"
        );
    }
}

#[test]
fn rail_point_reproduces_a_cubic_rail() {
    // Hermite cubics reproduce any cubic: give the rail w = c(x), θ = c′(x) at every station;
    // rail_point must return c, c′, c″ anywhere (half-length elements included).
    let c = |x: f64| 1e-4 * (1.0 + 0.3 * x - 0.05 * x * x + 0.004 * x * x * x);
    let c1 = |x: f64| 1e-4 * (0.3 - 0.1 * x + 0.012 * x * x);
    let c2 = |x: f64| 1e-4 * (-0.1 + 0.024 * x);
    for t in [crts1_slabs(2, 3), crts2_bays(16, 2)] {
        let mut u = vec![0.0; t.n_dof()];
        for (s, &x) in t.stations_x().iter().enumerate() {
            let d = t.station_dofs(s);
            u[d.rail_w] = c(x);
            u[d.rail_theta] = c1(x);
        }
        let l = t.length_m();
        let n = 997;
        for k in 0..=n {
            let x = l * k as f64 / n as f64;
            let p = t.rail_point(x).unwrap();
            // Values ~1e-4, rounding of a 4-term sum with coefficients ≤ 1/l_e: 1e-14 absolute
            // for w, 1e-12 for the derivatives.
            assert!((interp(p.n, &p.dofs, &u) - c(x)).abs() < 1e-14, "w at {x}");
            assert!((interp(p.dn_dx, &p.dofs, &u) - c1(x)).abs() < 1e-12, "w′ at {x}");
            assert!(
                (interp(p.d2n_dx2, &p.dofs, &u) - c2(x)).abs() < 1e-10,
                "w″ at {x}"
            );
        }
        assert!(t.rail_point(-1e-12).is_none() && t.rail_point(l * (1.0 + 1e-12)).is_none());
        // On a station: the element to the right; at x = L: the last element.
        let f = t.rail_point(t.fastener_x(3)).unwrap();
        assert_eq!(f.dofs[0], t.station_dofs(t.fastener_station(3)).rail_w);
        let last = t.rail_point(l).unwrap();
        assert_eq!(last.dofs[2], t.station_dofs(t.n_stations() - 1).rail_w);
    }
}

#[test]
fn observation_fastener_is_nearest_mid_track_larger_x_on_a_tie() {
    let cases: Vec<(TrackParams, f64)> = vec![
        (presets::crts2(), 0.65 * 100.0),
        (presets::crts2(), 0.65 * 101.0),
        (presets::crts2(), 0.65),
        (presets::crts2(), 0.65 * 2.0),
        (presets::crts1(), presets::crts1().period_m() * 39.0),
        (presets::crts1(), presets::crts1().period_m()),
    ];
    for (p, l) in cases {
        let t = Track::new(&p, 2, l).unwrap();
        let mid = t.length_m() / 2.0;
        // Brute force: the smallest distance, ties (within rounding) to the larger x.
        let mut best = 0;
        for i in 1..t.n_fasteners() {
            let (di, db) = ((t.fastener_x(i) - mid).abs(), (t.fastener_x(best) - mid).abs());
            if di <= db + 1e-9 {
                best = i;
            }
        }
        assert_eq!(t.observation_fastener(), best, "L = {l}");
    }
}

//! Local defects (docs/model.md §3, "Local defects") against answers that do not come from the
//! assembly: a broken fastener under a static point load against a dense solve of a rail on the
//! remaining discrete supports; a void of zero length changes no bit; with voids, a broken pad,
//! a soft subgrade (edges off the mesh) and a pad scatter, the static state still carries the
//! four wheel loads through every layer.

use crate::support;

use nalgebra::{DMatrix, DVector};
use railsweep_model::coupled::{CoupledSystem, RunLayout};
use railsweep_model::equilibrium::static_equilibrium;
use railsweep_model::irregularity::{Profile, Ramp, RampedProfile};
use railsweep_model::params::{ContactKind, TrackParams};
use railsweep_model::presets;
use railsweep_model::track::defects::{pad_scatter_factors, Layer};
use railsweep_model::track::{Defect, Track};
use railsweep_model::vehicle::N_VEHICLE_DOF;
use support::*;

const P: f64 = 70e3;
/// Stiffening of CA mortar and subgrade, to make slab and base rigid (as in track_winkler.rs).
const RIGID: f64 = 1e9;

fn rigid_crts2() -> TrackParams {
    let mut p = presets::crts2();
    p.ca_mortar.youngs_modulus_pa *= RIGID;
    p.subgrade.k30_n_per_m3 *= RIGID;
    p
}

/// The rail alone as a free–free Euler beam with nodes at the ends and at every fastener, a
/// spring `k_i` at fastener i, a point load `P` at fastener `load`; dense Cholesky. Between
/// nodes the rail carries no load, so the exact deflection is cubic there and two-node Hermite
/// elements give the exact nodal values: this is the exact discrete-support beam, assembled
/// here from the textbook element matrix, not from the crate.
fn discrete_beam(ei: f64, ls: f64, springs: &[f64], load: usize) -> Vec<f64> {
    let n_f = springs.len();
    // Node positions: 0, (i + ½) l_s, n_f l_s.
    let mut x = vec![0.0];
    x.extend((0..n_f).map(|i| (i as f64 + 0.5) * ls));
    x.push(n_f as f64 * ls);
    let n = 2 * x.len();
    let mut k = DMatrix::<f64>::zeros(n, n);
    for e in 0..x.len() - 1 {
        let l = x[e + 1] - x[e];
        let c = ei / l.powi(3);
        let ke = [
            [12.0, 6.0 * l, -12.0, 6.0 * l],
            [6.0 * l, 4.0 * l * l, -6.0 * l, 2.0 * l * l],
            [-12.0, -6.0 * l, 12.0, -6.0 * l],
            [6.0 * l, 2.0 * l * l, -6.0 * l, 4.0 * l * l],
        ];
        for a in 0..4 {
            for b in 0..4 {
                k[(2 * e + a, 2 * e + b)] += c * ke[a][b];
            }
        }
    }
    for (i, &s) in springs.iter().enumerate() {
        k[(2 * (i + 1), 2 * (i + 1))] += s;
    }
    let mut f = DVector::<f64>::zeros(n);
    f[2 * (load + 1)] = P;
    let u = k.cholesky().expect("positive definite").solve(&f);
    (0..n_f).map(|i| u[2 * (i + 1)]).collect()
}

/// The model's rail deflection at every fastener under `P` at fastener `load`.
fn model_deflection(t: &Track, load: usize) -> Vec<f64> {
    let mut f = vec![0.0; t.n_dof()];
    f[t.station_dofs(t.fastener_station(load)).rail_w] = P;
    let s = solve(t.stiffness(), &f);
    (0..t.n_fasteners())
        .map(|i| s.u[t.station_dofs(t.fastener_station(i)).rail_w])
        .collect()
}

#[test]
fn a_broken_fastener_is_a_beam_with_one_support_missing() {
    let mut p = rigid_crts2();
    let (ei, ls, kp) = (
        p.rail.youngs_modulus_pa * p.rail.second_moment_m4,
        p.fastener_spacing_m,
        p.rail_pad.stiffness_n_per_m,
    );
    let length = 26.0; // 40 bays: β L/2 ≈ 18, the free ends are e^{-18} away
    let intact = Track::new(&p, 4, length).unwrap();
    let n_f = intact.n_fasteners();
    let broken = n_f / 2;
    p.defects = vec![Defect::RailPad {
        fasteners: vec![broken],
        factor: 0.0,
        damping_factor: None,
    }];
    let track = Track::new(&p, 4, length).unwrap();
    assert_eq!(track.pad_stiffness_n_per_m(broken), 0.0);
    let mut springs = vec![kp; n_f];
    let w_intact_ref = discrete_beam(ei, ls, &springs, broken);
    springs[broken] = 0.0;
    let w_ref = discrete_beam(ei, ls, &springs, broken);
    let w = model_deflection(&track, broken);
    let w_intact = model_deflection(&intact, broken);
    let worst = |a: &[f64], b: &[f64]| {
        let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs())) / scale
    };
    let (e_broken, e_intact) = (worst(&w, &w_ref), worst(&w_intact, &w_intact_ref));
    println!(
        "broken fastener {broken}: w = {:.6} mm (dense {:.6} mm), intact {:.6} mm (dense {:.6} mm), ratio {:.4}; \
         worst difference over all fasteners {e_broken:.2e}, intact {e_intact:.2e} of the peak",
        w[broken] * 1e3,
        w_ref[broken] * 1e3,
        w_intact[broken] * 1e3,
        w_intact_ref[broken] * 1e3,
        w[broken] / w_intact[broken]
    );
    // The only difference between the two models is the slab's residual flexibility on the
    // 1e9-fold stiffened layers (track_winkler.rs measures it at ≤ 5e-9 of the rail) and
    // rounding: 1e-7 of the peak at every fastener (measured 1.3e-9 broken, 1.7e-9 intact).
    assert!(e_broken < 1e-7 && e_intact < 1e-7, "{e_broken:e} {e_intact:e}");
    // And the missing support matters: the span doubles and the deflection rises (measured ×1.79).
    assert!(
        w[broken] / w_intact[broken] > 1.3,
        "{}",
        w[broken] / w_intact[broken]
    );
}

#[test]
fn a_void_of_zero_length_and_unit_factors_change_no_bit() {
    for (name, length) in [("crts1", 10.0 * 5.032), ("crts2", 52.0)] {
        let base = presets::track(name).unwrap();
        let t0 = Track::new(&base, 4, length).unwrap();
        let mut p = base.clone();
        p.defects = vec![
            Defect::Layer {
                layer: Layer::CaMortar,
                start_m: 20.3,
                length_m: 0.0,
                factor: 0.0,
                damping_factor: None,
            },
            Defect::Layer {
                layer: Layer::Subgrade,
                start_m: 10.0,
                length_m: 0.0,
                factor: 0.0,
                damping_factor: None,
            },
            Defect::RailPad {
                fasteners: vec![3, 30],
                factor: 1.0,
                damping_factor: None,
            },
        ];
        let t1 = Track::new_seeded(&p, 4, length, 99).unwrap();
        for (a, b, what) in [
            (t0.stiffness(), t1.stiffness(), "K"),
            (t0.damping(), t1.damping(), "C"),
            (t0.mass(), t1.mass(), "M"),
        ] {
            for i in 0..a.n() {
                for j in i.saturating_sub(a.kd())..=i {
                    assert_eq!(
                        a.get(i, j).to_bits(),
                        b.get(i, j).to_bits(),
                        "{name} {what}({i},{j})"
                    );
                }
            }
        }
    }
}

#[test]
fn static_equilibrium_with_defects_carries_the_wheel_loads_through_every_layer() {
    // crh380a on crts1: a mortar void under the front wheel's slab and a broken fastener under
    // the rear wheel, a soft subgrade whose edges fall inside elements, a 25 % pad scatter.
    let v = presets::crh380a();
    let mut tp = presets::crts1();
    let length = 26.0 * 5.032;
    let speed = 300.0 / 3.6;
    let times = RunLayout::default().times(&v, length, speed).unwrap();
    let ls = tp.fastener_spacing_m;
    let rear_fastener = (times.wheel_start_m[3] / ls - 0.5).round() as usize;
    let (void_a, void_b) = (times.wheel_start_m[0] - 1.1, times.wheel_start_m[0] + 0.9);
    let (soft_a, soft_b) = (times.wheel_start_m[2] - 3.03, times.wheel_start_m[2] + 2.71);
    tp.defects = vec![
        Defect::Layer {
            layer: Layer::CaMortar,
            start_m: void_a,
            length_m: void_b - void_a,
            factor: 0.0,
            damping_factor: None,
        },
        Defect::RailPad {
            fasteners: vec![rear_fastener],
            factor: 0.0,
            damping_factor: None,
        },
        Defect::Layer {
            layer: Layer::Subgrade,
            start_m: soft_a,
            length_m: soft_b - soft_a,
            factor: 0.3,
            damping_factor: None,
        },
        Defect::PadScatter { cv: 0.25 },
    ];
    let seed = 1234;
    let track = Track::new_seeded(&tp, 4, length, seed).unwrap();
    let profile = RampedProfile::new(Profile::Smooth, Ramp::new(times.ramp_start_m, 10.0).unwrap()).unwrap();
    let sys = CoupledSystem::new(
        &v,
        track,
        ContactKind::Worn,
        speed,
        times.wheel_start_m.clone().try_into().unwrap(),
        times.window_close_s,
        profile,
    )
    .unwrap();
    let st = static_equilibrium(&sys).unwrap();
    let track = sys.track();
    let u = &st.x[N_VEHICLE_DOF..];
    let props = props(&tp);
    let load = 4.0 * sys.p0_n();
    // Pad factors computed here from the defect list: the scatter's public draw, 0 for the broken.
    let mut fk = pad_scatter_factors(seed, track.n_fasteners(), 0.25);
    fk[rear_fastener] = 0.0;
    let pads: f64 = (0..track.n_fasteners())
        .map(|i| {
            let d = track.station_dofs(track.fastener_station(i));
            props.k_p * fk[i] * (u[d.rail_w] - u[d.slab_w])
        })
        .sum();
    let ca_f = |x: f64| if x > void_a && x < void_b { 0.0 } else { 1.0 };
    let sg_f = |x: f64| if x > soft_a && x < soft_b { 0.3 } else { 1.0 };
    let slab = |e: &ElementDofs| e.slab;
    let base = |e: &ElementDofs| e.base;
    let cuts_ca = [void_a, void_b];
    let mortar = props.k_ca
        * (weighted_integral(track, u, slab, ca_f, &cuts_ca)
            - weighted_integral(track, u, base, ca_f, &cuts_ca));
    let subgrade = props.k_sg * weighted_integral(track, u, base, sg_f, &[soft_a, soft_b]);
    for (name, carried) in [("rail pads", pads), ("CA mortar", mortar), ("subgrade", subgrade)] {
        println!(
            "{name}: {carried:.6} N of {load:.6} N ({:+.2e})",
            carried / load - 1.0
        );
    }
    // Rounding of the banded solve and of the quadrature: 1e-9 of the load (as in
    // coupled_static.rs for the uniform track).
    let loads = LayerLoads {
        pads,
        mortar,
        subgrade,
    };
    assert_layers_carry("crts1 with defects:", &loads, load, 1e-9);
    for (j, p) in st.contact_force_n.iter().enumerate() {
        assert!((p - sys.p0_n()).abs() <= 1e-9 * sys.p0_n(), "wheel {j}: {p}");
    }
}

#[test]
fn defects_outside_the_track_or_needing_a_seed_are_refused() {
    let mut p = presets::crts2();
    p.defects = vec![
        Defect::Layer {
            layer: Layer::CaMortar,
            start_m: 60.0,
            length_m: 2.0,
            factor: 0.0,
            damping_factor: None,
        },
        Defect::RailPad {
            fasteners: vec![80],
            factor: 0.0,
            damping_factor: None,
        },
    ];
    let err = Track::new(&p, 2, 52.0).unwrap_err().to_string();
    assert!(
        err.contains("track.defects[0].length_m = 2") && err.contains("[0, 52] m"),
        "{err}"
    );
    assert!(
        err.contains("track.defects[1].fasteners = 80") && err.contains("0 to 79"),
        "{err}"
    );
    p.defects = vec![Defect::PadScatter { cv: 0.1 }];
    let err = Track::new(&p, 2, 52.0).unwrap_err().to_string();
    assert!(err.contains("track.defects") && err.contains("seed"), "{err}");
    assert!(Track::new_seeded(&p, 2, 52.0, 1).is_ok());
}

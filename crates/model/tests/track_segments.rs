//! Track transitions (docs/model.md §3, "Segments and transitions") against answers that do not
//! come from the segment code: far from the boundary a static load gives each segment's
//! uniform-track deflection; the joint is what the docs say (one rail, a slab joint or a
//! continuous slab, one base); the layers carry the load across a boundary; and a stiffness
//! step made as segments equals, to rounding, the same step made as a defect over
//! `[X_J, L]` when `X_J` is on a slab boundary (the form an independent peer code was checked against, VALIDATION.md §9).

use crate::support;

use railsweep_model::params::TrackParams;
use railsweep_model::presets;
use railsweep_model::track::defects::Layer;
use railsweep_model::track::{hermite, Defect, Segment, Track};
use support::*;

const P: f64 = 70e3;

fn seg(start_m: f64, track: TrackParams) -> Segment {
    Segment { start_m, track }
}

/// Rail, slab and base deflection at every fastener of `t` under `P` on the rail at fastener
/// `load`.
fn static_fields(t: &Track, load: usize) -> (Vec<f64>, [Vec<f64>; 3]) {
    let mut f = vec![0.0; t.n_dof()];
    f[t.station_dofs(t.fastener_station(load)).rail_w] = P;
    let u = solve(t.stiffness(), &f).u;
    let at = |pick: &dyn Fn(railsweep_model::track::StationDofs) -> usize| -> Vec<f64> {
        (0..t.n_fasteners())
            .map(|i| u[pick(t.station_dofs(t.fastener_station(i)))])
            .collect()
    };
    let fields = [at(&|d| d.rail_w), at(&|d| d.slab_w), at(&|d| d.base_w)];
    (u, fields)
}

#[test]
fn far_from_the_joint_each_segment_deflects_as_its_uniform_track() {
    let (c1, c2) = (presets::crts1(), presets::crts2());
    let (n1, n2) = (20usize, 155usize); // 100.64 m of CRTS I, 100.75 m of CRTS II
    let x_j = n1 as f64 * c1.period_m();
    let l = x_j + n2 as f64 * c2.period_m();
    let t = Track::new_segmented(&[seg(0.0, c1.clone()), seg(x_j, c2.clone())], &[], 4, l, 0).unwrap();
    let f1 = 8 * n1; // fasteners of segment 0
    assert_eq!(t.n_fasteners(), f1 + n2);
    assert_eq!(t.segments()[1].first_fastener, f1);
    // Uniform tracks twice as long, loaded at the same fastener relative to the near end.
    let u1 = Track::new(&c1, 4, 2.0 * x_j).unwrap();
    let u2 = Track::new(&c2, 4, 2.0 * n2 as f64 * c2.period_m()).unwrap();
    for (name, load, uniform, load_u, offset) in [
        ("crts1 segment", f1 / 2, &u1, f1 / 2, 0isize),
        ("crts2 segment", f1 + n2 / 2, &u2, n2 / 2, f1 as isize),
    ] {
        let (_, seg_fields) = static_fields(&t, load);
        let (_, uni_fields) = static_fields(uniform, load_u);
        for (layer, (a, b)) in ["rail", "slab", "base"]
            .iter()
            .zip(seg_fields.iter().zip(&uni_fields))
        {
            let peak = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            // Fasteners within 8 m of the load: the joint is 50 m away.
            let mut worst = 0.0f64;
            for (i, b_i) in b.iter().enumerate() {
                let j = i as isize + offset;
                let near = (uniform.fastener_x(i) - uniform.fastener_x(load_u)).abs() <= 8.0;
                if near && j >= 0 && (j as usize) < t.n_fasteners() {
                    worst = worst.max((a[j as usize] - b_i).abs() / peak);
                }
            }
            println!(
                "{name} {layer}: peak {:.6} mm, worst difference {worst:.2e} of it",
                peak * 1e3
            );
            // The base's decay length on the subgrade, 1/β ≈ 1.1 m, puts the joint 45 decay
            // lengths away (e^-45 ≈ 3e-20); what is left is the solve's rounding (~1e-13).
            assert!(worst < 1e-9, "{name} {layer}: {worst:e}");
        }
    }
}

#[test]
fn the_joint_shares_the_rail_and_base_and_cuts_the_slab_unless_both_are_connected() {
    let (c1, c2) = (presets::crts1(), presets::crts2());
    let (p1, p2) = (c1.period_m(), c2.period_m());
    for (n_sub, first, second, x_j, l, cut) in [
        (4, c1.clone(), c2.clone(), 4.0 * p1, 4.0 * p1 + 30.0 * p2, true),
        (3, c2.clone(), c1.clone(), 30.0 * p2, 30.0 * p2 + 4.0 * p1, true),
        (4, c2.clone(), soft_subgrade(&c2), 30.0 * p2, 60.0 * p2, false),
    ] {
        let t = Track::new_segmented(
            &[seg(0.0, first.clone()), seg(x_j, second.clone())],
            &[],
            n_sub,
            l,
            0,
        )
        .unwrap();
        let xs = t.stations_x();
        let b = xs
            .iter()
            .position(|&x| x == x_j)
            .expect("a station on the boundary");
        let d = t.station_dofs(b);
        assert_eq!(d.slab_right_w.is_some(), cut, "slab cut at the boundary: {cut}");
        let els = elements(&t);
        let (left, right) = (&els[b - 1], &els[b]);
        // One rail and one base across: the elements on both sides share the DOFs.
        assert_eq!(left.rail[2..], right.rail[..2]);
        assert_eq!(left.base[2..], right.base[..2]);
        assert_eq!(left.slab[2] == right.slab[0], !cut);
        // Each side's fasteners keep their own spacing, laid from the segment's start.
        let s1 = &t.segments()[1];
        let ls2 = second.fastener_spacing_m;
        for i in 0..3 {
            let x = t.fastener_x(s1.first_fastener + i);
            assert!((x - (x_j + (i as f64 + 0.5) * ls2)).abs() < 1e-9, "{x}");
        }
        let gap = t.fastener_x(s1.first_fastener) - t.fastener_x(s1.first_fastener - 1);
        assert!(
            (gap - 0.5 * (first.fastener_spacing_m + ls2)).abs() < 1e-9,
            "{gap}"
        );
    }
}

fn soft_subgrade(p: &TrackParams) -> TrackParams {
    let mut q = p.clone();
    q.subgrade.k30_n_per_m3 *= 0.3;
    q
}

/// `∫ k(x) w(x) dx` over the elements of `t`, `w` Hermite-interpolated on the beam `beam`
/// picks, `k(x)` the layer stiffness per length of the element's segment (constant on each
/// element: every boundary is a station); five-point Gauss, exact for the cubic `w`.
fn layer_force(
    t: &Track,
    u: &[f64],
    beam: impl Fn(&ElementDofs) -> [usize; 4],
    k: impl Fn(&TrackParams) -> f64,
) -> f64 {
    elements(t)
        .iter()
        .map(|e| {
            let p = &t.segment_at(e.x0 + 0.5 * e.l).params;
            k(p) * e.l * gauss5(|xi| interp(hermite(xi, e.l), &beam(e), u))
        })
        .sum()
}

#[test]
fn the_layers_carry_a_load_on_the_joint_across_both_segments() {
    // CRTS I to CRTS II, the load on the last CRTS I fastener (0.31 m before the boundary) and
    // on the first CRTS II one: pads, mortar and subgrade each carry P in sum, with the
    // properties of each side computed here from the parameters (support::props).
    let (c1, c2) = (presets::crts1(), presets::crts2());
    let x_j = 6.0 * c1.period_m();
    let l = x_j + 50.0 * c2.period_m();
    let t = Track::new_segmented(&[seg(0.0, c1.clone()), seg(x_j, c2.clone())], &[], 4, l, 0).unwrap();
    for load in [47usize, 48] {
        let (u, _) = static_fields(&t, load);
        let pads: f64 = (0..t.n_fasteners())
            .map(|i| {
                let d = t.station_dofs(t.fastener_station(i));
                props(&t.fastener_segment(i).params).k_p * (u[d.rail_w] - u[d.slab_w])
            })
            .sum();
        let mortar = layer_force(&t, &u, |e| e.slab, |p| props(p).k_ca)
            - layer_force(&t, &u, |e| e.base, |p| props(p).k_ca);
        let subgrade = layer_force(&t, &u, |e| e.base, |p| props(p).k_sg);
        for (name, carried) in [("rail pads", pads), ("CA mortar", mortar), ("subgrade", subgrade)] {
            println!(
                "load at fastener {load}: {name} {carried:.6} N ({:+.2e})",
                carried / P - 1.0
            );
            // Rounding of the solve and the quadrature: 1e-9 of the load (as for defects).
            assert!((carried - P).abs() <= 1e-9 * P, "{name}: {carried}");
        }
    }
}

/// The largest `|a_ij − b_ij|` over the band, relative to the largest `|b_ij|`.
fn band_difference(a: &railsweep_integrator::SymBand, b: &railsweep_integrator::SymBand) -> f64 {
    assert_eq!((a.n(), a.kd()), (b.n(), b.kd()));
    let (mut worst, mut scale) = (0.0f64, 0.0f64);
    for i in 0..a.n() {
        for j in i.saturating_sub(a.kd())..=i {
            worst = worst.max((a.get(i, j) - b.get(i, j)).abs());
            scale = scale.max(b.get(i, j).abs());
        }
    }
    worst / scale
}

#[test]
fn a_stiffness_step_as_segments_equals_the_step_as_a_defect_to_the_end() {
    // CRTS II with a 10× softer CA mortar from X_J (a connected slab: the slab runs on), and
    // CRTS I on a subgrade 0.3× as stiff from a slab joint: segments against the uniform track
    // with a defect over [X_J, L] that scales the stiffness alone (damping factor 1).
    let c2 = presets::crts2();
    let mut c2_soft = c2.clone();
    c2_soft.ca_mortar.youngs_modulus_pa *= 0.1;
    let c1 = presets::crts1();
    let c1_soft = soft_subgrade(&c1);
    let cases = [
        (
            "crts2 mortar",
            c2.clone(),
            c2_soft,
            40.0 * c2.period_m(),
            80.0 * c2.period_m(),
            true,
        ),
        (
            "crts1 subgrade",
            c1.clone(),
            c1_soft,
            6.0 * c1.period_m(),
            12.0 * c1.period_m(),
            false,
        ),
    ];
    for (name, base, soft, x_j, l, mortar) in cases {
        let segmented =
            Track::new_segmented(&[seg(0.0, base.clone()), seg(x_j, soft)], &[], 4, l, 0).unwrap();
        let mut with_defect = base.clone();
        let (start_m, length_m) = (x_j, l - x_j);
        with_defect.defects = vec![if mortar {
            Defect::Layer {
                layer: Layer::CaMortar,
                start_m,
                length_m,
                factor: 0.1,
                damping_factor: Some(1.0),
            }
        } else {
            Defect::Layer {
                layer: Layer::Subgrade,
                start_m,
                length_m,
                factor: 0.3,
                damping_factor: Some(1.0),
            }
        }];
        let uniform = Track::new(&with_defect, 4, l).unwrap();
        assert_eq!(segmented.n_dof(), uniform.n_dof(), "{name}");
        for (what, a, b) in [
            ("K", segmented.stiffness(), uniform.stiffness()),
            ("C", segmented.damping(), uniform.damping()),
            ("M", segmented.mass(), uniform.mass()),
        ] {
            let d = band_difference(a, b);
            println!("{name}: {what} differs by {d:.2e} of its largest entry");
            // The stations of the second segment are X_J + m h instead of m h, and the defect
            // adds (f − 1) H_part to H: both rounding, ~1e-15 relative (measured below 1e-14).
            assert!(d < 1e-12, "{name} {what}: {d:e}");
        }
        // The static answer to a load on the first fastener past the joint.
        let load = segmented.segments()[1].first_fastener;
        let (_, a) = static_fields(&segmented, load);
        let (_, b) = static_fields(&uniform, load);
        let peak = b[0].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let worst = a[0]
            .iter()
            .zip(&b[0])
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
            / peak;
        println!("{name}: static rail deflection differs by {worst:.2e} of its peak");
        assert!(worst < 1e-10, "{name}: {worst:e}");
    }
}

#[test]
fn bad_segments_are_refused_with_their_fields() {
    let (c1, c2) = (presets::crts1(), presets::crts2());
    let err = Track::new_segmented(&[seg(0.0, c1.clone()), seg(120.0, c2.clone())], &[], 4, 200.0, 0)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("track.segments[1].start_m = 120") && err.contains("115.736 or 120.768"),
        "{err}"
    );
    let err = Track::new_segmented(
        &[seg(0.0, c1.clone()), seg(120.768, c2.clone())],
        &[],
        4,
        120.9,
        0,
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("track.segments[1].start_m = 120.768") && err.contains("off the track"),
        "{err}"
    );
    let err = Track::new_segmented(
        &[seg(0.0, c1.clone()), seg(120.768, c2.clone())],
        &[],
        4,
        200.0,
        0,
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("layout.track_length_m = 200") && err.contains("last segment"),
        "{err}"
    );
    let d = [Defect::Layer {
        layer: Layer::CaMortar,
        start_m: 190.0,
        length_m: 50.0,
        factor: 0.0,
        damping_factor: None,
    }];
    let err = Track::new_segmented(&[seg(0.0, c1), seg(120.768, c2)], &d, 4, 200.068, 0)
        .unwrap_err()
        .to_string();
    assert!(err.contains("track.defects[0].length_m = 50"), "{err}");
}

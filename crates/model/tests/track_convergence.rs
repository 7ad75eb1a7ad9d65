//! Mesh convergence of the real tracks (crts1, crts2 presets) under a static 70 kN rail load at
//! the observation fastener: the static counterpart of docs/model.md §3 / §9.6.
//!
//! Hermite cubics on a fourth-order equation with smooth coefficients converge at the nodes as
//! O(h⁴) (nodal superconvergence, 2(p − 1) with p = 3); the load and the responses are at
//! nodes, so each halving of l_e should divide the change by ~16 once in the asymptotic range.

use crate::support;

use railsweep_model::params::TrackParams;
use railsweep_model::presets;
use railsweep_model::track::Track;
use support::*;

const P: f64 = 70e3;
const NAMES: [&str; 5] = ["rail w", "slab w", "base w", "CA stress", "subgrade stress"];

/// Rail, slab, base deflection (m), CA mortar and subgrade stress (Pa, docs/model.md §7) at the
/// observation fastener.
fn responses(p: &TrackParams, n_sub: usize, length_m: f64) -> [f64; 5] {
    let t = Track::new(p, n_sub, length_m).unwrap();
    let d = t.station_dofs(t.fastener_station(t.observation_fastener()));
    let mut f = vec![0.0; t.n_dof()];
    f[d.rail_w] = P;
    let s = solve(t.stiffness(), &f);
    assert!(s.refinement < 1e-8, "forward error ~{:e}", s.refinement);
    let u = &s.u;
    // Section values independent of half_section (docs/model.md §3, §7).
    let q = props(p);
    let (bs, bb) = (p.slab.width_m / 2.0, p.base.width_m / 2.0);
    [
        u[d.rail_w],
        u[d.slab_w],
        u[d.base_w],
        q.k_ca * (u[d.slab_w] - u[d.base_w]) / bs,
        q.k_sg * u[d.base_w] / bb,
    ]
}

fn table(name: &str, p: &TrackParams, length_m: f64) -> Vec<[f64; 5]> {
    let levels = [1, 2, 4, 8, 16, 32];
    let rows: Vec<[f64; 5]> = levels.iter().map(|&n| responses(p, n, length_m)).collect();
    println!("{name}, L = {length_m} m");
    for (k, r) in rows.iter().enumerate() {
        println!(
            "  n_sub {:2}: w_r {:.6} mm, w_s {:.6} mm, w_b {:.6} mm, CA {:.3} kPa, subgrade {:.4} kPa",
            levels[k],
            r[0] * 1e3,
            r[1] * 1e3,
            r[2] * 1e3,
            r[3] * 1e-3,
            r[4] * 1e-3
        );
    }
    for q in 0..5 {
        let d: Vec<f64> = rows
            .windows(2)
            .map(|w| (w[1][q] - w[0][q]).abs() / w[1][q].abs())
            .collect();
        let ratios: Vec<String> = d.windows(2).map(|w| format!("{:.1}", w[0] / w[1])).collect();
        println!(
            "  {:>15}: relative changes {} (ratios {})",
            NAMES[q],
            d.iter()
                .map(|x| format!("{x:.1e}"))
                .collect::<Vec<_>>()
                .join(", "),
            ratios.join(", ")
        );
    }
    rows
}

fn check_converging(name: &str, rows: &[[f64; 5]]) {
    for q in 0..5 {
        let d: Vec<f64> = rows.windows(2).map(|w| (w[1][q] - w[0][q]).abs()).collect();
        // n_sub 1 → 2 → 4 → 8 → 16 (→ 32 may hit rounding): every change smaller than the last.
        for k in 1..4 {
            assert!(
                d[k] < d[k - 1],
                "{name} {}: change {k} {:e} ≥ {:e}",
                NAMES[q],
                d[k],
                d[k - 1]
            );
        }
        // Asymptotic O(h⁴): 16 per halving; third order would give 8: demand > 12 for the last
        // change above rounding (4 → 8 against 8 → 16; measured 14.9–23).
        assert!(d[2] / d[3] > 12.0, "{name} {}: ratio {}", NAMES[q], d[2] / d[3]);
    }
}

#[test]
fn crts2_converges_with_n_sub() {
    let p = presets::crts2();
    let rows = table("crts2", &p, 96.0 * p.fastener_spacing_m);
    check_converging("crts2", &rows);
    let fine = rows[5];
    // docs/model.md §3: at n_sub = 1 the CRTS II CA mortar stress is "about half its converged
    // value" (measured 0.53 here, statically); ±0.05 is our reading of "about".
    let r1 = rows[0][3] / fine[3];
    assert!((r1 - 0.5).abs() < 0.05, "CA at n_sub 1: {r1} of converged");
    // docs/model.md §9.6: the CRTS II CA stress needs n_sub = 8 for 0.1 % (static: 0.07 %).
    assert!((rows[3][3] / fine[3] - 1.0).abs() < 1e-3, "CA at n_sub 8");
    // From n_sub = 4, refining moves displacements and subgrade stress < 0.5 % (§9.6).
    for q in [0, 1, 2, 4] {
        assert!((rows[2][q] / rows[3][q] - 1.0).abs() < 5e-3, "{} 4 → 8", NAMES[q]);
    }
}

#[test]
fn crts1_converges_with_n_sub() {
    let p = presets::crts1();
    let rows = table("crts1", &p, 12.0 * p.period_m());
    check_converging("crts1", &rows);
    for q in 0..5 {
        assert!((rows[2][q] / rows[3][q] - 1.0).abs() < 5e-3, "{} 4 → 8", NAMES[q]);
    }
}

#[test]
fn the_track_is_long_enough() {
    // docs/model.md §3: results at the observation section must not change by more than 0.5 % when
    // the track is made longer. The slowest decay is the base on the subgrade,
    // β_b = (k_sg / 4 EI_b)^{1/4} ≈ 0.9 /m, so at 30 m from the ends e^{−27} ≈ 2e-12: demand
    // 1e-9 (rounding of the solve).
    for (p, short) in [
        (presets::crts2(), 96.0 * 0.65),
        (presets::crts1(), 12.0 * presets::crts1().period_m()),
    ] {
        let a = responses(&p, 4, short);
        let b = responses(&p, 4, 2.0 * short);
        for q in 0..5 {
            assert!(
                (a[q] / b[q] - 1.0).abs() < 1e-9,
                "{}: {} vs {}",
                NAMES[q],
                a[q],
                b[q]
            );
        }
    }
}

//! docs/model.md §9.1: a static point load on the rail over closely spaced stiff supports is a
//! Winkler beam, `w0 = P β / (2k)`, `β = (k/(4EI))^{1/4}`, `k = K_p / l_s`, rigid slab.
//!
//! The slab is made rigid by multiplying the CA mortar modulus and the subgrade K30 by
//! [`RIGID`]: the base then barely moves on the subgrade and the slab barely moves on the base.
//! What that leaves is bounded by measuring it: the slab deflection under the loaded fastener,
//! relative to the rail's (the rail's supports sink by at most the largest slab deflection, so
//! the rail deflection changes by no more than that).

use crate::support;

use railsweep_model::params::TrackParams;
use railsweep_model::presets;
use railsweep_model::track::Track;
use support::*;

const P: f64 = 70e3;
const KP: f64 = 6.0e7;
const LS: f64 = 0.625;
/// Stiffening of CA mortar and subgrade (E_ca and K30), to make slab and base rigid.
const RIGID: f64 = 1e9;
/// 64 bays: β L/2 ≈ 28, so the free ends change the deflection by ~e^{-28} ≈ 1e-12.
const LENGTH: f64 = 40.0;

fn winkler_track(ls: f64, kp: f64, rigid: f64) -> TrackParams {
    let mut p = presets::crts2();
    p.fastener_spacing_m = ls;
    p.rail_pad.stiffness_n_per_m = kp;
    p.ca_mortar.youngs_modulus_pa *= rigid;
    p.subgrade.k30_n_per_m3 *= rigid;
    p
}

fn ei() -> f64 {
    let r = presets::crts2().rail;
    r.youngs_modulus_pa * r.second_moment_m4
}

/// Rail deflection at `x` under `P` at `x` (consistent nodal load), and the largest slab
/// deflection relative to it.
fn deflection_at(t: &Track, x: f64) -> (f64, f64) {
    let rp = t.rail_point(x).unwrap();
    let mut f = vec![0.0; t.n_dof()];
    for k in 0..4 {
        f[rp.dofs[k]] += P * rp.n[k];
    }
    let s = solve(t.stiffness(), &f);
    // The refinement step estimates the forward error of the solve; it must be far below the
    // tolerances below (measured ≤ 1e-11 relative).
    assert!(s.refinement < 1e-8, "solve forward error ~{:e}", s.refinement);
    let w = interp(rp.n, &rp.dofs, &s.u);
    let slab = (0..t.n_stations())
        .map(|i| s.u[t.station_dofs(i).slab_w].abs())
        .fold(0.0, f64::max);
    (w, slab / w)
}

#[test]
fn closed_form_gives_the_quoted_0_503_mm() {
    let w0 = winkler_w0(P, KP / LS, ei());
    println!("w0 = {:.6} mm", w0 * 1e3);
    // docs/model.md §9.1 quotes three digits: within half a unit of the last, 0.0005 mm.
    assert!((w0 * 1e3 - 0.503).abs() <= 0.0005, "w0 = {} mm", w0 * 1e3);
}

#[test]
fn rigid_slab_track_is_a_winkler_beam_within_one_percent() {
    let w0 = winkler_w0(P, KP / LS, ei());
    for n_sub in [2, 4] {
        let t = Track::new(&winkler_track(LS, KP, RIGID), n_sub, LENGTH).unwrap();
        let xf = t.fastener_x(t.observation_fastener());
        let (w_f, slab_f) = deflection_at(&t, xf);
        let (w_m, slab_m) = deflection_at(&t, xf + LS / 2.0);
        println!(
            "n_sub {n_sub}: load on a fastener {:.6} mm ({:+.3} %), midway {:.6} mm ({:+.3} %), w0 {:.6} mm; slab/rail {slab_f:.1e}, {slab_m:.1e}",
            w_f * 1e3,
            (w_f / w0 - 1.0) * 100.0,
            w_m * 1e3,
            (w_m / w0 - 1.0) * 100.0,
            w0 * 1e3
        );
        // The rigid-slab idealisation: the slab moves less than 1e-6 of the rail, so it shifts
        // the comparison by < 1e-4 %, far inside the 1 % below (measured ≤ 5e-9).
        assert!(
            slab_f < 1e-6 && slab_m < 1e-6,
            "slab not rigid: {slab_f:e} {slab_m:e}"
        );
        // docs/model.md §9.1: within 1 % of the closed form, over a fastener and midway between two
        // (the discrete supports make these the extremes of the deflection under a moving load).
        assert!((w_f / w0 - 1.0).abs() < 0.01, "over a fastener: {w_f} vs {w0}");
        assert!((w_m / w0 - 1.0).abs() < 0.01, "midway: {w_m} vs {w0}");
    }
    // The same with 1000× softer layers moves the result by about the slab's share (then
    // ~2e-6): this confirms the bound above rather than assuming it.
    let soft = Track::new(&winkler_track(LS, KP, RIGID * 1e-3), 2, LENGTH).unwrap();
    let hard = Track::new(&winkler_track(LS, KP, RIGID), 2, LENGTH).unwrap();
    let x = hard.fastener_x(hard.observation_fastener());
    let ((ws, slab_soft), (wh, _)) = (deflection_at(&soft, x), deflection_at(&hard, x));
    println!(
        "layers ×1e6: {:.9} mm, ×1e9: {:.9} mm, slab/rail at ×1e6 {slab_soft:.1e}",
        ws * 1e3,
        wh * 1e3
    );
    assert!((ws / wh - 1.0).abs() <= 2.0 * slab_soft, "{ws} vs {wh}");
}

#[test]
fn refining_the_supports_tends_to_the_closed_form() {
    // l_s → 0 with K_p/l_s fixed: the pads' sum Σ K_p w(x_j) tends to ∫ k w dx. The deflection
    // line is smooth except for a jump of w‴ under the load, so by Euler–Maclaurin the error
    // of that midpoint sum is O(l_s⁴): each halving should divide the error by ~16. Second
    // order would give 4; demand > 12 (measured 16.4–20.0).
    let w0 = winkler_w0(P, KP / LS, ei());
    let mut prev: Option<(f64, f64)> = None;
    for level in 0..4 {
        let r = (1u32 << level) as f64;
        let (ls, kp) = (LS / r, KP / r);
        let t = Track::new(&winkler_track(ls, kp, RIGID), 2, LENGTH).unwrap();
        let xf = t.fastener_x(t.observation_fastener());
        let ef = deflection_at(&t, xf).0 / w0 - 1.0;
        let em = deflection_at(&t, xf + ls / 2.0).0 / w0 - 1.0;
        println!("l_s = {ls:.6} m, K_p = {kp:.3e} N/m: error over a fastener {ef:+.3e}, midway {em:+.3e}");
        if let Some((pf, pm)) = prev {
            println!("    ratios {:.2}, {:.2}", pf / ef, pm / em);
            assert!(
                pf.abs() / ef.abs() > 12.0 && pm.abs() / em.abs() > 12.0,
                "not O(l_s⁴)"
            );
        }
        prev = Some((ef, em));
    }
    // At l_s/8 the discrete track is the Winkler beam to 1e-5 (measured 9.4e-7, 1.9e-6).
    let (ef, em) = prev.unwrap();
    assert!(ef.abs() < 1e-5 && em.abs() < 1e-5, "{ef} {em}");
}

#[test]
fn n_sub_refinement_converges_at_third_order_off_the_nodes() {
    // With the slab rigid and the pads at nodes, the exact rail deflection is cubic between
    // supports and loads, so Hermite elements give exact nodal values, and a load on a node is
    // exact for every n_sub (checked below to 1e-7). A load at x_f + l_s/3 lies inside an
    // element for every n_sub = 2^k; the exact solution has a kink of w‴ (P/EI) there, so the
    // cubic between the exact end values misses it by the clamped-beam deflection
    //     e = P ξ³ (1 − ξ)³ h³ / (3 EI),  h = l_s / n_sub, ξ = the load's position in it,
    // which halves by exactly 8 per halving of h (ξ alternates 1/3, 2/3: same ξ³(1 − ξ)³).
    let ei = ei();
    let mut rows = Vec::new();
    for n_sub in [1usize, 2, 4, 8] {
        let t = Track::new(&winkler_track(LS, KP, RIGID), n_sub, LENGTH).unwrap();
        let xf = t.fastener_x(t.observation_fastener());
        let (w, _) = deflection_at(&t, xf + LS / 3.0);
        let (w_node, _) = deflection_at(&t, xf);
        let h = LS / n_sub as f64;
        let xi = ((n_sub as f64 / 3.0).fract() * 3.0).round() / 3.0;
        let e = P * xi.powi(3) * (1.0 - xi).powi(3) * h.powi(3) / (3.0 * ei);
        rows.push((n_sub, w, w_node, e));
    }
    let w_exact = rows[3].1 + rows[3].3;
    for (i, &(n_sub, w, w_node, e)) in rows.iter().enumerate() {
        print!(
            "n_sub {n_sub}: w(x_f + l_s/3) = {:.9} mm, closed-form shortfall {:.3e} mm, w(x_f) = {:.9} mm",
            w * 1e3,
            e * 1e3,
            w_node * 1e3
        );
        if i >= 1 {
            print!("; change {:.3e} mm", (w - rows[i - 1].1) * 1e3);
        }
        if i >= 2 {
            let ratio = (rows[i - 1].1 - rows[i - 2].1) / (w - rows[i - 1].1);
            print!(", ratio {ratio:.4}");
            // Exactly 8 but for the slab's flexibility (≤ 5e-9 of w ≈ 3e-12 m against changes
            // ≥ 1.3e-7 m) and rounding: 1e-3.
            assert!((ratio - 8.0).abs() < 1e-3, "ratio {ratio}");
        }
        println!();
        // FE + shortfall is the same exact value for every n_sub (to the slab's 1e-8 share).
        assert!(
            ((w + e) / w_exact - 1.0).abs() < 1e-7,
            "n_sub {n_sub}: {} vs {w_exact}",
            w + e
        );
        assert!(
            (w_node / rows[0].2 - 1.0).abs() < 1e-7,
            "node load changes with n_sub"
        );
    }
    // docs/model.md §3: at n_sub = 1 the rail deflection midway between fasteners is "about 2.5 %
    // low". Midway is inside the element at n_sub = 1 and a node from n_sub = 2 on: the
    // shortfall is P l_s³ / (192 EI) (ξ = ½), checked to 1e-6 of w.
    let t1 = Track::new(&winkler_track(LS, KP, RIGID), 1, LENGTH).unwrap();
    let t2 = Track::new(&winkler_track(LS, KP, RIGID), 2, LENGTH).unwrap();
    let x = t1.fastener_x(t1.observation_fastener()) + LS / 2.0;
    let (w1, w2) = (deflection_at(&t1, x).0, deflection_at(&t2, x).0);
    let e = P * LS.powi(3) / (192.0 * ei);
    println!(
        "midway: n_sub 1 {:.6} mm, n_sub 2 {:.6} mm: {:+.2} %",
        w1 * 1e3,
        w2 * 1e3,
        (w1 / w2 - 1.0) * 100.0
    );
    assert!((w2 - w1 - e).abs() < 1e-6 * w2, "shortfall {} vs {e}", w2 - w1);
}

//! A mass on a one-sided Hertz spring `P = (g/G)^{3/2}` (g > 0, else 0): static compression, the
//! contact duration of an elastic impact (Johnson, Contact Mechanics, 1985, §11.4), loss of
//! contact and landing, Newton's iteration counts, and Newmark and Zhai against each other.
use crate::common;

use common::{crossing, hertz_mass, simulate, simulate_with, Law, Method, Run, METHODS};
use railsweep_integrator::{Newmark, NewtonOptions, StopReason, Zhai, ZhaiOptions};

const EPS: f64 = f64::EPSILON;
const MASS: f64 = 1000.0;
const G_ACC: f64 = 9.81;

/// docs/model.md §4, worn (LM) tread, R = 0.43 m: `G = 3.86e-8 R^−0.115` (m/N^{2/3}).
fn g_const() -> f64 {
    3.86e-8 * 0.43_f64.powf(-0.115)
}

/// `P = k g^{3/2}` with `k = G^{−3/2}`.
fn k_hertz() -> f64 {
    g_const().powf(-1.5)
}

/// `dP/dg = 1.5 k √g`.
fn stiffness(g: f64) -> f64 {
    1.5 * k_hertz() * g.max(0.0).sqrt()
}

/// Composite Simpson on [a, b] with `n` (even) intervals.
fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    let h = (b - a) / n as f64;
    let mut s = f(a) + f(b);
    for i in 1..n {
        s += f(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    s * h / 3.0
}

/// The impact constant `c` of `t_c = c · g_max / v0` (Johnson §11.4, eq. 11.24: "2.94").
///
/// Energy: `½ m v² = ½ m v0² − (2/5) k g^{5/2}`, so `g_max = (5 m v0² / (4k))^{2/5}` and
/// `t_c = 2 ∫_0^{g_max} dg / v = 2 (g_max / v0) ∫_0^1 du / √(1 − u^{5/2})`. With `u = 1 − s²` the
/// integrand `2s / √(1 − (1 − s²)^{5/2})` is smooth at s = 0 (→ 2/√2.5).
fn impact_constant() -> f64 {
    let f = |s: f64| {
        if s == 0.0 {
            2.0 / 2.5_f64.sqrt()
        } else {
            2.0 * s / (1.0 - (1.0 - s * s).powf(2.5)).sqrt()
        }
    };
    2.0 * simpson(f, 0.0, 1.0, 20_000)
}

#[test]
fn impact_constant_matches_johnson_and_the_beta_function() {
    let c = impact_constant();
    // Closed form: 2 · (2/5) B(2/5, 1/2) = (4/5) Γ(2/5) Γ(1/2) / Γ(9/10) = 2.9432751843…
    // (Γ values to 16 digits). Simpson's error here is ≈ h^{3.5} with h = 5e-5 (the (1−s²)^{5/2}
    // term at s = 1 limits the smoothness): < 1e-12.
    assert!((c - 2.943_275_184_324_7).abs() < 1e-10, "c = {c}");
    // Johnson prints 2.94.
    assert!((c - 2.94).abs() < 0.005);
}

/// Static compression `G F^{2/3}` (docs/model.md §4) reached from first touch under a constant force,
/// with a dashpot of ζ = 0.3 (of the linearised contact, `k_H = 1.5 F^{1/3}/G`).
#[test]
fn static_compression_under_a_constant_force() {
    let f: f64 = 68.7e3;
    let k_h = 1.5 * f.powf(1.0 / 3.0) / g_const();
    let omega = (k_h / MASS).sqrt(); // ≈ 1.2e3 rad/s
    let sys = hertz_mass(MASS, 2.0 * 0.3 * MASS * omega, g_const(), f);
    let g_static = g_const() * f.powf(2.0 / 3.0);
    assert!(
        (g_static - 0.071e-3).abs() < 0.0005e-3,
        "docs/model.md §4: 0.071 mm at 68.7 kN"
    );
    let (dt, steps) = (1e-5, 20_000);
    for method in METHODS {
        let run = simulate_with(method, &sys, dt, &[0.0], &[0.0], steps, 1000, f);
        assert_eq!(run.report.stop, StopReason::Completed);
        let last = run.times.len() - 1;
        let (x, p) = (run.x(last)[0], run.force(last)[0]);
        // The transient decays as e^{−ζωt} = e^{−0.3 · 1.2e3 · 0.2} ≈ e^{−72}: gone. What is left:
        // - rounding: a step moves x ≈ g_s by dt² a, so forces are resolved only to about
        //   ε m g_s / dt² (Newmark's right-hand side carries 4 m x / dt²): 4 · 4 ε m g_s/(dt² F)
        //   ≈ 3.6e-11 of F;
        // - Newmark's Newton tolerance (1e-12 F in `common::stepper`): every accepted step has
        //   |P_applied − P(g)| ≤ tol, a force perturbation to which the damped oscillator responds
        //   by at most coth(πζ / (2√(1−ζ²))) tol = 2.19 tol (the L1 norm of its impulse response
        //   times k), so |P(g) − F| ≤ 2.19 tol and |P_applied − F| ≤ 3.19 tol.
        let rounding = 16.0 * EPS * MASS * g_static / (dt * dt * f);
        let newton = if method == Method::Newmark { 1e-12 } else { 0.0 };
        let tol_p = rounding + 3.19 * newton;
        let tol_g = 2.0 / 3.0 * (rounding + 2.19 * newton); // g = G P^{2/3}
        eprintln!(
            "{method:?}: static x rel {:.1e} (tol {tol_g:.1e}), P rel {:.1e} (tol {tol_p:.1e})",
            (x - g_static) / g_static,
            (p - f) / f
        );
        assert!((x - g_static).abs() <= tol_g * g_static, "{method:?}: x = {x:e}");
        assert!((p - f).abs() <= tol_p * f, "{method:?}: P = {p:e}");
    }
    let mut nm = Newmark::new(&sys, dt, NewtonOptions::with_force_scale(f)).unwrap();
    simulate(&sys, &mut nm, &[0.0], &[0.0], steps, 1000);
    let stats = nm.newton_stats();
    eprintln!("static: Newton {stats:?}");
    assert!(stats.max_iterations <= 3, "{stats:?}");
}

/// Where the gap first crosses zero downwards after row `from`, by linear interpolation.
fn exit_time(run: &Run, from: usize) -> Option<(usize, f64)> {
    (from + 1..run.times.len())
        .find(|&r| run.gap(r - 1)[0] > 0.0 && run.gap(r)[0] <= 0.0)
        .map(|r| {
            (
                r,
                crossing(run.times[r - 1], run.gap(r - 1)[0], run.times[r], run.gap(r)[0]),
            )
        })
}

/// Where the gap first crosses zero upwards (a landing) after row `from`.
fn landing_time(run: &Run, from: usize) -> Option<(usize, f64)> {
    (from + 1..run.times.len())
        .find(|&r| run.gap(r - 1)[0] <= 0.0 && run.gap(r)[0] > 0.0)
        .map(|r| {
            (
                r,
                crossing(run.times[r - 1], run.gap(r - 1)[0], run.times[r], run.gap(r)[0]),
            )
        })
}

/// Bound of Newmark's energy error over contact phases, from the exact energy identity of the
/// average-acceleration step, `ΔE = ΔU − ½ (P_n + P_{n+1}) Δg`: the trapezoidal error of the work.
/// - A step inside the contact errs by `Δg³ P″(ξ)/12` with `|Δg| ≤ v_max dt`; summed over a
///   monotone traverse from 0 to a turning gap g_top, `Σ |Δg| P″ → ∫ P″ dg = P′(g_top)`
///   (leading order), so each traverse adds ≤ `(v_max dt)² P′(g_top) / 12`.
/// - A step that straddles g = 0 (lift-off or landing) from g_a ∈ (0, v_max dt] errs by
///   `|½ P(g_a) (g_a − g_b) − (2/5) k g_a^{5/2}| ≤ (1/10) k (v_max dt)^{5/2}`.
fn energy_error_bound(dt: f64, v_max: f64, traverses: &[f64], straddles: usize) -> f64 {
    let inside: f64 = traverses.iter().map(|&g| stiffness(g)).sum::<f64>() * (v_max * dt).powi(2) / 12.0;
    inside + straddles as f64 * 0.1 * k_hertz() * (v_max * dt).powf(2.5)
}

/// An elastic Hertz impact: the mass meets the spring at `v0` with no other force, stays in
/// contact for `t_c = c (5m/(4k))^{2/5} v0^{−1/5}` and leaves at `−v0`.
///
/// Tolerances: a second-order method run at frequency ω makes a relative period error of
/// `(ω dt)²/12` (Newmark: longer) or `(ω dt)²/24` (central differences: shorter) to leading
/// order; the contact's frequency never exceeds `ω_peak = √(P′(g_max)/m)`, so those with ω_peak
/// bound the error of `t_c` (the exit is found by linear interpolation, whose error vanishes
/// to first order because g̈ = 0 where P = 0). Newmark's energy error is the trapezoidal error
/// of the work, [`energy_error_bound`]; the rebound speed is then within `δE / (m v0²)` of v0.
/// (Loading and unloading cancel most of it here; the bound assumes no cancellation.)
#[test]
fn hertz_impact_contact_duration() {
    let sys = hertz_mass(MASS, 0.0, g_const(), 0.0);
    let v0 = 0.5;
    let k = k_hertz();
    let g_max = (5.0 * MASS * v0 * v0 / (4.0 * k)).powf(0.4);
    let t_c = impact_constant() * g_max / v0;
    let omega_peak = (stiffness(g_max) / MASS).sqrt();
    let p_max = k * g_max.powf(1.5);
    eprintln!("impact: g_max {g_max:.4e} m, t_c {t_c:.6e} s, ω_peak {omega_peak:.1} rad/s");
    for method in METHODS {
        let mut errors = Vec::new();
        for n_per_contact in [200_usize, 400, 800, 1600] {
            let dt = t_c / n_per_contact as f64;
            let steps = n_per_contact * 5 / 4;
            let run = simulate_with(method, &sys, dt, &[0.0], &[v0], steps, 1, p_max);
            assert_eq!(run.report.stop, StopReason::Completed);
            let (_, t_exit) = exit_time(&run, 0).expect("the mass must leave the spring");
            let err = (t_exit - t_c) / t_c;
            let phase = (omega_peak * dt).powi(2);
            match method {
                Method::Newmark => {
                    assert!(
                        err >= 0.0 && err <= phase / 12.0,
                        "Newmark: t_c error {err:e} vs {:e}",
                        phase / 12.0
                    );
                    let v_out = run.final_state.v[0];
                    let e_v = (v_out + v0).abs() / v0;
                    let tol = energy_error_bound(dt, v0, &[g_max, g_max], 1) / (MASS * v0 * v0);
                    assert!(e_v <= tol, "Newmark: rebound error {e_v:e} vs {tol:e}");
                }
                Method::Zhai => {
                    assert!(
                        err <= 0.0 && -err <= phase / 24.0,
                        "Zhai: t_c error {err:e} vs {:e}",
                        phase / 24.0
                    );
                }
            }
            // No force once the gap is open: the one-sided law must give exactly zero.
            for r in 0..run.times.len() {
                if run.gap(r)[0] <= 0.0 {
                    assert_eq!(run.force(r)[0], 0.0, "{method:?}: force with an open gap");
                }
            }
            errors.push(err.abs());
        }
        let orders: Vec<f64> = errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
        eprintln!("{method:?}: t_c errors {errors:?}, orders {orders:?}");
        for p in orders {
            assert!((1.9..=2.1).contains(&p), "{method:?}: order {p}");
        }
    }
    // Newton on one coupling, predictor = previous force: ≤ 3 iterations to 1e-10 P_max.
    let dt = t_c / 800.0;
    let mut nm = Newmark::new(&sys, dt, NewtonOptions::with_force_scale(p_max)).unwrap();
    simulate(&sys, &mut nm, &[0.0], &[v0], 1000, 1);
    let stats = nm.newton_stats();
    eprintln!(
        "impact: Newton {stats:?}, mean {:.2}",
        stats.total_iterations as f64 / stats.steps as f64
    );
    assert!(stats.max_iterations <= 3, "{stats:?}");

    // At a coarse step (ω_peak dt ≈ 1, five steps per contact) Newton has real work to do but
    // must still converge (the residual is monotone and concave in ΔP for a convex P, so Newton
    // converges from any start): the run completes.
    let mut nm = Newmark::new(&sys, t_c / 4.0, NewtonOptions::with_force_scale(p_max)).unwrap();
    let run = simulate(&sys, &mut nm, &[0.0], &[v0], 8, 1);
    assert_eq!(run.report.stop, StopReason::Completed);
    eprintln!("impact at 4 steps per contact: Newton {:?}", nm.newton_stats());
}

/// Newmark and Zhai on the same impact at the same dt: their phase errors have opposite signs
/// and sizes ≤ (ω_peak dt)²/12 and /24 of the elapsed time, so at time t the gaps differ by at
/// most `|ġ| t (ω_peak dt)²/8` with |ġ| ≤ v0, plus the amplitude errors (each ≤ (2/5) of the
/// relative energy error, ≤ (ω_peak dt)²/3, of g_max).
#[test]
fn newmark_and_zhai_agree_on_an_impact() {
    let sys = hertz_mass(MASS, 0.0, g_const(), 0.0);
    let v0 = 0.5;
    let k = k_hertz();
    let g_max = (5.0 * MASS * v0 * v0 / (4.0 * k)).powf(0.4);
    let t_c = impact_constant() * g_max / v0;
    let omega_peak = (stiffness(g_max) / MASS).sqrt();
    let dt = t_c / 800.0;
    let steps = 800;
    let p_max = k * g_max.powf(1.5);
    let nm = simulate_with(Method::Newmark, &sys, dt, &[0.0], &[v0], steps, 1, p_max);
    let zh = simulate_with(Method::Zhai, &sys, dt, &[0.0], &[v0], steps, 1, p_max);
    let phase = (omega_peak * dt).powi(2);
    let mut worst = 0.0_f64;
    for r in 0..=steps {
        let t = nm.times[r];
        assert!((t - zh.times[r]).abs() <= 2.0 * EPS * t);
        let d = (nm.gap(r)[0] - zh.gap(r)[0]).abs();
        let tol = v0 * t * phase / 8.0 + 2.0 * 0.4 * phase / 3.0 * g_max;
        assert!(d <= tol, "step {r}: gaps differ by {d:e}, bound {tol:e}");
        worst = worst.max(d / g_max);
    }
    eprintln!("Newmark vs Zhai on the impact: worst gap difference {worst:.1e} of g_max");
}

/// The time to go from compression `g_s` to 0 moving up at speed `u0` at `g_s` under gravity:
/// `∫_0^{g_s} dg / v(g)` with `½ m v² = ½ m u0² + U(g_s) − U(g) − F (g_s − g)`, `U = (2/5) k g^{5/2}`.
fn time_to_lift_off(u0: f64, g_s: f64, f: f64) -> f64 {
    let k = k_hertz();
    let u = |g: f64| 0.4 * k * g.powf(2.5);
    let v = |g: f64| (u0 * u0 + 2.0 / MASS * (u(g_s) - u(g) - f * (g_s - g))).sqrt();
    simpson(|g| 1.0 / v(g), 0.0, g_s, 20_000)
}

/// A mass resting on the Hertz spring under gravity is thrown up at 0.1 m/s, loses contact, flies,
/// lands, bounces and flies again (no damping).
///
/// Oracles: in flight the force is exactly zero and the motion ballistic, so a flight lasts
/// `2u/g` with `½ m u² = ½ m u0² − (3/5) F g_s` (energy at g = 0; `U(g_s) = (2/5) F g_s`); the
/// first lift-off happens at [`time_to_lift_off`]. Tolerances: Newmark's energy error is at most
/// [`energy_error_bound`] (`v_max = u0`, the speed at the static point), which changes the speed
/// at g = 0 by `δu = δE/(m u)` and a flight by `2 δu / g`; the crossings found by linear interpolation of a parabola are off by
/// `≤ g dt²/(8u)` each. The lift-off time errs by ≤ `(ω_s dt)²/12` of itself (phase, ω_s² =
/// P′(g_s)/m the stiffest point of that phase).
#[test]
fn coupling_loses_contact_and_lands_again() {
    let f = MASS * G_ACC;
    let g_s = g_const() * f.powf(2.0 / 3.0);
    let u0 = 0.1;
    let u = (u0 * u0 - 1.2 * G_ACC * g_s).sqrt();
    let flight = 2.0 * u / G_ACC;
    // Deepest compression after landing at u: (2/5) k g^{5/2} − F g = ½ m u² (bisection).
    let k = k_hertz();
    let (mut lo, mut hi): (f64, f64) = (0.0, 1e-2);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if 0.4 * k * mid.powf(2.5) - f * mid < 0.5 * MASS * u * u {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let g_max = lo;
    let sys = hertz_mass(MASS, 0.0, g_const(), f);
    let dt = 1e-5;
    let steps = 5000; // two bounces: flights of 0.02 s, contacts of ≈ 3 ms
    let flight_tol = |de: f64| 2.0 * de / (MASS * u) / G_ACC + 2.0 * G_ACC * dt * dt / (8.0 * u);

    for method in METHODS {
        let run = simulate_with(method, &sys, dt, &[g_s], &[-u0], steps, 1, f);
        assert_eq!(run.report.stop, StopReason::Completed);
        let (r1, lift1) = exit_time(&run, 0).expect("first lift-off");
        let (r2, land1) = landing_time(&run, r1).expect("first landing");
        let (r3, lift2) = exit_time(&run, r2).expect("second lift-off");
        let (_, land2) = landing_time(&run, r3).expect("second landing");
        for r in 0..run.times.len() {
            if run.gap(r)[0] <= 0.0 {
                assert_eq!(run.force(r)[0], 0.0, "{method:?}: force in flight at row {r}");
            }
        }
        let (t1, t2) = (land1 - lift1, land2 - lift2);
        eprintln!(
            "{method:?}: lift-off {lift1:.6e} (exact {:.6e}), flights {t1:.9e}, {t2:.9e} (exact {flight:.9e})",
            time_to_lift_off(u0, g_s, f)
        );
        if method == Method::Newmark {
            let t_lift = time_to_lift_off(u0, g_s, f);
            let tol = t_lift * (stiffness(g_s) / MASS) * dt * dt / 12.0 + G_ACC * dt * dt / (8.0 * u);
            assert!(
                (lift1 - t_lift).abs() <= tol,
                "lift-off at {lift1:e}, exact {t_lift:e}"
            );
            // First flight: one traverse g_s → 0 and the lift-off step; second: that, then
            // 0 → g_max → 0 with a landing and a lift-off.
            let e1 = energy_error_bound(dt, u0, &[g_s], 1);
            let e2 = energy_error_bound(dt, u0, &[g_s, g_max, g_max], 3);
            eprintln!(
                "flight errors {:.3e}, {:.3e}; bounds {:.3e}, {:.3e}",
                t1 - flight,
                t2 - flight,
                flight_tol(e1),
                flight_tol(e2)
            );
            assert!(
                (t1 - flight).abs() <= flight_tol(e1),
                "first flight {t1:e} vs {flight:e}, tol {:e}",
                flight_tol(e1)
            );
            assert!(
                (t2 - flight).abs() <= flight_tol(e2),
                "second flight {t2:e} vs {flight:e}, tol {:e}",
                flight_tol(e2)
            );
        }
    }

    // Zhai has no energy identity; its flights are checked by convergence: for an error
    // C dt^p with p ≥ 1, the error at dt/2 is at most |T(dt) − T(dt/2)| (for p = 2, a third).
    let zhai_flight = |dt: f64| {
        let s0 = common::initial_state(&sys, &[g_s], &[-u0]);
        let mut z = Zhai::new(&sys, dt, &s0, ZhaiOptions::default()).unwrap();
        let run = simulate(&sys, &mut z, &[g_s], &[-u0], (0.03 / dt) as usize, 1);
        let (r1, lift1) = exit_time(&run, 0).unwrap();
        let (_, land1) = landing_time(&run, r1).unwrap();
        land1 - lift1
    };
    let (coarse, fine) = (zhai_flight(2e-5), zhai_flight(1e-5));
    assert!(
        (fine - flight).abs() <= (coarse - fine).abs(),
        "Zhai flight {fine:e} (dt/2), {coarse:e} (dt), exact {flight:e}"
    );

    let mut nm = Newmark::new(&sys, dt, NewtonOptions::with_force_scale(f)).unwrap();
    simulate(&sys, &mut nm, &[g_s], &[-u0], steps, 100);
    let stats = nm.newton_stats();
    eprintln!("bounce: Newton {stats:?}");
    assert!(stats.max_iterations <= 3, "{stats:?}");
}

/// A discontinuous law (P jumps from 0 to p0 at g = 0) under a force between the two values has
/// no solution at contact: Newton must report it, with the coupling and residual, and leave the
/// state at the last accepted step.
#[test]
fn newton_failure_is_reported_not_accepted() {
    // With the compliance C = dt²/(4m) = 2.5e-10 of the step, the gap is g* > 0 with P = 0 and
    // g* − C p0 < 0 with P = p0 whenever 0 < g* < C p0 = 0.025: at the first touch (g* ≈ v dt
    // ≈ 1.4e-5) neither force is consistent.
    let mut sys = hertz_mass(MASS, 0.0, g_const(), 5.0);
    let p0 = 1e8;
    sys.couplings[0].law = Law::Step { p0 };
    let opts = NewtonOptions {
        rel_tol: 1e-10,
        max_iter: 6,
        force_scale: p0,
    };
    let dt = 1e-3;
    let mut nm = Newmark::new(&sys, dt, opts).unwrap();
    let run = simulate(&sys, &mut nm, &[-1e-4], &[0.0], 1000, 1);
    match run.report.stop {
        StopReason::CouplingNotConverged {
            t,
            coupling,
            residual,
            iterations,
        } => {
            assert_eq!(coupling, 0);
            assert_eq!(iterations, 6);
            assert!(residual > 1e-10 * p0);
            // The refused step is not in the state: it ends one step before `t`.
            let last = run.final_state.t;
            assert!(
                (t - dt - last).abs() <= 4.0 * EPS * t,
                "state at {last}, failure at {t}"
            );
            assert_eq!(run.report.steps, run.times.len() - 1);
        }
        other => panic!("expected CouplingNotConverged, got {other:?}"),
    }
}

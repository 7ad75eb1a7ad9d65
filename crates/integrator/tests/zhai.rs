//! Zhai's method: central differences at ψ = φ = 1/2, its stability limit on both sides, and the
//! stability check of `Zhai::new` against exact highest frequencies.
use crate::common;

use common::{chain, chain_omega_max, initial_state, simulate, Coupling, Law, Oscillator, Path};
use faer::{Mat, Side};
use railsweep_integrator::{BandCholesky, IntegratorError, StopReason, SymBand, System, Zhai, ZhaiOptions};

const EPS: f64 = f64::EPSILON;

fn unit_oscillator() -> Oscillator {
    // ω = 1, so Ω = ω dt = dt.
    Oscillator {
        m: 1.0,
        c: 0.0,
        k: 1.0,
        f0: 0.0,
        f1: 0.0,
        omega_f: 0.0,
    }
}

/// On an undamped system, eliminating V from Zhai's (1/2, 1/2) updates gives exactly
/// `x_{n+1} = 2 x_n − x_{n−1} + dt² a_n` for n ≥ 1 (after the Taylor first step). Checked on a
/// chain with a consistent (banded) mass and a constant force, DOF by DOF, to rounding.
#[test]
fn zhai_half_half_is_central_differences() {
    let n = 12;
    let mut sys = chain(n, 1.5, 400.0, true);
    sys.f0[3] = 2.0;
    let x0: Vec<f64> = (0..n).map(|i| 0.01 * (i as f64 * 0.7).sin()).collect();
    let v0: Vec<f64> = (0..n).map(|i| 0.05 * (i as f64 * 1.3).cos()).collect();
    let dt = 0.8 * Zhai::stable_dt(&sys, &initial_state(&sys, &x0, &v0), &ZhaiOptions::default()).unwrap();
    let mut zhai = Zhai::new(&sys, dt, &initial_state(&sys, &x0, &v0), ZhaiOptions::default()).unwrap();
    let steps = 3000;
    let run = simulate(&sys, &mut zhai, &x0, &v0, steps, 1);
    assert_eq!(run.report.stop, StopReason::Completed);
    // Scale of the terms: s = max over the run of |x| + |v| dt + |a| dt².
    let mut s = 0.0_f64;
    for r in 0..=steps {
        for i in 0..n {
            s = s.max(run.x(r)[i].abs() + run.v(r)[i].abs() * dt + run.a(r)[i].abs() * dt * dt);
        }
    }
    let mut worst = 0.0_f64;
    for r in 1..steps {
        for i in 0..n {
            let cd = 2.0 * run.x(r)[i] - run.x(r - 1)[i] + dt * dt * run.a(r)[i];
            let d = (run.x(r + 1)[i] - cd).abs();
            // The identity is algebraic, so only the rounding of this step's X and V updates
            // (≤ 4 + 3 operations on terms ≤ s) and of the check itself (4 operations) remain:
            // ≤ 11 ε s; 16 ε s leaves a margin for the factor 2 in 2 x_n.
            assert!(d <= 16.0 * EPS * s, "step {r}, DOF {i}: {d:e} (scale {s:e})");
            worst = worst.max(d / s);
        }
    }
    eprintln!("central-difference identity: worst deviation {worst:.1e} of the scale");
}

/// Above Ω = 2 central differences are unstable: with x0 = 1, v0 = 0 the discrete solution is
/// `x_n = (−1)ⁿ cosh(n μ)`, `cosh μ = Ω²/2 − 1` (roots of z² − (2 − Ω²) z + 1 real, negative).
/// At Ω = 2.05 it grows by e^μ = 1.56 a step until it overflows, and the driver must say so.
#[test]
fn diverges_past_omega_dt_two() {
    let o = unit_oscillator();
    let sys = o.system();
    let dt = 2.05;
    // The check refuses this dt: at ψ = φ = 1/2 its limit is 0.95 · 2 / ω = 1.9.
    let err = Zhai::new(
        &sys,
        dt,
        &initial_state(&sys, &[1.0], &[0.0]),
        ZhaiOptions::default(),
    )
    .unwrap_err();
    let IntegratorError::UnstableTimeStep {
        dt: d,
        dt_max,
        omega_max,
        damping_rate_max,
    } = err
    else {
        panic!("expected UnstableTimeStep, got {err:?}");
    };
    assert_eq!(d, dt);
    // 1 DOF: the power iteration is exact at once, ω_max = 1 to rounding.
    assert!((omega_max - 1.0).abs() <= 4.0 * EPS);
    assert!((dt_max - 1.9).abs() <= 4.0 * EPS);
    assert_eq!(damping_rate_max, 0.0);
    assert!(err.to_string().contains(&format!("{dt_max:e}")), "message: {err}");

    let mut zhai = Zhai::new_unchecked(&sys, dt, ZhaiOptions::default()).unwrap();
    let run = simulate(&sys, &mut zhai, &[1.0], &[0.0], 40, 1);
    let mu = (dt * dt / 2.0 - 1.0).acosh();
    for r in 0..=40 {
        let exact = if r % 2 == 0 { 1.0 } else { -1.0 } * (r as f64 * mu).cosh();
        // Relative rounding: ≲ 8 ε per step, carried with gain ≤ 1 relative to the growing mode.
        let tol = 8.0 * EPS * (r + 1) as f64 * exact.abs();
        assert!(
            (run.x(r)[0] - exact).abs() <= tol,
            "step {r}: {} vs {exact}",
            run.x(r)[0]
        );
    }
    // Overflow after ≈ ln(1.8e308)/μ ≈ 1600 steps: the run ends with NonFinite, never Completed.
    let run = simulate(&sys, &mut zhai, &[1.0], &[0.0], 5000, 100);
    match run.report.stop {
        StopReason::NonFinite { t, dof } => {
            assert_eq!(dof, 0);
            let steps = (t / dt).round() as usize;
            assert_eq!(steps, run.report.steps + 1);
            assert!((1500..1700).contains(&steps), "overflow after {steps} steps");
        }
        other => panic!("expected NonFinite, got {other:?}"),
    }
}

/// At Ω = 1.95 the discrete solution from x0 = 1, v0 = 0 is exactly `x_n = cos(nθ)`,
/// `cos θ = 1 − Ω²/2`: bounded by 1 for all n.
#[test]
fn stays_bounded_at_omega_dt_one_point_nine_five() {
    let o = unit_oscillator();
    let sys = o.system();
    let dt = 1.95;
    let opts = ZhaiOptions {
        dt_safety: 1.0,
        ..ZhaiOptions::default()
    };
    // With no safety margin the limit is 2/ω = 2: accepted.
    let mut zhai = Zhai::new(&sys, dt, &initial_state(&sys, &[1.0], &[0.0]), opts).unwrap();
    let steps = 100_000;
    let run = simulate(&sys, &mut zhai, &[1.0], &[0.0], steps, 1);
    assert_eq!(run.report.stop, StopReason::Completed);
    let theta = (1.0 - dt * dt / 2.0).acos();
    let mut max = 0.0_f64;
    for r in 0..=steps {
        let x = run.x(r)[0];
        // Rounding: 8 ε a step, gain ≤ 1/sin θ (sin θ = 0.43), plus the reference's phase r θ ε.
        let tol = EPS * (r + 1) as f64 * (8.0 / theta.sin() + theta);
        assert!((x - (r as f64 * theta).cos()).abs() <= tol, "step {r}: {x}");
        max = max.max(x.abs());
    }
    // Bounded by 1 up to the accumulated rounding (≤ 1e5 · 2.5e-15 ≈ 3e-10).
    assert!(
        max <= 1.0 + EPS * steps as f64 * (8.0 / theta.sin() + theta),
        "max {max}"
    );
    assert!(max >= 0.999, "the amplitude must not decay: max {max}");
}

/// For ψ = φ ≥ 1/2 the derived limit is Ω_c = √(2/ψ) (module docs of `zhai`): bounded just below,
/// growing just above. ψ = φ = 0.75: Ω_c = 1.633.
#[test]
fn limit_for_other_psi_phi() {
    let sys = unit_oscillator().system();
    let opts = ZhaiOptions {
        psi: 0.75,
        phi: 0.75,
        dt_safety: 1.0,
    };
    let omega_c = opts.critical_omega_dt().unwrap();
    assert!((omega_c - (2.0_f64 / 0.75).sqrt()).abs() <= 2.0 * EPS);
    let s0 = initial_state(&sys, &[1.0], &[0.0]);
    assert!(Zhai::new(&sys, 1.01 * omega_c, &s0, opts).is_err());
    for (factor, bounded) in [(0.99, true), (1.01, false)] {
        let mut zhai = Zhai::new_unchecked(&sys, factor * omega_c, opts).unwrap();
        let run = simulate(&sys, &mut zhai, &[1.0], &[0.0], 3000, 1);
        let last = run.x(3000)[0].abs();
        if bounded {
            // Below the limit every root is inside the unit disc (ψ > 1/2 dissipates).
            assert!(last <= 1.0, "Ω = {factor} Ω_c: |x| = {last}");
        } else {
            // Above it the root beyond −1 grows by ≥ 1.0 + O(1e-2) a step: ≫ 1 after 3000 steps.
            assert!(last > 1e6 || !last.is_finite(), "Ω = {factor} Ω_c: |x| = {last}");
        }
    }
    // ψ ≠ φ: no closed-form limit, so the checked constructor refuses, the unchecked one builds.
    let odd = ZhaiOptions {
        psi: 0.5,
        phi: 0.6,
        dt_safety: 0.95,
    };
    assert!(matches!(
        Zhai::new(&sys, 0.1, &s0, odd),
        Err(IntegratorError::InvalidParameter { .. })
    ));
    assert!(Zhai::new_unchecked(&sys, 0.1, odd).is_ok());
}

/// The power-iteration estimate against exact highest frequencies.
#[test]
fn omega_max_estimate_matches_exact_values() {
    // (1) Lumped fixed–fixed chain, exact ω_max = 2 √(k/m) sin(nπ/(2(n+1))). The stopping rule
    // (relative increment 1e-8, twice) leaves at most √(1e-8/(2e))/2 ≈ 2.2e-5 relative in ω for
    // the worst spectrum (zhai::POWER_REL_TOL docs), and the Rayleigh quotient is a lower bound.
    for n in [1, 2, 10, 60] {
        let (m, k) = (2.0, 5e3);
        let sys = chain(n, m, k, false);
        let s0 = initial_state(&sys, &vec![0.0; n], &vec![0.0; n]);
        let opts = ZhaiOptions {
            dt_safety: 1.0,
            ..ZhaiOptions::default()
        };
        let omega = 2.0 / Zhai::stable_dt(&sys, &s0, &opts).unwrap();
        let exact = chain_omega_max(n, m, k);
        let rel = (omega - exact) / exact;
        eprintln!("chain n = {n}: ω_max estimate {omega:.9e}, exact {exact:.9e}, rel {rel:.1e}");
        assert!(rel <= 1e-14, "n {n}: estimate above the exact value by {rel:e}");
        assert!(rel >= -2.2e-5, "n {n}: estimate low by {rel:e}");
    }

    // (2) Consistent mass and a stiff Hertz coupling at one node, compressed at the initial
    // state: ω_max of M⁻¹ (K + P′ b bᵀ) from faer's dense symmetric eigenvalues of
    // L⁻¹ (K + P′ b bᵀ) L⁻ᵀ, M = L Lᵀ.
    let n = 30;
    let mut sys = chain(n, 2.0, 5e3, true);
    let g_const = 1e-3;
    sys.couplings.push(Coupling {
        law: Law::Hertz { g_const },
        path: Path::Fixed {
            dofs: vec![n - 1],
            coeffs: vec![1.0],
            offset: -0.5,
        },
    });
    let mut s0 = initial_state(&sys, &vec![0.0; n], &vec![0.0; n]);
    s0.x[n - 1] = 0.2; // gap 0.7, P′ = 1.5 √(0.7/G)/G ≈ 4e4: stiffer than the chain's springs
    let kp = sys.coupling_force(0, 0.7).1;
    let mut kd = Mat::from_fn(n, n, |i, j| sys.k.get(i, j));
    kd[(n - 1, n - 1)] += kp;
    let exact = largest_generalised_eigenvalue(&sys.m, &kd).sqrt();
    let opts = ZhaiOptions {
        dt_safety: 1.0,
        ..ZhaiOptions::default()
    };
    let omega = 2.0 / Zhai::stable_dt(&sys, &s0, &opts).unwrap();
    let rel = (omega - exact) / exact;
    eprintln!("consistent chain + Hertz: ω_max estimate {omega:.9e}, exact {exact:.9e}, rel {rel:.1e}");
    // The dense reference is accurate to ≈ n ε κ(L)² relative; same bounds as above.
    assert!((-2.2e-5..=1e-12).contains(&rel), "relative deviation {rel:e}");

    // (3) The check: just above the estimated limit refused, naming it; just below accepted.
    let dt_max = Zhai::stable_dt(&sys, &s0, &ZhaiOptions::default()).unwrap();
    match Zhai::new(&sys, 1.001 * dt_max, &s0, ZhaiOptions::default()) {
        Err(e @ IntegratorError::UnstableTimeStep { .. }) => {
            let IntegratorError::UnstableTimeStep { dt_max: named, .. } = e else {
                unreachable!()
            };
            assert_eq!(named, dt_max);
            assert!(
                e.to_string()
                    .contains(&format!("largest stable dt is {dt_max:e}")),
                "{e}"
            );
        }
        other => panic!("expected UnstableTimeStep, got {other:?}"),
    }
    let zhai = Zhai::new(&sys, 0.999 * dt_max, &s0, ZhaiOptions::default()).unwrap();
    assert_eq!(zhai.stability_limit().unwrap().dt_max, dt_max);
}

/// The largest eigenvalue of `M⁻¹ A` (A dense symmetric) from faer's dense symmetric eigenvalues
/// of `L⁻¹ A L⁻ᵀ`, `M = L Lᵀ`; accurate to about `n ε κ(L)²` relative.
fn largest_generalised_eigenvalue(m: &SymBand, a: &Mat<f64>) -> f64 {
    let n = m.n();
    let lchol = BandCholesky::factor(m).unwrap();
    // L⁻¹, column by column with dense forward substitution.
    let mut linv = Mat::<f64>::zeros(n, n);
    for c in 0..n {
        for i in 0..n {
            let mut s = if i == c { 1.0 } else { 0.0 };
            for j in 0..i {
                s -= lchol.l(i, j) * linv[(j, c)];
            }
            linv[(i, c)] = s / lchol.l(i, i);
        }
    }
    let b = &linv * a * linv.transpose();
    b.self_adjoint_eigenvalues(Side::Lower).unwrap()[n - 1]
}

/// Damping lowers the explicit limit (module docs of `zhai`): on `ẍ + α ẋ + ω² x = 0` the
/// stepper itself stays bounded just below `dt_c(ω, α)` and grows without bound just above it,
/// for ψ = φ = 1/2, 3/4 and 1 and damping from none to a pure damper (ω = 0).
#[test]
fn the_damped_limit_is_where_the_stepper_starts_to_grow() {
    for psi in [0.5, 0.75, 1.0] {
        let opts = ZhaiOptions {
            psi,
            phi: psi,
            ..ZhaiOptions::default()
        };
        for (k, c) in [
            (1.0, 0.0),
            (1.0, 0.05),
            (1.0, 0.3),
            (1.0, 1.0),
            (1.0, 3.0),
            (1.0, 20.0),
            (0.0, 1.0),
        ] {
            let o = Oscillator {
                m: 1.0,
                c,
                k,
                f0: 0.0,
                f1: 0.0,
                omega_f: 0.0,
            };
            let sys = o.system();
            let dt_c = opts.critical_dt(k.sqrt(), c);
            if c == 0.0 {
                let undamped = opts.critical_omega_dt().unwrap();
                assert!(
                    (dt_c - undamped).abs() <= 4.0 * EPS * undamped,
                    "ψ {psi}: {dt_c} vs {undamped}"
                );
            }
            // (peak over the first 1000 steps, peak over the last 100 of 20 000), of |x| and |v| dt.
            let peaks = |dt: f64| {
                let mut zhai = Zhai::new_unchecked(&sys, dt, opts).unwrap();
                let run = simulate(&sys, &mut zhai, &[1.0], &[1.0], 20_000, 1);
                let peak = |rows: &[Vec<f64>]| {
                    rows.iter().fold(0.0_f64, |m, r| {
                        let p = r[0].abs().max(r[1].abs() * dt);
                        if p.is_finite() {
                            m.max(p)
                        } else {
                            f64::INFINITY
                        }
                    })
                };
                let late = if run.rows.len() < 20_001 {
                    f64::INFINITY
                } else {
                    peak(&run.rows[run.rows.len() - 100..])
                };
                (peak(&run.rows[..1000.min(run.rows.len())]), late)
            };
            // Below: no growth (the late peak at most the early one; the undamped case is
            // neutral, measured equal to 1e-3). Above: the root through −1 grows without bound
            // (by at least 1.9e8 here; below, the damped cases decay to 1e-12 or less).
            let ((early, late), (_, above)) = (peaks(0.999 * dt_c), peaks(1.001 * dt_c));
            eprintln!(
                "ψ {psi}, ω² {k}, α {c}: dt_c {dt_c:.6e}; below: early {early:.3e}, late {late:.3e}; above {above:.2e}"
            );
            assert!(
                late <= 1.01 * early,
                "ψ {psi}, α {c}: grew from {early:e} to {late:e} below dt_c"
            );
            assert!(above >= 1e5, "ψ {psi}, α {c}: only {above:e} above dt_c");
        }
    }
}

/// The check accounts for damping: on a damped oscillator `Zhai::new` reports α_max = c/m and
/// accepts exactly `dt_safety · dt_c(ω, α)`, below the undamped `dt_safety · 2/ω`.
#[test]
fn the_check_includes_the_damping_rate() {
    let o = Oscillator {
        m: 2.0,
        c: 0.6,
        k: 8.0,
        f0: 0.0,
        f1: 0.0,
        omega_f: 0.0,
    };
    let sys = o.system();
    let s0 = initial_state(&sys, &[0.0], &[0.0]);
    let opts = ZhaiOptions::default();
    let dt_max = Zhai::stable_dt(&sys, &s0, &opts).unwrap();
    let zhai = Zhai::new(&sys, dt_max, &s0, opts).unwrap();
    let limit = zhai.stability_limit().unwrap();
    // One DOF: both power iterations are exact at once.
    assert!((limit.omega_max - 2.0).abs() <= 4.0 * EPS * 2.0, "{limit:?}");
    assert!(
        (limit.damping_rate_max - 0.3).abs() <= 4.0 * EPS * 0.3,
        "{limit:?}"
    );
    let expected = 0.95 * 4.0 / (2.0 * 0.3 + (4.0 * 0.09 + 4.0 * 4.0_f64).sqrt());
    assert!(
        (dt_max - expected).abs() <= 8.0 * EPS * expected,
        "{dt_max} vs {expected}"
    );
    assert!(dt_max < 0.95 * 2.0 / 2.0);
    match Zhai::new(&sys, 1.001 * dt_max, &s0, opts) {
        Err(e @ IntegratorError::UnstableTimeStep { .. }) => {
            assert!(e.to_string().contains("largest damping rate"), "{e}")
        }
        other => panic!("expected UnstableTimeStep, got {other:?}"),
    }
}

/// The damping rate α_max of `M⁻¹ C` that the check uses, against the dense generalised
/// eigenvalue, on the case that made it necessary: a consistent mass with a damping
/// `c_ii = α(x) M_ii` on the diagonal only (a moving window's absorbing layer, docs/model.md §7),
/// whose largest rate exceeds the largest α(x) because the alternating motion has far less mass
/// than the diagonal says.
#[test]
fn damping_rate_estimate_matches_the_dense_eigenvalue() {
    let n = 40;
    let mut sys = chain(n, 2.0, 5e3, true);
    let alpha_end = 5000.0;
    let mut c = SymBand::zeros(n, 0);
    for i in n / 2..n {
        let depth = (i - n / 2) as f64 / (n / 2) as f64;
        c.add(i, i, alpha_end * depth * depth * sys.m.get(i, i));
    }
    sys.c = c;
    let s0 = initial_state(&sys, &vec![0.0; n], &vec![0.0; n]);
    let zhai = Zhai::new(&sys, 1e-9, &s0, ZhaiOptions::default()).unwrap();
    let limit = zhai.stability_limit().unwrap();
    let exact = largest_generalised_eigenvalue(&sys.m, &Mat::from_fn(n, n, |i, j| sys.c.get(i, j)));
    let rel = (limit.damping_rate_max - exact) / exact;
    eprintln!(
        "diagonal damping on a consistent mass: α_max {:.9e}, exact {exact:.9e} (max α(x) {alpha_end}), rel {rel:.1e}",
        limit.damping_rate_max
    );
    // The Rayleigh quotient is a lower bound; the stopping rule leaves at most 4e-5 in λ.
    assert!((-4e-5..=1e-12).contains(&rel), "relative deviation {rel:e}");
    // Measured 6720 1/s against the largest α(x) of 5000 1/s.
    assert!(exact > 1.2 * alpha_end, "{exact}");
    // And the limit is the damped one of docs/model.md §6 at these two estimates.
    let expected = 0.95 * ZhaiOptions::default().critical_dt(limit.omega_max, limit.damping_rate_max);
    assert_eq!(limit.dt_max, expected);
}

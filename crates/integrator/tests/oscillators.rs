//! Both steppers on 1-DOF and 2-DOF oscillators: the exact discrete solution of each method, and
//! second-order convergence to the closed-form continuous solution.
use crate::common;

use common::{simulate_with, Method, Oscillator, TwoDof, METHODS};
use railsweep_integrator::StopReason;

const EPS: f64 = f64::EPSILON;

fn undamped() -> Oscillator {
    let w = 2.0 * std::f64::consts::PI;
    Oscillator {
        m: 2.0,
        c: 0.0,
        k: 2.0 * w * w,
        f0: 1.5,
        f1: 0.0,
        omega_f: 0.0,
    }
}

fn damped_forced() -> Oscillator {
    let o = undamped();
    Oscillator {
        c: 2.0 * 0.1 * o.m * o.omega(), // ζ = 0.1
        f0: 0.5,
        f1: 2.0,
        omega_f: 3.7,
        ..o
    }
}

fn two_dof(damped: bool) -> TwoDof {
    TwoDof {
        m: [[2.0, 0.5], [0.5, 1.0]],
        k: [[300.0, -100.0], [-100.0, 100.0]],
        alpha: if damped { 0.3 } else { 0.0 },
        beta: if damped { 2e-3 } else { 0.0 },
    }
}

/// On `m ẍ + k x = f0` each method has an exact discrete solution (u = x − f0/k, Ω = ω dt):
/// - Newmark (β = 1/4, γ = 1/2) is the trapezoidal rule on (x, v), whose amplification is the
///   Cayley transform of ωJ: a rotation of (u, v/ω) by θ = 2 atan(Ω/2), so
///   `u_n = u0 cos nθ + (v0/ω) sin nθ`;
/// - Zhai (1/2, 1/2) is central differences after a Taylor first step
///   `x1 = x0 + v0 dt + a0 dt²/2`: `u_n = u0 cos nθ + B sin nθ`, `cos θ = 1 − Ω²/2`,
///   `B sin θ = x1 − x_s − u0 cos θ = v0 dt`.
///
/// Both are compared to rounding.
#[test]
fn each_method_equals_its_exact_discrete_solution() {
    let o = undamped();
    let sys = o.system();
    let (x0, v0) = (0.3, -1.0);
    let w = o.omega();
    let xs = o.f0 / o.k;
    let u0 = x0 - xs;
    for method in METHODS {
        for omega_dt in [0.05, 0.7, 1.9] {
            let dt = omega_dt / w;
            let n = 4000;
            let run = simulate_with(method, &sys, dt, &[x0], &[v0], n, 1, 1.0);
            assert_eq!(run.report.stop, StopReason::Completed);
            let (theta, b) = match method {
                Method::Newmark => (2.0 * (omega_dt / 2.0).atan(), v0 / w),
                Method::Zhai => {
                    let th = (1.0 - omega_dt * omega_dt / 2.0).acos();
                    (th, v0 * dt / th.sin())
                }
            };
            let amp = (u0 * u0 + b * b).sqrt() + xs.abs();
            let mut worst = 0.0_f64;
            for r in 0..=n {
                let nth = r as f64 * theta;
                let exact = xs + u0 * nth.cos() + b * nth.sin();
                let err = (run.x(r)[0] - exact).abs();
                // Rounding: each step adds ≲ 8 ε·amp (a handful of operations on terms ≤ amp);
                // the recurrence carries a local error with gain ≤ 1 (Newmark: a rotation) or
                // ≤ 1/sin θ (central differences: Green's function sin(kθ)/sin θ), so after r
                // steps ≤ 8 r ε amp / sin θ; the reference's phase nθ carries r θ ε more.
                let tol = amp * EPS * r.max(1) as f64 * (8.0 / theta.sin() + theta);
                assert!(
                    err <= tol,
                    "{method:?} Ω = {omega_dt}: step {r}: error {err:e} above {tol:e}"
                );
                worst = worst.max(err / amp);
            }
            eprintln!("{method:?} Ω = {omega_dt}: max relative deviation {worst:.1e} over {n} steps");
        }
    }
}

/// `log2` of successive error ratios as dt halves; the error is the largest deviation from the
/// closed form over the common coarse grid (every 2^k-th step at dt/2^k).
fn observed_orders(
    method: Method,
    sys: &common::TestSystem,
    x0: &[f64],
    v0: &[f64],
    dt0: f64,
    t_end: f64,
    exact: &dyn Fn(f64) -> Vec<f64>,
) -> (Vec<f64>, Vec<f64>) {
    let n0 = (t_end / dt0).round() as usize;
    let mut errors = Vec::new();
    for k in 0..5 {
        let f = 1usize << k;
        let run = simulate_with(method, sys, dt0 / f as f64, x0, v0, n0 * f, f, 1.0);
        assert_eq!(run.report.stop, StopReason::Completed);
        let mut e = 0.0_f64;
        for (r, &t) in run.times.iter().enumerate() {
            let ex = exact(t);
            for (xi, ei) in run.x(r).iter().zip(&ex) {
                e = e.max((xi - ei).abs());
            }
        }
        errors.push(e);
    }
    let orders = errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect();
    (errors, orders)
}

#[test]
fn second_order_convergence_to_the_closed_form() {
    let one_dof = [
        ("1-DOF undamped", undamped()),
        ("1-DOF damped, forced", damped_forced()),
    ];
    for method in METHODS {
        for (name, o) in one_dof {
            let (x0, v0) = (0.3, -1.0);
            let exact = |t: f64| vec![o.exact(x0, v0, t)];
            // ω dt0 = 0.063: far inside the asymptotic range, 4 halvings stay far above rounding.
            let (errors, orders) = observed_orders(method, &o.system(), &[x0], &[v0], 0.01, 3.0, &exact);
            eprintln!("{method:?} {name}: errors {errors:?}, orders {orders:.3?}");
            // Second order: e ∝ dt² (1 + O(dt²)); the O(dt²) correction is < 1e-3 at ω dt ≤ 0.063,
            // so each observed order is 2 ± 0.01; 1.9–2.1 is the acceptance band (docs/model.md §9.4).
            for p in orders {
                assert!((1.9..=2.1).contains(&p), "{method:?} {name}: order {p}");
            }
        }
        for damped in [false, true] {
            let td = two_dof(damped);
            let (x0, v0) = ([0.01, -0.02], [0.3, 0.1]);
            let exact = |t: f64| td.exact(x0, v0, t).to_vec();
            // ω_max = 17.5: ω_max dt0 = 0.087.
            let (errors, orders) = observed_orders(method, &td.system(), &x0, &v0, 0.005, 3.0, &exact);
            eprintln!("{method:?} 2-DOF damped {damped}: errors {errors:?}, orders {orders:.3?}");
            for p in orders {
                assert!(
                    (1.9..=2.1).contains(&p),
                    "{method:?} 2-DOF damped {damped}: order {p}"
                );
            }
        }
    }
}

/// The oracles themselves: each closed form satisfies `M ẍ + C ẋ + K x = f(t)` (by central
/// differences of step h) and the initial values.
///
/// Truncation of the differences: `h²/12 |x⁗| + (h²/6) |x‴| ≤ (h²/12) ω⁴ A + (h²/6) ω³ A` for a
/// response of amplitude ≤ A in frequencies ≤ ω; rounding of the second difference `4 ε A / h²`.
/// The residual bound is those times the largest matrix entries.
#[test]
fn closed_forms_solve_their_equations() {
    let h = 1e-4;
    let bound = |mass: f64, damp: f64, omega: f64, amp: f64| {
        mass * (h * h / 12.0 * omega.powi(4) * amp + 4.0 * EPS * amp / (h * h))
            + damp * h * h / 6.0 * omega.powi(3) * amp
    };

    let o = damped_forced();
    let (x0, v0) = (0.3, -1.0);
    let x = |t: f64| o.exact(x0, v0, t);
    assert!((x(0.0) - x0).abs() <= 4.0 * EPS);
    assert!(((x(h) - x(-h)) / (2.0 * h) - v0).abs() <= 1e-6); // O(h²) ω³ A
                                                              // Amplitude ≤ f0/k + f1/|k − mΩ²|·(resonance-free) + |x0| + |v0|/ω_d + the particular
                                                              // solution's own share of the initial values (again ≤ f1/|k − mΩ²|).
    let xp = o.f1 / (o.k - o.m * o.omega_f.powi(2)).abs();
    let amp = o.f0 / o.k + 2.0 * xp + x0.abs() + v0.abs() / (0.99 * o.omega());
    let omega = o.omega().max(o.omega_f);
    for t in [0.01, 0.37, 1.9] {
        let (xm, x1, xq) = (x(t - h), x(t), x(t + h));
        let (vel, acc) = ((xq - xm) / (2.0 * h), (xq - 2.0 * x1 + xm) / (h * h));
        let f = o.f0 + o.f1 * (o.omega_f * t).sin();
        let r = o.m * acc + o.c * vel + o.k * x1 - f;
        let tol = bound(o.m, o.c, omega, amp);
        assert!(r.abs() <= tol, "1-DOF residual {r:e} at t = {t} above {tol:e}");
    }

    let td = two_dof(true);
    let (x0, v0) = ([0.01, -0.02], [0.3, 0.1]);
    let x = |t: f64| td.exact(x0, v0, t);
    let s0 = x(0.0);
    assert!((s0[0] - x0[0]).abs() <= 4.0 * EPS && (s0[1] - x0[1]).abs() <= 4.0 * EPS);
    let (m, k) = (td.m, td.k);
    let c = |i: usize, j: usize| td.alpha * m[i][j] + td.beta * k[i][j];
    // Each mode's amplitude ≤ |x0| + |v0|/ω_min in the M-norm sense; 2 modes, |φ| ≤ 1 scaled:
    // A ≤ 2 (|x0|∞ + |v0|∞ / ω_min) with ω_min = 6.1.
    let amp = 2.0 * (0.02 + 0.3 / 6.1);
    for t in [h, 0.37, 1.9] {
        let (xm, x1, xq) = (x(t - h), x(t), x(t + h));
        for i in 0..2 {
            let r: f64 = (0..2)
                .map(|j| {
                    let vel = (xq[j] - xm[j]) / (2.0 * h);
                    let acc = (xq[j] - 2.0 * x1[j] + xm[j]) / (h * h);
                    m[i][j] * acc + c(i, j) * vel + k[i][j] * x1[j]
                })
                .sum();
            let tol = 2.0 * bound(2.0, c(0, 0).abs(), td.omega_max(), amp);
            assert!(
                r.abs() <= tol,
                "2-DOF residual {r:e} at t = {t}, row {i}, above {tol:e}"
            );
        }
    }
}

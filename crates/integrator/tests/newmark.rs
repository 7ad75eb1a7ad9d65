//! Newmark: energy conservation, and the compliance/Newton path against a dense reference that
//! puts linear couplings straight into the matrix.
use crate::common;

use common::{chain, energy, initial_state, simulate, Coupling, Law, Path, TestSystem};
use faer::linalg::solvers::Solve;
use faer::{Mat, Side};
use railsweep_integrator::{IntegratorError, Newmark, NewtonOptions, Stepper, StopReason, SymBand, System};

const EPS: f64 = f64::EPSILON;

fn options(force_scale: f64) -> NewtonOptions {
    NewtonOptions {
        rel_tol: 1e-12,
        max_iter: 10,
        force_scale,
    }
}

/// The trapezoidal rule conserves `½ vᵀMv + ½ xᵀKx` exactly on an undamped linear system
/// (its amplification is a Cayley transform, orthogonal in the energy norm), so only rounding
/// changes the energy: a random walk of ≈ c ε per step, √N · c ε ≈ 140 · 10 · 2.2e-16 ≈ 3e-13 over
/// N = 2e4 steps, inside the 1e-12 this test requires. Checked with and without a linear coupling
/// spring (whose potential ½ k g² then joins the energy).
#[test]
fn energy_is_conserved_on_an_undamped_linear_system() {
    let n = 40;
    for with_coupling in [false, true] {
        let mut sys = chain(n, 1.0, 1e4, true);
        let k_c = 3e4;
        if with_coupling {
            sys.couplings.push(Coupling {
                law: Law::Linear { k: k_c },
                path: Path::Fixed {
                    dofs: vec![7, 8],
                    coeffs: vec![0.4, 0.6],
                    offset: 0.0,
                },
            });
        }
        let x0: Vec<f64> = (0..n).map(|i| 0.01 * ((i * i) as f64 * 0.37).sin()).collect();
        let v0: Vec<f64> = (0..n).map(|i| 0.2 * (i as f64 * 2.1).cos()).collect();
        // ω_max of the consistent chain is √(12 k/m) ≈ 346: take ω_max dt = 0.5. The lowest
        // mode (≈ π/(n+1) √(k/m) ≈ 7.7 rad/s) then has a period of ≈ 570 steps, so 2e4 steps
        // are ≈ 35 of its periods and ≈ 1600 of the highest mode's.
        let dt = 0.5 / 346.0;
        let steps = 20_000;
        let mut nm = Newmark::new(&sys, dt, options(1.0)).unwrap();
        let run = simulate(&sys, &mut nm, &x0, &v0, steps, 10);
        assert_eq!(run.report.stop, StopReason::Completed);
        let total = |r: usize| {
            let g = if with_coupling { run.gap(r)[0] } else { 0.0 };
            energy(&sys, run.x(r), run.v(r)) + 0.5 * k_c * g * g
        };
        let e0 = total(0);
        let drift = (0..run.times.len()).fold(0.0_f64, |m, r| m.max((total(r) - e0).abs() / e0));
        eprintln!("coupling {with_coupling}: relative energy drift {drift:.1e} over {steps} steps");
        assert!(drift < 1e-12, "coupling {with_coupling}: drift {drift:e}");
        if with_coupling {
            // A linear law makes the residual linear in ΔP: one Newton update is exact.
            assert_eq!(nm.newton_stats().max_iterations, 1);
        }
    }
}

/// A damped chain carrying two sprung masses through linear couplings at moving points over a
/// rough profile: `P_j = k (b_j(t)·x − r_j(t))`. A dense Newmark that puts `k b_j bᵀ_j` into its
/// effective matrix every step and solves with faer is an independent computation of the same
/// discrete solution; the two may differ by rounding only.
#[test]
fn moving_linear_couplings_match_a_dense_newmark() {
    let n_chain = 30;
    let n = n_chain + 2;
    let (m_mass, k_c) = (3.0, 2e4);
    let base = chain(n_chain, 1.0, 1e4, true);
    let grow = |a: &SymBand, extra: [f64; 2]| {
        let mut b = SymBand::zeros(n, a.kd());
        for i in 0..n_chain {
            for j in i.saturating_sub(a.kd())..=i {
                let v = a.get(i, j);
                if v != 0.0 {
                    b.add(i, j, v);
                }
            }
        }
        b.add(n_chain, n_chain, extra[0]);
        b.add(n_chain + 1, n_chain + 1, extra[1]);
        b
    };
    let m = grow(&base.m, [m_mass, m_mass]);
    let k = grow(&base.k, [0.0, 0.0]);
    let mut c = SymBand::lin_comb(0.5, &m, 1e-4, &k); // Rayleigh damping
    c.add(n_chain, n_chain, 5.0); // and a dashpot to ground on the first mass
    let mut sys = common::linear(m, c, k);
    sys.f0[n_chain] = 9.81 * m_mass;
    sys.f0[n_chain + 1] = 9.81 * m_mass;
    for (j, s0) in [(0, 3.2), (1, 6.9)] {
        sys.couplings.push(Coupling {
            law: Law::Linear { k: k_c },
            path: Path::Moving {
                mass: n_chain + j,
                chain0: 0,
                n_chain,
                s0,
                speed: 40.0,
                rough_amp: 1e-3,
                rough_k: 2.3,
            },
        });
    }
    let dt = 1e-3;
    let steps = 400; // the masses move 16 nodes along the chain
    let x0 = vec![0.0; n];
    let mut v0 = vec![0.0; n];
    v0[n_chain] = 0.1;
    let mut nm = Newmark::new(&sys, dt, options(m_mass * 9.81)).unwrap();
    let run = simulate(&sys, &mut nm, &x0, &v0, steps, 1);
    assert_eq!(run.report.stop, StopReason::Completed);
    assert_eq!(nm.newton_stats().max_iterations, 1); // linear law: one exact update

    let reference = dense_newmark(&sys, k_c, dt, &x0, &v0, steps);
    let scale = reference.iter().flatten().fold(0.0_f64, |s, v| s.max(v.abs()));
    // κ of the effective matrices (mass dominated: 4/dt² M ≫ K).
    let keff = |t: f64| dense_keff(&sys, k_c, dt, t);
    let eig = keff(0.0).self_adjoint_eigenvalues(Side::Lower).unwrap();
    let kappa = eig[n - 1] / eig[0];
    let mut worst = 0.0_f64;
    for (r, xr) in reference.iter().enumerate() {
        for (i, (&xi, &xri)) in run.x(r).iter().zip(xr).enumerate() {
            let d = (xi - xri).abs();
            // Each step solves the same equations in two ways, each to ≈ κ ε relative (times a
            // small constant c ≤ 16 for the band lengths here); the Newmark recurrence carries
            // earlier differences without growth (damped, |amplification| ≤ 1), so after r steps
            // the difference is ≤ 16 r κ ε of the response scale.
            let tol = 16.0 * (r.max(1) as f64) * kappa * EPS * scale;
            assert!(d <= tol, "step {r}, DOF {i}: {d:e} above {tol:e}");
            worst = worst.max(d / scale);
        }
    }
    eprintln!("moving couplings: κ(K_eff) {kappa:.1}, worst relative difference {worst:.1e}");
}

fn dense_keff(sys: &TestSystem, k_c: f64, dt: f64, t: f64) -> Mat<f64> {
    let n = sys.n_dof();
    let mut a = Mat::from_fn(n, n, |i, j| {
        sys.k.get(i, j) + 2.0 / dt * sys.c.get(i, j) + 4.0 / (dt * dt) * sys.m.get(i, j)
    });
    for j in 0..sys.n_couplings() {
        let g = sys.gap(j, t);
        for p in 0..g.len {
            for q in 0..g.len {
                a[(g.dofs[p], g.dofs[q])] += k_c * g.coeffs[p] * g.coeffs[q];
            }
        }
    }
    a
}

/// Newmark average acceleration with the linear couplings in the matrix, solved densely.
fn dense_newmark(sys: &TestSystem, k_c: f64, dt: f64, x0: &[f64], v0: &[f64], steps: usize) -> Vec<Vec<f64>> {
    let n = sys.n_dof();
    let mat_vec = |a: &SymBand, x: &[f64]| {
        let mut y = vec![0.0; n];
        a.mul_vec_add(1.0, x, &mut y);
        y
    };
    // Initial acceleration from M a = f − C v − K x − Σ k (b·x − r) b.
    let force = |t: f64, x: &[f64], v: &[f64]| {
        let mut f = vec![0.0; n];
        sys.add_external_force(t, &mut f);
        let (cv, kx) = (mat_vec(&sys.c, v), mat_vec(&sys.k, x));
        for i in 0..n {
            f[i] -= cv[i] + kx[i];
        }
        for j in 0..sys.n_couplings() {
            let g = sys.gap(j, t);
            g.scatter_add(-k_c * g.eval(x), &mut f);
        }
        f
    };
    let mdense = Mat::from_fn(n, n, |i, j| sys.m.get(i, j));
    let solve = |a: &Mat<f64>, b: &[f64]| {
        let x = a.llt(Side::Lower).unwrap().solve(Mat::from_fn(n, 1, |i, _| b[i]));
        (0..n).map(|i| x[(i, 0)]).collect::<Vec<f64>>()
    };
    let (mut x, mut v) = (x0.to_vec(), v0.to_vec());
    let mut a = solve(&mdense, &force(0.0, &x, &v));
    let mut out = vec![x.clone()];
    for s in 1..=steps {
        let t1 = s as f64 * dt;
        let mut rhs = vec![0.0; n];
        sys.add_external_force(t1, &mut rhs);
        let u: Vec<f64> = (0..n)
            .map(|i| 4.0 / (dt * dt) * x[i] + 4.0 / dt * v[i] + a[i])
            .collect();
        let w: Vec<f64> = (0..n).map(|i| 2.0 / dt * x[i] + v[i]).collect();
        let (mu, cw) = (mat_vec(&sys.m, &u), mat_vec(&sys.c, &w));
        for i in 0..n {
            rhs[i] += mu[i] + cw[i];
        }
        for j in 0..sys.n_couplings() {
            let g = sys.gap(j, t1);
            g.scatter_add(k_c * g.offset, &mut rhs);
        }
        let x1 = solve(&dense_keff(sys, k_c, dt, t1), &rhs);
        for i in 0..n {
            let a1 = 4.0 / (dt * dt) * (x1[i] - x[i]) - 4.0 / dt * v[i] - a[i];
            v[i] += 0.5 * dt * (a[i] + a1);
            a[i] = a1;
        }
        x = x1;
        out.push(x.clone());
    }
    out
}

#[test]
fn construction_errors_name_the_problem() {
    let sys = chain(4, 1.0, 1.0, false);
    assert!(matches!(
        Newmark::new(&sys, -1e-3, options(1.0)),
        Err(IntegratorError::InvalidParameter { name: "dt", .. })
    ));
    let mut bad = options(1.0);
    bad.max_iter = 0;
    assert!(matches!(
        Newmark::new(&sys, 1e-3, bad),
        Err(IntegratorError::InvalidParameter {
            name: "NewtonOptions::max_iter",
            ..
        })
    ));
    // A massless DOF: M is singular, so no initial acceleration exists; refused at its row.
    let mut massless = chain(4, 1.0, 1.0, false);
    massless.m = SymBand::zeros(4, 0);
    for i in 0..3 {
        massless.m.add(i, i, 1.0);
    }
    assert!(matches!(
        Newmark::new(&massless, 1e-3, options(1.0)),
        Err(IntegratorError::NotPositiveDefinite { row: 3, .. })
    ));
    let mut far = chain(4, 1.0, 1.0, false);
    far.couplings.push(Coupling {
        law: Law::Linear { k: 1.0 },
        path: Path::Fixed {
            dofs: vec![9],
            coeffs: vec![1.0],
            offset: 0.0,
        },
    });
    assert_eq!(
        Newmark::new(&far, 1e-3, options(1.0)).unwrap_err(),
        IntegratorError::CouplingDofOutOfRange { dof: 9, n_dof: 4 }
    );
}

#[test]
fn columns_are_cached_for_coupling_dofs_only() {
    let mut sys = chain(6, 1.0, 1.0, false);
    sys.couplings.push(Coupling {
        law: Law::Linear { k: 1.0 },
        path: Path::Fixed {
            dofs: vec![2, 3],
            coeffs: vec![1.0, -1.0],
            offset: 0.0,
        },
    });
    let nm = Newmark::new(&sys, 1e-2, options(1.0)).unwrap();
    assert!(nm.compliance_column(2).is_some() && nm.compliance_column(3).is_some());
    assert!(nm.compliance_column(0).is_none() && nm.compliance_column(99).is_none());
    // Initialise computes the forces and gaps of the state it is given.
    let mut s = initial_state(&sys, &[0.0, 0.0, 0.5, 0.2, 0.0, 0.0], &[0.0; 6]);
    let mut nm = nm;
    Stepper::<TestSystem>::initialise(&mut nm, &sys, &mut s);
    assert_eq!(s.gap, vec![0.5 - 0.2]);
    assert_eq!(s.coupling_force, vec![0.5 - 0.2]);
}

//! Both steppers with and without a `System::block_partition` on the same system: a rail on a
//! slab (blocks of 2 and 3 DOFs, joints included) under a sprung wheel on a moving Hertz contact
//! over a rough rail, plus a fixed linear coupling. The block path must give the band path's
//! histories to rounding: step by step from the same state (a per-step bound), and over whole
//! runs (the per-step bound carried by the method's error propagation).
use crate::common;

use common::{layered_track, merge_pairs, rolling_wheel, simulate, Coupling, Law, Path, TestSystem};
use faer::{Mat, Side};
use railsweep_integrator::{
    IntegratorError, Newmark, NewtonOptions, State, Stepper, StopReason, SymBand, System, Zhai, ZhaiOptions,
    MAX_BLOCK,
};

/// Unit roundoff u = 2⁻⁵³ and Higham's γ_k = k u / (1 − k u).
fn gamma(k: usize) -> f64 {
    let u = f64::EPSILON / 2.0;
    k as f64 * u / (1.0 - k as f64 * u)
}

const FORCE_SCALE: f64 = 2300.0 * 9.81; // the static wheel load
const REL_TOL: f64 = 1e-12;

/// The layered track of 48 stations (a joint every 7) with the wheel (DOF 1) riding over the rail
/// from node 6 at 60 nodes/s on a Hertz contact (static compression ≈ 1e-4), roughness 1.5e-4
/// at 15 rad per node (the wheel leaves the rail and lands again, three times), and a linear spring (3e7) coupling a rail and a slab DOF of station 20 (a
/// coupling that is in no matrix).
fn system(partition: Option<Vec<usize>>) -> TestSystem {
    let (mut sys, rail) = layered_track(48, 7);
    let blocks = sys.partition.take().unwrap();
    sys.partition = partition.map(|p| if p.is_empty() { blocks } else { p });
    sys.couplings
        .push(rolling_wheel(&rail, 60.0, 1.5e-4, FORCE_SCALE));
    sys.couplings.push(Coupling {
        law: Law::Linear { k: 3e7 },
        path: Path::Fixed {
            dofs: vec![rail[20], rail[20] + 1],
            coeffs: vec![1.0, -1.0],
            offset: 0.0,
        },
    });
    sys
}

/// The station partition of [`layered_track`] (an empty vector asks `system` for it).
fn stations() -> Option<Vec<usize>> {
    Some(Vec::new())
}

fn coarse() -> Option<Vec<usize>> {
    let (sys, _) = layered_track(48, 7);
    Some(merge_pairs(sys.partition.as_ref().unwrap()))
}

fn newmark(sys: &TestSystem, dt: f64) -> Newmark {
    let opts = NewtonOptions {
        rel_tol: REL_TOL,
        max_iter: 20,
        force_scale: FORCE_SCALE,
    };
    Newmark::new(sys, dt, opts).unwrap()
}

/// The wheel and body at their static position on the undeformed rail, at rest.
fn start(sys: &TestSystem) -> State {
    let mut s = State::for_system(sys);
    s.x[1] = 1e-4;
    s.x[0] = 1e-4 + 2000.0 * 9.81 / 2e6;
    s
}

/// κ, λ_max and λ_min of a band matrix, densely.
fn spectrum(a: &Mat<f64>) -> (f64, f64, f64) {
    let eig = a.self_adjoint_eigenvalues(Side::Lower).unwrap();
    let (lo, hi) = (eig[0], eig[eig.len() - 1]);
    (hi / lo, hi, lo)
}

fn dense(a: &SymBand) -> Mat<f64> {
    Mat::from_fn(a.n(), a.n(), |i, j| a.get(i, j))
}

/// Per-step relative error of one linear solve `A u = r` whose right-hand side is a product
/// of the system's matrices, band or block (see the tests' comments), as a multiple of ‖u‖-scale.
///
/// Right-hand side: the fused block product sums ≤ 3·MAX_BLOCK terms per matrix, the band one
/// ≤ 2 kd + 1 scattered additions per matrix: each is within γ_m of the exact sum of absolute
/// terms; those terms are ≈ |A||u| for a mass-dominated system, so they move u by ≤ κ γ_m.
/// Solves (from `tests/blocktri.rs`): the band one within κ γ_{3(kd+1)+1} tr A/λ_max, the block
/// one within κ γ_{6 s_max+1} (1 + √κ) tr A/λ_max.
fn eps_step(a: &Mat<f64>, kd: usize, s_max: usize) -> f64 {
    let (kappa, lmax, _) = spectrum(a);
    let trace: f64 = (0..a.nrows()).map(|i| a[(i, i)]).sum();
    let rhs = gamma(3 * MAX_BLOCK + 3) + gamma(2 * (2 * kd + 1) + 4);
    let band = gamma(3 * (kd + 1) + 1) * trace / lmax;
    let block = gamma(6 * s_max + 1) * (1.0 + kappa.sqrt()) * trace / lmax;
    kappa * (rhs + band + block)
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0_f64, |m, x| m.max(x.abs()))
}

#[test]
fn newmark_block_step_equals_the_band_step_to_rounding() {
    let dt = 1e-4;
    let steps = 2500; // the wheel crosses 15 stations, 2 joints among them
    let band_sys = system(None);
    for part in [stations(), coarse()] {
        let block_sys = system(part);
        let s_max = *block_sys.partition.as_ref().unwrap().iter().max().unwrap();
        let (mut band, mut block) = (newmark(&band_sys, dt), newmark(&block_sys, dt));
        let n = band_sys.n_dof();
        let keff = Mat::from_fn(n, n, |i, j| {
            band_sys.k.get(i, j) + 2.0 / dt * band_sys.c.get(i, j) + 4.0 / (dt * dt) * band_sys.m.get(i, j)
        });
        let eps = eps_step(&keff, band_sys.m.kd(), s_max);
        let (kappa_m, _, _) = spectrum(&dense(&band_sys.m));
        let eps_a0 = eps_step(&dense(&band_sys.m), band_sys.m.kd(), s_max);
        // The largest compliance entry: a force difference δP moves x by at most c_max |δP|.
        let c_max = band_sys
            .coupling_dofs()
            .iter()
            .map(|&d| max_abs(&band.compliance_column(d).unwrap().values))
            .fold(0.0, f64::max);

        let mut sa = start(&band_sys);
        let mut sb = sa.clone();
        band.initialise(&band_sys, &mut sa);
        block.initialise(&block_sys, &mut sb);
        // Initial acceleration: one product and one solve with M; the terms are the static forces,
        // ≤ |f| + |K||x| ≈ 2|f| here, which M⁻¹ maps to ≤ κ(M) |a|-scale.
        let tol_a0 = eps_a0 * 2.0 * max_abs(&sa.a) + 4.0 * kappa_m * f64::EPSILON * max_abs(&sa.a);
        let d_a0 = max_abs(&sa.a.iter().zip(&sb.a).map(|(p, q)| p - q).collect::<Vec<_>>());
        assert!(
            d_a0 <= tol_a0,
            "initial acceleration differs by {d_a0:e} (bound {tol_a0:e})"
        );

        let (mut worst_x, mut worst_p) = (0.0_f64, 0.0_f64);
        let mut lost_contact = false;
        for step in 1..=steps {
            sb = sa.clone();
            band.step(&band_sys, &mut sa).unwrap();
            block.step(&block_sys, &mut sb).unwrap();
            lost_contact |= step > 10 && sa.coupling_force[0] == 0.0;
            // x* is within eps of its scale in each path; Newton maps a gap difference b·δx* to
            // a correction of at most the same size (C P′/(1 + C P′) ≤ 1), so x differs by
            // ≤ 2 eps |x|; each Newton stops within REL_TOL·FORCE_SCALE of its root, which moves x
            // by ≤ c_max of that per coupling (two couplings, two runs).
            let scale_x = max_abs(&sa.x);
            let tol_x = 2.0 * eps * scale_x + 2.0 * 2.0 * c_max * REL_TOL * FORCE_SCALE;
            let dx = max_abs(&sa.x.iter().zip(&sb.x).map(|(p, q)| p - q).collect::<Vec<_>>());
            assert!(dx <= tol_x, "step {step}: x differs by {dx:e} (bound {tol_x:e})");
            // From the same x, v, a: a₊ = 4/dt² (x₊ − x) − …, v₊ = v + dt/2 (a + a₊), so
            // δa₊ = 4/dt² δx₊ and δv₊ = 2/dt δx₊, plus a rounding of each of the 3 and 2
            // operations on terms ≤ 4/dt² |x|-scale and 2/dt |x|-scale.
            let tol_a = 4.0 / (dt * dt) * (tol_x + 4.0 * f64::EPSILON * scale_x);
            let tol_v = 2.0 / dt * (tol_x + 4.0 * f64::EPSILON * scale_x);
            let da = max_abs(&sa.a.iter().zip(&sb.a).map(|(p, q)| p - q).collect::<Vec<_>>());
            let dv = max_abs(&sa.v.iter().zip(&sb.v).map(|(p, q)| p - q).collect::<Vec<_>>());
            assert!(da <= tol_a, "step {step}: a differs by {da:e} (bound {tol_a:e})");
            assert!(dv <= tol_v, "step {step}: v differs by {dv:e} (bound {tol_v:e})");
            // Forces: P_j(g) with |δg| ≤ |b|₁ |δx| (|b|₁ ≤ 2) and P′ ≤ 1.5 P/g; the linear one k.
            for j in 0..2 {
                let g = sa.gap[j].abs().max(1e-12);
                let stiff = if j == 0 {
                    1.5 * sa.coupling_force[0] / g
                } else {
                    3e7
                };
                let tol_p = stiff * 2.0 * tol_x + 2.0 * REL_TOL * FORCE_SCALE;
                let dp = (sa.coupling_force[j] - sb.coupling_force[j]).abs();
                assert!(
                    dp <= tol_p,
                    "step {step}, coupling {j}: P differs by {dp:e} (bound {tol_p:e})"
                );
                worst_p = worst_p.max(dp / FORCE_SCALE);
            }
            worst_x = worst_x.max(dx / scale_x);
        }
        assert!(
            lost_contact,
            "the run never lost contact: make the roughness deeper"
        );
        eprintln!(
            "Newmark, blocks up to {s_max}: per step x {worst_x:.1e} of max|x| (bound {:.1e}), \
             P {worst_p:.1e} of P0; initial a {d_a0:.1e}",
            2.0 * eps
        );
    }
}

#[test]
fn zhai_block_step_equals_the_band_step_to_rounding() {
    let band_sys = system(None);
    let s0 = start(&band_sys);
    // A quarter of the limit at the start, where the wheel is off the rail: the contact
    // stiffness under the impacts (P′ up to ≈ 5e8) raises ω_max above the initial estimate.
    let dt = 0.25 * Zhai::stable_dt(&band_sys, &s0, &ZhaiOptions::default()).unwrap();
    let steps = (0.25 / dt) as usize; // 15 stations, as for Newmark
    for part in [stations(), coarse()] {
        let block_sys = system(part);
        let s_max = *block_sys.partition.as_ref().unwrap().iter().max().unwrap();
        let mut band = Zhai::new(&band_sys, dt, &s0, ZhaiOptions::default()).unwrap();
        let mut block = Zhai::new(&block_sys, dt, &s0, ZhaiOptions::default()).unwrap();
        // The stability estimate uses each path's own factor of M: the two agree within the
        // estimate's documented accuracy (2e-5 in ω_max, `POWER_REL_TOL`), and `stable_dt` gives
        // exactly the limit `new` checks against.
        let (la, lb) = (band.stability_limit().unwrap(), block.stability_limit().unwrap());
        assert!(
            (la.omega_max - lb.omega_max).abs() <= 2e-5 * la.omega_max,
            "{la:?} vs {lb:?}"
        );
        assert_eq!(
            Zhai::stable_dt(&block_sys, &s0, &ZhaiOptions::default()).unwrap(),
            lb.dt_max
        );
        let m = dense(&band_sys.m);
        let eps = eps_step(&m, band_sys.m.kd(), s_max);
        let (_, _, m_min) = spectrum(&m);
        let n = band_sys.n_dof();
        let abs_mat = |a: &SymBand| Mat::from_fn(n, n, |i, j| a.get(i, j).abs());
        let (c_abs, k_abs) = (abs_mat(&band_sys.c), abs_mat(&band_sys.k));

        let mut sa = s0.clone();
        let mut sb = s0.clone();
        band.initialise(&band_sys, &mut sa);
        block.initialise(&block_sys, &mut sb);
        let mut worst = 0.0_f64;
        let mut lost_contact = false;
        for step in 0..=steps {
            if step > 0 {
                sb = sa.clone();
                band.step(&band_sys, &mut sa).unwrap();
                block.step(&block_sys, &mut sb).unwrap();
                // X₊ and V₊ come from the same state by the same code: equal bit for bit.
                assert_eq!(sa.x, sb.x, "step {step}");
                assert_eq!(sa.v, sb.v, "step {step}");
            }
            // a₊ = M⁻¹ r with r = f − C v − K x − Σ P b. The products differ by ≤ γ_m of the
            // absolute terms s = |f| + |C||v| + |K||x| + |P||b| (as in the product test); the
            // solves by ≤ eps of |a| (both bounds in `eps_step`, whose right-hand-side part is
            // relative to |a| and so does not cover terms that cancel: hence the first term, with
            // ‖M⁻¹‖₂ = 1/λ_min(M) and ‖·‖₂ ≤ √n ‖·‖_∞).
            let mut terms = vec![0.0; n];
            for i in 0..n {
                terms[i] = band_sys.f0[i].abs();
                for j in 0..n {
                    terms[i] += c_abs[(i, j)] * sa.v[j].abs() + k_abs[(i, j)] * sa.x[j].abs();
                }
            }
            for j in 0..2 {
                let g = band_sys.gap(j, sa.t);
                g.scatter_add(sa.coupling_force[j].abs(), &mut terms);
            }
            let rhs = (gamma(3 * MAX_BLOCK + 3) + gamma(2 * (2 * band_sys.m.kd() + 1) + 4)) * max_abs(&terms);
            let tol = (n as f64).sqrt() * rhs / m_min + eps * max_abs(&sa.a);
            let da = max_abs(&sa.a.iter().zip(&sb.a).map(|(p, q)| p - q).collect::<Vec<_>>());
            assert!(da <= tol, "step {step}: a differs by {da:e} (bound {tol:e})");
            worst = worst.max(da / max_abs(&sa.a));
            lost_contact |= step > 10 && sa.coupling_force[0] == 0.0;
        }
        assert!(lost_contact, "the run never lost contact after its start");
        eprintln!("Zhai, blocks up to {s_max}: per step a {worst:.1e} of max|a|, {steps} steps");
    }
}

#[test]
fn whole_runs_agree_to_rounding() {
    // Free runs, band against block. Newmark: the damped average-acceleration recurrence of the
    // linearised system (P′ ≥ 0 joins K) carries earlier differences without growth
    // (|amplification| ≤ 1), so after r steps x differs by at most r times the per-step bound of
    // the test above. The contact events (the wheel leaves and lands three times) make the real
    // recurrence amplify a little more: measured ≈ 7× the sum of the measured per-step
    // differences, far inside the per-step bound's own margin (≈ 1e-10 against 5e-16). Zhai (ψ = φ = 1/2, central differences):
    // a difference δa_k enters x as dt² δa_k and a mode at θ = ω dt carries it as
    // sin(nθ)/sin θ ≤ n, so after r steps |δx| ≤ dt² Σ_k (r − k) |δa_k| ≤ r²/2 dt² max|δa|, in
    // the M-norm (√κ(M) to go to the max norm), with the per-step δa bound of the test above.
    let band_sys = system(None);
    let block_sys = system(stations());
    let s_max = *block_sys.partition.as_ref().unwrap().iter().max().unwrap();
    let s0 = start(&band_sys);
    let n = band_sys.n_dof();

    let dt = 1e-4;
    let steps = 2500;
    let run = |sys: &TestSystem| {
        let mut nm = newmark(sys, dt);
        simulate(sys, &mut nm, &s0.x, &s0.v, steps, 1)
    };
    let (ra, rb) = (run(&band_sys), run(&block_sys));
    assert_eq!(
        (ra.report.stop, rb.report.stop),
        (StopReason::Completed, StopReason::Completed)
    );
    let keff = Mat::from_fn(n, n, |i, j| {
        band_sys.k.get(i, j) + 2.0 / dt * band_sys.c.get(i, j) + 4.0 / (dt * dt) * band_sys.m.get(i, j)
    });
    let eps = eps_step(&keff, band_sys.m.kd(), s_max);
    let c_max = {
        let nm = newmark(&band_sys, dt);
        band_sys
            .coupling_dofs()
            .iter()
            .map(|&d| max_abs(&nm.compliance_column(d).unwrap().values))
            .fold(0.0, f64::max)
    };
    let scale = (0..=steps).map(|r| max_abs(ra.x(r))).fold(0.0, f64::max);
    let mut worst = 0.0_f64;
    for r in 0..=steps {
        let per_step = 2.0 * eps * scale + 4.0 * c_max * REL_TOL * FORCE_SCALE;
        let tol = r.max(1) as f64 * per_step;
        let d = max_abs(
            &ra.x(r)
                .iter()
                .zip(rb.x(r))
                .map(|(p, q)| p - q)
                .collect::<Vec<_>>(),
        );
        assert!(d <= tol, "Newmark, step {r}: x differs by {d:e} (bound {tol:e})");
        worst = worst.max(d / scale);
    }
    eprintln!("Newmark free runs: worst x difference {worst:.1e} of max|x| over {steps} steps");

    // A quarter of the limit at the start, where the wheel is off the rail: the contact
    // stiffness under the impacts (P′ up to ≈ 5e8) raises ω_max above the initial estimate.
    let dt = 0.25 * Zhai::stable_dt(&band_sys, &s0, &ZhaiOptions::default()).unwrap();
    let steps = (0.25 / dt) as usize;
    let run = |sys: &TestSystem| {
        let mut z = Zhai::new(sys, dt, &s0, ZhaiOptions::default()).unwrap();
        simulate(sys, &mut z, &s0.x, &s0.v, steps, 1)
    };
    let (ra, rb) = (run(&band_sys), run(&block_sys));
    assert_eq!(
        (ra.report.stop, rb.report.stop),
        (StopReason::Completed, StopReason::Completed)
    );
    let m = dense(&band_sys.m);
    let (kappa_m, _, m_min) = spectrum(&m);
    let eps = eps_step(&m, band_sys.m.kd(), s_max);
    // The per-step δa bound of the Zhai test, over the run: its terms are at most
    // |f| + ‖C‖∞ max|v| + ‖K‖∞ max|x| + 2·max P.
    let norm_inf = |a: &SymBand| {
        (0..n)
            .map(|i| (0..n).map(|j| a.get(i, j).abs()).sum::<f64>())
            .fold(0.0, f64::max)
    };
    let over = |f: &dyn Fn(usize) -> f64| (0..=steps).map(f).fold(0.0, f64::max);
    let (x_max, v_max, a_max) = (
        over(&|r| max_abs(ra.x(r))),
        over(&|r| max_abs(ra.v(r))),
        over(&|r| max_abs(ra.a(r))),
    );
    let p_max = over(&|r| max_abs(ra.force(r)));
    let terms =
        max_abs(&band_sys.f0) + norm_inf(&band_sys.c) * v_max + norm_inf(&band_sys.k) * x_max + 2.0 * p_max;
    let rhs = (gamma(3 * MAX_BLOCK + 3) + gamma(2 * (2 * band_sys.m.kd() + 1) + 4)) * terms;
    let da_max = (n as f64).sqrt() * rhs / m_min + eps * a_max;
    let mut worst = 0.0_f64;
    for r in 0..=steps {
        let rf = r as f64;
        let tol = kappa_m.sqrt() * rf * rf / 2.0 * dt * dt * da_max;
        let d = max_abs(
            &ra.x(r)
                .iter()
                .zip(rb.x(r))
                .map(|(p, q)| p - q)
                .collect::<Vec<_>>(),
        );
        assert!(d <= tol, "Zhai, step {r}: x differs by {d:e} (bound {tol:e})");
        worst = worst.max(d / x_max);
    }
    eprintln!("Zhai free runs: worst x difference {worst:.1e} of max|x| over {steps} steps");
}

#[test]
fn a_partition_that_does_not_fit_is_refused_by_both_steppers() {
    // Any partition whose blocks hold whole stations fits (elements join neighbouring stations
    // only). Splitting a joint station (rail, left slab, right slab) into three single-DOF blocks
    // does not: the slab element from the previous station reaches the left slab DOF across the
    // rail DOF's block, which the mass matrix (checked first) already shows.
    let (base, _) = layered_track(48, 7);
    let mut sizes = base.partition.clone().unwrap();
    let joint = sizes.iter().position(|&s| s == 3).unwrap();
    sizes.splice(joint..=joint, [1, 1, 1]);
    let sys = system(Some(sizes.clone()));
    let err = Newmark::new(&sys, 1e-4, NewtonOptions::with_force_scale(FORCE_SCALE)).unwrap_err();
    assert!(
        matches!(
            err,
            IntegratorError::NotBlockTridiagonal {
                what: "the mass matrix",
                ..
            }
        ),
        "{err}"
    );
    let err = Zhai::new_unchecked(&sys, 1e-5, ZhaiOptions::default()).unwrap_err();
    assert!(
        matches!(err, IntegratorError::NotBlockTridiagonal { .. }),
        "{err}"
    );
    // Sizes that do not sum to the order, and a block above MAX_BLOCK.
    let mut short = sizes;
    short.pop();
    let err = Newmark::new(&system(Some(short)), 1e-4, NewtonOptions::with_force_scale(1.0)).unwrap_err();
    assert!(matches!(err, IntegratorError::DimensionMismatch { .. }), "{err}");
    let n = base.n_dof();
    let mut big = vec![MAX_BLOCK + 1];
    big.resize(1 + (n - MAX_BLOCK - 1), 1);
    let err = Zhai::new_unchecked(&system(Some(big)), 1e-5, ZhaiOptions::default()).unwrap_err();
    assert_eq!(
        err,
        IntegratorError::InvalidBlockSize {
            block: 0,
            size: MAX_BLOCK + 1,
            max: MAX_BLOCK
        }
    );
}

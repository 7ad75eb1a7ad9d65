//! The band Cholesky factorisation against faer's dense LLᵀ, and the local inverse column against
//! the full solve. Random matrices come from a seeded LCG (seeds below are part of the test).
use crate::common;

use common::Lcg;
use faer::linalg::solvers::Solve;
use faer::{Mat, Side};
use railsweep_integrator::{BandCholesky, IntegratorError, SymBand};

/// Unit roundoff u = 2⁻⁵³ and Higham's γ_k = k u / (1 − k u).
fn gamma(k: usize) -> f64 {
    let u = f64::EPSILON / 2.0;
    k as f64 * u / (1.0 - k as f64 * u)
}

/// Diagonally dominant: off-diagonals U(−1, 1), diagonal = Σ|off-diagonal| + U(0.1, 1).
fn dominant(rng: &mut Lcg, n: usize, kd: usize) -> SymBand {
    let mut a = SymBand::zeros(n, kd);
    let mut rowsum = vec![0.0; n];
    for i in 0..n {
        for j in i.saturating_sub(kd)..i {
            let v = rng.range(-1.0, 1.0);
            a.add(i, j, v);
            rowsum[i] += v.abs();
            rowsum[j] += v.abs();
        }
    }
    for (i, s) in rowsum.iter().enumerate() {
        a.add(i, i, s + rng.range(0.1, 1.0));
    }
    a
}

/// `A = L Lᵀ` with a random band L: diagonal U(1, 2), off-diagonals U(−0.9, 0.9)/kd, so that
/// L is row-dominant and κ(A) stays far below 1/ε (a random triangular L without that has an
/// inverse that grows exponentially with n, and no error bound means anything). A itself is in
/// general not diagonally dominant.
fn gram(rng: &mut Lcg, n: usize, kd: usize) -> SymBand {
    let mut l = vec![vec![0.0; n]; n];
    for (i, row) in l.iter_mut().enumerate() {
        for v in &mut row[i.saturating_sub(kd)..i] {
            *v = rng.range(-0.9, 0.9) / kd as f64;
        }
        row[i] = rng.range(1.0, 2.0);
    }
    let mut a = SymBand::zeros(n, kd);
    for i in 0..n {
        for j in i.saturating_sub(kd)..=i {
            let s: f64 = (0..=j).map(|k| l[i][k] * l[j][k]).sum();
            a.add(i, j, s);
        }
    }
    a
}

/// The 1-D Laplacian `2, −1` plus `shift` on the diagonal, stored with half-bandwidth `kd`
/// (the outer diagonals zero; tridiagonal when kd ≥ 1). κ ≈ 4 / shift for long chains.
fn shifted_laplacian(n: usize, kd: usize, shift: f64) -> SymBand {
    let mut a = SymBand::zeros(n, kd.max(1));
    for i in 0..n {
        a.add(i, i, 2.0 + shift);
        if i > 0 {
            a.add(i, i - 1, -1.0);
        }
    }
    if kd == 0 {
        // A diagonal matrix has no −1 neighbours: keep the shift alone on a band of zero width.
        let mut d = SymBand::zeros(n, 0);
        for i in 0..n {
            d.add(i, i, 2.0 + shift + i as f64);
        }
        return d;
    }
    a
}

fn dense(a: &SymBand) -> Mat<f64> {
    Mat::from_fn(a.n(), a.n(), |i, j| a.get(i, j))
}

fn norm2(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

#[test]
fn factor_and_solve_match_faer_dense_llt() {
    let mut rng = Lcg(0x5eed_0001);
    let shapes = [
        (1, 0),
        (2, 1),
        (5, 0),
        (7, 3),
        (10, 12), // band wider than the matrix
        (50, 8),
        (120, 11),
        (300, 8),
    ];
    for &(n, kd) in &shapes {
        for kind in ["dominant", "gram", "laplacian"] {
            let a = match kind {
                "dominant" => dominant(&mut rng, n, kd),
                "gram" => gram(&mut rng, n, kd),
                _ => shifted_laplacian(n, kd, 1e-4),
            };
            let ad = dense(&a);
            let ours = BandCholesky::factor(&a).unwrap();
            let theirs = ad.llt(Side::Lower).unwrap();
            let b: Vec<f64> = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
            let mut x = b.clone();
            ours.solve_in_place(&mut x);
            let xf = theirs.solve(Mat::from_fn(n, 1, |i, _| b[i]));
            let xf: Vec<f64> = (0..n).map(|i| xf[(i, 0)]).collect();

            // Backward error of ours, componentwise (Higham, Accuracy and Stability of Numerical
            // Algorithms, 2nd ed., Thm 10.4, with inner products of length ≤ w = kd + 1):
            // |b − A x̂| ≤ γ_{3w+1} |L| |Lᵀ| |x̂|.
            let w = (kd + 1).min(n);
            let mut lt_x = vec![0.0; n]; // |Lᵀ| |x̂|
            for (i, lx) in lt_x.iter_mut().enumerate() {
                *lx = (i..n).map(|k| ours.l(k, i).abs() * x[k].abs()).sum();
            }
            let mut bound = vec![0.0; n]; // |L| |Lᵀ| |x̂|
            for (i, bd) in bound.iter_mut().enumerate() {
                *bd = (0..=i).map(|k| ours.l(i, k).abs() * lt_x[k]).sum();
            }
            let mut r = b.clone();
            a.mul_vec_add(-1.0, &x, &mut r);
            for i in 0..n {
                assert!(
                    r[i].abs() <= gamma(3 * w + 1) * bound[i],
                    "{kind} n {n} kd {kd}: residual {} at row {i} above its bound {}",
                    r[i],
                    gamma(3 * w + 1) * bound[i]
                );
            }

            // Forward error against faer. With ‖ΔA‖₂ ≤ γ_{3k+1} ‖|L||Lᵀ|‖₂ ≤ γ_{3k+1} tr(A)
            // (‖|L|‖₂² ≤ ‖L‖_F² = tr A), standard perturbation theory (Higham §7.1) bounds each
            // solution's relative error by κ ε / (1 − κ ε), ε = γ_{3k+1} tr(A) / ‖A‖₂, with
            // k = w for ours and k = n for the dense factorisation; their difference by the sum.
            let eig = ad.self_adjoint_eigenvalues(Side::Lower).unwrap();
            let (lmin, lmax) = (eig[0], eig[n - 1]);
            let kappa = lmax / lmin;
            let trace: f64 = (0..n).map(|i| a.get(i, i)).sum();
            let fwd = |k: usize| {
                let e = gamma(3 * k + 1) * trace / lmax;
                kappa * e / (1.0 - kappa * e)
            };
            assert!(fwd(n) < 1e-3, "test matrix too badly conditioned: κ {kappa:e}");
            let diff: Vec<f64> = x.iter().zip(&xf).map(|(p, q)| p - q).collect();
            let rel = norm2(&diff) / norm2(&xf);
            eprintln!(
                "{kind} n {n} kd {kd}: κ {kappa:.1e}, band vs faer {rel:.1e}, bound {:.1e}",
                fwd(w) + fwd(n)
            );
            assert!(
                rel <= fwd(w) + fwd(n),
                "{kind} n {n} kd {kd}: band vs faer {rel:e}, bound {:e} (κ {kappa:e})",
                fwd(w) + fwd(n)
            );
        }
    }
}

#[test]
fn indefinite_matrix_fails_at_the_same_row_as_faer() {
    let mut rng = Lcg(0x5eed_0002);
    for &(n, kd, row) in &[(40, 5, 17), (40, 5, 0), (9, 2, 8)] {
        let mut a = dominant(&mut rng, n, kd);
        // The pivot of `row` is a(row,row) − Σ L(row,k)² < a(row,row); subtracting 2·a(row,row)
        // makes it negative while leaving every earlier pivot as it was.
        let d = a.get(row, row);
        a.add(row, row, -2.0 * d);
        match BandCholesky::factor(&a) {
            Err(IntegratorError::NotPositiveDefinite { row: r, pivot }) => {
                assert_eq!(r, row);
                assert!(pivot < 0.0);
            }
            other => panic!("expected a failure at row {row}, got {other:?}"),
        }
        match dense(&a).llt(Side::Lower) {
            Err(faer::linalg::cholesky::llt::factor::LltError::NonPositivePivot { index }) => {
                assert_eq!(index, row)
            }
            Ok(_) => panic!("faer factorised an indefinite matrix"),
        }
    }
}

/// `max_k |local_k − full_k| / max|full|`, the local column taken as zero outside its range.
fn column_error(c: &BandCholesky, i: usize, rel_tol: f64) -> (f64, usize) {
    let n = c.n();
    let col = c.column(i, rel_tol);
    let mut full = vec![0.0; n];
    full[i] = 1.0;
    c.solve_in_place(&mut full);
    let max = full.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let err = (0..n).fold(0.0_f64, |m, k| m.max((col.get(k) - full[k]).abs()));
    (err / max, col.values.len())
}

#[test]
fn local_column_equals_the_full_solve() {
    let n = 3000;
    let mut rng = Lcg(0x5eed_0003);
    let mut cases: Vec<(&str, SymBand, usize)> = Vec::new();
    // The last number of each case bounds the column length. Like a mass-dominated effective
    // matrix: strongly dominant, fast decay (≈ 240 entries observed; 400 is a locality guard, far
    // below n, not a derived value).
    cases.push(("dominant kd 8", dominant(&mut rng, n, 8), 400));
    // A shifted 1-D Laplacian 2 − 1 − 1 + 1e-3: decay e^{−√(1e-3)|k−i|}, κ ≈ 4e3, columns
    // reach e^{−0.0316 d} = 1e-15 only at d ≈ 1100.
    // Both sides: ≤ 2 · 1100 + 2 · kd entries, below 2300.
    cases.push(("shifted Laplacian", shifted_laplacian(n, 1, 1e-3), 2300));
    // A stiffness-like band (random Gram matrix) plus a mass-like diagonal shift.
    let mut g = gram(&mut rng, n, 6);
    for i in 0..n {
        g.add(i, i, 0.5);
    }
    cases.push(("gram + shift", g, 400)); // ≈ 150 observed, a locality guard as above

    for (name, a, max_len) in &cases {
        let c = BandCholesky::factor(a).unwrap();
        let mut rows = vec![0, 1, 7, n / 2, n - 9, n - 1];
        rows.extend((0..6).map(|_| (rng.next_f64() * n as f64) as usize));
        for &i in &rows {
            let (err, len) = column_error(&c, i, 1e-15);
            eprintln!("{name}, column {i}: relative error {err:.1e}, {len} entries");
            // The kept part is the same recurrence as the full solve (the forward sweep bit for
            // bit, the backward one summed in another order: rounding ≈ κ(L) ε ≤ 1e-13 here);
            // the discarded tail changes the column by ≲ κ(L) · 1e-15 (κ(L) = √κ(A) ≤ 70 here).
            // 1e-12 leaves a margin of ten over both.
            assert!(err <= 1e-12, "{name}, column {i}: relative error {err:e}");
            assert!(len <= *max_len, "{name}, column {i}: {len} entries");
        }
    }
}

#[test]
fn sparse_column_get_and_axpy() {
    let a = {
        let mut a = SymBand::zeros(6, 1);
        for i in 0..6 {
            a.add(i, i, 4.0);
            if i > 0 {
                a.add(i, i - 1, -1.0);
            }
        }
        a
    };
    let c = BandCholesky::factor(&a).unwrap();
    // A truncation far above rounding keeps only the entries near the diagonal.
    let col = c.column(3, 0.2);
    assert!(col.first >= 1 && col.end() <= 6);
    assert_eq!(col.get(0), 0.0);
    let mut y = vec![1.0; 6];
    col.axpy(2.0, &mut y);
    for (k, yk) in y.iter().enumerate() {
        assert_eq!(*yk, 1.0 + 2.0 * col.get(k));
    }
}

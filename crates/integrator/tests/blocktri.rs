//! The block-tridiagonal kernels against the band ones and faer: the block Cholesky solve against
//! `BandCholesky` and faer's dense LLᵀ, the block products against the band product, and the
//! refusal of a band that is not block tridiagonal. Random matrices come from a seeded LCG (the
//! seeds below are part of the test).
use crate::common;

use common::Lcg;
use faer::linalg::solvers::Solve;
use faer::{Mat, Side};
use railsweep_integrator::{BandCholesky, BlockCholesky, BlockTri, IntegratorError, SymBand, MAX_BLOCK};

/// Unit roundoff u = 2⁻⁵³ and Higham's γ_k = k u / (1 − k u).
fn gamma(k: usize) -> f64 {
    let u = f64::EPSILON / 2.0;
    k as f64 * u / (1.0 - k as f64 * u)
}

/// Half-bandwidth that holds the block-tridiagonal pattern of `sizes`: the farthest entry joins
/// the last row of block k with the first column of block k − 1.
fn pattern_kd(sizes: &[usize]) -> usize {
    let diag = sizes.iter().map(|s| s - 1).max().unwrap_or(0);
    sizes
        .windows(2)
        .map(|w| w[0] + w[1] - 1)
        .max()
        .unwrap_or(0)
        .max(diag)
}

fn block_of(sizes: &[usize]) -> Vec<usize> {
    sizes
        .iter()
        .enumerate()
        .flat_map(|(k, &s)| std::iter::repeat_n(k, s))
        .collect()
}

/// Diagonally dominant with a dense block-tridiagonal pattern: off-diagonals U(−1, 1), diagonal
/// = Σ|off-diagonal| + U(0.1, 1).
fn dominant(rng: &mut Lcg, sizes: &[usize]) -> SymBand {
    let blk = block_of(sizes);
    let n = blk.len();
    let mut a = SymBand::zeros(n, pattern_kd(sizes));
    let mut rowsum = vec![0.0; n];
    for i in 0..n {
        for j in 0..i {
            if blk[i] - blk[j] <= 1 {
                let v = rng.range(-1.0, 1.0);
                a.add(i, j, v);
                rowsum[i] += v.abs();
                rowsum[j] += v.abs();
            }
        }
    }
    for (i, s) in rowsum.iter().enumerate() {
        a.add(i, i, s + rng.range(0.1, 1.0));
    }
    a
}

/// `A = L Lᵀ` with L block lower bidiagonal (the factor's own pattern): diagonal U(1, 2), other
/// entries U(−0.9, 0.9)/w with w the row's pattern length, so L is row dominant and κ(A) stays
/// moderate while A is in general not diagonally dominant.
fn gram(rng: &mut Lcg, sizes: &[usize]) -> SymBand {
    let blk = block_of(sizes);
    let n = blk.len();
    let offsets: Vec<usize> = std::iter::once(0)
        .chain(sizes.iter().scan(0, |o, s| {
            *o += s;
            Some(*o)
        }))
        .collect();
    let mut l = vec![vec![0.0; n]; n];
    for (i, row) in l.iter_mut().enumerate() {
        let j0 = offsets[blk[i].saturating_sub(1)];
        let w = (i - j0).max(1) as f64;
        for v in &mut row[j0..i] {
            *v = rng.range(-0.9, 0.9) / w;
        }
        row[i] = rng.range(1.0, 2.0);
    }
    let mut a = SymBand::zeros(n, pattern_kd(sizes));
    for i in 0..n {
        for j in 0..=i {
            if blk[i] - blk[j] <= 1 {
                let s: f64 = (0..=j).map(|k| l[i][k] * l[j][k]).sum();
                if s != 0.0 {
                    a.add(i, j, s);
                }
            }
        }
    }
    a
}

/// The 1-D Laplacian `2, −1` plus 1e-4 on the diagonal, stored with the pattern's band: block
/// tridiagonal for any partition, and badly conditioned (κ ≈ 4 / (1e-4 + (π/(n+1))²) ≈ 1e4 for
/// the sizes here), so that the κ(A)^{1/2} of the block bound is exercised.
fn shifted_laplacian(sizes: &[usize]) -> SymBand {
    let n = sizes.iter().sum();
    let mut a = SymBand::zeros(n, pattern_kd(sizes).max(1));
    for i in 0..n {
        a.add(i, i, 2.0 + 1e-4);
        if i > 0 {
            a.add(i, i - 1, -1.0);
        }
    }
    a
}

/// Block sizes: `count` blocks of random sizes in 1..=MAX_BLOCK.
fn random_sizes(rng: &mut Lcg, count: usize) -> Vec<usize> {
    (0..count)
        .map(|_| 1 + (rng.next_f64() * MAX_BLOCK as f64) as usize)
        .collect()
}

fn dense(a: &SymBand) -> Mat<f64> {
    Mat::from_fn(a.n(), a.n(), |i, j| a.get(i, j))
}

fn norm2(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// The partitions under test: the vehicle-and-track shape of the railsweep model, uniform
/// blocks, single-DOF blocks (a scalar tridiagonal matrix), one block, and random mixed sizes.
fn partitions(rng: &mut Lcg) -> Vec<Vec<usize>> {
    let mut track = vec![10];
    for s in 0..40 {
        track.push(if s % 9 == 4 { 8 } else { 6 });
    }
    vec![
        track,
        vec![6; 50],
        vec![1; 30],
        vec![MAX_BLOCK],
        vec![3, 16, 1, 16, 2],
        random_sizes(rng, 20),
        random_sizes(rng, 40),
    ]
}

#[test]
fn block_solve_matches_the_band_solve_and_faer() {
    let mut rng = Lcg(0x5eed_b001);
    for sizes in partitions(&mut rng) {
        for kind in ["dominant", "gram", "laplacian"] {
            let a = match kind {
                "dominant" => dominant(&mut rng, &sizes),
                "gram" => gram(&mut rng, &sizes),
                _ => shifted_laplacian(&sizes),
            };
            let n = a.n();
            let block = BlockCholesky::factor(&BlockTri::from_band(&a, &sizes).unwrap()).unwrap();
            let band = BandCholesky::factor(&a).unwrap();
            let ad = dense(&a);
            let b: Vec<f64> = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
            let mut x = b.clone();
            block.solve_in_place(&mut x);
            let mut xb = b.clone();
            band.solve_in_place(&mut xb);
            let xf = ad
                .llt(Side::Lower)
                .unwrap()
                .solve(Mat::from_fn(n, 1, |i, _| b[i]));
            let xf: Vec<f64> = (0..n).map(|i| xf[(i, 0)]).collect();

            let eig = ad.self_adjoint_eigenvalues(Side::Lower).unwrap();
            let (lmin, lmax) = (eig[0], eig[n - 1]);
            let kappa = lmax / lmin;
            let trace: f64 = (0..n).map(|i| a.get(i, i)).sum();
            // Backward errors, normwise: (A + ΔA) x̂ = b with ‖ΔA‖₂ ≤ ε ‖A‖₂.
            // Band and dense Cholesky (Higham, Accuracy and Stability, 2nd ed., Thm 10.4, inner
            // products of length k): ‖ΔA‖₂ ≤ γ_{3k+1} ‖|L||Lᵀ|‖₂ ≤ γ_{3k+1} tr A.
            let eps_chol = |k: usize| gamma(3 * k + 1) * trace / lmax;
            // Block solve: each block step applies stored G_k⁻¹, H_k, J_k (each from a backward
            // stable substitution with G_k) by products of length ≤ 2 s_max; multiplying by an
            // explicit inverse instead of substituting is backward stable only up to κ(G_k)
            // (Higham §14.2: |X̂G − I| ≤ c_s u |X̂||G|), so the sweeps are as if L had relative
            // block perturbations ≤ γ_{3·2s_max+1} (1 + κ(G_k)). For SPD A every Schur
            // complement has κ(S_k) ≤ κ(A) (its spectrum lies in A's), so κ(G_k) ≤ √κ(A).
            let s_max = *sizes.iter().max().unwrap();
            let eps_block = gamma(6 * s_max + 1) * (1.0 + kappa.sqrt()) * trace / lmax;
            let fwd = |e: f64| kappa * e / (1.0 - kappa * e);
            assert!(
                fwd(eps_block) < 1e-3,
                "test matrix too badly conditioned: κ {kappa:e}"
            );

            let mut r = b.clone();
            a.mul_vec_add(-1.0, &x, &mut r);
            let back = norm2(&r) / (lmax * norm2(&x));
            let rel = |p: &[f64], q: &[f64]| {
                let d: Vec<f64> = p.iter().zip(q).map(|(s, t)| s - t).collect();
                norm2(&d) / norm2(q)
            };
            let (vs_faer, vs_band) = (rel(&x, &xf), rel(&x, &xb));
            let w = a.kd() + 1;
            eprintln!(
                "{kind} {} blocks, n {n}: κ {kappa:.1e}, backward {back:.1e} (bound {eps_block:.1e}), \
                 vs faer {vs_faer:.1e} (bound {:.1e}), vs band {vs_band:.1e} (bound {:.1e})",
                sizes.len(),
                fwd(eps_block) + fwd(eps_chol(n)),
                fwd(eps_block) + fwd(eps_chol(w)),
            );
            // The residual of the computed solution is ΔA x̂.
            assert!(
                back <= eps_block,
                "{kind} {sizes:?}: backward error {back:e} above {eps_block:e}"
            );
            // Each solution within κ ε / (1 − κ ε) of the exact one (Higham §7.1), so the
            // difference of two within the sum.
            assert!(
                vs_faer <= fwd(eps_block) + fwd(eps_chol(n)),
                "{kind} {sizes:?}: block vs faer {vs_faer:e}"
            );
            assert!(
                vs_band <= fwd(eps_block) + fwd(eps_chol(w)),
                "{kind} {sizes:?}: block vs band {vs_band:e}"
            );
        }
    }
}

#[test]
fn block_solve_commutes_exactly_with_scaling_by_powers_of_two() {
    // Â = D A D, b̂ = D b with D = diag(2^e_i) gives x̂ = D⁻¹ x. Scaling by a power of two is exact
    // and every operation of the factorisation and the solve (sums of products, divisions,
    // square roots of pivots scaled by 4^e) maps exactly onto the unscaled one, so the block
    // solve, like a Cholesky solve, is blind to the units of the DOFs: bit for bit.
    let mut rng = Lcg(0x5eed_b002);
    let mut sizes = vec![10];
    sizes.extend((0..30).map(|s| if s % 7 == 3 { 8 } else { 6 }));
    let a = gram(&mut rng, &sizes);
    let n = a.n();
    let e: Vec<i32> = (0..n).map(|_| (rng.range(-20.0, 20.0)) as i32).collect();
    let d: Vec<f64> = e.iter().map(|&e| 2.0_f64.powi(e)).collect();
    let mut scaled = SymBand::zeros(n, a.kd());
    for i in 0..n {
        for j in i.saturating_sub(a.kd())..=i {
            let v = a.get(i, j);
            if v != 0.0 {
                scaled.add(i, j, d[i] * v * d[j]);
            }
        }
    }
    let b: Vec<f64> = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
    let solve = |m: &SymBand, rhs: Vec<f64>| {
        let mut x = rhs;
        BlockCholesky::factor(&BlockTri::from_band(m, &sizes).unwrap())
            .unwrap()
            .solve_in_place(&mut x);
        x
    };
    let x = solve(&a, b.clone());
    let xs = solve(&scaled, b.iter().zip(&d).map(|(bi, di)| bi * di).collect());
    for i in 0..n {
        assert_eq!(xs[i], x[i] / d[i], "DOF {i}");
    }
}

#[test]
fn block_products_match_the_band_product_to_rounding() {
    let mut rng = Lcg(0x5eed_b003);
    for sizes in partitions(&mut rng) {
        let a = dominant(&mut rng, &sizes);
        let c = gram(&mut rng, &sizes);
        let n = a.n();
        let (ab, cb) = (
            BlockTri::from_band(&a, &sizes).unwrap(),
            BlockTri::from_band(&c, &sizes).unwrap(),
        );
        for i in 0..n {
            for j in 0..n {
                assert_eq!(ab.get(i, j), a.get(i, j), "entry ({i}, {j})");
            }
        }
        let x: Vec<f64> = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
        let z: Vec<f64> = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
        let y0: Vec<f64> = (0..n).map(|_| rng.range(-1.0, 1.0)).collect();
        let abs_prod = |m: &SymBand, v: &[f64]| {
            let mut abs_m = SymBand::zeros(n, m.kd());
            for i in 0..n {
                for j in i.saturating_sub(m.kd())..=i {
                    let e = m.get(i, j).abs();
                    if e != 0.0 {
                        abs_m.add(i, j, e);
                    }
                }
            }
            let mut out = vec![0.0; n];
            abs_m.mul_vec_add(1.0, &v.iter().map(|t| t.abs()).collect::<Vec<_>>(), &mut out);
            out
        };
        let (ax_abs, cz_abs) = (abs_prod(&a, &x), abs_prod(&c, &z));
        let alpha = -0.75;

        // y0 + α A x: each entry is a sum of at most 3·MAX_BLOCK products (block) or 2 kd + 1
        // (band), then scaled and added to y0: |fl − exact| ≤ γ_{m+2} (|y0| + |α||A||x|), so the
        // two differ by at most the sum of their bounds.
        let mut y_block = y0.clone();
        ab.mul_vec_add(alpha, &x, &mut y_block);
        let mut y_band = y0.clone();
        a.mul_vec_add(alpha, &x, &mut y_band);
        let m_band = 2 * a.kd() + 1;
        for i in 0..n {
            let tol =
                (gamma(3 * MAX_BLOCK + 2) + gamma(m_band + 2)) * (y0[i].abs() + alpha.abs() * ax_abs[i]);
            let d = (y_block[i] - y_band[i]).abs();
            assert!(
                d <= tol,
                "{sizes:?}, row {i}: A x differs by {d:e} (bound {tol:e})"
            );
        }

        // y0 + α (A x + C z), fused: sums of at most 3·MAX_BLOCK terms each, their sum, the
        // scaling and the addition; the band reference adds the two products one after the other.
        let mut y_fused = y0.clone();
        BlockTri::fused_mul_vec_add(alpha, &ab, &x, &cb, &z, &mut y_fused);
        let mut y_ref = y0.clone();
        a.mul_vec_add(alpha, &x, &mut y_ref);
        c.mul_vec_add(alpha, &z, &mut y_ref);
        let m_ref = 2 * a.kd().max(c.kd()) + 1;
        let mut worst = 0.0_f64;
        for i in 0..n {
            let scale = y0[i].abs() + alpha.abs() * (ax_abs[i] + cz_abs[i]);
            let tol = (gamma(3 * MAX_BLOCK + 3) + gamma(2 * m_ref + 4)) * scale;
            let d = (y_fused[i] - y_ref[i]).abs();
            assert!(
                d <= tol,
                "{sizes:?}, row {i}: fused product differs by {d:e} (bound {tol:e})"
            );
            worst = worst.max(d / scale);
        }
        eprintln!(
            "{} blocks: fused product vs band, worst {worst:.1e} of |y0| + |α|(|A||x| + |C||z|)",
            sizes.len()
        );
    }
}

#[test]
fn a_band_that_is_not_block_tridiagonal_is_refused() {
    // Blocks [2, 2, 2]: DOF 4 (block 2) and DOF 1 (block 0) are not neighbours.
    let mut a = SymBand::zeros(6, 3);
    for i in 0..6 {
        a.add(i, i, 4.0);
    }
    a.add(4, 1, 0.5);
    assert_eq!(
        BlockTri::from_band(&a, &[2, 2, 2]).unwrap_err(),
        IntegratorError::NotBlockTridiagonal {
            what: "the matrix",
            row: 4,
            col: 1,
            value: 0.5,
            row_block: 2,
            col_block: 0,
        }
    );
    // The same band is block tridiagonal for [3, 3]: accepted.
    assert!(BlockTri::from_band(&a, &[3, 3]).is_ok());
    // A stored zero outside the pattern is not a coupling.
    let mut z = a.clone();
    z.add(4, 1, -0.5);
    assert!(BlockTri::from_band(&z, &[2, 2, 2]).is_ok());
    // Sizes that do not partition the matrix.
    assert_eq!(
        BlockTri::from_band(&a, &[2, 2]).unwrap_err(),
        IntegratorError::DimensionMismatch {
            what: "the sum of the block sizes",
            expected: 6,
            found: 4
        }
    );
    assert_eq!(
        BlockTri::from_band(&a, &[6, 0]).unwrap_err(),
        IntegratorError::InvalidBlockSize {
            block: 1,
            size: 0,
            max: MAX_BLOCK
        }
    );
}

#[test]
fn indefinite_matrix_fails_at_the_same_row_as_the_band_factorisation() {
    let mut rng = Lcg(0x5eed_b004);
    let sizes = [10, 6, 6, 8, 6, 6];
    for row in [0, 9, 10, 23, 41] {
        let mut a = dominant(&mut rng, &sizes);
        // The pivot of `row` is a(row,row) − Σ L(row,k)² < a(row,row); subtracting 2·a(row,row)
        // makes it negative and leaves every earlier pivot as it was.
        let d = a.get(row, row);
        a.add(row, row, -2.0 * d);
        let block = BlockCholesky::factor(&BlockTri::from_band(&a, &sizes).unwrap());
        let band = BandCholesky::factor(&a);
        match (block, band) {
            (
                Err(IntegratorError::NotPositiveDefinite { row: r, pivot }),
                Err(IntegratorError::NotPositiveDefinite { row: rb, .. }),
            ) => {
                assert_eq!((r, rb), (row, row));
                assert!(pivot < 0.0);
            }
            other => panic!("expected both to fail at row {row}, got {other:?}"),
        }
    }
}

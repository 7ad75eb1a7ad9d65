//! Block Cholesky factorisation `A = L Lᵀ` of a [`BlockTri`] matrix, with explicit inverses of the
//! diagonal factors, and its solve.
//!
//! `L` is block lower bidiagonal: diagonal blocks `G_k` (lower triangular, the Cholesky factors of
//! the Schur complements `S_k = A_kk − E_k E_kᵀ`) and sub-diagonal blocks `E_k = A_{k,k−1} G_{k−1}⁻ᵀ`.
//! The two sweeps of a solve are
//!
//! - forward, `L y = b`: `y_k = G_k⁻¹ b_k − H_k y_{k−1}` with `H_k = G_k⁻¹ E_k`;
//! - backward, `Lᵀ x = y`: `x_k = G_k⁻ᵀ y_k − J_k x_{k+1}` with `J_k = G_k⁻ᵀ E_{k+1}ᵀ`.
//!
//! Why: the band solve ([`crate::BandCholesky`]) is a chain of scalar recurrences, each row waiting
//! for the one before it (its time per DOF is in docs/performance.md). Here each block step is two
//! small dense products, stored as one strip `[G_k⁻¹ | −H_k]` (forward) or `[G_k⁻ᵀ | −J_k]`
//! (backward), column by column, applied in the axpy form of [`crate::blocktri`]: the product with
//! the block's own right-hand side does not depend on the previous block, and the only chain from
//! one block to the next is the short product with its neighbour's result, so the sweeps run at
//! the machine's multiply–add throughput instead of its latency, and no division is left. Like
//! the products, the sweeps run an AVX copy when the CPU has one, with the same bits.
//!
//! `G_k⁻¹` is lower triangular and `G_k⁻ᵀ` upper (its strictly upper entries are exact `+0`:
//! substitution into the identity never makes anything else there, tested), so every copy of
//! the sweeps leaves that triangle out (`kernels::portable::axpy_tri`): 15 of the 72 entries of a 6-row
//! block's strip. On finite input that gives the dense products' bits (a left-out term is `±0`,
//! added to a sum that is never `−0`); with an infinite or NaN entry the dense products would
//! turn the zeros into NaN, and all copies still agree with each other (tested).
//!
//! Accuracy: `G_k⁻¹`, `H_k` and `J_k` are each computed by triangular substitution with `G_k`
//! (backward stable, column by column). Applying an explicit inverse instead of substituting adds
//! an error of order `κ(G_k) u` per block (Higham, Accuracy and Stability of Numerical Algorithms,
//! 2nd ed., §14.2); for an SPD matrix `κ(G_k)² = κ(S_k) ≤ κ(A)` (the Schur complement's spectrum
//! lies inside A's), so the solve is as accurate as the band solve up to a factor `κ(A)^{1/2}` at
//! most, and in practice (well-conditioned node blocks) a small constant. The tests bound it.

use crate::blocktri::{BlockTri, Partition};
use crate::error::IntegratorError;
use crate::kernels::portable::{
    axpy_cols, axpy_cols_lanes, axpy_tri, axpy_tri_lanes, block_mut, store_lanes,
};
use crate::kernels::{avx_available, by_block_size, by_block_size_lanes, by_lane_chunk, MAX_BLOCK};

/// The block Cholesky factor of a symmetric positive definite [`BlockTri`] matrix, stored as the
/// strips of its two solve sweeps (see the module docs).
#[derive(Debug, Clone)]
pub struct BlockCholesky {
    part: Partition,
    /// Strip k of the forward sweep, `[G_k⁻¹ | −H_k]`: `s_k` rows, `s_k + s_{k−1}` columns.
    fwd: Vec<f64>,
    fwd_starts: Vec<usize>,
    /// Strip k of the backward sweep, `[G_k⁻ᵀ | −J_k]`: `s_k` rows, `s_k + s_{k+1}` columns.
    bwd: Vec<f64>,
    bwd_starts: Vec<usize>,
    /// The diagonal factor blocks `G_k` (`s_k × s_k` each, column-major, block k at
    /// `diag_starts[k]`): what [`BlockCholesky::refactor_blocks`] resumes from.
    diag: Vec<f64>,
    diag_starts: Vec<usize>,
}

/// A dense column-major block of at most `MAX_BLOCK × MAX_BLOCK` (factorisation scratch).
#[derive(Clone, Copy)]
struct Dense {
    rows: usize,
    cols: usize,
    v: [f64; MAX_BLOCK * MAX_BLOCK],
}

impl Dense {
    fn zeros(rows: usize, cols: usize) -> Dense {
        Dense {
            rows,
            cols,
            v: [0.0; MAX_BLOCK * MAX_BLOCK],
        }
    }
    #[inline]
    fn at(&self, i: usize, j: usize) -> f64 {
        self.v[j * self.rows + i]
    }
    #[inline]
    fn set(&mut self, i: usize, j: usize, x: f64) {
        self.v[j * self.rows + i] = x;
    }
    /// Writes `s · self` into `out` column by column (`rows × cols` values).
    fn store(&self, s: f64, out: &mut [f64]) {
        for j in 0..self.cols {
            for i in 0..self.rows {
                out[j * self.rows + i] = s * self.at(i, j);
            }
        }
    }
    /// True when `stored` holds this block as [`Dense::store`] with 1 writes it, bit for bit.
    fn equals_bits(&self, stored: &[f64]) -> bool {
        (0..self.cols)
            .all(|j| (0..self.rows).all(|i| stored[j * self.rows + i].to_bits() == self.at(i, j).to_bits()))
    }
    /// The `rows × cols` block stored column by column in `values` ([`Dense::store`] with 1).
    fn load(rows: usize, cols: usize, values: &[f64]) -> Dense {
        let mut d = Dense::zeros(rows, cols);
        d.v[..rows * cols].copy_from_slice(&values[..rows * cols]);
        d
    }
    fn transpose(&self) -> Dense {
        let mut t = Dense::zeros(self.cols, self.rows);
        for j in 0..self.cols {
            for i in 0..self.rows {
                t.set(j, i, self.at(i, j));
            }
        }
        t
    }
}

/// `X = G⁻¹ B` for lower triangular `G` (forward substitution, column by column of B).
fn lower_solve(g: &Dense, b: &Dense) -> Dense {
    let mut x = *b;
    for c in 0..b.cols {
        for i in 0..g.rows {
            let mut s = x.at(i, c);
            for p in 0..i {
                s -= g.at(i, p) * x.at(p, c);
            }
            x.set(i, c, s / g.at(i, i));
        }
    }
    x
}

/// `X = G⁻ᵀ B` for lower triangular `G` (back substitution with `Gᵀ`, column by column of B).
fn lower_transpose_solve(g: &Dense, b: &Dense) -> Dense {
    let mut x = *b;
    for c in 0..b.cols {
        for i in (0..g.rows).rev() {
            let mut s = x.at(i, c);
            for p in (i + 1)..g.rows {
                s -= g.at(p, i) * x.at(p, c);
            }
            x.set(i, c, s / g.at(i, i));
        }
    }
    x
}

impl BlockCholesky {
    /// Factorises `a = L Lᵀ`.
    ///
    /// # Errors
    /// [`IntegratorError::NotPositiveDefinite`] at the first pivot that is not strictly positive
    /// and finite, with its global row (the same row and, up to rounding, the same pivot as
    /// [`crate::BandCholesky::factor`]: the Cholesky factor is unique).
    pub fn factor(a: &BlockTri) -> Result<BlockCholesky, IntegratorError> {
        let part = a.partition().clone();
        let nb = part.n_blocks();
        let mut fwd_starts = Vec::with_capacity(nb + 1);
        let mut bwd_starts = Vec::with_capacity(nb + 1);
        fwd_starts.push(0);
        bwd_starts.push(0);
        for k in 0..nb {
            let s = part.size(k);
            let prev = if k > 0 { part.size(k - 1) } else { 0 };
            let next = if k + 1 < nb { part.size(k + 1) } else { 0 };
            fwd_starts.push(fwd_starts[k] + s * (s + prev));
            bwd_starts.push(bwd_starts[k] + s * (s + next));
        }
        let mut diag_starts = Vec::with_capacity(nb + 1);
        diag_starts.push(0);
        for k in 0..nb {
            diag_starts.push(diag_starts[k] + part.size(k) * part.size(k));
        }
        let mut factor = BlockCholesky {
            fwd: vec![0.0; fwd_starts[nb]],
            bwd: vec![0.0; bwd_starts[nb]],
            diag: vec![0.0; diag_starts[nb]],
            part,
            fwd_starts,
            bwd_starts,
            diag_starts,
        };
        factor.factor_blocks_until(a, 0, None)?;
        Ok(factor)
    }

    /// Refactorises in place for `a`, a matrix with this factor's partition that equals the one
    /// factorised in every block row but those of `changed` (sorted, not empty; block row `k`
    /// holds `A_{k,k−1}` and `A_kk`): the blocks before the first depend on the rows before it
    /// only and are kept, and after every block `k` whose recomputed `G_k` has the bits it had,
    /// the blocks up to the next changed row are kept too, since each of them depends only on
    /// `G_k` and on rows of `a` that did not change. On a track the change of `G` made by a local change decays
    /// along the Schur complements' recursion (their fixed point attracts), so the factor is
    /// redone over a few tens of blocks past each change instead of to the end; where it never
    /// settles to the same bits it is redone to the end. Either way the result is bit for bit
    /// `BlockCholesky::factor(a)`. Returns the number of blocks recomputed.
    ///
    /// # Errors
    /// Those of [`BlockCholesky::factor`] (the factor is then unusable).
    ///
    /// # Panics
    /// When `a`'s partition is not this factor's, or `changed` is empty or out of range.
    pub fn refactor_blocks(&mut self, a: &BlockTri, changed: &[usize]) -> Result<usize, IntegratorError> {
        assert_eq!(a.partition(), &self.part, "another partition");
        assert!(
            !changed.is_empty()
                && changed.windows(2).all(|w| w[0] < w[1])
                && changed[changed.len() - 1] < self.part.n_blocks(),
            "changed block rows must be sorted, distinct, in range and not none"
        );
        self.factor_blocks_until(a, changed[0], Some(changed))
    }

    /// Computes the factor's blocks of block rows `first ..` from `a` (those before `first`
    /// already computed); with `changed` (sorted block rows, the first `first`), skips from
    /// every block whose `G_k` keeps its stored bits to the next changed block row (the blocks
    /// between are those stored: [`BlockCholesky::refactor_blocks`]). Returns the number of
    /// blocks computed.
    fn factor_blocks_until(
        &mut self,
        a: &BlockTri,
        first: usize,
        changed: Option<&[usize]>,
    ) -> Result<usize, IntegratorError> {
        let part = &self.part;
        let nb = part.n_blocks();
        let (fwd, bwd, diag) = (&mut self.fwd, &mut self.bwd, &mut self.diag);
        let (fwd_starts, bwd_starts, diag_starts) = (&self.fwd_starts, &self.bwd_starts, &self.diag_starts);
        let stored_g = |k: usize, diag: &[f64]| {
            if k > 0 {
                let p = part.size(k - 1);
                Dense::load(p, p, &diag[diag_starts[k - 1]..diag_starts[k]])
            } else {
                Dense::zeros(0, 0)
            }
        };
        let mut g_prev = stored_g(first, diag);
        let (mut k, mut computed) = (first, 0);
        while k < nb {
            let (s, o) = (part.size(k), part.offset(k));
            let (lo, _) = part.window(k);
            let strip = a.strip(k);
            // S = A_kk − E_k E_kᵀ, E_k = A_{k,k−1} G_{k−1}⁻ᵀ (rows of E solved as columns of Eᵀ).
            let mut sk = Dense::zeros(s, s);
            for j in 0..s {
                for i in 0..s {
                    sk.set(i, j, strip[(o - lo + j) * s + i]);
                }
            }
            let e = if k > 0 {
                let p = part.size(k - 1);
                let mut b = Dense::zeros(s, p);
                for j in 0..p {
                    for i in 0..s {
                        b.set(i, j, strip[j * s + i]);
                    }
                }
                let e = lower_solve(&g_prev, &b.transpose()).transpose();
                for j in 0..s {
                    for i in j..s {
                        let mut d = sk.at(i, j);
                        for q in 0..p {
                            d -= e.at(i, q) * e.at(j, q);
                        }
                        sk.set(i, j, d);
                    }
                }
                Some(e)
            } else {
                None
            };
            // G = chol(S), lower triangle of S only.
            let mut g = Dense::zeros(s, s);
            for j in 0..s {
                let mut d = sk.at(j, j);
                for q in 0..j {
                    d -= g.at(j, q) * g.at(j, q);
                }
                if !(d > 0.0 && d.is_finite()) {
                    return Err(IntegratorError::NotPositiveDefinite { row: o + j, pivot: d });
                }
                let d = d.sqrt();
                g.set(j, j, d);
                for i in (j + 1)..s {
                    let mut v = sk.at(i, j);
                    for q in 0..j {
                        v -= g.at(i, q) * g.at(j, q);
                    }
                    g.set(i, j, v / d);
                }
            }
            let mut eye = Dense::zeros(s, s);
            for i in 0..s {
                eye.set(i, i, 1.0);
            }
            let ginv = lower_solve(&g, &eye);
            let f = &mut fwd[fwd_starts[k]..fwd_starts[k + 1]];
            ginv.store(1.0, &mut f[..s * s]);
            let bk = &mut bwd[bwd_starts[k]..bwd_starts[k + 1]];
            ginv.transpose().store(1.0, &mut bk[..s * s]);
            if let Some(e) = e {
                // −H_k = −G_k⁻¹ E_k into the forward strip k; −J_{k−1} = −G_{k−1}⁻ᵀ E_kᵀ into
                // the backward strip k − 1.
                lower_solve(&g, &e).store(-1.0, &mut f[s * s..]);
                let p = part.size(k - 1);
                let bp = &mut bwd[bwd_starts[k - 1]..bwd_starts[k]];
                lower_transpose_solve(&g_prev, &e.transpose()).store(-1.0, &mut bp[p * p..]);
            }
            let stored = &mut diag[diag_starts[k]..diag_starts[k + 1]];
            let settled = changed.is_some() && g.equals_bits(stored);
            g.store(1.0, stored);
            computed += 1;
            match changed {
                // G_k as it was: the blocks up to the next changed block row are those stored.
                Some(rows) if settled => {
                    let next = rows.partition_point(|&c| c <= k);
                    let Some(&c) = rows.get(next) else { break };
                    k = c;
                    g_prev = stored_g(k, diag);
                }
                _ => {
                    g_prev = g;
                    k += 1;
                }
            }
        }
        Ok(computed)
    }

    /// Order of the factorised matrix.
    pub fn n(&self) -> usize {
        self.part.n()
    }

    /// The block sizes of the partition.
    pub fn block_sizes(&self) -> &[usize] {
        self.part.sizes()
    }

    pub(crate) fn partition(&self) -> &Partition {
        &self.part
    }

    /// Solves `A x = b`, overwriting `b` with `x`. Allocates nothing.
    pub fn solve_in_place(&self, b: &mut [f64]) {
        assert_eq!(b.len(), self.n(), "right-hand side of the wrong length");
        #[cfg(target_arch = "x86_64")]
        if avx_available() {
            // SAFETY: the only precondition of an AVX function is a CPU with AVX, checked above.
            unsafe { self.solve_avx(b) };
            return;
        }
        self.solve_blocks(b);
    }

    /// [`BlockCholesky::solve_blocks`] compiled with AVX (same bits; see `kernels::avx_available`).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    pub(crate) fn solve_avx(&self, b: &mut [f64]) {
        self.solve_blocks(b);
    }

    /// The two sweeps of [`BlockCholesky::solve_in_place`] (length checked by the caller).
    #[inline(always)]
    pub(crate) fn solve_blocks(&self, b: &mut [f64]) {
        let nb = self.part.n_blocks();
        for k in 0..nb {
            let prev = self.part.offset(k.saturating_sub(1));
            let o = self.part.offset(k);
            let strip = &self.fwd[self.fwd_starts[k]..self.fwd_starts[k + 1]];
            by_block_size!(self.part.size(k), forward_block(strip, b, prev, o));
        }
        for k in (0..nb).rev() {
            let (o, hi) = (self.part.offset(k), self.part.offset((k + 2).min(nb)));
            let strip = &self.bwd[self.bwd_starts[k]..self.bwd_starts[k + 1]];
            by_block_size!(self.part.size(k), backward_block(strip, b, o, hi));
        }
    }
}

impl BlockCholesky {
    /// [`BlockCholesky::solve_in_place`] for `lanes` right-hand sides at once, stored interleaved:
    /// entry `(dof i, lane l)` of `b` is at `i · lanes + l`. Each lane gets exactly the
    /// single-vector solution, bit for bit (the same products, summed in the same order; the
    /// lanes share the loads of the factor and their chains of block steps run side by side).
    /// Allocates nothing.
    ///
    /// # Panics
    /// When `lanes` is 0 or `b` is not `n · lanes` long.
    pub fn solve_in_place_batch(&self, b: &mut [f64], lanes: usize) {
        self.solve_in_place_batch_with(b, lanes, avx_available());
    }

    /// [`BlockCholesky::solve_in_place_batch`] with the AVX copy allowed (`avx`, when the CPU has
    /// it) or not (the portable copy; the same bits).
    pub(crate) fn solve_in_place_batch_with(&self, b: &mut [f64], lanes: usize, avx: bool) {
        assert!(lanes > 0, "a batch of no lanes");
        assert_eq!(b.len(), self.n() * lanes, "right-hand sides of the wrong length");
        if lanes == 1 {
            // The plain layout: the single-vector sweeps (the same operations per entry).
            #[cfg(target_arch = "x86_64")]
            if avx && avx_available() {
                // SAFETY: the only precondition of an AVX function is a CPU with AVX, checked.
                unsafe { self.solve_avx(b) };
                return;
            }
            self.solve_blocks(b);
            return;
        }
        #[cfg(target_arch = "x86_64")]
        if avx && avx_available() {
            // SAFETY: the only precondition of an AVX function is a CPU with AVX, checked above.
            unsafe { self.solve_batch_avx(b, lanes) };
            return;
        }
        by_lane_chunk!(lanes, solve_batch_blocks(self, b, lanes));
    }

    /// [`solve_batch_blocks`] compiled with AVX (same bits; see `kernels::avx_available`).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn solve_batch_avx(&self, b: &mut [f64], lanes: usize) {
        use crate::kernels::avx::vectors_per_chunk;
        match vectors_per_chunk(lanes) {
            2 => solve_avx_lanes::sweeps::<2>(self, b, lanes),
            1 => solve_avx_lanes::sweeps::<1>(self, b, lanes),
            _ => by_lane_chunk!(lanes, solve_batch_blocks(self, b, lanes)),
        }
    }
}

/// The sweeps of [`BlockCholesky::solve_in_place_batch`] in AVX registers (see
/// `kernels::avx`: the same operations in the same order as the portable code).
#[cfg(target_arch = "x86_64")]
pub(crate) mod solve_avx_lanes {
    use core::arch::x86_64::_mm256_setzero_pd;

    use super::BlockCholesky;
    use crate::kernels::avx::{axpy_cols, axpy_tri, store_rows};
    use crate::kernels::by_block_size_lanes;

    /// [`super::solve_batch_blocks`] with `4·V` lanes per chunk.
    #[target_feature(enable = "avx")]
    pub(super) fn sweeps<const V: usize>(f: &BlockCholesky, b: &mut [f64], lanes: usize) {
        for k in 0..f.part.n_blocks() {
            forward_step::<V>(f, k, b, lanes);
        }
        backward_sweep::<V>(f, b, lanes);
    }

    /// Block `k` of the forward sweep.
    #[inline]
    #[target_feature(enable = "avx")]
    fn forward_step<const V: usize>(f: &BlockCholesky, k: usize, b: &mut [f64], lanes: usize) {
        by_block_size_lanes!(f.part.size(k), V, forward_block(f, k, b, lanes));
    }

    /// Block `k` of the forward sweep, whose size is `R` (the caller's dispatch).
    #[inline]
    #[target_feature(enable = "avx")]
    pub(crate) fn forward_block<const R: usize, const V: usize>(
        f: &BlockCholesky,
        k: usize,
        b: &mut [f64],
        lanes: usize,
    ) {
        assert_eq!(f.part.size(k), R, "block {k} is not of {R} rows");
        let prev = f.part.offset(k.saturating_sub(1));
        let o = f.part.offset(k);
        let strip = &f.fwd[f.fwd_starts[k]..f.fwd_starts[k + 1]];
        forward::<R, V>(strip, b, prev, o, lanes);
    }

    /// The backward sweep (after the forward one).
    #[target_feature(enable = "avx")]
    pub(crate) fn backward_sweep<const V: usize>(f: &BlockCholesky, b: &mut [f64], lanes: usize) {
        let nb = f.part.n_blocks();
        for k in (0..nb).rev() {
            let (o, hi) = (f.part.offset(k), f.part.offset((k + 2).min(nb)));
            let strip = &f.bwd[f.bwd_starts[k]..f.bwd_starts[k + 1]];
            by_block_size_lanes!(f.part.size(k), V, backward(strip, b, o, hi, lanes));
        }
    }

    /// [`super::forward_block_lanes`] in registers.
    #[inline]
    #[target_feature(enable = "avx")]
    fn forward<const R: usize, const V: usize>(
        strip: &[f64],
        b: &mut [f64],
        prev: usize,
        o: usize,
        lanes: usize,
    ) {
        let (ginv, minus_h) = strip.split_at(R * R);
        let (head, own) = b.split_at_mut(o * lanes);
        let own = &mut own[..R * lanes];
        let before = &head[prev * lanes..];
        for c in (0..lanes).step_by(4 * V) {
            let mut acc = [[_mm256_setzero_pd(); V]; R];
            axpy_tri::<R, V, true>(&mut acc, ginv, own, lanes, c);
            axpy_cols::<R, V>(&mut acc, minus_h, before, lanes, c);
            store_rows::<R, V>(&acc, own, lanes, c);
        }
    }

    /// [`super::backward_block_lanes`] in registers.
    #[inline]
    #[target_feature(enable = "avx")]
    fn backward<const R: usize, const V: usize>(
        strip: &[f64],
        b: &mut [f64],
        o: usize,
        hi: usize,
        lanes: usize,
    ) {
        let window = &mut b[o * lanes..hi * lanes];
        let (ginv_t, minus_j) = strip.split_at(R * R);
        for c in (0..lanes).step_by(4 * V) {
            let mut acc = [[_mm256_setzero_pd(); V]; R];
            axpy_tri::<R, V, false>(&mut acc, ginv_t, &window[..R * lanes], lanes, c);
            axpy_cols::<R, V>(&mut acc, minus_j, &window[R * lanes..], lanes, c);
            store_rows::<R, V>(&acc, &mut window[..R * lanes], lanes, c);
        }
    }
}

/// The two sweeps of [`BlockCholesky::solve_in_place_batch`], `W` lanes at a time (checked by
/// the caller).
#[inline(always)]
fn solve_batch_blocks<const W: usize>(f: &BlockCholesky, b: &mut [f64], lanes: usize) {
    let nb = f.part.n_blocks();
    for k in 0..nb {
        let prev = f.part.offset(k.saturating_sub(1));
        let o = f.part.offset(k);
        let strip = &f.fwd[f.fwd_starts[k]..f.fwd_starts[k + 1]];
        by_block_size_lanes!(f.part.size(k), W, forward_block_lanes(strip, b, prev, o, lanes));
    }
    for k in (0..nb).rev() {
        let (o, hi) = (f.part.offset(k), f.part.offset((k + 2).min(nb)));
        let strip = &f.bwd[f.bwd_starts[k]..f.bwd_starts[k + 1]];
        by_block_size_lanes!(f.part.size(k), W, backward_block_lanes(strip, b, o, hi, lanes));
    }
}

/// [`forward_block`] on interleaved rows, `W` lanes at a time: the product with `b_k` first,
/// then with `y_{k−1}`, in one accumulator per entry (as the single-vector sweep).
#[inline(always)]
fn forward_block_lanes<const R: usize, const W: usize>(
    strip: &[f64],
    b: &mut [f64],
    prev: usize,
    o: usize,
    lanes: usize,
) {
    let (ginv, minus_h) = strip.split_at(R * R);
    let (head, own) = b.split_at_mut(o * lanes);
    let own = &mut own[..R * lanes];
    let before = &head[prev * lanes..];
    for c in (0..lanes).step_by(W) {
        let mut acc = [[0.0; W]; R];
        axpy_tri_lanes::<R, W, true>(&mut acc, ginv, own, lanes, c);
        axpy_cols_lanes::<R, W>(&mut acc, minus_h, before, lanes, c);
        store_lanes::<R, W>(&acc, own, lanes, c);
    }
}

/// [`backward_block`] on interleaved rows, `W` lanes at a time, over the window `[y_k, x_{k+1}]`.
#[inline(always)]
fn backward_block_lanes<const R: usize, const W: usize>(
    strip: &[f64],
    b: &mut [f64],
    o: usize,
    hi: usize,
    lanes: usize,
) {
    let window = &mut b[o * lanes..hi * lanes];
    let (ginv_t, minus_j) = strip.split_at(R * R);
    for c in (0..lanes).step_by(W) {
        let mut acc = [[0.0; W]; R];
        axpy_tri_lanes::<R, W, false>(&mut acc, ginv_t, &window[..R * lanes], lanes, c);
        axpy_cols_lanes::<R, W>(&mut acc, minus_j, &window[R * lanes..], lanes, c);
        store_lanes::<R, W>(&acc, &mut window[..R * lanes], lanes, c);
    }
}

/// `y_k = G_k⁻¹ b_k − H_k y_{k−1}` in place: block k of `b` is at `o`, `y_{k−1}` at `prev..o`.
/// The product with `b_k` comes first: it does not wait for `y_{k−1}`.
#[inline(always)]
fn forward_block<const R: usize>(strip: &[f64], b: &mut [f64], prev: usize, o: usize) {
    let (ginv, minus_h) = strip.split_at(R * R);
    let mut acc = [0.0; R];
    axpy_tri::<R, true>(&mut acc, ginv, &b[o..o + R]);
    axpy_cols(&mut acc, minus_h, &b[prev..o]);
    *block_mut::<R>(b, o) = acc;
}

/// `x_k = G_k⁻ᵀ y_k − J_k x_{k+1}` in place over the contiguous window `b[o..hi]` = `[y_k, x_{k+1}]`.
#[inline(always)]
fn backward_block<const R: usize>(strip: &[f64], b: &mut [f64], o: usize, hi: usize) {
    let (ginv_t, minus_j) = strip.split_at(R * R);
    let mut acc = [0.0; R];
    axpy_tri::<R, false>(&mut acc, ginv_t, &b[o..o + R]);
    axpy_cols(&mut acc, minus_j, &b[o + R..hi]);
    *block_mut::<R>(b, o) = acc;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::blocktri::tests::random_band;

    const SIZES: [usize; 10] = [10, 6, 6, 8, 6, 1, 16, 3, 6, 6];

    fn factor(seed: u64) -> BlockCholesky {
        let a = BlockTri::from_band(&random_band(&SIZES, seed), &SIZES).unwrap();
        BlockCholesky::factor(&a).unwrap()
    }

    /// The two sweeps with every product over the whole strip, the triangles' zeros included (the
    /// dense reference of the kernels that leave them out), in the same column order.
    fn dense_sweeps(f: &BlockCholesky, b: &mut [f64]) {
        let nb = f.part.n_blocks();
        let apply = |strip: &[f64], cols: Vec<usize>, o: usize, s: usize, b: &mut [f64]| {
            let mut acc = vec![0.0; s];
            for (j, &c) in cols.iter().enumerate() {
                for (i, acc) in acc.iter_mut().enumerate() {
                    *acc += strip[j * s + i] * b[c];
                }
            }
            b[o..o + s].copy_from_slice(&acc);
        };
        for k in 0..nb {
            let (s, o, prev) = (
                f.part.size(k),
                f.part.offset(k),
                f.part.offset(k.saturating_sub(1)),
            );
            let strip = &f.fwd[f.fwd_starts[k]..f.fwd_starts[k + 1]];
            apply(strip, (o..o + s).chain(prev..o).collect(), o, s, b);
        }
        for k in (0..nb).rev() {
            let (s, o, hi) = (f.part.size(k), f.part.offset(k), f.part.offset((k + 2).min(nb)));
            let strip = &f.bwd[f.bwd_starts[k]..f.bwd_starts[k + 1]];
            apply(strip, (o..hi).collect(), o, s, b);
        }
    }

    fn bits(v: &[f64]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    fn random_vector(n: usize, seed: u64) -> Vec<f64> {
        let mut state = seed;
        (0..n)
            .map(|_| {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
            })
            .collect()
    }

    /// `lanes` right-hand sides interleaved, and each lane's solution through `solve`.
    fn interleave(vs: &[Vec<f64>]) -> Vec<f64> {
        let (n, lanes) = (vs[0].len(), vs.len());
        (0..n * lanes).map(|e| vs[e % lanes][e / lanes]).collect()
    }

    #[test]
    fn the_triangles_the_sweeps_leave_out_hold_exact_positive_zeros() {
        let f = factor(3);
        let mut upper = 0;
        for k in 0..f.part.n_blocks() {
            let s = f.part.size(k);
            let fwd = &f.fwd[f.fwd_starts[k]..];
            let bwd = &f.bwd[f.bwd_starts[k]..];
            for j in 0..s {
                for i in 0..s {
                    // G_k⁻¹ (column-major) is lower triangular, G_k⁻ᵀ upper.
                    if i < j {
                        assert_eq!(fwd[j * s + i].to_bits(), 0, "G⁻¹ of block {k} at ({i}, {j})");
                        assert_ne!(bwd[j * s + i], 0.0, "G⁻ᵀ of block {k} at ({i}, {j})");
                        upper += 1;
                    }
                    if i > j {
                        assert_eq!(bwd[j * s + i].to_bits(), 0, "G⁻ᵀ of block {k} at ({i}, {j})");
                    }
                }
            }
        }
        assert!(upper > 100);
    }

    #[test]
    fn on_finite_input_every_copy_of_the_sweeps_gives_the_dense_products_bits() {
        let f = factor(5);
        let n = f.n();
        for seed in 0..4 {
            let b = random_vector(n, 100 + seed);
            let mut reference = b.clone();
            dense_sweeps(&f, &mut reference);
            let mut single = b.clone();
            f.solve_in_place(&mut single);
            assert_eq!(
                bits(&single),
                bits(&reference),
                "seed {seed}: the single-vector solve"
            );
            let mut portable = b.clone();
            f.solve_blocks(&mut portable);
            assert_eq!(
                bits(&portable),
                bits(&reference),
                "seed {seed}: the portable copy"
            );
        }
        for lanes in [3, 4, 8, 12, 16] {
            let vs: Vec<Vec<f64>> = (0..lanes).map(|l| random_vector(n, 200 + l as u64)).collect();
            let expected: Vec<Vec<f64>> = vs
                .iter()
                .map(|v| {
                    let mut r = v.clone();
                    dense_sweeps(&f, &mut r);
                    r
                })
                .collect();
            for avx in [false, true] {
                let mut xs = interleave(&vs);
                f.solve_in_place_batch_with(&mut xs, lanes, avx);
                assert_eq!(
                    bits(&xs),
                    bits(&interleave(&expected)),
                    "{lanes} lanes, avx {avx}"
                );
            }
        }
    }

    #[test]
    fn with_an_infinite_entry_every_copy_of_the_sweeps_gives_the_same_bits() {
        let f = factor(7);
        let n = f.n();
        // An infinite last entry: the dense products turn the zeros of the last block's G⁻¹ into
        // NaN (the reference differs there), the sweeps do not; every copy must agree.
        let at = n - 1;
        let mut b = random_vector(n, 9);
        b[at] = f64::INFINITY;
        let mut dense = b.clone();
        dense_sweeps(&f, &mut dense);
        let mut single = b.clone();
        f.solve_in_place(&mut single);
        assert_ne!(bits(&single), bits(&dense), "the test must reach a left-out zero");
        let mut portable = b.clone();
        f.solve_blocks(&mut portable);
        assert_eq!(bits(&portable), bits(&single));
        for lanes in [4, 8, 16] {
            let vs: Vec<Vec<f64>> = (0..lanes)
                .map(|l| {
                    if l == 1 {
                        b.clone()
                    } else {
                        random_vector(n, 300 + l as u64)
                    }
                })
                .collect();
            for avx in [false, true] {
                let mut xs = interleave(&vs);
                f.solve_in_place_batch_with(&mut xs, lanes, avx);
                let lane1: Vec<f64> = (0..n).map(|i| xs[i * lanes + 1]).collect();
                assert_eq!(bits(&lane1), bits(&single), "{lanes} lanes, avx {avx}");
            }
        }
    }

    #[test]
    fn a_refactor_over_a_local_change_stops_where_the_factor_settles_bit_for_bit() {
        // A long uniform chain of blocks (a track's K_eff: a block row repeated) with changes
        // in block rows 40–42 and 300 of 400: the refactor stops a few tens of blocks past each
        // change, where G_k is back to its old bits, skips to the next, and the factor is the
        // new matrix's in every stored number.
        let sizes = [3usize; 400];
        let part = Partition::new(&sizes, sizes.iter().sum()).unwrap();
        let mut old = crate::band::SymBand::zeros(part.n(), 5);
        for i in 0..part.n() {
            old.add(i, i, 4.0 + (i % 3) as f64);
            for (d, v) in [(1, -0.6), (2, 0.3), (3, -0.9), (4, 0.2), (5, -0.1)] {
                if i >= d && part.block_of(i) - part.block_of(i - d) <= 1 {
                    old.add(i, i - d, v);
                }
            }
        }
        let mut new = old.clone();
        for i in (part.offset(40)..part.offset(43)).chain(part.offset(300)..part.offset(301)) {
            new.add(i, i, 1.5);
        }
        let mut f = BlockCholesky::factor(&BlockTri::from_band(&old, &sizes).unwrap()).unwrap();
        let fresh = BlockCholesky::factor(&BlockTri::from_band(&new, &sizes).unwrap()).unwrap();
        let redone = f
            .refactor_blocks(&BlockTri::from_band(&new, &sizes).unwrap(), &[40, 41, 42, 300])
            .unwrap();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&f.fwd), bits(&fresh.fwd), "forward strips");
        assert_eq!(bits(&f.bwd), bits(&fresh.bwd), "backward strips");
        assert_eq!(bits(&f.diag), bits(&fresh.diag), "diagonal blocks");
        println!("{redone} blocks redone");
        assert!((8..150).contains(&redone), "{redone} blocks redone");
    }

    #[test]
    fn a_refactor_of_every_block_row_from_a_change_on_is_a_new_factor_bit_for_bit() {
        // Two matrices that agree in every block row before `first` (a change from row
        // `offset(first)` on, as a moving window over a local change gives): the old factor
        // refactorised over the block rows from `first` on equals the new matrix's factor in
        // every stored number.
        let part = Partition::new(&SIZES, SIZES.iter().sum()).unwrap();
        for first in [0, 1, 4, 9] {
            let old = random_band(&SIZES, 3);
            let mut new = old.clone();
            let (n, kd) = (new.n(), new.kd());
            let from = part.offset(first);
            for i in from..n {
                for j in i.saturating_sub(kd).max(from)..=i {
                    if part.block_of(i) - part.block_of(j) <= 1 {
                        new.add(i, j, 0.25 * if i == j { 1.0 } else { -0.01 });
                    }
                }
            }
            let mut f = BlockCholesky::factor(&BlockTri::from_band(&old, &SIZES).unwrap()).unwrap();
            let fresh = BlockCholesky::factor(&BlockTri::from_band(&new, &SIZES).unwrap()).unwrap();
            let changed: Vec<usize> = (first..SIZES.len()).collect();
            f.refactor_blocks(&BlockTri::from_band(&new, &SIZES).unwrap(), &changed)
                .unwrap();
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&f.fwd), bits(&fresh.fwd), "first {first}: forward strips");
            assert_eq!(bits(&f.bwd), bits(&fresh.bwd), "first {first}: backward strips");
            assert_eq!(bits(&f.diag), bits(&fresh.diag), "first {first}: diagonal blocks");
            // And the change is seen: the factor left as it was is not the new one.
            let stale = BlockCholesky::factor(&BlockTri::from_band(&old, &SIZES).unwrap()).unwrap();
            assert_ne!(bits(&stale.fwd), bits(&fresh.fwd), "first {first}");
        }
    }
}

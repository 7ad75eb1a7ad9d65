//! Block-tridiagonal symmetric matrices: M, C, K and K_eff of a system numbered node by node along
//! a line, with one block per node (see [`crate::System::block_partition`]).
//!
//! Why a second storage beside [`SymBand`]: the band kernels are scalar recurrences over rows
//! of `kd + 1` entries; with the DOFs grouped into small dense blocks the same products become
//! independent `s × s` block products that vectorise, and the block Cholesky solve
//! ([`crate::BlockCholesky`]) becomes a chain of small matrix–vector products instead of a chain
//! of scalar divisions.
//!
//! # Storage
//! The DOFs are split into consecutive blocks of sizes `s_0 … s_{B−1}` (each in `1..=MAX_BLOCK`).
//! Strip `k` holds the rows of block k restricted to the columns of blocks k−1, k and k+1 (its
//! window, the only columns that may be non-zero), dense and column by column. Each off-diagonal
//! block is thus stored twice (as `A_{k,k−1}` in strip k and transposed in strip k−1): that costs
//! memory but makes every product a single pass of "axpy" columns `y_k += A[:, j] · x[j]` over a
//! contiguous window of x. Each row's sum runs over the columns in order, so LLVM vectorises
//! across the rows of a block without reordering any floating-point sum: the results are
//! deterministic and the same for any vector width. That is what lets the kernels run an AVX copy
//! when the CPU has it (see `avx_available`) with results identical to the SSE2 baseline.

use crate::band::SymBand;
use crate::error::IntegratorError;
#[cfg(target_arch = "x86_64")]
use crate::kernels::avx::{self, strip_fused};
use crate::kernels::portable::{strip_fused_add, strip_fused_add_lanes, strip_mul_add};
pub use crate::kernels::MAX_BLOCK;
use crate::kernels::{avx_available, by_block_size, by_block_size_lanes, by_lane_chunk};

/// A partition of `0..n` into consecutive blocks.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Partition {
    sizes: Vec<usize>,
    /// `offsets[k]` is the first DOF of block k; `offsets[B] = n`.
    offsets: Vec<usize>,
    /// FNV-1a of the sizes: lets the per-step kernels check that two matrices share a partition
    /// without comparing a thousand sizes every step.
    fingerprint: u64,
}

impl Partition {
    /// Checks the sizes (each in `1..=MAX_BLOCK`, summing to `n`).
    pub(crate) fn new(sizes: &[usize], n: usize) -> Result<Partition, IntegratorError> {
        let mut offsets = Vec::with_capacity(sizes.len() + 1);
        offsets.push(0);
        for (block, &size) in sizes.iter().enumerate() {
            if !(1..=MAX_BLOCK).contains(&size) {
                return Err(IntegratorError::InvalidBlockSize {
                    block,
                    size,
                    max: MAX_BLOCK,
                });
            }
            offsets.push(offsets[block] + size);
        }
        let total = offsets[sizes.len()];
        if total != n {
            return Err(IntegratorError::DimensionMismatch {
                what: "the sum of the block sizes",
                expected: n,
                found: total,
            });
        }
        let fingerprint = sizes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &s| {
            (h ^ s as u64).wrapping_mul(0x0000_0100_0000_01b3)
        });
        Ok(Partition {
            sizes: sizes.to_vec(),
            offsets,
            fingerprint,
        })
    }

    /// Whether `other` is the same partition (by length and fingerprint; cheap enough for every
    /// step, and a mismatch it could miss would still be bounds-checked, never undefined).
    #[inline]
    pub(crate) fn same_as(&self, other: &Partition) -> bool {
        self.fingerprint == other.fingerprint && self.sizes.len() == other.sizes.len()
    }

    pub(crate) fn n(&self) -> usize {
        self.offsets[self.sizes.len()]
    }

    pub(crate) fn n_blocks(&self) -> usize {
        self.sizes.len()
    }

    pub(crate) fn sizes(&self) -> &[usize] {
        &self.sizes
    }

    #[inline(always)]
    pub(crate) fn size(&self, k: usize) -> usize {
        self.sizes[k]
    }

    #[inline(always)]
    pub(crate) fn offset(&self, k: usize) -> usize {
        self.offsets[k]
    }

    /// The block holding DOF `i` (`i < n`).
    pub(crate) fn block_of(&self, i: usize) -> usize {
        self.offsets.partition_point(|&o| o <= i) - 1
    }

    /// The columns of strip k: the DOFs of blocks k−1, k, k+1 (those that exist).
    #[inline(always)]
    pub(crate) fn window(&self, k: usize) -> (usize, usize) {
        let b = self.sizes.len();
        (self.offsets[k.saturating_sub(1)], self.offsets[(k + 2).min(b)])
    }
}

/// A symmetric block-tridiagonal matrix (see the module docs for the storage).
#[derive(Debug, Clone, PartialEq)]
pub struct BlockTri {
    part: Partition,
    /// Strip k is `data[starts[k] .. starts[k + 1]]`.
    starts: Vec<usize>,
    data: Vec<f64>,
}

impl BlockTri {
    /// Copies the symmetric band matrix `a` into block-tridiagonal storage with blocks of the
    /// given `sizes`.
    ///
    /// # Errors
    /// [`IntegratorError::InvalidBlockSize`] for a size outside `1..=MAX_BLOCK`,
    /// [`IntegratorError::DimensionMismatch`] when the sizes do not sum to the order of `a`, and
    /// [`IntegratorError::NotBlockTridiagonal`] (the first such entry, row by row) when a non-zero
    /// entry couples two blocks that are not neighbours.
    pub fn from_band(a: &SymBand, sizes: &[usize]) -> Result<BlockTri, IntegratorError> {
        Self::from_band_named(a, sizes, "the matrix")
    }

    /// [`BlockTri::from_band`], naming the matrix in the error.
    pub(crate) fn from_band_named(
        a: &SymBand,
        sizes: &[usize],
        what: &'static str,
    ) -> Result<BlockTri, IntegratorError> {
        let n = a.n();
        let part = Partition::new(sizes, n)?;
        let mut row_block = 0;
        for i in 0..n {
            while part.offset(row_block + 1) <= i {
                row_block += 1;
            }
            check_row(a, &part, i, row_block, what)?;
        }
        let b = part.n_blocks();
        let mut starts = Vec::with_capacity(b + 1);
        starts.push(0);
        for k in 0..b {
            let (lo, hi) = part.window(k);
            starts.push(starts[k] + part.size(k) * (hi - lo));
        }
        let mut data = vec![0.0; starts[b]];
        for k in 0..b {
            fill_strip(a, &part, k, &mut data[starts[k]..starts[k + 1]]);
        }
        Ok(BlockTri { part, starts, data })
    }

    /// Copies into `self` the block rows of `a` (of the same order) that hold one of `rows`
    /// (sorted): where `a` differs from the matrix copied before only in those rows, `self` is
    /// then [`BlockTri::from_band`]`(a, sizes)` in every stored number, at the cost of those
    /// block rows. Since a band stores each entry once, a changed entry (i, j) must have both i
    /// and j among `rows` (as the rows of a changed symmetric matrix are).
    ///
    /// # Errors
    /// Those of [`BlockTri::from_band`] for the rows given (checked before anything is copied).
    pub(crate) fn update_rows(
        &mut self,
        a: &SymBand,
        rows: &[usize],
        what: &'static str,
    ) -> Result<(), IntegratorError> {
        let n = self.n();
        if a.n() != n {
            return Err(IntegratorError::DimensionMismatch {
                what: "the block sizes and the matrix order",
                expected: n,
                found: a.n(),
            });
        }
        debug_assert!(rows.windows(2).all(|w| w[0] < w[1]));
        for &i in rows {
            check_row(a, &self.part, i, self.part.block_of(i), what)?;
        }
        let mut last = usize::MAX;
        for &i in rows {
            let k = self.part.block_of(i);
            if k != last {
                fill_strip(
                    a,
                    &self.part,
                    k,
                    &mut self.data[self.starts[k]..self.starts[k + 1]],
                );
                last = k;
            }
        }
        Ok(())
    }

    /// Order of the matrix.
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

    /// Strip k, column-major (`s_k` rows, the window's columns).
    #[inline(always)]
    pub(crate) fn strip(&self, k: usize) -> &[f64] {
        &self.data[self.starts[k]..self.starts[k + 1]]
    }

    /// Entry (i, j); zero outside the block-tridiagonal pattern.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        let n = self.n();
        assert!(i < n && j < n, "entry ({i}, {j}) of a matrix of order {n}");
        let k = self.part.block_of(i);
        let (lo, hi) = self.part.window(k);
        if (lo..hi).contains(&j) {
            self.strip(k)[(j - lo) * self.part.size(k) + (i - self.part.offset(k))]
        } else {
            0.0
        }
    }

    /// `y += alpha · A x`. Allocates nothing.
    pub fn mul_vec_add(&self, alpha: f64, x: &[f64], y: &mut [f64]) {
        let n = self.n();
        assert!(x.len() == n && y.len() == n, "vectors of the wrong length");
        #[cfg(target_arch = "x86_64")]
        if avx_available() {
            // SAFETY: the only precondition of an AVX function is a CPU with AVX, checked above.
            unsafe { self.mul_vec_add_avx(alpha, x, y) };
            return;
        }
        self.mul_vec_add_blocks(alpha, x, y);
    }

    /// [`BlockTri::mul_vec_add_blocks`] compiled with AVX (see [`avx_available`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    pub(crate) fn mul_vec_add_avx(&self, alpha: f64, x: &[f64], y: &mut [f64]) {
        self.mul_vec_add_blocks(alpha, x, y);
    }

    /// The block loop of [`BlockTri::mul_vec_add`] (vectors checked by the caller).
    #[inline(always)]
    pub(crate) fn mul_vec_add_blocks(&self, alpha: f64, x: &[f64], y: &mut [f64]) {
        for k in 0..self.part.n_blocks() {
            let (lo, hi) = self.part.window(k);
            let o = self.part.offset(k);
            by_block_size!(
                self.part.size(k),
                strip_mul_add(alpha, self.strip(k), &x[lo..hi], y, o)
            );
        }
    }

    /// `y += alpha · (A x + B z)` in one pass over both matrices, which must have the same
    /// partition: `(A x)_k` and `(B z)_k` are summed separately, each over its columns in order,
    /// then added. Allocates nothing.
    ///
    /// # Panics
    /// When the partitions differ or a vector has the wrong length.
    pub fn fused_mul_vec_add(alpha: f64, a: &BlockTri, x: &[f64], b: &BlockTri, z: &[f64], y: &mut [f64]) {
        assert!(
            a.part.same_as(&b.part),
            "fused product of matrices with different partitions"
        );
        let n = a.n();
        assert!(
            x.len() == n && z.len() == n && y.len() == n,
            "vectors of the wrong length"
        );
        #[cfg(target_arch = "x86_64")]
        if avx_available() {
            // SAFETY: the only precondition of an AVX function is a CPU with AVX, checked above.
            unsafe { Self::fused_mul_vec_add_avx(alpha, a, x, b, z, y) };
            return;
        }
        Self::fused_mul_vec_add_blocks(alpha, a, x, b, z, y);
    }

    /// [`BlockTri::fused_mul_vec_add_blocks`] compiled with AVX (see [`avx_available`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    pub(crate) fn fused_mul_vec_add_avx(
        alpha: f64,
        a: &BlockTri,
        x: &[f64],
        b: &BlockTri,
        z: &[f64],
        y: &mut [f64],
    ) {
        Self::fused_mul_vec_add_blocks(alpha, a, x, b, z, y);
    }

    /// The block loop of [`BlockTri::fused_mul_vec_add`] (checked by the caller).
    #[inline(always)]
    pub(crate) fn fused_mul_vec_add_blocks(
        alpha: f64,
        a: &BlockTri,
        x: &[f64],
        b: &BlockTri,
        z: &[f64],
        y: &mut [f64],
    ) {
        for k in 0..a.part.n_blocks() {
            let (lo, hi) = a.part.window(k);
            let o = a.part.offset(k);
            by_block_size!(
                a.part.size(k),
                strip_fused_add(alpha, a.strip(k), &x[lo..hi], b.strip(k), &z[lo..hi], y, o)
            );
        }
    }
}

impl BlockTri {
    /// [`BlockTri::fused_mul_vec_add`] for `lanes` vectors at once, stored interleaved: entry
    /// `(dof i, lane l)` of `x`, `z` and `y` is at `i · lanes + l`. Each lane gets exactly the
    /// single-vector result, bit for bit: the same products summed in the same order (the lanes
    /// only share the loads of the matrix entries, which is what makes a batch cheaper per lane;
    /// the inner loops run across lanes, so they vectorise without reordering any sum).
    /// Allocates nothing.
    ///
    /// # Panics
    /// When the partitions differ, `lanes` is 0 or a vector is not `n · lanes` long.
    pub fn fused_mul_vec_add_batch(
        alpha: f64,
        a: &BlockTri,
        x: &[f64],
        b: &BlockTri,
        z: &[f64],
        y: &mut [f64],
        lanes: usize,
    ) {
        Self::fused_mul_vec_add_batch_with(alpha, a, x, b, z, y, lanes, avx_available());
    }

    /// [`BlockTri::fused_mul_vec_add_batch`] with the AVX copy allowed (`avx`, when the CPU has
    /// it) or not (the portable copy; the same bits).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn fused_mul_vec_add_batch_with(
        alpha: f64,
        a: &BlockTri,
        x: &[f64],
        b: &BlockTri,
        z: &[f64],
        y: &mut [f64],
        lanes: usize,
        avx: bool,
    ) {
        assert!(lanes > 0, "a batch of no lanes");
        assert!(
            a.part.same_as(&b.part),
            "fused product of matrices with different partitions"
        );
        let len = a.n() * lanes;
        assert!(
            x.len() == len && z.len() == len && y.len() == len,
            "vectors of the wrong length"
        );
        if lanes == 1 {
            // One lane is the plain layout: the single-vector kernels, whose per-entry
            // operations are the same (they vectorise across the rows of a block instead).
            #[cfg(target_arch = "x86_64")]
            if avx && avx_available() {
                // SAFETY: the only precondition of an AVX function is a CPU with AVX, checked.
                unsafe { Self::fused_mul_vec_add_avx(alpha, a, x, b, z, y) };
                return;
            }
            Self::fused_mul_vec_add_blocks(alpha, a, x, b, z, y);
            return;
        }
        #[cfg(target_arch = "x86_64")]
        if avx && avx_available() {
            // SAFETY: the only precondition of an AVX function is a CPU with AVX, checked above.
            unsafe { Self::fused_batch_avx(alpha, a, x, b, z, y, lanes) };
            return;
        }
        by_lane_chunk!(lanes, fused_batch_blocks(alpha, a, x, b, z, y, lanes));
    }

    /// [`fused_batch_blocks`] compiled with AVX (see [`avx_available`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn fused_batch_avx(
        alpha: f64,
        a: &BlockTri,
        x: &[f64],
        b: &BlockTri,
        z: &[f64],
        y: &mut [f64],
        lanes: usize,
    ) {
        match avx::vectors_per_chunk(lanes) {
            2 => fused_blocks_avx::<2>(alpha, a, x, b, z, y, lanes),
            1 => fused_blocks_avx::<1>(alpha, a, x, b, z, y, lanes),
            _ => by_lane_chunk!(lanes, fused_batch_blocks(alpha, a, x, b, z, y, lanes)),
        }
    }
}

/// [`fused_batch_blocks`] with `4·V` lanes per chunk, in AVX registers.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn fused_blocks_avx<const V: usize>(
    alpha: f64,
    a: &BlockTri,
    x: &[f64],
    b: &BlockTri,
    z: &[f64],
    y: &mut [f64],
    lanes: usize,
) {
    for k in 0..a.part.n_blocks() {
        let (lo, hi) = a.part.window(k);
        let o = a.part.offset(k);
        let s = a.part.size(k);
        let (xw, zw) = (&x[lo * lanes..hi * lanes], &z[lo * lanes..hi * lanes]);
        let yb = &mut y[o * lanes..(o + s) * lanes];
        by_block_size_lanes!(
            s,
            V,
            strip_fused(alpha, a.strip(k), xw, b.strip(k), zw, yb, lanes)
        );
    }
}

/// The block loop of [`BlockTri::fused_mul_vec_add_batch`] (checked by the caller), `W` lanes at
/// a time.
#[inline(always)]
fn fused_batch_blocks<const W: usize>(
    alpha: f64,
    a: &BlockTri,
    x: &[f64],
    b: &BlockTri,
    z: &[f64],
    y: &mut [f64],
    lanes: usize,
) {
    for k in 0..a.part.n_blocks() {
        let (lo, hi) = a.part.window(k);
        let o = a.part.offset(k);
        let s = a.part.size(k);
        let (xw, zw) = (&x[lo * lanes..hi * lanes], &z[lo * lanes..hi * lanes]);
        let yb = &mut y[o * lanes..(o + s) * lanes];
        by_block_size_lanes!(
            s,
            W,
            strip_fused_add_lanes(alpha, a.strip(k), xw, b.strip(k), zw, yb, lanes)
        );
    }
}

/// `Ok` when row `i` (of block row `row_block`) of `a` has no non-zero entry left of the
/// block-tridiagonal pattern (the upper triangle is the lower's mirror).
fn check_row(
    a: &SymBand,
    part: &Partition,
    i: usize,
    row_block: usize,
    what: &'static str,
) -> Result<(), IntegratorError> {
    let lo = part.offset(row_block.saturating_sub(1));
    for j in i.saturating_sub(a.kd())..lo {
        let value = a.get(i, j);
        if value != 0.0 {
            return Err(IntegratorError::NotBlockTridiagonal {
                what,
                row: i,
                col: j,
                value,
                row_block,
                col_block: part.block_of(j),
            });
        }
    }
    Ok(())
}

/// Fills `strip` (block row `k`, column-major over its window) from `a`.
fn fill_strip(a: &SymBand, part: &Partition, k: usize, strip: &mut [f64]) {
    let (lo, hi) = part.window(k);
    let (o, s) = (part.offset(k), part.size(k));
    for (c, j) in (lo..hi).enumerate() {
        for r in 0..s {
            strip[c * s + r] = a.get(o + r, j);
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    #[test]
    fn partition_is_checked() {
        assert_eq!(
            Partition::new(&[2, 0, 1], 3).unwrap_err(),
            IntegratorError::InvalidBlockSize {
                block: 1,
                size: 0,
                max: MAX_BLOCK
            }
        );
        assert_eq!(
            Partition::new(&[2, 17], 19).unwrap_err(),
            IntegratorError::InvalidBlockSize {
                block: 1,
                size: 17,
                max: MAX_BLOCK
            }
        );
        assert_eq!(
            Partition::new(&[2, 2], 5).unwrap_err(),
            IntegratorError::DimensionMismatch {
                what: "the sum of the block sizes",
                expected: 5,
                found: 4
            }
        );
        let p = Partition::new(&[2, 3, 1], 6).unwrap();
        assert_eq!(
            (0..6).map(|i| p.block_of(i)).collect::<Vec<_>>(),
            [0, 0, 1, 1, 1, 2]
        );
        assert_eq!(p.window(0), (0, 5));
        assert_eq!(p.window(1), (0, 6));
        assert_eq!(p.window(2), (2, 6));
    }

    /// A random band with a block-tridiagonal pattern (test helper; seeded LCG).
    pub(crate) fn random_band(sizes: &[usize], seed: u64) -> SymBand {
        let part = Partition::new(sizes, sizes.iter().sum()).unwrap();
        let n = part.n();
        let kd = sizes
            .windows(2)
            .map(|w| w[0] + w[1] - 1)
            .max()
            .unwrap_or(sizes[0] - 1);
        let mut a = SymBand::zeros(n, kd);
        let mut state = seed;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for i in 0..n {
            for j in i.saturating_sub(kd)..=i {
                if part.block_of(i) - part.block_of(j) <= 1 {
                    a.add(i, j, next() + if i == j { 2.0 * kd as f64 } else { 0.0 });
                }
            }
        }
        a
    }

    #[test]
    fn avx_copies_give_the_same_bits_as_the_baseline() {
        if !avx_available() {
            eprintln!("no AVX on this CPU: only the baseline kernels run, nothing to compare");
            return;
        }
        #[cfg(target_arch = "x86_64")]
        {
            let sizes = [10, 6, 6, 8, 6, 1, 16, 3, 6, 6];
            let (a, b) = (random_band(&sizes, 11), random_band(&sizes, 12));
            let (ab, bb) = (
                BlockTri::from_band(&a, &sizes).unwrap(),
                BlockTri::from_band(&b, &sizes).unwrap(),
            );
            let n = a.n();
            let x: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
            let z: Vec<f64> = (0..n).map(|i| (i as f64 * 1.91).cos()).collect();
            let bits = |v: &[f64]| v.iter().map(|t| t.to_bits()).collect::<Vec<_>>();
            let (mut y1, mut y2) = (z.clone(), z.clone());
            ab.mul_vec_add_blocks(-0.3, &x, &mut y1);
            // SAFETY: AVX is available (checked at the top of the test).
            unsafe { ab.mul_vec_add_avx(-0.3, &x, &mut y2) };
            assert_eq!(bits(&y1), bits(&y2));
            let (mut y1, mut y2) = (x.clone(), x.clone());
            BlockTri::fused_mul_vec_add_blocks(0.7, &ab, &x, &bb, &z, &mut y1);
            // SAFETY: as above.
            unsafe { BlockTri::fused_mul_vec_add_avx(0.7, &ab, &x, &bb, &z, &mut y2) };
            assert_eq!(bits(&y1), bits(&y2));
            let chol = crate::BlockCholesky::factor(&ab).unwrap();
            let (mut s1, mut s2) = (x.clone(), x.clone());
            chol.solve_blocks(&mut s1);
            // SAFETY: as above.
            unsafe { chol.solve_avx(&mut s2) };
            assert_eq!(bits(&s1), bits(&s2));
        }
    }

    #[test]
    fn batched_avx_and_portable_kernels_give_the_same_bits() {
        // Every lane count from 1 to 13 (the AVX register kernels for multiples of 4, the generic
        // ones otherwise), every block size in the partition up to 16.
        let sizes = [10, 6, 6, 8, 6, 1, 16, 3, 6, 6, 2];
        let (a, b) = (random_band(&sizes, 21), random_band(&sizes, 22));
        let (ab, bb) = (
            BlockTri::from_band(&a, &sizes).unwrap(),
            BlockTri::from_band(&b, &sizes).unwrap(),
        );
        let chol = crate::BlockCholesky::factor(&ab).unwrap();
        let n = a.n();
        let bits = |v: &[f64]| v.iter().map(|t| t.to_bits()).collect::<Vec<_>>();
        for lanes in 1..=13 {
            let x: Vec<f64> = (0..n * lanes).map(|i| (i as f64 * 0.37).sin()).collect();
            let z: Vec<f64> = (0..n * lanes).map(|i| (i as f64 * 1.91).cos()).collect();
            let (mut y1, mut y2) = (z.clone(), z.clone());
            BlockTri::fused_mul_vec_add_batch_with(0.7, &ab, &x, &bb, &z, &mut y1, lanes, false);
            BlockTri::fused_mul_vec_add_batch_with(0.7, &ab, &x, &bb, &z, &mut y2, lanes, true);
            assert_eq!(bits(&y1), bits(&y2), "product, {lanes} lanes");
            let (mut s1, mut s2) = (x.clone(), x.clone());
            chol.solve_in_place_batch_with(&mut s1, lanes, false);
            chol.solve_in_place_batch_with(&mut s2, lanes, true);
            assert_eq!(bits(&s1), bits(&s2), "solve, {lanes} lanes");
        }
    }

    #[test]
    fn entries_round_trip_through_the_strips() {
        // A tridiagonal 5×5 matrix is block tridiagonal for any partition; every entry must come
        // back exactly, the zeros outside the pattern included.
        let mut a = SymBand::zeros(5, 1);
        for i in 0..5 {
            a.add(i, i, 10.0 + i as f64);
            if i > 0 {
                a.add(i, i - 1, -(i as f64));
            }
        }
        let b = BlockTri::from_band(&a, &[1, 2, 2]).unwrap();
        for i in 0..5 {
            for j in 0..5 {
                assert_eq!(b.get(i, j), a.get(i, j), "({i}, {j})");
            }
        }
        assert_eq!(b.block_sizes(), &[1, 2, 2]);
    }
}

//! Symmetric banded matrices: the storage of every global matrix (M, C, K, K_eff).
//!
//! Only the lower band is stored, row by row: entry (i, j) with `i - kd <= j <= i` sits at
//! `data[i * (kd + 1) + (i - j)]`, so offset 0 of a row is its diagonal. A row is contiguous, which
//! is what the matrix–vector product and the band Cholesky factorisation walk.

/// A symmetric `n × n` matrix with half-bandwidth `kd` (entries with `|i − j| > kd` are zero).
#[derive(Debug, Clone, PartialEq)]
pub struct SymBand {
    n: usize,
    kd: usize,
    data: Vec<f64>,
}

impl SymBand {
    /// The zero matrix of order `n` and half-bandwidth `kd`.
    pub fn zeros(n: usize, kd: usize) -> Self {
        Self {
            n,
            kd,
            data: vec![0.0; n * (kd + 1)],
        }
    }

    /// Order of the matrix.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Half-bandwidth: the largest `|i − j|` that may hold a non-zero.
    pub fn kd(&self) -> usize {
        self.kd
    }

    /// The stored lower band, row by row (see the module docs for the layout).
    pub fn data(&self) -> &[f64] {
        &self.data
    }

    /// Row `i` of the stored lower band: `(i, i − d)` at offset `d` (offsets past `i` hold zeros).
    pub(crate) fn row(&self, i: usize) -> &[f64] {
        let w = self.kd + 1;
        &self.data[i * w..(i + 1) * w]
    }

    /// Row `i` of the stored lower band, to write.
    pub(crate) fn row_mut(&mut self, i: usize) -> &mut [f64] {
        let w = self.kd + 1;
        &mut self.data[i * w..(i + 1) * w]
    }

    #[inline]
    fn index(&self, i: usize, j: usize) -> Option<usize> {
        let (hi, lo) = if i >= j { (i, j) } else { (j, i) };
        if hi >= self.n || hi - lo > self.kd {
            None
        } else {
            Some(hi * (self.kd + 1) + (hi - lo))
        }
    }

    /// Entry (i, j); zero outside the band.
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.index(i, j).map_or(0.0, |k| self.data[k])
    }

    /// Adds `value` to entries (i, j) and (j, i) (one stored number).
    ///
    /// # Panics
    /// When (i, j) lies outside the band or the matrix: the assembler computed the bandwidth from
    /// the same connectivity, so this is a programming error, not an input error.
    pub fn add(&mut self, i: usize, j: usize, value: f64) {
        let k = self
            .index(i, j)
            .unwrap_or_else(|| panic!("entry ({i}, {j}) outside the band (n {}, kd {})", self.n, self.kd));
        self.data[k] += value;
    }

    /// Adds `other` to the diagonal block that starts at row and column `offset`
    /// (`A[offset + i, offset + j] += other[i, j]`).
    ///
    /// # Panics
    /// When the block does not fit: `offset + other.n() > n()` or `other.kd() > kd()`.
    pub fn add_block_at(&mut self, offset: usize, other: &SymBand) {
        assert!(
            offset + other.n <= self.n && other.kd <= self.kd,
            "a band of order {} and bandwidth {} does not fit at {offset} (n {}, kd {})",
            other.n,
            other.kd,
            self.n,
            self.kd
        );
        let (w, wo) = (self.kd + 1, other.kd + 1);
        for i in 0..other.n {
            // Row i of `other` holds (i, i − d) at d = 0 ..= kd (entries before column 0 are
            // stored zeros); the same sub-diagonals of row offset + i lie at the same offsets.
            let d_max = other.kd.min(i);
            let src = &other.data[i * wo..i * wo + d_max + 1];
            let r = offset + i;
            for (dst, &v) in self.data[r * w..r * w + d_max + 1].iter_mut().zip(src) {
                *dst += v;
            }
        }
    }

    /// `y += alpha · A x`.
    pub fn mul_vec_add(&self, alpha: f64, x: &[f64], y: &mut [f64]) {
        assert_eq!(x.len(), self.n);
        assert_eq!(y.len(), self.n);
        let w = self.kd + 1;
        for i in 0..self.n {
            let row = &self.data[i * w..(i + 1) * w];
            let xi = x[i];
            let mut yi = row[0] * xi;
            let dmax = self.kd.min(i);
            for (d, &a) in row.iter().enumerate().take(dmax + 1).skip(1) {
                let j = i - d;
                yi += a * x[j];
                y[j] += alpha * a * xi;
            }
            y[i] += alpha * yi;
        }
    }

    /// `a · A + b · B` for matrices of the same order; the band is the wider of the two.
    pub fn lin_comb(a: f64, lhs: &SymBand, b: f64, rhs: &SymBand) -> SymBand {
        assert_eq!(lhs.n, rhs.n);
        let kd = lhs.kd.max(rhs.kd);
        let mut out = SymBand::zeros(lhs.n, kd);
        for (m, s) in [(lhs, a), (rhs, b)] {
            for i in 0..m.n {
                for d in 0..=m.kd.min(i) {
                    out.data[i * (kd + 1) + d] += s * m.data[i * (m.kd + 1) + d];
                }
            }
        }
        out
    }

    /// `self += s · other` (same order; `other`'s band must fit inside this one's).
    pub fn add_scaled(&mut self, s: f64, other: &SymBand) {
        assert_eq!(self.n, other.n);
        assert!(other.kd <= self.kd, "band of the added matrix is wider");
        for i in 0..other.n {
            for d in 0..=other.kd.min(i) {
                self.data[i * (self.kd + 1) + d] += s * other.data[i * (other.kd + 1) + d];
            }
        }
    }

    /// The largest `|i − j|` over the entries that are actually non-zero (≤ `kd`).
    pub fn occupied_bandwidth(&self) -> usize {
        let mut bw = 0;
        for i in 0..self.n {
            for d in (bw + 1)..=self.kd.min(i) {
                if self.data[i * (self.kd + 1) + d] != 0.0 {
                    bw = d;
                }
            }
        }
        bw
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_block_added_at_an_offset_is_every_entry_added_there() {
        // A 7×7 band of bandwidth 2 added at row 3 of a 12×12 band of bandwidth 4 with a 3×3
        // block of its own in front: entry by entry, the same as adding each entry.
        let mut small = SymBand::zeros(7, 2);
        for i in 0..7usize {
            for j in i.saturating_sub(2)..=i {
                small.add(i, j, 1.0 + (i * 7 + j) as f64 * 0.125);
            }
        }
        let mut fast = SymBand::zeros(12, 4);
        fast.add(1, 0, 2.5);
        fast.add(2, 2, 3.0);
        let mut slow = fast.clone();
        fast.add_block_at(3, &small);
        for i in 0..7usize {
            for j in i.saturating_sub(2)..=i {
                slow.add(3 + i, 3 + j, small.get(i, j));
            }
        }
        assert_eq!(fast, slow);
        assert_eq!(fast.get(3, 2), 0.0, "nothing reaches before the block");
    }

    #[test]
    fn matvec_matches_dense_product() {
        // A 5×5 symmetric matrix with half-bandwidth 2, checked entry by entry against the
        // dense product written out by hand.
        let mut a = SymBand::zeros(5, 2);
        let dense = [
            [4.0, 1.0, 0.5, 0.0, 0.0],
            [1.0, 5.0, 2.0, 0.3, 0.0],
            [0.5, 2.0, 6.0, 1.5, 0.2],
            [0.0, 0.3, 1.5, 7.0, 2.5],
            [0.0, 0.0, 0.2, 2.5, 8.0],
        ];
        for (i, row) in dense.iter().enumerate() {
            for (j, &v) in row.iter().enumerate().take(i + 1) {
                if v != 0.0 {
                    a.add(i, j, v);
                }
            }
        }
        let x = [1.0, -2.0, 3.0, 0.5, -1.5];
        let mut y = vec![0.0; 5];
        a.mul_vec_add(1.0, &x, &mut y);
        for i in 0..5 {
            let expect: f64 = (0..5).map(|j| dense[i][j] * x[j]).sum();
            assert!((y[i] - expect).abs() < 1e-14, "row {i}: {} vs {expect}", y[i]);
            for (j, &v) in dense[i].iter().enumerate() {
                assert_eq!(a.get(i, j), v);
            }
        }
        assert_eq!(a.occupied_bandwidth(), 2);
    }
}

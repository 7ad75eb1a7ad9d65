//! The coupling part of a Newmark step, shared by the single ([`crate::Newmark`]) and the batched
//! ([`crate::BatchNewmark`]) steppers: the effective matrix they both factorise, the cached
//! columns of its inverse at the coupling DOFs, and Newton on the coupling forces with the
//! correction of `x*` (docs/model.md §6).
//!
//! With `K_eff = K + (2/dt) C + (4/dt²) M`, one solve with the predicted forces `P*` gives `x*`;
//! the true solution is `x = x* − Σ_k ΔP_k K_eff⁻¹ b_k`, so the gaps are
//! `g_j = g*_j − Σ_k C_jk ΔP_k` with the compliance `C_jk = b_jᵀ K_eff⁻¹ b_k`. Both steppers run
//! this one copy, so a lane of a batch does exactly the single job's operations on its
//! couplings.

use crate::band::SymBand;
use crate::cholesky::{BandCholesky, SparseColumn};
use crate::column_rows::{add_columns_by_rows, Stretch};
use crate::error::{IntegratorError, StepError};
use crate::stepper::check_positive;
use crate::system::{Gap, System};

/// Relative truncation of the cached `K_eff⁻¹` columns (of their largest entry): at the level of
/// rounding, so the compliance is not an approximation.
pub const COLUMN_REL_TOL: f64 = 1e-15;

const NO_COLUMN: usize = usize::MAX;

/// Convergence control of Newton on the coupling forces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewtonOptions {
    /// Converged when `max_j |R_j| ≤ rel_tol · force_scale`.
    pub rel_tol: f64,
    /// Most Newton updates per step; not converged after that is a [`StepError`].
    pub max_iter: usize,
    /// A typical coupling force (the static force of a coupling, say), in force units.
    pub force_scale: f64,
}

impl NewtonOptions {
    /// `rel_tol` 1e-10, `max_iter` 50 (docs/model.md §6: two or three iterations typically
    /// reach 1e-10 of the force scale; the generous limit only decides when a step that does not
    /// converge is refused, and never changes a converged result).
    pub fn with_force_scale(force_scale: f64) -> Self {
        NewtonOptions {
            rel_tol: 1e-10,
            max_iter: 50,
            force_scale,
        }
    }
}

/// Newton iteration counts since the last [`crate::Stepper::initialise`].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct NewtonStats {
    /// The number of steps that ran Newton.
    pub steps: usize,
    /// The Newton iterations of the last step.
    pub last_iterations: usize,
    /// The most Newton iterations of any one step.
    pub max_iterations: usize,
    /// The Newton iterations summed over all steps.
    pub total_iterations: usize,
}

/// Checks `dt` and the Newton options of a Newmark stepper.
pub(crate) fn check_parameters(dt: f64, newton: &NewtonOptions) -> Result<(), IntegratorError> {
    check_positive("dt", dt)?;
    check_positive("NewtonOptions::rel_tol", newton.rel_tol)?;
    check_positive("NewtonOptions::force_scale", newton.force_scale)?;
    if newton.max_iter == 0 {
        return Err(IntegratorError::InvalidParameter {
            name: "NewtonOptions::max_iter",
            value: 0.0,
            requirement: "at least one Newton iteration",
        });
    }
    Ok(())
}

/// `K_eff = K + (2/dt) C + (4/dt²) M` in band storage (half-bandwidth the widest of the three),
/// summed in that order: the one assembly of the effective matrix, so that every stepper built
/// on the same matrices and `dt` factorises the same bits.
pub(crate) fn effective_matrix<S: System + ?Sized>(sys: &S, dt: f64) -> SymBand {
    effective_of(sys.mass(), sys.damping(), sys.stiffness(), dt)
}

/// [`effective_matrix`] of the matrices `m_mat`, `c_mat`, `k_mat`: every row by
/// [`update_effective_rows`].
pub(crate) fn effective_of(m_mat: &SymBand, c_mat: &SymBand, k_mat: &SymBand, dt: f64) -> SymBand {
    let kd = m_mat.kd().max(c_mat.kd()).max(k_mat.kd());
    let mut keff = SymBand::zeros(m_mat.n(), kd);
    update_effective_rows(&mut keff, m_mat, c_mat, k_mat, dt, 0..m_mat.n());
    keff
}

/// Computes the rows `rows` of `keff`, a matrix of the order of `m_mat`, `c_mat`, `k_mat` and
/// the widest of their bandwidths: `K + (2/dt) C + (4/dt²) M`, entry by entry summed in that
/// order. The one formula of `K_eff`: [`effective_of`] computes every row with it, and a matrix
/// change recomputes the changed rows only ([`crate::Stepper::change_matrices`]), so the two
/// give the same bits.
pub(crate) fn update_effective_rows(
    keff: &mut SymBand,
    m_mat: &SymBand,
    c_mat: &SymBand,
    k_mat: &SymBand,
    dt: f64,
    rows: impl IntoIterator<Item = usize>,
) {
    assert!(
        keff.n() == m_mat.n() && keff.kd() == m_mat.kd().max(c_mat.kd()).max(k_mat.kd()),
        "K_eff of another order or bandwidth"
    );
    let terms = [(1.0, k_mat), (2.0 / dt, c_mat), (4.0 / (dt * dt), m_mat)];
    for i in rows {
        let row = keff.row_mut(i);
        row.fill(0.0);
        for (s, other) in terms {
            for (d, &x) in other.row(i).iter().enumerate().take(i + 1) {
                row[d] += s * x;
            }
        }
    }
}

/// The cached columns `K_eff⁻¹ e_d` at coupling DOFs d, and the map DOF → index.
#[derive(Debug, Clone)]
pub(crate) struct ColumnCache {
    columns: Vec<SparseColumn>,
    /// `slot[d]` indexes `columns`, or is `NO_COLUMN`.
    slot: Vec<usize>,
    /// `stale[s]`: column `s` no longer belongs to the current `K_eff`
    /// ([`ColumnCache::mark_stale`]); `n_stale` of them.
    stale: Vec<bool>,
    n_stale: usize,
}

impl ColumnCache {
    /// No columns, for a system of `n` DOFs.
    pub(crate) fn new(n: usize) -> ColumnCache {
        ColumnCache {
            columns: Vec::new(),
            slot: vec![NO_COLUMN; n],
            stale: Vec::new(),
            n_stale: 0,
        }
    }

    /// Computes the columns of every DOF in `dofs` that has none yet (`K_eff⁻¹ e_d`, truncated
    /// at [`COLUMN_REL_TOL`]: a column depends on `d` and the factor only, so a column computed
    /// for one system serves every system with the same `K_eff`).
    ///
    /// # Errors
    /// [`IntegratorError::CouplingDofOutOfRange`] for a DOF outside the system (the columns
    /// before it are kept).
    pub(crate) fn add(&mut self, dofs: &[usize], keff: &BandCholesky) -> Result<(), IntegratorError> {
        let n = self.slot.len();
        for &d in dofs {
            if d >= n {
                return Err(IntegratorError::CouplingDofOutOfRange { dof: d, n_dof: n });
            }
            if self.slot[d] == NO_COLUMN {
                self.slot[d] = self.columns.len();
                self.columns.push(keff.column(d, COLUMN_REL_TOL));
                self.stale.push(false);
            }
        }
        Ok(())
    }

    /// Marks stale every cached column whose stored range holds one of the rows `changed`
    /// (sorted) of a changed `K_eff` ([`crate::Stepper::change_matrices`]); returns how many
    /// are stale now. A column that holds none of them stays exact: with `ΔK` non-zero only in
    /// those rows and columns, `K_new⁻¹ e_d − K_old⁻¹ e_d = −K_new⁻¹ ΔK K_old⁻¹ e_d`, and the old
    /// column is zero to [`COLUMN_REL_TOL`] of its largest entry on every changed row, so the
    /// kept column is exact to that same truncation. A stale column is recomputed when a step
    /// first needs it ([`ColumnCache::refresh`]): a moving window caches the columns of every
    /// position its wheels reach in the run, most of them far from where they are now.
    pub(crate) fn mark_stale(&mut self, changed: &[usize]) -> usize {
        debug_assert!(changed.windows(2).all(|w| w[0] < w[1]));
        for (s, c) in self.columns.iter().enumerate() {
            if self.stale[s] {
                continue;
            }
            let i = changed.partition_point(|&r| r < c.first);
            if i < changed.len() && changed[i] < c.end() {
                self.stale[s] = true;
                self.n_stale += 1;
            }
        }
        self.n_stale
    }

    /// True when a column of one of `dofs` is stale ([`ColumnCache::mark_stale`]).
    pub(crate) fn any_stale(&self, dofs: impl IntoIterator<Item = usize>) -> bool {
        self.n_stale > 0
            && dofs
                .into_iter()
                .any(|d| self.slot.get(d).is_some_and(|&s| s != NO_COLUMN && self.stale[s]))
    }

    /// Recomputes, with `keff` (the factor of the current `K_eff`), the stale columns of
    /// `dofs`; returns how many.
    pub(crate) fn refresh(&mut self, dofs: impl IntoIterator<Item = usize>, keff: &BandCholesky) -> usize {
        let mut redone = 0;
        for d in dofs {
            let Some(&s) = self.slot.get(d) else { continue };
            if s != NO_COLUMN && self.stale[s] {
                self.columns[s] = keff.column(d, COLUMN_REL_TOL);
                self.stale[s] = false;
                self.n_stale -= 1;
                redone += 1;
            }
        }
        redone
    }

    /// The column of `dof`, if cached.
    pub(crate) fn get(&self, dof: usize) -> Option<&SparseColumn> {
        self.slot
            .get(dof)
            .filter(|&&s| s != NO_COLUMN)
            .map(|&s| &self.columns[s])
    }

    /// The cached column of `dof`, which coupling `k` involves.
    ///
    /// # Panics
    /// When `dof` was not in [`System::coupling_dofs`]: the system broke its contract.
    #[inline]
    fn column(&self, k: usize, dof: usize) -> &SparseColumn {
        &self.columns[self.slot(k, dof)]
    }

    /// The index in `columns` of the column of `dof`, which coupling `k` involves (panics as
    /// [`ColumnCache::column`]).
    #[inline]
    fn slot(&self, k: usize, dof: usize) -> usize {
        let s = self.slot.get(dof).copied().unwrap_or(NO_COLUMN);
        assert!(
            s != NO_COLUMN,
            "coupling {k} involves DOF {dof}, which System::coupling_dofs() did not list"
        );
        s
    }
}

/// The coupling part of one Newmark step for one system: the gaps at `t + dt`, the predicted
/// forces, the compliance matrix and Newton on the force corrections (docs/model.md §6).
///
/// [`Newmark`] and [`crate::BatchNewmark`] (one per lane) run this same code, so a lane of a batch
/// does exactly the single-job operations on its couplings. The vector it works on (`x*`) is read
/// and corrected through a stride: 1 for a plain vector, the number of lanes for the interleaved
/// vectors of a batch (entry `dof · stride + lane`).
#[derive(Debug, Clone)]
pub(crate) struct CouplingSolve {
    pub(crate) gaps: Vec<Gap>,
    pub(crate) p_star: Vec<f64>,
    pub(crate) g_star: Vec<f64>,
    pub(crate) dp: Vec<f64>,
    pub(crate) g: Vec<f64>,
    res: Vec<f64>,
    dpdg: Vec<f64>,
    compliance: Vec<f64>,
    jac: Vec<f64>,
    /// Scratch of the strided correction ([`CouplingSolve::correct`]).
    strided: StridedScratch,
}

/// Scratch of the strided correction: the terms `(column slot, scale)` in the single-job order,
/// the ends of their row ranges, and the terms that cover one stretch of rows.
#[derive(Debug)]
struct StridedScratch {
    terms: Vec<(usize, f64)>,
    cuts: Vec<usize>,
    active: Vec<(usize, f64)>,
}

/// A copy has the room of the original (a derived clone would drop it, and the first step of the
/// copy would allocate).
impl Clone for StridedScratch {
    fn clone(&self) -> StridedScratch {
        StridedScratch::with_room(self.terms.capacity())
    }
}

impl StridedScratch {
    /// Room for `terms` terms, so that a step allocates nothing.
    fn with_room(terms: usize) -> StridedScratch {
        StridedScratch {
            terms: Vec::with_capacity(terms),
            cuts: Vec::with_capacity(2 * terms),
            active: Vec::with_capacity(terms),
        }
    }
}

impl CouplingSolve {
    /// Scratch for `m` couplings.
    pub(crate) fn new(m: usize) -> CouplingSolve {
        let empty = Gap {
            len: 0,
            dofs: [0; crate::system::MAX_GAP_DOFS],
            coeffs: [0.0; crate::system::MAX_GAP_DOFS],
            offset: 0.0,
        };
        CouplingSolve {
            gaps: vec![empty; m],
            p_star: vec![0.0; m],
            g_star: vec![0.0; m],
            dp: vec![0.0; m],
            g: vec![0.0; m],
            res: vec![0.0; m],
            dpdg: vec![0.0; m],
            compliance: vec![0.0; m * m],
            jac: vec![0.0; m * m],
            strided: StridedScratch::with_room(m * crate::system::MAX_GAP_DOFS),
        }
    }

    /// Number of couplings.
    pub(crate) fn len(&self) -> usize {
        self.gaps.len()
    }

    /// Takes the gaps at `t1` and the predicted forces `P*` (those of `coupling_force`), and adds
    /// `−P*_j b_j` into `xs` (entry `dof · stride + lane`), coupling by coupling.
    pub(crate) fn predict<S: System + ?Sized>(
        &mut self,
        sys: &S,
        t1: f64,
        coupling_force: &[f64],
        xs: &mut [f64],
        stride: usize,
        lane: usize,
    ) {
        self.predict_with(sys, t1, coupling_force, |dof, value| {
            xs[dof * stride + lane] += value
        });
    }

    /// [`CouplingSolve::predict`], handing each term `(dof, −P*_j b_j[dof])` of the sum to `add`
    /// in the order `predict` adds them (coupling by coupling, then gap DOF by gap DOF).
    pub(crate) fn predict_with<S: System + ?Sized>(
        &mut self,
        sys: &S,
        t1: f64,
        coupling_force: &[f64],
        mut add: impl FnMut(usize, f64),
    ) {
        let m = self.gaps.len();
        for (j, (gap, p_star)) in self.gaps.iter_mut().zip(&mut self.p_star).enumerate() {
            *gap = sys.gap(j, t1);
            *p_star = coupling_force[..m][j];
            let s = -*p_star;
            for i in 0..gap.len {
                add(gap.dofs[i], s * gap.coeffs[i]);
            }
        }
    }

    /// From the solved `x*` (strided as in [`CouplingSolve::predict`]): the predicted gaps, the
    /// compliance `C_jk = b_jᵀ K_eff⁻¹ b_k` from the cached columns, and Newton on the force
    /// corrections. Returns the number of Newton updates.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn solve<S: System + ?Sized>(
        &mut self,
        sys: &S,
        t1: f64,
        newton: &NewtonOptions,
        columns: &ColumnCache,
        xs: &[f64],
        stride: usize,
        lane: usize,
    ) -> Result<usize, StepError> {
        let m = self.gaps.len();
        for j in 0..m {
            // Gap::eval through the stride: the same operations in the same order.
            let gap = &self.gaps[j];
            let mut g = -gap.offset;
            for i in 0..gap.len {
                g += gap.coeffs[i] * xs[gap.dofs[i] * stride + lane];
            }
            self.g_star[j] = g;
        }
        // C_jk = b_jᵀ K_eff⁻¹ b_k = Σ_q b_kq · (K_eff⁻¹ e_{dof_q})·b_j
        for k in 0..m {
            let bk = self.gaps[k];
            for j in 0..m {
                let bj = &self.gaps[j];
                let mut s = 0.0;
                for q in 0..bk.len {
                    let col = columns.column(k, bk.dofs[q]);
                    let mut bj_col = 0.0;
                    for p in 0..bj.len {
                        bj_col += bj.coeffs[p] * col.get(bj.dofs[p]);
                    }
                    s += bk.coeffs[q] * bj_col;
                }
                self.compliance[j * m + k] = s;
            }
        }
        self.newton(sys, t1, newton)
    }

    /// `x = x* − Σ_k ΔP_k K_eff⁻¹ b_k` from the cached columns (strided as in
    /// [`CouplingSolve::predict`]), and the accepted forces and gaps into `coupling_force`, `gap`.
    /// `avx` allows the AVX copy of the strided updates (the same bits; a stride of 1 runs the
    /// plain axpys).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn correct(
        &mut self,
        columns: &ColumnCache,
        xs: &mut [f64],
        stride: usize,
        lane: usize,
        avx: bool,
        coupling_force: &mut [f64],
        gap: &mut [f64],
    ) {
        if stride == 1 {
            for k in 0..self.gaps.len() {
                let bk = &self.gaps[k];
                for q in 0..bk.len {
                    columns.column(k, bk.dofs[q]).axpy(-self.dp[k] * bk.coeffs[q], xs);
                }
            }
        } else {
            self.correct_strided(columns, xs, stride, lane, avx);
        }
        for k in 0..self.gaps.len() {
            coupling_force[k] = self.p_star[k] + self.dp[k];
            gap[k] = self.g[k];
        }
    }

    /// The column updates of [`CouplingSolve::correct`] through a stride, row by row instead of
    /// column by column: each entry gets the same terms `x += s · c` in the same order (the
    /// order of the single job's axpys, coupling by coupling, then gap DOF by gap DOF), so the
    /// bits are those of the single job, but each strided entry is loaded and stored once
    /// instead of once per column that covers it. The rows are cut where a column starts or
    /// ends; within a stretch the same columns cover every row.
    fn correct_strided(
        &mut self,
        columns: &ColumnCache,
        xs: &mut [f64],
        stride: usize,
        lane: usize,
        avx: bool,
    ) {
        let StridedScratch { terms, cuts, active } = &mut self.strided;
        terms.clear();
        cuts.clear();
        for (k, bk) in self.gaps.iter().enumerate() {
            for q in 0..bk.len {
                let slot = columns.slot(k, bk.dofs[q]);
                let col = &columns.columns[slot];
                if !col.values.is_empty() {
                    terms.push((slot, -self.dp[k] * bk.coeffs[q]));
                    cuts.extend([col.first, col.end()]);
                }
            }
        }
        cuts.sort_unstable();
        cuts.dedup();
        for w in cuts.windows(2) {
            let (lo, hi) = (w[0], w[1]);
            active.clear();
            active.extend(terms.iter().filter(|&&(slot, _)| {
                let col = &columns.columns[slot];
                col.first <= lo && hi <= col.end()
            }));
            if !active.is_empty() {
                let stretch = Stretch {
                    columns: &columns.columns,
                    active,
                    stride,
                    lane,
                    lo,
                    hi,
                };
                add_columns_by_rows(stretch, xs, avx);
            }
        }
    }

    /// Solves for the force corrections `dp` at time `t1` (gaps, `g_star` and the compliance
    /// already in place). Returns the number of Newton updates.
    fn newton<S: System + ?Sized>(
        &mut self,
        sys: &S,
        t1: f64,
        newton: &NewtonOptions,
    ) -> Result<usize, StepError> {
        let m = self.gaps.len();
        let tol = newton.rel_tol * newton.force_scale;
        self.dp.fill(0.0);
        let mut iterations = 0;
        loop {
            // Residual R_j = P*_j + ΔP_j − P_j(g*_j − Σ_k C_jk ΔP_k).
            let mut r_max = 0.0_f64;
            let mut worst = 0;
            for j in 0..m {
                let row = &self.compliance[j * m..(j + 1) * m];
                let shift: f64 = row.iter().zip(&self.dp).map(|(c, d)| c * d).sum();
                self.g[j] = self.g_star[j] - shift;
                let (p, dpdg) = sys.coupling_force(j, self.g[j]);
                self.dpdg[j] = dpdg;
                self.res[j] = self.p_star[j] + self.dp[j] - p;
                let r = self.res[j].abs();
                if r > r_max || r.is_nan() {
                    // A NaN is kept as the maximum: it ends the iteration below.
                    r_max = r;
                    worst = j;
                }
            }
            if r_max <= tol {
                return Ok(iterations);
            }
            if !r_max.is_finite() {
                // A non-finite force or gap: let it reach the state, where the driver reports the
                // time and DOF; iterating on NaN would only end as "not converged".
                return Ok(iterations);
            }
            let not_converged = StepError::CouplingNotConverged {
                t: t1,
                coupling: worst,
                residual: r_max,
                iterations,
            };
            if iterations == newton.max_iter {
                return Err(not_converged);
            }
            // Jacobian ∂R_j/∂ΔP_k = δ_jk + P′_j C_jk; solve J δ = −R, then ΔP += δ.
            for j in 0..m {
                for k in 0..m {
                    let delta_jk = if j == k { 1.0 } else { 0.0 };
                    self.jac[j * m + k] = delta_jk + self.dpdg[j] * self.compliance[j * m + k];
                }
                self.res[j] = -self.res[j];
            }
            if !solve_small_dense(&mut self.jac, &mut self.res, m) {
                return Err(not_converged);
            }
            for (d, r) in self.dp.iter_mut().zip(&self.res) {
                *d += r;
            }
            iterations += 1;
        }
    }
}

/// Solves the `m × m` system `a x = b` (row-major `a`) by Gaussian elimination with partial
/// pivoting, overwriting `b` with `x`. Returns false on a zero or non-finite pivot.
///
/// Written by hand because m is the number of couplings (a handful, at most eight in practice):
/// at that size plain elimination on the preallocated scratch costs a few hundred flops, less
/// than the call overhead and workspace set-up of a general dense solver, and it keeps the time
/// step free of allocation. Nothing limits m, but the cost grows as m³/3.
fn solve_small_dense(a: &mut [f64], b: &mut [f64], m: usize) -> bool {
    for c in 0..m {
        let p = (c..m)
            .max_by(|&r, &s| a[r * m + c].abs().total_cmp(&a[s * m + c].abs()))
            .unwrap_or(c);
        let piv = a[p * m + c];
        if piv == 0.0 || !piv.is_finite() {
            return false;
        }
        if p != c {
            for k in 0..m {
                a.swap(p * m + k, c * m + k);
            }
            b.swap(p, c);
        }
        for r in (c + 1)..m {
            let f = a[r * m + c] / piv;
            if f != 0.0 {
                for k in c..m {
                    a[r * m + k] -= f * a[c * m + k];
                }
                b[r] -= f * b[c];
            }
        }
    }
    for c in (0..m).rev() {
        let mut s = b[c];
        for k in (c + 1)..m {
            s -= a[c * m + k] * b[k];
        }
        b[c] = s / a[c * m + c];
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_dense_solve_needs_pivoting() {
        // [[0, 1], [2, 3]] x = [1, 8] has x = [2.5, 1]; the zero leading entry forces a swap.
        let mut a = [0.0, 1.0, 2.0, 3.0];
        let mut b = [1.0, 8.0];
        assert!(solve_small_dense(&mut a, &mut b, 2));
        assert_eq!(b, [2.5, 1.0]);
        let mut singular = [1.0, 2.0, 2.0, 4.0];
        assert!(!solve_small_dense(&mut singular, &mut [1.0, 1.0], 2));
    }
}

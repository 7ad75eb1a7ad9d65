//! Newmark's average-acceleration method (β = 1/4, γ = 1/2) with the couplings solved by Newton on
//! their forces through the compliance of the factorised effective matrix (docs/model.md §6).
//!
//! With `K_eff = K + (2/dt) C + (4/dt²) M`, the equation of motion at `t + dt` is
//! `K_eff x = r − Σ_j P_j(g_j(x)) b_j`, where
//! `r = f(t+dt) + M (4/dt² x_n + 4/dt v_n + a_n) + C (2/dt x_n + v_n)`. One band solve with the predicted forces `P*` (those of the previous
//! step) gives `x*`; the true solution is `x = x* − Σ_k ΔP_k K_eff⁻¹ b_k`, so the gaps are
//! `g_j = g*_j − Σ_k C_jk ΔP_k` with the compliance `C_jk = b_jᵀ K_eff⁻¹ b_k`. The columns of
//! `K_eff⁻¹` at every DOF a coupling can touch are computed once, in [`Newmark::new`]; they are
//! truncated only below 1e-15 of their largest entry, so the compliance is exact to rounding and
//! the step needs no second band solve. Newton then works on the m force corrections alone.
//!
//! When the system gives a [`System::block_partition`], the right-hand side is one fused pass of
//! the block kernels over M and C and the solve is a [`crate::BlockCholesky`] one; the cached
//! columns still come from the band factor (computed once, then dropped). Nothing else changes.

use crate::band::SymBand;
use crate::batch_key::BatchKey;
use crate::blocktri::BlockTri;
use crate::cholesky::{BandCholesky, SparseColumn};
use crate::coupling::{
    check_parameters, effective_matrix, effective_of, update_effective_rows, ColumnCache, CouplingSolve,
};
pub use crate::coupling::{NewtonOptions, NewtonStats, COLUMN_REL_TOL};
use crate::error::{IntegratorError, StepError};
use crate::state::State;
use crate::stepper::{check_orders, consistent_acceleration, ChangedRows, Factor, Operators, Stepper};
use crate::system::{Matrices, System};

/// The average-acceleration stepper. Built once per run; allocates nothing while stepping.
///
/// A step fails with [`StepError::CouplingNotConverged`] (state unchanged) when Newton does not
/// reach `rel_tol · force_scale` within `max_iter` updates or its Jacobian is singular.
///
/// # Panics
/// In a step, when a gap involves a DOF that [`System::coupling_dofs`] did not list (no column
/// of `K_eff⁻¹` was cached for it): the system broke its contract.
#[derive(Debug, Clone)]
pub struct Newmark {
    dt: f64,
    newton: NewtonOptions,
    ops: Operators,
    keff: Factor,
    /// The band factor of `K_eff` that the columns are computed with, when `keff` is a block
    /// factor (with band operators `keff` is that factor): kept for [`Newmark::reuse`].
    keff_band: Option<BandCholesky>,
    mass: Factor,
    /// `K_eff⁻¹ e_d` for every coupling DOF d.
    columns: ColumnCache,
    /// The fingerprint of the matrices, `dt` and options that every part above depends on.
    key: BatchKey,
    /// The matrices as factorised, kept only for a system that [`System::changes_matrices`]:
    /// what [`Stepper::change_matrices`] compares new matrices with, to redo only the rows,
    /// columns and factors that changed.
    factorised: Option<Box<Factorised>>,
    /// True once [`Stepper::change_matrices`] replaced the system's matrices: the parts above
    /// are no longer those of `key` ([`Newmark::reuse`] then builds anew).
    changed: bool,
    // Scratch, all sized in `new`.
    xs: Vec<f64>,
    p: Vec<f64>,
    q: Vec<f64>,
    couplings: CouplingSolve,
    stats: NewtonStats,
}

/// What a [`Newmark`] stepper over a system that changes its matrices keeps of the matrices
/// it factorised.
#[derive(Debug, Clone)]
struct Factorised {
    /// M, C and K (band storage).
    matrices: Matrices,
    /// `K_eff` (band storage).
    effective: SymBand,
    /// The block copy of `K_eff` the block factor was made of (block operators; made at the
    /// first change).
    effective_blocks: Option<BlockTri>,
}

impl Factorised {
    fn of<S: System + ?Sized>(sys: &S, dt: f64) -> Factorised {
        Factorised {
            matrices: Matrices {
                mass: sys.mass().clone(),
                damping: sys.damping().clone(),
                stiffness: sys.stiffness().clone(),
                block_partition: None,
            },
            effective: effective_matrix(sys, dt),
            effective_blocks: None,
        }
    }
}

impl Newmark {
    /// Assembles and factorises `K_eff` and `M`, and caches the `K_eff⁻¹` columns at every DOF of
    /// [`System::coupling_dofs`]; with a [`System::block_partition`], builds the block copies and
    /// block factors as well.
    ///
    /// # Errors
    /// An invalid `dt` or option, matrices of different orders, a coupling DOF out of range,
    /// `K_eff` or `M` not positive definite (M is needed for the initial acceleration), or a
    /// block partition that does not fit the matrices.
    pub fn new<S: System + ?Sized>(
        sys: &S,
        dt: f64,
        newton: NewtonOptions,
    ) -> Result<Newmark, IntegratorError> {
        check_parameters(dt, &newton)?;
        let n = check_orders(sys)?;
        let ops = Operators::new(sys)?;
        let keff_band = effective_matrix(sys, dt);
        let keff = BandCholesky::factor(&keff_band)?;
        let mass = ops.factor(sys.mass(), "the mass matrix")?;

        let mut dofs = sys.coupling_dofs();
        dofs.sort_unstable();
        dofs.dedup();
        let mut columns = ColumnCache::new(n);
        columns.add(&dofs, &keff)?;
        // The time loop solves with the block factor when there is one; the band one is needed
        // for the columns only (kept for those of another system, Newmark::reuse).
        let (keff, keff_band) = match &ops {
            Operators::Band | Operators::OwnBand(_) => (Factor::Band(keff), None),
            Operators::Block(_) => (
                ops.factor(&keff_band, "the effective matrix K + 2/dt C + 4/dt² M")?,
                Some(keff),
            ),
        };
        let key = BatchKey::new(sys, dt, &newton);
        Ok(Newmark::with_parts(
            sys, dt, newton, ops, keff, keff_band, mass, columns, key,
        ))
    }

    /// The stepper from its parts, with fresh scratch and statistics.
    #[allow(clippy::too_many_arguments)]
    fn with_parts<S: System + ?Sized>(
        sys: &S,
        dt: f64,
        newton: NewtonOptions,
        ops: Operators,
        keff: Factor,
        keff_band: Option<BandCholesky>,
        mass: Factor,
        columns: ColumnCache,
        key: BatchKey,
    ) -> Newmark {
        let n = sys.n_dof();
        Newmark {
            dt,
            newton,
            ops,
            keff,
            keff_band,
            mass,
            columns,
            key,
            factorised: sys.changes_matrices().then(|| Box::new(Factorised::of(sys, dt))),
            changed: false,
            xs: vec![0.0; n],
            p: vec![0.0; n],
            q: vec![0.0; n],
            couplings: CouplingSolve::new(sys.n_couplings()),
            stats: NewtonStats::default(),
        }
    }

    /// The stepper of `sys` at `dt` with `newton`, built from `self`, a stepper whose run is
    /// over. When `sys` has the [`BatchKey`] of the system `self` was built for (the same M, C,
    /// K, block partition, `dt` and Newton options), its operators, factors and cached columns
    /// are kept and only the columns of coupling DOFs not cached yet are computed: each of
    /// those depends on the key alone, so the stepper is bit for bit [`Newmark::new`]`(sys, dt,
    /// newton)` (scratch and statistics are fresh) at a fraction of the cost. Otherwise it is
    /// [`Newmark::new`]. Columns of DOFs that `sys` does not couple stay cached, unused.
    ///
    /// # Errors
    /// Those of [`Newmark::new`].
    pub fn reuse<S: System + ?Sized>(
        self,
        sys: &S,
        dt: f64,
        newton: NewtonOptions,
    ) -> Result<Newmark, IntegratorError> {
        check_parameters(dt, &newton)?;
        check_orders(sys)?;
        let key = BatchKey::new(sys, dt, &newton);
        if key != self.key || self.changed {
            return Newmark::new(sys, dt, newton);
        }
        let Newmark {
            ops,
            keff,
            keff_band,
            mass,
            mut columns,
            ..
        } = self;
        let mut dofs = sys.coupling_dofs();
        dofs.sort_unstable();
        dofs.dedup();
        match (&keff, &keff_band) {
            (_, Some(band)) | (Factor::Band(band), None) => columns.add(&dofs, band)?,
            (Factor::Block(_), None) => unreachable!("a block factor keeps its band factor"),
        }
        Ok(Newmark::with_parts(
            sys, dt, newton, ops, keff, keff_band, mass, columns, key,
        ))
    }

    /// Newton iteration counts since the last initialise.
    pub fn newton_stats(&self) -> NewtonStats {
        self.stats
    }

    /// The cached column `K_eff⁻¹ e_dof`, if `dof` is a coupling DOF.
    pub fn compliance_column(&self, dof: usize) -> Option<&SparseColumn> {
        self.columns.get(dof)
    }
}

impl Newmark {
    /// Recomputes the stale columns (`ColumnCache::mark_stale`) of the DOFs the step's gaps
    /// involve, with the band factor of the current `K_eff` (the time loop's with band
    /// operators; with block ones computed here, once after a change). Nothing is done, and
    /// nothing allocated, when no column is stale.
    fn refresh_used_columns(&mut self, t: f64) -> Result<(), StepError> {
        let dofs = || {
            self.couplings
                .gaps
                .iter()
                .flat_map(|g| g.dofs[..g.len].iter().copied())
        };
        if !self.columns.any_stale(dofs()) {
            return Ok(());
        }
        let dofs: Vec<usize> = dofs().collect();
        let band = match (&self.keff, &mut self.keff_band) {
            (Factor::Band(b), _) => b,
            (Factor::Block(_), Some(b)) => &*b,
            (Factor::Block(_), slot @ None) => {
                let kept = self
                    .factorised
                    .as_ref()
                    .expect("columns turn stale only in change_matrices, which keeps K_eff");
                &*slot.insert(BandCholesky::factor(&kept.effective).map_err(|e| refused_at(t, e))?)
            }
        };
        self.columns.refresh(dofs, band);
        Ok(())
    }
}

/// The step error of matrices a system gave at `t` that cannot be used.
fn refused_at(t: f64, e: IntegratorError) -> StepError {
    match e {
        IntegratorError::NotPositiveDefinite { row, pivot } => {
            StepError::ChangedMatricesRefused { t, row, pivot }
        }
        _ => StepError::ChangedMatricesRefused {
            t,
            row: usize::MAX,
            pivot: f64::NAN,
        },
    }
}

impl<S: System + ?Sized> Stepper<S> for Newmark {
    fn dt(&self) -> f64 {
        self.dt
    }

    fn initialise(&mut self, sys: &S, state: &mut State) {
        state.assert_fits(sys);
        consistent_acceleration(sys, &self.ops, &self.mass, state);
        self.stats = NewtonStats::default();
    }

    /// Rebuilds from `matrices` what depends on the rows in which they differ from the
    /// matrices factorised (bit for bit; M, C and K compared row by row): those rows of `K_eff`
    /// and of the block (or band) copies of M, C and K, the block factor of `K_eff` from each
    /// changed block row until it settles to its old bits ([`crate::BlockCholesky::refactor_blocks`];
    /// a band factor anew), and the factor of M when M changed; the cached columns whose
    /// range holds a changed row are marked stale and recomputed when a step first needs one
    /// (`ColumnCache::mark_stale`; the others are exact to their truncation). With block
    /// operators the band factor of `K_eff` is computed only then. Every number is the one a
    /// rebuild from scratch gives. The cost, paid only at the shifts where the system changes
    /// its matrices, is the comparison, the changed rows and the factor's blocks near them, plus
    /// one solve per column a step needs while stale.
    fn change_matrices(&mut self, sys: &S, matrices: Matrices, t: f64) -> Result<(), StepError> {
        let refused = |e: IntegratorError| refused_at(t, e);
        let dt = self.dt;
        let kept = self
            .factorised
            .get_or_insert_with(|| Box::new(Factorised::of(sys, dt)));
        self.changed = true;
        if let Some(sizes) = matrices.block_partition.as_deref() {
            if self.ops.partition_differs(sizes) {
                // Another partition: every block copy and factor anew, every column stale.
                let (m, c, k) = (&matrices.mass, &matrices.damping, &matrices.stiffness);
                let ops = Operators::of_matrices(&matrices, sizes).map_err(refused)?;
                kept.effective = effective_of(m, c, k, dt);
                kept.effective_blocks = None;
                self.keff = ops
                    .factor(&kept.effective, "the effective matrix K + 2/dt C + 4/dt² M")
                    .map_err(refused)?;
                self.keff_band = None;
                self.mass = ops.factor(m, "the mass matrix").map_err(refused)?;
                self.columns.mark_stale(&(0..m.n()).collect::<Vec<_>>());
                self.ops = ops;
                kept.matrices = matrices;
                return Ok(());
            }
        }
        let changed = ChangedRows::between(&kept.matrices, &matrices);
        if changed.any.is_empty() {
            return Ok(());
        }
        // K_eff in the changed rows (anew when its order or bandwidth changed).
        let (m, c, k) = (&matrices.mass, &matrices.damping, &matrices.stiffness);
        let rows = if kept.effective.n() == m.n() && kept.effective.kd() == m.kd().max(c.kd()).max(k.kd()) {
            update_effective_rows(&mut kept.effective, m, c, k, dt, changed.any.iter().copied());
            changed.any.clone()
        } else {
            kept.effective = effective_of(m, c, k, dt);
            kept.effective_blocks = None;
            (0..m.n()).collect()
        };
        self.ops.update(&matrices, &changed).map_err(refused)?;
        self.columns.mark_stale(&rows);
        // The time loop's factor; with block operators the band one (the columns' source)
        // waits until a stale column is needed.
        self.ops
            .refactor(
                &mut self.keff,
                &kept.effective,
                &rows,
                &mut kept.effective_blocks,
                "the effective matrix K + 2/dt C + 4/dt² M",
            )
            .map_err(refused)?;
        self.keff_band = None;
        if !changed.mass.is_empty() {
            self.mass = self
                .ops
                .factor(&matrices.mass, "the mass matrix")
                .map_err(refused)?;
        }
        kept.matrices = matrices;
        Ok(())
    }

    fn step(&mut self, sys: &S, state: &mut State) -> Result<(), StepError> {
        let dt = self.dt;
        let t1 = state.t + dt;
        let (c_x, c_v) = (4.0 / (dt * dt), 4.0 / dt);

        // r = f(t1) + M (4/dt² x + 4/dt v + a) + C (2/dt x + v) − Σ P*_j b_j
        self.xs.fill(0.0);
        sys.add_external_force(t1, &mut self.xs);
        let c_q = 2.0 / dt;
        for ((((p, q), &x), &v), &a) in self
            .p
            .iter_mut()
            .zip(&mut self.q)
            .zip(&state.x)
            .zip(&state.v)
            .zip(&state.a)
        {
            *p = c_x * x + c_v * v + a;
            *q = c_q * x + v;
        }
        self.ops.add_mass_damping(sys, &self.p, &self.q, &mut self.xs);
        self.couplings
            .predict(sys, t1, &state.coupling_force, &mut self.xs, 1, 0);
        self.refresh_used_columns(state.t)?;
        self.keff.solve_in_place(&mut self.xs); // x*

        if self.couplings.len() > 0 {
            let iterations = self
                .couplings
                .solve(sys, t1, &self.newton, &self.columns, &self.xs, 1, 0)?;
            self.stats.steps += 1;
            self.stats.last_iterations = iterations;
            self.stats.max_iterations = self.stats.max_iterations.max(iterations);
            self.stats.total_iterations += iterations;
            self.couplings.correct(
                &self.columns,
                &mut self.xs,
                1,
                0,
                false,
                &mut state.coupling_force,
                &mut state.gap,
            );
        }

        // a₊ = 4/dt² (x₊ − x) − 4/dt v − a;  v₊ = v + dt/2 (a + a₊)  (zipped: no bounds checks,
        // so the loop vectorises)
        let half_dt = 0.5 * dt;
        for (((x, v), a), &x1) in state
            .x
            .iter_mut()
            .zip(&mut state.v)
            .zip(&mut state.a)
            .zip(&self.xs)
        {
            let (x0, v0, a0) = (*x, *v, *a);
            let a1 = c_x * (x1 - x0) - c_v * v0 - a0;
            *x = x1;
            *v = v0 + half_dt * (a0 + a1);
            *a = a1;
        }
        state.t = t1;
        Ok(())
    }
}

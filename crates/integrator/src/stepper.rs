//! The [`Stepper`] trait: one time step of a method, nothing else (the loop is [`crate::run`]'s).

use crate::band::SymBand;
use crate::block_cholesky::BlockCholesky;
use crate::blocktri::BlockTri;
use crate::cholesky::BandCholesky;
use crate::error::{IntegratorError, StepError};
use crate::state::State;
use crate::system::System;

/// A time-stepping method for a [`System`].
///
/// A stepper is built once per run (factorisations, caches and all scratch are prepared in its
/// constructor) and then only advances a [`State`]; it never records, reports progress or decides
/// when to stop: [`crate::run`] does.
pub trait Stepper<S: System + ?Sized> {
    /// The constant time step.
    fn dt(&self) -> f64;

    /// Makes `state` consistent at `state.t`, from `state.x` and `state.v`: the gaps, the
    /// coupling forces and the acceleration `a0 = M⁻¹ (f − C v − K x − Σ P b)`; resets whatever
    /// the method carries from step to step. Call it once before the first step.
    fn initialise(&mut self, sys: &S, state: &mut State);

    /// Advances `state` by [`Stepper::dt`]. On error the state is left as it was.
    fn step(&mut self, sys: &S, state: &mut State) -> Result<(), StepError>;

    /// Applies a [`crate::DofShift`] of the system to what the method carries from step to step
    /// besides the [`State`] (the driver shifts the state itself). The default: nothing to shift.
    fn shift(&mut self, _shift: &crate::DofShift<'_>) {}

    /// Steps from now on with `matrices` (those of [`System::matrices_after_shift`], at time
    /// `t`), rebuilding every factor and cache that depends on M, C or K. `sys` is the system
    /// the stepper was built for: its own M, C and K are those the stepper started with. The default refuses
    /// ([`StepError::ChangedMatricesRefused`]): a method that cannot rebuild must not step on
    /// with stale matrices.
    fn change_matrices(
        &mut self,
        _sys: &S,
        _matrices: crate::system::Matrices,
        t: f64,
    ) -> Result<(), StepError> {
        Err(StepError::ChangedMatricesRefused {
            t,
            row: usize::MAX,
            pivot: f64::NAN,
        })
    }
}

/// The system's M, C, K in the form the steppers multiply with: the band matrices of the system,
/// or block-tridiagonal copies of them when it gives a [`System::block_partition`].
#[derive(Debug, Clone)]
pub(crate) enum Operators {
    Band,
    /// Band matrices the stepper holds itself (given after a DOF shift,
    /// [`System::matrices_after_shift`]) in place of the system's.
    OwnBand(Box<crate::system::Matrices>),
    Block(Box<BlockMatrices>),
}

/// Block-tridiagonal copies of M, C and K (same partition).
#[derive(Debug, Clone)]
pub(crate) struct BlockMatrices {
    mass: BlockTri,
    damping: BlockTri,
    stiffness: BlockTri,
}

/// A factorised matrix of the system (M or K_eff), band or block to match [`Operators`].
#[derive(Debug, Clone)]
pub(crate) enum Factor {
    Band(BandCholesky),
    Block(BlockCholesky),
}

impl Factor {
    /// Solves `A x = b` in place. Allocates nothing.
    #[inline]
    pub(crate) fn solve_in_place(&self, b: &mut [f64]) {
        match self {
            Factor::Band(c) => c.solve_in_place(b),
            Factor::Block(c) => c.solve_in_place(b),
        }
    }
}

/// The rows in which new matrices differ from old ones, bit for bit, matrix by matrix (sorted),
/// and their union.
#[derive(Debug, Clone, Default)]
pub(crate) struct ChangedRows {
    pub(crate) mass: Vec<usize>,
    pub(crate) damping: Vec<usize>,
    pub(crate) stiffness: Vec<usize>,
    pub(crate) any: Vec<usize>,
}

impl ChangedRows {
    /// The changed rows from `old` to `new` (every row of a matrix whose order or bandwidth
    /// changed). Row i of a band holds the entries (i, j ≤ i): a changed (i, j) marks both i
    /// and j, the two rows it belongs to.
    pub(crate) fn between(old: &crate::system::Matrices, new: &crate::system::Matrices) -> ChangedRows {
        let mass = changed_rows(&old.mass, &new.mass);
        let damping = changed_rows(&old.damping, &new.damping);
        let stiffness = changed_rows(&old.stiffness, &new.stiffness);
        let mut any: Vec<usize> = mass.iter().chain(&damping).chain(&stiffness).copied().collect();
        any.sort_unstable();
        any.dedup();
        ChangedRows {
            mass,
            damping,
            stiffness,
            any,
        }
    }
}

/// The rows (sorted) where `new` differs from `old` in some stored bit; all of them when the
/// order or bandwidth differs.
fn changed_rows(old: &SymBand, new: &SymBand) -> Vec<usize> {
    let n = new.n();
    if old.n() != n || old.kd() != new.kd() {
        return (0..n).collect();
    }
    let mut mark = vec![false; n];
    for i in 0..n {
        let (a, b) = (old.row(i), new.row(i));
        if a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()) {
            continue;
        }
        for (d, (x, y)) in a.iter().zip(b).enumerate().take(i + 1) {
            if x.to_bits() != y.to_bits() {
                mark[i] = true;
                mark[i - d] = true;
            }
        }
    }
    (0..n).filter(|&i| mark[i]).collect()
}

impl Operators {
    /// Makes these the operators of `new` (a system's matrices after a DOF shift), which differ
    /// from those they were made of only in the rows of `changed`: block copies are updated in
    /// the block rows of those rows ([`BlockTri::update_rows`], the same numbers as copies made
    /// anew), band operators hold `new`.
    ///
    /// # Errors
    /// Matrices that do not fit the partition ([`BlockTri::update_rows`]); the operators must
    /// then not be used again.
    pub(crate) fn update(
        &mut self,
        new: &crate::system::Matrices,
        changed: &ChangedRows,
    ) -> Result<(), IntegratorError> {
        match self {
            Operators::Band | Operators::OwnBand(_) => {
                *self = Operators::OwnBand(Box::new(new.clone()));
            }
            Operators::Block(b) => {
                b.mass.update_rows(&new.mass, &changed.mass, "the mass matrix")?;
                b.damping
                    .update_rows(&new.damping, &changed.damping, "the damping matrix")?;
                b.stiffness
                    .update_rows(&new.stiffness, &changed.stiffness, "the stiffness matrix")?;
            }
        }
        Ok(())
    }

    /// The block copies when `sys` gives a partition (checked against M, C and K), else `Band`.
    /// True when these are block operators of another partition than `sizes`.
    pub(crate) fn partition_differs(&self, sizes: &[usize]) -> bool {
        match self {
            Operators::Band | Operators::OwnBand(_) => false,
            Operators::Block(b) => b.mass.block_sizes() != sizes,
        }
    }

    /// Block operators of `m` for the partition `sizes`.
    pub(crate) fn of_matrices(
        m: &crate::system::Matrices,
        sizes: &[usize],
    ) -> Result<Operators, IntegratorError> {
        Ok(Operators::Block(Box::new(BlockMatrices {
            mass: BlockTri::from_band_named(&m.mass, sizes, "the mass matrix")?,
            damping: BlockTri::from_band_named(&m.damping, sizes, "the damping matrix")?,
            stiffness: BlockTri::from_band_named(&m.stiffness, sizes, "the stiffness matrix")?,
        })))
    }

    pub(crate) fn new<S: System + ?Sized>(sys: &S) -> Result<Operators, IntegratorError> {
        let Some(sizes) = sys.block_partition() else {
            return Ok(Operators::Band);
        };
        Ok(Operators::Block(Box::new(BlockMatrices {
            mass: BlockTri::from_band_named(sys.mass(), &sizes, "the mass matrix")?,
            damping: BlockTri::from_band_named(sys.damping(), &sizes, "the damping matrix")?,
            stiffness: BlockTri::from_band_named(sys.stiffness(), &sizes, "the stiffness matrix")?,
        })))
    }

    /// Factorises `a` (M, or a combination of M, C and K with their pattern) for this path.
    pub(crate) fn factor(&self, a: &SymBand, what: &'static str) -> Result<Factor, IntegratorError> {
        match self {
            Operators::Band | Operators::OwnBand(_) => Ok(Factor::Band(BandCholesky::factor(a)?)),
            Operators::Block(b) => {
                let blocks = BlockTri::from_band_named(a, b.mass.block_sizes(), what)?;
                Ok(Factor::Block(BlockCholesky::factor(&blocks)?))
            }
        }
    }

    /// Refactorises `factor` (of this path, for a matrix of `a`'s pattern) for `a`, which equals
    /// the matrix factorised in every row but those of `changed` (sorted, not empty). A block
    /// factor works on `blocks`, the block copy of the matrix factorised (made here when `None`,
    /// else updated in the block rows of `changed`), and redoes its blocks from the block of
    /// each changed row until they settle to their old bits ([`BlockCholesky::refactor_blocks`],
    /// the same bits as a new factor); a band one is factorised anew.
    pub(crate) fn refactor(
        &self,
        factor: &mut Factor,
        a: &SymBand,
        changed: &[usize],
        blocks: &mut Option<BlockTri>,
        what: &'static str,
    ) -> Result<(), IntegratorError> {
        match (self, &mut *factor) {
            (Operators::Block(b), Factor::Block(f)) => {
                let blocks = match blocks {
                    Some(copy) => {
                        copy.update_rows(a, changed, what)?;
                        copy
                    }
                    None => blocks.insert(BlockTri::from_band_named(a, b.mass.block_sizes(), what)?),
                };
                let part = blocks.partition();
                let mut rows: Vec<usize> = changed.iter().map(|&i| part.block_of(i)).collect();
                rows.dedup();
                f.refactor_blocks(blocks, &rows).map(|_| ())
            }
            _ => {
                *factor = self.factor(a, what)?;
                Ok(())
            }
        }
    }

    /// `y += alpha · (C v + K x)`.
    pub(crate) fn add_damping_stiffness<S: System + ?Sized>(
        &self,
        sys: &S,
        alpha: f64,
        v: &[f64],
        x: &[f64],
        y: &mut [f64],
    ) {
        match self {
            Operators::Band => {
                sys.damping().mul_vec_add(alpha, v, y);
                sys.stiffness().mul_vec_add(alpha, x, y);
            }
            Operators::OwnBand(m) => {
                m.damping.mul_vec_add(alpha, v, y);
                m.stiffness.mul_vec_add(alpha, x, y);
            }
            Operators::Block(b) => BlockTri::fused_mul_vec_add(alpha, &b.damping, v, &b.stiffness, x, y),
        }
    }

    /// `y += M p + C q`.
    pub(crate) fn add_mass_damping<S: System + ?Sized>(&self, sys: &S, p: &[f64], q: &[f64], y: &mut [f64]) {
        match self {
            Operators::Band => {
                sys.mass().mul_vec_add(1.0, p, y);
                sys.damping().mul_vec_add(1.0, q, y);
            }
            Operators::OwnBand(m) => {
                m.mass.mul_vec_add(1.0, p, y);
                m.damping.mul_vec_add(1.0, q, y);
            }
            Operators::Block(b) => BlockTri::fused_mul_vec_add(1.0, &b.mass, p, &b.damping, q, y),
        }
    }
}

/// Evaluates the gaps and coupling forces at `state.x`, `state.t` into the state and overwrites
/// `state.a` with `M⁻¹ (f(t) − C v − K x − Σ_j P_j b_j)`. Allocates nothing.
pub(crate) fn consistent_acceleration<S: System + ?Sized>(
    sys: &S,
    ops: &Operators,
    mass: &Factor,
    state: &mut State,
) {
    let t = state.t;
    let a = &mut state.a;
    a.fill(0.0);
    sys.add_external_force(t, a);
    ops.add_damping_stiffness(sys, -1.0, &state.v, &state.x, a);
    for j in 0..sys.n_couplings() {
        let gap = sys.gap(j, t);
        let g = gap.eval(&state.x);
        let (p, _) = sys.coupling_force(j, g);
        state.gap[j] = g;
        state.coupling_force[j] = p;
        gap.scatter_add(-p, a);
    }
    mass.solve_in_place(a);
}

/// `Ok` when `value` is positive and finite.
pub(crate) fn check_positive(name: &'static str, value: f64) -> Result<(), IntegratorError> {
    if value > 0.0 && value.is_finite() {
        Ok(())
    } else {
        Err(IntegratorError::InvalidParameter {
            name,
            value,
            requirement: "must be positive and finite",
        })
    }
}

/// The common order of M, C and K.
pub(crate) fn check_orders<S: System + ?Sized>(sys: &S) -> Result<usize, IntegratorError> {
    let n = sys.mass().n();
    for (what, found) in [
        ("the damping matrix", sys.damping().n()),
        ("the stiffness matrix", sys.stiffness().n()),
        ("System::n_dof", sys.n_dof()),
    ] {
        if found != n {
            return Err(IntegratorError::DimensionMismatch {
                what,
                expected: n,
                found,
            });
        }
    }
    Ok(n)
}

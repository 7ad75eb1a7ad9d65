//! The system the integrator steps: linear banded M, C, K plus local nonlinear couplings.

use crate::band::SymBand;

/// Most DOFs one coupling's gap may involve (e.g. one DOF of a body plus the four Hermite DOFs of
/// the beam element it touches is five).
pub const MAX_GAP_DOFS: usize = 8;

/// The gap of one local coupling at one instant: `g = Σ coeffs[i] · x[dofs[i]] − offset`.
///
/// The coupling force `P(g)` acts on the system as the generalised force `−P · b`, where `b` is
/// the sparse vector `(dofs, coeffs)`: a force that derives from a potential `U(g)` with `P = U′`.
/// For a one-sided contact, `g` is the compression and `P ≥ 0` the contact force.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gap {
    /// Number of DOFs in use (`dofs[..len]`, `coeffs[..len]`).
    pub len: usize,
    /// The DOFs of `b` (entries beyond `len` unused).
    pub dofs: [usize; MAX_GAP_DOFS],
    /// The coefficients of `b`, one per DOF of `dofs` (entries beyond `len` unused).
    pub coeffs: [f64; MAX_GAP_DOFS],
    /// The part of the gap that does not depend on the state (e.g. a prescribed surface profile).
    pub offset: f64,
}

impl Gap {
    /// `b · x − offset`.
    pub fn eval(&self, x: &[f64]) -> f64 {
        let mut g = -self.offset;
        for i in 0..self.len {
            g += self.coeffs[i] * x[self.dofs[i]];
        }
        g
    }

    /// `b · v` (the state-dependent part of the gap rate; the offset rate is the system's).
    pub fn dot(&self, v: &[f64]) -> f64 {
        let mut s = 0.0;
        for i in 0..self.len {
            s += self.coeffs[i] * v[self.dofs[i]];
        }
        s
    }

    /// `f += s · b`.
    pub fn scatter_add(&self, s: f64, f: &mut [f64]) {
        for i in 0..self.len {
            f[self.dofs[i]] += s * self.coeffs[i];
        }
    }
}

/// Marks a DOF of a [`DofShift`] that starts at rest (x = v = a = 0) after the shift.
pub const AT_REST: usize = usize::MAX;

/// A re-anchoring of the DOFs between two steps: after it, DOF `i` holds what DOF `source[i]`
/// held before (or rest, for [`AT_REST`]), applied `times` times in a row.
///
/// A system whose mesh moves with its load (a computational window that jumps forward by whole
/// periods of a periodic structure, say) describes the jump by such a map; the integrator only
/// moves values. Every `source[i]` is `≥ i` (or [`AT_REST`]): values move towards lower indices,
/// so the map is applied in place, in increasing `i`, without scratch. The map is borrowed when
/// every jump is the same (a periodic structure) and owned when the system makes it for the jump
/// at hand (a mesh whose layout changes along the structure).
#[derive(Debug, Clone, PartialEq)]
pub struct DofShift<'a> {
    /// For every DOF `i`, the DOF whose value it takes, `≥ i`, or [`AT_REST`].
    pub source: std::borrow::Cow<'a, [usize]>,
    /// How many times the map is applied in a row (0: no shift).
    pub times: usize,
}

impl DofShift<'_> {
    /// Applies the map [`DofShift::times`] times to `v` (length `source.len()`), in place.
    pub fn apply(&self, v: &mut [f64]) {
        for _ in 0..self.times {
            for i in 0..v.len() {
                let s = self.source[i];
                v[i] = if s == AT_REST { 0.0 } else { v[s] };
            }
        }
    }
}

/// M, C and K of a [`System`] (band storage, one order), as [`System::matrices_after_shift`]
/// hands them to a stepper.
#[derive(Debug, Clone, PartialEq)]
pub struct Matrices {
    /// The mass matrix M.
    pub mass: SymBand,
    /// The damping matrix C.
    pub damping: SymBand,
    /// The stiffness matrix K.
    pub stiffness: SymBand,
    /// The block partition these matrices are block tridiagonal for, when it is not the one
    /// the stepper was built with ([`System::block_partition`]): a mesh whose stations move
    /// through the numbering from one shift to the next. `None` keeps the stepper's. Ignored
    /// by a stepper built without a partition (band kernels).
    pub block_partition: Option<Vec<usize>>,
}

/// A second-order system `M ẍ + C ẋ + K x = f(t) − Σ_j P_j(g_j) b_j(t)`, with
/// `g_j = b_j(t) · x − r_j(t)` (see [`Gap`]).
///
/// M, C and K are constant, symmetric and banded; `f(t)` is a known force (gravity, say); the
/// couplings are few and local (each touches at most [`MAX_GAP_DOFS`] DOFs) but may move through
/// the system with time. The integrator knows nothing else about what the system models.
pub trait System {
    /// The mass matrix M.
    fn mass(&self) -> &SymBand;
    /// The damping matrix C.
    fn damping(&self) -> &SymBand;
    /// The stiffness matrix K.
    fn stiffness(&self) -> &SymBand;

    /// Number of DOFs (the order of M, C and K).
    fn n_dof(&self) -> usize {
        self.mass().n()
    }

    /// Adds the known external force `f(t)` into `f`.
    fn add_external_force(&self, t: f64, f: &mut [f64]);

    /// The DOFs into which [`System::add_external_force`] adds, at any time of the run: a range
    /// within `0..n_dof()`. A [`crate::BatchNewmark`] lane reads (and clears) only these entries
    /// of its force vector, so a narrow range spares it a pass over the whole vector each step;
    /// a force added outside the range would be lost. The default, every DOF, is always right.
    fn external_force_dofs(&self) -> std::ops::Range<usize> {
        0..self.n_dof()
    }

    /// Number of local couplings (constant through a run).
    fn n_couplings(&self) -> usize;

    /// The gap operator of coupling `j` at time `t`.
    fn gap(&self, j: usize, t: f64) -> Gap;

    /// The coupling force `P_j(g)` and its derivative `dP_j/dg`.
    fn coupling_force(&self, j: usize, g: f64) -> (f64, f64);

    /// Every DOF that a gap may involve at any time of the run, so that a stepper can prepare
    /// what it needs (e.g. compliance columns) before the time loop instead of inside it.
    fn coupling_dofs(&self) -> Vec<usize>;

    /// Block sizes of a partition of the DOFs into consecutive blocks (summing to the number of
    /// DOFs, each in `1..=`[`crate::MAX_BLOCK`]) for which M, C and K are block tridiagonal:
    /// every non-zero entry couples a block with itself or with a neighbouring block. A system
    /// numbered node by node along a line (a beam, a track) has one: a block per node.
    ///
    /// When it is given, the steppers multiply and solve with the block kernels of
    /// [`crate::BlockTri`] and [`crate::BlockCholesky`], whose independent small dense products
    /// run several times faster than the scalar band recurrences; the results agree with the band
    /// path to rounding. `None` (the default) keeps the band kernels. A partition that does not
    /// fit the matrices makes the stepper's constructor fail with
    /// [`crate::IntegratorError::NotBlockTridiagonal`] (or another typed error), never silently.
    /// Called once, when a stepper is built.
    fn block_partition(&self) -> Option<Vec<usize>> {
        None
    }

    /// The re-anchoring of the DOFs, if any, between the state at `t` and the step to `t_next`
    /// (see [`DofShift`]). [`crate::run`] asks before every step and applies it to `x`, `v`, `a`
    /// (and through [`crate::Stepper::shift`] to whatever a stepper carries between steps); the
    /// gaps at `t_next` are then those of the shifted numbering. M, C and K must be the same
    /// in either numbering (a periodic structure shifted by whole periods), so every
    /// factorisation and cached column stays valid. The default: never.
    fn dof_shift(&self, _t: f64, _t_next: f64) -> Option<DofShift<'_>> {
        None
    }

    /// M, C and K for the step to `t_next` when a [`System::dof_shift`] between `t` and `t_next`
    /// also changes them (a non-uniform structure under a moving mesh: after the jump the mesh
    /// covers another stretch), in the shifted numbering; `None` when they stay those of
    /// [`System::mass`], [`System::damping`] and [`System::stiffness`] as they were. [`crate::run`]
    /// asks right after a shift and hands them to [`crate::Stepper::change_matrices`], which
    /// rebuilds what depends on them; from then on the stepper steps with them, not with the
    /// system's accessors. Only asked when [`System::changes_matrices`] is true. The default:
    /// never.
    fn matrices_after_shift(&self, _t: f64, _t_next: f64) -> Option<Matrices> {
        None
    }

    /// True when [`System::matrices_after_shift`] can ever return matrices. A stepper that
    /// cannot rebuild (a batch, whose lanes share one set of matrices) must refuse such a
    /// system.
    fn changes_matrices(&self) -> bool {
        false
    }

    /// True when [`System::dof_shift`] can ever return a shift. A stepper or batch that cannot
    /// follow shifts must refuse such a system (two systems with equal matrices, one shifting
    /// and one not, do not step alike).
    fn shifts_dofs(&self) -> bool {
        false
    }
}

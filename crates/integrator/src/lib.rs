//! Time stepping of a banded second-order system with local nonlinear couplings.
//!
//! The crate steps `M ẍ + C ẋ + K x = f(t) − Σ_j P_j(g_j) b_j(t)`, where M, C, K are constant,
//! symmetric and banded and each coupling j has a gap `g_j = b_j(t)·x − offset_j(t)` over a few
//! DOFs and a force `P_j(g_j)`. It knows nothing about what the system models.
//!
//! # Principal types
//! - [`System`]: the problem (matrices, the known force, the couplings and their gaps).
//! - [`State`]: `t, x, v, a` and the coupling forces and gaps at `t`; a plain value. Recorders
//!   see it as a [`StateView`] (a batch lane's state is viewed in place).
//! - [`Stepper`]: one time step of a method. [`Newmark`] (average acceleration, implicit,
//!   unconditionally stable; Newton on the coupling forces through cached columns of the
//!   factorised effective matrix) and [`Zhai`] (explicit two-step; refuses an unstable dt).
//! - [`DofShift`]: a re-anchoring of the DOFs between steps (a mesh that moves with its load by
//!   whole periods of a periodic structure), which [`run`] applies when the system asks for one;
//!   after it the system may hand new matrices ([`System::matrices_after_shift`]: a local change
//!   of the structure inside the mesh), and [`Stepper::change_matrices`] redoes only what the
//!   changed rows touch (Newmark: those rows, the factor from them until it settles,
//!   [`BlockCholesky::refactor_blocks`], and the columns whose range holds them).
//! - [`run`]: the one time loop: steps, checks for non-finite values, polls a cancel flag, feeds
//!   the [`Recorder`]s and returns a [`RunReport`] whose [`StopReason`] says how the run ended.
//! - [`PeakRecorder`] and [`HistoryRecorder`]: peaks over an evaluation window and histories at a
//!   stride, of the channels of a [`Probe`].
//! - [`SymBand`] and [`BandCholesky`]: banded symmetric storage and its Cholesky factorisation,
//!   with the local inverse column [`BandCholesky::column`].
//! - [`BlockTri`] and [`BlockCholesky`]: the same matrices stored block tridiagonal (small dense
//!   node blocks, at most [`MAX_BLOCK`]), with vectorised products and a block Cholesky solve
//!   through explicit inverses of the diagonal factors; the steppers use them when the system
//!   gives a [`System::block_partition`].
//! - [`BatchNewmark`] and [`BatchRunner`]: lock-stepped batches of jobs that share M, C, K, `dt`
//!   and the partition (checked by a [`BatchKey`]), each lane bit-identical to its single-job
//!   Newmark run, with lanes that are refilled as their jobs end.
//! - [`set_flush_subnormals`]: flush subnormal numbers to zero on the calling thread (x86-64),
//!   so that the decayed far field of a long track never slows a step.
//!
//! # Sign convention of the coupling
//! The coupling force enters the equations as `−P_j b_j`: a positive `P_j` pushes the gap towards
//! closing (it derives from a potential `U(g)` with `P = U′`). For a contact, `g` is the
//! compression and `P ≥ 0` the compressive force, zero when `g ≤ 0`. `coupling_force` returns
//! `(P, dP/dg)`.
//!
//! # Units
//! None are assumed: any consistent set works (the railsweep model uses SI). Tolerances are
//! relative, or scaled by [`NewtonOptions::force_scale`].
//!
//! # Example: a 1-DOF oscillator stepped by Newmark
//! ```
//! use railsweep_integrator::{
//!     run, Gap, Newmark, NewtonOptions, State, Stepper, StopReason, SymBand, System,
//! };
//!
//! /// `m ẍ + k x = 0`, no couplings.
//! struct Oscillator { m: SymBand, c: SymBand, k: SymBand }
//!
//! impl System for Oscillator {
//!     fn mass(&self) -> &SymBand { &self.m }
//!     fn damping(&self) -> &SymBand { &self.c }
//!     fn stiffness(&self) -> &SymBand { &self.k }
//!     fn add_external_force(&self, _t: f64, _f: &mut [f64]) {}
//!     fn n_couplings(&self) -> usize { 0 }
//!     fn gap(&self, _j: usize, _t: f64) -> Gap { unreachable!("no couplings") }
//!     fn coupling_force(&self, _j: usize, _g: f64) -> (f64, f64) { (0.0, 0.0) }
//!     fn coupling_dofs(&self) -> Vec<usize> { Vec::new() }
//! }
//!
//! let diag = |v: f64| { let mut a = SymBand::zeros(1, 0); a.add(0, 0, v); a };
//! let sys = Oscillator { m: diag(2.0), c: diag(0.0), k: diag(8.0) }; // ω = 2
//! let dt = 1e-3;
//! let mut newmark = Newmark::new(&sys, dt, NewtonOptions::with_force_scale(1.0))?;
//! let mut state = State::for_system(&sys);
//! state.x[0] = 1.0;
//! newmark.initialise(&sys, &mut state);
//! let report = run(&sys, &mut newmark, &mut state, 1000, &mut [], None);
//! assert_eq!(report.stop, StopReason::Completed);
//! // x(1) = cos 2; the method's phase error is (ω dt)² ω t / 12 ≈ 7e-7.
//! assert!((state.x[0] - 2.0_f64.cos()).abs() < 1e-6);
//! # Ok::<(), railsweep_integrator::IntegratorError>(())
//! ```

#![warn(missing_docs)]

mod aligned;
pub mod band;
pub mod batch;
#[cfg(target_arch = "x86_64")]
mod batch_avx;
pub mod batch_key;
mod batch_lanes;
mod batch_passes;
pub mod batch_runner;
pub mod block_cholesky;
pub mod blocktri;
pub mod cholesky;
mod column_rows;
pub mod coupling;
pub mod driver;
pub mod error;
mod kernels;
pub mod newmark;
pub mod progress;
pub mod recorder;
pub mod state;
pub mod stepper;
mod strip_groups;
pub mod subnormal;
pub mod system;
pub mod zhai;

pub use band::SymBand;
pub use batch::{BatchError, BatchNewmark, LaneStep};
pub use batch_key::BatchKey;
pub use batch_lanes::{lane_stride, MAX_LANES};
pub use batch_runner::{run_batch, Advance, BatchResult, BatchRunner, BatchStats, FinishedLane, Rejected};
pub use block_cholesky::BlockCholesky;
pub use blocktri::BlockTri;
pub use cholesky::{BandCholesky, SparseColumn};
pub use coupling::{NewtonOptions, NewtonStats};
pub use driver::run;
pub use error::{IntegratorError, StepError};
pub use kernels::MAX_BLOCK;
pub use newmark::Newmark;
pub use progress::{RunReport, StopReason};
pub use recorder::{ChannelPeak, HistoryRecorder, PeakRecorder, Probe, Recorder};
pub use state::{Dofs, State, StateView};
pub use stepper::Stepper;
pub use subnormal::{flush_subnormals_enabled, set_flush_subnormals};
pub use system::{DofShift, Gap, Matrices, System, AT_REST, MAX_GAP_DOFS};
pub use zhai::{StabilityLimit, Zhai, ZhaiOptions};

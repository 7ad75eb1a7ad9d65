//! The integration tests of the integrator, one module a file, in one test binary: one link for
//! all of them, and their tests share the test threads (`cargo test -p railsweep-integrator --test integrator
//! MODULE::` runs one file's). `common` holds the helpers they share.
//! `alloc.rs`, `batch_alloc.rs` are binaries of their own: each installs a counting
//! `#[global_allocator]`, which must see no other test's allocations.

mod common;

mod batch;
mod block_path;
mod blocktri;
mod change_matrices;
mod cholesky;
mod driver;
mod hertz;
mod newmark;
mod newmark_reuse;
mod oscillators;
mod zhai;

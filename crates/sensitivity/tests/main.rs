//! The integration tests of the sensitivity crate, one module a file, in one test binary: one link for
//! all of them, and their tests share the test threads (`cargo test -p railsweep-sensitivity --test sensitivity
//! MODULE::` runs one file's). `common` holds the helpers they share.

mod common;

mod designs;
mod distributions;
mod morris;
mod salib;
mod sobol_analysis;
mod sobol_convergence;
mod uncertainty;

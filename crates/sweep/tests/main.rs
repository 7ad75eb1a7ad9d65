//! The integration tests of the sweep crate, one module a file, in one test binary: one link for
//! all of them, and their tests share the test threads (`cargo test -p railsweep-sweep --test sweep
//! MODULE::` runs one file's). `support` holds the helpers they share.

mod support;

mod defects;
mod energy;
mod full_job;
mod module_layers;
mod segments;
mod train;
mod vibration_convergence;
mod wheels;
mod window;

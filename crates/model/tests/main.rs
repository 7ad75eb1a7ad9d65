//! The integration tests of the model, one module a file, in one test binary: one link for
//! all of them, and their tests share the test threads (`cargo test -p railsweep-model --test model
//! MODULE::` runs one file's). `support` holds the helpers they share.

mod support;

mod carbody_pitch;
mod coupled_static;
mod irregularity_periodogram;
mod irregularity_profiles;
mod irregularity_realisation;
mod irregularity_spectra;
mod moving_load;
mod track_convergence;
mod track_defects;
mod track_errors;
mod track_properties;
mod track_segments;
mod track_winkler;
mod train_static;
mod vibration_bands;
mod vibration_comfort;
mod vibration_levels;
mod vibration_safety;
mod vibration_sperling;
mod vibration_welch;
mod wheel_geometry;
mod window;

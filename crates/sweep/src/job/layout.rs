//! A job's layout, derived once from its spec: the track length (whole periods of the track
//! structure), the run layout of the wheels, the window of evaluation, the number of time steps
//! and the solved mesh (the whole track or a moving window, docs/model.md §7). `prepare`,
//! `railsweep plan` (model size and steps) and the checks of [`crate::job::validate`] all take
//! these figures from here, so that a job planned is the job that runs.

use railsweep_model::coupled::{RunLayout, RunTimes};
use railsweep_model::irregularity::MeasuredProfile;
use railsweep_model::train::Train;
use railsweep_model::window::{window_periods, WindowMargins};

use crate::job::outcome::JobFailure;
use crate::job::spec::{
    JobSpec, Method, WindowSetting, AUTO_WINDOW_MIN_TRACK_LENGTH_M, WINDOW_AHEAD_M, WINDOW_BEHIND_M,
};

/// The layout of a job as the model takes it.
pub fn run_layout(spec: &JobSpec) -> RunLayout {
    RunLayout {
        rear_wheel_start_m: spec.layout.rear_wheel_start_m,
        lead_in_m: spec.layout.lead_in_m,
        end_margin_m: spec.layout.end_margin_m,
    }
}

/// The default track length (before rounding to whole periods): 200 m for a single vehicle,
/// [`RunLayout::default_track_length_m`] for a train (docs/model.md §12). A train that is not
/// valid gets the single-vehicle default here; its own check reports it.
pub fn default_track_length_m(spec: &JobSpec) -> f64 {
    match spec.vehicle.train() {
        Ok(train) => run_layout(spec).default_track_length_m(&train),
        Err(_) => RunLayout::DEFAULT_TRACK_LENGTH_M,
    }
}

/// The track length a job runs on: the layout's, or the default / the profile's span, rounded
/// down to whole periods of the track structure (of the last segment, from its start, on a
/// track of segments).
pub fn track_length_m(spec: &JobSpec, measured: Option<&MeasuredProfile>) -> Result<f64, JobFailure> {
    let wanted = match (spec.layout.track_length_m, measured) {
        (Some(l), _) => l,
        (None, Some(m)) => {
            let (a, b) = m.x_range_m();
            if a > 0.0 {
                return Err(JobFailure::input(format!(
                    "{}: the profile starts at x = {a} m; a profile file's x is the track coordinate and must start at 0",
                    m.source()
                )));
            }
            b
        }
        (None, None) => default_track_length_m(spec),
    };
    spec.track
        .whole_length_m(wanted)
        .map_err(|allowed| JobFailure::input(format!("layout.track_length_m = {wanted}: {allowed}")))
}

/// The window margins a job runs with on a track of `length_m` whose wheels start at
/// `wheel_start_m`, or `None` for the whole track (docs/model.md §7, "Moving window").
///
/// `full`: the whole track. A margins object: a window with those margins (unset:
/// [`WINDOW_BEHIND_M`] behind, [`WINDOW_AHEAD_M`] ahead); the model refuses it on a track with
/// a pad scatter or when it would not be shorter than the track. `auto`: the default margins on a track of at least
/// [`AUTO_WINDOW_MIN_TRACK_LENGTH_M`] whose window is shorter than the track and that the window
/// can ride ([`crate::job::track_spec::TrackSpec::rides_in_a_window`]) under method newmark, the whole track otherwise.
/// Local defects and segments ride in the window, which refactorises while one is inside it
/// (docs/model.md §7, "Defects and segments"); Zhai's method cannot rebuild its
/// operators at a jump, so with either it keeps the whole track.
pub fn window_margins(spec: &JobSpec, length_m: f64, wheel_start_m: &[f64]) -> Option<WindowMargins> {
    let defaults = WindowMargins {
        behind_m: WINDOW_BEHIND_M,
        ahead_m: WINDOW_AHEAD_M,
    };
    match spec.layout.window {
        WindowSetting::Full => None,
        WindowSetting::Margins { behind_m, ahead_m } => Some(WindowMargins {
            behind_m: behind_m.unwrap_or(defaults.behind_m),
            ahead_m: ahead_m.unwrap_or(defaults.ahead_m),
        }),
        WindowSetting::Auto => {
            // Over segments of different meshes the window holds whole periods of each; the
            // longest period bounds its length from above.
            let period = spec.track.longest_period_m();
            let first = wheel_start_m.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let last = wheel_start_m.iter().copied().fold(f64::INFINITY, f64::min);
            let n = window_periods(&defaults, last, first - last, period);
            let shorter = (n as f64 + 0.5) * period < length_m;
            let uniform = spec.track.defects().is_empty() && !spec.track.is_segmented();
            let windowable = uniform || (spec.method != Method::Zhai && spec.track.rides_in_a_window());
            (windowable && length_m >= AUTO_WINDOW_MIN_TRACK_LENGTH_M && shorter).then_some(defaults)
        }
    }
}

/// Everything about a job that follows from its spec and its measured profile (if any) before
/// anything is built: the one derivation of `prepare`, `railsweep plan` and the checks.
#[derive(Debug, Clone)]
pub struct JobLayout {
    /// The track length, whole periods of the track structure, m.
    pub length_m: f64,
    /// The model's train (one car for a single vehicle).
    pub train: Train,
    /// Where the wheels start and when the evaluation window opens and closes.
    pub times: RunTimes,
    /// Time steps: the run ends at the first step at or after the window closes.
    pub n_steps: usize,
    /// The moving window's margins, or `None` for the whole track.
    pub window: Option<WindowMargins>,
}

impl JobLayout {
    /// The layout of `spec` on its track (`measured`: the job's profile file, read, which sets
    /// the length when the layout does not).
    pub fn new(spec: &JobSpec, measured: Option<&MeasuredProfile>) -> Result<JobLayout, JobFailure> {
        let length_m = track_length_m(spec, measured)?;
        let layout = run_layout(spec);
        // A single vehicle or a train (docs/model.md §12).
        let train = spec.vehicle.train()?;
        let times = layout.train_times(&train, length_m, spec.speed_m_per_s())?;
        // The 1e-9 keeps a window that closes on a step time from taking one step more.
        let n_steps = (times.window_close_s / spec.dt_s - 1e-9).ceil() as usize;
        let window = window_margins(spec, length_m, &times.wheel_start_m);
        Ok(JobLayout {
            length_m,
            train,
            times,
            n_steps,
            window,
        })
    }

    /// The time of the last step, with a margin for the rounding of the accumulated step times,
    /// s: the time up to which the system checks the gaps against the track and the profile.
    pub fn t_last_s(&self, spec: &JobSpec) -> f64 {
        self.n_steps as f64 * spec.dt_s * (1.0 + 1e-9)
    }

    /// The last step evaluates the gaps at that step's time: a layout whose last step takes the
    /// front wheel past the track end is refused with its field, never a panic.
    pub fn check_end(&self, spec: &JobSpec) -> Result<(), JobFailure> {
        let speed = spec.speed_m_per_s();
        let x_front_last = self.times.wheel_start_m[0] + speed * self.t_last_s(spec);
        if x_front_last > self.length_m {
            return Err(JobFailure::input(format!(
                "layout.end_margin_m = {}: the last time step takes the front wheel to x = {x_front_last:.4} m, past the end of the {} m track; allowed an end margin of at least one step's travel, V·dt = {:.4} m",
                spec.layout.end_margin_m,
                self.length_m,
                speed * spec.dt_s
            )));
        }
        Ok(())
    }

    /// The model size (DOFs of the train and the whole track) and the number of time steps,
    /// from the track's mesh alone (nothing is factorised or stepped): what `railsweep plan`
    /// reports.
    pub fn size(&self, spec: &JobSpec) -> Result<(u64, u64), JobFailure> {
        let track = spec.track.build(spec.mesh.n_sub, self.length_m, None)?;
        let n_dof = railsweep_model::vehicle::N_VEHICLE_DOF * self.train.n_cars() + track.n_dof();
        Ok((n_dof as u64, self.n_steps as u64))
    }
}

/// A cost estimate of a job in DOF-steps (the time loop is nearly all of a job's cost): the
/// wheels' travel in steps times the DOFs of the mesh, from the spec alone (nothing is built,
/// no file is read, never an error). Used to start the longest jobs first; never affects results.
pub fn estimated_cost(spec: &JobSpec) -> f64 {
    let length = spec
        .layout
        .track_length_m
        .unwrap_or_else(|| default_track_length_m(spec))
        .max(0.0);
    let travel = (length - spec.layout.end_margin_m - spec.layout.rear_wheel_start_m).max(1.0);
    let steps = travel / spec.speed_m_per_s().max(1e-3) / spec.dt_s.max(1e-9);
    let stations = length / spec.track.first().fastener_spacing_m.max(1e-3) * spec.mesh.n_sub as f64;
    steps * 6.0 * stations
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::job::resolve::{canonical_job, typed};
    use serde_json::json;
    use std::path::Path;

    fn small_job() -> JobSpec {
        let raw = json!({"vehicle": "crh380a", "track": "crts2", "speed_kmh": 300, "layout": {"track_length_m": 130}});
        typed(&canonical_job(&raw, Path::new("."), "t").unwrap(), "t").unwrap()
    }

    #[test]
    fn track_length_rounds_down_to_whole_periods() {
        let mut spec = small_job();
        spec.layout.track_length_m = None;
        // crts2: 0.65 m bays; 200 m is 307.69 bays → 307 bays = 199.55 m.
        assert!((track_length_m(&spec, None).unwrap() - 199.55).abs() < 1e-9);
        spec.track = railsweep_model::presets::crts1().into();
        // crts1: 5.032 m slabs; 200 m → 39 slabs = 196.248 m.
        assert!((track_length_m(&spec, None).unwrap() - 196.248).abs() < 1e-9);
        spec.layout.track_length_m = Some(3.0);
        let err = track_length_m(&spec, None).unwrap_err();
        assert!(
            err.bad_input && err.message.contains("layout.track_length_m"),
            "{err}"
        );
    }

    #[test]
    fn the_steps_end_at_the_first_step_at_or_after_the_window_closes() {
        let spec = small_job();
        let l = JobLayout::new(&spec, None).unwrap();
        let close = l.times.window_close_s;
        let n = l.n_steps as f64;
        assert!(
            n * spec.dt_s >= close * (1.0 - 1e-9) && (n - 1.0) * spec.dt_s < close,
            "{n} steps, close {close} s"
        );
        // 130 m of crts2 is 200 bays (0.65 m): whole periods, and the whole track (below 400 m).
        assert!((l.length_m - 130.0).abs() < 1e-9 && l.window.is_none());
        let (n_dof, n_steps) = l.size(&spec).unwrap();
        assert_eq!(n_steps, l.n_steps as u64);
        assert!(n_dof > railsweep_model::vehicle::N_VEHICLE_DOF as u64);
    }
}

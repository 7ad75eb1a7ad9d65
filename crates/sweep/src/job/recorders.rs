//! The recorders of a job's time loop, the same for a single run and a batch lane, and the
//! check, before anything is stepped, that the evaluation window covers a train's passage.

use railsweep_integrator::{HistoryRecorder, PeakRecorder, Recorder, StateView};
use railsweep_model::coupled::{CoupledSystem, RunTimes};
use railsweep_model::response::{AccelerationProbe, ContactLossCounter, ResponseChannels, VibrationProbe};

use crate::job::layout::run_layout;
use crate::job::outcome::JobFailure;
use crate::job::prepare::PreparedJob;
use crate::job::segment_peaks::SegmentRecorder;
use crate::job::spec::JobSpec;
use crate::job::vibration::{self, Section};

/// The recorders of a job's time loop: the peaks, the history, the accelerations that are
/// low-pass filtered, the contact losses, the full-rate vibration channels of the observation
/// sections (docs/vibration.md §15) and the per-segment peaks, with the evaluation window they use. The same
/// for a single run and a batch lane.
pub struct JobRecorders {
    /// Peaks and RMS of the response channels over the evaluation window.
    pub peaks: PeakRecorder<ResponseChannels>,
    /// The response channels at every `output.history_stride`-th step.
    pub history: HistoryRecorder<ResponseChannels>,
    /// The accelerations at every step, low-pass filtered after the run for the `*_acc_lp_max_ms2`
    /// peaks.
    pub accelerations: HistoryRecorder<AccelerationProbe>,
    /// Counts the contact losses (a wheel force dropping to zero) of every wheel within the
    /// window.
    pub losses: ContactLossCounter,
    /// The vibration channels of the observation sections at every step.
    pub full_rate: HistoryRecorder<VibrationProbe>,
    /// The per-segment section peaks and joint forces (empty on a uniform track).
    pub segments: SegmentRecorder,
    /// The observation sections, checked against the track.
    pub sections: Vec<vibration::Section>,
    /// The response channels (names, units and what they read), shared with `peaks` and `history`.
    pub probe: ResponseChannels,
    /// The evaluation window with half a step of slack, s.
    pub t_open: f64,
    /// The close of the evaluation window, with the same slack, s.
    pub t_close: f64,
}

impl JobRecorders {
    /// The recorders of `spec` on its prepared model. The observation sections are checked
    /// here, before anything is stepped (docs/vibration.md §15).
    pub fn new(spec: &JobSpec, prepared: &PreparedJob) -> Result<JobRecorders, JobFailure> {
        let (system, times, n_steps) = (&prepared.system, &prepared.times, prepared.n_steps);
        let dt = spec.dt_s;
        let sections = vibration::resolve_sections(spec, system)?;
        check_passage(spec, system, times, &sections)?;
        let probe = ResponseChannels::new(system);
        // Half a step of slack so that window bounds that fall on step times are included.
        let (t_open, t_close) = (times.window_open_s - 0.5 * dt, times.window_close_s + 0.5 * dt);
        Ok(JobRecorders {
            peaks: PeakRecorder::new(probe.clone(), t_open, t_close),
            history: HistoryRecorder::new(probe.clone(), n_steps, spec.output.history_stride),
            accelerations: HistoryRecorder::new(AccelerationProbe(probe.clone()), n_steps, 1),
            losses: ContactLossCounter::new(t_open, t_close),
            full_rate: HistoryRecorder::new(vibration::probe(&sections, system), n_steps, 1),
            segments: SegmentRecorder::new(system, spec.speed_m_per_s(), t_open, t_close),
            sections,
            probe,
            t_open,
            t_close,
        })
    }
}

impl Recorder for JobRecorders {
    fn record(&mut self, step: usize, state: &StateView<'_>) {
        self.peaks.record(step, state);
        self.history.record(step, state);
        self.accelerations.record(step, state);
        self.losses.record(step, state);
        self.full_rate.record(step, state);
        self.segments.record(step, state);
    }
}

/// A train's evaluation window must cover its whole passage over each observation section: the
/// first wheel reaches the section after the window opens, the last wheel leaves it before the
/// window closes (docs/model.md §12). A single vehicle keeps its layout rules of §7.
pub fn check_passage(
    spec: &JobSpec,
    sys: &CoupledSystem,
    times: &RunTimes,
    sections: &[Section],
) -> Result<(), JobFailure> {
    if sys.n_cars() == 1 {
        return Ok(());
    }
    let v = sys.speed_m_per_s();
    let last = times.wheel_start_m.len() - 1;
    let front_at_open = times.wheel_start_m[0] + v * times.window_open_s;
    let rear_at_close = times.wheel_start_m[last] + v * times.window_close_s;
    let length = sys.track().length_m();
    let layout = run_layout(spec);
    let span = sys.train().wheel_span_m();
    for s in sections {
        let x = s.dofs.x_m;
        if x < front_at_open {
            let how = if spec
                .vibration
                .sections
                .as_ref()
                .is_some_and(|l| l.iter().any(|t| t.x_m.is_some()))
            {
                format!("place the section at x >= {front_at_open:.3} m or lengthen the track")
            } else {
                format!(
                    "a track of at least {:.3} m",
                    layout.passage_length_m(sys.train())
                )
            };
            return Err(JobFailure::input(format!(
                "layout.track_length_m = {length}: the {}-car train ({span:.3} m from first to last wheel) has passed the {} section at x = {x:.3} m before the evaluation window opens (its first wheel is at {front_at_open:.3} m then); allowed: {how} (docs/model.md §12)",
                sys.n_cars(),
                s.name.as_str()
            )));
        }
        if x > rear_at_close {
            let needed = length + (x - rear_at_close);
            return Err(JobFailure::input(format!(
                "layout.track_length_m = {length}: the {}-car train ({span:.3} m from first to last wheel) has not left the {} section at x = {x:.3} m when the evaluation window closes (its last wheel is at {rear_at_close:.3} m then); allowed: a track of at least {:.3} m (docs/model.md §12)",
                sys.n_cars(),
                s.name.as_str(),
                needed.max(layout.passage_length_m(sys.train()))
            )));
        }
    }
    Ok(())
}

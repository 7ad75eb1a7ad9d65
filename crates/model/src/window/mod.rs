//! The moving computational window (docs/model.md §7, "Moving window"): a track mesh of a fixed
//! number of whole track periods that travels with the vehicle over a long uniform track, so that
//! a job's cost grows with the distance run and not with its square.
//!
//! The window is the first `n` periods of the track at t = 0 and jumps forward by whole periods
//! as the last wheel advances: after `k(t)` jumps it covers `[k P, k P + n P]` of the track, with
//!
//! `k(t) = min(k_max, max(0, ⌊(x_last(t) − b) / P⌋))`,
//!
//! `x_last` the position of the last wheel, `b` the margin behind it (at least its start
//! position, so that `k(0) = 0`), `P` the track period and `k_max` the number of periods of the
//! track that the window does not cover. The offset is a pure function of time, so every part of
//! a run (the gaps, the probes, the recorders) converts between absolute and window positions
//! itself: window position = absolute position − `k P`. Because the track is periodic and the
//! window holds whole periods, the window's M, C and K are the same at every `k`: one
//! factorisation and one set of compliance columns serve the whole run. Defects break the
//! periodicity: while one reaches into the window, its matrices after jump `k` are those of the
//! stretch `[k P, k P + n P]` ([`Window::stretch`]), which the stepper refactorises. A jump maps every
//! window DOF to the DOF one period ahead (the values move one period back in the window), drops
//! the rear period and starts the new front period at rest — which is the static state of an
//! unloaded track, since the track carries no gravity load of its own (docs/model.md §3; only
//! the wheel loads deflect it).
//!
//! The window holds the vehicle with at least `b` behind the last wheel and `a` ahead of the
//! first, so its length is `n = ⌈(b + l_v + a) / P⌉ + 1` periods (`l_v` the wheelbase from
//! first to last wheel; the extra period is the jump). Nothing here depends on the number of
//! wheels: only the first and last wheel positions enter.
//!
//! Over segments whose meshes differ (CRTS I onto CRTS II) the stations do not repeat with one
//! period; there the window is a stretch between period boundaries of the segments that varies
//! from jump to jump ([`slices`], [`Window::over_segments`]).

pub mod slices;

use std::sync::Arc;

use crate::error::ModelError;
use crate::track::defects::{cut_to, Defect};
use crate::track::segments::share_one_mesh;
use crate::track::Segment;
use crate::track::{StationDofs, Track};
use railsweep_integrator::AT_REST;
use slices::{Slices, POSITION_TOL_M};

/// Largest rate of the absorbing layers at the window ends, 1/s: a mass-proportional damping
/// `c = α(x) m` on every track DOF there, rising as the square of the depth into a layer from 0
/// to this rate at the window's end. Without the layers, waves that reach the free ends of the
/// window are reflected and, through the jumps, pumped up (a run on smooth track diverged
/// within 0.6 s); with them the window reproduces the whole track (docs/model.md §7).
pub const ABSORBER_RATE_PER_S: f64 = 5000.0;

/// Share of each margin taken by the absorbing layer at that end (the rest, nearer the wheels,
/// is undamped track).
pub const ABSORBER_SHARE: f64 = 0.5;

/// The margins a window keeps around the vehicle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindowMargins {
    /// Track kept behind the last wheel (at least its start position is used).
    pub behind_m: f64,
    /// Track kept ahead of the first wheel.
    pub ahead_m: f64,
}

/// Where the window is at any time, and how window and absolute DOFs correspond. Cheap to
/// clone (its tables are shared), so that probes can carry it.
///
/// Over segments whose meshes differ the window's start, length and DOF offset vary from jump
/// to jump and are tabulated in [`WindowMap::slices`] ([`slices`]); then `period_m` is the first
/// segment's period, `n_periods` the first stretch's length in it, `dofs_per_period` and
/// `stations_per_period` are 0, and none of them maps positions or DOFs.
#[derive(Debug, Clone, PartialEq)]
pub struct WindowMap {
    /// Track period `P`.
    pub period_m: f64,
    /// Window length in periods (`n`).
    pub n_periods: usize,
    /// Periods of the track the window does not cover (`k_max`).
    pub max_jumps: usize,
    /// The margin behind the last wheel used (`b`, at least the wheel's start).
    pub behind_m: f64,
    /// Position of the last wheel at t = 0 and the speed.
    pub last_wheel_start_m: f64,
    /// The running speed `V`, m/s.
    pub speed_m_per_s: f64,
    /// Track DOFs per period, and the stations per period.
    pub dofs_per_period: usize,
    /// Mesh stations per period.
    pub stations_per_period: usize,
    /// Track DOFs of the window, and of the whole track.
    pub n_window_dof: usize,
    /// Track DOFs of the whole track.
    pub n_track_dof: usize,
    /// DOFs of the window's first and last stations (the track ends).
    pub first_station_dofs: usize,
    /// DOFs of the window's last station.
    pub last_station_dofs: usize,
    /// Lengths of the absorbing layers at the window's rear and front ends.
    pub absorber_rear_m: f64,
    /// Length of the absorbing layer at the window's front end, m.
    pub absorber_front_m: f64,
    /// The window DOFs `clean_first_dof..clean_end_dof` lie between the absorbing layers: only
    /// they are read as the whole track's values (away from the track's own ends).
    pub clean_first_dof: usize,
    /// End (exclusive) of the window DOFs read as the whole track's values.
    pub clean_end_dof: usize,
    /// Global index of the first track DOF (the DOFs before it are not shifted).
    pub first_track_dof: usize,
    /// Length of the whole track.
    pub track_length_m: f64,
    /// Over segments of different meshes: the window after each jump ([`slices`]).
    pub slices: Option<Arc<Slices>>,
}

impl WindowMap {
    /// Number of jumps `k(t)` at time `t`.
    #[inline]
    pub fn jumps(&self, t: f64) -> usize {
        let x = self.last_wheel_start_m + self.speed_m_per_s * t;
        if let Some(s) = &self.slices {
            return s.jumps_at(x - self.behind_m).min(self.max_jumps);
        }
        let k = ((x - self.behind_m) / self.period_m).floor();
        if k > 0.0 {
            (k as usize).min(self.max_jumps)
        } else {
            0
        }
    }

    /// Start of the window at `t` (`k(t) P`), m.
    #[inline]
    pub fn offset_m(&self, t: f64) -> f64 {
        match &self.slices {
            Some(s) => s.start_m[self.jumps(t)],
            None => self.jumps(t) as f64 * self.period_m,
        }
    }

    /// Window length, m (at the start of the run, over segments of different meshes).
    pub fn length_m(&self) -> f64 {
        match &self.slices {
            Some(s) => s.length_m[0],
            None => self.n_periods as f64 * self.period_m,
        }
    }

    /// The window's track DOF `l` holds the whole track's track DOF `l + offset` after `k`
    /// jumps, at every station but the window's first and last.
    #[inline]
    pub fn dof_offset(&self, k: usize) -> usize {
        match &self.slices {
            Some(s) => s.dof_offset[k],
            None => k * self.dofs_per_period,
        }
    }

    /// The window DOF (global numbering of the solved system) that holds absolute DOF `global`
    /// (global numbering of the whole track's system) at `t`, or `None` when that DOF is outside
    /// the window or in one of its absorbing layers, away from a track end (there the window's
    /// values are damped, and at the first step after a jump the new front period meets the old
    /// free end: not the whole track's values). DOFs before the track (the vehicle's) are their
    /// own.
    #[inline]
    pub fn local_dof(&self, global: usize, t: f64) -> Option<usize> {
        if global < self.first_track_dof {
            return Some(global);
        }
        let k = self.jumps(t);
        let local = (global - self.first_track_dof).checked_sub(self.dof_offset(k))?;
        let (clean_first, clean_end, n) = match &self.slices {
            Some(s) => (s.clean[k].0, s.clean[k].1, s.n_dof[k]),
            None => (self.clean_first_dof, self.clean_end_dof, self.n_window_dof),
        };
        let lo = if k == 0 { 0 } else { clean_first };
        let hi = if k == self.max_jumps { n } else { clean_end };
        (lo..hi).contains(&local).then_some(self.first_track_dof + local)
    }
}

/// The window of a run: its map, the whole track (the geometry every absolute position refers
/// to) and the DOF map of one jump.
#[derive(Debug, Clone)]
pub struct Window {
    /// Where the window is at any time and how its DOFs map to the whole track's.
    pub map: WindowMap,
    /// The whole track: stations, fasteners, sections and defects at absolute positions.
    pub geometry: Track,
    /// `source[i]`: the global DOF whose value DOF `i` takes at a jump ([`AT_REST`] for the new
    /// front period).
    pub jump_source: Vec<usize>,
    /// Fasteners per period (the rail pad defects' indices move by this much per jump).
    pub fasteners_per_period: usize,
}

/// Window length in periods for a vehicle whose wheels span `wheelbase_m` (first to last).
pub fn window_periods(
    margins: &WindowMargins,
    last_wheel_start_m: f64,
    wheelbase_m: f64,
    period_m: f64,
) -> usize {
    let behind = margins.behind_m.max(last_wheel_start_m);
    ((behind + wheelbase_m + margins.ahead_m) / period_m - 1e-9).ceil() as usize + 1
}

impl Window {
    /// The window of `n_periods` periods over `geometry` (the whole track), for a
    /// vehicle whose last wheel starts at `last_wheel_start_m` and moves at `speed_m_per_s`;
    /// returns it with the window's own track (the mesh that is solved). `first_track_dof` is
    /// the global index of the first track DOF.
    ///
    /// # Errors
    /// A track with a pad scatter (it changes every fastener: docs/model.md §7, "Defects"), a
    /// window not shorter than the track, or margins that are not finite and ≥ 0. Other defects
    /// ride in the window: its own track is the stretch at 0 jumps ([`Window::stretch`]).
    ///
    /// The absorbing layers take [`ABSORBER_SHARE`] of the clear track behind the last wheel
    /// (its start position, the least there is: before the first jump the window's rear is the
    /// track's start) and ahead of the first (the front margin, or `front_clearance_m`, the
    /// least track left ahead of the first wheel at the end of the run, when that is less: once
    /// the window has reached the track's end its front is the track's end).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        geometry: Track,
        margins: &WindowMargins,
        n_periods: usize,
        last_wheel_start_m: f64,
        front_clearance_m: f64,
        speed_m_per_s: f64,
        first_track_dof: usize,
    ) -> Result<(Window, Track), ModelError> {
        check_window(&geometry, margins)?;
        let params = geometry.params();
        // A track of segments rides in the window when its stations repeat with one period
        // (docs/model.md §7, "Defects and segments").
        if geometry.is_segmented() && !share_one_mesh(&segment_list(&geometry)) {
            return Err(ModelError::field(
                "layout.window",
                "a moving window",
                "\"full\" here, or Window::over_segments: on a track of segments whose fastener spacing or slab differ the window's stations do not repeat with one period",
            ));
        }
        let period = params.period_m();
        let n_full = (geometry.length_m() / period).round() as usize;
        if n_periods == 0 || n_periods >= n_full {
            return Err(ModelError::field(
                "layout.window",
                format!("{:.3} m", n_periods as f64 * period),
                format!(
                    "a window shorter than the {:.3} m track (or \"full\")",
                    geometry.length_m()
                ),
            ));
        }
        let fasteners_per_period = geometry.n_fasteners() / n_full;
        let window = stretch_track(&geometry, n_periods, fasteners_per_period, 0)?;
        let jumps = n_full - n_periods;
        let dofs_per_period = (geometry.n_dof() - window.n_dof()) / jumps;
        let stations_per_period = (geometry.n_stations() - window.n_stations()) / jumps;
        let station_size = |t: &Track, s: usize| {
            if t.station_dofs(s).slab_right_w.is_some() {
                8
            } else {
                6
            }
        };
        let absorber_rear_m = ABSORBER_SHARE * last_wheel_start_m.max(0.0);
        let absorber_front_m = ABSORBER_SHARE * margins.ahead_m.min(front_clearance_m).max(0.0);
        let xs = window.stations_x();
        let first_at = |pred: &dyn Fn(f64) -> bool| {
            (0..window.n_stations())
                .find(|&s| pred(xs[s]))
                .map_or(window.n_dof(), |s| window.station_dofs(s).rail_w)
        };
        let len = window.length_m();
        let clean_first_dof = first_at(&|x| x >= absorber_rear_m).max(station_size(&window, 0));
        let clean_end_dof = first_at(&|x| x > len - absorber_front_m)
            .min(window.n_dof() - station_size(&window, window.n_stations() - 1));
        let map = WindowMap {
            period_m: period,
            n_periods,
            max_jumps: jumps,
            behind_m: margins.behind_m.max(last_wheel_start_m),
            last_wheel_start_m,
            speed_m_per_s,
            dofs_per_period,
            stations_per_period,
            n_window_dof: window.n_dof(),
            n_track_dof: geometry.n_dof(),
            first_station_dofs: station_size(&window, 0),
            last_station_dofs: station_size(&window, window.n_stations() - 1),
            absorber_rear_m,
            absorber_front_m,
            clean_first_dof,
            clean_end_dof,
            first_track_dof,
            track_length_m: geometry.length_m(),
            slices: None,
        };
        let jump_source = jump_map(&window, stations_per_period, first_track_dof);
        Ok((
            Window {
                map,
                geometry,
                jump_source,
                fasteners_per_period,
            },
            window,
        ))
    }

    /// The window over `geometry`, a track of segments whose meshes differ ([`slices`]), that
    /// keeps `margins` around wheels spanning `wheelbase_m` from the last, which starts at
    /// `last_wheel_start_m`; returns it with the window's own track at the start of the run.
    /// The rest as [`Window::new`], whose window it is on a track of one mesh.
    ///
    /// # Errors
    /// Those of [`Window::new`].
    #[allow(clippy::too_many_arguments)]
    pub fn over_segments(
        geometry: Track,
        margins: &WindowMargins,
        last_wheel_start_m: f64,
        wheelbase_m: f64,
        front_clearance_m: f64,
        speed_m_per_s: f64,
        first_track_dof: usize,
    ) -> Result<(Window, Track), ModelError> {
        check_window(&geometry, margins)?;
        let behind = margins.behind_m.max(last_wheel_start_m);
        let absorber_rear_m = ABSORBER_SHARE * last_wheel_start_m.max(0.0);
        let absorber_front_m = ABSORBER_SHARE * margins.ahead_m.min(front_clearance_m).max(0.0);
        let slices = Slices::new(
            &geometry,
            behind,
            wheelbase_m + margins.ahead_m,
            absorber_rear_m,
            absorber_front_m,
        )?;
        let first = geometry.segments()[0].params.period_m();
        let map = WindowMap {
            period_m: first,
            n_periods: (slices.length_m[0] / first).round() as usize,
            max_jumps: slices.max_jumps(),
            behind_m: behind,
            last_wheel_start_m,
            speed_m_per_s,
            dofs_per_period: 0,
            stations_per_period: 0,
            n_window_dof: slices.n_dof_max,
            n_track_dof: geometry.n_dof(),
            first_station_dofs: 6,
            last_station_dofs: 6,
            absorber_rear_m,
            absorber_front_m,
            clean_first_dof: slices.clean[0].0,
            clean_end_dof: slices.clean[0].1,
            first_track_dof,
            track_length_m: geometry.length_m(),
            slices: Some(Arc::new(slices)),
        };
        let window = Window {
            map,
            geometry,
            jump_source: Vec::new(),
            fasteners_per_period: 0,
        };
        let own = window.stretch(0)?;
        Ok((window, own))
    }
}

/// What every window needs: margins that are finite and ≥ 0, and no pad scatter on the track
/// (it changes every fastener, so the window would refactorise its whole matrix at every jump:
/// docs/model.md §7, "Defects").
fn check_window(geometry: &Track, margins: &WindowMargins) -> Result<(), ModelError> {
    let mut p = crate::error::Problems::default();
    p.non_negative("layout.window.behind_m", margins.behind_m);
    p.non_negative("layout.window.ahead_m", margins.ahead_m);
    p.into_result()?;
    if geometry
        .params()
        .defects
        .iter()
        .any(|d| matches!(d, Defect::PadScatter { .. }))
    {
        return Err(ModelError::field(
            "layout.window",
            "a moving window",
            "\"full\" on a track with a pad scatter: it changes every fastener, so the window would refactorise its whole matrix at every jump",
        ));
    }
    Ok(())
}

impl Window {
    /// True when the whole track has defects or segments: the window's matrices then change
    /// with its position while a defect or a segment boundary is inside it (docs/model.md §7).
    pub fn changes_along(&self) -> bool {
        !self.geometry.params().defects.is_empty() || self.geometry.is_segmented()
    }

    /// What the window's own track after `k` jumps is built from: the defects seen from it
    /// ([`Window::defects_at`]), the segments that reach into it, in window positions (one on a
    /// uniform track), and its length. Two jumps with equal stretches have equal matrices.
    pub fn stretch_at(&self, k: usize) -> (Vec<Defect>, Vec<Segment>, f64) {
        match &self.map.slices {
            Some(sl) => {
                let s = slices::stretch(&self.geometry, sl.from[k], sl.to[k]);
                let defects = cut_to(
                    &self.geometry.params().defects,
                    sl.start_m[k],
                    s.length_m,
                    s.first_fastener,
                    s.n_fasteners,
                );
                (defects, s.segments, s.length_m)
            }
            None => (
                self.defects_at(k),
                stretch_segments(&self.geometry, k, self.map.period_m, self.map.n_periods),
                self.map.length_m(),
            ),
        }
    }

    /// The defects of the whole track seen from the window after `k` jumps, in window
    /// positions ([`stretch_defects`]; [`cut_to`] the stretch over segments of different meshes).
    pub fn defects_at(&self, k: usize) -> Vec<Defect> {
        match &self.map.slices {
            Some(_) => self.stretch_at(k).0,
            None => stretch_defects(
                &self.geometry.params().defects,
                k,
                self.map.period_m,
                self.fasteners_per_period,
                self.map.n_periods,
            ),
        }
    }

    /// The window's own track after `k` jumps: the whole track's stretch `[kP, kP + nP]` (over
    /// segments of different meshes, `[X₀(k), X₁(k)]`, [`slices`]) with the defects that reach
    /// into it.
    ///
    /// # Errors
    /// Those of [`Track::new`]; the stretch of a valid whole track has none (its defects are
    /// cut to the stretch, their factors were checked on the whole track).
    pub fn stretch(&self, k: usize) -> Result<Track, ModelError> {
        self.track_of_stretch(self.stretch_at(k))
    }

    /// The track of a stretch given as [`Window::stretch_at`] gives it (defects, segments,
    /// length), so that a caller who compared stretches builds the track without recomputing
    /// them.
    ///
    /// # Errors
    /// Those of [`Window::stretch`].
    pub fn track_of_stretch(
        &self,
        (defects, segments, length_m): (Vec<Defect>, Vec<Segment>, f64),
    ) -> Result<Track, ModelError> {
        track_of(&self.geometry, segments, defects, length_m)
    }

    /// The DOF map of the jumps from `k0` to `k1` over segments of different meshes (a
    /// [`railsweep_integrator::DofShift`] source over the system's `first_track_dof +
    /// n_dof_max` DOFs): every station of the new stretch takes the values of the old
    /// stretch's station at its position, role by role as the jump of one mesh does (its first
    /// station the right slab node of a joint, at rest where the old stretch has no such node
    /// or no station); the idle DOFs beyond the new stretch rest. `None` on a track of one mesh,
    /// whose jumps all share [`Window::jump_source`].
    pub fn jump_between(&self, k0: usize, k1: usize) -> Option<Vec<usize>> {
        let sl = self.map.slices.as_ref()?;
        let first = self.map.first_track_dof;
        let lay = |k: usize| {
            slices::layout(
                &self.geometry,
                &slices::stretch(&self.geometry, sl.from[k], sl.to[k]),
            )
        };
        let (old, new) = (lay(k0), lay(k1));
        let mut source: Vec<usize> = (0..first).collect();
        source.resize(first + sl.n_dof_max, AT_REST);
        let dx = sl.start_m[k1] - sl.start_m[k0];
        let n_old = old.stations_x.len();
        for (s, (&x, new_d)) in new.stations_x.iter().zip(&new.station_dofs).enumerate() {
            let at = x + dx;
            let i = old.stations_x.partition_point(|&o| o <= at + POSITION_TOL_M);
            // The first station takes the old station at or just before its position (with an
            // odd n_sub a connected slab has none on its period boundaries), the others the one
            // at their position.
            let from = match i.checked_sub(1) {
                Some(j) if s == 0 || (old.stations_x[j] - at).abs() <= POSITION_TOL_M => Some(j),
                _ => None,
            }
            .filter(|&j| j < n_old);
            let Some(j) = from else { continue };
            let o = old.station_dofs[j];
            let (slab_w, slab_theta) = if s == 0 {
                (
                    o.slab_right_w.unwrap_or(o.slab_w),
                    o.slab_right_theta.unwrap_or(o.slab_theta),
                )
            } else {
                (o.slab_w, o.slab_theta)
            };
            let pairs = [
                (Some(new_d.rail_w), Some(o.rail_w)),
                (Some(new_d.rail_theta), Some(o.rail_theta)),
                (Some(new_d.slab_w), Some(slab_w)),
                (Some(new_d.slab_theta), Some(slab_theta)),
                (new_d.slab_right_w, o.slab_right_w),
                (new_d.slab_right_theta, o.slab_right_theta),
                (Some(new_d.base_w), Some(o.base_w)),
                (Some(new_d.base_theta), Some(o.base_theta)),
            ];
            for (t, src) in pairs {
                if let Some(t) = t {
                    source[first + t] = src.map_or(AT_REST, |d| first + d);
                }
            }
        }
        Some(source)
    }

    /// The absorbing layers' damping on the solved track's DOFs: `(track DOF, c)` with
    /// `c = α(x) M_ii` (see [`ABSORBER_RATE_PER_S`]). Window-relative, so the same at every
    /// position of the window.
    pub fn absorber_damping(&self, window: &Track) -> Vec<(usize, f64)> {
        let (rear, front, len) = (
            self.map.absorber_rear_m,
            self.map.absorber_front_m,
            window.length_m(),
        );
        let rate = |x: f64| {
            let depth = if rear > 0.0 && x < rear {
                (rear - x) / rear
            } else if front > 0.0 && x > len - front {
                (x - (len - front)) / front
            } else {
                0.0
            };
            ABSORBER_RATE_PER_S * depth * depth
        };
        let mut out = Vec::new();
        for s in 0..window.n_stations() {
            let a = rate(window.stations_x()[s]);
            if a == 0.0 {
                continue;
            }
            let d = window.station_dofs(s);
            for dof in [
                Some(d.rail_w),
                Some(d.rail_theta),
                Some(d.slab_w),
                Some(d.slab_theta),
                d.slab_right_w,
                d.slab_right_theta,
                Some(d.base_w),
                Some(d.base_theta),
            ]
            .into_iter()
            .flatten()
            {
                out.push((dof, a * window.mass().get(dof, dof)));
            }
        }
        out
    }
}

/// `defects` of a whole track as seen from a window of `n_periods` periods of `period_m` after
/// `k` jumps ([`crate::track::defects::cut_to`] the stretch `[kP, kP + nP]`, whose first
/// fastener is the whole track's `k` times `fasteners_per_period`).
pub fn stretch_defects(
    defects: &[Defect],
    k: usize,
    period_m: f64,
    fasteners_per_period: usize,
    n_periods: usize,
) -> Vec<Defect> {
    cut_to(
        defects,
        k as f64 * period_m,
        n_periods as f64 * period_m,
        k * fasteners_per_period,
        n_periods * fasteners_per_period,
    )
}

/// The stretch `[kP, kP + nP]` of `geometry` as a track of its own, with its defects.
fn stretch_track(
    geometry: &Track,
    n_periods: usize,
    fasteners_per_period: usize,
    k: usize,
) -> Result<Track, ModelError> {
    let period = geometry.params().period_m();
    let defects = stretch_defects(
        &geometry.params().defects,
        k,
        period,
        fasteners_per_period,
        n_periods,
    );
    let length_m = n_periods as f64 * period;
    track_of(
        geometry,
        stretch_segments(geometry, k, period, n_periods),
        defects,
        length_m,
    )
}

/// A stretch of `geometry` as a track of its own: its `segments` (in its positions, without
/// defects), `defects` and length.
fn track_of(
    geometry: &Track,
    mut segments: Vec<Segment>,
    defects: Vec<Defect>,
    length_m: f64,
) -> Result<Track, ModelError> {
    if segments.len() == 1 {
        let mut params = segments.pop().expect("one segment").track;
        params.defects = defects;
        Track::new(&params, geometry.n_sub(), length_m)
    } else {
        // A window refuses pad scatters, the only defect that draws from the seed.
        Track::new_segmented(&segments, &defects, geometry.n_sub(), length_m, 0)
    }
}

/// The segments of `geometry` as a list of [`Segment`]s (one on a uniform track), without the
/// defects (those are the whole track's).
fn segment_list(geometry: &Track) -> Vec<Segment> {
    geometry
        .segments()
        .iter()
        .map(|s| {
            let mut track = s.params.clone();
            track.defects.clear();
            Segment {
                start_m: s.start_m,
                track,
            }
        })
        .collect()
}

/// The segments of `geometry` that reach into the window of `n_periods` periods of `period_m`
/// after `k` jumps, in window positions: each start moved back by `k P`, the first at 0. The
/// boundaries of segments that share one mesh lie on whole periods, so they are taken on the
/// window's period grid (whole periods from its start), and a segment counts as inside when it
/// reaches half a period into the window (none reaches less).
fn stretch_segments(geometry: &Track, k: usize, period_m: f64, n_periods: usize) -> Vec<Segment> {
    let offset = k as f64 * period_m;
    let len = n_periods as f64 * period_m;
    let half = 0.5 * period_m;
    let all = segment_list(geometry);
    let ends: Vec<f64> = all
        .iter()
        .skip(1)
        .map(|s| s.start_m)
        .chain(std::iter::once(geometry.length_m()))
        .collect();
    all.into_iter()
        .zip(ends)
        .filter(|(s, end)| *end - offset > half && s.start_m - offset < len - half)
        .map(|(s, _)| Segment {
            start_m: ((s.start_m - offset) / period_m).round().max(0.0) * period_m,
            track: s.track,
        })
        .collect()
}

/// The DOF map of one jump on `window`: station `s` takes the values of station `s + S`, role by
/// role (rail, slab, base; the first station's slab node is the start of the slab to its right,
/// so at a unit-slab joint it takes the joint's right slab node); stations beyond the window
/// start at rest, and so does the right slab node of the joint that the old end station becomes.
fn jump_map(window: &Track, stations_per_period: usize, first: usize) -> Vec<usize> {
    let n = first + window.n_dof();
    let mut source: Vec<usize> = (0..n).collect();
    let n_st = window.n_stations();
    let g = |d: usize| first + d;
    for s in 0..n_st {
        let new: StationDofs = window.station_dofs(s);
        let targets = [
            Some(new.rail_w),
            Some(new.rail_theta),
            Some(new.slab_w),
            Some(new.slab_theta),
            new.slab_right_w,
            new.slab_right_theta,
            Some(new.base_w),
            Some(new.base_theta),
        ];
        let from = (s + stations_per_period < n_st).then(|| window.station_dofs(s + stations_per_period));
        let sources: [Option<usize>; 8] = match from {
            None => [None; 8],
            Some(old) => {
                let (slab_w, slab_theta) = if s == 0 {
                    (
                        old.slab_right_w.unwrap_or(old.slab_w),
                        old.slab_right_theta.unwrap_or(old.slab_theta),
                    )
                } else {
                    (old.slab_w, old.slab_theta)
                };
                [
                    Some(old.rail_w),
                    Some(old.rail_theta),
                    Some(slab_w),
                    Some(slab_theta),
                    old.slab_right_w,
                    old.slab_right_theta,
                    Some(old.base_w),
                    Some(old.base_theta),
                ]
            }
        };
        for (t, src) in targets.iter().zip(sources) {
            if let Some(t) = t {
                source[g(*t)] = src.map_or(AT_REST, g);
            }
        }
    }
    source
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::presets;

    #[test]
    fn a_jump_moves_values_towards_lower_indices_only() {
        // The in-place application of a DofShift needs source[i] ≥ i.
        for (params, n_sub) in [
            (presets::crts1(), 4),
            (presets::crts2(), 3),
            (presets::crts1(), 1),
        ] {
            let p = params.period_m();
            let full = Track::new(&params, n_sub, 20.0 * p).unwrap();
            let margins = WindowMargins {
                behind_m: 0.0,
                ahead_m: 0.0,
            };
            let (w, _) = Window::new(full, &margins, 6, 1.0, 1.0, 80.0, 10).unwrap();
            for (i, &s) in w.jump_source.iter().enumerate() {
                assert!(s == AT_REST || s >= i, "DOF {i} from {s}");
            }
            assert_eq!(w.map.dofs_per_period * 14 + w.map.n_window_dof, w.map.n_track_dof);
        }
    }
}

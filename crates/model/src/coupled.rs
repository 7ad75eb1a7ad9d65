//! The coupled vehicle–track system that the integrator steps (docs/model.md §2–4, §6–7).
//!
//! Global DOFs: the 10 DOFs of each car first (car 0, the leading car, at 0–9 in
//! [`crate::vehicle`] order, car k at `10 k …`), then the track DOFs of [`Track`] shifted by
//! [`CoupledSystem::track_offset`] (`10 N` for N cars; 10 for a single vehicle). The linear
//! matrices are block diagonal (car by car, then the track): cars and track meet only through the
//! `4 N` Hertz contacts, which are the integrator's local couplings, and the cars meet nothing but
//! the track (docs/model.md §12: the couplers carry no vertical force). Coupling `j` is wheel `j`
//! of the train (car `j / 4`, its wheel `j % 4`, front to rear); its gap is the Hertz compression
//! `δ_j = z_wj − w_r(x_j) − η(x_j) − r_j(V t)` with `x_j(t) = x_j0 + V t` and `r_j` the wheel's
//! out-of-roundness after `V t` of rolling (crate::wheel, docs/model.md §13; none by default).

use std::borrow::Cow;

use railsweep_integrator::{DofShift, Gap, Matrices, SymBand, System};

use crate::contact::HertzContact;
use crate::error::ModelError;
use crate::irregularity::RampedProfile;
use crate::params::{ContactKind, VehicleParams};
use crate::track::segments::share_one_mesh;
use crate::track::Segment;
use crate::track::Track;
use crate::train::Train;
use crate::vehicle::{VehicleMatrices, N_VEHICLE_DOF, WHEELSET_Z};
use crate::wheel::WheelDeviation;
use crate::window::{window_periods, Window, WindowMap, WindowMargins};

/// Where the train runs on the track (docs/model.md §7 defaults).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunLayout {
    /// Position of the rear wheelset at t = 0.
    pub rear_wheel_start_m: f64,
    /// Length of the raised-cosine lead-in of the irregularity, from the front wheel's start.
    pub lead_in_m: f64,
    /// The run stops when the front wheel reaches this distance before the track end.
    pub end_margin_m: f64,
}

impl RunLayout {
    /// The default layout (docs/model.md §7): the rear wheelset starts 20 m from the track's
    /// start, the irregularity fades in over 10 m, the run stops 30 m before the end. The one
    /// definition of these defaults; job files and commands take theirs from here.
    pub const DEFAULT: RunLayout = RunLayout {
        rear_wheel_start_m: 20.0,
        lead_in_m: 10.0,
        end_margin_m: 30.0,
    };

    /// The default track length with a spectrum or no irregularity (docs/model.md §7), before
    /// it is rounded down to whole track periods.
    pub const DEFAULT_TRACK_LENGTH_M: f64 = 200.0;

    /// Margin added to [`RunLayout::passage_length_m`] for a train's default track length.
    pub const TRAIN_LENGTH_MARGIN_M: f64 = 50.0;

    /// The shortest track over whose middle the evaluation window covers the whole passage of
    /// the train (docs/model.md §12): at the window's opening the last wheel has left the
    /// lead-in, so the first wheel is at `r + l_in + 2S` (S the distance from the first to the
    /// last wheel) and must not yet have reached mid-track; at its closing the first wheel is at
    /// `L − e` and the last, at `L − e − S`, must have passed it:
    /// `L ≥ max(2 (r + l_in + 2S), 2 (e + S))`.
    pub fn passage_length_m(&self, train: &Train) -> f64 {
        let span = train.wheel_span_m();
        (2.0 * (self.rear_wheel_start_m + self.lead_in_m + 2.0 * span)).max(2.0 * (self.end_margin_m + span))
    }

    /// The default track length of a job (before rounding down to whole periods): 200 m for a
    /// single vehicle; for a train of two or more cars [`RunLayout::passage_length_m`] plus
    /// [`RunLayout::TRAIN_LENGTH_MARGIN_M`] (and at least 200 m) — 896 m for the `crh380a_8car`
    /// set at the default layout (895.7 m after rounding on CRTS II).
    pub fn default_track_length_m(&self, train: &Train) -> f64 {
        if train.n_cars() == 1 {
            return RunLayout::DEFAULT_TRACK_LENGTH_M;
        }
        (self.passage_length_m(train) + RunLayout::TRAIN_LENGTH_MARGIN_M)
            .max(RunLayout::DEFAULT_TRACK_LENGTH_M)
    }
}

impl Default for RunLayout {
    fn default() -> Self {
        RunLayout::DEFAULT
    }
}

/// The times that frame a run, derived from the layout, the vehicle (or train) and the speed.
#[derive(Debug, Clone, PartialEq)]
pub struct RunTimes {
    /// Start positions of every wheel of the train (front to rear: car 0's four, then car 1's…).
    pub wheel_start_m: Vec<f64>,
    /// Where the lead-in ramp starts (the front wheel's start) and ends.
    pub ramp_start_m: f64,
    /// Where the lead-in ramp ends: the irregularity acts in full from here on.
    pub ramp_end_m: f64,
    /// The evaluation window opens when the rear wheel leaves the ramp…
    pub window_open_s: f64,
    /// …and closes (and the run stops) when the front wheel reaches `L − end_margin`.
    pub window_close_s: f64,
}

impl RunLayout {
    /// The run's timing on a track of `length_m` at `speed_m_per_s`, or a typed error naming the
    /// field when the vehicle does not fit.
    pub fn times(
        &self,
        vehicle: &VehicleParams,
        length_m: f64,
        speed_m_per_s: f64,
    ) -> Result<RunTimes, ModelError> {
        self.train_times(&Train::single(vehicle.clone()), length_m, speed_m_per_s)
    }

    /// The run's timing of a train (docs/model.md §12): the last car's rear wheel starts at
    /// `rear_wheel_start_m`, the lead-in starts at the leading wheel's start, the window opens
    /// when the last wheel leaves the lead-in and closes when the leading wheel reaches
    /// `L − end_margin`. A single vehicle's times are bit for bit [`RunLayout::times`]'.
    pub fn train_times(
        &self,
        train: &Train,
        length_m: f64,
        speed_m_per_s: f64,
    ) -> Result<RunTimes, ModelError> {
        let offsets = train.wheel_offsets_m();
        let last = offsets.len() - 1;
        let rear = self.rear_wheel_start_m;
        let centre = rear - offsets[last];
        let wheel_start_m: Vec<f64> = offsets.iter().map(|o| centre + o).collect();
        let ramp_start_m = wheel_start_m[0];
        let ramp_end_m = ramp_start_m + self.lead_in_m;
        let what = if train.n_cars() == 1 { "vehicle" } else { "train" };
        let stop_front_m = length_m - self.end_margin_m;
        let mut p = crate::error::Problems::default();
        p.non_negative("layout.rear_wheel_start_m", rear);
        p.non_negative("layout.lead_in_m", self.lead_in_m);
        p.non_negative("layout.end_margin_m", self.end_margin_m);
        p.into_result()?;
        if !(speed_m_per_s.is_finite() && speed_m_per_s > 0.0) {
            return Err(ModelError::field(
                "speed_kmh",
                speed_m_per_s * 3.6,
                "a finite speed > 0",
            ));
        }
        let window_open_s = (ramp_end_m - rear) / speed_m_per_s;
        let window_close_s = (stop_front_m - ramp_start_m) / speed_m_per_s;
        if window_close_s <= window_open_s {
            return Err(ModelError::field(
                "layout.track_length_m",
                length_m,
                format!(
                    "> {:.3} m: the rear wheel starts at {rear} m, the {what} is {:.3} m long, the lead-in is {} m \
                     and the last {} m are not evaluated, so no evaluation window is left",
                    ramp_end_m + (wheel_start_m[0] - rear) + self.end_margin_m,
                    wheel_start_m[0] - rear,
                    self.lead_in_m,
                    self.end_margin_m
                ),
            ));
        }
        Ok(RunTimes {
            wheel_start_m,
            ramp_start_m,
            ramp_end_m,
            window_open_s,
            window_close_s,
        })
    }
}

/// The vehicle (or train) on the track at a constant speed, over a rail-surface profile.
pub struct CoupledSystem {
    train: Train,
    track: Track,
    /// One contact law per car (its wheel radius and static load).
    contacts: Vec<HertzContact>,
    speed_m_per_s: f64,
    wheel_start_m: Vec<f64>,
    t_end_s: f64,
    profile: RampedProfile,
    mass: SymBand,
    damping: SymBand,
    stiffness: SymBand,
    gravity: Vec<f64>,
    /// The moving window (crate::window), when the solved track is one.
    window: Option<Window>,
    /// The out-of-roundness of each wheel of the train (index = coupling); empty when no
    /// wheel has any, so the gaps of round wheels are the track's alone, bit for bit.
    wheels: Vec<Option<WheelDeviation>>,
}

impl std::fmt::Debug for CoupledSystem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CoupledSystem")
            .field("n_dof", &self.mass.n())
            .field("kd", &self.mass.kd())
            .field("n_cars", &self.train.n_cars())
            .field("speed_m_per_s", &self.speed_m_per_s)
            .field("wheel_start_m", &self.wheel_start_m)
            .finish_non_exhaustive()
    }
}

type VehicleBlock = nalgebra::SMatrix<f64, N_VEHICLE_DOF, N_VEHICLE_DOF>;

/// Embeds each car's dense 10×10 block (car k at DOFs `10 k …`) and the track's band after them
/// into one global band.
fn global_band(cars: &[&VehicleBlock], track: &SymBand) -> SymBand {
    let nv = N_VEHICLE_DOF * cars.len();
    let n = nv + track.n();
    let kd = (N_VEHICLE_DOF - 1).max(track.kd());
    let mut out = SymBand::zeros(n, kd);
    for (k, vehicle) in cars.iter().enumerate() {
        let o = N_VEHICLE_DOF * k;
        for i in 0..N_VEHICLE_DOF {
            for j in 0..=i {
                let v = vehicle[(i, j)];
                if v != 0.0 {
                    out.add(o + i, o + j, v);
                }
            }
        }
    }
    out.add_block_at(nv, track);
    out
}

/// The global M, C and K of the cars `vms` on `track` (the solved track), with the absorbing
/// layers of `window` (crate::window) on the track's DOFs after the cars'.
fn global_matrices(vms: &[VehicleMatrices], track: &Track, window: Option<&Window>) -> Matrices {
    let pick = |f: fn(&VehicleMatrices) -> &VehicleBlock| vms.iter().map(f).collect::<Vec<_>>();
    let mut damping = global_band(&pick(|m| &m.damping), track.damping());
    if let Some(w) = window {
        let o = N_VEHICLE_DOF * vms.len();
        for (dof, c) in w.absorber_damping(track) {
            damping.add(o + dof, o + dof, c);
        }
    }
    let mut m = Matrices {
        mass: global_band(&pick(|m| &m.mass), track.mass()),
        damping,
        stiffness: global_band(&pick(|m| &m.stiffness), track.stiffness()),
        block_partition: None,
    };
    if let Some(sl) = window.and_then(|w| w.map.slices.as_ref()) {
        // Over segments of different meshes every stretch is solved in one system of the
        // largest stretch's order and bandwidth (crate::window::slices); the DOFs beyond this
        // stretch are idle: decoupled, unit mass and stiffness, no damping, at rest.
        let o = N_VEHICLE_DOF * vms.len();
        let n = o + sl.n_dof_max;
        let pad = |b: &SymBand, idle: f64| {
            let mut out = SymBand::zeros(n, b.kd().max(sl.kd_max));
            out.add_block_at(0, b);
            for i in b.n()..n {
                out.add(i, i, idle);
            }
            out
        };
        m = Matrices {
            mass: pad(&m.mass, 1.0),
            damping: pad(&m.damping, 0.0),
            stiffness: pad(&m.stiffness, 1.0),
            block_partition: None,
        };
    }
    m
}

impl CoupledSystem {
    /// Couples a validated vehicle to a built track. `wheel_start_m` are the wheel positions at
    /// t = 0 (front to rear); every wheel must stay on the track until `t_end_s`.
    pub fn new(
        vehicle: &VehicleParams,
        track: Track,
        contact_kind: ContactKind,
        speed_m_per_s: f64,
        wheel_start_m: [f64; 4],
        t_end_s: f64,
        profile: RampedProfile,
    ) -> Result<Self, ModelError> {
        CoupledSystem::build(
            &Train::single(vehicle.clone()),
            track,
            None,
            contact_kind,
            speed_m_per_s,
            &wheel_start_m,
            t_end_s,
            profile,
        )
    }

    /// Couples a train to a built track (docs/model.md §12): `wheel_start_m` holds every wheel's
    /// position at t = 0 (`4 N`, front to rear); every wheel must stay on the track until
    /// `t_end_s`. A train of one car is bit for bit [`CoupledSystem::new`].
    pub fn new_train(
        train: &Train,
        track: Track,
        contact_kind: ContactKind,
        speed_m_per_s: f64,
        wheel_start_m: &[f64],
        t_end_s: f64,
        profile: RampedProfile,
    ) -> Result<Self, ModelError> {
        Self::build(
            train,
            track,
            None,
            contact_kind,
            speed_m_per_s,
            wheel_start_m,
            t_end_s,
            profile,
        )
    }

    /// As [`CoupledSystem::new_train`] on `track` (the whole track, uniform), solved in a moving
    /// window that keeps `margins` around the wheels of the train (crate::window). The matrices
    /// are those of the window; [`CoupledSystem::geometry`] is the whole track.
    ///
    /// # Errors
    /// Those of [`CoupledSystem::new_train`] and of [`Window::new`] (defects on the track, a
    /// window not shorter than the track, bad margins).
    #[allow(clippy::too_many_arguments)]
    pub fn new_windowed(
        train: &Train,
        track: Track,
        margins: &WindowMargins,
        contact_kind: ContactKind,
        speed_m_per_s: f64,
        wheel_start_m: &[f64],
        t_end_s: f64,
        profile: RampedProfile,
    ) -> Result<Self, ModelError> {
        let (last, wheelbase) = wheel_span(wheel_start_m);
        let first = last + wheelbase;
        let clearance = track.length_m() - (first + speed_m_per_s * t_end_s);
        let first_track_dof = N_VEHICLE_DOF * train.n_cars();
        let segments: Vec<Segment> = track
            .segments()
            .iter()
            .map(|s| Segment {
                start_m: s.start_m,
                track: s.params.clone(),
            })
            .collect();
        let (window, solved) = if share_one_mesh(&segments) {
            let n = window_periods(margins, last, wheelbase, track.params().period_m());
            Window::new(track, margins, n, last, clearance, speed_m_per_s, first_track_dof)?
        } else {
            Window::over_segments(
                track,
                margins,
                last,
                wheelbase,
                clearance,
                speed_m_per_s,
                first_track_dof,
            )?
        };
        Self::build(
            train,
            solved,
            Some(window),
            contact_kind,
            speed_m_per_s,
            wheel_start_m,
            t_end_s,
            profile,
        )
    }

    #[allow(clippy::too_many_arguments)]
    fn build(
        train: &Train,
        track: Track,
        window: Option<Window>,
        contact_kind: ContactKind,
        speed_m_per_s: f64,
        wheel_start_m: &[f64],
        t_end_s: f64,
        profile: RampedProfile,
    ) -> Result<Self, ModelError> {
        for (k, car) in train.cars().iter().enumerate() {
            let prefix = if train.n_cars() == 1 {
                "vehicle".to_string()
            } else {
                format!("vehicle.train.cars[{k}]")
            };
            car.validate().map_err(|e| prefix_fields(e, &prefix))?;
        }
        assert_eq!(
            wheel_start_m.len(),
            train.n_wheels(),
            "one start position per wheel of the train"
        );
        if !(speed_m_per_s.is_finite() && speed_m_per_s > 0.0) {
            return Err(ModelError::field(
                "speed_kmh",
                speed_m_per_s * 3.6,
                "a finite speed > 0",
            ));
        }
        let length = window
            .as_ref()
            .map_or(track.length_m(), |w| w.geometry.length_m());
        let last = wheel_start_m.len() - 1;
        let x_first = wheel_start_m[last];
        let x_last = wheel_start_m[0] + speed_m_per_s * t_end_s;
        profile.profile().check_covers(x_first, x_last)?;
        for (j, &x0) in wheel_start_m.iter().enumerate() {
            for x in [x0, x0 + speed_m_per_s * t_end_s] {
                if !(0.0..=length).contains(&x) {
                    return Err(ModelError::WheelOutsideTrack {
                        wheel: j + 1,
                        x_m: x,
                        length_m: length,
                    });
                }
            }
        }
        let vms: Vec<VehicleMatrices> = train.cars().iter().map(VehicleMatrices::new).collect();
        let mut gravity = Vec::with_capacity(N_VEHICLE_DOF * vms.len());
        for vm in &vms {
            gravity.extend_from_slice(vm.gravity.as_slice());
        }
        let contacts = train
            .cars()
            .iter()
            .map(|v| HertzContact::new(contact_kind, v.wheel_radius_m, v.static_wheel_load_n()))
            .collect();
        let matrices = global_matrices(&vms, &track, window.as_ref());
        Ok(CoupledSystem {
            train: train.clone(),
            contacts,
            speed_m_per_s,
            wheel_start_m: wheel_start_m.to_vec(),
            t_end_s,
            profile,
            mass: matrices.mass,
            damping: matrices.damping,
            stiffness: matrices.stiffness,
            gravity,
            track,
            window,
            wheels: Vec::new(),
        })
    }

    /// Gives wheels of the train an out-of-roundness (docs/model.md §13): `(j, deviation)` for
    /// wheel `j` of the train (car `j / 4`, its wheel `j % 4`). Errors name `wheels[i]` (`i`
    /// the list's index) for a wheel beyond the train or a wheel given twice.
    pub fn with_wheels(mut self, list: Vec<(usize, WheelDeviation)>) -> Result<Self, ModelError> {
        let n = self.wheel_start_m.len();
        let mut per = vec![None; n];
        let mut p = crate::error::Problems::default();
        let mut seen: Vec<Option<usize>> = vec![None; n];
        for (i, (j, dev)) in list.into_iter().enumerate() {
            if j >= n {
                p.push(
                    format!("wheels[{i}]"),
                    format!("car {}, wheel {}", j / 4 + 1, j % 4 + 1),
                    format!("a wheel of the train: car 1..={}, wheel 1..=4", n / 4),
                );
            } else if let Some(first) = seen[j] {
                p.push(
                    format!("wheels[{i}]"),
                    format!("car {}, wheel {}", j / 4 + 1, j % 4 + 1),
                    format!("each wheel once (wheels[{first}] is the same wheel)"),
                );
            } else {
                seen[j] = Some(i);
                if !dev.is_empty() {
                    per[j] = Some(dev);
                }
            }
        }
        p.into_result()?;
        self.wheels = if per.iter().any(Option::is_some) {
            per
        } else {
            Vec::new()
        };
        Ok(self)
    }

    /// The out-of-roundness of wheel `j` of the train, if it has any.
    pub fn wheel_out_of_roundness(&self, j: usize) -> Option<&WheelDeviation> {
        self.wheels.get(j).and_then(Option::as_ref)
    }

    /// Wheel `j`'s radial deviation at time `t`: `(r_j(V t), dr_j/du)` (0 for a round wheel).
    pub fn wheel_deviation(&self, j: usize, t: f64) -> (f64, f64) {
        match self.wheel_out_of_roundness(j) {
            Some(w) => w.eval(self.speed_m_per_s * t),
            None => (0.0, 0.0),
        }
    }

    /// The state-independent part of wheel `j`'s gap at time `t`: `η(x_j) + r_j(V t)` (m), the
    /// track's `η` alone for a round wheel.
    pub fn surface_offset_m(&self, j: usize, t: f64) -> f64 {
        let eta = self.profile.eval(self.wheel_x(j, t)).0;
        match self.wheel_out_of_roundness(j) {
            Some(w) => eta + w.eval(self.speed_m_per_s * t).0,
            None => eta,
        }
    }

    /// The track that is solved: the whole track, or the moving window's mesh (whose positions
    /// are window positions, [`CoupledSystem::window_x`]).
    pub fn track(&self) -> &Track {
        &self.track
    }

    /// The whole track: every absolute position (stations, fasteners, sections, defects) refers
    /// to it. The solved track itself unless the run is windowed.
    pub fn geometry(&self) -> &Track {
        self.window.as_ref().map_or(&self.track, |w| &w.geometry)
    }

    /// The moving window's map, if the run is windowed.
    pub fn window(&self) -> Option<&WindowMap> {
        self.window.as_ref().map(|w| &w.map)
    }

    /// Window position of absolute position `x` at time `t` (`x` itself without a window).
    #[inline]
    pub fn window_x(&self, x: f64, t: f64) -> f64 {
        match &self.window {
            None => x,
            Some(w) => x - w.map.offset_m(t),
        }
    }

    /// The leading car (the vehicle of a single-vehicle run).
    pub fn vehicle(&self) -> &VehicleParams {
        self.train.lead()
    }

    /// The train (a single vehicle is a train of one car).
    pub fn train(&self) -> &Train {
        &self.train
    }

    /// Number of cars (1 for a single vehicle).
    pub fn n_cars(&self) -> usize {
        self.train.n_cars()
    }

    /// The contact law of the leading car.
    pub fn contact(&self) -> &HertzContact {
        &self.contacts[0]
    }

    /// The contact law of car `k`.
    pub fn car_contact(&self, k: usize) -> &HertzContact {
        &self.contacts[k]
    }

    /// The running speed `V`, m/s.
    pub fn speed_m_per_s(&self) -> f64 {
        self.speed_m_per_s
    }

    /// Static wheel load `P0` (N) of the leading car.
    pub fn p0_n(&self) -> f64 {
        self.train.p0_n(0)
    }

    /// The smallest static wheel load of the train (N): the force scale of the contact solve.
    pub fn p0_min_n(&self) -> f64 {
        (0..self.n_cars())
            .map(|k| self.train.p0_n(k))
            .fold(f64::INFINITY, f64::min)
    }

    /// Global index of track DOF `i` for a single vehicle (see [`CoupledSystem::track_offset`]
    /// for a train).
    pub fn track_dof(i: usize) -> usize {
        N_VEHICLE_DOF + i
    }

    /// The global index of the first track DOF: `10 N` for N cars.
    pub fn track_offset(&self) -> usize {
        N_VEHICLE_DOF * self.train.n_cars()
    }

    /// The global index of the first DOF of car `k`.
    pub fn car_dof(k: usize) -> usize {
        N_VEHICLE_DOF * k
    }

    /// The start positions of every wheel (front to rear).
    pub fn wheel_start_m(&self) -> &[f64] {
        &self.wheel_start_m
    }

    /// Position of wheel `j` (of the train) at time `t`.
    pub fn wheel_x(&self, j: usize, t: f64) -> f64 {
        self.wheel_start_m[j] + self.speed_m_per_s * t
    }

    /// The ramped profile the wheels meet.
    pub fn profile(&self) -> &RampedProfile {
        &self.profile
    }

    /// The ramped profile at x: `(η, dη/dx)`.
    pub fn profile_at(&self, x: f64) -> (f64, f64) {
        self.profile.eval(x)
    }

    /// Rail deflection under wheel `j` at time `t` for the global state `x`.
    pub fn rail_deflection_under_wheel(&self, j: usize, t: f64, x: &[f64]) -> f64 {
        let rp = self.rail_point_at(self.wheel_x(j, t), t);
        let o = self.track_offset();
        (0..4).map(|i| rp.n[i] * x[o + rp.dofs[i]]).sum()
    }

    /// The rail element under absolute position `x` at time `t`, its DOFs those of the solved
    /// track. In a window over segments of different meshes (crate::window::slices) the
    /// element is the whole track's, its DOFs moved back by the window's offset: the window's
    /// own mesh changes from jump to jump, the whole track's does not.
    fn rail_point_at(&self, x: f64, t: f64) -> crate::track::RailPoint {
        // The constructor checked that every wheel stays on the track for the whole run; a
        // query beyond it (a recorder after the last step) is held at the track end.
        let clamped = |track: &Track, x: f64| {
            track
                .rail_point(x.clamp(0.0, track.length_m()))
                .expect("a clamped position lies on the track")
        };
        match &self.window {
            Some(w) if w.map.slices.is_some() => {
                let mut rp = clamped(&w.geometry, x);
                let offset = w.map.dof_offset(w.map.jumps(t));
                for d in &mut rp.dofs {
                    *d -= offset;
                }
                rp
            }
            _ => clamped(&self.track, self.window_x(x, t)),
        }
    }
}

impl CoupledSystem {
    /// [`System::coupling_dofs`] in a window over segments of different meshes: for every
    /// jump `k`, the rail DOFs of the whole track's elements that a wheel crosses while the
    /// window is there (the last wheel from `X₀(k) + b`, or its start, to `X₀(k + 1) + b`,
    /// within the run), moved back by that jump's offset.
    fn coupling_dofs_over_segments(&self, w: &Window) -> Vec<usize> {
        let sl = w.map.slices.as_ref().expect("a window over segments");
        let (last, wheelbase) = wheel_span(&self.wheel_start_m);
        let last_end = last + self.speed_m_per_s * self.t_end_s;
        let o = self.track_offset();
        let mut dofs: Vec<usize> = (0..self.n_cars())
            .flat_map(|k| WHEELSET_Z.map(|w| N_VEHICLE_DOF * k + w))
            .collect();
        let g = &w.geometry;
        let stations = g.stations_x();
        let n_st = stations.len();
        for k in 0..=sl.max_jumps() {
            // The last wheel is at its start before the first jump, past `X₀(k) + b` after.
            let lo = if k == 0 {
                last
            } else {
                (sl.start_m[k] + w.map.behind_m).max(last)
            };
            let hi = sl
                .start_m
                .get(k + 1)
                .map_or(last_end, |&x| (x + w.map.behind_m).min(last_end))
                + wheelbase;
            if hi < lo {
                continue;
            }
            let first = stations.partition_point(|&x| x < lo).saturating_sub(1);
            for s in first..n_st {
                let left = stations[s.saturating_sub(1)];
                if left > hi {
                    break;
                }
                let d = g.station_dofs(s);
                for dof in [d.rail_w, d.rail_theta] {
                    if let Some(local) = dof.checked_sub(sl.dof_offset[k]) {
                        dofs.push(o + local);
                    }
                }
            }
        }
        dofs.sort_unstable();
        dofs.dedup();
        dofs
    }
}

/// The block partition of `n_cars` cars on `track` ([`System::block_partition`]), with the idle
/// DOFs of a window over segments of different meshes in blocks of 6 after the track's.
fn block_partition_of(n_cars: usize, track: &Track, window: Option<&Window>) -> Vec<usize> {
    let mut sizes = vec![N_VEHICLE_DOF; n_cars];
    sizes.extend((0..track.n_stations()).map(|s| {
        if track.station_dofs(s).slab_right_w.is_some() {
            8
        } else {
            6
        }
    }));
    if let Some(sl) = window.and_then(|w| w.map.slices.as_ref()) {
        let idle = sl.n_dof_max - track.n_dof();
        sizes.extend(std::iter::repeat_n(6, idle / 6));
        if !idle.is_multiple_of(6) {
            sizes.push(idle % 6);
        }
    }
    sizes
}

/// The last wheel's start position and the span from the last to the first wheel.
fn wheel_span(wheel_start_m: &[f64]) -> (f64, f64) {
    let first = wheel_start_m.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let last = wheel_start_m.iter().copied().fold(f64::INFINITY, f64::min);
    (last, first - last)
}

/// Prefixes the field names of an `Invalid` error (`rail_pad.x` → `track.rail_pad.x`).
pub(crate) fn prefix_fields(err: ModelError, prefix: &str) -> ModelError {
    match err {
        ModelError::Invalid(list) => ModelError::Invalid(
            list.into_iter()
                .map(|mut e| {
                    e.field = format!("{prefix}.{}", e.field);
                    e
                })
                .collect(),
        ),
        other => other,
    }
}

impl System for CoupledSystem {
    fn mass(&self) -> &SymBand {
        &self.mass
    }

    fn damping(&self) -> &SymBand {
        &self.damping
    }

    fn stiffness(&self) -> &SymBand {
        &self.stiffness
    }

    fn add_external_force(&self, _t: f64, f: &mut [f64]) {
        for (fi, g) in f.iter_mut().zip(&self.gravity) {
            *fi += g;
        }
    }

    /// Gravity acts on the vehicle DOFs only (docs/model.md §1: the track is modelled without its
    /// self-weight).
    fn external_force_dofs(&self) -> std::ops::Range<usize> {
        0..self.gravity.len().min(self.n_dof())
    }

    fn n_couplings(&self) -> usize {
        self.wheel_start_m.len()
    }

    fn gap(&self, j: usize, t: f64) -> Gap {
        let rp = self.rail_point_at(self.wheel_x(j, t), t);
        let o = self.track_offset();
        let mut gap = Gap {
            len: 5,
            dofs: [0; railsweep_integrator::MAX_GAP_DOFS],
            coeffs: [0.0; railsweep_integrator::MAX_GAP_DOFS],
            offset: self.surface_offset_m(j, t),
        };
        gap.dofs[0] = N_VEHICLE_DOF * (j / 4) + WHEELSET_Z[j % 4];
        gap.coeffs[0] = 1.0;
        for i in 0..4 {
            gap.dofs[i + 1] = o + rp.dofs[i];
            gap.coeffs[i + 1] = -rp.n[i];
        }
        gap
    }

    fn coupling_force(&self, j: usize, g: f64) -> (f64, f64) {
        self.contacts[j / 4].force(g)
    }

    fn coupling_dofs(&self) -> Vec<usize> {
        if let Some(w) = self.window.as_ref().filter(|w| w.map.slices.is_some()) {
            return self.coupling_dofs_over_segments(w);
        }
        // The rail DOFs of every element a wheel crosses between t = 0 and the end of the run
        // (in window positions, crate::window: from the last wheel's start to the farthest the
        // first wheel gets ahead of the window's start).
        let (last, wheelbase) = wheel_span(&self.wheel_start_m);
        let x_lo = last;
        let x_end = self.wheel_start_m[0] + self.speed_m_per_s * self.t_end_s;
        let x_hi = match &self.window {
            None => x_end,
            Some(w) => {
                let m = &w.map;
                (m.behind_m + m.period_m + wheelbase).max(x_end - m.offset_m(self.t_end_s))
            }
        }
        .min(self.track.length_m());
        let o = self.track_offset();
        let mut dofs: Vec<usize> = (0..self.n_cars())
            .flat_map(|k| WHEELSET_Z.map(|w| N_VEHICLE_DOF * k + w))
            .collect();
        let stations = self.track.stations_x();
        for s in 0..stations.len() {
            // Station s bounds the elements on either side of it; keep it when one of them
            // overlaps [x_lo, x_hi].
            let left = stations[s.saturating_sub(1)];
            let right = stations[(s + 1).min(stations.len() - 1)];
            if right >= x_lo && left <= x_hi {
                let d = self.track.station_dofs(s);
                dofs.push(o + d.rail_w);
                dofs.push(o + d.rail_theta);
            }
        }
        dofs.sort_unstable();
        dofs.dedup();
        dofs
    }

    /// Each car as one block, then one block per track station (6 DOFs, 8 at a unit-slab
    /// joint): the DOFs are numbered station by station and elements couple only neighbouring
    /// stations, so M, C and K are block tridiagonal for it (the integrator checks; the cars'
    /// blocks couple to nothing). In a window over segments of different meshes, the idle DOFs
    /// beyond the stretch follow in blocks of 6 (crate::window::slices).
    fn block_partition(&self) -> Option<Vec<usize>> {
        Some(block_partition_of(
            self.n_cars(),
            &self.track,
            self.window.as_ref(),
        ))
    }

    /// A jump of the moving window (crate::window) when the step to `t_next` needs one.
    fn dof_shift(&self, t: f64, t_next: f64) -> Option<DofShift<'_>> {
        let w = self.window.as_ref()?;
        let (k0, k1) = (w.map.jumps(t), w.map.jumps(t_next));
        if k1 <= k0 {
            return None;
        }
        Some(match w.jump_between(k0, k1) {
            Some(table) => DofShift {
                source: Cow::Owned(table),
                times: 1,
            },
            None => DofShift {
                source: Cow::Borrowed(&w.jump_source),
                times: k1 - k0,
            },
        })
    }

    fn shifts_dofs(&self) -> bool {
        self.window.is_some()
    }

    /// A window over a track with defects or segments (crate::window): after a jump its
    /// matrices are those of the stretch it then covers, whenever the defects or segments seen
    /// from the window differ from those before the jump (where they do not, the matrices are
    /// unchanged: none in either stretch, a range that covers both windows whole, or both
    /// inside one segment).
    fn matrices_after_shift(&self, t: f64, t_next: f64) -> Option<Matrices> {
        let w = self.window.as_ref().filter(|w| w.changes_along())?;
        let (k0, k1) = (w.map.jumps(t), w.map.jumps(t_next));
        let after = w.stretch_at(k1);
        if w.stretch_at(k0) == after {
            return None;
        }
        // The stretch of a valid whole track is a valid track (Window::stretch).
        let track = w
            .track_of_stretch(after)
            .expect("the stretch of a valid track with its defects and segments cut to it is valid");
        let vms: Vec<VehicleMatrices> = self.train.cars().iter().map(VehicleMatrices::new).collect();
        let mut m = global_matrices(&vms, &track, Some(w));
        // Over segments of different meshes the stations move through the numbering.
        if w.map.slices.is_some() {
            m.block_partition = Some(block_partition_of(self.n_cars(), &track, Some(w)));
        }
        Some(m)
    }

    fn changes_matrices(&self) -> bool {
        self.window.as_ref().is_some_and(Window::changes_along)
    }
}

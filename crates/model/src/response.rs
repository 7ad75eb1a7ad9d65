//! Response quantities of docs/model.md §7 as functions of a state.
//!
//! [`ResponseChannels`] maps a state `(t, x, v, a, P)` of the [`CoupledSystem`] to the named
//! channels that recorders keep (SI units inside; outputs convert at the edge): the four contact
//! forces, the car body bounce, pitch, bogie and wheelset accelerations, and, at the observation section (the
//! fastener nearest mid-track), the rail, slab and base displacement and acceleration, the rail
//! pad force, the CA mortar stress and strain and the subgrade stress (and strain when a
//! thickness is given). Displacements are positive downward; the pad force and the layer
//! stresses are positive in compression.

use std::ops::Index;

use crate::coupled::CoupledSystem;
use crate::vehicle::{BOGIE_Z, CAR_BODY_PITCH, CAR_BODY_Z, N_VEHICLE_DOF, WHEELSET_Z};
use crate::window::WindowMap;

/// The value of absolute DOF `dof` of `v` at time `t`: through the moving window when there is
/// one (crate::window), 0 — the track at rest — when the DOF is outside it.
#[inline]
fn at<X: Index<usize, Output = f64> + ?Sized>(window: &Option<WindowMap>, v: &X, dof: usize, t: f64) -> f64 {
    match window {
        None => v[dof],
        Some(w) => w.local_dof(dof, t).map_or(0.0, |d| v[d]),
    }
}

/// One response channel: its name and what it measures (SI inside: N, m, m/s², Pa, 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Channel {
    /// The name without a unit (outputs add the unit of their choice, `rail_disp_mm`).
    pub name: &'static str,
    /// What the channel measures (sets its output unit and filters).
    pub kind: ChannelKind,
}

/// What a channel measures, for the choice of output units and filters.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ChannelKind {
    /// A force, N.
    Force,
    /// An acceleration, m/s².
    Acceleration,
    /// A displacement, m.
    Displacement,
    /// A stress, Pa.
    Stress,
    /// A strain (dimensionless).
    Strain,
    /// An angular acceleration (rad/s²): the car-body pitch.
    AngularAcceleration,
}

macro_rules! channels {
    ($($id:ident = $name:literal, $kind:ident;)*) => {
        /// Channel indices.
        #[allow(non_upper_case_globals)]
        pub mod ch {
            channels!(@idx 0usize; $($id)*);
        }
        /// All channels in index order.
        pub const CHANNELS: &[Channel] = &[$(Channel { name: $name, kind: ChannelKind::$kind }),*];
    };
    (@idx $n:expr; $id:ident $($rest:ident)*) => {
        /// The index of this channel in [`crate::response::CHANNELS`].
        pub const $id: usize = $n;
        channels!(@idx $n + 1usize; $($rest)*);
    };
    (@idx $n:expr;) => {};
}

channels! {
    contact_force_w1 = "contact_force_w1", Force;
    contact_force_w2 = "contact_force_w2", Force;
    contact_force_w3 = "contact_force_w3", Force;
    contact_force_w4 = "contact_force_w4", Force;
    carbody_acc = "carbody_acc", Acceleration;
    carbody_pitch_acc = "carbody_pitch_acc", AngularAcceleration;
    bogie_front_acc = "bogie_front_acc", Acceleration;
    bogie_rear_acc = "bogie_rear_acc", Acceleration;
    wheelset1_acc = "wheelset1_acc", Acceleration;
    wheelset2_acc = "wheelset2_acc", Acceleration;
    wheelset3_acc = "wheelset3_acc", Acceleration;
    wheelset4_acc = "wheelset4_acc", Acceleration;
    rail_disp = "rail_disp", Displacement;
    slab_disp = "slab_disp", Displacement;
    base_disp = "base_disp", Displacement;
    rail_acc = "rail_acc", Acceleration;
    slab_acc = "slab_acc", Acceleration;
    base_acc = "base_acc", Acceleration;
    pad_force = "pad_force", Force;
    ca_mortar_stress = "ca_mortar_stress", Stress;
    ca_mortar_strain = "ca_mortar_strain", Strain;
    subgrade_stress = "subgrade_stress", Stress;
    subgrade_strain = "subgrade_strain", Strain;
}

/// Number of response channels.
pub const N_CHANNELS: usize = CHANNELS.len();

/// Evaluates the channels of one coupled system.
#[derive(Debug, Clone, PartialEq)]
pub struct ResponseChannels {
    rail_w: usize,
    slab_w: usize,
    base_w: usize,
    pad_stiffness: f64,
    pad_damping: f64,
    ca_stiffness_per_m: f64,
    half_slab_width_m: f64,
    ca_thickness_m: f64,
    subgrade_stiffness_per_m: f64,
    half_base_width_m: f64,
    subgrade_thickness_m: Option<f64>,
    /// Position of the observation section.
    pub observation_x_m: f64,
    /// The moving window, if any: the section DOFs above are absolute (of the whole track).
    window: Option<WindowMap>,
}

impl ResponseChannels {
    /// The channels at the observation section of the whole track ([`CoupledSystem::geometry`]);
    /// in a windowed run the section's values are read through the window (0, at rest, while
    /// the section is outside it).
    pub fn new(sys: &CoupledSystem) -> Self {
        Self::at_fastener(sys, sys.geometry().observation_fastener())
    }

    /// The channels with the track section at fastener `fastener` of the whole track (its
    /// segment's pad, layers and thicknesses, defects included); the vehicle channels as
    /// [`ResponseChannels::new`].
    ///
    /// # Panics
    /// When `fastener >= n_fasteners()` of the track.
    pub fn at_fastener(sys: &CoupledSystem, fastener: usize) -> Self {
        let track = sys.geometry();
        let d = track.station_dofs(track.fastener_station(fastener));
        let seg = track.fastener_segment(fastener);
        let (sec, p) = (&seg.section, &seg.params);
        let x_obs = track.fastener_x(fastener);
        let o = sys.track_offset();
        ResponseChannels {
            rail_w: o + d.rail_w,
            slab_w: o + d.slab_w,
            base_w: o + d.base_w,
            // The local pad and layers of the section, defects included (docs/model.md §3).
            pad_stiffness: track.pad_stiffness_n_per_m(fastener),
            pad_damping: track.pad_damping_ns_per_m(fastener),
            ca_stiffness_per_m: sec.ca_stiffness_n_per_m2 * track.ca_mortar_factor_at(x_obs),
            half_slab_width_m: sec.half_slab_width_m,
            ca_thickness_m: p.ca_mortar.thickness_m,
            subgrade_stiffness_per_m: sec.subgrade_stiffness_n_per_m2 * track.subgrade_factor_at(x_obs),
            half_base_width_m: sec.half_base_width_m,
            subgrade_thickness_m: p.subgrade.thickness_m,
            observation_x_m: x_obs,
            window: sys.window().cloned(),
        }
    }

    /// Writes every channel of the state at t = 0 into `out` (length [`N_CHANNELS`]); see
    /// [`ResponseChannels::eval_at`].
    pub fn eval(&self, x: &[f64], v: &[f64], a: &[f64], contact_force_n: &[f64], out: &mut [f64]) {
        self.eval_at(0.0, x, v, a, contact_force_n, out);
    }

    /// Writes every channel of the state at time `t` into `out` (length [`N_CHANNELS`]). The
    /// subgrade strain is NaN when the subgrade has no thickness.
    #[allow(clippy::too_many_arguments)]
    /// The state vectors are plain slices or a [`railsweep_integrator::Dofs`] view.
    pub fn eval_at<X: Index<usize, Output = f64> + ?Sized>(
        &self,
        t: f64,
        x: &X,
        v: &X,
        a: &X,
        contact_force_n: &[f64],
        out: &mut [f64],
    ) {
        out[ch::contact_force_w1..ch::contact_force_w1 + 4].copy_from_slice(&contact_force_n[..4]);
        out[ch::carbody_acc] = a[CAR_BODY_Z];
        // β̈_c, front up positive (docs/model.md §1): the floor point at `x` forward of the
        // centre accelerates by z̈_c − x β̈_c (downward positive), so comfort at the front and
        // rear floor points follows from this and `carbody_acc`.
        out[ch::carbody_pitch_acc] = a[CAR_BODY_PITCH];
        out[ch::bogie_front_acc] = a[BOGIE_Z[0]];
        out[ch::bogie_rear_acc] = a[BOGIE_Z[1]];
        for j in 0..4 {
            out[ch::wheelset1_acc + j] = a[WHEELSET_Z[j]];
        }
        let w = &self.window;
        let (wr, ws, wb) = (
            at(w, x, self.rail_w, t),
            at(w, x, self.slab_w, t),
            at(w, x, self.base_w, t),
        );
        out[ch::rail_disp] = wr;
        out[ch::slab_disp] = ws;
        out[ch::base_disp] = wb;
        out[ch::rail_acc] = at(w, a, self.rail_w, t);
        out[ch::slab_acc] = at(w, a, self.slab_w, t);
        out[ch::base_acc] = at(w, a, self.base_w, t);
        out[ch::pad_force] = self.pad_stiffness * (wr - ws)
            + self.pad_damping * (at(w, v, self.rail_w, t) - at(w, v, self.slab_w, t));
        out[ch::ca_mortar_stress] = self.ca_stiffness_per_m * (ws - wb) / self.half_slab_width_m;
        out[ch::ca_mortar_strain] = (ws - wb) / self.ca_thickness_m;
        out[ch::subgrade_stress] = self.subgrade_stiffness_per_m * wb / self.half_base_width_m;
        out[ch::subgrade_strain] = self.subgrade_thickness_m.map_or(f64::NAN, |h| wb / h);
    }
}

impl railsweep_integrator::Probe for ResponseChannels {
    fn n_channels(&self) -> usize {
        N_CHANNELS
    }

    fn eval(&self, state: &railsweep_integrator::StateView<'_>, out: &mut [f64]) {
        self.eval_at(state.t, &state.x, &state.v, &state.a, state.coupling_force, out);
    }
}

/// The accelerations kept at every step for the low-pass filtered peaks.
pub const FILTERED_ACCELERATIONS: [usize; 6] = [
    ch::carbody_acc,
    ch::bogie_front_acc,
    ch::wheelset1_acc,
    ch::rail_acc,
    ch::slab_acc,
    ch::base_acc,
];

/// A probe of the channels in [`FILTERED_ACCELERATIONS`], in that order.
#[derive(Debug, Clone, PartialEq)]
pub struct AccelerationProbe(pub ResponseChannels);

impl railsweep_integrator::Probe for AccelerationProbe {
    fn n_channels(&self) -> usize {
        FILTERED_ACCELERATIONS.len()
    }

    fn eval(&self, state: &railsweep_integrator::StateView<'_>, out: &mut [f64]) {
        // Every channel, then the chosen ones by index: the channel list is the one place that
        // says which acceleration is which (a few dozen loads, nothing beside a time step).
        let mut all = [0.0; N_CHANNELS];
        self.0.eval_at(
            state.t,
            &state.x,
            &state.v,
            &state.a,
            state.coupling_force,
            &mut all,
        );
        for (o, &c) in out.iter_mut().zip(&FILTERED_ACCELERATIONS) {
            *o = all[c];
        }
    }
}

/// Counts the contact losses (a wheel whose force drops to zero) inside the evaluation window,
/// every wheel of the train.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactLossCounter {
    t_open: f64,
    t_close: f64,
    in_contact: Vec<bool>,
    /// Number of losses (transitions from P > 0 to P = 0), all wheels together.
    pub losses: u64,
}

impl ContactLossCounter {
    /// A counter for the evaluation window `[t_open, t_close]`, s.
    pub fn new(t_open: f64, t_close: f64) -> Self {
        ContactLossCounter {
            t_open,
            t_close,
            in_contact: Vec::new(),
            losses: 0,
        }
    }
}

impl railsweep_integrator::Recorder for ContactLossCounter {
    fn record(&mut self, _step: usize, state: &railsweep_integrator::StateView<'_>) {
        let inside = state.t >= self.t_open && state.t <= self.t_close;
        if self.in_contact.len() != state.coupling_force.len() {
            self.in_contact = vec![true; state.coupling_force.len()];
        }
        for (j, c) in self.in_contact.iter_mut().enumerate() {
            let now = state.coupling_force[j] > 0.0;
            if inside && *c && !now {
                self.losses += 1;
            }
            *c = now;
        }
    }
}

/// The track DOFs of one observation section: a mesh station (docs/model.md §7).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SectionDofs {
    /// Position of the station, m.
    pub x_m: f64,
    /// Global DOF numbers of the rail, slab and base deflection there (at a unit-slab joint the
    /// slab node is the end of the slab to the left).
    pub rail_w: usize,
    /// Global DOF number of the slab deflection there.
    pub slab_w: usize,
    /// Global DOF number of the base deflection there.
    pub base_w: usize,
}

impl SectionDofs {
    /// The section at mesh station `station` of the whole track ([`CoupledSystem::geometry`]; a
    /// [`VibrationProbe`] reads it through the moving window, if any).
    ///
    /// # Panics
    /// When `station >= n_stations()`.
    pub fn at_station(sys: &CoupledSystem, station: usize) -> SectionDofs {
        let track = sys.geometry();
        let d = track.station_dofs(station);
        let o = sys.track_offset();
        SectionDofs {
            x_m: track.stations_x()[station],
            rail_w: o + d.rail_w,
            slab_w: o + d.slab_w,
            base_w: o + d.base_w,
        }
    }

    /// The station of the whole track nearest `x_m` (the lower one on a tie).
    pub fn nearest_station(sys: &CoupledSystem, x_m: f64) -> usize {
        let xs = sys.geometry().stations_x();
        let i = xs.partition_point(|&s| s < x_m).min(xs.len() - 1);
        if i > 0 && (x_m - xs[i - 1]) <= (xs[i] - x_m) {
            i - 1
        } else {
            i
        }
    }
}

/// Channels of [`VibrationProbe`] per car, before the sections: car-body bounce and pitch
/// acceleration, the car's four contact forces.
pub const VIBRATION_VEHICLE_CHANNELS: usize = 6;
/// Channels per section of [`VibrationProbe`]: rail, slab, base deflection, then their
/// accelerations.
pub const VIBRATION_SECTION_CHANNELS: usize = 6;

/// The full-rate signals of the vibration analysis (docs/vibration.md §13): for each car (the
/// leading car first) its car-body bounce `z̈_c` (m/s², downward positive) and pitch `β̈_c`
/// (rad/s², front up positive) and its four contact forces (N), then per section
/// `w_r, w_s, w_b` (m) and their accelerations (m/s²). With one car the channels are those of a
/// single vehicle.
#[derive(Debug, Clone, PartialEq)]
pub struct VibrationProbe {
    /// Number of cars (1 for a single vehicle).
    pub n_cars: usize,
    /// The observation sections whose track channels follow the vehicle's.
    pub sections: Vec<SectionDofs>,
    /// The moving window, if any ([`ResponseChannels`] reads its section the same way).
    pub window: Option<WindowMap>,
    /// After the sections, for each car: the front and rear bogie and the four wheelset bounce
    /// accelerations ([`TRAIN_CAR_CHANNELS`] a car), for the train-wide vehicle peaks.
    pub train_channels: bool,
}

/// Channels per car of a [`VibrationProbe`] with `train_channels`.
pub const TRAIN_CAR_CHANNELS: usize = 6;

impl VibrationProbe {
    /// The index of the first section channel.
    pub fn section_base(&self) -> usize {
        VIBRATION_VEHICLE_CHANNELS * self.n_cars
    }

    /// The index of the first train channel (after the sections).
    pub fn train_base(&self) -> usize {
        self.section_base() + VIBRATION_SECTION_CHANNELS * self.sections.len()
    }
}

impl railsweep_integrator::Probe for VibrationProbe {
    fn n_channels(&self) -> usize {
        self.train_base()
            + if self.train_channels {
                TRAIN_CAR_CHANNELS * self.n_cars
            } else {
                0
            }
    }

    fn eval(&self, state: &railsweep_integrator::StateView<'_>, out: &mut [f64]) {
        for k in 0..self.n_cars {
            let (c, o) = (N_VEHICLE_DOF * k, VIBRATION_VEHICLE_CHANNELS * k);
            out[o] = state.a[c + CAR_BODY_Z];
            out[o + 1] = state.a[c + CAR_BODY_PITCH];
            out[o + 2..o + 6].copy_from_slice(&state.coupling_force[4 * k..4 * k + 4]);
        }
        for (s, o) in self
            .sections
            .iter()
            .zip(out[self.section_base()..].chunks_exact_mut(VIBRATION_SECTION_CHANNELS))
        {
            let (w, t) = (&self.window, state.t);
            o[0] = at(w, &state.x, s.rail_w, t);
            o[1] = at(w, &state.x, s.slab_w, t);
            o[2] = at(w, &state.x, s.base_w, t);
            o[3] = at(w, &state.a, s.rail_w, t);
            o[4] = at(w, &state.a, s.slab_w, t);
            o[5] = at(w, &state.a, s.base_w, t);
        }
        if self.train_channels {
            let base = self.train_base();
            for k in 0..self.n_cars {
                let (c, o) = (N_VEHICLE_DOF * k, base + TRAIN_CAR_CHANNELS * k);
                out[o] = state.a[c + BOGIE_Z[0]];
                out[o + 1] = state.a[c + BOGIE_Z[1]];
                for w in 0..4 {
                    out[o + 2 + w] = state.a[c + WHEELSET_Z[w]];
                }
            }
        }
    }
}

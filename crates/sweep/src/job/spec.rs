//! A job's typed spec: one simulation, as `railsweep simulate --job` reads it and as a sweep's
//! `base` holds it, once presets are expanded and defaults filled in ([`crate::job::resolve`]).
//!
//! A job file is JSON. `vehicle` and `track` are a preset name or a full parameter object;
//! everything else has a default. Any field a user can name is a leaf path of the canonical job.
//! This module holds the types only; what is derived from them (the run layout, the checks) lives
//! in the layers above it (`job/mod.rs`).

use std::path::PathBuf;

use railsweep_model::coupled::RunLayout;
use railsweep_model::irregularity::{Dip, IrregularitySpec};
use railsweep_model::params::{ContactKind, VehicleParams};
use railsweep_model::presets;
use railsweep_model::train::Train;
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};

/// The integration method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Newmark average acceleration with Newton-solved contact (unconditionally stable).
    #[default]
    Newmark,
    /// Zhai's explicit two-step method (conditionally stable; the dt is checked).
    Zhai,
}

/// The track's rail-surface excitation. In JSON: `"none"`, a spectrum spec
/// (`{"spectrum": "german_low", "band_m": [1, 50]}` or `{"parts": [...]}`),
/// `{"profile_file": "measured.csv"}` or `{"dip": {"start_m": .., "length_m": .., "depth_m": ..}}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(try_from = "Value", into = "Value")]
pub enum Irregularity {
    /// A perfectly smooth rail.
    #[default]
    None,
    /// A random realisation of a (composite) spectrum, seeded by the job's `seed`.
    Spectrum(IrregularitySpec),
    /// A measured profile: CSV or Parquet with columns `x_m, eta_m` (x the track coordinate).
    ProfileFile(PathBuf),
    /// An isolated smooth cosine dip (positive depth = rail surface lower).
    Dip(Dip),
}

impl TryFrom<Value> for Irregularity {
    type Error = String;

    fn try_from(v: Value) -> Result<Self, String> {
        match &v {
            Value::String(s) if s == "none" => Ok(Irregularity::None),
            Value::Null => Ok(Irregularity::None),
            Value::Object(m) if m.contains_key("profile_file") => match (m.len(), m.get("profile_file")) {
                (1, Some(Value::String(p))) => Ok(Irregularity::ProfileFile(PathBuf::from(p))),
                _ => Err("irregularity: `profile_file` takes a path string and nothing beside it".into()),
            },
            Value::Object(m) if m.contains_key("dip") => {
                if m.len() != 1 {
                    return Err("irregularity: `dip` takes an object and nothing beside it".into());
                }
                serde_json::from_value(m["dip"].clone())
                    .map(Irregularity::Dip)
                    .map_err(|e| format!("irregularity.dip: {e}"))
            }
            Value::Object(_) => serde_json::from_value(v.clone())
                .map(Irregularity::Spectrum)
                .map_err(|e| format!("irregularity: {e}")),
            other => Err(format!(
                "irregularity: expected \"none\", a spectrum spec, {{\"profile_file\": ..}} or {{\"dip\": ..}}, got {other}"
            )),
        }
    }
}

impl From<Irregularity> for Value {
    fn from(i: Irregularity) -> Value {
        match i {
            Irregularity::None => Value::String("none".into()),
            Irregularity::Spectrum(spec) => serde_json::to_value(spec).expect("spec serialises"),
            Irregularity::ProfileFile(p) => serde_json::json!({"profile_file": p.to_string_lossy()}),
            Irregularity::Dip(d) => serde_json::json!({"dip": d}),
        }
    }
}

/// The car lengths of a train: one for every car, or one per car.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum CarLength {
    /// One length for every car, m.
    One(f64),
    /// One length per car, in train order, m.
    PerCar(Vec<f64>),
}

/// A train in a job (docs/model.md §12): the cars in order (the leading car first, each a full
/// vehicle parameter object once presets are expanded) and their lengths, coupler to coupler.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainSpec {
    /// The cars, the leading car first.
    pub cars: Vec<VehicleParams>,
    /// The length of each car, coupler to coupler, m (at least
    /// [`railsweep_model::train::min_car_length_m`]).
    pub car_length_m: CarLength,
}

impl TrainSpec {
    /// One length per car (a single number repeated).
    pub fn lengths(&self) -> Vec<f64> {
        match &self.car_length_m {
            CarLength::One(l) => vec![*l; self.cars.len()],
            CarLength::PerCar(v) => v.clone(),
        }
    }
}

/// A job's `vehicle`: one vehicle (a parameter object, as always) or `{"train": {...}}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "Value", into = "Value")]
pub enum VehicleSpec {
    /// One vehicle, as a parameter object.
    Single(VehicleParams),
    /// A train, written `{"train": {...}}`.
    Train(TrainSpec),
}

impl TryFrom<Value> for VehicleSpec {
    type Error = String;

    fn try_from(v: Value) -> Result<Self, String> {
        match &v {
            Value::Object(m) if m.contains_key("train") => {
                if m.len() != 1 {
                    return Err("vehicle: `train` takes an object {\"cars\": [...], \"car_length_m\": ...} and nothing beside it".into());
                }
                serde_json::from_value(m["train"].clone())
                    .map(VehicleSpec::Train)
                    .map_err(|e| format!("vehicle.train: {e}"))
            }
            _ => serde_json::from_value(v)
                .map(VehicleSpec::Single)
                .map_err(|e| e.to_string()),
        }
    }
}

impl From<VehicleSpec> for Value {
    fn from(v: VehicleSpec) -> Value {
        match v {
            VehicleSpec::Single(p) => serde_json::to_value(p).expect("params serialise"),
            VehicleSpec::Train(t) => serde_json::json!({"train": t}),
        }
    }
}

impl VehicleSpec {
    /// Every problem of the vehicle or train, fields relative to `vehicle`.
    pub fn problems(&self) -> railsweep_model::error::Problems {
        match self {
            VehicleSpec::Single(p) => p.problems(),
            VehicleSpec::Train(t) => Train::problems(
                &t.cars,
                &t.lengths(),
                matches!(t.car_length_m, CarLength::PerCar(_)),
            ),
        }
    }

    /// The model's train (one car for a single vehicle). Errors name the field.
    pub fn train(&self) -> Result<Train, railsweep_model::ModelError> {
        match self {
            VehicleSpec::Single(p) => Ok(Train::single(p.clone())),
            VehicleSpec::Train(t) => {
                let mut p = railsweep_model::error::Problems::default();
                p.extend_prefixed("vehicle", self.problems());
                p.into_result()?;
                Train::new(t.cars.clone(), t.lengths())
            }
        }
    }

    /// The leading car (the vehicle of a single-vehicle job).
    pub fn lead(&self) -> Option<&VehicleParams> {
        match self {
            VehicleSpec::Single(p) => Some(p),
            VehicleSpec::Train(t) => t.cars.first(),
        }
    }

    /// Number of cars.
    pub fn n_cars(&self) -> usize {
        match self {
            VehicleSpec::Single(_) => 1,
            VehicleSpec::Train(t) => t.cars.len(),
        }
    }
}

/// A job's `mesh`: how finely the track is discretised.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Mesh {
    /// Elements per fastener bay (docs/model.md §3; 4 is converged for forces and displacements).
    pub n_sub: usize,
}

impl Default for Mesh {
    fn default() -> Self {
        Mesh { n_sub: 4 }
    }
}

/// A job's `layout`: the track length, where the vehicle starts and where the run stops
/// (docs/jobs.md "Run layout").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Layout {
    /// Track length; unset: [`RunLayout::DEFAULT_TRACK_LENGTH_M`] with a spectrum or none, the
    /// profile's span with a profile file. Rounded down to whole periods (one slab for unit
    /// slabs, one bay otherwise).
    pub track_length_m: Option<f64>,
    /// Rear wheelset position at t = 0.
    pub rear_wheel_start_m: f64,
    /// Raised-cosine lead-in of the irregularity, from the front wheel's start.
    pub lead_in_m: f64,
    /// The run stops when the front wheel is this far from the track end.
    pub end_margin_m: f64,
    /// The solved mesh: the whole track, or a moving window (docs/model.md §7, "Moving
    /// window"). Left out of the canonical job when it is the default, `auto`.
    #[serde(skip_serializing_if = "WindowSetting::is_auto")]
    pub window: WindowSetting,
}

impl Default for Layout {
    fn default() -> Self {
        Layout {
            track_length_m: None,
            rear_wheel_start_m: RunLayout::DEFAULT.rear_wheel_start_m,
            lead_in_m: RunLayout::DEFAULT.lead_in_m,
            end_margin_m: RunLayout::DEFAULT.end_margin_m,
            window: WindowSetting::Auto,
        }
    }
}

/// Track kept ahead of the first wheel by a moving window unless the job says otherwise, m
/// (docs/model.md §7, "Moving window"): the shortest, in steps of 20 m with 160 m behind, at
/// which every summary column of the standard job (on 600 m and 800 m tracks), of the 8-car
/// train, of a 2 km profile and of that profile with a CA void or a subgrade stiffness step
/// stays within 0.1 % of the whole track, and of the whole track made long enough for its own
/// ends not to matter. With 240 m the step's unfiltered mid-span base acceleration is 1.0e-3
/// off (VALIDATION.md §7 has the figures for each margin).
pub const WINDOW_AHEAD_M: f64 = 260.0;

/// Track kept behind the last wheel by a moving window unless the job says otherwise, m (at
/// least the wheel's start, `layout.rear_wheel_start_m`; see [`WINDOW_AHEAD_M`]).
pub const WINDOW_BEHIND_M: f64 = 160.0;

/// `auto` solves a moving window on uniform tracks at least this long, the whole track below
/// (docs/model.md §7). The standard 200 m jobs stay on the whole track, bit for bit.
pub const AUTO_WINDOW_MIN_TRACK_LENGTH_M: f64 = 400.0;

/// `layout.window`: `"full"`, `"auto"` or `{"behind_m": B, "ahead_m": A}` (both optional).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum WindowSetting {
    /// A window on tracks of at least [`AUTO_WINDOW_MIN_TRACK_LENGTH_M`], with the default
    /// margins; the whole track otherwise, and with a pad scatter or, with defects, under
    /// method zhai (crate::job::window::margins).
    #[default]
    Auto,
    /// The whole track.
    Full,
    /// A window with these margins (unset: [`WINDOW_BEHIND_M`] behind the last wheel,
    /// [`WINDOW_AHEAD_M`] ahead of the first).
    Margins {
        /// Track kept behind the last wheel, m (≥ 0).
        behind_m: Option<f64>,
        /// Track kept ahead of the first wheel, m (≥ 0).
        ahead_m: Option<f64>,
    },
}

impl WindowSetting {
    /// Whether the setting is the default, [`WindowSetting::Auto`] (left out of canonical jobs).
    pub fn is_auto(&self) -> bool {
        *self == WindowSetting::Auto
    }
}

const WINDOW_ALLOWED: &str =
    "allowed \"full\", \"auto\" or {\"behind_m\": metres >= 0, \"ahead_m\": metres >= 0} (either optional)";

impl Serialize for WindowSetting {
    fn serialize<S: serde::Serializer>(&self, ser: S) -> Result<S::Ok, S::Error> {
        match self {
            WindowSetting::Auto => ser.serialize_str("auto"),
            WindowSetting::Full => ser.serialize_str("full"),
            WindowSetting::Margins { behind_m, ahead_m } => {
                let mut m = Map::new();
                if let Some(b) = behind_m {
                    m.insert("behind_m".into(), Value::from(*b));
                }
                if let Some(a) = ahead_m {
                    m.insert("ahead_m".into(), Value::from(*a));
                }
                Value::Object(m).serialize(ser)
            }
        }
    }
}

impl<'de> Deserialize<'de> for WindowSetting {
    fn deserialize<D: serde::Deserializer<'de>>(de: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        let v = Value::deserialize(de)?;
        let bad = |v: &Value| D::Error::custom(format!("layout.window = {v}: {WINDOW_ALLOWED}"));
        match &v {
            Value::String(s) if s == "full" => Ok(WindowSetting::Full),
            Value::String(s) if s == "auto" => Ok(WindowSetting::Auto),
            Value::Object(m) => {
                let margin = |key: &str| -> Result<Option<f64>, D::Error> {
                    match m.get(key) {
                        None => Ok(None),
                        Some(x) => match x.as_f64() {
                            Some(f) if f.is_finite() && f >= 0.0 => Ok(Some(f)),
                            _ => Err(D::Error::custom(format!(
                                "layout.window.{key} = {x}: allowed a distance >= 0 m"
                            ))),
                        },
                    }
                };
                if let Some(k) = m.keys().find(|k| *k != "behind_m" && *k != "ahead_m") {
                    return Err(D::Error::custom(format!(
                        "layout.window.{k}: unknown field; {WINDOW_ALLOWED}"
                    )));
                }
                Ok(WindowSetting::Margins {
                    behind_m: margin("behind_m")?,
                    ahead_m: margin("ahead_m")?,
                })
            }
            other => Err(bad(other)),
        }
    }
}

/// A job's `output`: what the history holds beyond the summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Output {
    /// Keep every n-th step in the history.
    pub history_stride: usize,
    /// Cut-off of the zero-phase 4th-order Butterworth low-pass applied to the accelerations
    /// for the `*_acc_lp_max_ms2` peaks (docs/model.md §7).
    pub acc_lowpass_hz: f64,
    /// A train's history also holds the contact force of every wheel of the cars behind the
    /// leading one (`car2_contact_force_w1_kn` …; docs/model.md §12). Off by default: the
    /// history keeps the leading car's channels. Written only when on.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub history_every_wheel: bool,
}

impl Default for Output {
    fn default() -> Self {
        Output {
            history_stride: 10,
            acc_lowpass_hz: 500.0,
            history_every_wheel: false,
        }
    }
}

fn default_dt() -> f64 {
    1e-4
}

/// The name of an observation section (docs/vibration.md §15). The names are a fixed
/// vocabulary so that the summary schema is the same for every job of a sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SectionName {
    /// The fastener nearest mid-track (the first section; its columns and history
    /// channels carry no prefix).
    Fastener,
    /// The mid-point between that fastener and the next one.
    Midspan,
    /// The slab joint nearest mid-track (unit slabs).
    SlabEnd,
    /// The middle of the slab holding mid-track (unit slabs).
    SlabMid,
}

impl SectionName {
    /// Every name, in output order.
    pub const ALL: [SectionName; 4] = [
        SectionName::Fastener,
        SectionName::Midspan,
        SectionName::SlabEnd,
        SectionName::SlabMid,
    ];

    /// The name as jobs, columns and spectra files spell it.
    pub fn as_str(self) -> &'static str {
        match self {
            SectionName::Fastener => "fastener",
            SectionName::Midspan => "midspan",
            SectionName::SlabEnd => "slab_end",
            SectionName::SlabMid => "slab_mid",
        }
    }

    /// The prefix of its summary columns: none for the fastener, whose columns keep the plain
    /// names (`rail_acc_max_ms2`) that every job has.
    pub fn prefix(self) -> &'static str {
        match self {
            SectionName::Fastener => "",
            SectionName::Midspan => "midspan_",
            SectionName::SlabEnd => "slab_end_",
            SectionName::SlabMid => "slab_mid_",
        }
    }
}

/// One observation section: a name and, optionally, its position (snapped to the nearest mesh
/// station); `x_m` unset places it by its name near mid-track.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SectionSpec {
    /// Which section this is (each name at most once per job).
    pub name: SectionName,
    /// Its position along the track, m (snapped to the nearest mesh station); unset: placed by its
    /// name near mid-track.
    #[serde(default)]
    pub x_m: Option<f64>,
}

/// Which samples the band levels and the PSD of a section analyse.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum LevelRecord {
    /// Centred on the time the car-body centre passes the section, as long as fits inside the
    /// evaluation window (the same length for every section).
    #[default]
    Passage,
    /// The whole evaluation window.
    Window,
}

/// Positions on the car-body floor for ride comfort, m from the car-body centre, positive
/// forward; unset: above the bogie centres (`± half_bogie_distance_m`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FloorPoints {
    /// The front floor point, m forward of the car-body centre; unset: `+half_bogie_distance_m`.
    pub front_m: Option<f64>,
    /// The centre floor point, m forward of the car-body centre (default 0).
    pub centre_m: f64,
    /// The rear floor point, m from the car-body centre (negative is rearward); unset:
    /// `−half_bogie_distance_m`.
    pub rear_m: Option<f64>,
}

impl Default for FloorPoints {
    fn default() -> Self {
        FloorPoints {
            front_m: None,
            centre_m: 0.0,
            rear_m: None,
        }
    }
}

/// Vibration levels, ride comfort and running safety of a job (docs/vibration.md §15).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VibrationSettings {
    /// Reference `a0` of the levels, m/s² (ISO 1683: 1e-6; older practice 1e-5).
    pub reference_m_s2: f64,
    /// Observation sections; unset: fastener and midspan, plus slab_end and slab_mid on unit
    /// slabs.
    pub sections: Option<Vec<SectionSpec>>,
    /// The record of the band levels and PSDs.
    pub record: LevelRecord,
    /// Highest one-third-octave band (nominal Hz); unset: the top of the converged range
    /// (docs/vibration.md §16).
    pub highest_band_hz: Option<f64>,
    /// Ride-comfort positions on the car-body floor.
    pub floor_points: FloorPoints,
    /// Sperling window, s (GB/T 5599-2019: 5 s; older practice 18–20 s).
    pub sperling_window_s: f64,
    /// The limit set of the running-safety check (`gb_t_5599`, `en_14363`, `fra_49cfr213`).
    pub limit_set: String,
}

impl Default for VibrationSettings {
    fn default() -> Self {
        VibrationSettings {
            reference_m_s2: railsweep_model::vibration::ISO_1683_REFERENCE_M_S2,
            sections: None,
            record: LevelRecord::default(),
            highest_band_hz: None,
            floor_points: FloorPoints::default(),
            sperling_window_s: 5.0,
            limit_set: "gb_t_5599".into(),
        }
    }
}

/// A fully resolved, typed job (SI inside, except `speed_kmh`, which is converted once).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JobSpec {
    /// The vehicle or train, with every parameter (presets expanded).
    pub vehicle: VehicleSpec,
    /// The track, with every parameter (presets expanded): one structure, or segments along x
    /// (crate::job::track_spec).
    pub track: crate::job::track_spec::TrackSpec,
    /// The wheel–rail contact law (default: Hertz with the worn-tread constant).
    #[serde(default)]
    pub contact: ContactKind,
    /// The running speed, km/h (the one non-SI field: jobs and outputs state speeds in km/h).
    pub speed_kmh: f64,
    /// The rail-surface excitation (default: none).
    #[serde(default)]
    pub irregularity: Irregularity,
    /// Seed of the irregularity realisation.
    #[serde(default)]
    pub seed: u64,
    /// The time step, s (default 1e-4).
    #[serde(default = "default_dt")]
    pub dt_s: f64,
    /// The integration method (default: Newmark).
    #[serde(default)]
    pub method: Method,
    /// The track discretisation.
    #[serde(default)]
    pub mesh: Mesh,
    /// The run layout: track length, start, lead-in, end margin, window.
    #[serde(default)]
    pub layout: Layout,
    /// What the history holds.
    #[serde(default)]
    pub output: Output,
    /// The vibration, comfort and safety analysis.
    #[serde(default)]
    pub vibration: VibrationSettings,
    /// Out-of-round wheels (docs/model.md §13); left out of the canonical job when empty.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub wheels: Vec<crate::job::wheel_spec::WheelSpec>,
}

impl JobSpec {
    /// The running speed, m/s (`speed_kmh / 3.6`).
    pub fn speed_m_per_s(&self) -> f64 {
        self.speed_kmh / 3.6
    }
}

/// A complete job with every field, used to list valid paths.
pub fn template_job() -> JobSpec {
    JobSpec {
        vehicle: VehicleSpec::Single(presets::crh380a()),
        track: presets::crts2().into(),
        contact: ContactKind::default(),
        speed_kmh: 300.0,
        irregularity: Irregularity::None,
        seed: 0,
        dt_s: default_dt(),
        method: Method::default(),
        mesh: Mesh::default(),
        layout: Layout::default(),
        output: Output::default(),
        vibration: VibrationSettings::default(),
        wheels: Vec::new(),
    }
}

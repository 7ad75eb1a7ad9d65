//! A job's `track`: one structure, or segments along x (docs/model.md §3, "Segments and
//! transitions").
//!
//! In JSON a uniform track is a preset name, a full parameter object or `{"preset": …, …}`;
//! a track of segments is `{"segments": [{"start_m": 0, "track": "crts1"}, {"start_m":
//! 120.768, "track": "crts2"}], "defects": […]}`, each segment's `track` in any of the three
//! uniform forms (expanded into the full object in the canonical job, so that
//! `track.segments[1].start_m` and `track.segments[1].track.subgrade.k30_n_per_m3` are sweep
//! paths).

use railsweep_model::error::Problems;
use railsweep_model::params::TrackParams;
use railsweep_model::track::{defects, segments, Defect, Segment, Track};
use railsweep_model::ModelError;
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// A job's track: one structure along the whole track, or segments.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum TrackSpec {
    /// One structure (with its defects).
    Uniform(TrackParams),
    /// Segments along x, with the defects of the whole track.
    Segmented(SegmentedTrack),
}

/// Segments along x and the defects of the whole track (in track coordinates).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SegmentedTrack {
    /// The segments in order along x, the first at 0 (docs/model.md §3).
    pub segments: Vec<Segment>,
    /// The defects of the whole track, in track coordinates.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub defects: Vec<Defect>,
}

impl<'de> Deserialize<'de> for TrackSpec {
    /// An object with `segments` is a [`SegmentedTrack`], any other a [`TrackParams`]; each
    /// with its own errors (an unknown field is named, as for every other object of a job).
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = Value::deserialize(d)?;
        let segmented = v.get("segments").is_some();
        let r = if segmented {
            serde_json::from_value(v).map(TrackSpec::Segmented)
        } else {
            serde_json::from_value(v).map(TrackSpec::Uniform)
        };
        r.map_err(serde::de::Error::custom)
    }
}

impl From<TrackParams> for TrackSpec {
    fn from(p: TrackParams) -> Self {
        TrackSpec::Uniform(p)
    }
}

impl TrackSpec {
    /// The problems that do not depend on the track's length (fields without the `track.`
    /// prefix).
    pub fn problems(&self) -> Problems {
        match self {
            TrackSpec::Uniform(p) => p.problems(),
            TrackSpec::Segmented(s) => {
                let mut p = segments::problems(&s.segments);
                p.0.extend(defects::problems(&s.defects).0);
                p
            }
        }
    }

    /// The defects of the whole track.
    pub fn defects(&self) -> &[Defect] {
        match self {
            TrackSpec::Uniform(p) => &p.defects,
            TrackSpec::Segmented(s) => &s.defects,
        }
    }

    /// The structure of the first segment (the whole track's when uniform).
    pub fn first(&self) -> &TrackParams {
        match self {
            TrackSpec::Uniform(p) => p,
            TrackSpec::Segmented(s) => &s.segments[0].track,
        }
    }

    /// Whether a moving window can ride over this track (docs/model.md §7, "Defects and
    /// segments"): no pad scatter (it changes every fastener). Segments of one mesh and of
    /// different meshes both ride.
    pub fn rides_in_a_window(&self) -> bool {
        !self
            .defects()
            .iter()
            .any(|d| matches!(d, Defect::PadScatter { .. }))
    }

    /// The longest track period of its segments (the whole track's when uniform), m.
    pub fn longest_period_m(&self) -> f64 {
        match self {
            TrackSpec::Uniform(p) => p.period_m(),
            TrackSpec::Segmented(s) => s.segments.iter().map(|g| g.track.period_m()).fold(0.0, f64::max),
        }
    }

    /// Whether the track has segments.
    pub fn is_segmented(&self) -> bool {
        matches!(self, TrackSpec::Segmented(_))
    }

    /// The largest fastener spacing of any segment, m: it sets the lowest mesh line
    /// `n_sub·V/l_s` (docs/vibration.md §16).
    pub fn max_fastener_spacing_m(&self) -> f64 {
        match self {
            TrackSpec::Uniform(p) => p.fastener_spacing_m,
            TrackSpec::Segmented(s) => s
                .segments
                .iter()
                .map(|g| g.track.fastener_spacing_m)
                .fold(f64::NEG_INFINITY, f64::max),
        }
    }

    /// The track length for a wanted length: rounded down to whole periods of the structure
    /// (of the last segment, from its start); `Err` with what is allowed when no period fits.
    pub fn whole_length_m(&self, wanted: f64) -> Result<f64, String> {
        match self {
            TrackSpec::Uniform(p) => {
                let period = p.period_m();
                // Whole periods; the 1e-9 keeps an exact multiple from rounding down a period.
                let n = (wanted / period + 1e-9).floor();
                if n < 1.0 {
                    return Err(format!("allowed at least one track period ({period} m)"));
                }
                Ok(n * period)
            }
            TrackSpec::Segmented(s) => segments::whole_length_m(&s.segments, wanted).ok_or_else(|| {
                let k = s.segments.len() - 1;
                format!(
                    "allowed at least one period ({} m) of the last segment after its start (track.segments[{k}].start_m = {} m)",
                    s.segments[k].track.period_m(),
                    s.segments[k].start_m
                )
            }),
        }
    }

    /// The problems of the defects' and segments' positions on a track of `length_m`.
    pub fn position_problems(&self, length_m: f64) -> Problems {
        match self {
            TrackSpec::Uniform(p) => {
                let n = (length_m / p.fastener_spacing_m).round() as usize;
                defects::position_problems(&p.defects, length_m, n)
            }
            // The model names them when it builds the track (whose fastener count it knows).
            TrackSpec::Segmented(s) => segments::length_problems(&s.segments, length_m),
        }
    }

    /// Builds the track of `length_m` with `n_sub` elements a bay; `seed` draws a pad scatter.
    pub fn build(&self, n_sub: usize, length_m: f64, seed: Option<u64>) -> Result<Track, ModelError> {
        match (self, seed) {
            (TrackSpec::Uniform(p), Some(seed)) => Track::new_seeded(p, n_sub, length_m, seed),
            (TrackSpec::Uniform(p), None) => Track::new(p, n_sub, length_m),
            (TrackSpec::Segmented(s), seed) => {
                Track::new_segmented(&s.segments, &s.defects, n_sub, length_m, seed.unwrap_or(0))
            }
        }
    }
}

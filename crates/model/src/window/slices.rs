//! The moving window over segments whose meshes differ (docs/model.md §7, "Segments of
//! different meshes"): CRTS I unit slabs onto CRTS II, say, whose fastener spacings and slabs
//! differ, so the stations do not repeat with one period and a jump is no longer the same map
//! of DOFs everywhere.
//!
//! The window after `k` jumps is the stretch `[X₀(k), X₁(k)]` of the whole track, both ends on
//! period boundaries of the segments they lie in: `X₀` runs through the period boundaries of
//! the track, each the first at least the track's longest period `P_max` beyond the one before
//! (a CRTS I slab of 5.032 m: every slab joint there, every eighth fastener bay of CRTS II), and
//! `X₁(k)` is the first boundary at least `b + l_v + a` beyond `X₀(k + 1)`, which keeps the
//! margins `b` behind the last wheel and `a` ahead of the first until the next jump, as the `n`
//! periods of a uniform track do. While a boundary between meshes is inside the window every
//! jump rebuilds the matrices and refactorises the whole effective matrix (the rows beyond the
//! boundary move through the numbering); jumping by `P_max` rather than by every period does
//! that 8 times less often on CRTS II, for a window longer by less than `P_max`. Positions
//! inside the stretch are sums of whole periods from its start, so two stretches inside one
//! segment, of one number of periods, are the same track to the last bit, and their matrices
//! are reused without a refactorisation.
//!
//! The stretch is a track of its own (its first and last stations free ends), numbered station
//! by station as the whole track is: every other station holds the DOFs of the whole track's
//! station at its position, at a fixed offset (`dof_offset`). Its number of DOFs varies with `k`
//! (a CRTS I metre holds more DOFs than a CRTS II metre), so the solved system has the largest,
//! `n_dof_max`, and the DOFs beyond a stretch are idle: decoupled, unit mass and stiffness, at
//! rest.

use crate::error::ModelError;
use crate::track::{Segment, StationLayout, Track};

/// A period boundary of the whole track: `period` whole periods from the start of segment
/// `segment` (`period` up to the segment's number of periods: its end).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Boundary {
    /// Index of the segment.
    pub segment: usize,
    /// Whole periods from the segment's start.
    pub period: usize,
}

/// What a window over segments of different meshes is after each of its jumps `k`
/// (`0..=max_jumps`), and how its DOFs relate to the whole track's.
#[derive(Debug, Clone, PartialEq)]
pub struct Slices {
    /// The window's start after `k` jumps, `X₀(k)`, m (absolute, increasing).
    pub start_m: Vec<f64>,
    /// The boundaries the window starts and ends on after `k` jumps.
    pub from: Vec<Boundary>,
    /// The boundary the window ends on after `k` jumps.
    pub to: Vec<Boundary>,
    /// Track DOF `l` of the window after `k` jumps holds the whole track's track DOF
    /// `l + dof_offset[k]`, at every station but the window's first and last.
    pub dof_offset: Vec<usize>,
    /// Track DOFs of the window's stretch after `k` jumps (the rest, up to `n_dof_max`, idle).
    pub n_dof: Vec<usize>,
    /// Length of the window after `k` jumps, m.
    pub length_m: Vec<f64>,
    /// The window's track DOFs read as the whole track's values after `k` jumps (between the
    /// absorbing layers; crate::window::WindowMap::local_dof).
    pub clean: Vec<(usize, usize)>,
    /// The largest stretch's track DOFs: the order of the window's track part.
    pub n_dof_max: usize,
    /// The largest half-bandwidth of any stretch's matrices.
    pub kd_max: usize,
}

/// The structure of the whole track's segments: start, end, period, number of periods.
fn periods(geometry: &Track) -> Vec<(f64, f64, f64, usize)> {
    geometry
        .segments()
        .iter()
        .map(|s| {
            let p = s.params.period_m();
            (
                s.start_m,
                s.end_m,
                p,
                ((s.end_m - s.start_m) / p).round() as usize,
            )
        })
        .collect()
}

/// Absolute position of boundary `b`.
fn position(segs: &[(f64, f64, f64, usize)], b: Boundary) -> f64 {
    let (start, end, p, n) = segs[b.segment];
    if b.period == n {
        end
    } else {
        start + b.period as f64 * p
    }
}

/// What the stretch between two boundaries is made of, in its own positions.
#[derive(Debug, Clone, PartialEq)]
pub struct Stretch {
    /// Its segments (without defects), the first at 0.
    pub segments: Vec<Segment>,
    /// Its length, m.
    pub length_m: f64,
    /// The whole track's index of its first fastener, and its number of fasteners.
    pub first_fastener: usize,
    /// Its number of fasteners.
    pub n_fasteners: usize,
}

/// The stretch of `geometry` from `from` to `to`: each segment's share in whole periods,
/// its start the sum of the periods before it (so equal stretches are equal bit for bit).
pub(crate) fn stretch(geometry: &Track, from: Boundary, to: Boundary) -> Stretch {
    let segs = periods(geometry);
    let mut segments = Vec::new();
    let mut at = 0.0;
    let mut n_fasteners = 0;
    for (i, s) in geometry
        .segments()
        .iter()
        .enumerate()
        .take(to.segment + 1)
        .skip(from.segment)
    {
        let first = if i == from.segment { from.period } else { 0 };
        let last = if i == to.segment { to.period } else { segs[i].3 };
        let mut track = s.params.clone();
        track.defects.clear();
        segments.push(Segment { start_m: at, track });
        at += (last - first) as f64 * segs[i].2;
        n_fasteners += (last - first) * per_period(geometry, i);
    }
    let fpp = per_period(geometry, from.segment);
    Stretch {
        segments,
        length_m: at,
        first_fastener: geometry.segments()[from.segment].first_fastener + from.period * fpp,
        n_fasteners,
    }
}

/// Fasteners per period of segment `i`.
fn per_period(geometry: &Track, i: usize) -> usize {
    let s = &geometry.segments()[i];
    let n = ((s.end_m - s.start_m) / s.params.period_m()).round() as usize;
    s.n_fasteners / n.max(1)
}

/// The stations and DOFs of a stretch ([`Track::layout_of`]).
pub(crate) fn layout(geometry: &Track, s: &Stretch) -> StationLayout {
    Track::layout_of(&s.segments, geometry.n_sub(), s.length_m)
}

/// Tolerance of a station's position matched between two meshes of one track, m: the meshes
/// place a station at the same sum of whole periods and sub-elements from different origins,
/// which agree to rounding (1e-12 m on a 10 km track); the closest two stations are apart by
/// at least half an element (over 1 cm).
pub const POSITION_TOL_M: f64 = 1e-7;

impl Slices {
    /// The window over `geometry` that keeps `behind_m` behind the last wheel (at least its
    /// start) and `span_m` (the wheelbase and the margin ahead) beyond it, with absorbing
    /// layers of `absorber_rear_m` and `absorber_front_m` at its ends.
    ///
    /// # Errors
    /// A window not shorter than the track; a stretch whose mesh does not match the whole
    /// track's (a bug, reported rather than run).
    pub fn new(
        geometry: &Track,
        behind_m: f64,
        span_m: f64,
        absorber_rear_m: f64,
        absorber_front_m: f64,
    ) -> Result<Slices, ModelError> {
        let segs = periods(geometry);
        // The window jumps by at least the longest period (module docs).
        let longest = segs.iter().map(|s| s.2).fold(0.0, f64::max);
        let mut starts: Vec<Boundary> = Vec::new();
        for (i, s) in segs.iter().enumerate() {
            for j in 0..s.3 {
                let b = Boundary {
                    segment: i,
                    period: j,
                };
                let far = starts
                    .last()
                    .is_none_or(|&l| position(&segs, b) - position(&segs, l) >= longest * (1.0 - 1e-9));
                if far {
                    starts.push(b);
                }
            }
        }
        let ends: Vec<Boundary> = segs
            .iter()
            .enumerate()
            .flat_map(|(i, s)| {
                (1..=s.3).map(move |j| Boundary {
                    segment: i,
                    period: j,
                })
            })
            .collect();
        let end_x: Vec<f64> = ends.iter().map(|&b| position(&segs, b)).collect();
        let length = geometry.length_m();
        let too_long = || {
            ModelError::field(
                "layout.window",
                format!("{:.3} m", behind_m + span_m),
                format!("a window shorter than the {length:.3} m track (or \"full\")"),
            )
        };
        let mut out = Slices {
            start_m: Vec::new(),
            from: Vec::new(),
            to: Vec::new(),
            dof_offset: Vec::new(),
            n_dof: Vec::new(),
            length_m: Vec::new(),
            clean: Vec::new(),
            n_dof_max: 0,
            kd_max: 0,
        };
        let last_end = *ends.last().expect("a track has a period");
        for (k, &from) in starts.iter().enumerate() {
            // The window until the next jump must reach `b + span` beyond the next start.
            let need = starts
                .get(k + 1)
                .map_or(length, |&b| position(&segs, b) + behind_m + span_m);
            let i = end_x.partition_point(|&x| x < need * (1.0 - 1e-12) - 1e-9);
            let to = ends.get(i).copied().unwrap_or(last_end);
            out.start_m.push(position(&segs, from));
            out.from.push(from);
            out.to.push(to);
            if to == last_end {
                break;
            }
        }
        if out.from.len() < 2 {
            return Err(too_long());
        }
        let whole_x = geometry.stations_x();
        for k in 0..out.from.len() {
            let s = stretch(geometry, out.from[k], out.to[k]);
            let lay = layout(geometry, &s);
            let x0 = out.start_m[k];
            // The whole track's station at window station 1, and the offset of their DOFs.
            let n_st = lay.stations_x.len();
            let find = |x: f64| {
                let i = whole_x.partition_point(|&w| w < x - POSITION_TOL_M);
                (i < whole_x.len() && (whole_x[i] - x).abs() <= POSITION_TOL_M).then_some(i)
            };
            let mismatch = || {
                ModelError::field(
                    "layout.window",
                    format!("a window from {x0:.3} m"),
                    "\"full\": the window's mesh does not match the whole track's there",
                )
            };
            let first = find(x0 + lay.stations_x[1]).ok_or_else(mismatch)?;
            let offset = geometry
                .station_dofs(first)
                .rail_w
                .checked_sub(lay.station_dofs[1].rail_w)
                .ok_or_else(mismatch)?;
            for m in 1..n_st - 1 {
                let w = first + m - 1;
                let same = w < whole_x.len()
                    && (whole_x[w] - (x0 + lay.stations_x[m])).abs() <= POSITION_TOL_M
                    && geometry.station_dofs(w) == shifted(lay.station_dofs[m], offset);
                if !same {
                    return Err(mismatch());
                }
            }
            let len = s.length_m;
            let first_at = |pred: &dyn Fn(f64) -> bool| {
                (0..n_st)
                    .find(|&m| pred(lay.stations_x[m]))
                    .map_or(lay.n_dof, |m| lay.station_dofs[m].rail_w)
            };
            let size = |m: usize| {
                if lay.station_dofs[m].slab_right_w.is_some() {
                    8
                } else {
                    6
                }
            };
            let clean_first = first_at(&|x| x >= absorber_rear_m).max(size(0));
            let clean_end = first_at(&|x| x > len - absorber_front_m).min(lay.n_dof - size(n_st - 1));
            out.dof_offset.push(offset);
            out.n_dof.push(lay.n_dof);
            out.length_m.push(len);
            out.clean.push((clean_first, clean_end));
            out.n_dof_max = out.n_dof_max.max(lay.n_dof);
            out.kd_max = out.kd_max.max(lay.kd);
        }
        Ok(out)
    }

    /// The number of jumps the window makes (`k_max`).
    pub fn max_jumps(&self) -> usize {
        self.start_m.len() - 1
    }

    /// The number of jumps when the last wheel's rear margin starts at `x` (`x_last − b`).
    #[inline]
    pub fn jumps_at(&self, x: f64) -> usize {
        self.start_m.partition_point(|&s| s <= x).saturating_sub(1)
    }
}

/// `d` with every DOF moved on by `offset`.
fn shifted(d: crate::track::StationDofs, offset: usize) -> crate::track::StationDofs {
    crate::track::StationDofs {
        rail_w: d.rail_w + offset,
        rail_theta: d.rail_theta + offset,
        slab_w: d.slab_w + offset,
        slab_theta: d.slab_theta + offset,
        slab_right_w: d.slab_right_w.map(|v| v + offset),
        slab_right_theta: d.slab_right_theta.map(|v| v + offset),
        base_w: d.base_w + offset,
        base_theta: d.base_theta + offset,
    }
}

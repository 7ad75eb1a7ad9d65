//! Slab track: composite track elements, mesh and banded assembly (docs/model.md §3).
//!
//! [`Track`] is the half-width track model (one rail, half the slab and half the base) built
//! from validated [`TrackParams`]: three Euler–Bernoulli beams stacked on each other — rail,
//! slab, base — joined by discrete rail pads (`K_p`, `C_p` at every fastener), a continuous CA
//! mortar layer between slab and base, and a continuous subgrade under the base. All beam ends
//! are free. Its products are the banded symmetric track matrices `M_T`, `C_T`, `K_T`
//! ([`SymBand`], never dense) and the maps from positions to DOFs that the contact, the
//! responses and the coupled system need.
//!
//! # Units and signs
//! SI throughout. `x` runs along the track from `0` to `L`; deflections `w` are **positive
//! downward** (the `z` of docs/model.md §1) and rotations are `θ = ∂w/∂x` (so a positive `θ` means
//! the beam descends towards +x). Forces on the track DOFs are positive downward.
//!
//! # Mesh
//! Fastener `i` sits at `x = (i + ½) l_s`; `L` is a whole number of track periods
//! ([`TrackParams::period_m`]: one slab for unit slabs, one bay for a connected slab), so the
//! ends and the unit-slab joints lie midway between fasteners. The stations are the union of the
//! fastener sub-grid (every `l_e = l_s / n_sub` from each fastener), the ends and the joints; for
//! odd `n_sub` the elements beside the ends and joints are half as long.
//!
//! # DOF layout
//! Stations are numbered along x and the DOFs of a station are numbered together, consecutively
//! after those of the station before it. Offsets from the station's first DOF:
//!
//! | DOF | ordinary station (6 DOFs) | unit-slab joint (8 DOFs) |
//! | --- | --- | --- |
//! | rail `w`, `θ` | 0, 1 | 0, 1 |
//! | slab `w`, `θ` | 2, 3 | 2, 3: the end of the slab to the **left** |
//! | right slab `w`, `θ` | — | 4, 5: the start of the slab to the **right** |
//! | base `w`, `θ` | 4, 5 | 6, 7 |
//!
//! ([`Track::station_dofs`] gives the numbers.) The two slab nodes of a joint are not connected
//! to each other: every unit slab is a free–free beam one period long. The track ends are not
//! joints. Rail pads join rail `w` and slab `w` of fastener stations (never joints); the CA
//! mortar joins slab and base along every element; the subgrade holds the base. Elements couple
//! only neighbouring stations, so the matrices are banded; the half-bandwidth is computed from
//! the numbering and the connectivity (9 for a connected slab, 11 with joints; `M_T` alone
//! occupies 7 / 9). Track DOFs are `0..n_dof`; a coupled system may append others after them.
//!
//! # Element blocks
//! [`elements`] holds the 4×4 Hermite beam stiffness and consistent mass, the layer blocks
//! `H = k l/420 · (mass pattern)` and the shape functions [`hermite`], [`hermite_dx`],
//! [`hermite_dx2`] (also used for the wheel/rail contact through [`Track::rail_point`]).
//!
//! ```
//! use railsweep_model::{presets, track::Track};
//! let t = Track::new(&presets::crts2(), 4, 65.0).unwrap();
//! assert_eq!(t.n_fasteners(), 100);
//! let p = t.rail_point(t.fastener_x(50)).unwrap();
//! assert!((p.n.iter().step_by(2).sum::<f64>() - 1.0).abs() < 1e-12);
//! ```

mod assembly;
pub mod defects;
pub mod elements;
mod mesh;
pub mod segments;

use railsweep_integrator::SymBand;

use crate::error::{ModelError, Problems};
use crate::params::{HalfSection, SlabKind, TrackParams};

pub use defects::{Defect, ResolvedDefects};
pub use elements::{hermite, hermite_dx, hermite_dx2};
pub use segments::{Segment, TrackSegment, MAX_SEGMENTS};

/// Largest accepted number of elements per fastener bay.
pub const MAX_N_SUB: usize = 64;

/// Largest accepted mesh, in DOFs (the three band matrices take ~290 bytes a DOF: ~1.2 GB).
pub const MAX_DOFS: usize = 4_000_000;

/// Fasteners per unit slab, `None` for a connected slab (whose mesh has no joints).
fn fasteners_per_slab(params: &TrackParams) -> Option<usize> {
    match params.slab.kind {
        SlabKind::Unit => Some(params.slab.fasteners_per_slab as usize),
        SlabKind::Connected => None,
    }
}

/// The stations of a track and their DOFs, without its matrices ([`Track::layout_of`]).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct StationLayout {
    /// Position of every station, m from the track's start.
    pub stations_x: Vec<f64>,
    /// The DOFs of every station.
    pub station_dofs: Vec<StationDofs>,
    /// Number of DOFs.
    pub n_dof: usize,
    /// Half-bandwidth of the matrices the track assembles.
    pub kd: usize,
}

/// The DOF numbers of one station (see the module docs for the layout).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StationDofs {
    /// Rail deflection `w_r`, m.
    pub rail_w: usize,
    /// Rail rotation `θ_r`, rad.
    pub rail_theta: usize,
    /// The slab node of the station; at a unit-slab joint, the end of the slab to the left.
    pub slab_w: usize,
    /// Slab rotation of the slab node, rad.
    pub slab_theta: usize,
    /// At a unit-slab joint only: the start of the slab to the right.
    pub slab_right_w: Option<usize>,
    /// At a unit-slab joint only: the rotation of the start of the slab to the right.
    pub slab_right_theta: Option<usize>,
    /// Base deflection `w_b`, m.
    pub base_w: usize,
    /// Base rotation `θ_b`, rad.
    pub base_theta: usize,
}

/// The rail element under a point and its Hermite weights: `w_r(x) = Σ n[i] · u[dofs[i]]`,
/// `w_r′(x) = Σ dn_dx[i] · u[dofs[i]]`, `w_r″(x) = Σ d2n_dx2[i] · u[dofs[i]]`. A consistent
/// nodal load of a point force `P` at x is `P · n[i]` on `dofs[i]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RailPoint {
    /// `[w₁, θ₁, w₂, θ₂]` of the rail element's left and right stations.
    pub dofs: [usize; 4],
    /// Hermite shape functions at the point (weights of `w_r`).
    pub n: [f64; 4],
    /// Their first derivatives (weights of `w_r′`), 1/m.
    pub dn_dx: [f64; 4],
    /// Their second derivatives (weights of `w_r″`), 1/m².
    pub d2n_dx2: [f64; 4],
}

/// The half-width slab track model: mesh, DOF numbering and banded `M_T`, `C_T`, `K_T`.
#[derive(Debug, Clone)]
pub struct Track {
    params: TrackParams,
    section: HalfSection,
    /// One segment on a uniform track; docs/model.md §3, "Segments and transitions".
    segments: Vec<TrackSegment>,
    /// The segment of each fastener.
    fastener_segment: Vec<usize>,
    n_sub: usize,
    length_m: f64,
    mesh: mesh::Mesh,
    defects: ResolvedDefects,
    mass: SymBand,
    damping: SymBand,
    stiffness: SymBand,
}

impl Track {
    /// Meshes and assembles a track of `length_m` with `n_sub` elements per fastener bay.
    ///
    /// # Errors
    /// [`ModelError::Invalid`] with every problem at once: those of `params` (prefixed
    /// `track.`), `mesh.n_sub` outside `1..=64`, and `layout.track_length_m` not a positive whole
    /// multiple of [`TrackParams::period_m`].
    pub fn new(params: &TrackParams, n_sub: usize, length_m: f64) -> Result<Track, ModelError> {
        Track::build(params, n_sub, length_m, None)
    }

    /// As [`Track::new`], with `seed` for the defects that draw random numbers (the pad scatter
    /// of docs/model.md §3, "Local defects"; a job passes its own seed, the irregularity's).
    pub fn new_seeded(
        params: &TrackParams,
        n_sub: usize,
        length_m: f64,
        seed: u64,
    ) -> Result<Track, ModelError> {
        Track::build(params, n_sub, length_m, Some(seed))
    }

    fn build(
        params: &TrackParams,
        n_sub: usize,
        length_m: f64,
        seed: Option<u64>,
    ) -> Result<Track, ModelError> {
        let mut p = Problems::default();
        if seed.is_none() && defects::uses_seed(&params.defects) {
            p.push(
                "track.defects",
                "pad_scatter",
                "a pad scatter only on a track built with a seed (Track::new_seeded)",
            );
        }
        p.extend_prefixed("track", params.problems());
        // The length can only be judged against a period that itself makes sense (if it does
        // not, the parameter problems above already say why).
        let period = params.period_m();
        let period_known = period.is_finite() && period > 0.0;
        if !(1..=MAX_N_SUB).contains(&n_sub) {
            p.push(
                "mesh.n_sub",
                n_sub,
                format!("a whole number of elements per fastener bay from 1 to {MAX_N_SUB}"),
            );
        }
        let n_periods = if period_known {
            check_length(params, length_m, &mut p)
        } else {
            None
        };
        let per_slab = fasteners_per_slab(params);
        if let (Some(n), true) = (n_periods, p.0.is_empty()) {
            // Stations: n_f n_sub sub-grid points, the two ends, the joints (8 DOFs each).
            let n_fasteners = n.saturating_mul(per_slab.unwrap_or(1));
            let joints = if per_slab.is_some() {
                n.saturating_sub(1)
            } else {
                0
            };
            let stations = n_fasteners
                .saturating_mul(n_sub)
                .saturating_add(2)
                .saturating_add(joints);
            let n_dof = stations
                .saturating_mul(6)
                .saturating_add(joints.saturating_mul(2));
            if n_dof > MAX_DOFS {
                let max_len = MAX_DOFS as f64 / n_dof as f64 * length_m;
                p.push(
                    "layout.track_length_m",
                    length_m,
                    format!("at most about {max_len:.0} m with mesh.n_sub = {n_sub} (the mesh is limited to {MAX_DOFS} DOFs)"),
                );
            }
        }
        if let (Some(n), true) = (n_periods, p.0.is_empty()) {
            let n_fasteners = n * per_slab.unwrap_or(1);
            let length = n_fasteners as f64 * params.fastener_spacing_m;
            p.extend_prefixed(
                "track",
                defects::position_problems(&params.defects, length, n_fasteners),
            );
        }
        p.into_result()?;
        let n_periods = n_periods.expect("a valid length gives a period count");
        let n_fasteners = n_periods * per_slab.unwrap_or(1);
        let segment = TrackSegment {
            start_m: 0.0,
            end_m: n_fasteners as f64 * params.fastener_spacing_m,
            params: params.clone(),
            section: params.half_section(),
            first_fastener: 0,
            n_fasteners,
            slab_continues: false,
        };
        Ok(Track::assemble_segments(
            params.clone(),
            vec![segment],
            &params.defects,
            n_sub,
            seed.unwrap_or(0),
        ))
    }

    /// A track of segments along x (docs/model.md §3, "Segments and transitions"): segment `k`
    /// over `[start_k, start_{k+1})`, the last to `length_m`, with `defects` in track
    /// coordinates and `seed` for a pad scatter over the whole track.
    ///
    /// # Errors
    /// [`ModelError::Invalid`] with every problem at once: those of [`segments::problems`] and
    /// [`segments::length_problems`] (prefixed `track.`, the length's as
    /// `layout.track_length_m`), of the defects, of `mesh.n_sub` and of the mesh size.
    pub fn new_segmented(
        segments: &[Segment],
        defects: &[Defect],
        n_sub: usize,
        length_m: f64,
        seed: u64,
    ) -> Result<Track, ModelError> {
        let mut p = Problems::default();
        let mut own = segments::problems(segments);
        own.0.extend(defects::problems(defects).0);
        if own.0.is_empty() {
            let lp = segments::length_problems(segments, length_m);
            for e in lp.0 {
                if e.field.starts_with("layout.") {
                    p.0.push(e);
                } else {
                    own.0.push(e);
                }
            }
        }
        p.extend_prefixed("track", own);
        if !(1..=MAX_N_SUB).contains(&n_sub) {
            p.push(
                "mesh.n_sub",
                n_sub,
                format!("a whole number of elements per fastener bay from 1 to {MAX_N_SUB}"),
            );
        }
        p.into_result()?;
        let mut resolved = Vec::with_capacity(segments.len());
        let mut first_fastener = 0usize;
        let mut n_dof = 0usize;
        for (k, s) in segments.iter().enumerate() {
            let end_m = segments.get(k + 1).map_or(length_m, |n| n.start_m);
            let period = s.track.period_m();
            let n_periods = segments::whole_periods(end_m - s.start_m, period).expect("validated");
            let per_slab = match s.track.slab.kind {
                SlabKind::Unit => s.track.slab.fasteners_per_slab as usize,
                SlabKind::Connected => 1,
            };
            let n_fasteners = n_periods.saturating_mul(per_slab);
            // Stations and DOFs as a uniform track of this segment (6 a station, 2 more a joint).
            let stations = n_fasteners.saturating_mul(n_sub).saturating_add(1);
            let joints = if s.track.slab.kind == SlabKind::Unit {
                n_periods
            } else {
                0
            };
            n_dof = n_dof
                .saturating_add(stations.saturating_mul(6))
                .saturating_add(joints.saturating_mul(2));
            resolved.push(TrackSegment {
                start_m: s.start_m,
                end_m,
                params: s.track.clone(),
                section: s.track.half_section(),
                first_fastener,
                n_fasteners,
                slab_continues: segments::slab_continues(segments, k),
            });
            first_fastener = first_fastener.saturating_add(n_fasteners);
        }
        if n_dof > MAX_DOFS {
            let max_len = MAX_DOFS as f64 / n_dof as f64 * length_m;
            return Err(ModelError::field(
                "layout.track_length_m",
                length_m,
                format!("at most about {max_len:.0} m with mesh.n_sub = {n_sub} (the mesh is limited to {MAX_DOFS} DOFs)"),
            ));
        }
        let mut p = Problems::default();
        p.extend_prefixed(
            "track",
            defects::position_problems(defects, length_m, first_fastener),
        );
        p.into_result()?;
        let mut params = segments[0].track.clone();
        params.defects = defects.to_vec();
        Ok(Track::assemble_segments(params, resolved, defects, n_sub, seed))
    }

    /// The stations and DOF numbering of the track that [`Track::new_segmented`] builds of
    /// `segments` over `length_m` (one segment: [`Track::new`]), meshed alone and not
    /// assembled: what a moving window needs to know of a stretch before it assembles it
    /// (crate::window). `segments` must be those of a valid track cut to a stretch (each a
    /// whole number of its periods); nothing is checked.
    pub(crate) fn layout_of(segments: &[Segment], n_sub: usize, length_m: f64) -> StationLayout {
        let mesh_segments: Vec<mesh::MeshSegment> = segments
            .iter()
            .enumerate()
            .map(|(k, s)| {
                let end_m = segments.get(k + 1).map_or(length_m, |n| n.start_m);
                let per_slab = fasteners_per_slab(&s.track);
                let n_periods = ((end_m - s.start_m) / s.track.period_m()).round() as usize;
                mesh::MeshSegment {
                    start_m: s.start_m,
                    end_m,
                    spacing_m: s.track.fastener_spacing_m,
                    n_fasteners: n_periods * per_slab.unwrap_or(1),
                    fasteners_per_slab: per_slab,
                    joint_at_start: !segments::slab_continues(segments, k) && s.start_m > 0.0,
                }
            })
            .collect();
        let mesh = mesh::Mesh::new(&mesh_segments, n_sub);
        StationLayout {
            stations_x: mesh.stations_x,
            station_dofs: mesh.station_dofs,
            n_dof: mesh.n_dof,
            kd: mesh.kd,
        }
    }

    /// Meshes and assembles validated segments.
    fn assemble_segments(
        params: TrackParams,
        segments: Vec<TrackSegment>,
        defects: &[Defect],
        n_sub: usize,
        seed: u64,
    ) -> Track {
        let mesh_segments: Vec<mesh::MeshSegment> = segments
            .iter()
            .map(|s| mesh::MeshSegment {
                start_m: s.start_m,
                end_m: s.end_m,
                spacing_m: s.params.fastener_spacing_m,
                n_fasteners: s.n_fasteners,
                fasteners_per_slab: fasteners_per_slab(&s.params),
                joint_at_start: !s.slab_continues && s.start_m > 0.0,
            })
            .collect();
        let mesh = mesh::Mesh::new(&mesh_segments, n_sub);
        let n_fasteners = mesh.fastener_station.len();
        let fastener_segment: Vec<usize> = segments
            .iter()
            .enumerate()
            .flat_map(|(k, s)| std::iter::repeat_n(k, s.n_fasteners))
            .collect();
        let resolved = ResolvedDefects::new(defects, n_fasteners, seed);
        let m = assembly::assemble(&mesh, &segments, &fastener_segment, &resolved);
        Track {
            section: segments[0].section,
            length_m: segments.last().expect("at least one segment").end_m,
            params,
            segments,
            fastener_segment,
            n_sub,
            mesh,
            defects: resolved,
            mass: m.mass,
            damping: m.damping,
            stiffness: m.stiffness,
        }
    }

    /// The segments along x (one on a uniform track).
    pub fn segments(&self) -> &[TrackSegment] {
        &self.segments
    }

    /// Whether the track has more than one segment (docs/model.md §3, "Segments and
    /// transitions").
    pub fn is_segmented(&self) -> bool {
        self.segments.len() > 1
    }

    /// The segment of fastener `i`.
    ///
    /// # Panics
    /// When `i >= n_fasteners()`.
    pub fn fastener_segment(&self, i: usize) -> &TrackSegment {
        &self.segments[self.fastener_segment[i]]
    }

    /// The segment holding `x` (`[start, end)`; the track's end belongs to the last one).
    pub fn segment_at(&self, x: f64) -> &TrackSegment {
        let k = self.segments.partition_point(|s| s.start_m <= x).max(1) - 1;
        &self.segments[k]
    }

    /// Track length `L` (a whole number of periods).
    pub fn length_m(&self) -> f64 {
        self.length_m
    }

    /// Number of track DOFs (the order of the matrices).
    pub fn n_dof(&self) -> usize {
        self.mesh.n_dof
    }

    /// Consistent mass `M_T`.
    pub fn mass(&self) -> &SymBand {
        &self.mass
    }

    /// Damping `C_T`: rail pads, CA mortar and subgrade dashpots (no material damping).
    pub fn damping(&self) -> &SymBand {
        &self.damping
    }

    /// Stiffness `K_T`.
    pub fn stiffness(&self) -> &SymBand {
        &self.stiffness
    }

    /// Station positions, increasing (`0` first, `L` last).
    pub fn stations_x(&self) -> &[f64] {
        &self.mesh.stations_x
    }

    /// Number of stations.
    pub fn n_stations(&self) -> usize {
        self.mesh.stations_x.len()
    }

    /// The DOF numbers of a station.
    ///
    /// # Panics
    /// When `station >= n_stations()`.
    pub fn station_dofs(&self, station: usize) -> StationDofs {
        self.mesh.station_dofs[station]
    }

    /// Number of fasteners (`L / l_s`).
    pub fn n_fasteners(&self) -> usize {
        self.mesh.fastener_station.len()
    }

    /// Position of fastener `i`, `(i + ½) l_s` (the station's x).
    ///
    /// # Panics
    /// When `i >= n_fasteners()`.
    pub fn fastener_x(&self, i: usize) -> f64 {
        self.mesh.stations_x[self.mesh.fastener_station[i]]
    }

    /// The station of fastener `i`.
    ///
    /// # Panics
    /// When `i >= n_fasteners()`.
    pub fn fastener_station(&self, i: usize) -> usize {
        self.mesh.fastener_station[i]
    }

    /// The observation fastener: the one nearest mid-track, on a tie the one at larger x
    /// (docs/model.md §7). Fastener `i` is at `(i + ½) l_s` and mid-track at `n_f l_s / 2`, so this
    /// is `⌊n_f / 2⌋`.
    pub fn observation_fastener(&self) -> usize {
        self.n_fasteners() / 2
    }

    /// The rail element under `x` with its Hermite weights; `None` outside `[0, L]`. A point on
    /// a station belongs to the element to its right (the last station to the last element).
    pub fn rail_point(&self, x: f64) -> Option<RailPoint> {
        if !(0.0..=self.length_m).contains(&x) {
            return None;
        }
        let xs = &self.mesh.stations_x;
        let e = (xs.partition_point(|&s| s <= x).max(1) - 1).min(self.mesh.elements.len() - 1);
        let el = &self.mesh.elements[e];
        let l = el.length_m;
        let xi = ((x - xs[e]) / l).clamp(0.0, 1.0);
        Some(RailPoint {
            dofs: el.rail,
            n: hermite(xi, l),
            dn_dx: hermite_dx(xi, l),
            d2n_dx2: hermite_dx2(xi, l),
        })
    }

    /// Every rail DOF (`w` and `θ` of every station), in increasing order.
    pub fn rail_dofs(&self) -> Vec<usize> {
        self.mesh
            .station_dofs
            .iter()
            .flat_map(|d| [d.rail_w, d.rail_theta])
            .collect()
    }

    /// The half-width section properties of the first segment (of the whole track when it is
    /// uniform); [`Track::segment_at`] gives those at a position.
    pub fn section(&self) -> &HalfSection {
        &self.section
    }

    /// The parameters the track was built from: of the first segment, with the whole track's
    /// defects, on a segmented track ([`Track::segments`] gives every segment's).
    pub fn params(&self) -> &TrackParams {
        &self.params
    }

    /// Rail pad stiffness of fastener `i`: `K_p` times its defect factors.
    ///
    /// # Panics
    /// When `i >= n_fasteners()`.
    pub fn pad_stiffness_n_per_m(&self, i: usize) -> f64 {
        self.fastener_segment(i).params.rail_pad.stiffness_n_per_m * self.defects.pad_stiffness_factor[i]
    }

    /// Rail pad damping of fastener `i`: `C_p` times its defect factor.
    ///
    /// # Panics
    /// When `i >= n_fasteners()`.
    pub fn pad_damping_ns_per_m(&self, i: usize) -> f64 {
        self.fastener_segment(i).params.rail_pad.damping_ns_per_m * self.defects.pad_damping_factor[i]
    }

    /// The resolved defects (ranges per layer, factors per fastener).
    pub fn defects(&self) -> &ResolvedDefects {
        &self.defects
    }

    /// The CA mortar stiffness factor at `x` (1 outside every defect; at a range's edge the
    /// larger side, [`defects::layer_factor_at`]).
    pub fn ca_mortar_factor_at(&self, x: f64) -> f64 {
        defects::layer_factor_at(&self.defects.ca_mortar, x)
    }

    /// The subgrade stiffness factor at `x`, as [`Track::ca_mortar_factor_at`].
    pub fn subgrade_factor_at(&self, x: f64) -> f64 {
        defects::layer_factor_at(&self.defects.subgrade, x)
    }

    /// Elements per fastener bay.
    pub fn n_sub(&self) -> usize {
        self.n_sub
    }
}

/// Checks `layout.track_length_m` and returns the number of periods it holds.
fn check_length(params: &TrackParams, length_m: f64, p: &mut Problems) -> Option<usize> {
    let period = params.period_m();
    let what = match params.slab.kind {
        SlabKind::Unit => format!(
            "one unit slab, {} fasteners × {} m",
            params.slab.fasteners_per_slab, params.fastener_spacing_m
        ),
        SlabKind::Connected => "one fastener bay of a connected slab".to_string(),
    };
    let allowed = |hint: String| {
        format!(
            "a positive whole multiple of the track period {} m ({what}){hint}",
            tidy(period)
        )
    };
    if !(length_m.is_finite() && length_m > 0.0) {
        p.push("layout.track_length_m", length_m, allowed(String::new()));
        return None;
    }
    let ratio = length_m / period;
    let n = ratio.round();
    // Lengths typed in decimal carry a rounding of ~1e-16 relative; 1e-9 accepts those and
    // nothing a user could mean as a different length.
    if n >= 1.0 && (ratio - n).abs() <= 1e-9 * n {
        return Some(n as usize);
    }
    let below = ratio.floor();
    let hint = if below >= 1.0 {
        format!(
            ", e.g. {} or {} m",
            tidy(below * period),
            tidy((below + 1.0) * period)
        )
    } else {
        format!(", e.g. {} m", tidy(period))
    };
    p.push("layout.track_length_m", length_m, allowed(hint));
    None
}

/// A length for a message: rounded to the nanometre, so `39 × 5.032` prints as `196.248`.
fn tidy(v: f64) -> f64 {
    (v * 1e9).round() / 1e9
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::presets;

    #[test]
    fn stations_of_a_unit_slab_track_with_odd_n_sub() {
        // crts1 (8 fasteners per slab), 2 slabs, n_sub = 1: stations are the ends, the joint and
        // the 16 fasteners; the elements next to the ends and the joint are l_s/2 long.
        let p = presets::crts1();
        let t = Track::new(&p, 1, 2.0 * p.period_m()).unwrap();
        assert_eq!(t.n_stations(), 19);
        assert_eq!(t.n_dof(), 19 * 6 + 2);
        let xs = t.stations_x();
        let ls = p.fastener_spacing_m;
        assert!((xs[1] - xs[0] - ls / 2.0).abs() < 1e-12);
        assert!((xs[2] - xs[1] - ls).abs() < 1e-12);
        let joint = t.station_dofs(9);
        assert!((xs[9] - p.period_m()).abs() < 1e-12);
        assert_eq!(joint.slab_right_w, Some(joint.slab_w + 2));
        assert_eq!(joint.base_w, joint.rail_w + 6);
        assert_eq!(t.station_dofs(10).rail_w, joint.rail_w + 8);
        for i in 0..t.n_fasteners() {
            assert!((t.fastener_x(i) - (i as f64 + 0.5) * ls).abs() < 1e-12);
        }
    }

    #[test]
    fn rail_point_at_a_station_and_outside() {
        let t = Track::new(&presets::crts2(), 2, 6.5).unwrap();
        assert!(t.rail_point(-1e-9).is_none() && t.rail_point(6.5 + 1e-9).is_none());
        assert!(t.rail_point(f64::NAN).is_none());
        let x = t.fastener_x(3);
        let p = t.rail_point(x).unwrap();
        // On a station: the element to the right, ξ = 0, all weight on the left node's w.
        assert_eq!(p.dofs[0], t.station_dofs(t.fastener_station(3)).rail_w);
        assert_eq!(p.n, [1.0, 0.0, 0.0, 0.0]);
        let end = t.rail_point(6.5).unwrap();
        assert_eq!(end.dofs[2], t.station_dofs(t.n_stations() - 1).rail_w);
        assert!((end.n[2] - 1.0).abs() < 1e-15);
    }
}

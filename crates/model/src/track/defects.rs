//! Local defects and non-uniform track (docs/model.md §3, "Local defects"): factors on the CA
//! mortar and the subgrade over ranges of x, on the rail pads of named fasteners, and a seeded
//! fastener-to-fastener scatter of the pad stiffness.
//!
//! A defect only scales a property of the uniform track: `k(x) = f(x) k` for a continuous layer
//! (the element blocks integrate the piecewise-constant `f` exactly, so a range need not fall on
//! the mesh), `K_p,i = f_i K_p` for a pad. A factor of 0 removes the support: a void under the
//! slab, a broken fastener. Defects of different kinds combine (a pad in a scatter that is also
//! named broken has `f_i = 0 × scatter`); defects of one kind may not overlap.

use rand::{RngExt as _, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::error::Problems;

/// The ChaCha8 stream of the pad scatter: far from the irregularity's streams (one per spectrum
/// part, 0, 1, …), so the scatter and the profile of one job seed are independent draws.
pub const PAD_SCATTER_STREAM: u64 = 0x7061_645f_7363_6174; // "pad_scat"

/// One local change of the track. In JSON an object with `kind`:
/// `{"kind": "ca_mortar", "start_m": 98.4, "length_m": 1.2, "factor": 0}`,
/// `{"kind": "subgrade", "start_m": 90, "length_m": 10, "factor": 0.3}`,
/// `{"kind": "rail_pad", "fasteners": [156], "factor": 0}`, `{"kind": "pad_scatter", "cv": 0.2}`.
/// `damping_factor` (null: the same as `factor`) scales the layer's or pad's damping. A range
/// defect's `kind` is the name of its [`Layer`], so every layer takes the same fields.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(from = "DefectJson", into = "DefectJson")]
pub enum Defect {
    /// The stiffness and damping of a continuous layer × factor over
    /// `[start_m, start_m + length_m]`.
    Layer {
        /// The layer scaled (in JSON, the `kind`).
        layer: Layer,
        /// Where the range begins along the track (m).
        start_m: f64,
        /// Its length (m); 0 changes nothing.
        length_m: f64,
        /// The stiffness factor (0 removes the support).
        factor: f64,
        /// The damping factor; `None`: the same as `factor`.
        damping_factor: Option<f64>,
    },
    /// Rail pad stiffness and damping × factor at the fasteners of these indices (fastener `i`
    /// at `(i + ½) l_s`).
    RailPad {
        /// The fastener indices.
        fasteners: Vec<usize>,
        /// The stiffness factor (0: a broken fastener).
        factor: f64,
        /// The damping factor; `None`: the same as `factor`.
        damping_factor: Option<f64>,
    },
    /// Pad stiffness × a lognormal factor per fastener, mean 1 and coefficient of variation
    /// `cv`, drawn from the job's seed.
    PadScatter {
        /// The coefficient of variation of the factors.
        cv: f64,
    },
}

/// A continuous layer a range defect scales. Its snake_case name is the defect's JSON `kind`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layer {
    /// The CA mortar between slab and base (`ca_mortar`).
    CaMortar,
    /// The subgrade under the base (`subgrade`).
    Subgrade,
}

impl Layer {
    /// The name written in a defect's `kind`.
    pub fn name(self) -> &'static str {
        match self {
            Layer::CaMortar => "ca_mortar",
            Layer::Subgrade => "subgrade",
        }
    }
}

/// The JSON form of a [`Defect`]: serde's tag `kind` names a layer or another kind. Decoding
/// through this form keeps serde's messages (`unknown variant `void`, expected one of …`) and
/// the field order of the written JSON, which the job hash reads.
#[derive(Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
enum DefectJson {
    CaMortar(RangeJson),
    Subgrade(RangeJson),
    RailPad {
        fasteners: Vec<usize>,
        factor: f64,
        #[serde(default)]
        damping_factor: Option<f64>,
    },
    PadScatter {
        cv: f64,
    },
}

/// The fields of a range defect in JSON.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RangeJson {
    start_m: f64,
    length_m: f64,
    factor: f64,
    #[serde(default)]
    damping_factor: Option<f64>,
}

impl From<DefectJson> for Defect {
    fn from(j: DefectJson) -> Defect {
        let range = |layer: Layer, r: RangeJson| Defect::Layer {
            layer,
            start_m: r.start_m,
            length_m: r.length_m,
            factor: r.factor,
            damping_factor: r.damping_factor,
        };
        match j {
            DefectJson::CaMortar(r) => range(Layer::CaMortar, r),
            DefectJson::Subgrade(r) => range(Layer::Subgrade, r),
            DefectJson::RailPad {
                fasteners,
                factor,
                damping_factor,
            } => Defect::RailPad {
                fasteners,
                factor,
                damping_factor,
            },
            DefectJson::PadScatter { cv } => Defect::PadScatter { cv },
        }
    }
}

impl From<Defect> for DefectJson {
    fn from(d: Defect) -> DefectJson {
        match d {
            Defect::Layer {
                layer,
                start_m,
                length_m,
                factor,
                damping_factor,
            } => {
                let r = RangeJson {
                    start_m,
                    length_m,
                    factor,
                    damping_factor,
                };
                match layer {
                    Layer::CaMortar => DefectJson::CaMortar(r),
                    Layer::Subgrade => DefectJson::Subgrade(r),
                }
            }
            Defect::RailPad {
                fasteners,
                factor,
                damping_factor,
            } => DefectJson::RailPad {
                fasteners,
                factor,
                damping_factor,
            },
            Defect::PadScatter { cv } => DefectJson::PadScatter { cv },
        }
    }
}

/// A range of x with its stiffness and damping factors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LayerRange {
    /// Where the range begins (m).
    pub start_m: f64,
    /// Where it ends (m).
    pub end_m: f64,
    /// The stiffness factor over the range.
    pub stiffness_factor: f64,
    /// The damping factor over the range.
    pub damping_factor: f64,
}

impl LayerRange {
    /// The part of `[x1, x1 + l]` inside the range, as `(ξa, ξb)` with `0 ≤ ξa < ξb ≤ 1`, or
    /// `None` when they share no length.
    pub fn overlap_xi(&self, x1: f64, l: f64) -> Option<(f64, f64)> {
        let lo = self.start_m.max(x1);
        let hi = self.end_m.min(x1 + l);
        (hi > lo).then(|| (((lo - x1) / l).max(0.0), ((hi - x1) / l).min(1.0)))
    }
}

impl Defect {
    /// The JSON `kind` of the defect.
    pub fn kind_name(&self) -> &'static str {
        match self {
            Defect::Layer { layer, .. } => layer.name(),
            Defect::RailPad { .. } => "rail_pad",
            Defect::PadScatter { .. } => "pad_scatter",
        }
    }

    /// Whether two defects are of one kind (and so may not overlap): the same layer, both pad
    /// defects or both scatters.
    fn same_kind(&self, other: &Defect) -> bool {
        match (self, other) {
            (Defect::Layer { layer: a, .. }, Defect::Layer { layer: b, .. }) => a == b,
            (Defect::RailPad { .. }, Defect::RailPad { .. }) => true,
            (Defect::PadScatter { .. }, Defect::PadScatter { .. }) => true,
            _ => false,
        }
    }

    /// The range of a defect of `layer`, `None` for other layers and kinds, or zero length.
    pub fn layer_range(&self, layer: Layer) -> Option<LayerRange> {
        let Defect::Layer {
            layer: own,
            start_m,
            length_m,
            factor,
            damping_factor,
        } = *self
        else {
            return None;
        };
        (own == layer && length_m > 0.0).then_some(LayerRange {
            start_m,
            end_m: start_m + length_m,
            stiffness_factor: factor,
            damping_factor: damping_factor.unwrap_or(factor),
        })
    }
}

/// The problems of a defect list that do not depend on the track length: factors, lengths,
/// overlaps of one kind. Fields are named `defects[i].…` (the caller prefixes `track.`).
pub fn problems(defects: &[Defect]) -> Problems {
    let mut p = Problems::default();
    let factor_ok = |p: &mut Problems, i: usize, name: &str, v: f64| {
        if !(v.is_finite() && v >= 0.0) {
            p.push(
                format!("defects[{i}].{name}"),
                v,
                "a finite factor >= 0 (0 removes the support, 1 leaves it unchanged)",
            );
        }
    };
    for (i, d) in defects.iter().enumerate() {
        match d {
            Defect::Layer {
                start_m,
                length_m,
                factor,
                damping_factor,
                ..
            } => {
                p.non_negative(&format!("defects[{i}].start_m"), *start_m);
                p.non_negative(&format!("defects[{i}].length_m"), *length_m);
                factor_ok(&mut p, i, "factor", *factor);
                if let Some(c) = damping_factor {
                    factor_ok(&mut p, i, "damping_factor", *c);
                }
            }
            Defect::RailPad {
                fasteners,
                factor,
                damping_factor,
            } => {
                if fasteners.is_empty() {
                    p.push(
                        format!("defects[{i}].fasteners"),
                        "[]",
                        "a non-empty list of fastener indices (fastener i at (i + 1/2) l_s)",
                    );
                }
                let mut seen = fasteners.clone();
                seen.sort_unstable();
                if let Some(w) = seen.windows(2).find(|w| w[0] == w[1]) {
                    p.push(
                        format!("defects[{i}].fasteners"),
                        w[0],
                        "each fastener index once",
                    );
                }
                factor_ok(&mut p, i, "factor", *factor);
                if let Some(c) = damping_factor {
                    factor_ok(&mut p, i, "damping_factor", *c);
                }
            }
            Defect::PadScatter { cv } => {
                if !(cv.is_finite() && *cv >= 0.0 && *cv <= 10.0) {
                    p.push(
                        format!("defects[{i}].cv"),
                        cv,
                        "a coefficient of variation from 0 to 10",
                    );
                }
            }
        }
    }
    // Overlaps of one kind: two ranges sharing length (touching is allowed), two pad defects
    // naming one fastener, two scatters.
    for (i, a) in defects.iter().enumerate() {
        for (j, b) in defects.iter().enumerate().take(i) {
            if !a.same_kind(b) {
                continue;
            }
            let clash = match (a, b) {
                (Defect::PadScatter { .. }, _) => Some("a second pad scatter; give one".to_string()),
                (Defect::RailPad { fasteners: fa, .. }, Defect::RailPad { fasteners: fb, .. }) => {
                    fa.iter().find(|f| fb.contains(f)).map(|f| {
                        format!("fastener {f} also in defects[{j}]; each fastener in one rail_pad defect")
                    })
                }
                (Defect::Layer { layer, .. }, _) => {
                    match (a.layer_range(*layer), b.layer_range(*layer)) {
                        (Some(ra), Some(rb)) if ra.start_m < rb.end_m && rb.start_m < ra.end_m => Some(format!(
                            "a range not overlapping defects[{j}] ([{}, {}] m) of the same kind {}; touching ends are allowed",
                            rb.start_m,
                            rb.end_m,
                            a.kind_name()
                        )),
                        _ => None,
                    }
                }
                _ => None,
            };
            if let Some(msg) = clash {
                let value = match a {
                    Defect::Layer {
                        start_m, length_m, ..
                    } => {
                        format!("[{start_m}, {}] m", start_m + length_m)
                    }
                    _ => a.kind_name().to_string(),
                };
                p.push(format!("defects[{i}]"), value, msg);
            }
        }
    }
    p
}

/// The problems of a defect list on a track of `length_m` with `n_fasteners` fasteners: every
/// range inside `[0, L]`, every fastener index below `n_fasteners`.
pub fn position_problems(defects: &[Defect], length_m: f64, n_fasteners: usize) -> Problems {
    let mut p = Problems::default();
    // Lengths in decimal carry ~1e-16 relative rounding; 1e-9 m accepts a range ending at L.
    let tol = 1e-9;
    for (i, d) in defects.iter().enumerate() {
        match d {
            Defect::Layer {
                start_m, length_m: l, ..
            } => {
                let end = start_m + l;
                if start_m.is_finite() && l.is_finite() && end > length_m + tol {
                    p.push(
                        format!("defects[{i}].length_m"),
                        l,
                        format!(
                            "a range inside the track [0, {length_m}] m: start_m + length_m = {end} m lies beyond its end"
                        ),
                    );
                }
            }
            Defect::RailPad { fasteners, .. } => {
                if let Some(f) = fasteners.iter().find(|&&f| f >= n_fasteners) {
                    p.push(
                        format!("defects[{i}].fasteners"),
                        f,
                        format!(
                            "fastener indices from 0 to {} (the track has {n_fasteners} fasteners)",
                            n_fasteners.saturating_sub(1)
                        ),
                    );
                }
            }
            Defect::PadScatter { .. } => {}
        }
    }
    p
}

/// The factor of a layer at `x`: the range covering it, else 1. At a range's edge the larger of
/// the two sides (at a void's edge, the intact mortar, which carries the concentrated stress).
pub fn layer_factor_at(ranges: &[LayerRange], x: f64) -> f64 {
    let side = |inside: &dyn Fn(&LayerRange) -> bool| {
        ranges
            .iter()
            .find(|r| inside(r))
            .map_or(1.0, |r| r.stiffness_factor)
    };
    let left = side(&|r| r.start_m < x && x <= r.end_m);
    let right = side(&|r| r.start_m <= x && x < r.end_m);
    left.max(right)
}

/// `n` lognormal factors with mean 1 and coefficient of variation `cv`:
/// `f_i = exp(σ z_i − σ²/2)`, `σ² = ln(1 + cv²)`, `z_i` standard normal by Box–Muller from a
/// ChaCha8 generator seeded with `seed` on stream [`PAD_SCATTER_STREAM`] (two uniform draws per
/// factor: `z = √(−2 ln(1 − u₁)) cos(2π u₂)`).
pub fn pad_scatter_factors(seed: u64, n: usize, cv: f64) -> Vec<f64> {
    let sigma2 = (1.0 + cv * cv).ln();
    let sigma = sigma2.sqrt();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(PAD_SCATTER_STREAM);
    (0..n)
        .map(|_| {
            let u1: f64 = rng.random();
            let u2: f64 = rng.random();
            let z = (-2.0 * (1.0 - u1).ln()).sqrt() * (std::f64::consts::TAU * u2).cos();
            (sigma * z - 0.5 * sigma2).exp()
        })
        .collect()
}

/// The resolved defects of one track: ranges per layer and a stiffness and damping factor per
/// fastener.
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedDefects {
    /// The ranges of [`Layer::CaMortar`] defects, in list order.
    pub ca_mortar: Vec<LayerRange>,
    /// The ranges of [`Layer::Subgrade`] defects, in list order.
    pub subgrade: Vec<LayerRange>,
    /// The stiffness factor of every fastener's pad.
    pub pad_stiffness_factor: Vec<f64>,
    /// The damping factor of every fastener's pad.
    pub pad_damping_factor: Vec<f64>,
}

impl ResolvedDefects {
    /// Resolves validated defects on a track of `n_fasteners`; `seed` draws the pad scatter.
    pub fn new(defects: &[Defect], n_fasteners: usize, seed: u64) -> ResolvedDefects {
        let mut pk = vec![1.0; n_fasteners];
        let mut pc = vec![1.0; n_fasteners];
        for d in defects {
            match d {
                Defect::RailPad {
                    fasteners,
                    factor,
                    damping_factor,
                } => {
                    for &f in fasteners {
                        pk[f] *= factor;
                        pc[f] *= damping_factor.unwrap_or(*factor);
                    }
                }
                Defect::PadScatter { cv } => {
                    for (k, s) in pk.iter_mut().zip(pad_scatter_factors(seed, n_fasteners, *cv)) {
                        *k *= s;
                    }
                }
                _ => {}
            }
        }
        let ranges = |layer| defects.iter().filter_map(|d| d.layer_range(layer)).collect();
        ResolvedDefects {
            ca_mortar: ranges(Layer::CaMortar),
            subgrade: ranges(Layer::Subgrade),
            pad_stiffness_factor: pk,
            pad_damping_factor: pc,
        }
    }
}

/// Whether a defect list draws random numbers (and so depends on the seed).
pub fn uses_seed(defects: &[Defect]) -> bool {
    defects.iter().any(|d| matches!(d, Defect::PadScatter { .. }))
}

/// `defects` of a whole track as seen from its stretch `[offset_m, offset_m + length_m]`, in
/// the stretch's positions, whose fasteners are the whole track's
/// `first_fastener .. first_fastener + n_fasteners`: every range moved back by `offset_m` and
/// cut to the stretch (a range outside it is dropped), every rail pad index moved back by
/// `first_fastener` (a pad outside the stretch is dropped). Pad scatters are kept as they are
/// (a moving window, the one user, refuses them).
pub fn cut_to(
    defects: &[Defect],
    offset_m: f64,
    length_m: f64,
    first_fastener: usize,
    n_fasteners: usize,
) -> Vec<Defect> {
    let (offset, len) = (offset_m, length_m);
    let cut = |start_m: f64, length_m: f64| {
        let lo = (start_m - offset).max(0.0);
        let hi = (start_m + length_m - offset).min(len);
        (hi > lo).then_some((lo, hi - lo))
    };
    let (first, n_f) = (first_fastener, n_fasteners);
    defects
        .iter()
        .filter_map(|d| match d {
            Defect::Layer {
                layer,
                start_m,
                length_m,
                factor,
                damping_factor,
            } => cut(*start_m, *length_m).map(|(s, l)| Defect::Layer {
                layer: *layer,
                start_m: s,
                length_m: l,
                factor: *factor,
                damping_factor: *damping_factor,
            }),
            Defect::RailPad {
                fasteners,
                factor,
                damping_factor,
            } => {
                let inside: Vec<usize> = fasteners
                    .iter()
                    .filter(|&&f| (first..first + n_f).contains(&f))
                    .map(|&f| f - first)
                    .collect();
                (!inside.is_empty()).then_some(Defect::RailPad {
                    fasteners: inside,
                    factor: *factor,
                    damping_factor: *damping_factor,
                })
            }
            Defect::PadScatter { cv } => Some(Defect::PadScatter { cv: *cv }),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_form_round_trips_and_refuses_unknown_fields() {
        let v: Vec<Defect> = serde_json_from(
            r#"[{"kind":"ca_mortar","start_m":1,"length_m":2,"factor":0},
                {"kind":"rail_pad","fasteners":[3,4],"factor":0.5,"damping_factor":1},
                {"kind":"pad_scatter","cv":0.2}]"#,
        )
        .unwrap();
        assert_eq!(
            v[0],
            Defect::Layer {
                layer: Layer::CaMortar,
                start_m: 1.0,
                length_m: 2.0,
                factor: 0.0,
                damping_factor: None
            }
        );
        assert!(
            serde_json_from(r#"[{"kind":"ca_mortar","start_m":1,"length_m":2,"factor":0,"x":1}]"#).is_err()
        );
        assert!(serde_json_from(r#"[{"kind":"void","start_m":1}]"#).is_err());
    }

    fn serde_json_from(s: &str) -> Result<Vec<Defect>, String> {
        // The model has no serde_json dependency outside tests; it is a dev-dependency.
        serde_json::from_str(s).map_err(|e| e.to_string())
    }

    #[test]
    fn bad_factors_overlaps_and_positions_are_named() {
        let d = vec![
            Defect::Layer {
                layer: Layer::CaMortar,
                start_m: 10.0,
                length_m: 2.0,
                factor: -0.5,
                damping_factor: None,
            },
            Defect::Layer {
                layer: Layer::CaMortar,
                start_m: 11.0,
                length_m: 2.0,
                factor: 0.0,
                damping_factor: None,
            },
            // Touching the first: allowed.
            Defect::Layer {
                layer: Layer::Subgrade,
                start_m: 12.0,
                length_m: 1.0,
                factor: 0.5,
                damping_factor: None,
            },
            Defect::Layer {
                layer: Layer::Subgrade,
                start_m: 13.0,
                length_m: 100.0,
                factor: 0.5,
                damping_factor: None,
            },
            Defect::RailPad {
                fasteners: vec![5, 90],
                factor: 0.0,
                damping_factor: None,
            },
            Defect::RailPad {
                fasteners: vec![5],
                factor: 0.0,
                damping_factor: None,
            },
        ];
        let msgs: Vec<String> = problems(&d).0.iter().map(|e| e.to_string()).collect();
        assert_eq!(msgs.len(), 3, "{msgs:#?}");
        assert!(msgs[0].starts_with("defects[0].factor = -0.5: allowed a finite factor >= 0"));
        assert!(msgs[1].starts_with("defects[1] = [11, 13] m: allowed a range not overlapping defects[0]"));
        assert!(msgs[2].starts_with("defects[5] = rail_pad: allowed fastener 5 also in defects[4]"));
        let pos: Vec<String> = position_problems(&d, 50.0, 80)
            .0
            .iter()
            .map(|e| e.to_string())
            .collect();
        assert_eq!(pos.len(), 2, "{pos:#?}");
        assert!(pos[0].contains("defects[3].length_m = 100") && pos[0].contains("[0, 50] m"));
        assert!(pos[1].contains("defects[4].fasteners = 90") && pos[1].contains("0 to 79"));
    }

    #[test]
    fn layer_factor_takes_the_larger_side_at_an_edge() {
        let r = [LayerRange {
            start_m: 1.0,
            end_m: 2.0,
            stiffness_factor: 0.0,
            damping_factor: 0.0,
        }];
        assert_eq!(layer_factor_at(&r, 1.5), 0.0);
        assert_eq!(layer_factor_at(&r, 1.0), 1.0);
        assert_eq!(layer_factor_at(&r, 2.0), 1.0);
        assert_eq!(layer_factor_at(&r, 2.5), 1.0);
    }

    #[test]
    fn pad_scatter_has_mean_one_and_the_given_cv() {
        let (n, cv) = (200_000, 0.3);
        let f = pad_scatter_factors(11, n, cv);
        let mean = f.iter().sum::<f64>() / n as f64;
        let var = f.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        let measured_cv = var.sqrt() / mean;
        // Standard error of the mean: cv/√n = 6.7e-4; 4.5 standard errors.
        assert!((mean - 1.0).abs() < 4.5 * cv / (n as f64).sqrt(), "mean {mean}");
        // ln f is normal with σ² = ln(1 + cv²): its variance has standard error σ²√(2/n).
        let sigma2 = (1.0 + cv * cv).ln();
        let lm = f.iter().map(|v| v.ln()).sum::<f64>() / n as f64;
        let lv = f.iter().map(|v| (v.ln() - lm).powi(2)).sum::<f64>() / (n - 1) as f64;
        assert!(
            (lv - sigma2).abs() < 4.5 * sigma2 * (2.0 / n as f64).sqrt(),
            "{lv} vs {sigma2}"
        );
        assert!((measured_cv - cv).abs() < 0.01, "cv {measured_cv}");
        // The same seed gives the same bits, another seed other values; cv 0 gives exactly 1.
        assert_eq!(f[..10], pad_scatter_factors(11, 10, cv)[..]);
        assert_ne!(f[..10], pad_scatter_factors(12, 10, cv)[..]);
        assert!(pad_scatter_factors(11, 100, 0.0).iter().all(|&v| v == 1.0));
    }
}

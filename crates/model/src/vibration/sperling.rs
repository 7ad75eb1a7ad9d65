//! Sperling's ride index for vertical car-body vibration, spectral sum form
//! (docs/vibration.md §8).
//!
//! The record is cut into consecutive windows of `T_w` seconds (GB/T 5599-2019: 5 s; the 1985
//! edition 18–20 s). In each window, mean removed, the rectangular-window FFT gives the
//! single-sided line amplitudes `A_i = 2|X_i|/N_w` (cm/s², i.e. 100× the m/s² input) at
//! `f_i = i/T_w`, and
//!
//! `Wz = ( Σ_{f_lo ≤ f_i ≤ f_hi} (A_i · B_v(f_i))³ )^{1/10}`,
//!
//! the per-line `W_i = (A_i B_v(f_i))^{0.3}` combined as `(Σ W_i^{10})^{1/10}`. For a sine of
//! amplitude `A` with whole periods in the window this is exactly `(A B_v(f))^{0.3}`, which
//! is within 2.5 % of Sperling's `0.896 (A³ F(f)/f)^{0.1}` over 1–10 Hz. The sum is over lines,
//! not a density: a broadband signal gives a larger index for a shorter window (the effect of
//! the 2019 change from 18–20 s to 5 s). The index reported is the maximum over the windows
//! (the worst section); the mean is kept too. Samples after the last whole window are not used.

use serde::Serialize;

use super::input::{check_dt, check_positive, check_signal};
use super::provenance::Provenance;
use super::spectrum::{Transform, Window};
use crate::error::ModelError;

/// Sperling's horizontal weighting
/// `B_h(f) = 0.737 √((1.911 f² + (0.25 f²)²) / ((1 − 0.277 f²)² + (1.563 f − 0.0368 f³)²))`.
pub fn sperling_weight_horizontal(f_hz: f64) -> f64 {
    let f2 = f_hz * f_hz;
    let num = 1.911 * f2 + (0.25 * f2).powi(2);
    let den = (1.0 - 0.277 * f2).powi(2) + (1.563 * f_hz - 0.0368 * f2 * f_hz).powi(2);
    0.737 * (num / den).sqrt()
}

/// Sperling's vertical weighting `B_v(f) = B_h(f) / 1.25`.
pub fn sperling_weight_vertical(f_hz: f64) -> f64 {
    sperling_weight_horizontal(f_hz) / 1.25
}

/// Source and status of the weighting `B_v` and the index formula.
pub const SPERLING_WEIGHTING_PROVENANCE: Provenance = Provenance {
    source: "Sperling ride index (Sperling & Betzhold 1956), B-weighting form; GB/T 5599-2019 Annex E",
    confirmed: false,
    note: "B_h and B_v = B_h/1.25 seen in two independent codes (one with 0.2777, 0.588 = 0.737/1.25); the \
           spectral cube sum of line amplitudes over 5 s windows as GB/T 5599-2019 uses it is described in a \
           2023 paper (J. Tongji Univ. 51(9)); the standard's text, its frequency range and its aggregate over \
           windows were not read.",
};

/// Options of [`sperling_vertical`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SperlingOptions {
    /// Window length `T_w`, s (default 5 s, GB/T 5599-2019; the 1985 edition used 18–20 s).
    pub window_s: f64,
    /// Lines summed, `[f_lo, f_hi]` Hz (default 0.5–40 Hz; unconfirmed).
    pub band_hz: [f64; 2],
}

impl Default for SperlingOptions {
    fn default() -> Self {
        SperlingOptions {
            window_s: 5.0,
            band_hz: [0.5, 40.0],
        }
    }
}

/// Sperling indices of the windows of a record.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SperlingIndex {
    /// `Wz` of each window, in order.
    pub per_window: Vec<f64>,
    /// Samples a window, `round(T_w / dt)`.
    pub samples_per_window: usize,
    /// The options used.
    pub options: SperlingOptions,
    /// Seconds at the end of the record not used (less than one window).
    pub unused_s: f64,
}

impl SperlingIndex {
    /// The index reported: the maximum over the windows.
    pub fn value(&self) -> f64 {
        self.max()
    }

    /// The maximum over the windows.
    pub fn max(&self) -> f64 {
        self.per_window.iter().copied().fold(f64::NEG_INFINITY, f64::max)
    }

    /// The mean over the windows.
    pub fn mean(&self) -> f64 {
        self.per_window.iter().sum::<f64>() / self.per_window.len() as f64
    }
}

/// Sperling's vertical ride index of a car-body vertical acceleration `signal` (m/s², at
/// `dt_s`), module docs.
pub fn sperling_vertical(
    signal: &[f64],
    dt_s: f64,
    options: &SperlingOptions,
) -> Result<SperlingIndex, ModelError> {
    check_dt(dt_s)?;
    check_signal("signal", signal, 2)?;
    check_positive("sperling.window_s", options.window_s, "s")?;
    let n = signal.len();
    let duration_s = n as f64 * dt_s;
    let nw = (options.window_s / dt_s).round() as usize;
    if nw > n {
        return Err(ModelError::field(
            "sperling.window_s",
            options.window_s,
            format!("<= {duration_s} s (the record length, {n} samples at dt = {dt_s} s)"),
        ));
    }
    if nw < 2 {
        return Err(ModelError::field(
            "sperling.window_s",
            options.window_s,
            format!(">= {} s (two samples at dt = {dt_s} s)", 2.0 * dt_s),
        ));
    }
    let [lo, hi] = options.band_hz;
    let nyquist = 0.5 / dt_s;
    if !(lo.is_finite() && hi.is_finite() && 0.0 <= lo && lo < hi && hi <= nyquist) {
        return Err(ModelError::field(
            "sperling.band_hz",
            format!("[{lo}, {hi}]"),
            format!("0 <= f_lo < f_hi <= {nyquist} Hz (Nyquist)"),
        ));
    }
    let windows = n / nw;
    let transform = Transform::new(nw, Window::Rectangular);
    let per_window = (0..windows)
        .map(|w| {
            let bins = transform.power(&signal[w * nw..(w + 1) * nw], dt_s, true);
            let sum: f64 = bins
                .power
                .iter()
                .enumerate()
                .filter(|(k, _)| {
                    let f = *k as f64 * bins.df_hz;
                    *k > 0 && lo <= f && f <= hi
                })
                .map(|(k, p)| {
                    // P_k = A²/2 for a doubled line (A²  for the Nyquist line): amplitude in cm/s².
                    let doubled = !(nw.is_multiple_of(2) && k == nw / 2);
                    let amp_cm = 100.0 * if doubled { (2.0 * p).sqrt() } else { p.sqrt() };
                    (amp_cm * sperling_weight_vertical(k as f64 * bins.df_hz)).powi(3)
                })
                .sum();
            sum.powf(0.1)
        })
        .collect();
    Ok(SperlingIndex {
        per_window,
        samples_per_window: nw,
        options: *options,
        unused_s: (n - windows * nw) as f64 * dt_s,
    })
}

/// A point of Sperling's scale for ride comfort.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SperlingScalePoint {
    /// The index value.
    pub wz: f64,
    /// The sensation at that value.
    pub description: &'static str,
}

/// Sperling's ride-comfort scale, ascending.
pub const SPERLING_SCALE: [SperlingScalePoint; 7] = [
    SperlingScalePoint {
        wz: 1.0,
        description: "just noticeable",
    },
    SperlingScalePoint {
        wz: 2.0,
        description: "clearly noticeable",
    },
    SperlingScalePoint {
        wz: 2.5,
        description: "more pronounced but not unpleasant",
    },
    SperlingScalePoint {
        wz: 3.0,
        description: "strong, irregular, but still tolerable",
    },
    SperlingScalePoint {
        wz: 3.25,
        description: "very irregular",
    },
    SperlingScalePoint {
        wz: 3.5,
        description: "extremely irregular, unpleasant, annoying; prolonged exposure intolerable",
    },
    SperlingScalePoint {
        wz: 4.0,
        description: "extremely unpleasant; prolonged exposure harmful",
    },
];

/// Source and status of [`SPERLING_SCALE`].
pub const SPERLING_SCALE_PROVENANCE: Provenance = Provenance {
    source: "Sperling ride-comfort scale (Sperling & Betzhold 1956), as quoted in the railway literature",
    confirmed: false,
    note: "Points 1, 2.5, 3 and 4 from one secondary source; 2, 3.25 and 3.5 as commonly quoted in the \
           literature, no source read. Not confirmed against Sperling's paper.",
};

/// The scale point at or below `wz` (the sensation `wz` has reached); `None` below 1.
pub fn sperling_description(wz: f64) -> Option<&'static SperlingScalePoint> {
    SPERLING_SCALE.iter().rev().find(|p| wz >= p.wz)
}

/// GB/T 5599 ride-quality grade of a passenger vehicle from its Sperling index.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
pub enum RideQualityGrade {
    /// `Wz < 2.5`.
    Excellent,
    /// `2.5 ≤ Wz < 2.75`.
    Good,
    /// `2.75 ≤ Wz < 3.0`.
    Pass,
    /// `Wz ≥ 3.0`.
    Fail,
}

/// Upper bounds (exclusive) of Excellent, Good, Pass.
pub const GB_T_5599_RIDE_GRADE_BOUNDS: [f64; 3] = [2.5, 2.75, 3.0];

/// Source and status of [`GB_T_5599_RIDE_GRADE_BOUNDS`].
pub const GB_T_5599_RIDE_GRADE_PROVENANCE: Provenance = Provenance {
    source: "GB/T 5599-2019 (passenger vehicles, stability index W)",
    confirmed: false,
    note: "From a secondary source; not read in the standard.",
};

/// The GB/T 5599 ride-quality grade of a Sperling index.
pub fn gb_t_5599_ride_grade(wz: f64) -> RideQualityGrade {
    let [excellent, good, pass] = GB_T_5599_RIDE_GRADE_BOUNDS;
    if wz < excellent {
        RideQualityGrade::Excellent
    } else if wz < good {
        RideQualityGrade::Good
    } else if wz < pass {
        RideQualityGrade::Pass
    } else {
        RideQualityGrade::Fail
    }
}

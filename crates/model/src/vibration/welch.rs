//! Welch power spectral density (docs/vibration.md §6): periodic Hann segments, mean removed
//! per segment, one-sided, in unit²/Hz, scaled so that `Σ_k S_k·df` equals the average of the
//! segments' Hann-weighted mean squares — the variance for a stationary signal.

use serde::Serialize;

use super::input::{check_dt, check_signal};
use super::spectrum::{Transform, Window};
use crate::error::ModelError;

/// Segment length and overlap of [`welch_psd`], in samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct WelchOptions {
    /// Samples a segment (2 ≤ L ≤ record length).
    pub segment_len: usize,
    /// Samples shared by consecutive segments (< L).
    pub overlap: usize,
}

impl WelchOptions {
    /// The default for a record of `n` samples: the largest power of two `L ≤ n/4` (at least 7
    /// segments at 50 % overlap), `L/2` overlap; a single segment of `n` when `n < 32`.
    pub fn default_for(n: usize) -> WelchOptions {
        if n < 32 {
            return WelchOptions {
                segment_len: n,
                overlap: 0,
            };
        }
        let quarter = n / 4;
        let segment_len = 1usize << (usize::BITS - 1 - quarter.leading_zeros());
        WelchOptions {
            segment_len,
            overlap: segment_len / 2,
        }
    }
}

/// A one-sided PSD on the bins `k·df`, `k = 0..=⌊L/2⌋`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Psd {
    /// Bin spacing `1/(L dt)`, Hz.
    pub df_hz: f64,
    /// PSD, unit²/Hz.
    pub psd: Vec<f64>,
    /// Segments averaged.
    pub segments: usize,
    /// The options used.
    pub options: WelchOptions,
}

impl Psd {
    /// Frequency of bin `k`, Hz.
    pub fn frequency_hz(&self, k: usize) -> f64 {
        k as f64 * self.df_hz
    }

    /// `Σ_k S_k·df`: the mean square the PSD carries.
    pub fn integral(&self) -> f64 {
        self.psd.iter().sum::<f64>() * self.df_hz
    }

    /// The bin of the largest PSD value and its frequency (Hz).
    pub fn peak(&self) -> (usize, f64) {
        let k = (0..self.psd.len()).fold(0, |best, k| if self.psd[k] > self.psd[best] { k } else { best });
        (k, self.frequency_hz(k))
    }
}

/// Welch PSD of `signal` sampled at `dt_s`. Segments start at `0, L − overlap, …`; samples
/// after the last whole segment are not used.
pub fn welch_psd(signal: &[f64], dt_s: f64, options: &WelchOptions) -> Result<Psd, ModelError> {
    check_dt(dt_s)?;
    check_signal("signal", signal, 2)?;
    let n = signal.len();
    let l = options.segment_len;
    if !(2..=n).contains(&l) {
        return Err(ModelError::field(
            "welch.segment_len",
            l,
            format!("2 ..= {n} samples (the record length)"),
        ));
    }
    if options.overlap >= l {
        return Err(ModelError::field(
            "welch.overlap",
            options.overlap,
            format!("0 ..= {} samples (less than welch.segment_len = {l})", l - 1),
        ));
    }
    let step = l - options.overlap;
    let segments = 1 + (n - l) / step;
    let mut psd = vec![0.0; l / 2 + 1];
    let transform = Transform::new(l, Window::Hann);
    for s in 0..segments {
        let bins = transform.power(&signal[s * step..s * step + l], dt_s, true);
        for (acc, p) in psd.iter_mut().zip(&bins.power) {
            *acc += p / bins.df_hz;
        }
    }
    for v in &mut psd {
        *v /= segments as f64;
    }
    Ok(Psd {
        df_hz: 1.0 / (l as f64 * dt_s),
        psd,
        segments,
        options: *options,
    })
}

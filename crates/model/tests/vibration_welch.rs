//! Welch PSD (docs/vibration.md §6): the integral equals the segments' Hann-weighted mean
//! square exactly (scaling), the variance of white noise statistically, white noise is flat
//! at `2σ² dt`, and a sine's peak sits at its frequency with its mean square A²/2.

use crate::support;

use std::f64::consts::TAU;

use railsweep_model::vibration::*;
use support::{assert_field, sine, uniform_noise};

/// `(1/K) Σ_segments Σ w²(x − x̄)² / Σ w²`, computed in the time domain.
fn segment_mean_square(x: &[f64], o: &WelchOptions) -> f64 {
    let l = o.segment_len;
    let step = l - o.overlap;
    let k = 1 + (x.len() - l) / step;
    let w: Vec<f64> = (0..l)
        .map(|i| 0.5 - 0.5 * (TAU * i as f64 / l as f64).cos())
        .collect();
    let den: f64 = w.iter().map(|v| v * v).sum();
    (0..k)
        .map(|s| {
            let seg = &x[s * step..s * step + l];
            let mean = seg.iter().sum::<f64>() / l as f64;
            seg.iter()
                .zip(&w)
                .map(|(v, wi)| (wi * (v - mean)).powi(2))
                .sum::<f64>()
                / den
        })
        .sum::<f64>()
        / k as f64
}

#[test]
fn default_segments_are_a_power_of_two_giving_at_least_seven() {
    let o = WelchOptions::default_for(65_536);
    assert_eq!((o.segment_len, o.overlap), (16_384, 8_192));
    let o = WelchOptions::default_for(3600);
    assert_eq!((o.segment_len, o.overlap), (512, 256));
    let psd = welch_psd(&vec![0.0; 3600], 1e-4, &o).unwrap();
    assert_eq!(psd.segments, 13);
    assert_eq!(psd.psd.len(), 257);
    assert_eq!(WelchOptions::default_for(20).segment_len, 20);
}

#[test]
fn white_noise_integrates_to_its_variance() {
    let (n, dt, sigma) = (65_536, 1e-3, 0.8);
    for seed in [11, 12, 13] {
        let x = uniform_noise(n, sigma, seed);
        let o = WelchOptions::default_for(n);
        let psd = welch_psd(&x, dt, &o).unwrap();
        // Scaling: exactly the segments' Hann-weighted mean square (1e-12 relative, rounding).
        assert!((psd.integral() / segment_mean_square(&x, &o) - 1.0).abs() < 1e-12);
        // Statistically the variance: the estimate's spread measured (scipy, 300 seeds) at
        // 0.38 %; 2 % is 5 of it.
        assert!(
            (psd.integral() / (sigma * sigma) - 1.0).abs() < 0.02,
            "{}",
            psd.integral()
        );
        // Flat at the one-sided level 2σ² dt: mean over the interior bins, same spread.
        let interior = &psd.psd[10..psd.psd.len() - 10];
        let flat = interior.iter().sum::<f64>() / interior.len() as f64;
        assert!((flat / (2.0 * sigma * sigma * dt) - 1.0).abs() < 0.02, "{flat}");
    }
}

#[test]
fn a_sine_peaks_at_its_frequency_with_its_mean_square() {
    let (n, dt, amp) = (40_000, 5e-4, 2.0);
    let o = WelchOptions::default_for(n); // 8192 samples a segment: df = 0.244 Hz
    for f0 in [37.5, 123.456, 611.0] {
        let x = sine(n, dt, amp, f0, 0.3);
        let psd = welch_psd(&x, dt, &o).unwrap();
        let (k, f) = psd.peak();
        assert!((f - f0).abs() <= 0.5 * psd.df_hz, "peak at {f} Hz for {f0} Hz");
        // ±3 bins hold the power (measured to 6e-5 relative; 1e-3 required); the whole
        // PSD holds A²/2 up to the removal of each segment's mean, which a sine of a fractional
        // number of periods has (measured at most 3.8e-6 relative; 1e-4 required).
        let lobe: f64 = psd.psd[k - 3..=k + 3].iter().sum::<f64>() * psd.df_hz;
        assert!((lobe / (amp * amp / 2.0) - 1.0).abs() < 1e-3, "{lobe}");
        assert!(
            (psd.integral() / (amp * amp / 2.0) - 1.0).abs() < 1e-4,
            "{f0}: {}",
            psd.integral()
        );
    }
}

#[test]
fn bad_segments_are_refused() {
    let x = vec![0.0; 100];
    let long = WelchOptions {
        segment_len: 128,
        overlap: 64,
    };
    assert_field(
        welch_psd(&x, 1e-3, &long).unwrap_err(),
        "welch.segment_len",
        "128",
        "2 ..= 100",
    );
    let overlap = WelchOptions {
        segment_len: 64,
        overlap: 64,
    };
    assert_field(
        welch_psd(&x, 1e-3, &overlap).unwrap_err(),
        "welch.overlap",
        "64",
        "0 ..= 63",
    );
    assert_field(
        welch_psd(&x, 0.0, &WelchOptions::default_for(100)).unwrap_err(),
        "dt_s",
        "0",
        "> 0",
    );
    assert_field(
        welch_psd(&[1.0], 1e-3, &WelchOptions::default_for(1)).unwrap_err(),
        "signal.len",
        "1",
        ">= 2",
    );
}

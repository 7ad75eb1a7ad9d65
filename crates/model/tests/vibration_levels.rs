//! One-third-octave band levels, VLz and the JGJ/T 170 maximum (docs/vibration.md §3, §5).
//!
//! Exact answers: a sine of amplitude A in a band gives `20 log10(A/√2/a0)` there (its mean
//! square A²/2), nothing two bands away; band energies add up to the overall level (Parseval
//! over the bins) and all bins to the Hann-weighted mean square of the record; white noise of
//! variance σ² puts `σ² (f_hi − f_lo)/(fs/2)` into a range of bands on average.

use crate::support;

use railsweep_model::vibration::*;
use support::{assert_field, sine, uniform_noise};

fn exact_level(amp: f64, a0: f64) -> f64 {
    20.0 * (amp / 2f64.sqrt() / a0).log10()
}

/// A sine at each resolved band's centre, for records like the real ones: 0.36 s and 0.54 s at
/// dt = 1e-4 s, and 0.36 s at dt = 8e-6 s.
#[test]
fn a_sine_at_a_band_centre_fills_its_band_and_not_two_bands_away() {
    let amp = 0.7;
    let a0 = 1e-6;
    let mut worst_err: f64 = 0.0;
    let mut worst_leak = f64::NEG_INFINITY;
    for (n, dt) in [(3600, 1e-4), (5400, 1e-4), (45_000, 8e-6)] {
        let bands = resolved_bands(n, dt).unwrap();
        for band in &bands {
            for phase in [0.0, 0.9, 2.3] {
                let x = sine(n, dt, amp, band.centre_hz(), phase);
                let s = third_octave_levels(&x, dt, &LevelOptions::default()).unwrap();
                let l = s.level_db(*band).unwrap();
                let err = (l - exact_level(amp, a0)).abs();
                // Measured at most 0.0023 dB here (0.012 dB at worst at the 4-bin limit,
                // docs/vibration.md §4): 0.05 dB is 4 times the worst.
                assert!(err < 0.05, "n {n} dt {dt} band {band}: {l} dB, error {err} dB");
                worst_err = worst_err.max(err);
                for k in [band.index() - 2, band.index() + 2] {
                    if let Some(other) = Band::new(k).ok().and_then(|b| s.level_db(b)) {
                        // Measured at least 65 dB below here (54 dB at the 4-bin limit).
                        assert!(
                            other <= l - 40.0,
                            "n {n} band {band}: {other} dB two bands away vs {l} dB"
                        );
                        worst_leak = worst_leak.max(other - l);
                    }
                }
            }
        }
    }
    eprintln!("worst in-band error {worst_err:.4} dB, worst two-band leakage {worst_leak:.1} dB");
}

#[test]
fn the_reference_sets_the_zero_of_the_scale() {
    let (n, dt) = (3600, 1e-4);
    let band = Band::from_nominal_hz(200.0).unwrap();
    let x = sine(n, dt, 1e-3, band.centre_hz(), 0.4);
    let iso = third_octave_levels(&x, dt, &LevelOptions::default()).unwrap();
    let jis = LevelOptions {
        reference_m_s2: 1e-5,
        ..Default::default()
    };
    let ansi = third_octave_levels(&x, dt, &jis).unwrap();
    // a0 = 1e-5 reads exactly 20 dB lower than a0 = 1e-6 (a0 only enters the logarithm).
    let d = iso.level_db(band).unwrap() - ansi.level_db(band).unwrap();
    assert!((d - 20.0).abs() < 1e-9, "{d}");
    assert!((iso.overall_db - ansi.overall_db - 20.0).abs() < 1e-9);
}

#[test]
fn band_energies_add_up_to_the_overall_level_for_white_noise() {
    for (seed, (n, dt)) in [(1u64, (3600, 1e-4)), (2, (5400, 1e-4)), (3, (45_000, 8e-6))] {
        let x = uniform_noise(n, 0.3, seed);
        let s = third_octave_levels(&x, dt, &LevelOptions::default()).unwrap();
        let sum_db = 10.0
            * s.bands
                .iter()
                .map(|b| 10f64.powf(b.level_db / 10.0))
                .sum::<f64>()
                .log10();
        // The overall level is computed over the whole range at once; the band shares of the
        // straddling bins must add up. Measured difference ~1e-14 dB; required 0.01 dB.
        assert!(
            (sum_db - s.overall_db).abs() < 0.01,
            "{sum_db} vs {}",
            s.overall_db
        );
        assert!((sum_db - s.overall_db).abs() < 1e-9);
        // All bins together are the Hann-weighted mean square of the record (Parseval, exact
        // to rounding: 1e-12 relative).
        let mean = x.iter().sum::<f64>() / n as f64;
        let w: Vec<f64> = (0..n)
            .map(|i| 0.5 - 0.5 * (std::f64::consts::TAU * i as f64 / n as f64).cos())
            .collect();
        let num: f64 = x.iter().zip(&w).map(|(v, wi)| (wi * (v - mean)).powi(2)).sum();
        let den: f64 = w.iter().map(|wi| wi * wi).sum();
        assert!((s.windowed_mean_square / (num / den) - 1.0).abs() < 1e-12);
    }
}

#[test]
fn white_noise_puts_its_share_of_the_variance_into_the_bands() {
    // 100 seeds of 0.54 s at 1e-4 s, σ = 1: E[overall mean square] = σ² (f_hi − f_lo) / (fs/2).
    let (n, dt, sigma) = (5400, 1e-4, 1.0);
    let mut total = 0.0;
    let mut lo_hi = (0.0, 0.0);
    let seeds = 100;
    for seed in 0..seeds {
        let x = uniform_noise(n, sigma, 100 + seed);
        let s = third_octave_levels(&x, dt, &LevelOptions::default()).unwrap();
        total += s.overall_mean_square;
        lo_hi = (s.lowest().lower_hz(), s.highest().upper_hz());
    }
    let expected = sigma * sigma * (lo_hi.1 - lo_hi.0) / (0.5 / dt);
    let ratio = total / seeds as f64 / expected;
    // Per-seed spread measured at 6.5 %, so the 100-seed mean has a standard error of 0.65 %:
    // 3 % is 4.6 standard errors.
    assert!((ratio - 1.0).abs() < 0.03, "ratio {ratio}");
}

#[test]
fn vlz_of_a_10_hz_sine_is_its_level_less_2_db() {
    // 20 s at 1e-3 s resolves 1–80 Hz, the whole ISO 2631-1:1985 table.
    let (n, dt, amp) = (20_000, 1e-3, 0.02);
    let band = Band::from_nominal_hz(10.0).unwrap();
    let x = sine(n, dt, amp, band.centre_hz(), 0.2);
    let s = third_octave_levels(&x, dt, &LevelOptions::default()).unwrap();
    let vlz = s.weighted_overall(&ISO_2631_1985_Z).unwrap();
    assert!(vlz.coverage.complete);
    assert_eq!(
        (
            vlz.coverage.lowest.nominal_hz(),
            vlz.coverage.highest.nominal_hz()
        ),
        (1.0, 80.0)
    );
    // The other bands hold < −50 dB of leakage: 0.05 dB bounds it with room.
    assert!(
        (vlz.level_db - (exact_level(amp, 1e-6) - 2.0)).abs() < 0.05,
        "{}",
        vlz.level_db
    );
    // 5 s covers only 4–80 Hz: the result says so.
    let short = third_octave_levels(&x[..5000], dt, &LevelOptions::default()).unwrap();
    let partial = short.weighted_overall(&ISO_2631_1985_Z).unwrap();
    assert!(!partial.coverage.complete);
    assert_eq!(partial.coverage.lowest.nominal_hz(), 4.0);
}

#[test]
fn jgj_maximum_picks_the_largest_weighted_band() {
    // 5 s at 2.5e-4 s resolves 4–315 Hz, covering 4–200 Hz. 8 Hz (weight 0 dB) at amplitude
    // 0.01 and 100 Hz (weight −21 dB) at 0.2 (+26.0 dB): 100 Hz wins at L(0.2) − 21 dB.
    let (n, dt) = (20_000, 2.5e-4);
    let b8 = Band::from_nominal_hz(8.0).unwrap();
    let b100 = Band::from_nominal_hz(100.0).unwrap();
    let x: Vec<f64> = sine(n, dt, 0.01, b8.centre_hz(), 0.0)
        .iter()
        .zip(sine(n, dt, 0.2, b100.centre_hz(), 1.0))
        .map(|(a, b)| a + b)
        .collect();
    let s = third_octave_levels(&x, dt, &LevelOptions::default()).unwrap();
    let m = s.weighted_max(&JGJ_T_170_2009_Z).unwrap();
    assert!(m.coverage.complete);
    assert_eq!(m.band, b100);
    assert!(
        (m.level_db - (exact_level(0.2, 1e-6) - 21.0)).abs() < 0.05,
        "{}",
        m.level_db
    );
    // With the 100 Hz amplitude at 0.01 the 8 Hz band wins, unweighted.
    let y: Vec<f64> = sine(n, dt, 0.01, b8.centre_hz(), 0.0)
        .iter()
        .zip(sine(n, dt, 0.01, b100.centre_hz(), 1.0))
        .map(|(a, b)| a + b)
        .collect();
    let m = third_octave_levels(&y, dt, &LevelOptions::default())
        .unwrap()
        .weighted_max(&JGJ_T_170_2009_Z)
        .unwrap();
    assert_eq!(m.band, b8);
    assert!((m.level_db - exact_level(0.01, 1e-6)).abs() < 0.05);
}

#[test]
fn tables_carry_their_source_and_status() {
    for t in [ISO_2631_1985_Z, JGJ_T_170_2009_Z] {
        assert!(!t.provenance.source.is_empty() && !t.provenance.note.is_empty());
        assert!(
            !t.provenance.confirmed,
            "{} values were not read in the standard",
            t.name
        );
        // One entry per band, contiguous.
        let (lo, hi) = t.bands();
        assert_eq!(Band::range(lo, hi).len(), t.entries.len());
        for (b, &(f, _)) in Band::range(lo, hi).iter().zip(t.entries) {
            assert_eq!(b.nominal_hz(), f);
        }
    }
    assert_eq!(
        ISO_2631_1985_Z.weight_db(Band::from_nominal_hz(80.0).unwrap()),
        Some(-20.0)
    );
    assert_eq!(
        JGJ_T_170_2009_Z.weight_db(Band::from_nominal_hz(200.0).unwrap()),
        Some(-36.0)
    );
    assert_eq!(
        JGJ_T_170_2009_Z.weight_db(Band::from_nominal_hz(250.0).unwrap()),
        None
    );
}

#[test]
fn bad_requests_name_the_field_the_value_and_the_allowed_range() {
    let (n, dt) = (3600, 1e-4);
    let x = sine(n, dt, 1.0, 100.0, 0.0);
    let bad_a0 = LevelOptions {
        reference_m_s2: 0.0,
        ..Default::default()
    };
    assert_field(
        third_octave_levels(&x, dt, &bad_a0).unwrap_err(),
        "reference_m_s2",
        "0",
        "> 0",
    );
    let above = LevelOptions {
        highest: Some(Band::from_nominal_hz(1000.0).unwrap()),
        ..Default::default()
    };
    assert_field(
        third_octave_levels(&x, dt, &above).unwrap_err(),
        "bands.highest",
        "1000 Hz",
        "[50 Hz, 800 Hz]",
    );
    let below = LevelOptions {
        lowest: Some(Band::from_nominal_hz(20.0).unwrap()),
        ..Default::default()
    };
    assert_field(
        third_octave_levels(&x, dt, &below).unwrap_err(),
        "bands.lowest",
        "20 Hz",
        "50 Hz",
    );
    let mut nan = x.clone();
    nan[7] = f64::NAN;
    assert_field(
        third_octave_levels(&nan, dt, &LevelOptions::default()).unwrap_err(),
        "signal[7]",
        "NaN",
        "finite",
    );
    // 50 ms at 1e-5 s resolves 400 Hz–8 kHz: no overlap with JGJ/T 170's 4–200 Hz.
    let y = sine(5000, 1e-5, 1.0, 1000.0, 0.0);
    let s = third_octave_levels(&y, 1e-5, &LevelOptions::default()).unwrap();
    assert_field(
        s.weighted_max(&JGJ_T_170_2009_Z).unwrap_err(),
        "spectrum.bands",
        "400 Hz to 8000 Hz",
        "4 Hz to 200 Hz",
    );
}

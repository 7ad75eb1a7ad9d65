//! Zero-phase low-pass filtering of recorded accelerations (docs/model.md §7: peak accelerations are
//! reported also after a stated low-pass filter, as measurements are).
//!
//! The filter is a 4th-order Butterworth low-pass, discretised by the bilinear transform with
//! the cut-off pre-warped (two RBJ biquad sections with `Q = 1/(2 cos(π/8))` and
//! `1/(2 cos(3π/8))`), run forward and backward (zero phase). Its magnitude is therefore exactly
//! `|H|² = 1 / (1 + (tan(πf/fs) / tan(πfc/fs))^8)`: −6 dB at the cut-off. Written by hand: the
//! whole filter is twenty lines, which is less than a dependency.

use std::f64::consts::PI;

#[derive(Debug, Clone, Copy)]
struct Biquad {
    b0: f64,
    b1: f64,
    b2: f64,
    a1: f64,
    a2: f64,
}

impl Biquad {
    fn lowpass(fc_hz: f64, fs_hz: f64, q: f64) -> Biquad {
        let w0 = 2.0 * PI * fc_hz / fs_hz;
        let (s, c) = w0.sin_cos();
        let alpha = s / (2.0 * q);
        let a0 = 1.0 + alpha;
        Biquad {
            b0: (1.0 - c) / 2.0 / a0,
            b1: (1.0 - c) / a0,
            b2: (1.0 - c) / 2.0 / a0,
            a1: -2.0 * c / a0,
            a2: (1.0 - alpha) / a0,
        }
    }

    /// Direct form II transposed, in place, starting from rest at the value `x[0]` (steady state
    /// for a constant input), which keeps the edge transient small. The definition that
    /// [`run_cascade`] fuses (the tests hold it to these bits).
    #[cfg(test)]
    fn run(&self, x: &mut [f64]) {
        let Some(&x0) = x.first() else { return };
        // Steady state for a constant input x0 (DC gain 1): y = x0.
        let mut z1 = x0 * (1.0 - self.b0);
        let mut z2 = x0 * (self.b2 - self.a2);
        for v in x.iter_mut() {
            let input = *v;
            let y = self.b0 * input + z1;
            z1 = self.b1 * input - self.a1 * y + z2;
            z2 = self.b2 * input - self.a2 * y;
            *v = y;
        }
    }
}

/// One biquad's state in direct form II transposed.
#[derive(Debug, Clone, Copy)]
struct Stage {
    f: Biquad,
    z1: f64,
    z2: f64,
}

impl Stage {
    /// At rest at the value `x0` (as [`Biquad::run`] starts).
    fn at_rest(f: Biquad, x0: f64) -> Stage {
        Stage {
            f,
            z1: x0 * (1.0 - f.b0),
            z2: x0 * (f.b2 - f.a2),
        }
    }

    #[inline(always)]
    fn next(&mut self, input: f64) -> f64 {
        let f = &self.f;
        let y = f.b0 * input + self.z1;
        self.z1 = f.b1 * input - f.a1 * y + self.z2;
        self.z2 = f.b2 * input - f.a2 * y;
        y
    }
}

/// `second.run` after `first.run` over `x`, in one pass, forward or (`backward`) from the last
/// sample to the first: the same operations on every sample as the two runs one after the
/// other over `x` (or over `x` reversed), so the same bits, while the two recurrences overlap.
fn run_cascade(first: Biquad, second: Biquad, x: &mut [f64], backward: bool) {
    let n = x.len();
    if n == 0 {
        return;
    }
    let idx = |i: usize| if backward { n - 1 - i } else { i };
    let mut s1 = Stage::at_rest(first, x[idx(0)]);
    // The second stage starts at rest at the first stage's first output.
    let y0 = s1.next(x[idx(0)]);
    let mut s2 = Stage::at_rest(second, y0);
    x[idx(0)] = s2.next(y0);
    if backward {
        for v in x[..n - 1].iter_mut().rev() {
            *v = s2.next(s1.next(*v));
        }
    } else {
        for v in x[1..].iter_mut() {
            *v = s2.next(s1.next(*v));
        }
    }
}

/// Zero-phase 4th-order Butterworth low-pass of `signal` sampled at `fs_hz`, cut-off `fc_hz`.
///
/// The ends are extended by odd reflection over three time constants of the cut-off before
/// filtering (as `scipy.signal.filtfilt` does), so edge transients stay outside the returned
/// samples. A cut-off at or above the Nyquist frequency returns the signal unchanged.
pub fn lowpass_zero_phase(signal: &[f64], fs_hz: f64, fc_hz: f64) -> Vec<f64> {
    let n = signal.len();
    if n < 2 || fc_hz >= 0.5 * fs_hz {
        return signal.to_vec();
    }
    let pad = ((3.0 * fs_hz / fc_hz).ceil() as usize).min(n - 1);
    let mut ext = Vec::with_capacity(n + 2 * pad);
    let (first, last) = (signal[0], signal[n - 1]);
    ext.extend((1..=pad).rev().map(|k| 2.0 * first - signal[k]));
    ext.extend_from_slice(signal);
    ext.extend((1..=pad).map(|k| 2.0 * last - signal[n - 1 - k]));
    let sections = [
        Biquad::lowpass(fc_hz, fs_hz, 1.0 / (2.0 * (PI / 8.0).cos())),
        Biquad::lowpass(fc_hz, fs_hz, 1.0 / (2.0 * (3.0 * PI / 8.0).cos())),
    ];
    // Both sections forward, then both backward (zero phase).
    run_cascade(sections[0], sections[1], &mut ext, false);
    run_cascade(sections[0], sections[1], &mut ext, true);
    ext[pad..pad + n].to_vec()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The filter as two runs of each section, reversing in between: the definition the
    /// fused passes must reproduce bit for bit.
    fn sequential(signal: &[f64], fs_hz: f64, fc_hz: f64) -> Vec<f64> {
        let n = signal.len();
        let pad = ((3.0 * fs_hz / fc_hz).ceil() as usize).min(n - 1);
        let (first, last) = (signal[0], signal[n - 1]);
        let mut ext: Vec<f64> = (1..=pad).rev().map(|k| 2.0 * first - signal[k]).collect();
        ext.extend_from_slice(signal);
        ext.extend((1..=pad).map(|k| 2.0 * last - signal[n - 1 - k]));
        let sections = [
            Biquad::lowpass(fc_hz, fs_hz, 1.0 / (2.0 * (PI / 8.0).cos())),
            Biquad::lowpass(fc_hz, fs_hz, 1.0 / (2.0 * (3.0 * PI / 8.0).cos())),
        ];
        for s in &sections {
            s.run(&mut ext);
        }
        ext.reverse();
        for s in &sections {
            s.run(&mut ext);
        }
        ext.reverse();
        ext[pad..pad + n].to_vec()
    }

    #[test]
    fn the_fused_passes_give_the_bits_of_the_sequential_runs() {
        let bits = |v: &[f64]| v.iter().map(|z| z.to_bits()).collect::<Vec<_>>();
        for (n, fs, fc) in [
            (20_000, 10_000.0, 10.0),
            (5_001, 10_000.0, 500.0),
            (3, 1000.0, 100.0),
            (2, 100.0, 10.0),
        ] {
            let x: Vec<f64> = (0..n)
                .map(|i| (0.013 * i as f64).sin() + 0.3 * (1.7 * i as f64).cos() + 1e-3 * (i % 11) as f64)
                .collect();
            assert_eq!(
                bits(&lowpass_zero_phase(&x, fs, fc)),
                bits(&sequential(&x, fs, fc)),
                "n = {n}, fc = {fc}"
            );
        }
    }

    /// The exact magnitude of the forward–backward filter at frequency f.
    fn gain(f: f64, fc: f64, fs: f64) -> f64 {
        let r = (PI * f / fs).tan() / (PI * fc / fs).tan();
        1.0 / (1.0 + r.powi(8))
    }

    #[test]
    fn sinusoids_are_scaled_by_the_exact_butterworth_magnitude() {
        let (fs, fc) = (10_000.0, 500.0);
        for f in [50.0, 250.0, 500.0, 700.0, 1000.0] {
            let n = 20_000;
            let x: Vec<f64> = (0..n).map(|i| (2.0 * PI * f * i as f64 / fs).sin()).collect();
            let y = lowpass_zero_phase(&x, fs, fc);
            // Compare in the interior (edge transients decay within a few hundred samples):
            // amplitude by least squares against the input sinusoid, phase must be zero.
            let (mut xy, mut xx) = (0.0, 0.0);
            for i in 2000..n - 2000 {
                xy += x[i] * y[i];
                xx += x[i] * x[i];
            }
            let amp = xy / xx;
            let g = gain(f, fc, fs);
            // Exact up to the leakage of the finite record: 1e-4 absolute.
            assert!((amp - g).abs() < 1e-4, "f = {f}: {amp} vs {g}");
            let resid: f64 = (2000..n - 2000).map(|i| (y[i] - g * x[i]).powi(2)).sum::<f64>() / xx;
            assert!(resid < 1e-8, "f = {f}: phase or distortion residual {resid}");
        }
    }

    #[test]
    fn a_constant_passes_unchanged() {
        let x = vec![3.5; 1000];
        let y = lowpass_zero_phase(&x, 1e4, 100.0);
        assert!(y.iter().all(|v| (v - 3.5).abs() < 1e-12));
    }
}

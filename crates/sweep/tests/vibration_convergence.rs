//! docs/vibration.md §16 on a full job: which one-third-octave levels are converged at the
//! default time step and mesh. crh380a on crts2 at 300 km/h over German low 1–50 m on a 130 m
//! track (evaluation window 0.36 … 0.72 s, so bands from 50 Hz): the default (dt 1e-4 s,
//! n_sub 4) against dt 5e-5 s and n_sub 8. Every band up to the default highest band (250 Hz
//! here) moves less than 0.5 dB at every section and layer; the rail level of the band holding
//! the mesh line `n_sub·V/l_s` (513 Hz, the 500 Hz band) does not converge.

use crate::support;

use std::collections::BTreeMap;

use railsweep_sweep::job::outcome::{JobOutput, SpectrumKind};
use railsweep_sweep::job::runner::run_job;
use railsweep_sweep::job::spec::JobSpec;
use railsweep_sweep::job::validate::highest_band;
use serde_json::{json, Value};

fn job(overrides: &[(&str, Value)]) -> JobSpec {
    let raw = json!({
        "vehicle": "crh380a", "track": "crts2", "speed_kmh": 300, "seed": 1,
        "irregularity": {"spectrum": "german_low", "band_m": [1, 50]},
        "layout": {"track_length_m": 130.0},
        "vibration": {"record": "window"}
    });
    support::typed_job_with(&raw, overrides)
}

/// (section, channel, nominal band Hz) → level, dB.
fn levels(out: &JobOutput) -> BTreeMap<(String, String, u64), f64> {
    out.spectra
        .rows
        .iter()
        .filter(|r| r.kind == SpectrumKind::ThirdOctave)
        .map(|r| {
            let b = r.band_hz.unwrap()[0];
            (
                (
                    r.section.to_string(),
                    r.channel.clone(),
                    (b * 10.0).round() as u64,
                ),
                r.level_db.unwrap(),
            )
        })
        .collect()
}

#[test]
fn band_levels_are_converged_up_to_the_default_highest_band() {
    let default = job(&[]);
    let top = highest_band(&default).unwrap();
    assert_eq!(
        top.nominal_hz(),
        250.0,
        "the default rule of docs/vibration.md §16 at 300 km/h"
    );
    let wide = [("vibration.highest_band_hz", json!(800))];
    let coarse = levels(&run_job(&job(&wide)).unwrap());
    let fine = levels(
        &run_job(&job(&[
            wide[0].clone(),
            ("dt_s", json!(5e-5)),
            ("mesh.n_sub", json!(8)),
        ]))
        .unwrap(),
    );
    let mut worst_in = 0.0f64;
    for (k, &l) in &coarse {
        let d = (l - fine[k]).abs();
        if k.2 as f64 / 10.0 <= top.nominal_hz() {
            eprintln!("{k:?}: {l:.2} dB, refined {:+.3} dB", fine[k] - l);
            worst_in = worst_in.max(d);
        }
    }
    eprintln!("worst change up to {top}: {worst_in:.3} dB");
    // The claim (docs/vibration.md §16): < 0.5 dB; measured 0.28 dB on this job (the 250 Hz band).
    assert!(worst_in < 0.5, "a band up to {top} moved {worst_in:.3} dB");
    // The band of the mesh line: measured +19 to +21 dB on this job; 5 dB shows it is not a
    // small-step error.
    for section in ["fastener", "midspan"] {
        let k = (section.to_string(), "rail_acc_ms2".to_string(), 5000);
        let d = coarse[&k] - fine[&k];
        eprintln!("{section} rail 500 Hz: {d:+.2} dB");
        assert!(d > 5.0, "{section}: the 500 Hz band moved only {d:.2} dB");
    }
}

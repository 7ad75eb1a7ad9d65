//! docs/model.md §9.4 and §9.6 on a full job (crh380a on crts2 at 300 km/h over a smooth
//! dip): Newmark and Zhai agree, halving dt and lengthening the track change the peak contact
//! force by less than 0.5 %, and a wheel that leaves the rail over a deep dip is counted and
//! lands again.

use crate::support;

use railsweep_sweep::job::runner::run_job;
use railsweep_sweep::job::spec::JobSpec;
use serde_json::{json, Value};

fn job(overrides: &[(&str, Value)]) -> JobSpec {
    // A 1.5 m, 0.5 mm cosine dip at x = 75 m: every wheel crosses it inside the evaluation
    // window of a 130 m track (window 0.36 s … 0.72 s at 300 km/h).
    let raw = json!({
        "vehicle": "crh380a", "track": "crts2", "speed_kmh": 300,
        "irregularity": {"dip": {"start_m": 75.0, "length_m": 1.5, "depth_m": 0.5e-3}},
        "layout": {"track_length_m": 130.0}
    });
    support::typed_job_with(&raw, overrides)
}

fn peak_force_kn(spec: &JobSpec) -> f64 {
    let out = run_job(spec).unwrap_or_else(|e| panic!("job failed: {e}"));
    out.summary.get("contact_force_max_kn").unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn newmark_and_zhai_agree_on_the_peak_contact_force() {
    // n_sub = 2 keeps Zhai's stable step near 1e-5 s (9.9e-6; n_sub = 4 needs 2.5e-6 s); both methods
    // integrate the same model. Zhai at 8e-6 s is inside its checked limit.
    let newmark = peak_force_kn(&job(&[("mesh.n_sub", json!(2))]));
    let zhai = peak_force_kn(&job(&[
        ("mesh.n_sub", json!(2)),
        ("method", json!("zhai")),
        ("dt_s", json!(8e-6)),
    ]));
    eprintln!(
        "peak contact force: newmark(1e-4) {newmark:.4} kN, zhai(8e-6) {zhai:.4} kN, rel {:.2e}",
        rel(zhai, newmark)
    );
    assert!(
        // Measured 6.9e-5 (an independent implementation: 9e-5); a few times that.
        rel(zhai, newmark) < 3e-4,
        "newmark {newmark} kN vs zhai {zhai} kN"
    );
    // The dip really loads the wheel (P0 = 68.7 kN), so the comparison is not of two statics.
    assert!(newmark > 75.0, "{newmark}");
}

#[test]
fn halving_dt_and_lengthening_the_track_barely_change_the_peak() {
    let base = peak_force_kn(&job(&[]));
    let half_dt = peak_force_kn(&job(&[("dt_s", json!(5e-5))]));
    let longer = peak_force_kn(&job(&[("layout.track_length_m", json!(169.0))]));
    eprintln!(
        "peak contact force: base {base:.4} kN, dt/2 {half_dt:.4} kN ({:.2e}), longer track {longer:.4} kN ({:.2e})",
        rel(half_dt, base),
        rel(longer, base)
    );
    // docs/model.md §9.6 asks for < 0.5 % each;
    // Measured 5.9e-5 for dt/2 and 3.7e-4 for the longer track; a few times each.
    assert!(rel(half_dt, base) < 2.5e-4, "dt/2: {half_dt} vs {base}");
    assert!(rel(longer, base) < 1.5e-3, "longer: {longer} vs {base}");
}

#[test]
fn a_wheel_leaves_the_rail_over_a_deep_dip_and_lands_again() {
    let spec = job(&[(
        "irregularity",
        json!({"dip": {"start_m": 75.0, "length_m": 0.5, "depth_m": 2e-3}}),
    )]);
    let out = run_job(&spec).unwrap();
    let losses = out.summary.get("contact_loss_count").unwrap();
    assert!(
        losses >= 4.0,
        "every wheel should lose contact at least once, counted {losses}"
    );
    assert_eq!(out.summary.get("contact_force_min_kn").unwrap(), 0.0);
    assert_eq!(out.summary.get("wheel_load_reduction_max").unwrap(), 1.0);
    // …and every wheel lands again: after its last sample out of contact it carries load
    // again, and it ends the run on the rail (the rear bogie may still be ringing, so the
    // end value is only required to be a real contact, not P0).
    let p0 = out.summary.get("p0_kn").unwrap();
    for w in 1..=4 {
        let col = out.history.column(&format!("contact_force_w{w}_kn")).unwrap();
        let last_off = col
            .iter()
            .rposition(|&p| p == 0.0)
            .unwrap_or_else(|| panic!("wheel {w} never left the rail"));
        assert!(last_off + 1 < col.len(), "wheel {w} never landed");
        let after = &col[last_off + 1..];
        assert!(after.iter().all(|&p| p > 0.0));
        let end = *col.last().unwrap();
        assert!(end > 0.2 * p0, "wheel {w} ends at {end} kN (P0 {p0})");
    }
}

//! Trains through the real binary (docs/model.md §12): a sweep over jobs of one and two cars has
//! one summary schema (per-car columns up to 16 cars, null beyond a job's cars), `plan` reports
//! each job's cars, DOFs and steps, and bad trains are refused with exit 2 naming the field, the
//! value and what is allowed — by `simulate` and by `plan`.

use serde_json::{json, Value};

use crate::common::{
    assert_refused as refused, railsweep_ok, run_sweep, simulate_job as simulate, write_sweep, TempDir,
};

/// A fast train job: smooth CRTS II, n_sub 2, dt 5e-4 s (no irregularity to resolve), two
/// short cars (21 m, the shortest a CRH380A allows is 20.86 m).
fn train_job(vehicle: Value) -> Value {
    json!({"vehicle": vehicle, "track": "crts2", "speed_kmh": 300, "irregularity": "none",
           "dt_s": 5e-4, "mesh": {"n_sub": 2}})
}

fn two_cars() -> Value {
    json!({"train": {"cars": ["crh380a", {"preset": "crh380a", "car_body_mass_kg": 40000.0}], "car_length_m": [21.0, 21.0]}})
}

#[test]
fn a_sweep_of_one_and_two_cars_has_one_schema_and_plan_reports_the_sizes() {
    let dir = TempDir::new("train-sweep");
    let sweep = json!({
        "base": train_job(json!("crh380a")),
        "axes": {"vehicle": ["crh380a", two_cars()]},
        "output": {"histories": false}
    });
    let path = write_sweep(&dir, "s.json", &sweep);
    let o = railsweep_ok(dir.path(), &["plan", path.to_str().unwrap()], 0);
    let text = String::from_utf8_lossy(&o.stdout);
    // Job 0: one car on the default 199.55 m track (307 bays, 615 stations of 6 DOFs);
    // job 1: two cars (41 m from first to last wheel) on 2·(20 + 10 + 2·41) + 50 = 274 m →
    // 421 bays = 273.65 m, 843 stations.
    let rows: Vec<Vec<&str>> = text
        .lines()
        .skip_while(|l| !l.trim_start().starts_with("job_id"))
        .skip(1)
        .map(|l| l.split_whitespace().collect())
        .collect();
    assert_eq!(rows.len(), 2, "{text}");
    assert_eq!(&rows[0][3..5], &["1", &(10 + 6 * 615).to_string()], "{text}");
    assert_eq!(&rows[1][3..5], &["2", &(20 + 6 * 843).to_string()], "{text}");
    // Steps: to the window's close, (L − 30 − (20 + S)) / V / dt.
    let steps = |l: f64, s: f64| ((l - 30.0 - 20.0 - s) / (300.0 / 3.6) / 5e-4 - 1e-9).ceil() as u64;
    assert_eq!(rows[0][5], steps(199.55, 20.0).to_string(), "{text}");
    assert_eq!(rows[1][5], steps(421.0 * 0.65, 41.0).to_string(), "{text}");

    let out = dir.join("out");
    run_sweep(dir.path(), &path, &out, &[], 0);
    // Both rows in one summary.parquet: read back through the crate's own reader.
    let table = railsweep_sweep::output::read::SweepOutput::open(&out)
        .unwrap()
        .summary;
    let col = |name: &str| table.numbers(name).unwrap_or_else(|e| panic!("{name}: {e}"));
    assert_eq!(col("n_cars"), vec![Some(1.0), Some(2.0)]);
    assert_eq!(col("car2_contact_force_max_kn")[0], None);
    assert!(col("car2_contact_force_max_kn")[1].is_some());
    assert_eq!(col("car16_carbody_wz_max"), vec![None, None]);
    // The lighter second car: the train's smallest static force is its car 2's.
    let min = col("contact_force_min_kn")[1].unwrap();
    assert_eq!(Some(min), col("car2_contact_force_min_kn")[1]);
    assert_eq!(col("contact_force_min_car")[1], Some(2.0));
}

#[test]
fn bad_trains_are_refused_naming_field_value_and_what_is_allowed() {
    refused(
        "train-empty",
        train_job(json!({"train": {"cars": [], "car_length_m": 25.0}})),
        &["vehicle.train.cars = []", "a list of 1 to 16 cars"],
    );
    refused(
        "train-short-car",
        train_job(json!({"train": {"cars": ["crh380a", "crh380a"], "car_length_m": [25.0, 19.5]}})),
        &["vehicle.train.car_length_m[1] = 19.5", ">= 20.860 m", "axle span"],
    );
    refused(
        "train-short-cars",
        train_job(json!({"train": {"cars": ["crh380a", "crh380a"], "car_length_m": 12}})),
        &["vehicle.train.car_length_m = 12", ">= 20.860 m"],
    );
    refused(
        "train-unknown-preset",
        train_job(json!({"train": {"cars": ["crh380a", "ice3"], "car_length_m": 25.0}})),
        &["vehicle.train.cars[1]", "ice3", "crh380a", "crh380a_8car"],
    );
    refused(
        "train-lengths",
        train_job(json!({"train": {"cars": ["crh380a", "crh380a"], "car_length_m": [25.0]}})),
        &[
            "vehicle.train.car_length_m = 1 lengths",
            "one length per car (2 cars)",
        ],
    );
    let mut short = train_job(json!("crh380a_8car"));
    short["layout"] = json!({"track_length_m": 300.0});
    refused(
        "train-short-track",
        short,
        // 196.5 m from first to last wheel: 20 + 2·196.5 + 10 + 30 = 453 m.
        &["layout.track_length_m = 299.6", "> 453.000 m", "train"],
    );
    refused(
        "vehicle-unknown-preset",
        train_job(json!("ice3")),
        &["ice3", "crh380a", "crh380a_8car"],
    );
}

#[test]
fn a_track_that_cannot_hold_the_whole_passage_is_refused_with_the_length_needed() {
    // The window exists on 200 m for two 21 m cars (needed > 20 + 2·41 + 10 + 30 = 142 m), but
    // the passage over mid-track needs 2·(20 + 10 + 2·41) = 224 m: refused at run time.
    let mut job = train_job(two_cars());
    job["layout"] = json!({"track_length_m": 200.0});
    let o = simulate("train-passage", &job);
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "{err}");
    for n in [
        "layout.track_length_m = 199.55",
        "2-car train",
        "a track of at least 224.000 m",
    ] {
        assert!(err.contains(n), "`{n}` not in: {err}");
    }
}

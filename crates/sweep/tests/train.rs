//! Trains through the whole job (docs/model.md §12): two cars so far apart that only the track
//! links them give the leading car the single vehicle's contact forces until the second car
//! arrives at the irregularity; a train of one car is the single vehicle to the bit; the slab
//! acceleration of an 8-car train on smooth track has its strongest low-frequency lines at
//! multiples of V / L_car; every wheel's history is there when asked for.
//!
//! Cost: the tests use n_sub = 2 and larger time steps where the oracle allows (said at each).

use crate::support;

use railsweep_sweep::job::runner::run_job;
use railsweep_sweep::job::spec::JobSpec;
use serde_json::{json, Value};

fn job(raw: Value) -> JobSpec {
    support::typed_job(&raw)
}

/// Two CRH380A cars 50 m apart (coupler to coupler, 30 m from axle to axle) on a 300 m CRTS II
/// track over German low irregularity, through the whole job, against the leading car alone at
/// the same place on the same track: close, not equal (the track couples them, see
/// [`far_apart_cars_do_not_feel_each_other`]), and the train's columns are the extremes over
/// both cars.
#[test]
fn two_cars_through_a_job_and_their_summary_columns() {
    // dt 2e-4 s carries the 1 m wavelength at 300 km/h with 60 steps a period (the check asks
    // 10); n_sub 2: both runs integrate the same model, which is all the oracle needs.
    let common = json!({
        "track": "crts2", "speed_kmh": 300, "seed": 11, "dt_s": 2e-4, "mesh": {"n_sub": 2},
        "irregularity": {"spectrum": "german_low", "band_m": [1, 50]},
        "output": {"history_stride": 1},
        // One section inside the train's passage (the window covers it, docs/model.md §12).
        "vibration": {"sections": [{"name": "fastener", "x_m": 185.0}]}
    });
    let with = |vehicle: Value, rear: f64| {
        let mut raw = common.clone();
        raw["vehicle"] = vehicle;
        raw["layout"] = json!({"track_length_m": 300.0, "rear_wheel_start_m": rear});
        job(raw)
    };
    let train = with(
        json!({"train": {"cars": ["crh380a", "crh380a"], "car_length_m": 50.0}}),
        20.0,
    );
    // The leading car's rear wheel starts 50 m ahead of the second car's.
    let single = with(json!("crh380a"), 70.0);
    let a = run_job(&train).unwrap();
    let b = run_job(&single).unwrap();
    let t = a.history.column("t_s").unwrap();
    assert_eq!(t, b.history.column("t_s").unwrap(), "the same steps");
    // The second car's front wheel reaches the lead-in (the leading car's front wheel's start)
    // after travelling 50 m: from then on it shakes the track 30 m behind the leading car.
    let v = 300.0 / 3.6;
    let arrives_s = 50.0 / v;
    let p0 = 68.7e3;
    let (mut before, mut after) = (0.0f64, 0.0f64);
    for w in 1..=4 {
        let name = format!("contact_force_w{w}_kn");
        let (fa, fb) = (a.history.column(&name).unwrap(), b.history.column(&name).unwrap());
        for ((&ti, &x), &y) in t.iter().zip(fa).zip(fb) {
            let d = (x - y).abs() / y.abs().max(1e-3 * p0 / 1e3);
            if ti < arrives_s {
                before = before.max(d);
            } else {
                after = after.max(d);
            }
        }
    }
    eprintln!("leading car vs single vehicle: max relative difference {before:.3e} before the second car arrives, {after:.3e} after");
    // Measured 1.1e-3: the second car's start-up transient (from the static to the moving
    // deflection bowl) reaches the leading car 30 m ahead through the track. Far apart, the
    // same comparison holds to 1e-6 (far_apart_cars_do_not_feel_each_other).
    assert!(before <= 5e-3, "{before}");
    // The forces really vary (the irregularity loads the wheels), so the comparison is not of
    // two statics.
    let f1 = b.history.column("contact_force_w1_kn").unwrap();
    let spread = f1.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
        - f1.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(spread > 5.0, "{spread} kN");
    // Train-wide columns: the extreme over both cars' wheels, each car's own columns.
    let s = &a.summary;
    let max = s.get("contact_force_max_kn").unwrap();
    let c1 = s.get("car1_contact_force_max_kn").unwrap();
    let c2 = s.get("car2_contact_force_max_kn").unwrap();
    assert_eq!(max, c1.max(c2));
    let car = s.get("contact_force_max_car").unwrap() as usize;
    assert_eq!(max, if car == 1 { c1 } else { c2 });
    assert_eq!(s.get("n_cars"), Some(2.0));
    assert_eq!(s.get("car3_contact_force_max_kn"), None);
    let min = s.get("contact_force_min_kn").unwrap();
    assert_eq!(
        min,
        s.get("car1_contact_force_min_kn")
            .unwrap()
            .min(s.get("car2_contact_force_min_kn").unwrap())
    );
    assert_eq!(
        s.get("n_dof"),
        Some((20 + 6 * (300.0f64 / 0.65).floor() as usize * 2 + 6) as f64)
    );
}

#[test]
fn a_train_of_one_car_is_the_single_vehicle_to_the_bit() {
    let base = json!({"track": "crts2", "speed_kmh": 300, "seed": 3, "mesh": {"n_sub": 2},
                      "irregularity": {"spectrum": "german_low", "band_m": [1, 50]},
                      "layout": {"track_length_m": 130.0}});
    let mut one = base.clone();
    one["vehicle"] = json!({"train": {"cars": ["crh380a"], "car_length_m": 25.0}});
    let mut single = base;
    single["vehicle"] = json!("crh380a");
    let a = run_job(&job(one)).unwrap();
    let b = run_job(&job(single)).unwrap();
    for ((c, x), (_, y)) in a.summary.cells().zip(b.summary.cells()) {
        if c.role != railsweep_sweep::job::schema::Role::Timing {
            assert_eq!(x, y, "{}", c.name);
        }
    }
    // Bit for bit (NaN, the subgrade strain without a thickness, compared as bits).
    assert_eq!(a.history.columns.len(), b.history.columns.len());
    for ((na, xa), (nb, xb)) in a.history.columns.iter().zip(&b.history.columns) {
        assert_eq!(na, nb);
        assert!(
            xa.iter().map(|v| v.to_bits()).eq(xb.iter().map(|v| v.to_bits())),
            "history {na}"
        );
    }
    // The per-car columns of a single vehicle are its run-wide ones (the same samples).
    let s = &b.summary;
    assert_eq!(s.get("car1_contact_force_max_kn"), s.get("contact_force_max_kn"));
    assert_eq!(s.get("car1_contact_force_min_kn"), s.get("contact_force_min_kn"));
    assert_eq!(s.get("car1_carbody_aw_max_ms2"), s.get("carbody_aw_max_ms2"));
    assert_eq!(s.get("car1_carbody_wz_max"), s.get("carbody_wz_max"));
    assert_eq!(s.get("n_cars"), Some(1.0));
}

/// The slab acceleration at the observation section of a train of 8 equal cars (25 m) at
/// 300 km/h on smooth CRTS II: the passing loads repeat every car length, so the strongest lines
/// of its spectrum below 8·V/L lie at multiples of V/L = 3.33 Hz, within the resolution of the
/// record.
#[test]
fn an_8_car_train_shakes_the_slab_at_multiples_of_v_over_the_car_length() {
    // n_sub 2 and dt 5e-4 s: the lines sit below 30 Hz (≥ 60 steps a period; the mesh line
    // 2·V/l_s = 256 Hz is far above). The default track of this 8-car train (890 m, 889.2 m on whole bays).
    // RAILSWEEP_TRAIN_DEFAULT_MESH=1 runs the same check at the default n_sub 4, dt 1e-4 s
    // (about 4 min of wall time on the 2 shared cores of the development machine).
    let default_mesh = std::env::var_os("RAILSWEEP_TRAIN_DEFAULT_MESH").is_some();
    let (n_sub, dt_s) = if default_mesh { (4, 1e-4) } else { (2, 5e-4) };
    let spec = job(json!({
        "vehicle": {"train": {"cars": vec!["crh380a"; 8], "car_length_m": 25.0}},
        "track": "crts2", "speed_kmh": 300, "dt_s": dt_s, "mesh": {"n_sub": n_sub},
        "output": {"history_stride": 1, "history_every_wheel": true}
    }));
    let started = std::time::Instant::now();
    let out = run_job(&spec).unwrap();
    eprintln!(
        "8-car job (n_sub {n_sub}, dt {dt_s} s): {:.1} s wall",
        started.elapsed().as_secs_f64()
    );
    let s = &out.summary;
    assert_eq!(s.get("n_cars"), Some(8.0));
    let length = s.get("track_length_m").unwrap();
    assert!((850.0..=902.0).contains(&length), "{length}");
    // Every wheel's history with history_every_wheel (cars 2–8; car 1's are the channels).
    assert!(out.history.column("car8_contact_force_w4_kn").is_some());
    assert_eq!(
        out.history.column("car2_contact_force_w1_kn").unwrap().len(),
        out.history.n_rows()
    );
    let t = out.history.column("t_s").unwrap();
    let acc = out.history.column("slab_acc_ms2").unwrap();
    let (open, close) = (s.get("window_open_s").unwrap(), s.get("window_close_s").unwrap());
    let rec: Vec<(f64, f64)> = t
        .iter()
        .zip(acc)
        .filter(|(&t, _)| t >= open && t <= close)
        .map(|(&t, &a)| (t, a))
        .collect();
    let n = rec.len();
    let dt = spec.dt_s;
    let duration = n as f64 * dt;
    // Hann-windowed amplitude spectrum on a fine grid (0.02 Hz), f < 8·V/L.
    let v = 300.0 / 3.6;
    let f_line = v / 25.0;
    let df = 0.02;
    let spectrum: Vec<(f64, f64)> = (1..((8.0 * f_line) / df) as usize)
        .map(|i| {
            let f = i as f64 * df;
            let (mut re, mut im) = (0.0, 0.0);
            for (k, (_, a)) in rec.iter().enumerate() {
                let w = 0.5 - 0.5 * (2.0 * std::f64::consts::PI * k as f64 / n as f64).cos();
                let ph = 2.0 * std::f64::consts::PI * f * k as f64 * dt;
                re += w * a * ph.cos();
                im -= w * a * ph.sin();
            }
            (f, (re * re + im * im).sqrt())
        })
        .collect();
    // Local maxima, strongest first.
    let mut peaks: Vec<(f64, f64)> = (1..spectrum.len() - 1)
        .filter(|&i| spectrum[i].1 > spectrum[i - 1].1 && spectrum[i].1 >= spectrum[i + 1].1)
        .map(|i| spectrum[i])
        .collect();
    peaks.sort_by(|a, b| b.1.total_cmp(&a.1));
    let resolution = 1.0 / duration;
    eprintln!(
        "record {duration:.2} s (resolution {resolution:.3} Hz), V/L = {f_line:.4} Hz; strongest lines: {:?}",
        peaks
            .iter()
            .take(6)
            .map(|(f, a)| format!("{f:.2} Hz ({a:.3e})"))
            .collect::<Vec<_>>()
    );
    for &(f, _) in peaks.iter().take(6) {
        let k = (f / f_line).round();
        assert!(
            k >= 1.0 && (f - k * f_line).abs() <= resolution,
            "a line at {f} Hz is not a multiple of {f_line} Hz within {resolution} Hz"
        );
    }
}

/// The first four coupling forces (the leading car's wheels).
struct LeadForces;

impl railsweep_integrator::Probe for LeadForces {
    fn n_channels(&self) -> usize {
        4
    }
    fn eval(&self, state: &railsweep_integrator::StateView<'_>, out: &mut [f64]) {
        out.copy_from_slice(&state.coupling_force[..4]);
    }
}

/// The leading car's four contact forces over `seconds` at 300 km/h, German low 1–50 m (seed
/// 11) on CRTS II (n_sub 2, dt 2e-4 s), the leading car's rear wheel at 30 m: alone, or with a
/// second car whose centre is `sep` m behind the leading car's. Built from the model directly:
/// a job's layout would need a track for the whole train's passage.
fn lead_forces(d: f64, second: bool, seconds: f64) -> Vec<f64> {
    use railsweep_integrator::{run, HistoryRecorder, Newmark, NewtonOptions, Recorder, State, Stepper};
    use railsweep_model::coupled::CoupledSystem;
    use railsweep_model::irregularity::{GeneratedProfile, IrregularitySpec, Profile, Ramp, RampedProfile};
    use railsweep_model::train::Train;
    let v = railsweep_model::presets::crh380a();
    let speed = 300.0 / 3.6;
    // Whole fastener bays (0.65 m); the same track for both runs.
    let length = ((30.0 + d + 80.0) / 0.65f64).floor() * 0.65;
    let train = if second {
        Train::new(vec![v.clone(); 2], vec![d; 2]).unwrap()
    } else {
        Train::single(v.clone())
    };
    // The second car's rear wheel at 30 m, the leading car's d m ahead.
    let lead_centre = 30.0 + 10.0 + d;
    let starts: Vec<f64> = train.wheel_offsets_m().iter().map(|o| lead_centre + o).collect();
    let spec: IrregularitySpec =
        serde_json::from_value(json!({"spectrum": "german_low", "band_m": [1, 50]})).unwrap();
    let profile = Profile::Generated(GeneratedProfile::generate(&spec, 11, length).unwrap());
    let profile = RampedProfile::new(profile, Ramp::new(starts[0], 10.0).unwrap()).unwrap();
    let track = railsweep_model::track::Track::new(&railsweep_model::presets::crts2(), 2, length).unwrap();
    let sys = CoupledSystem::new_train(
        &train,
        track,
        Default::default(),
        speed,
        &starts,
        seconds,
        profile,
    )
    .unwrap();
    let st = railsweep_model::equilibrium::static_equilibrium(&sys).unwrap();
    let mut state = State::for_system(&sys);
    state.x.copy_from_slice(&st.x);
    let dt = 2e-4;
    let mut nm = Newmark::new(&sys, dt, NewtonOptions::with_force_scale(sys.p0_min_n())).unwrap();
    nm.initialise(&sys, &mut state);
    let n = (seconds / dt).round() as usize;
    let mut rec = HistoryRecorder::new(LeadForces, n, 1);
    {
        let mut recs: [&mut dyn Recorder; 1] = [&mut rec];
        run(&sys, &mut nm, &mut state, n, &mut recs, None);
    }
    (0..4).flat_map(|c| rec.channel(c).collect::<Vec<_>>()).collect()
}

/// docs/model.md §12, the decoupling oracle: the second car 1180 m behind the first (car centres
/// 1200 m apart), so that nothing it does reaches the leading car within the 0.5 s compared
/// ("until the second car arrives"): the leading car's contact forces are the single vehicle's
/// to 1e-6 relative. Measured 6.6e-11 at 1200 m (the rounding of two differently numbered
/// solves); at 600 m the second car's start-up transient arrives within 0.5 s (4.2e-6), at
/// 150 m 1.8e-4: the cars are coupled through the track, and only through it.
#[test]
fn far_apart_cars_do_not_feel_each_other() {
    let sep = 1200.0;
    let a = lead_forces(sep, true, 0.5);
    let b = lead_forces(sep, false, 0.5);
    let d = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).abs() / y.abs())
        .fold(0.0, f64::max);
    eprintln!("separation {sep} m: max relative difference {d:.3e}");
    assert!(d <= 1e-6, "{d}");
    // The forces vary (the irregularity loads the wheels): the comparison is not of statics.
    let spread =
        b.iter().cloned().fold(f64::NEG_INFINITY, f64::max) - b.iter().cloned().fold(f64::INFINITY, f64::min);
    assert!(spread > 5e3, "{spread} N");
}

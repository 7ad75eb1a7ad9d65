//! docs/model.md §12 on a train: the static state carries `Σ_k 4 P0_k` (N · 4 P0 for N equal
//! cars) through every layer of the track, every wheel carries its car's `P0`, the complete
//! nonlinear static equations hold, and a train of one car is the single vehicle to the bit.

use crate::support;

use railsweep_integrator::System as _;
use railsweep_model::coupled::{CoupledSystem, RunLayout};
use railsweep_model::equilibrium::{residual, static_equilibrium};
use railsweep_model::irregularity::{Profile, Ramp, RampedProfile};
use railsweep_model::params::ContactKind;
use railsweep_model::presets;
use railsweep_model::track::Track;
use railsweep_model::train::Train;
use support::{assert_layers_carry, layer_loads};

fn system(train: &Train, track: &str, length_m: f64) -> CoupledSystem {
    let tp = presets::track(track).unwrap();
    let speed = 300.0 / 3.6;
    let times = RunLayout::default().train_times(train, length_m, speed).unwrap();
    let track = Track::new(&tp, 2, length_m).unwrap();
    let profile = RampedProfile::new(Profile::Smooth, Ramp::new(times.ramp_start_m, 10.0).unwrap()).unwrap();
    CoupledSystem::new_train(
        train,
        track,
        ContactKind::Worn,
        speed,
        &times.wheel_start_m,
        times.window_close_s,
        profile,
    )
    .unwrap()
}

#[test]
fn every_layer_carries_the_whole_trains_weight() {
    // Three CRH380A cars and one China Star power car (different P0), on both slab kinds.
    let mut cars = vec![presets::crh380a(); 3];
    cars.push(presets::china_star());
    let train = Train::new(cars, vec![26.5, 25.0, 25.0, 22.0]).unwrap();
    for (track_name, length) in [("crts2", 260.0), ("crts1", 5.032 * 52.0)] {
        let sys = system(&train, track_name, length);
        assert_eq!(sys.n_couplings(), 16);
        assert_eq!(sys.track_offset(), 40);
        let st = static_equilibrium(&sys).unwrap();
        // Every wheel carries its own car's P0 (each car is statically determinate).
        for (j, p) in st.contact_force_n.iter().enumerate() {
            let p0 = train.p0_n(j / 4);
            assert!((p - p0).abs() <= 1e-9 * p0, "wheel {j}: {p} vs {p0}");
        }
        let worst = residual(&sys, &st.x).iter().fold(0.0f64, |m, r| m.max(r.abs()));
        assert!(worst <= 1e-9 * sys.p0_n(), "residual {worst} N");
        let track = sys.track();
        let u = &st.x[sys.track_offset()..];
        let load = train.rail_load_n();
        let expected = 12.0 * presets::crh380a().static_wheel_load_n()
            + 4.0 * presets::china_star().static_wheel_load_n();
        assert!((load - expected).abs() <= 1e-9 * expected);
        // Rounding of the banded solve: measured ≤ 2e-12 of the load; 1e-9 allowed, as for
        // the single vehicle.
        assert_layers_carry(track_name, &layer_loads(track, u), load, 1e-9);
    }
}

#[test]
fn a_train_of_one_car_is_the_single_vehicle_to_the_bit() {
    let v = presets::crh380a();
    let tp = presets::crts2();
    let (length, speed) = (130.0, 300.0 / 3.6);
    let one = Train::new(vec![v.clone()], vec![25.0]).unwrap();
    let t1 = RunLayout::default().times(&v, length, speed).unwrap();
    let t2 = RunLayout::default().train_times(&one, length, speed).unwrap();
    assert_eq!(t1, t2);
    let profile = || RampedProfile::new(Profile::Smooth, Ramp::new(t1.ramp_start_m, 10.0).unwrap()).unwrap();
    let a = CoupledSystem::new(
        &v,
        Track::new(&tp, 2, length).unwrap(),
        ContactKind::Worn,
        speed,
        t1.wheel_start_m.clone().try_into().unwrap(),
        t1.window_close_s,
        profile(),
    )
    .unwrap();
    let b = CoupledSystem::new_train(
        &one,
        Track::new(&tp, 2, length).unwrap(),
        ContactKind::Worn,
        speed,
        &t2.wheel_start_m,
        t2.window_close_s,
        profile(),
    )
    .unwrap();
    assert_eq!(a.stiffness(), b.stiffness());
    assert_eq!(a.mass(), b.mass());
    assert_eq!(a.coupling_dofs(), b.coupling_dofs());
    assert_eq!(a.block_partition(), b.block_partition());
    assert_eq!(static_equilibrium(&a).unwrap(), static_equilibrium(&b).unwrap());
}

#[test]
fn each_car_is_its_own_block_and_the_matrices_are_block_diagonal() {
    let train = Train::new(vec![presets::crh380a(); 3], vec![25.0; 3]).unwrap();
    let sys = system(&train, "crts2", 260.0);
    let sizes = sys.block_partition().unwrap();
    assert_eq!(&sizes[..4], &[10, 10, 10, 6]);
    // No entry couples two cars, or a car and the track.
    let k = sys.stiffness();
    for i in 0..30 {
        for j in 0..i {
            if i / 10 != j / 10 {
                assert_eq!(k.get(i, j), 0.0, "K[{i}][{j}]");
            }
        }
    }
    for i in 30..30 + k.kd() {
        for j in i.saturating_sub(k.kd())..30 {
            assert_eq!(k.get(i, j), 0.0, "K[{i}][{j}]");
        }
    }
}

#[test]
fn a_track_too_short_for_the_train_names_the_length_needed() {
    let train = Train::new(vec![presets::crh380a(); 8], vec![25.0; 8]).unwrap();
    let err = RunLayout::default()
        .train_times(&train, 200.0, 80.0)
        .unwrap_err()
        .to_string();
    // The train is 195 m from first to last wheel: the last wheel starts at 20 m and must pass
    // the 10 m lead-in ahead of the first (195 + 10 m) before the first reaches the last 30 m:
    // 20 + 2·195 + 10 + 30 = 450 m are needed.
    assert!(
        err.contains("layout.track_length_m") && err.contains("> 450.000 m") && err.contains("train"),
        "{err}"
    );
}

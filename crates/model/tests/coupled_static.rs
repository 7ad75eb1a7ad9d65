//! docs/model.md §9.3 on the full coupled system: the static state under gravity carries exactly
//! `P0` on every wheel and satisfies the complete nonlinear static equations.

use crate::support;

use railsweep_integrator::System as _;
use railsweep_model::coupled::{CoupledSystem, RunLayout};
use railsweep_model::equilibrium::{residual, static_equilibrium};
use railsweep_model::irregularity::{Profile, Ramp, RampedProfile};
use railsweep_model::params::ContactKind;
use railsweep_model::presets;
use railsweep_model::response::{ch, ResponseChannels, N_CHANNELS};
use railsweep_model::track::Track;
use railsweep_model::ModelError;
use support::{assert_layers_carry, layer_loads};

fn system(vehicle: &str, track: &str, length_m: f64, contact: ContactKind) -> CoupledSystem {
    let v = presets::vehicle(vehicle).unwrap();
    let tp = presets::track(track).unwrap();
    let speed = 300.0 / 3.6;
    let times = RunLayout::default().times(&v, length_m, speed).unwrap();
    let track = Track::new(&tp, 4, length_m).unwrap();
    let profile = RampedProfile::new(Profile::Smooth, Ramp::new(times.ramp_start_m, 10.0).unwrap()).unwrap();
    CoupledSystem::new(
        &v,
        track,
        contact,
        speed,
        times.wheel_start_m.clone().try_into().unwrap(),
        times.window_close_s,
        profile,
    )
    .unwrap()
}

#[test]
fn static_contact_forces_equal_p0() {
    for (vehicle, track, length) in [
        ("crh380a", "crts2", 130.0),
        ("china_star", "crts1", 8.0 * 0.629 * 26.0),
    ] {
        for contact in [ContactKind::Worn, ContactKind::Conical, ContactKind::Linearised] {
            let sys = system(vehicle, track, length, contact);
            let st = static_equilibrium(&sys).unwrap();
            // The statics of the half vehicle by hand (docs/model.md §1): the car body's half
            // weight splits equally between the bogies, each bogie's between its wheelsets.
            let v = presets::vehicle(vehicle).unwrap();
            let p0 = (v.car_body_mass_kg / 8.0 + v.bogie_mass_kg / 4.0 + v.wheelset_mass_kg / 2.0) * 9.81;
            for j in 0..4 {
                // The force the contact law gives for the solved state's compression (not the
                // force the solver started from): P_j = P0 to 1e-9 relative (docs/model.md §9.3).
                let (p, _) = sys.coupling_force(j, sys.gap(j, 0.0).eval(&st.x));
                assert!(
                    (p - p0).abs() <= 1e-9 * p0,
                    "{vehicle}/{track} {contact:?} wheel {j}: {p} vs {p0}"
                );
            }
            let r = residual(&sys, &st.x);
            let worst = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            // Every DOF in equilibrium to 1e-9 P0 (rounding of one banded solve).
            assert!(worst <= 1e-9 * p0, "{vehicle}/{track}: static residual {worst} N");
            // The rail under a wheel deflects downward, the wheel sits δ0 below the rail.
            let w_rail = sys.rail_deflection_under_wheel(0, 0.0, &st.x);
            assert!(w_rail > 0.0);
            let delta = st.x[railsweep_model::vehicle::WHEELSET_Z[0]] - w_rail;
            let d0 = sys.contact().static_compression_m();
            assert!((delta - d0).abs() <= 1e-12, "{delta} vs {d0}");
        }
    }
}

#[test]
fn a_wheel_that_would_leave_the_track_is_refused() {
    let v = presets::crh380a();
    let speed = 300.0 / 3.6;
    let length = 130.0;
    let track = Track::new(&presets::crts2(), 4, length).unwrap();
    let profile = RampedProfile::new(Profile::Smooth, Ramp::new(40.0, 10.0).unwrap()).unwrap();
    // Run long enough for the front wheel to pass x = L.
    let err = CoupledSystem::new(
        &v,
        track,
        ContactKind::Worn,
        speed,
        [40.0, 37.5, 22.5, 20.0],
        2.0,
        profile,
    )
    .unwrap_err();
    assert!(
        matches!(err, ModelError::WheelOutsideTrack { wheel: 1, .. }),
        "{err}"
    );
    assert!(err.to_string().contains("outside the track"), "{err}");
}

#[test]
fn a_track_too_short_for_the_layout_is_refused() {
    let v = presets::crh380a();
    let err = RunLayout::default()
        .times(&v, 60.0, 80.0)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("layout.track_length_m") && err.contains("60"),
        "{err}"
    );
}

#[test]
fn every_layer_carries_the_four_wheel_loads_and_the_stresses_follow_the_material_laws() {
    // Static vertical equilibrium of the track (its own weight is not applied, docs/model.md §2):
    // the rail pads, the CA mortar and the subgrade each carry exactly the four wheel loads.
    // This pins the pad force, mortar and subgrade responses against statics, independently of
    // the assembly.
    for (track_name, length) in [("crts2", 130.0), ("crts1", 8.0 * 0.629 * 26.0)] {
        let sys = system("crh380a", track_name, length, ContactKind::Worn);
        let st = static_equilibrium(&sys).unwrap();
        let track = sys.track();
        let u = &st.x[railsweep_model::vehicle::N_VEHICLE_DOF..];
        let p = track.params();
        let load = 4.0 * sys.p0_n();
        // Rounding of the banded solve: 1e-9 of the load.
        assert_layers_carry(track_name, &layer_loads(track, u), load, 1e-9);
        // The response channels: mortar stress = E_ca × strain and subgrade stress = K30 × w_b
        // (the channels compute them through the half-width layer stiffnesses instead).
        let probe = ResponseChannels::new(&sys);
        let mut out = vec![0.0; N_CHANNELS];
        let zero = vec![0.0; st.x.len()];
        probe.eval(&st.x, &zero, &zero, &st.contact_force_n, &mut out);
        let e = p.ca_mortar.youngs_modulus_pa * out[ch::ca_mortar_strain];
        assert!(
            (out[ch::ca_mortar_stress] - e).abs() <= 1e-12 * e.abs(),
            "{track_name}"
        );
        let k30 = p.subgrade.k30_n_per_m3 * out[ch::base_disp];
        assert!(
            (out[ch::subgrade_stress] - k30).abs() <= 1e-12 * k30.abs(),
            "{track_name}"
        );
        let pad = p.rail_pad.stiffness_n_per_m * (out[ch::rail_disp] - out[ch::slab_disp]);
        assert!(
            (out[ch::pad_force] - pad).abs() <= 1e-12 * pad.abs(),
            "{track_name}"
        );
    }
}

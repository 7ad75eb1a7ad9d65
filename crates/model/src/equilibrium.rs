//! Static equilibrium of the vehicle (or train) on the track under gravity (docs/model.md §6: every run starts
//! from it).
//!
//! The half vehicle is statically determinate: the car body rests on two secondary springs,
//! each bogie on two primary springs, so every wheel carries exactly the static load `P0`
//! whatever the track does. The nonlinear contact then only sets the compression
//! `δ0 = G P0^{2/3}` (or the linearised law's equivalent, the same by construction), and the
//! equilibrium follows in three exact steps: the track deflection under the four loads `P0`
//! (one banded Cholesky solve), the wheelsets at `w_r + η + r + δ0` (r the wheel's out-of-roundness, crate::wheel), and the sprung masses on their
//! suspension. [`residual`] evaluates the complete nonlinear static equations independently of
//! this argument, and the tests hold it to 1e-9 `P0`.

use railsweep_integrator::{BandCholesky, System};

use crate::coupled::CoupledSystem;
use crate::error::ModelError;
use crate::vehicle::{VehicleMatrices, N_VEHICLE_DOF, WHEELSET_Z};

/// The static state: global displacements and the contact forces (four per car).
#[derive(Debug, Clone, PartialEq)]
pub struct StaticState {
    /// Global displacements under the static wheel loads (m, rad), in [`CoupledSystem`] DOF order.
    pub x: Vec<f64>,
    /// Static contact force of every wheel (N), front to rear, four per car.
    pub contact_force_n: Vec<f64>,
}

/// Static equilibrium with the vehicle (or train) at its start position (t = 0). Each car is
/// statically determinate on its own wheels (the couplers carry no vertical force,
/// docs/model.md §12), so every wheel of car k carries that car's `P0`.
pub fn static_equilibrium(sys: &CoupledSystem) -> Result<StaticState, ModelError> {
    let track = sys.track();
    let train = sys.train();
    let n_wheels = sys.n_couplings();
    let o = sys.track_offset();
    // 1. Track under the static wheel loads, applied as consistent nodal loads.
    let mut u = vec![0.0; track.n_dof()];
    for j in 0..n_wheels {
        let p0 = train.p0_n(j / 4);
        // Window positions (the same as the absolute ones without a window, crate::window).
        let rp = track.rail_point(sys.window_x(sys.wheel_x(j, 0.0), 0.0)).ok_or(
            ModelError::WheelOutsideTrack {
                wheel: j + 1,
                x_m: sys.wheel_x(j, 0.0),
                length_m: track.length_m(),
            },
        )?;
        for i in 0..4 {
            u[rp.dofs[i]] += p0 * rp.n[i];
        }
    }
    let chol = BandCholesky::factor(track.stiffness()).map_err(|e| ModelError::StaticEquilibrium {
        iterations: 0,
        residual_n: f64::NAN,
        detail: e.to_string(),
    })?;
    chol.solve_in_place(&mut u);
    // A window over segments of different meshes solves more DOFs than its first stretch
    // holds: the idle ones rest (crate::window::slices).
    let mut x = vec![0.0; sys.n_dof()];
    x[o..o + track.n_dof()].copy_from_slice(&u);
    // 2. Wheelsets on the rail with the static compression; 3. the sprung masses of each car on
    // its suspension.
    for k in 0..train.n_cars() {
        let delta0 = sys.car_contact(k).static_compression_m();
        let mut wheel_z = [0.0; 4];
        for (w, wz) in wheel_z.iter_mut().enumerate() {
            let j = 4 * k + w;
            *wz = sys.rail_deflection_under_wheel(j, 0.0, &x) + sys.surface_offset_m(j, 0.0) + delta0;
        }
        let vm = VehicleMatrices::new(train.car(k));
        let xv = vm
            .static_sprung_state(wheel_z)
            .ok_or(ModelError::StaticEquilibrium {
                iterations: 0,
                residual_n: f64::NAN,
                detail: "the suspension stiffness matrix is not positive definite".into(),
            })?;
        let c = CoupledSystem::car_dof(k);
        x[c..c + N_VEHICLE_DOF].copy_from_slice(xv.as_slice());
    }
    let mut contact_force_n = vec![0.0; n_wheels];
    for (j, p) in contact_force_n.iter_mut().enumerate() {
        *p = sys.coupling_force(j, sys.gap(j, 0.0).eval(&x)).0;
    }
    let r = residual(sys, &x);
    let worst = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let p0 = sys.p0_n();
    // Rounding of a banded solve of ~1e4 DOFs with stiffness ~1e9 N/m: 1e-9 P0 is generous.
    if worst.is_nan() || worst > 1e-9 * p0 {
        return Err(ModelError::StaticEquilibrium {
            iterations: 1,
            residual_n: worst,
            detail: "the exact static solution does not satisfy the equations".into(),
        });
    }
    debug_assert!(WHEELSET_Z.len() == 4);
    Ok(StaticState { x, contact_force_n })
}

/// The residual of the full nonlinear static equations at t = 0:
/// `f_gravity − K x − Σ_j P_j(g_j(x)) b_j` (N per DOF).
pub fn residual(sys: &CoupledSystem, x: &[f64]) -> Vec<f64> {
    let mut r = vec![0.0; x.len()];
    sys.add_external_force(0.0, &mut r);
    sys.stiffness().mul_vec_add(-1.0, x, &mut r);
    for j in 0..sys.n_couplings() {
        let gap = sys.gap(j, 0.0);
        let (p, _) = sys.coupling_force(j, gap.eval(x));
        gap.scatter_add(-p, &mut r);
    }
    r
}

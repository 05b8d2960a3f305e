//! Hydraulic, steering-linkage and vehicle plant of the steer-by-switch system
//! (paper "Steer-by-switch system design for vehicles", Figs 1, 2, 9, 14).
//!
//! - [`params`]: [`PlantParams`] with the paper's Massey-Ferguson 135 as default,
//!   sized so that the valve fully open gives 60° of wheel angle in 1 s.
//! - [`components`]: orifice, relief, flow control valve, spool lag equations.
//! - [`linkage`]: cylinder travel ↔ wheel angles (parallel or Ackermann trapezoid).
//! - [`vehicle`]: kinematic single-track model.
//! - [`plant`]: [`Plant`] — `step(dt, &inputs)` and `outputs()`.
//! - [`adaptive`]: [`Adaptive`], error-controlled steps of the plant (Richardson
//!   extrapolation of its step), for [`Plant::step`]'s fixed 0.1 ms alternative.
//! - [`faults`]: [`PlantFault`], the plant's element faults, set with
//!   [`Plant::set_fault`].
//! - [`keys`]: the vehicle-file keys (`[hydraulics]`, `[linkage]`, `[sensors]`,
//!   `[vehicle]`) with units, ranges and their mapping to [`PlantParams`].
//!
//! `no_std`, no allocation, deterministic: time is passed in, never read.
//!
//! ```
//! use sbs_hydraulics::{Plant, PlantInputs, PlantParams};
//! let mut plant = Plant::new(PlantParams::default()).unwrap();
//! let turn_left = PlantInputs {
//!     sa_current_a: 1.25,
//!     engine_speed_rpm: 2000.0,
//!     ..PlantInputs::default()
//! };
//! for _ in 0..5_000 {
//!     plant.step(1e-4, &turn_left); // 0.5 s
//! }
//! let out = plant.outputs();
//! assert!(out.wheel_angle_mean_rad.to_degrees() > 20.0);
//! ```
#![cfg_attr(not(test), no_std)]
#![warn(missing_docs)]

// The benches' shared scenario file names this crate by its name; the unit tests that
// include it (adaptive_tests.rs) need the name inside the crate too.
#[cfg(test)]
extern crate self as sbs_hydraulics;

pub mod adaptive;
pub mod components;
pub mod faults;
pub mod keys;
pub mod linkage;
pub mod params;
pub mod plant;
pub mod vehicle;

pub use adaptive::{Adaptive, AdaptiveMethod, AdaptiveStats, AdaptiveTolerances};
pub use faults::{FaultSet, PlantFault, PLANT_FAULTS};
pub use linkage::{Linkage, LinkagePose, Wheel, WheelPose};
pub use params::{
    CoilFreewheel, CylinderKind, DirectionalValveParams, HydraulicsParams, LinkageKind, LinkageParams,
    ParamError, PlantParams, PressureSensorKind, SensorParams, SolenoidParams, ValveCentre,
    VehicleKinematicsParams, BAR, L_PER_MIN,
};
pub use plant::{
    Armatures, Plant, PlantInputs, PlantOutputs, PlantSnapshot, PlantState, VolumeLedger, N_STATES,
};
pub use vehicle::VehicleState;

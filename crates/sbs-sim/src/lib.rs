//! Co-simulation of the steer-by-switch system: the relay circuit (or a controller),
//! the hydraulic plant and the vehicle in one deterministic loop, driven by a
//! scenario (the driver's lever, the auxiliary switches, engine and supply states).
#![warn(missing_docs)]

pub mod lever;
pub mod scenario;
pub mod system;
pub mod trace;

pub use scenario::Scenario;
pub mod runner;

/// The plant parameters for a vehicle description.
///
/// The steered axle's data come from the vehicle file's `[axle]` section (the same
/// W, u, B, E, r_K, m_K the effort analysis uses); the rest are the plant's
/// documented defaults for the paper's tractor (docs/plant.md).
pub fn plant_params(vehicle: &sbs_config::Vehicle) -> sbs_hydraulics::params::PlantParams {
    let core = vehicle.core_params();
    let mut p = sbs_hydraulics::params::PlantParams::default();
    let l = &mut p.linkage;
    l.kingpin_arm_m = core.axle.kingpin_arm_m;
    l.steered_mass_kg = core.axle.steered_mass_kg;
    l.axle_load_n = core.axle.load_n;
    l.tyre_road_friction = core.axle.tyre_road_friction;
    l.tyre_width_m = core.axle.tyre_width_m;
    l.kingpin_offset_m = core.axle.kingpin_offset_m;
    p
}

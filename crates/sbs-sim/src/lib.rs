//! Co-simulation of the steer-by-switch system: a steering controller (any
//! [`sbs_control::Controller`]; the paper's relay circuits through
//! [`relay::RelayController`]), the machine it drives and reads (`sbs-machine`: switch
//! box, photo sensors, coil windings), the hydraulic plant and the vehicle in one
//! deterministic loop, driven by a scenario (the driver's lever, the auxiliary
//! switches, engine and supply states, faults).
#![warn(missing_docs)]

mod decimal;
pub mod fault;
pub mod guidance;
pub mod lever;
pub mod record;
pub mod relay;
pub mod roles;
pub mod scenario;
pub mod scenario_keys;
pub mod sensitivity;
pub mod system;
pub mod trace;

pub use scenario::Scenario;
pub mod runner;

/// The plant parameters for a vehicle description: its `[hydraulics]`, `[linkage]`,
/// `[sensors]` and `[vehicle]` sections and its `[axle]` (the same W, u, B, E, r_K, m_K
/// the effort analysis uses), checked by the plant.
pub fn plant_params(
    vehicle: &sbs_config::Vehicle,
) -> Result<sbs_hydraulics::params::PlantParams, system::SystemError> {
    vehicle
        .plant_params()
        .map_err(|error| system::SystemError::Vehicle {
            vehicle: vehicle.name().to_string(),
            error,
        })
}

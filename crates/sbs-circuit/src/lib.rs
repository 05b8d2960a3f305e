//! # sbs-circuit
//!
//! Switched DC (and rms AC) relay-circuit simulation for the steer-by-switch
//! system: push buttons with staggered contacts, contactors with self-holding
//! contacts, diodes, fuses, photo sensors, solenoid valve coils, motors and
//! lamps, solved by nodal analysis so that currents follow the real topology
//! and sneak paths show up.
//!
//! ```
//! use sbs_circuit::{builtin, Circuit};
//!
//! let netlist = builtin::load("fig5-dc").unwrap().unwrap();
//! let mut c = Circuit::from_netlist(&netlist);
//! c.set_actuator_travel_mm("b1", 10.0).unwrap(); // press b1 fully
//! for _ in 0..50 {
//!     c.step(0.001); // 1 ms; time is passed in, never read from a clock
//! }
//! assert!(c.contactor_on("C1").unwrap());
//! assert!(c.coil_current_a("SA").unwrap() > 1.0);
//! ```
//!
//! The netlist format, the paper's circuits and every modelling choice are
//! described in `docs/circuits.md`.
#![warn(missing_docs)]

pub mod builtin;
mod engine;
pub mod error;
pub mod netlist;
pub mod trace;

#[cfg(test)]
mod scenarios;

pub use engine::{
    ActuatorId, Circuit, CircuitError, ContactorFault, ElementId, SensorFault, LEAK_CONDUCTANCE_S,
    SHORTED_COIL_RESISTANCE_OHM,
};
pub use error::SourceError;
pub use netlist::Netlist;

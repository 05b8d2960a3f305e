#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod builtin;
mod engine;
pub mod error;
pub mod netlist;
pub mod trace;

#[cfg(test)]
mod scenarios;

pub use engine::{
    ActuatorId, Circuit, CircuitError, ContactorFault, DiodeFault, ElementId, SensorFault,
    LEAK_CONDUCTANCE_S, SHORTED_COIL_RESISTANCE_OHM,
};
pub use error::SourceError;
pub use netlist::Netlist;

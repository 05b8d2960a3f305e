//! Physics core of steer-by-switch.
//!
//! `#![no_std]`, no allocation: everything here is plain arithmetic on parameter
//! structs, so the same code runs in the `sbs` tool and on a microcontroller.
//!
//! * [`params`]: the vehicle description in SI units (the paper's symbols in the docs).
//! * [`effort`]: the steering-effort analysis of the paper's MODELING and NUMERICAL
//!   ANALYSES sections (Eqs 1–18) for the mechanical, power and steer-by-switch systems.
//! * [`profile`]: motion profiles of a turn over time, for the power-over-time figures.
//! * [`paper`]: the numbers the paper prints for its Massey-Ferguson 135.
#![no_std]
#![warn(missing_docs)]

#[cfg(test)]
extern crate std;

pub mod effort;
pub mod paper;
pub mod params;
pub mod profile;

/// Standard gravity used by the paper's numbers (F_f = u_K·m_K·g with g = 9.81 m/s²).
pub const GRAVITY_M_S2: f64 = 9.81;

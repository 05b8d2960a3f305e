//! `sbs serve`: drive the simulated tractor from a browser in real time, and an
//! AgOpenGPS-compatible steer port (docs/live.md).
//!
//! - [`session`]: the co-simulation driven by commands applied at tick boundaries as
//!   events of the running scenario, which is the session's record;
//! - [`protocol`]: the WebSocket's JSON commands;
//! - [`aog`]: AgOpenGPS's PGN frames (254 in, 253 out);
//! - [`server`]: axum + tokio: the page, `/ws`, downloads, the real-time loop.

pub mod aog;
pub mod protocol;
pub mod schematic;
pub mod server;
pub mod session;

pub use server::{check_exposure, default_vehicle, serve_blocking, start, vehicle_for, Options, Running};

//! The paper's comparison in a few lines: driver force and power for the three
//! steering systems of the Massey-Ferguson 135, and for the same tractor with twice
//! the axle load.
//!
//! Run: `cargo run -p sbs-core --example effort`

use sbs_core::effort::analyze;
use sbs_core::params::VehicleParams;

fn main() {
    let mut tractor = VehicleParams::MF135;
    for label in ["MF135 (paper)", "MF135, twice the axle load"] {
        let a = analyze(&tractor);
        println!("{label}:");
        println!(
            "  mechanical      {:8.2} N {:9.3} W",
            a.mechanical.driver_force_n, a.mechanical.driver_power_w
        );
        println!(
            "  power steering  {:8.2} N {:9.3} W",
            a.power_steering.driver_force_n, a.power_steering.driver_power_w
        );
        println!(
            "  steer-by-switch {:8.2} N {:9.3} W",
            a.steer_by_switch.driver_force_n, a.steer_by_switch.driver_power_w
        );
        tractor.axle.load_n *= 2.0;
    }
}

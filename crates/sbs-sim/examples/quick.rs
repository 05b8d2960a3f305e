//! Run a built-in scenario on the default plant and print the trace every 100 ms.
//!
//! Run: `cargo run --release -p sbs-sim --example quick -- turn-and-return`
use sbs_sim::scenario::Scenario;
use sbs_sim::system::{Steps, System};

fn main() {
    let name = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "turn-and-return".into());
    let s = Scenario::load(&name).expect("scenario");
    let main = sbs_circuit::builtin::load(&s.control).unwrap().unwrap();
    let aux = sbs_circuit::builtin::load("fig8-auxiliary").unwrap().unwrap();
    let mut sys = System::new(&s, &main, &aux, Default::default(), 1000.0, Steps::default()).unwrap();
    let rows = sys.run(|_| {});
    for r in rows.iter().step_by(100) {
        println!(
            "{:5.2} lever {:6.2} wheel {:7.2} cyl {:7.2} sa {:4.2} sb {:4.2} c1 {} c2 {} p {:6.1} aux {:5.1} M {}",
            r.t_s, r.lever_travel_mm, r.wheel_angle_deg, r.cylinder_position_mm, r.sa_a, r.sb_a, r.c1_on as u8, r.c2_on as u8,
            r.pump_pressure_bar, r.aux_pressure_bar, r.aux_motor_on as u8
        );
    }
    let sum = sbs_sim::trace::summarize(&s, &rows, sys.plant().params().vehicle.wheelbase_m);
    println!("{sum:?}");
}

//! The paper's left turn on the Fig 5 circuit, step by step: press b1, the
//! target leaves the centre, release b1 (return), the target is back at P3.
//! Prints the contactor states and the valve coil currents at each stage.
//!
//! `cargo run -p sbs-circuit --example left_turn`

use sbs_circuit::{builtin, Circuit};

fn report(c: &Circuit, what: &str) {
    println!(
        "{:>6.3} s  {:<42} C1 {:<3} C2 {:<3} SA {:5.2} A  SB {:5.2} A",
        c.time_s(),
        what,
        if c.contactor_on("C1").unwrap() {
            "on"
        } else {
            "off"
        },
        if c.contactor_on("C2").unwrap() {
            "on"
        } else {
            "off"
        },
        c.coil_current_a("SA").unwrap(),
        c.coil_current_a("SB").unwrap(),
    );
}

fn run(c: &mut Circuit, ms: u32) {
    for _ in 0..ms {
        c.step(0.001);
    }
}

fn main() {
    let netlist = builtin::load("fig5-dc").expect("built in").expect("valid");
    let mut c = Circuit::from_netlist(&netlist);
    let b1 = c.actuator("b1").expect("b1");
    report(&c, "rest");
    c.set_actuator_travel(b1, 10.0);
    run(&mut c, 100);
    report(&c, "b1 pressed: C1 picks up, S-A turns left");
    c.set_target_position_mm(30.0);
    run(&mut c, 100);
    report(&c, "target off centre: P3 closed, 1-2 open");
    c.set_actuator_travel(b1, 4.5);
    run(&mut c, 100);
    report(&c, "b1 at half travel: hold (third step)");
    c.set_actuator_travel(b1, 0.0);
    run(&mut c, 100);
    report(&c, "b1 released: C1 holds, S-B returns");
    c.set_target_position_mm(0.0);
    run(&mut c, 100);
    report(&c, "target at P3: C1 drops, straight ahead");
    println!("{} nodal solves in {:.1} s", c.solve_count(), c.time_s());
}

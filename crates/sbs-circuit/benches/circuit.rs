//! Benchmarks of the circuit engine (issue 3): one nodal solve of `fig5-dc`,
//! one step without a re-solve, and a 10 s trace at 1 ms steps.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use sbs_circuit::{builtin, trace, Circuit};

fn fig5() -> Circuit {
    Circuit::from_netlist(&builtin::load("fig5-dc").unwrap().unwrap())
}

fn bench(c: &mut Criterion) {
    // One re-solve after a discrete change: b1's contacts flip on every
    // iteration. Each flip costs two LU solves (d1 changes state once and
    // the second solve confirms it), so this is the cost of a typical event.
    let mut circ = fig5();
    let b1 = circ.actuator("b1").unwrap();
    let mut pressed = false;
    c.bench_function("fig5-dc solve (b1 toggled, includes diode iterations)", |b| {
        b.iter(|| {
            pressed = !pressed;
            circ.set_actuator_travel(b1, if pressed { 10.0 } else { 0.0 });
            circ.settle();
            black_box(circ.node_voltage_v("a1"));
        })
    });
    let mut circ = fig5();
    circ.set_actuator_travel(b1, 10.0);
    for _ in 0..50 {
        circ.step(0.001);
    }
    c.bench_function("fig5-dc step 1 ms, no discrete change", |b| {
        b.iter(|| {
            circ.step(black_box(0.001));
        })
    });
    let src = r#"
[[event]]
t_s = 0.0
set = { b1 = 10.0 }
[[event]]
t_s = 0.2
set = { target_mm = 20.0 }
[[event]]
t_s = 1.0
set = { b1 = 0.0 }
[[event]]
t_s = 1.5
set = { target_mm = 0.0 }
[[event]]
t_s = 3.0
set = { b2 = 10.0 }
[[event]]
t_s = 3.2
set = { target_mm = -20.0 }
[[event]]
t_s = 4.0
set = { b2 = 4.5 }
[[event]]
t_s = 5.0
set = { b2 = 0.0 }
[[event]]
t_s = 5.5
set = { target_mm = 0.0 }
[[event]]
t_s = 10.0
set = { supply = false }
"#;
    let proto = fig5();
    let events = trace::Events::parse(src, "bench", &proto).unwrap();
    c.bench_function("fig5-dc 10 s trace at 1 ms (10 001 rows)", |b| {
        b.iter(|| {
            let mut circ = proto.clone();
            black_box(trace::run(&mut circ, &events, 0.001, 10.0).unwrap());
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);

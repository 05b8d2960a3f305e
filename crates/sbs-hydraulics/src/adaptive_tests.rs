use super::*;
use crate::faults::PlantFault;
use crate::params::PlantParams;
use std::vec::Vec;

// The plant benchmark's 10 s turn, from the bench's own file so the two cannot drift
// (it names the crate `sbs_hydraulics`, which lib.rs makes an alias of `crate` in tests).
#[allow(dead_code)] // the bench's drivers are not used here
#[path = "../benches/common/scenario.rs"]
mod scenario;
use scenario::turn_inputs;

fn turn_trace(every_s: f64, mut advance: impl FnMut(&mut Plant, f64, &PlantInputs)) -> Vec<f64> {
    let mut plant = Plant::new(PlantParams::default()).unwrap();
    let n = (10.0 / every_s).round() as usize;
    (0..n)
        .map(|k| {
            let u = turn_inputs(k as f64 * every_s);
            advance(&mut plant, every_s, &u);
            plant.outputs().wheel_angle_mean_rad.to_degrees()
        })
        .collect()
}

/// max |a − b| / max |b|.
fn trace_error(a: &[f64], b: &[f64]) -> f64 {
    let peak = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs())) / peak
}

#[test]
fn adaptive_turn_matches_a_fine_fixed_step_with_fewer_steps() {
    // The reference is the fixed step at 1e-5 s (a tenth of the default, 0.11 % from
    // the stiff BDF reference at 1e-4 s, docs/plant.md); the bound on the
    // wheel-angle trace is 1 % of its peak.
    let tick = 1e-3;
    let reference = turn_trace(tick, |p, d, u| {
        p.advance(d, 1e-5, u);
    });
    let fixed = turn_trace(tick, |p, d, u| {
        p.advance(d, 1e-4, u);
    });
    let mut ad = Adaptive::new(AdaptiveTolerances::default());
    let adaptive = turn_trace(tick, |p, d, u| {
        ad.advance(p, d, u);
    });
    let (e_fixed, e_adaptive) = (
        trace_error(&fixed, &reference),
        trace_error(&adaptive, &reference),
    );
    let s = *ad.stats();
    std::println!("fixed 1e-4: {e_fixed:.2e}, adaptive: {e_adaptive:.2e}, {s:?}");
    assert!(e_adaptive < 0.01, "adaptive trace error {e_adaptive}");
    // Per 1 ms interval the adaptive step is at most the interval: ≥ 10 000 steps,
    // and it must beat the fixed step's 100 000 plant steps counting its three per trial.
    assert!(s.plant_steps < 50_000, "{s:?}");

    // Held over 0.1 s, the steps grow to the settled oil's tens of ms.
    let mut ad = Adaptive::new(AdaptiveTolerances::default());
    let coarse = turn_trace(0.1, |p, d, u| {
        ad.advance(p, d, u);
    });
    let sampled: Vec<f64> = (0..100).map(|k| reference[k * 100 + 99]).collect();
    let e_coarse = trace_error(&coarse, &sampled);
    let s = *ad.stats();
    std::println!("adaptive over 0.1 s intervals: {e_coarse:.2e}, {s:?}");
    assert!(e_coarse < 0.01, "{e_coarse}");
    assert!(s.plant_steps < 15_000, "{s:?}");
}

#[test]
fn extrapolated_step_is_second_order_on_a_closed_volume_ring_down() {
    // The Richardson-extrapolated step's error must fall as h² (the plain step's as
    // h): a left pulse then the valve closed, so the rod rings down on the oil
    // springs; compare the rod position after 50 ms at h and h/2 against h/16.
    let run = |h: f64, extrapolate: bool| {
        let mut plant = Plant::new(PlantParams::default()).unwrap();
        let left = turn_inputs(0.0);
        plant.advance(0.2, 1e-5, &left);
        let hold = turn_inputs(2.0);
        let n = (0.05 / h).round() as usize;
        for _ in 0..n {
            if extrapolate {
                let mut a = Adaptive::new(AdaptiveTolerances {
                    rtol: 1e9,
                    min_step_s: h,
                    max_step_s: h,
                    restart_step_s: h,
                    ..AdaptiveTolerances::default()
                });
                a.advance(&mut plant, h, &hold);
            } else {
                plant.step(h, &hold);
            }
        }
        plant.state().rod_position_m
    };
    let fine = run(1e-4 / 16.0, true);
    let (e1, e2) = ((run(4e-4, true) - fine).abs(), (run(2e-4, true) - fine).abs());
    let (p1, p2) = ((run(4e-4, false) - fine).abs(), (run(2e-4, false) - fine).abs());
    std::println!(
        "extrapolated {e1:.3e} → {e2:.3e} ({:.2}), plain {p1:.3e} → {p2:.3e} ({:.2})",
        e1 / e2,
        p1 / p2
    );
    assert!(e1 / e2 > 3.0, "extrapolated: {e1:e} → {e2:e}");
    assert!(p1 / p2 < 2.6, "plain: {p1:e} → {p2:e}");
}

#[test]
fn spool_leaving_its_overlap_inside_a_step_does_not_delay_the_valve() {
    // Regression: the step holds the valve areas of its start, so a spool that leaves
    // its overlap in the second half of a step opened the valve up to half a step late
    // and the halves-versus-whole estimate could not see it (both miss the same part):
    // with 1 ms steps the rod ran ≈ 8 µm behind from the first valve opening on, enough
    // to move a sensor edge by a logic step. Now such a step is cut to the smallest.
    let mut fine = Plant::new(PlantParams::default()).unwrap();
    let rest = PlantInputs {
        engine_speed_rpm: 2000.0,
        ..PlantInputs::default()
    };
    fine.advance(0.3, 1e-4, &rest);
    let mut coarse = fine.clone();
    let left = turn_inputs(0.0);
    fine.advance(0.1, 2e-6, &left);
    let mut ad = Adaptive::new(AdaptiveTolerances::default());
    for _ in 0..100 {
        ad.advance(&mut coarse, 1e-3, &left);
    }
    let d = (coarse.state().rod_position_m - fine.state().rod_position_m).abs();
    std::println!("rod after 0.1 s: {d:e} m, {:?}", ad.stats());
    assert!(ad.stats().edge_cuts > 0, "{:?}", ad.stats());
    // 2.2 µm with the cut (the smallest step still hides up to 50 µs), 10.5 µm without.
    assert!(d < 4e-6, "rod {d:e} m from the fine run");
}

#[test]
fn advance_until_hands_its_observer_the_state_each_step_began_from() {
    // across the turn's first valve transient (rejected trials among the steps): the
    // snapshot given with each accepted step, restored into a second plant, is the
    // state the step started from, the previous accepted state (its time and every
    // state bit for bit), whatever trials were rejected in between
    let mut plant = Plant::new(PlantParams::default()).unwrap();
    let mut ad = Adaptive::new(AdaptiveTolerances::default());
    let u = turn_inputs(0.6);
    let mut before_states = Vec::new();
    let mut previous = (plant.time_s(), plant.state().to_array());
    let mut replayed = Plant::new(PlantParams::default()).unwrap();
    let (steps, stopped) = ad.advance_until(&mut plant, 0.05, &u, |p, before| {
        replayed.restore(before);
        assert_eq!((replayed.time_s(), replayed.state().to_array()), previous);
        before_states.push(replayed.time_s());
        previous = (p.time_s(), p.state().to_array());
        true
    });
    assert!(
        !stopped && steps as usize == before_states.len() && steps > 5,
        "{steps}"
    );
    assert!(ad.stats().rejected > 0, "{:?}", ad.stats());
    // and it stops where the observer says, after that step
    let mut ad = Adaptive::new(AdaptiveTolerances::default());
    let mut plant = Plant::new(PlantParams::default()).unwrap();
    let mut seen = 0;
    let (steps, stopped) = ad.advance_until(&mut plant, 0.05, &u, |_, _| {
        seen += 1;
        seen < 3
    });
    assert!(
        stopped && steps == 3 && plant.time_s() < 0.05,
        "{steps} {}",
        plant.time_s()
    );
}

#[test]
fn a_long_step_on_a_curve_keeps_the_chord_within_the_position_tolerance_of_the_arc() {
    // Regression: the vehicle's arc is integrated exactly, so the error estimate let a
    // circling vehicle take the longest step, and rows read on the chord between two
    // accepted states cut inside the circle (at 10 km/h on a 5 m circle, 0.2 s steps
    // bow 8 mm). Held at a wheel angle with the longest step at 1 s, each accepted
    // step's chord stays within the position tolerance of the arc through its ends,
    // while a straight drive still takes far longer steps.
    let mut plant = Plant::new(PlantParams::default()).unwrap();
    let speed = 10.0 / 3.6;
    let steer = PlantInputs {
        vehicle_speed_m_per_s: speed,
        ..turn_inputs(0.0)
    };
    plant.advance(0.5, 1e-4, &steer);
    let hold = PlantInputs {
        sa_current_a: 0.0,
        ..steer
    };
    plant.advance(0.5, 1e-4, &hold);
    let tol = AdaptiveTolerances {
        max_step_s: 1.0,
        ..AdaptiveTolerances::default()
    };
    let atol_m = tol.atol_scale * ABS_TOL[X_M];
    let pose = |p: &Plant| {
        let (x, y) = p.state().vehicle.position_m();
        (p.time_s(), x, y, p.state().vehicle.heading_rad())
    };
    let mut ad = Adaptive::new(tol);
    let mut states = std::vec![pose(&plant)];
    ad.advance_observed(&mut plant, 5.0, &hold, |p| states.push(pose(p)));
    let (mut worst_bow_m, mut longest_s) = (0.0f64, 0.0f64);
    for w in states.windows(2) {
        let ((t0, x0, y0, h0), (t1, x1, y1, h1)) = (w[0], w[1]);
        let half_turn = 0.5 * (h1 - h0).abs();
        // the bow of the arc through both ends with the turn between them
        let chord = (x1 - x0).hypot(y1 - y0);
        let bow = chord / (2.0 * half_turn.sin()) * (1.0 - half_turn.cos());
        worst_bow_m = worst_bow_m.max(bow);
        longest_s = longest_s.max(t1 - t0);
    }
    let turn_rate = (states.last().unwrap().3 - states[0].3) / 5.0;
    std::println!(
        "{} steps, longest {longest_s} s, worst bow {worst_bow_m:e} m, path radius {} m",
        states.len() - 1,
        speed / turn_rate
    );
    assert!(speed / turn_rate.abs() < 20.0, "the vehicle circles");
    assert!(worst_bow_m <= 1.1 * atol_m, "bow {worst_bow_m:e} m");
    // the bow, not the error estimate, is what limits the steps here
    assert!(longest_s > 0.04, "longest step {longest_s} s");

    // driving straight, nothing bows: the steps grow well past the circle's (to what
    // the settling oil allows, 0.35 s)
    let circling_longest_s = longest_s;
    let mut straight = Plant::new(PlantParams::default()).unwrap();
    let ahead = PlantInputs {
        sa_current_a: 0.0,
        ..steer
    };
    straight.advance(0.5, 1e-4, &ahead);
    let mut ad = Adaptive::new(tol);
    let mut longest_s = 0.0f64;
    let mut last_t = straight.time_s();
    ad.advance_observed(&mut straight, 5.0, &ahead, |p| {
        longest_s = longest_s.max(p.time_s() - last_t);
        last_t = p.time_s();
    });
    assert!(
        longest_s > 4.0 * circling_longest_s,
        "straight: longest step {longest_s} s"
    );
}

/// The rod position after a left pulse, `settle_s` more of the coil off and 50 ms
/// of ring-down on the oil springs (valve closed), in fixed steps of `h` of the
/// Rosenbrock `method` (`settle_s` 0: the spool still travels back through its
/// overlap; 30 ms: it is at rest).
fn ring_down(h: f64, method: &crate::plant::rosenbrock::Tableau, settle_s: f64) -> f64 {
    let mut plant = Plant::new(PlantParams::default()).unwrap();
    plant.advance(0.2, 1e-5, &turn_inputs(0.0));
    let hold = turn_inputs(2.0);
    if settle_s > 0.0 {
        plant.advance(settle_s, 1e-5, &hold);
    }
    for _ in 0..(0.05 / h).round() as usize {
        plant.step_rosenbrock(method, h, &hold);
    }
    plant.state().rod_position_m
}

#[test]
fn a_rosenbrock_w_step_keeps_its_order_where_rodas3_loses_it() {
    use crate::plant::rosenbrock::{RODAS3, ROS34PW2};
    // Third order (error ÷ 8 per halving) where the plant's block Jacobian is exact
    // enough (spool at rest), for both methods; while the spool travels, Rodas3 (not
    // a W-method) falls to first order (÷ 2) for the valve-area terms the blocks
    // leave out, and ROS34PW2 does not: its error is a hundredth of Rodas3's. Each
    // against its own run at 1e-4/32 s.
    let err = |m, settle: f64, h: f64| (ring_down(h, m, settle) - ring_down(1e-4 / 32.0, m, settle)).abs();
    for (name, m) in [("ROS34PW2", &ROS34PW2), ("Rodas3", &RODAS3)] {
        let (e1, e2) = (err(m, 0.03, 2e-4), err(m, 0.03, 1e-4));
        std::println!("{name}, spool at rest: {e1:.3e} → {e2:.3e} ({:.2})", e1 / e2);
        assert!(e1 / e2 > 5.0, "{name}: {e1:e} → {e2:e}");
    }
    let (w1, w2) = (err(&ROS34PW2, 0.0, 2e-4), err(&ROS34PW2, 0.0, 1e-4));
    let (r1, r2) = (err(&RODAS3, 0.0, 2e-4), err(&RODAS3, 0.0, 1e-4));
    std::println!(
        "spool moving: ROS34PW2 {w1:.3e} → {w2:.3e}, Rodas3 {r1:.3e} → {r2:.3e} ({:.2})",
        r1 / r2
    );
    assert!(r1 / r2 < 2.5, "Rodas3 is first order here: {r1:e} → {r2:e}");
    assert!(
        100.0 * w1 < r1 && 100.0 * w2 < r2,
        "{w1:e} {w2:e} against {r1:e} {r2:e}"
    );
}

#[test]
fn the_rosenbrock_method_follows_the_turn_in_fewer_steps_and_keeps_the_oil_ledger() {
    // The plant benchmark's turn (left to the stop, hold, right through a cavitating
    // reversal, ...) with the inputs held over 50 ms windows, so the steps are the
    // integrators' own: ROS34PW2 within 0.1 % of a 1e-5 s fixed run's wheel angle at
    // every window, closer than the extrapolated Euler step at the same rtol (6.9e-5
    // against 1.7e-4), in 32 % fewer steps (38 % before the steps were cut at the end
    // stop's contact and the flow control valve's saturation).
    let window = 0.05;
    let trace = |advance: &mut dyn FnMut(&mut Plant, &PlantInputs)| -> (Vec<f64>, Plant) {
        let mut plant = Plant::new(PlantParams::default()).unwrap();
        let angles = (0..200)
            .map(|k| {
                advance(&mut plant, &turn_inputs(k as f64 * window));
                plant.outputs().wheel_angle_mean_rad.to_degrees()
            })
            .collect();
        (angles, plant)
    };
    let (reference, _) = trace(&mut |p, u| {
        p.advance(window, 1e-5, u);
    });
    let tol = |method| AdaptiveTolerances {
        rtol: 3e-3,
        atol_scale: 3.0,
        method,
        ..AdaptiveTolerances::default()
    };
    let mut ros = Adaptive::new(tol(AdaptiveMethod::Ros34pw2));
    let (rodas, plant) = trace(&mut |p, u| {
        ros.advance(p, window, u);
    });
    let mut ric = Adaptive::new(tol(AdaptiveMethod::Richardson));
    let (richardson, _) = trace(&mut |p, u| {
        ric.advance(p, window, u);
    });
    let (e_ros, e_ric) = (
        trace_error(&rodas, &reference),
        trace_error(&richardson, &reference),
    );
    let (s_ros, s_ric) = (*ros.stats(), *ric.stats());
    std::println!("ROS34PW2 {e_ros:.2e} {s_ros:?}; Richardson {e_ric:.2e} {s_ric:?}");
    assert!(e_ros < 1e-3, "ROS34PW2 trace error {e_ros:e}");
    assert!(e_ros < e_ric, "{e_ros:e} against {e_ric:e}");
    assert!(4 * s_ros.steps < 3 * s_ric.steps, "{s_ros:?} against {s_ric:?}");
    // The ledger is booked by the trapezoid of the boundary flows, not from the
    // step's own linearised flows, so it closes to the method's error, not to
    // round-off: within 1e-4 of the oil pumped.
    let v = plant.volumes();
    let pumped = v.main_pumped_m3 + v.aux_pumped_m3;
    std::println!("ledger residual {:e} of {pumped:e} m³ pumped", v.residual_m3());
    assert!(pumped > 0.0 && v.residual_m3().abs() < 1e-4 * pumped, "{v:?}");
}

#[test]
fn the_rosenbrock_method_follows_every_plant_fault_as_a_fine_fixed_step_does() {
    // Each plant fault set from the start (the general evaluation's extra elements,
    // the faulted inputs, a stalled motor), the benchmark turn in 50 ms windows
    // with the aux circuit driven too after 5 s: ROS34PW2 at the co-simulation's rtol
    // stays within 0.5 % of a 1e-5 s fixed run's wheel angle (of its peak), and finite.
    let window = 0.05;
    let inputs = |t: f64| {
        let mut u = turn_inputs(t);
        if t >= 5.0 {
            u.aux_motor_voltage_v = 24.0;
            u.aux_right_current_a = if t < 6.0 { 1.25 } else { 0.0 };
        }
        u
    };
    for fault in PlantFault::ALL {
        let trace = |advance: &mut dyn FnMut(&mut Plant, &PlantInputs)| -> Vec<f64> {
            let mut plant = Plant::new(PlantParams::default()).unwrap();
            plant.set_fault(fault);
            (0..200)
                .map(|k| {
                    advance(&mut plant, &inputs(k as f64 * window));
                    plant.outputs().wheel_angle_mean_rad.to_degrees()
                })
                .collect()
        };
        let reference = trace(&mut |p, u| {
            p.advance(window, 1e-5, u);
        });
        let mut ros = Adaptive::new(AdaptiveTolerances {
            rtol: 3e-3,
            atol_scale: 3.0,
            method: AdaptiveMethod::Ros34pw2,
            ..AdaptiveTolerances::default()
        });
        let rodas = trace(&mut |p, u| {
            ros.advance(p, window, u);
        });
        let e = trace_error(&rodas, &reference);
        std::println!("{fault:?}: {e:.2e}, {:?}", ros.stats());
        assert!(
            rodas.iter().all(|x| x.is_finite()) && e < 5e-3,
            "{fault:?}: {e:e}"
        );
    }
}

#[test]
fn a_ramping_speed_drives_the_distance_of_the_ramp() {
    // The vehicle driving straight (valve closed, wheels straight) for 2.5 s from
    // 2 m/s: the path's length is v0·T + a·T²/2 (the plant integrates each step's arc
    // at the speed it is given, here each step's middle on the ramp), whatever steps
    // the integrator takes; at a rate of 0 it is v0·T, the speed held.
    let (v0, t) = (2.0, 2.5);
    for a in [2.0, 0.0, -0.6] {
        let mut plant = Plant::new(PlantParams::default()).unwrap();
        let u = PlantInputs {
            engine_speed_rpm: 2000.0,
            vehicle_speed_m_per_s: v0,
            ..PlantInputs::default()
        };
        let mut ad = Adaptive::new(AdaptiveTolerances::default());
        let (steps, stopped) = ad.advance_until_ramping(&mut plant, t, &u, a, |_, _| true);
        let (x, y) = plant.state().vehicle.position_m();
        let want = v0 * t + 0.5 * a * t * t;
        assert!(!stopped && steps > 10, "{steps}");
        assert!(
            ((x * x + y * y).sqrt() - want).abs() < 1e-9 * want,
            "rate {a}: {x} m, {y} m against {want} m"
        );
    }
}

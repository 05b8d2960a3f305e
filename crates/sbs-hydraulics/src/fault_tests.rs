//! Valve centre options and plant faults (issue 9), each against a closed form or
//! a conserved quantity on the default tractor's parameters.

use super::tests::{inputs as engine, DT, RATED};
use super::*;
use crate::params::{ValveCentre, BAR};

fn run(plant: &mut Plant, secs: f64, u: PlantInputs) {
    for _ in 0..(secs / DT).round() as usize {
        plant.step(DT, &u);
    }
}

fn plant_with_centre(centre: ValveCentre) -> Plant {
    let mut p = PlantParams::default();
    p.hydraulics.valve_centre = centre;
    Plant::new(p).unwrap()
}

/// k = Cq·√(2/ρ) of the default oil: the orifice law q = k·A·√Δp.
fn orifice_k(p: &PlantParams) -> f64 {
    let h = &p.hydraulics;
    h.discharge_coefficient * (2.0 / h.oil_density_kg_per_m3).sqrt()
}

/// The ledger closes: pumped = returned + compressed + displaced, to round-off.
fn assert_ledger_closes(plant: &Plant) {
    let v = plant.volumes();
    let pumped = v.main_pumped_m3 + v.aux_pumped_m3;
    assert!(pumped > 0.0);
    assert!(
        v.residual_m3().abs() < 1e-12 * pumped,
        "residual {} of {pumped}",
        v.residual_m3()
    );
}

fn wheel_deg(plant: &Plant) -> f64 {
    plant.outputs().wheel_angle_mean_rad.to_degrees()
}

#[test]
fn at_neutral_closed_centre_sits_at_relief_open_and_tandem_unload_at_the_orifice_drop() {
    let d = PlantParams::default();
    let h = &d.hydraulics;
    // The pump's delivery at the unloading pressure (≈ 2 bar: leakage ≈ 0.1 %).
    let q = h.pump_flow_m3_per_s;
    let k = orifice_k(&d);
    let unload_pa = (q / (k * h.valve_centre_area_m2)).powi(2);
    assert!((1.5 * BAR..2.5 * BAR).contains(&unload_pa));
    for centre in [ValveCentre::Closed, ValveCentre::Open, ValveCentre::Tandem] {
        let mut plant = plant_with_centre(centre);
        run(&mut plant, 0.5, engine(0.0, 0.0));
        let o = plant.outputs();
        if centre == ValveCentre::Closed {
            assert!(o.pump_pressure_pa > h.relief_pressure_pa, "{centre:?}");
            // All the pump flow over the relief: ≈ 2 kW of heat.
            assert!(o.relief_power_w > 1800.0, "{}", o.relief_power_w);
            assert_eq!(o.unloading_flow_m3_per_s, 0.0);
        } else {
            let p = o.pump_pressure_pa;
            assert!(
                (p - unload_pa).abs() < 0.01 * unload_pa,
                "{centre:?}: {p} vs {unload_pa}"
            );
            assert_eq!(o.relief_power_w, 0.0);
            assert!((o.unloading_flow_m3_per_s - q).abs() < 0.005 * q);
        }
        assert_ledger_closes(&plant);
    }
}

#[test]
fn tandem_centre_holds_the_wheels_against_a_load_open_centre_lets_them_drift() {
    // Held at 0.05 m (≈ 19°) at 4 m/s: the aligning torque pushes the wheels back.
    let u = PlantInputs {
        vehicle_speed_m_per_s: 4.0,
        ..engine(0.0, 0.0)
    };
    let mut drift = [0.0; 3];
    for (i, centre) in [ValveCentre::Closed, ValveCentre::Tandem, ValveCentre::Open]
        .into_iter()
        .enumerate()
    {
        let mut plant = plant_with_centre(centre);
        let mut st = *plant.state();
        st.rod_position_m = 0.05;
        plant.set_state(st);
        run(&mut plant, 1.0, u);
        drift[i] = 0.05 - plant.state().rod_position_m;
        assert_ledger_closes(&plant);
    }
    // Closed and tandem: only the clearance leakages let it creep (< 0.5 mm);
    // open centre: both chambers to tank, the wheels run back towards centre.
    assert!(drift[0].abs() < 5e-4 && drift[1].abs() < 5e-4, "{drift:?}");
    assert!(drift[2] > 0.01, "{drift:?}");
}

#[test]
fn neutral_passages_are_continuous_in_spool_position() {
    for centre in [ValveCentre::Open, ValveCentre::Tandem] {
        let plant = plant_with_centre(centre);
        let h = &plant.params().hydraulics;
        let ov = h.main_valve.overlap_fraction;
        let at = |x: f64| {
            let mut st = *plant.state();
            st.main_spool = x;
            plant.areas(&st)
        };
        // Full passage at neutral, none at the overlap, linear in between.
        assert_eq!(at(0.0).pt, h.valve_centre_area_m2);
        assert_eq!(at(ov).pt, 0.0);
        assert!((at(0.5 * ov).pt - 0.5 * h.valve_centre_area_m2).abs() < 1e-18);
        // No jump anywhere on a fine scan of the spool (steps of 1e-4 of travel).
        let mut prev = at(-1.0);
        for i in 1..=20_000 {
            let x = -1.0 + i as f64 * 1e-4;
            let a = at(x);
            for (p, n) in [(prev.pt, a.pt), (prev.at, a.at), (prev.bt, a.bt), (prev.pa, a.pa)] {
                assert!(
                    (n - p).abs() < 2e-3 * h.main_valve.max_area_m2,
                    "{centre:?} at x = {x}"
                );
            }
            prev = a;
        }
        // Open centre: A and B to tank at neutral; tandem: blocked.
        let n = at(0.0);
        if centre == ValveCentre::Open {
            assert!(n.at > 0.0 && n.bt > 0.0);
        } else {
            assert!(n.at == 0.0 && n.bt == 0.0);
        }
    }
}

#[test]
fn open_centre_turn_and_return_closes_the_volume_ledger() {
    let mut plant = plant_with_centre(ValveCentre::Open);
    run(&mut plant, 0.5, engine(RATED, 0.0));
    assert!(wheel_deg(&plant) > 20.0);
    run(&mut plant, 0.3, engine(0.0, 0.0));
    run(&mut plant, 0.3, engine(0.0, RATED));
    assert_ledger_closes(&plant);
    assert!(plant.volumes().leak_m3 == 0.0);
}

#[test]
fn v1_and_v2_close_their_own_lines() {
    // Each valve closed first (0.5 s ≈ 17 τ), then SA (P→A, B→T) asked to steer left:
    // with V1 closed the A line is blocked, with V2 closed the B line's oil is
    // trapped; either way the rod holds. With neither, the same SA steers.
    for (v1, v2) in [(RATED, 0.0), (0.0, RATED)] {
        let mut plant = Plant::new(PlantParams::default()).unwrap();
        let shut = PlantInputs {
            v1_current_a: v1,
            v2_current_a: v2,
            ..engine(0.0, 0.0)
        };
        run(&mut plant, 0.2, shut);
        let o = plant.outputs();
        // 1 − e^(−0.2/0.03) = 0.9987 for the energised one, 0 for the other.
        let want = |i: f64| {
            if i > 0.0 {
                1.0 - (-0.2f64 / 0.03).exp()
            } else {
                0.0
            }
        };
        run(&mut plant, 0.3, shut);
        assert!((o.v1_closure - want(v1)).abs() < 1e-4, "{}", o.v1_closure);
        assert!((o.v2_closure - want(v2)).abs() < 1e-4, "{}", o.v2_closure);
        run(
            &mut plant,
            0.3,
            PlantInputs {
                sa_current_a: RATED,
                ..shut
            },
        );
        if v1 > 0.0 {
            assert!(wheel_deg(&plant).abs() < 0.5, "{}", wheel_deg(&plant));
        } else {
            // B trapped: the rod moves only by the oil spring of chamber B,
            // A_B·s ≈ V_B·p_B/β + c_AB·(p_A − p_B)·t (≈ 2.3 mm, under 1°: the
            // compression of B plus the cross-piston leakage into it).
            let h = &plant.params().hydraulics;
            let v_b = h.cylinder_dead_volume_m3 + h.area_b_m2() * h.cylinder_half_stroke_m;
            let o = plant.outputs();
            let cross = h.cylinder_leakage_m3_per_s_per_pa * (o.chamber_a_pa - o.chamber_b_pa) * 0.3;
            let s = (v_b * o.chamber_b_pa / h.bulk_modulus_pa + cross) / h.area_b_m2();
            let got = plant.state().rod_position_m;
            assert!((got - s).abs() < 0.05 * s, "{got} vs {s}");
            assert!(wheel_deg(&plant).abs() < 1.5);
        }
        assert_ledger_closes(&plant);
    }
    let mut plant = Plant::new(PlantParams::default()).unwrap();
    run(&mut plant, 0.5, engine(RATED, 0.0));
    assert!(wheel_deg(&plant) > 20.0);
}

#[test]
fn hose_burst_a_and_b_empty_their_chamber_and_leak_by_the_orifice_law() {
    let d = PlantParams::default();
    let h = &d.hydraulics;
    let k = orifice_k(&d);
    let q_set = h.flow_control_m3_per_s.unwrap();
    for (fault, u, want_chamber_a) in [
        (PlantFault::HoseABurst, engine(RATED, 0.0), true),
        (PlantFault::HoseBBurst, engine(0.0, RATED), false),
    ] {
        let mut plant = Plant::new(d.clone()).unwrap();
        plant.set_fault(fault);
        run(&mut plant, 0.5, u);
        let o = plant.outputs();
        let p = if want_chamber_a {
            o.chamber_a_pa
        } else {
            o.chamber_b_pa
        };
        // All the metered flow runs out of the hose: Δp = (q_set/(k·A))² ≈ 0.4 bar,
        // far below the ≈ 29 bar the wheels need to turn.
        let expect = (q_set / (k * h.hose_burst_area_m2)).powi(2);
        assert!((p - expect).abs() < 0.02 * expect, "{fault:?}: {p} vs {expect}");
        assert!(p < 1.0 * BAR);
        let law = k * h.hose_burst_area_m2 * p.sqrt();
        assert!(
            (o.leak_flow_m3_per_s - law).abs() < 1e-3 * law,
            "{} vs {law}",
            o.leak_flow_m3_per_s
        );
        assert!(wheel_deg(&plant).abs() < 1.0, "{}", wheel_deg(&plant));
        assert_ledger_closes(&plant);
        // The leak is counted as a return: ≈ q_set for most of the run.
        let v = plant.volumes();
        assert!(v.leak_m3 > 0.8 * 0.5 * q_set && v.leak_m3 < v.tank_return_m3);
    }
}

#[test]
fn pump_line_burst_drops_the_pump_pressure_to_the_orifice_drop() {
    let d = PlantParams::default();
    let h = &d.hydraulics;
    let mut plant = Plant::new(d.clone()).unwrap();
    plant.set_fault(PlantFault::HosePBurst);
    run(&mut plant, 0.3, engine(0.0, 0.0));
    let o = plant.outputs();
    let expect = (h.pump_flow_m3_per_s / (orifice_k(&d) * h.hose_burst_area_m2)).powi(2);
    assert!(
        (o.pump_pressure_pa - expect).abs() < 0.01 * expect,
        "{}",
        o.pump_pressure_pa
    );
    assert_eq!(o.relief_power_w, 0.0);
    assert!((o.leak_flow_m3_per_s - h.pump_flow_m3_per_s).abs() < 0.005 * h.pump_flow_m3_per_s);
    assert_ledger_closes(&plant);
}

#[test]
fn pump_lost_delivers_nothing_and_the_wheels_do_not_move() {
    let mut plant = Plant::new(PlantParams::default()).unwrap();
    plant.set_fault(PlantFault::PumpLost);
    run(&mut plant, 0.5, engine(RATED, 0.0));
    let o = plant.outputs();
    assert!(o.pump_flow_m3_per_s.abs() < 1e-9, "{}", o.pump_flow_m3_per_s);
    assert!(wheel_deg(&plant).abs() < 0.01);
    // Cleared, the same input steers.
    plant.clear_fault(PlantFault::PumpLost);
    assert!(plant.faults().is_empty());
    run(&mut plant, 0.5, engine(RATED, 0.0));
    assert!(wheel_deg(&plant) > 20.0);
}

#[test]
fn spool_stuck_left_or_right_steers_with_no_coil_current_and_stuck_centre_ignores_the_coils() {
    // The default does 60° in ≈ 1 s with SA energised (docs/plant.md); a spool
    // stuck at full travel does the same without any current.
    for (fault, sign) in [
        (PlantFault::MainSpoolStuckLeft, 1.0),
        (PlantFault::MainSpoolStuckRight, -1.0),
    ] {
        let mut plant = Plant::new(PlantParams::default()).unwrap();
        plant.set_fault(fault);
        run(&mut plant, 1.0, engine(0.0, 0.0));
        assert!(
            sign * wheel_deg(&plant) > 55.0,
            "{fault:?}: {}",
            wheel_deg(&plant)
        );
        assert_eq!(plant.outputs().main_spool, sign);
        // The opposite coil does not free it.
        run(
            &mut plant,
            0.2,
            if sign > 0.0 {
                engine(0.0, RATED)
            } else {
                engine(RATED, 0.0)
            },
        );
        assert_eq!(plant.outputs().main_spool, sign);
        assert_ledger_closes(&plant);
    }
    let mut plant = Plant::new(PlantParams::default()).unwrap();
    plant.set_fault(PlantFault::MainSpoolStuckCentre);
    run(&mut plant, 0.5, engine(RATED, 0.0));
    assert!(wheel_deg(&plant).abs() < 0.01);
    assert!(plant.outputs().pump_pressure_pa > plant.params().hydraulics.relief_pressure_pa);
    // Freed, the spool follows SA again.
    plant.clear_faults();
    run(&mut plant, 0.5, engine(RATED, 0.0));
    assert!(wheel_deg(&plant) > 20.0);
}

#[test]
fn relief_stuck_open_holds_the_pump_at_its_rated_drop_scaled_and_cannot_steer() {
    // An orifice passing the rated flow at the override drop passes q at
    // Δp_override·(q/q_rated)²: 10 bar·(10/12)² = 6.9 bar, below the 29 bar load.
    let d = PlantParams::default();
    let h = &d.hydraulics;
    let mut plant = Plant::new(d.clone()).unwrap();
    plant.set_fault(PlantFault::ReliefStuckOpen);
    run(&mut plant, 0.3, engine(0.0, 0.0));
    let expect = h.relief_override_pa * (h.pump_flow_m3_per_s / h.relief_rated_flow_m3_per_s).powi(2);
    let p = plant.outputs().pump_pressure_pa;
    assert!((p - expect).abs() < 0.01 * expect, "{p} vs {expect}");
    // The heat is now p·Q ≈ 116 W instead of the closed centre's ≈ 2 kW.
    let heat = plant.outputs().relief_power_w;
    assert!(
        (heat - expect * h.pump_flow_m3_per_s).abs() < 0.02 * heat,
        "{heat}"
    );
    run(&mut plant, 0.5, engine(RATED, 0.0));
    assert!(wheel_deg(&plant).abs() < 0.5, "{}", wheel_deg(&plant));
    assert_ledger_closes(&plant);
}

#[test]
fn flow_control_stuck_closed_passes_only_leakage() {
    let d = PlantParams::default();
    let mut plant = Plant::new(d.clone()).unwrap();
    plant.set_fault(PlantFault::FlowControlStuckClosed);
    run(&mut plant, 0.5, engine(RATED, 0.0));
    let o = plant.outputs();
    // Into A: at most the clearance leakage at the relief pressure (≈ 0.03 L/min).
    let leak = d.hydraulics.main_valve.leakage_m3_per_s_per_pa * 140.0 * BAR;
    assert!(o.flow_into_a_m3_per_s.abs() < leak, "{}", o.flow_into_a_m3_per_s);
    assert!(wheel_deg(&plant).abs() < 0.1);
    assert!(o.pump_pressure_pa > d.hydraulics.relief_pressure_pa);
    assert_ledger_closes(&plant);
}

#[test]
fn check_valve_stuck_open_drains_the_aux_line_through_the_pump_at_its_leakage_time_constant() {
    // Leak-free aux valve (as `check_valve_keeps_aux_line_charged_when_motor_stops`):
    // healthy, the line holds the aux relief's cracking pressure; with the check
    // valve stuck open it drains through the pump's leakage g into the reservoir,
    // p(t) = p0·exp(−t·g·β/V_X).
    let mut p = PlantParams::default();
    p.hydraulics.aux_valve.leakage_m3_per_s_per_pa = 0.0;
    let h = p.hydraulics.clone();
    let mut plant = Plant::new(p).unwrap();
    let on = PlantInputs {
        v1_current_a: RATED,
        v2_current_a: RATED,
        aux_motor_voltage_v: 24.0,
        ..PlantInputs::default()
    };
    run(&mut plant, 0.3, on);
    run(&mut plant, 1.0, PlantInputs::default());
    let p0 = plant.state().aux_pressure_pa;
    assert!((p0 - h.aux_relief_pressure_pa).abs() < 1e-3 * p0);
    let reservoir0 = plant.state().secondary_reservoir_m3;
    plant.set_fault(PlantFault::CheckValveStuckOpen);
    let t = 0.2;
    run(&mut plant, t, PlantInputs::default());
    let tau = h.aux_line_volume_m3 / (h.bulk_modulus_pa * h.aux_pump_leakage_m3_per_s_per_pa);
    let expect = p0 * (-t / tau).exp();
    let got = plant.state().aux_pressure_pa;
    assert!((got - expect).abs() < 0.005 * p0, "{got} vs {expect}");
    // The oil went back to the secondary reservoir: V_X·Δp/β.
    let back = plant.state().secondary_reservoir_m3 - reservoir0;
    let want = h.aux_line_volume_m3 * (p0 - got) / h.bulk_modulus_pa;
    assert!((back - want).abs() < 1e-3 * want, "{back} vs {want}");
    assert_ledger_closes(&plant);
}

#[test]
fn check_valve_stuck_closed_gives_no_aux_delivery_and_the_motor_runs_unloaded() {
    let d = PlantParams::default();
    let h = &d.hydraulics;
    let mut plant = Plant::new(d.clone()).unwrap();
    plant.set_fault(PlantFault::CheckValveStuckClosed);
    let u = PlantInputs {
        aux_left_current_a: RATED,
        v1_current_a: RATED,
        v2_current_a: RATED,
        aux_motor_voltage_v: h.aux_motor_rated_voltage_v,
        ..PlantInputs::default()
    };
    run(&mut plant, 0.5, u);
    let o = plant.outputs();
    assert_eq!(o.aux_pump_flow_m3_per_s, 0.0);
    assert!(wheel_deg(&plant).abs() < 0.01);
    // No pump torque: the motor reaches its no-load speed (τ ≈ 17 ms), where its
    // torque k·(V − k·ω)/R carries the drag alone: ω = V/k − R·T_drag/k².
    let k = h.aux_motor_emf_constant_v_s();
    let w0 = h.aux_motor_rated_voltage_v / k
        - h.aux_motor_resistance_ohm * h.aux_motor_friction_torque_n_m / (k * k);
    assert!(w0 < h.aux_motor_no_load_speed_rad_per_s - 1.0);
    assert!(
        (o.aux_motor_speed_rad_per_s - w0).abs() < 1e-3 * w0,
        "{} against {w0}",
        o.aux_motor_speed_rad_per_s
    );
}

#[test]
fn a_motor_switched_off_carries_no_current_and_its_drag_brings_it_to_rest() {
    // The check valve stuck closed takes the pump's torque away, so the rotor, once
    // its circuit opens, slows on the drag alone at T_drag/J: from ω₀ it stops at
    // t = J·ω₀/T_drag (1.24 s for the defaults) and stays there. Through a circuit
    // left closed at 0 V (a short) the same rotor would brake at once, −k·ω/R.
    let d = PlantParams::default();
    let h = &d.hydraulics;
    let on = PlantInputs {
        aux_motor_voltage_v: h.aux_motor_rated_voltage_v,
        ..PlantInputs::default()
    };
    let spun_up = || {
        let mut plant = Plant::new(d.clone()).unwrap();
        plant.set_fault(PlantFault::CheckValveStuckClosed);
        run(&mut plant, 0.3, on);
        plant
    };
    let k = h.aux_motor_emf_constant_v_s();
    let mut shorted = spun_up();
    let w0 = shorted.outputs().aux_motor_speed_rad_per_s;
    shorted.step(DT, &PlantInputs::default());
    let braking = shorted.outputs().aux_motor_current_a;
    assert!(
        braking < -0.9 * k * w0 / h.aux_motor_resistance_ohm,
        "{braking} A"
    );

    let mut plant = spun_up();
    let off = PlantInputs {
        aux_motor_circuit_open: true,
        ..PlantInputs::default()
    };
    let decel = h.aux_motor_friction_torque_n_m / h.aux_motor_inertia_kg_m2;
    let stop_s = w0 / decel;
    assert!(stop_s > 1.0 && stop_s < 1.5, "{stop_s} s");
    let mut t = 0.0;
    let mut last_w = w0;
    while t < stop_s + 0.05 {
        plant.step(DT, &off);
        t += DT;
        let o = plant.outputs();
        assert_eq!(o.aux_motor_current_a, 0.0, "at {t} s");
        let w = o.aux_motor_speed_rad_per_s;
        assert!(w <= last_w, "the rotor sped up at {t} s");
        last_w = w;
        if t < stop_s - 1e-3 {
            // a constant deceleration: the explicit step is exact to round-off
            let expected = w0 - decel * t;
            assert!(
                (w - expected).abs() < 1e-6 * w0,
                "{w} against {expected} at {t} s"
            );
        }
    }
    assert_eq!(plant.outputs().aux_motor_speed_rad_per_s, 0.0);
}

#[test]
fn shutoff_valve_stuck_closed_blocks_its_line_and_stuck_open_ignores_its_coil() {
    // V1 stuck closed, no current: SA cannot steer left (the A line is blocked).
    let mut plant = Plant::new(PlantParams::default()).unwrap();
    plant.set_fault(PlantFault::V1StuckClosed);
    run(&mut plant, 0.5, engine(RATED, 0.0));
    assert_eq!(plant.outputs().v1_closure, 1.0);
    assert!(wheel_deg(&plant).abs() < 0.5);
    assert_ledger_closes(&plant);
    // V2 stuck closed: SB cannot steer right.
    let mut plant = Plant::new(PlantParams::default()).unwrap();
    plant.set_fault(PlantFault::V2StuckClosed);
    run(&mut plant, 0.5, engine(0.0, RATED));
    assert_eq!(plant.outputs().v2_closure, 1.0);
    assert!(wheel_deg(&plant).abs() < 0.5);
    // V2 stuck open with the main spool stuck left (B→T open) and the engine off:
    // the aux circuit steering right feeds B, and B drains through V2 and the main
    // valve's B→T edge (4.5 L/min at well under 1 bar), so the wheels cannot turn
    // right; healthy, V2 closes and the aux circuit steers.
    let aux_right = PlantInputs {
        aux_right_current_a: RATED,
        v1_current_a: RATED,
        v2_current_a: RATED,
        aux_motor_voltage_v: 24.0,
        ..PlantInputs::default()
    };
    let mut angles = [0.0; 2];
    for (i, v2_stuck) in [false, true].into_iter().enumerate() {
        let mut plant = Plant::new(PlantParams::default()).unwrap();
        plant.set_fault(PlantFault::MainSpoolStuckLeft);
        if v2_stuck {
            plant.set_fault(PlantFault::V2StuckOpen);
        }
        run(&mut plant, 1.0, aux_right);
        assert_eq!(plant.outputs().v2_closure, if v2_stuck { 0.0 } else { 1.0 });
        assert!(plant.outputs().v1_closure > 0.999);
        angles[i] = wheel_deg(&plant);
        assert_ledger_closes(&plant);
    }
    assert!(angles[0] < -15.0 && angles[1].abs() < 1.0, "{angles:?}");
}

#[test]
fn aux_motor_stalled_stays_at_rest_and_draws_its_stall_current() {
    let d = PlantParams::default();
    let h = &d.hydraulics;
    let mut plant = Plant::new(d.clone()).unwrap();
    plant.set_fault(PlantFault::AuxMotorStalled);
    let u = PlantInputs {
        aux_left_current_a: RATED,
        v1_current_a: RATED,
        v2_current_a: RATED,
        aux_motor_voltage_v: 24.0,
        ..PlantInputs::default()
    };
    run(&mut plant, 0.3, u);
    let o = plant.outputs();
    assert_eq!(o.aux_motor_speed_rad_per_s, 0.0);
    assert_eq!(o.aux_pump_flow_m3_per_s, 0.0);
    let stall = 24.0 / h.aux_motor_resistance_ohm;
    assert!((o.aux_motor_current_a - stall).abs() < 1e-12 * stall);
    assert!(wheel_deg(&plant).abs() < 0.01);
}

#[test]
fn every_fault_keeps_the_state_finite_and_the_ledger_closed() {
    for f in PlantFault::ALL {
        let mut plant = Plant::new(PlantParams::default()).unwrap();
        plant.set_fault(f);
        assert!(plant.faults().contains(f));
        run(&mut plant, 0.2, engine(RATED, 0.0));
        run(
            &mut plant,
            0.2,
            PlantInputs {
                aux_right_current_a: RATED,
                v1_current_a: RATED,
                v2_current_a: RATED,
                aux_motor_voltage_v: 24.0,
                ..engine(0.0, 0.0)
            },
        );
        assert!(plant.state().to_array().iter().all(|x| x.is_finite()), "{f:?}");
        assert_ledger_closes(&plant);
    }
}

#[test]
fn the_general_step_with_no_fault_set_is_the_healthy_fast_step() {
    // The faulted / open-centre path is the general step with every extra element;
    // with no fault and a closed centre every extra flow is zero, so it must give the
    // healthy fast step's numbers (to round-off: the two sum in different orders).
    let mut a = Plant::new(PlantParams::default()).unwrap();
    let mut b = a.clone();
    // 0.8 s left (≈ 47°), 0.4 s held, 1.2 s right (≈ −23° at the end).
    for i in 0..24_000 {
        let u = if i < 8_000 {
            engine(RATED, 0.0)
        } else if i < 12_000 {
            engine(0.0, 0.0)
        } else {
            engine(0.0, RATED)
        };
        assert!(a.refresh_caches(DT, &u) && b.refresh_caches(DT, &u));
        a.integrate_fast::<false, false>(DT, &u);
        b.integrate_general(DT, &u);
    }
    let (sa, sb) = (a.state().to_array(), b.state().to_array());
    for k in 0..N_STATES {
        let scale = sa[k].abs().max(sb[k].abs()).max(1e-9);
        assert!(
            (sa[k] - sb[k]).abs() < 1e-9 * scale,
            "state {k}: {} vs {}",
            sa[k],
            sb[k]
        );
    }
    assert!(wheel_deg(&a) < -5.0);
}

#[test]
fn aux_relief_stuck_open_holds_the_aux_line_at_the_orifice_drop_of_the_pump_flow() {
    // Engine off, the aux motor on 24 V, the aux valve centred: healthy, the pump
    // dead-heads against its relief (p_X above the 100 bar cracking pressure); with
    // the relief stuck open the line sits where the pump's delivery passes the stuck
    // opening, p_X = (q_X/(k·A))² (orifice law; the valve's clearance leakage is
    // < 0.1 % of it).
    let d = PlantParams::default();
    let h = &d.hydraulics;
    let u = PlantInputs {
        aux_motor_voltage_v: 24.0,
        ..PlantInputs::default()
    };
    let mut healthy = Plant::new(d.clone()).unwrap();
    run(&mut healthy, 0.5, u);
    assert!(healthy.outputs().aux_pressure_pa > h.aux_relief_pressure_pa);
    let mut plant = Plant::new(d.clone()).unwrap();
    plant.set_fault(PlantFault::AuxReliefStuckOpen);
    run(&mut plant, 0.5, u);
    let o = plant.outputs();
    let a = h.aux_relief_stuck_open_area_m2();
    // the area from the rating: rated flow at the override drop
    let rated = orifice_k(&d) * a * h.aux_relief_override_pa.sqrt();
    assert!((rated - h.aux_relief_rated_flow_m3_per_s).abs() < 1e-12);
    let want = (o.aux_pump_flow_m3_per_s / (orifice_k(&d) * a)).powi(2);
    assert!(o.aux_pump_flow_m3_per_s > 0.0);
    assert!(
        (o.aux_pressure_pa - want).abs() < 0.01 * want,
        "{} vs {want}",
        o.aux_pressure_pa
    );
    assert!(o.aux_pressure_pa < 0.5 * h.aux_relief_pressure_pa);
    assert_ledger_closes(&plant);
}

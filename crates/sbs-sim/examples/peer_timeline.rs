//! The Rust side of the SciPy peer (`benches/peers/`, docs/performance.md "Peer: SciPy").
//!
//! Runs the plant alone on the valve-command timeline of the plant benchmark (the 10 s
//! turn of `crates/sbs-hydraulics/benches/common/scenario.rs`, included below, so the
//! two cannot drift apart) with the parameters of a vehicle file (default
//! `vehicles/mf135.toml`, the paper's tractor), and
//! - times the integration alone: the benchmark's own loop
//!   (`scenario::ten_seconds_by_ticks`, inputs held per 1 ms tick), wall time of that
//!   call only, median of N repeats (the plant built before the clock starts);
//! - records the same run once more, sampled at the end of every 1 ms tick, and checks
//!   that it is the timed run bit for bit (the sum of the rod positions the benchmark
//!   loop returns);
//! - with `--out DIR`, writes `DIR/rust_trace.csv` (t, rod position and velocity, wheel
//!   angle, the four pressures, main spool, heading; SI units) and `DIR/run.json`: the
//!   plant parameters it used (SI, the fields of `PlantParams` by name), the timeline
//!   (each segment's start time and its `PlantInputs`) and the timing. The Python peer
//!   reads its numbers from that file, not from a copy.
//!
//! It lives in `sbs-sim` rather than `sbs-hydraulics` because it loads the vehicle file
//! (`sbs-config`), which `sbs-hydraulics` does not depend on.
//!
//! `cargo run --release -p sbs-sim --example peer_timeline -- [--out DIR] [--dt S |
//! --adaptive RTOL [--method richardson|ros34pw2]] [--repeats N] [--vehicle FILE|NAME]`;
//! `--adaptive` integrates with the plant's error-controlled solver
//! (`sbs_hydraulics::Adaptive`, issue 17) instead of the fixed step, advanced tick by
//! tick as `sbs simulate --solver adaptive` does, with its linearly implicit Euler pair
//! (the default, `sbs simulate`'s) or its Rosenbrock-W step (`--method ros34pw2`). Without `--out` it prints the timing and writes
//! nothing (CI runs every example once, in a debug build: one repeat there).
use sbs_config::Vehicle;
use sbs_hydraulics::{
    Adaptive, AdaptiveMethod, AdaptiveTolerances, LinkageKind, Plant, PlantInputs, PlantParams,
};
use std::fmt::Write as _;
use std::time::Instant;

#[allow(dead_code)] // `ten_seconds_by_steps` is the bench's, not used here.
#[path = "../../sbs-hydraulics/benches/common/scenario.rs"]
mod scenario;

/// Length of the benchmark's run, s (`scenario::ten_seconds_by_ticks` runs 10 s).
const DURATION_S: f64 = 10.0;

struct Args {
    out: Option<String>,
    dt_s: f64,
    /// The adaptive solver's relative tolerance, when it integrates.
    adaptive_rtol: Option<f64>,
    /// The adaptive solver's method (`--method`).
    method: AdaptiveMethod,
    repeats: usize,
    vehicle: String,
}

fn parse_args() -> Result<Args, String> {
    let mut a = Args {
        out: None,
        dt_s: 1e-4,
        adaptive_rtol: None,
        method: AdaptiveMethod::Richardson,
        repeats: if cfg!(debug_assertions) { 1 } else { 31 },
        vehicle: "mf135".into(),
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or_else(|| format!("{flag} needs a value"));
        match flag.as_str() {
            "--out" => a.out = Some(value()?),
            "--dt" => a.dt_s = value()?.parse().map_err(|e| format!("--dt: {e}"))?,
            "--adaptive" => {
                let rtol: f64 = value()?.parse().map_err(|e| format!("--adaptive: {e}"))?;
                if !(rtol > 0.0 && rtol < 1.0) {
                    return Err("--adaptive: a relative tolerance in (0, 1)".into());
                }
                a.adaptive_rtol = Some(rtol);
            }
            "--method" => {
                a.method = match value()?.as_str() {
                    "richardson" => AdaptiveMethod::Richardson,
                    "ros34pw2" => AdaptiveMethod::Ros34pw2,
                    other => return Err(format!("--method: richardson or ros34pw2, not {other:?}")),
                }
            }
            "--repeats" => a.repeats = value()?.parse().map_err(|e| format!("--repeats: {e}"))?,
            "--vehicle" => a.vehicle = value()?,
            other => {
                return Err(format!(
                    "unknown argument {other:?} (--out, --dt, --adaptive, --method, --repeats, --vehicle)"
                ))
            }
        }
    }
    let steps = scenario::TICK_S / a.dt_s;
    if !(a.dt_s > 0.0 && (steps - steps.round()).abs() < 1e-9) || a.repeats == 0 {
        return Err("--dt must divide the 1 ms tick, --repeats must be ≥ 1".into());
    }
    Ok(a)
}

/// The timeline's segments: each tick's inputs, kept where they differ from the
/// tick before (the inputs are piecewise constant, changing at tick starts).
fn timeline() -> Vec<(f64, PlantInputs)> {
    let ticks = (DURATION_S / scenario::TICK_S).round() as u32;
    let mut segments: Vec<(f64, PlantInputs)> = Vec::new();
    for k in 0..ticks {
        let t = k as f64 * scenario::TICK_S;
        let u = scenario::turn_inputs(t);
        if segments.last().is_none_or(|(_, last)| *last != u) {
            segments.push((t, u));
        }
    }
    segments
}

/// One JSON number (Rust's shortest round-trip form, so the peer reads the same f64).
fn num(x: f64) -> String {
    assert!(x.is_finite(), "JSON has no {x}");
    format!("{x:?}")
}

/// The plant parameters as a flat JSON object of SI numbers, named as the fields of
/// [`PlantParams`] (`section.field`); choices as strings.
fn params_json(p: &PlantParams) -> String {
    let h = &p.hydraulics;
    let l = &p.linkage;
    let mut f: Vec<(String, String)> = Vec::new();
    let mut n = |k: &str, x: f64| f.push((k.to_string(), num(x)));
    n("hydraulics.oil_density_kg_per_m3", h.oil_density_kg_per_m3);
    n("hydraulics.bulk_modulus_pa", h.bulk_modulus_pa);
    n("hydraulics.discharge_coefficient", h.discharge_coefficient);
    n(
        "hydraulics.orifice_transition_pressure_pa",
        h.orifice_transition_pressure_pa,
    );
    n("hydraulics.pump_flow_m3_per_s", h.pump_flow_m3_per_s);
    n("hydraulics.pump_rated_speed_rpm", h.pump_rated_speed_rpm);
    n(
        "hydraulics.pump_leakage_m3_per_s_per_pa",
        h.pump_leakage_m3_per_s_per_pa,
    );
    n("hydraulics.pump_line_volume_m3", h.pump_line_volume_m3);
    n("hydraulics.relief_pressure_pa", h.relief_pressure_pa);
    n("hydraulics.relief_override_pa", h.relief_override_pa);
    n(
        "hydraulics.relief_rated_flow_m3_per_s",
        h.relief_rated_flow_m3_per_s,
    );
    // 0 = no flow control valve (as the vehicle key).
    n(
        "hydraulics.flow_control_m3_per_s",
        h.flow_control_m3_per_s.unwrap_or(0.0),
    );
    n("hydraulics.flow_control_min_drop_pa", h.flow_control_min_drop_pa);
    for (prefix, v) in [("main_valve", &h.main_valve), ("aux_valve", &h.aux_valve)] {
        let key = |s: &str| format!("hydraulics.{prefix}.{s}");
        n(
            &key("spool_natural_frequency_rad_per_s"),
            v.spool_natural_frequency_rad_per_s,
        );
        n(&key("spool_damping_ratio"), v.spool_damping_ratio);
        n(&key("max_area_m2"), v.max_area_m2);
        n(&key("overlap_fraction"), v.overlap_fraction);
        n(&key("leakage_m3_per_s_per_pa"), v.leakage_m3_per_s_per_pa);
        n(&key("solenoid.pickup_current_a"), v.solenoid.pickup_current_a);
        n(&key("solenoid.release_current_a"), v.solenoid.release_current_a);
    }
    n("hydraulics.shutoff_open_area_m2", h.shutoff_open_area_m2);
    n("hydraulics.shutoff_leakage_area_m2", h.shutoff_leakage_area_m2);
    n("hydraulics.shutoff_time_constant_s", h.shutoff_time_constant_s);
    n(
        "hydraulics.shutoff_solenoid.pickup_current_a",
        h.shutoff_solenoid.pickup_current_a,
    );
    n(
        "hydraulics.shutoff_solenoid.release_current_a",
        h.shutoff_solenoid.release_current_a,
    );
    n("hydraulics.cylinder_bore_m", h.cylinder_bore_m);
    n("hydraulics.cylinder_rod_m", h.cylinder_rod_m);
    n("hydraulics.cylinder_half_stroke_m", h.cylinder_half_stroke_m);
    n("hydraulics.cylinder_dead_volume_m3", h.cylinder_dead_volume_m3);
    n(
        "hydraulics.cylinder_leakage_m3_per_s_per_pa",
        h.cylinder_leakage_m3_per_s_per_pa,
    );
    n("hydraulics.seal_coulomb_friction_n", h.seal_coulomb_friction_n);
    n(
        "hydraulics.seal_viscous_friction_n_s_per_m",
        h.seal_viscous_friction_n_s_per_m,
    );
    n(
        "hydraulics.friction_velocity_scale_m_per_s",
        h.friction_velocity_scale_m_per_s,
    );
    n("hydraulics.piston_mass_kg", h.piston_mass_kg);
    n(
        "hydraulics.end_stop_stiffness_n_per_m",
        h.end_stop_stiffness_n_per_m,
    );
    n(
        "hydraulics.end_stop_damping_n_s_per_m",
        h.end_stop_damping_n_s_per_m,
    );
    n(
        "hydraulics.aux_pump_displacement_m3_per_rev",
        h.aux_pump_displacement_m3_per_rev,
    );
    n(
        "hydraulics.aux_pump_leakage_m3_per_s_per_pa",
        h.aux_pump_leakage_m3_per_s_per_pa,
    );
    n("hydraulics.aux_line_volume_m3", h.aux_line_volume_m3);
    n("hydraulics.aux_relief_pressure_pa", h.aux_relief_pressure_pa);
    n("hydraulics.aux_relief_override_pa", h.aux_relief_override_pa);
    n(
        "hydraulics.aux_relief_rated_flow_m3_per_s",
        h.aux_relief_rated_flow_m3_per_s,
    );
    n(
        "hydraulics.aux_motor_rated_voltage_v",
        h.aux_motor_rated_voltage_v,
    );
    n(
        "hydraulics.aux_motor_no_load_speed_rad_per_s",
        h.aux_motor_no_load_speed_rad_per_s,
    );
    n("hydraulics.aux_motor_resistance_ohm", h.aux_motor_resistance_ohm);
    n("hydraulics.aux_motor_inertia_kg_m2", h.aux_motor_inertia_kg_m2);
    n(
        "hydraulics.secondary_reservoir_volume_m3",
        h.secondary_reservoir_volume_m3,
    );
    n("linkage.kingpin_arm_m", l.kingpin_arm_m);
    n("linkage.steered_mass_kg", l.steered_mass_kg);
    n("linkage.axle_load_n", l.axle_load_n);
    n("linkage.tyre_road_friction", l.tyre_road_friction);
    n("linkage.tyre_width_m", l.tyre_width_m);
    n("linkage.kingpin_offset_m", l.kingpin_offset_m);
    n("linkage.scrub_residual_fraction", l.scrub_residual_fraction);
    n("linkage.scrub_decay_speed_m_per_s", l.scrub_decay_speed_m_per_s);
    n("linkage.pneumatic_trail_m", l.pneumatic_trail_m);
    n("linkage.caster_trail_m", l.caster_trail_m);
    n("vehicle.wheelbase_m", p.vehicle.wheelbase_m);
    let choice = |x: &str| format!("\"{x}\"");
    f.push((
        "hydraulics.cylinder_kind".into(),
        choice(&format!("{:?}", h.cylinder_kind).to_lowercase()),
    ));
    f.push((
        "hydraulics.valve_centre".into(),
        choice(&format!("{:?}", h.valve_centre).to_lowercase()),
    ));
    f.push((
        "linkage.kind".into(),
        choice(&format!("{:?}", l.kind).to_lowercase()),
    ));
    let body: Vec<String> = f.iter().map(|(k, v)| format!("    \"{k}\": {v}")).collect();
    format!("{{\n{}\n  }}", body.join(",\n"))
}

fn inputs_json(u: &PlantInputs) -> String {
    format!(
        "{{\"sa_current_a\": {}, \"sb_current_a\": {}, \"aux_left_current_a\": {}, \"aux_right_current_a\": {}, \
         \"v1_current_a\": {}, \"v2_current_a\": {}, \"aux_motor_voltage_v\": {}, \"engine_speed_rpm\": {}, \
         \"vehicle_speed_m_per_s\": {}}}",
        num(u.sa_current_a),
        num(u.sb_current_a),
        num(u.aux_left_current_a),
        num(u.aux_right_current_a),
        num(u.v1_current_a),
        num(u.v2_current_a),
        num(u.aux_motor_voltage_v),
        num(u.engine_speed_rpm),
        num(u.vehicle_speed_m_per_s)
    )
}

/// The benchmark's 10 s turn with the adaptive solver, advanced tick by tick (the
/// inputs piecewise constant per tick, as the co-simulation holds them): the sum of
/// the rod positions after each tick (as `scenario::ten_seconds_by_ticks`) and the
/// solver's memory.
fn adaptive_ten_seconds(plant: &mut Plant, tol: AdaptiveTolerances, ticks: u64) -> (f64, Adaptive) {
    let mut a = Adaptive::new(tol);
    let mut acc = 0.0;
    for k in 0..ticks {
        let u = scenario::turn_inputs(k as f64 * scenario::TICK_S);
        a.advance(plant, scenario::TICK_S, std::hint::black_box(&u));
        acc += plant.state().rod_position_m;
    }
    (acc, a)
}

fn main() {
    let args = parse_args().unwrap_or_else(|e| {
        eprintln!("peer_timeline: {e}");
        std::process::exit(2)
    });
    let vehicle = Vehicle::load(&args.vehicle).unwrap_or_else(|e| {
        eprintln!("peer_timeline: {e}");
        std::process::exit(2)
    });
    let params = vehicle.plant_params().unwrap_or_else(|e| {
        eprintln!("peer_timeline: {}: {e:?}", args.vehicle);
        std::process::exit(2)
    });
    // The peer writes the parallel linkage only (docs/plant.md); say so rather than
    // compare different models.
    if params.linkage.kind != LinkageKind::Parallel {
        eprintln!("peer_timeline: the SciPy peer models the parallel linkage only");
        std::process::exit(2)
    }
    let dt = args.dt_s;
    let steps_per_tick = (scenario::TICK_S / dt).round() as u64;
    let ticks = (DURATION_S / scenario::TICK_S).round() as u64;

    // Timing: the benchmark's loop alone.
    let mut walls = Vec::with_capacity(args.repeats);
    let mut timed_sum = 0.0;
    let tolerances = args.adaptive_rtol.map(|rtol| AdaptiveTolerances {
        rtol,
        method: args.method,
        ..AdaptiveTolerances::default()
    });
    for _ in 0..args.repeats {
        let mut plant = Plant::new(params.clone()).expect("validated by plant_params");
        let t0 = Instant::now();
        timed_sum = std::hint::black_box(match tolerances {
            None => scenario::ten_seconds_by_ticks(&mut plant, dt),
            Some(tol) => adaptive_ten_seconds(&mut plant, tol, ticks).0,
        });
        walls.push(t0.elapsed().as_secs_f64());
    }
    walls.sort_by(f64::total_cmp);
    let median_s = walls[walls.len() / 2];

    // The trace: the same loop, sampled after every tick.
    let mut plant = Plant::new(params.clone()).expect("validated by plant_params");
    let mut csv = String::from(
        "t_s,rod_position_m,rod_velocity_m_per_s,wheel_angle_rad,pump_pressure_pa,aux_pressure_pa,\
         chamber_a_pa,chamber_b_pa,main_spool,heading_rad\n",
    );
    let mut sum = 0.0;
    let mut adaptive = tolerances.map(Adaptive::new);
    for k in 0..ticks {
        let u = scenario::turn_inputs(k as f64 * scenario::TICK_S);
        match &mut adaptive {
            None => {
                for _ in 0..steps_per_tick {
                    plant.step(dt, &u);
                }
            }
            Some(a) => {
                a.advance(&mut plant, scenario::TICK_S, &u);
            }
        }
        sum += plant.state().rod_position_m;
        let o = plant.outputs();
        let _ = writeln!(
            csv,
            "{},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?}",
            num((k + 1) as f64 * scenario::TICK_S),
            o.cylinder_position_m,
            o.cylinder_velocity_m_per_s,
            o.wheel_angle_mean_rad,
            o.pump_pressure_pa,
            o.aux_pressure_pa,
            o.chamber_a_pa,
            o.chamber_b_pa,
            o.main_spool,
            o.heading_rad
        );
    }
    assert_eq!(
        sum.to_bits(),
        timed_sum.to_bits(),
        "the recorded run is the timed run"
    );

    let (steps, evaluations, label, solver) = match &adaptive {
        None => (
            ticks * steps_per_tick,
            ticks * steps_per_tick,
            format!("fixed step {dt:e} s"),
            "fixed linearly implicit Euler".to_string(),
        ),
        Some(a) => match a.tolerances().method {
            AdaptiveMethod::Richardson => (
                a.stats().steps,
                a.stats().plant_steps,
                format!("adaptive rtol {:e}", a.tolerances().rtol),
                "adaptive: linearly implicit Euler with Richardson extrapolation".to_string(),
            ),
            AdaptiveMethod::Ros34pw2 => (
                a.stats().steps,
                a.stats().plant_steps,
                format!("adaptive rtol {:e}, ROS34PW2", a.tolerances().rtol),
                "adaptive: Rosenbrock-W ROS34PW2".to_string(),
            ),
        },
    };
    println!(
        "rust {label}: {steps} steps ({evaluations} plant steps evaluated), median {:.3} ms of {} runs (min {:.3}, max {:.3}) = {:.0}x real time",
        median_s * 1e3,
        walls.len(),
        walls[0] * 1e3,
        walls[walls.len() - 1] * 1e3,
        DURATION_S / median_s
    );
    let Some(out) = args.out else { return };
    let segments: Vec<String> = timeline()
        .iter()
        .map(|(t, u)| format!("    {{\"t_s\": {}, \"inputs\": {}}}", num(*t), inputs_json(u)))
        .collect();
    let walls_json: Vec<String> = walls.iter().map(|w| num(*w)).collect();
    let json = format!(
        "{{\n  \"vehicle\": \"{}\",\n  \"duration_s\": {},\n  \"sample_s\": {},\n  \"params\": {},\n  \
         \"timeline\": [\n{}\n  ],\n  \"rust\": {{\"solver\": \"{solver}\", \"label\": \"{label}\", \"dt_s\": {}, \
         \"steps\": {steps}, \"evaluations\": {evaluations}, \"repeats\": {}, \"wall_median_s\": {}, \"wall_s\": [{}]}}\n}}\n",
        args.vehicle.replace('\\', "\\\\").replace('"', "\\\""),
        num(DURATION_S),
        num(scenario::TICK_S),
        params_json(&params),
        segments.join(",\n"),
        match &adaptive {
            None => num(dt),
            Some(_) => "null".to_string(),
        },
        walls.len(),
        num(median_s),
        walls_json.join(", ")
    );
    let dir = std::path::Path::new(&out);
    std::fs::create_dir_all(dir).expect("create the output folder");
    std::fs::write(dir.join("rust_trace.csv"), csv).expect("write rust_trace.csv");
    std::fs::write(dir.join("run.json"), json).expect("write run.json");
    println!("wrote {}/rust_trace.csv and run.json", dir.display());
}

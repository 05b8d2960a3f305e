//! The campaign on small configurations (debug builds: a few dozen runs each):
//! determinism over jobs and shards, the known relay hazards classified as such, the
//! interlock and the ECU without them, and each default variant's fault-free run in
//! the phase the injection times name.
use sbs_campaign::fmea::{fmea_csv, fmea_md, read_part, runs_csv};
use sbs_campaign::{merge, run, samples, Class, Config, Phase, Results, Shard, DEFAULT_CONTROLS};

fn small(controls: &[&str], phases: &[Phase], only: &[&str]) -> Config {
    Config {
        controls: controls.iter().map(|s| s.to_string()).collect(),
        vehicle: "mf135".into(),
        speeds_kmh: vec![0.0],
        phases: phases.to_vec(),
        only: Some(only.iter().map(|s| s.to_string()).collect()),
        shard: Shard::WHOLE,
    }
}

fn go(c: &Config, jobs: usize) -> Results {
    run(c, jobs, &|_, _| {}).unwrap_or_else(|e| panic!("{e}"))
}

fn class_of(r: &Results, control: &str, fault: &str, phase: Phase) -> Class {
    r.rows
        .iter()
        .find(|x| {
            x.spec.control == control
                && x.spec.phase == phase
                && x.spec.mode.as_ref().is_some_and(|m| m.label() == fault)
        })
        .unwrap_or_else(|| panic!("no row {control} {fault} {phase:?}"))
        .outcome
        .class
}

const KNOWN: [(&str, Phase); 4] = [
    ("driver:opposite-press", Phase::Returning),
    ("C1:welded", Phase::Straight),
    ("P3:stuck-closed", Phase::Turning),
    ("supply:drop=0.05", Phase::Returning),
];

#[test]
fn the_known_relay_hazards_are_hazardous_the_interlock_removes_the_latch_up_and_the_ecu_has_none() {
    let c = small(
        &["fig5-dc", "fig5-interlocked", "ecu"],
        &[Phase::Straight, Phase::Turning, Phase::Returning],
        &KNOWN.map(|k| k.0),
    );
    let r = go(&c, 2);
    for (fault, phase) in KNOWN {
        assert_eq!(
            class_of(&r, "fig5-dc", fault, phase),
            Class::Hazardous,
            "fig5-dc {fault}"
        );
        if fault.starts_with("driver") || fault.starts_with("supply") {
            // the ECU lets the press win and keeps the return through a dropout
            assert_ne!(class_of(&r, "ecu", fault, phase), Class::Hazardous, "ecu {fault}");
        }
    }
    // P3 blind on the paper's tractor (no WAS): the ECU ends the return on its
    // dead-reckoned budget ≈ 8° off centre, stranded (a defect, docs/faults.md), but
    // it raises a code
    let blind = r
        .rows
        .iter()
        .find(|x| {
            x.spec.control == "ecu"
                && x.spec.phase == Phase::Turning
                && x.spec.mode.as_ref().unwrap().label() == "P3:stuck-closed"
        })
        .unwrap();
    assert!(blind.outcome.detect_ms.is_some() && blind.outcome.final_wheel_angle_deg.abs() > 2.0);
    // the ECU has no relay-circuit elements: no contactor rows at all
    assert!(r
        .rows
        .iter()
        .all(|x| x.spec.control != "ecu" || !x.spec.mode.as_ref().unwrap().label().starts_with("C1")));
    assert_ne!(
        class_of(&r, "fig5-interlocked", "driver:opposite-press", Phase::Returning),
        Class::Hazardous,
        "the interlock removes the latch-up"
    );
    // the relays give no warning, so nothing is detected on them
    assert!(r
        .rows
        .iter()
        .filter(|x| x.spec.control != "ecu")
        .all(|x| x.outcome.detect_ms.is_none()));
}

#[test]
fn the_tables_are_the_same_for_one_or_two_jobs_and_for_two_shards_merged() {
    let only = [
        "C2:wont-drop-out",
        "SB:coil-open",
        "P3:offset=2.5",
        "pump:lost",
        "hose_b:burst",
    ];
    let c = small(&["fig6-triplet"], &[Phase::Holding, Phase::AtLimit], &only);
    let (one, two) = (go(&c, 1), go(&c, 2));
    assert_eq!(one.rows.len(), 10);
    assert_eq!(runs_csv(&one), runs_csv(&two));
    assert_eq!(fmea_csv(&one), fmea_csv(&two));
    // two shards, each written as its part files and read back, then merged
    let parts: Vec<Results> = (1..=2)
        .map(|k| {
            let mut ck = c.clone();
            ck.shard = Shard { index: k, count: 2 };
            let part = go(&ck, 1);
            assert_eq!(part.rows.len(), 5);
            read_part(
                &format!("part{k}"),
                &sbs_campaign::fmea::manifest(&part),
                &runs_csv(&part),
            )
            .unwrap()
        })
        .collect();
    let merged = merge(parts.clone()).unwrap();
    assert_eq!(runs_csv(&merged), runs_csv(&one));
    assert_eq!(fmea_csv(&merged), fmea_csv(&one));
    assert_eq!(fmea_md(&merged), fmea_md(&one));
    // a part twice, or one missing, is refused
    assert!(merge(vec![parts[0].clone(), parts[0].clone()]).is_err());
    assert!(merge(vec![parts[1].clone()]).is_err());
}

#[test]
fn each_default_variant_is_in_the_named_phase_at_its_injection_time() {
    // the fault-free runs, at standstill and at 10 km/h
    let c = small(&DEFAULT_CONTROLS, &[Phase::Straight], &["aux_supply:drop=0.05"]);
    let r = go(&c, 2);
    assert_eq!(r.rows.len(), 4);
    for control in DEFAULT_CONTROLS {
        for speed in sbs_campaign::SPEEDS_KMH {
            let spec = sbs_campaign::RunSpec {
                control: control.into(),
                vehicle: "mf135".into(),
                speed_kmh: speed,
                phase: Phase::Straight,
                mode: None,
            };
            let sc = sbs_sim::Scenario::parse(&spec.scenario_text(false), "b.toml").unwrap();
            let p = sbs_sim::runner::prepare(&sc, None, None).unwrap();
            let rows = p.run(sbs_sim::system::Steps::default(), |_| {}).unwrap().rows;
            let s = samples(&rows);
            let at = |t: f64| s.iter().find(|x| x.t_s >= t - 1e-9).unwrap().wheel_deg;
            let rate = |t: f64| (at(t + 0.02) - at(t - 0.02)) / 0.04;
            let who = format!("{control} at {speed} km/h");
            assert!(at(Phase::Straight.inject_s()).abs() < 0.5, "{who}");
            let t = Phase::Turning.inject_s();
            assert!(
                at(t) > 3.0 && rate(t) > 20.0,
                "{who}: turning {} at {} °/s",
                at(t),
                rate(t)
            );
            let t = Phase::Holding.inject_s();
            assert!(
                at(t) > 15.0 && rate(t).abs() < 2.0,
                "{who}: holding {} at {} °/s",
                at(t),
                rate(t)
            );
            let t = Phase::Returning.inject_s();
            assert!(
                at(t) > 2.0 && rate(t) < -20.0,
                "{who}: returning {} at {} °/s",
                at(t),
                rate(t)
            );
            let t = Phase::AtLimit.inject_s();
            assert!(
                at(t) < -55.0 && rate(t).abs() < 2.0,
                "{who}: at the limit {} at {} °/s",
                at(t),
                rate(t)
            );
        }
    }
}

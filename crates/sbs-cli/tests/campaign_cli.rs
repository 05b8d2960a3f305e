//! System tests of `sbs faults campaign` / `merge` (issue 11) on two-run campaigns: the
//! tables' columns, shards merged equal to the whole, a written scenario reproduces its
//! row's class under `sbs simulate`, bad options exit 2 and write nothing.

use sbs_campaign::{classify, Class, Mode, Phase, RunSpec, Sample};
use std::path::Path;

mod common;
use common::*;

const SMALL: [&str; 8] = [
    "--control",
    "fig5-dc",
    "--phases",
    "returning",
    "--speeds",
    "0",
    "--faults",
    "driver:opposite-press,C1:wont-pick-up,SB:coil-open",
];

fn campaign(dir: &Path, extra: &[&str], out: &str) {
    let mut args = vec!["faults", "campaign"];
    args.extend_from_slice(&SMALL);
    args.extend_from_slice(extra);
    args.extend_from_slice(&["--out", out]);
    let o = sbs(&args, dir);
    assert!(o.status.success(), "{}", stderr(&o));
}

fn read(dir: &Path, file: &str) -> String {
    std::fs::read_to_string(dir.join(file)).unwrap_or_else(|e| panic!("{file}: {e}"))
}

/// The wheel angle every 10 ms of `sbs simulate`'s trace of `scenario`.
fn simulated(dir: &Path, scenario: &Path, out: &str) -> Vec<Sample> {
    let o = sbs(&["simulate", scenario.to_str().unwrap(), "--out", out], dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = read(dir, &format!("{out}/trace.csv"));
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| head.iter().position(|h| *h == n).unwrap();
    let (t, w, warn, aux, diag) = (
        col("t_s"),
        col("wheel_angle_deg"),
        col("warning_on"),
        col("aux_motor_on"),
        col("diag"),
    );
    lines
        .step_by(sbs_campaign::SAMPLE_EVERY)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            Sample {
                t_s: f[t].parse().unwrap(),
                wheel_deg: f[w].parse().unwrap(),
                warned: f[warn] == "1" || !f[diag].is_empty(),
                aux_on: f[aux] == "1",
            }
        })
        .collect()
}

#[test]
fn a_small_campaign_writes_the_tables_and_its_scenarios_reproduce_the_class() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    campaign(dir, &["--jobs", "2"], "whole");
    let csv = read(dir, "whole/fmea.csv");
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "control,fault,element,kind,phase,class,detected,detect_ms,recover_ms,max_deviation_deg,final_wheel_angle_deg,warning"
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 3);
    let opposite = rows.iter().find(|r| r[1] == "driver:opposite-press").unwrap();
    assert_eq!(
        (opposite[0], opposite[4], opposite[5]),
        ("fig5-dc", "returning", "hazardous")
    );
    let md = read(dir, "whole/fmea.md");
    assert!(
        md.contains("| fig5-dc | 0 |") || md.contains("| fig5-dc |"),
        "{md}"
    );
    assert!(md.contains("[run](scenarios/"));
    assert!(dir.join("whole/worst-hazardous.svg").is_file());
    // the opposite press's scenario, run by `sbs simulate`, against the fault-free run
    // `sbs simulate` gives: the same class
    let spec = RunSpec {
        control: "fig5-dc".into(),
        vehicle: "mf135".into(),
        speed_kmh: 0.0,
        phase: Phase::Returning,
        mode: Some(Mode::OppositePress),
    };
    let file = dir.join("whole").join(sbs_campaign::fmea::scenario_path(&spec));
    assert!(file.is_file(), "{}", file.display());
    let fault = simulated(dir, &file, "sim-fault");
    let base_file = dir.join("base.toml");
    std::fs::write(
        &base_file,
        RunSpec {
            mode: None,
            ..spec.clone()
        }
        .scenario_text(false),
    )
    .unwrap();
    let base = simulated(dir, &base_file, "sim-base");
    let text = read(dir, &file.strip_prefix(dir).unwrap().display().to_string());
    // the lever timeline the scenario file holds is the one the campaign classified by
    let times: Vec<f64> = sbs_sim::Scenario::parse(&text, "x.toml")
        .unwrap()
        .lever
        .iter()
        .map(|e| e.t_s)
        .collect();
    let names = spec.lever(false);
    assert_eq!(times, names.iter().map(|(t, _)| *t).collect::<Vec<_>>());
    let o = classify(&fault, &base, &names, Phase::Returning.inject_s());
    assert_eq!(o.class, Class::Hazardous);
    assert_eq!(format!("{:.3}", o.max_deviation_deg), opposite[9]);
}

#[test]
fn two_shards_merged_write_the_same_tables_as_the_whole_campaign() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    campaign(dir, &["--jobs", "1"], "whole");
    campaign(dir, &["--shard", "1/2"], "p1");
    campaign(dir, &["--shard", "2/2"], "p2");
    let o = sbs(&["faults", "merge", "p1", "p2", "--out", "merged"], dir);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in [
        "fmea.csv",
        "fmea.md",
        "runs.csv",
        "campaign.txt",
        "worst-hazardous.svg",
    ] {
        assert_eq!(
            read(dir, &format!("merged/{f}")),
            read(dir, &format!("whole/{f}")),
            "{f}"
        );
    }
    // one part alone is not the campaign
    let o = sbs(&["faults", "merge", "p1", "--out", "m1"], dir);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("2/2 is missing"), "{}", stderr(&o));
    assert!(!dir.join("m1").exists());
}

#[test]
fn bad_campaign_options_exit_2_and_write_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    for (extra, why) in [
        (&["--shard", "3/2"][..], "1 ≤ K ≤ N"),
        (&["--phases", "parked"][..], "not a phase"),
        (&["--faults", "C1:melted"][..], "melted"),
        (&["--control", "fig99"][..], "fig99"),
    ] {
        let mut args = vec!["faults", "campaign", "--out", "o"];
        args.extend_from_slice(extra);
        let o = sbs(&args, dir);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(why), "{extra:?}: {}", stderr(&o));
        assert!(!dir.join("o").exists(), "{extra:?}");
    }
}

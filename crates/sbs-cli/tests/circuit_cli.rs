//! System tests of `sbs circuit check|trace|list` through the real binary.

use std::path::Path;

mod common;
use common::*;

const FIG5: &str = include_str!("../../../circuits/fig5-dc.toml");

/// 1-based line of the first line of `src` containing `needle`.
fn line_of(src: &str, needle: &str) -> usize {
    src.lines().position(|l| l.contains(needle)).expect(needle) + 1
}

const EVENTS: &str = r#"
[[event]]
t_s = 0.0
set = { b1 = 10.0 }
[[event]]
t_s = 0.2
set = { target_mm = 20.0 }
[[event]]
t_s = 0.5
set = { b1 = 0.0 }
[[event]]
t_s = 0.8
set = { target_mm = 0.0 }
[[event]]
t_s = 1.0
set = { supply = false }
"#;

#[test]
fn check_builtin_lists_nodes_and_elements() {
    let dir = tempfile::tempdir().unwrap();
    let o = sbs(&["circuit", "check", "fig5-dc"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.contains("nodes (14): 0 (ground)"), "{out}");
    assert!(
        out.contains("trace columns: t_s, C1_a, SA_a, C2_a, SB_a, C1_on, C2_on, e_blown"),
        "{out}"
    );
    for needle in [
        "C1     contactor",
        "13-14 NO m-a1",
        "P3     sensor",
        "d1     diode",
        "SB     solenoid",
    ] {
        assert!(out.contains(needle), "missing {needle}: {out}");
    }
}

#[test]
fn check_accepts_a_file_and_every_builtin() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("mine.toml"), FIG5).unwrap();
    let o = sbs(&["circuit", "check", "mine.toml"], dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let list = sbs(&["circuit", "list"], dir.path());
    assert!(list.status.success());
    let names: Vec<String> = stdout(&list)
        .lines()
        .map(|l| l.split('\t').next().unwrap().to_string())
        .collect();
    assert!(names.len() >= 7, "{names:?}");
    for n in &names {
        let o = sbs(&["circuit", "check", n], dir.path());
        assert!(o.status.success(), "{n}: {}", stderr(&o));
    }
}

#[test]
fn bad_netlists_give_located_errors_and_exit_code_2() {
    // (edit of fig5-dc, text whose line the error must point at, expected message part)
    let cases: &[(&str, &str, &str, &str)] = &[
        (
            "unknown node",
            "from = \"x1\"\nto = \"jb\"",
            "from = \"x1\"\nto = \"jz\"",
            "unknown node `jz`",
        ),
        (
            "duplicate name",
            "name = \"SB\"",
            "name = \"SA\"",
            "duplicate name `SA`",
        ),
        (
            "contact bound to no actuator",
            "name = \"b2\"\n",
            "name = \"b2\"\nactuator = \"lever\"\n",
            "unknown actuator `lever`",
        ),
        (
            "non-physical parameter",
            "rating_a = 6.3",
            "rating_a = -6.3",
            "key `rating_a`: expected a finite number > 0, got -6.3",
        ),
        (
            "floating node",
            "\"jb\", \"sb\"]",
            "\"jb\", \"sb\", \"spare\"]",
            "floating node `spare`",
        ),
    ];
    let dir = tempfile::tempdir().unwrap();
    for (what, from, to, msg) in cases {
        assert!(FIG5.contains(from), "{what}: test edit does not apply");
        let src = FIG5.replacen(from, to, 1);
        let needle = to.lines().last().unwrap();
        let line = if *what == "duplicate name" {
            // the second SA
            src.lines()
                .enumerate()
                .filter(|(_, l)| l.contains(needle))
                .nth(1)
                .unwrap()
                .0
                + 1
        } else {
            line_of(&src, needle)
        };
        std::fs::write(dir.path().join("bad.toml"), &src).unwrap();
        let o = sbs(&["circuit", "check", "bad.toml"], dir.path());
        assert_eq!(o.status.code(), Some(2), "{what}: {}", stderr(&o));
        let err = stderr(&o);
        assert!(err.contains(msg), "{what}: {err}");
        assert!(
            err.contains(&format!("bad.toml:{line}:")),
            "{what}: expected line {line}: {err}"
        );
        assert!(!err.contains("panicked"), "{what}: {err}");
    }
}

#[test]
fn missing_parameter_and_toml_syntax_errors_exit_2_with_location() {
    let dir = tempfile::tempdir().unwrap();
    let src = FIG5.replacen("voltage_v = 24.0\n", "", 1);
    std::fs::write(dir.path().join("m.toml"), &src).unwrap();
    let o = sbs(&["circuit", "check", "m.toml"], dir.path());
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("voltage_v"), "{}", stderr(&o));
    assert!(stderr(&o).contains("m.toml:"), "{}", stderr(&o));
    std::fs::write(dir.path().join("s.toml"), "[circuit\nname = \"x\"\n").unwrap();
    let o = sbs(&["circuit", "check", "s.toml"], dir.path());
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("s.toml:1:"), "{}", stderr(&o));
}

#[test]
fn unknown_circuit_name_exits_2_and_lists_builtins() {
    let dir = tempfile::tempdir().unwrap();
    let o = sbs(&["circuit", "check", "fig9"], dir.path());
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("fig5-dc"), "{}", stderr(&o));
}

#[test]
fn trace_writes_the_left_manoeuvre_as_csv() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("ev.toml"), EVENTS).unwrap();
    let o = sbs(
        &[
            "circuit", "trace", "fig5-dc", "--events", "ev.toml", "--out", "t.csv",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let csv = std::fs::read_to_string(dir.path().join("t.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(
        header,
        ["t_s", "C1_a", "SA_a", "C2_a", "SB_a", "C1_on", "C2_on", "e_blown"]
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 1001, "0..1 s at 1 ms");
    let col = |n: &str| header.iter().position(|h| *h == n).unwrap();
    assert_eq!(rows[9][col("C1_on")], 0.0);
    assert_eq!(rows[10][col("C1_on")], 1.0);
    assert!(rows[400][col("SA_a")] > 1.0 && rows[400][col("SB_a")] < 1e-3);
    assert!(rows[700][col("SB_a")] > 1.0 && rows[700][col("SA_a")] < 1e-3);
    assert_eq!(rows[900][col("C1_on")], 0.0);
    assert!((rows[1000][0] - 1.0).abs() < 1e-9);
}

#[test]
fn trace_to_stdout_with_step_and_duration() {
    let dir = tempfile::tempdir().unwrap();
    let args = [
        "circuit",
        "trace",
        "fig7-lever",
        "--events",
        "lever.toml",
        "--step-ms",
        "2",
        "--duration-s",
        "0.5",
    ];
    let o = sbs(&args, dir.path());
    assert_eq!(o.status.code(), Some(2), "missing events file is bad input");
    assert!(
        stderr(&o).contains("cannot read events file lever.toml"),
        "{}",
        stderr(&o)
    );
    std::fs::write(
        dir.path().join("lever.toml"),
        "[[event]]\nt_s = 0\nset = { lever = -10 }\n",
    )
    .unwrap();
    let o = sbs(&args, dir.path());
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 1 + 251, "header + 0..0.5 s at 2 ms");
    let header: Vec<&str> = lines[0].split(',').collect();
    let last: Vec<f64> = lines[251].split(',').map(|x| x.parse().unwrap()).collect();
    let c2 = header.iter().position(|h| *h == "C2_on").unwrap();
    let sb = header.iter().position(|h| *h == "SB_a").unwrap();
    assert_eq!(last[c2], 1.0, "lever to the right presses b2");
    assert!(last[sb] > 1.0);
}

#[test]
fn bad_event_files_exit_2_with_location_and_write_nothing() {
    let cases: &[(&str, &str, &str)] = &[
        (
            "[[event]]\nt_s = 0.0\nset = { b3 = 10.0 }\n",
            "3:9",
            "unknown key `b3`",
        ),
        (
            "[[event]]\nt_s = 0.0\nset = { b1 = true }\n",
            "3:14",
            "expected a travel in mm",
        ),
        (
            "[[event]]\nt_s = 0.0\nset = { b1 = 12.0 }\n",
            "3:14",
            "expected a travel in [0, 10] mm",
        ),
        (
            "[[event]]\nt_s = 0.5\nset = { b1 = 1.0 }\n[[event]]\nt_s = 0.2\nset = { b1 = 0.0 }\n",
            "5:7",
            "time order",
        ),
        (
            "[[event]]\nt_s = 0.0\nset = { supply = 1 }\n",
            "3:18",
            "expected true or false",
        ),
        ("[[event]\nt_s = 0.0\n", "1:", ""),
    ];
    let dir = tempfile::tempdir().unwrap();
    for (src, at, msg) in cases {
        std::fs::write(dir.path().join("ev.toml"), src).unwrap();
        let o = sbs(
            &[
                "circuit", "trace", "fig5-dc", "--events", "ev.toml", "--out", "t.csv",
            ],
            dir.path(),
        );
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{src}: {err}");
        assert!(err.contains(&format!("ev.toml:{at}")), "{src}: {err}");
        assert!(err.contains(msg), "{src}: {err}");
        assert!(!dir.path().join("t.csv").exists(), "no output on bad input");
    }
}

#[test]
fn bad_step_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("ev.toml"), EVENTS).unwrap();
    for step in ["0", "-1", "NaN"] {
        let arg = format!("--step-ms={step}");
        let o = sbs(
            &["circuit", "trace", "fig5-dc", "--events", "ev.toml", &arg],
            dir.path(),
        );
        assert_eq!(o.status.code(), Some(2), "step {step}: {}", stderr(&o));
        assert!(stderr(&o).contains("--step-ms"), "{}", stderr(&o));
    }
}

/// Last row of a trace as (header, values).
fn last_row(csv: &str) -> (Vec<String>, Vec<f64>) {
    let mut lines = csv.lines();
    let header = lines.next().unwrap().split(',').map(str::to_string).collect();
    let last = lines
        .last()
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    (header, last)
}

#[test]
fn shipped_event_files_run_and_show_the_documented_outcomes() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let ev = |n: &str| root.join("circuits/events").join(n).display().to_string();
    let dir = tempfile::tempdir().unwrap();
    for circuit in ["fig5-dc", "fig6-triplet", "fig6-triplet-ac"] {
        let o = sbs(
            &[
                "circuit",
                "trace",
                circuit,
                "--events",
                &ev("fig5-left-turn.toml"),
            ],
            dir.path(),
        );
        assert!(o.status.success(), "{circuit}: {}", stderr(&o));
        let (h, last) = last_row(&stdout(&o));
        let c1 = h.iter().position(|x| x == "C1_on").unwrap();
        assert_eq!(last[c1], 0.0, "{circuit}: straight ahead at the end");
    }
    let both = |circuit: &str| {
        let o = sbs(
            &[
                "circuit",
                "trace",
                circuit,
                "--events",
                &ev("fig5-b2-during-return.toml"),
            ],
            dir.path(),
        );
        assert!(o.status.success(), "{circuit}: {}", stderr(&o));
        let (h, last) = last_row(&stdout(&o));
        let at = |n: &str| last[h.iter().position(|x| x == n).unwrap()];
        (at("C1_on"), at("C2_on"), at("SA_a"), at("SB_a"))
    };
    let (c1, c2, sa, sb) = both("fig5-dc");
    assert_eq!((c1, c2), (1.0, 1.0), "literal Fig 5 latches both");
    assert!(sa > 1.0 && sb > 1.0);
    let (c1, c2, sa, sb) = both("fig5-interlocked");
    assert_eq!((c1, c2), (0.0, 1.0), "interlocked: only C2 holds");
    assert!(sa > 1.0 && sb < 1e-3);
}

#[test]
fn trace_plot_writes_svg_and_png_and_rejects_other_extensions() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("ev.toml"), EVENTS).unwrap();
    let run = |plot: &str| {
        sbs(
            &[
                "circuit", "trace", "fig5-dc", "--events", "ev.toml", "--out", "t.csv", "--plot", plot,
            ],
            dir.path(),
        )
    };
    let o = run("t.svg");
    assert!(o.status.success(), "{}", stderr(&o));
    let svg = std::fs::read_to_string(dir.path().join("t.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("coil currents") && svg.contains("SA"));
    let o = run("t.png");
    assert!(o.status.success(), "{}", stderr(&o));
    let png = std::fs::read(dir.path().join("t.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    std::fs::remove_file(dir.path().join("t.csv")).unwrap();
    let o = run("t.pdf");
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--plot"), "{}", stderr(&o));
    assert!(!dir.path().join("t.csv").exists(), "nothing written on bad input");
}

//! System tests of the hazard search on the full co-simulation: a planted flaw in a
//! test netlist is found with its shortest sequence and confirmed by replaying the
//! written scenario file; the circuit without the flaw is proved clean to the same
//! depth; the Fig 5 latch of pressing the opposite button during a return is found on
//! its own.

use sbs_hazards::steering::{Action, Actions};
use sbs_hazards::{search, Property, Report};
use sbs_sim::scenario::{AuxPress, LeverPosition};

/// The lever only (neutral, left, right), dwells 50 and 300 ms: enough for the latch,
/// small enough for a debug build (4 moves from each state).
fn lever_only() -> Actions {
    Actions {
        lever: vec![LeverPosition::Neutral, LeverPosition::Left, LeverPosition::Right],
        aux: Vec::<AuxPress>::new(),
        supply: false,
        dwells_ms: vec![50, 300],
    }
}

fn fixture(name: &str) -> String {
    format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn coils(r: &Report) -> Option<&sbs_hazards::Finding> {
    r.findings.iter().find(|f| f.property == Property::CoilsExclusive)
}

fn levers(f: &sbs_hazards::Finding) -> Vec<(LeverPosition, u32)> {
    f.sequence
        .iter()
        .map(|m| match m.action {
            Action::Lever(p) => (p, m.dwell_ms),
            other => panic!("not a lever move: {other:?}"),
        })
        .collect()
}

#[test]
fn a_planted_cut_interlock_is_found_and_the_intact_interlock_is_clean() {
    let planted = search(&fixture("interlock-cut.toml"), "mf135", 3, lever_only()).unwrap();
    let f = coils(&planted).expect("the cut interlock lets C2 pick up during C1's return");
    // left long enough to leave centre (C1 self-holds), the opposite button during
    // the return, released: S-B (C1's return) and S-A (C2's return) both pull
    assert_eq!(
        levers(f),
        vec![
            (LeverPosition::Left, 300),
            (LeverPosition::Right, 50),
            (LeverPosition::Neutral, 300)
        ]
    );
    assert!(f.confirmed, "{}", f.detail);
    assert!(f.scenario_toml.contains("interlock-cut.toml"));
    // the same search on the intact circuit: every sequence of up to 3 moves keeps
    // the coils exclusive
    let intact = search("fig5-interlocked", "mf135", 3, lever_only()).unwrap();
    assert_eq!(coils(&intact), None, "{:?}", intact.findings);
    assert_eq!(intact.depth, 3);
    // every new cell is expanded by the 4 moves from it (2 lever positions × 2
    // dwells), and only new cells are: the 4 moves from neutral reach 4 cells
    for r in [&planted, &intact] {
        assert_eq!(r.new_per_level[..2], [1, 4]);
        let expanded: usize = r.new_per_level[..3].iter().sum();
        assert_eq!(r.transitions, 4 * expanded);
        assert_eq!(r.refused, 0);
    }
}

#[test]
fn fig5_latches_on_the_opposite_button_during_a_return_and_the_file_replays_it() {
    let r = search("fig5-dc", "mf135", 3, lever_only()).unwrap();
    let f = coils(&r).expect("the Fig 5 latch");
    assert_eq!(
        levers(f),
        vec![
            (LeverPosition::Left, 300),
            (LeverPosition::Right, 50),
            (LeverPosition::Neutral, 300)
        ]
    );
    assert!(f.confirmed, "{}", f.detail);
    // the written file is an ordinary scenario: the events at the sequence's times
    // (0.5 s warm-up, then 0.3 s, 0.05 s)
    let s = sbs_sim::Scenario::parse(&f.scenario_toml, "t").unwrap();
    let times: Vec<f64> = s.lever.iter().map(|e| e.t_s).collect();
    assert_eq!(times, vec![0.5, 0.8, 0.85]);
    assert_eq!(s.duration_s, 1.15);
    // the same search twice: the same report, bit for bit
    assert_eq!(search("fig5-dc", "mf135", 3, lever_only()).unwrap(), r);
}

#[test]
fn an_unknown_control_is_bad_input() {
    let e = search("no-such-circuit", "mf135", 1, lever_only()).expect_err("refused");
    assert!(matches!(e, sbs_hazards::SearchError::Input(_)), "{e}");
    assert!(e.to_string().contains("no-such-circuit"), "{e}");
}

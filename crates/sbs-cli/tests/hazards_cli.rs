//! System test of `sbs hazards search` (issue 11 item 4): the folder it writes (the
//! list of findings and a scenario file per counterexample), the files replay with
//! `sbs simulate`, bad input exits 2 and writes nothing.

use serde_json::Value as Json;

mod common;
use common::*;

#[test]
fn hazards_search_writes_confirmed_counterexamples_that_sbs_simulate_replays() {
    let dir = tempfile::tempdir().unwrap();
    let o = sbs(
        &[
            "hazards",
            "search",
            "--control",
            "fig5-dc",
            "--depth",
            "2",
            "--out",
            "hz",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("states explored"), "{text}");
    assert!(text.contains("coils-exclusive     holds to depth 2"), "{text}");
    let list: Json =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("hz/hazards.json")).unwrap()).unwrap();
    let list = list.as_array().expect("a list");
    // two moves find Fig 5's tap that strands the wheels just outside the centre
    // window, and the auxiliary switch pushing the rod past the limit window (Fig 8
    // has no limit sensor); the latch needs three (docs/hazards.md)
    let props: Vec<&str> = list.iter().map(|e| e["property"].as_str().unwrap()).collect();
    assert_eq!(props, ["centres-at-neutral", "within-limits"]);
    for e in list {
        let keys: Vec<&str> = e.as_object().unwrap().keys().map(String::as_str).collect();
        assert_eq!(keys.len(), 5, "{e}");
        for k in ["property", "control", "sequence", "scenario", "confirmed"] {
            assert!(keys.contains(&k), "{k} in {e}");
        }
        assert_eq!(e["control"], "fig5-dc");
        assert_eq!(e["confirmed"], true, "{e}");
        assert_eq!(e["sequence"].as_array().unwrap().len(), 2, "{e}");
        let file = e["scenario"].as_str().unwrap();
        let path = dir.path().join("hz").join(file);
        assert!(path.is_file(), "{file}");
        let sim = sbs(&["simulate", path.to_str().unwrap(), "--out", "sim"], dir.path());
        assert!(sim.status.success(), "{file}: {}", stderr(&sim));
    }
}

#[test]
fn hazards_search_on_an_unknown_control_exits_2_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let o = sbs(
        &[
            "hazards",
            "search",
            "--control",
            "nope",
            "--depth",
            "1",
            "--out",
            "hz",
        ],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("nope"), "{}", stderr(&o));
    assert!(!dir.path().join("hz").exists());
}

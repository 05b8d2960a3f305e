//! A campaign's tables: `fmea.csv` (the columns), `fmea.md` (an FMEA in the
//! AIAG-VDA style), the per-variant class counts, the worst case of each class, and
//! the part files (`campaign.txt`, `runs.csv`) that `sbs faults merge` reads back.

use std::collections::BTreeMap;
use std::path::PathBuf;

use crate::classify::{Class, Outcome, HAZARD_MOTION_DEG, NONE_TOLERANCE_DEG, STRANDED_DEG};
use crate::spec::{Mode, Phase, RunSpec};
use crate::{CampaignError, Config, Results, Row, Shard};

/// The columns of `fmea.csv` (issue 11, in its order).
pub const FMEA_COLUMNS: [&str; 12] = [
    "control",
    "fault",
    "element",
    "kind",
    "phase",
    "class",
    "detected",
    "detect_ms",
    "recover_ms",
    "max_deviation_deg",
    "final_wheel_angle_deg",
    "warning",
];

fn opt(x: Option<f64>) -> String {
    x.map_or(String::new(), |v| format!("{v:.0}"))
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// `fmea.csv`: one row per control × fault × phase, in campaign order.
pub fn fmea_csv(r: &Results) -> String {
    let mut s = FMEA_COLUMNS.join(",");
    s.push('\n');
    for row in &r.rows {
        let m = row.spec.mode.as_ref().expect("a campaign row has a mode");
        let o = &row.outcome;
        let fields = [
            row.spec.control.clone(),
            m.label(),
            m.element(),
            m.kind(),
            row.spec.phase_label(),
            o.class.name().to_string(),
            o.detect_ms.is_some().to_string(),
            opt(o.detect_ms),
            opt(o.recover_ms),
            format!("{:.3}", o.max_deviation_deg),
            format!("{:.3}", o.final_wheel_angle_deg),
            o.warning.to_string(),
        ];
        s.push_str(&fields.iter().map(|f| csv_field(f)).collect::<Vec<_>>().join(","));
        s.push('\n');
    }
    s
}

/// Class counts per control, in the configuration's control order.
pub fn counts(r: &Results) -> Vec<(String, [usize; 4])> {
    r.config
        .controls
        .iter()
        .map(|c| {
            let mut n = [0usize; 4];
            for row in r.rows.iter().filter(|x| &x.spec.control == c) {
                n[row.outcome.class as usize] += 1;
            }
            (c.clone(), n)
        })
        .collect()
}

/// The worst row of each class: the largest deviation from the fault-free run (the
/// first in campaign order on a tie).
pub fn worst(r: &Results) -> [Option<&Row>; 4] {
    let mut w: [Option<&Row>; 4] = [None; 4];
    for row in &r.rows {
        let k = row.outcome.class as usize;
        if w[k].is_none_or(|b| row.outcome.max_deviation_deg > b.outcome.max_deviation_deg) {
            w[k] = Some(row);
        }
    }
    w
}

/// The item and its function, for the FMEA's first columns.
pub fn item_function(element: &str) -> (&'static str, &'static str) {
    let e = element.strip_prefix("aux/").unwrap_or(element);
    let aux = element.starts_with("aux/");
    match e {
        "driver" => ("driver", "commands turn, hold and release with the lever"),
        "SA" | "SB" if aux => ("aux valve coil", "opens the auxiliary valve's port A / B"),
        "SA" | "SB" => ("main valve coil", "opens the main valve's port A / B"),
        "V1" | "V2" => (
            "shut-off valve",
            "isolates the main valve's lines while the aux circuit steers",
        ),
        "P1" | "P2" => ("limit photo sensor", "ends a turn at the limit angle"),
        "P3" | "P3b" => ("centre photo sensor", "ends the return at straight ahead"),
        "b1" | "b2" if aux => ("aux start switch", "commands an auxiliary turn"),
        "b1" | "b2" => (
            "lever switch",
            "turns, holds (third step) and releases on the driver's lever",
        ),
        "WAS" => ("wheel-angle sensor", "tells the controller the wheel angle"),
        "main_pressure" => (
            "pressure signal",
            "tells the controller the main line has pressure",
        ),
        "aux_motor" => ("aux motor-pump M", "delivers oil with the engine off"),
        "supply" | "aux_supply" => ("supply bus", "powers the control circuit"),
        "main_valve" => ("main 4/3 valve", "directs the pump's oil to one chamber"),
        "pump" => ("main pump", "delivers oil while the engine runs"),
        "hose_a" | "hose_b" | "hose_p" => ("hose", "carries oil between valve and cylinder"),
        "relief" => ("main relief valve", "limits the main line's pressure"),
        "aux_relief" => ("aux relief valve", "limits the aux line's pressure"),
        "flow_control" => ("flow control valve", "sets the steering speed"),
        "check_valve" => (
            "aux check valve",
            "keeps the aux line from draining through the pump",
        ),
        e if e.starts_with('C') => ("contactor", "switches and self-holds a steering direction"),
        e if e.starts_with('d') => ("diode", "blocks the holding current's sneak path"),
        e if e.starts_with('e') => ("fuse", "protects the control wiring"),
        _ => ("supply", "powers the relay circuit"),
    }
}

/// The failure rate behind an element's occurrence rating, and the rating: only the
/// valves have a sourced figure (ISO 13849-1:2015 Annex C.3: a hydraulic component
/// such as a valve made to well-tried principles, MTTFd 150 years); their O = 3 is
/// an assumed reading of that rate on the 1–10 scale (about 0.7 % of units a year:
/// "low"). Everything else is "n/a", and the action priority takes the worst case
/// (O = 10) for it.
pub fn occurrence(element: &str) -> (Option<u8>, &'static str) {
    let e = element.strip_prefix("aux/").unwrap_or(element);
    match e {
        "main_valve" | "relief" | "aux_relief" | "flow_control" | "check_valve" => {
            (Some(3), "MTTFd 150 a (ISO 13849-1:2015 C.3)")
        }
        _ => (None, "n/a"),
    }
}

/// Detection rating (the FMEA-MSR monitoring idea on the 1–10 scale): 10 not detected
/// (the relay circuits have no diagnostics); 6 a warning later than 500 ms; 3 within
/// 500 ms; 2 within 500 ms and recovered (the aux engaged or control back).
pub fn detection(o: &Outcome) -> u8 {
    match (o.detect_ms, o.recover_ms) {
        (None, _) => 10,
        (Some(d), _) if d > 500.0 => 6,
        (Some(_), Some(_)) => 2,
        (Some(_), None) => 3,
    }
}

/// Action priority from S, O (n/a counts as 10) and D, a simplified reading of the
/// AIAG-VDA table (severity first, then occurrence, then detection): **H** if S ≥ 9
/// and (O ≥ 4 or D ≥ 7), or S 7–8 with O ≥ 8 and D ≥ 7; **M** if otherwise S ≥ 9, or
/// S 7–8 with O ≥ 4 or D ≥ 7; **L** else.
pub fn action_priority(s: u8, o: Option<u8>, d: u8) -> char {
    let o = o.unwrap_or(10);
    if (s >= 9 && (o >= 4 || d >= 7)) || ((7..=8).contains(&s) && o >= 8 && d >= 7) {
        'H'
    } else if s >= 9 || ((7..=8).contains(&s) && (o >= 4 || d >= 7)) {
        'M'
    } else {
        'L'
    }
}

/// The effect, in words, from the figures.
pub fn effect(row: &Row) -> String {
    let o = &row.outcome;
    let mut s = match o.class {
        Class::None => format!("no effect beyond {NONE_TOLERANCE_DEG}°"),
        Class::Degraded => format!(
            "follows the driver, up to {:.1}° off the fault-free run",
            o.max_deviation_deg
        ),
        Class::Lost => format!(
            "no longer follows; up to {:.1}° short, no uncommanded motion",
            o.max_deviation_deg
        ),
        Class::Hazardous if o.hazard_motion_deg > HAZARD_MOTION_DEG => format!(
            "{:.1}° uncommanded or against the command; ends at {:.1}°",
            o.hazard_motion_deg, o.final_wheel_angle_deg
        ),
        Class::Hazardous => format!(
            "stranded off centre with the lever released (> {STRANDED_DEG}°); ends at {:.1}°",
            o.final_wheel_angle_deg
        ),
    };
    if let Some(n) = &row.note {
        s.push_str(&format!("; the run stopped: {n}"));
    }
    s
}

/// The scenario file of a row, relative to the campaign folder.
pub fn scenario_path(spec: &RunSpec) -> String {
    format!("scenarios/{}.toml", spec.file_stem())
}

/// `fmea.md`: the rules, the class counts, the worst cases and the FMEA table.
pub fn fmea_md(r: &Results) -> String {
    let mut s = String::new();
    s.push_str(&format!(
        "# Fault campaign FMEA\n\nVehicle `{}`; {} runs: every fault mode of each control variant × \
         injection phase × speed of the standard manoeuvre (left 0.3 s, hold 0.8 s, release 1.3 s, \
         right 2.3 s, release 3.8 s; {} s), each against its fault-free run (docs/faults.md).\n\n",
        r.config.vehicle,
        r.rows.len(),
        crate::spec::DURATION_S
    ));
    s.push_str(&rules_md());
    s.push_str("\n## Classes per variant\n\n");
    s.push_str(&counts_md(r));
    s.push_str("\n## Worst case of each class\n\n");
    for (c, w) in Class::ALL.iter().zip(worst(r)) {
        if let Some(row) = w {
            s.push_str(&format!(
                "- **{}**: {} `{}` {} — {} ([scenario]({}), plot `worst-{}.svg`)\n",
                c.name(),
                row.spec.control,
                row.spec.mode.as_ref().map_or(String::new(), Mode::label),
                row.spec.phase_label(),
                effect(row),
                scenario_path(&row.spec),
                c.name()
            ));
        }
    }
    s.push_str("\n## FMEA\n\n");
    s.push_str(&table_md(r, |_| true));
    s
}

/// The classification, severity, detection, occurrence and priority rules as text.
pub fn rules_md() -> String {
    format!(
        "Classes (computed from the traces; docs/faults.md): **hazardous** — after the injection, a lever \
         window where the wheels drift (hold), move away from centre (released) or against the turn more than \
         {HAZARD_MOTION_DEG}° beyond the fault-free run, or a released stretch (lever neutral) ends more than \
         {STRANDED_DEG}° off centre, no longer closing on it, where the fault-free run is centred (stranded); **none** — within {NONE_TOLERANCE_DEG}° of the fault-free run; **degraded** — \
         every commanded move still made at least half as far; **lost** — otherwise. Severity (AIAG-VDA \
         scale) from the class: none 1, degraded 7, lost 8, hazardous 10. Detection: 10 none, 6 later than \
         500 ms, 3 within 500 ms, 2 within 500 ms and recovered. Occurrence: valves O = 3 from MTTFd 150 a \
         (ISO 13849-1:2015 C.3; the rating assumed), else n/a (taken as 10 for the priority). Action priority: \
         H if S ≥ 9 and (O ≥ 4 or D ≥ 7), or S 7–8, O ≥ 8 and D ≥ 7; M if otherwise S ≥ 9, or S 7–8 with O ≥ 4 \
         or D ≥ 7; L else (a simplified reading of the AIAG-VDA table).\n"
    )
}

/// The class counts as a Markdown table.
pub fn counts_md(r: &Results) -> String {
    let mut s = String::from(
        "| control | none | degraded | lost | hazardous | runs |\n| --- | --- | --- | --- | --- | --- |\n",
    );
    for (c, n) in counts(r) {
        s.push_str(&format!(
            "| {c} | {} | {} | {} | {} | {} |\n",
            n[0],
            n[1],
            n[2],
            n[3],
            n.iter().sum::<usize>()
        ));
    }
    s
}

/// The FMEA table of the rows `keep` selects, with links relative to the campaign
/// folder.
pub fn table_md(r: &Results, keep: impl Fn(&Row) -> bool) -> String {
    let mut s = String::from(
        "| control | item | function | failure mode | phase | effect | class | S | detection (latency) | D | occurrence | O | AP | scenario |\n\
         | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    for row in r.rows.iter().filter(|x| keep(x)) {
        let m = row.spec.mode.as_ref().expect("a campaign row has a mode");
        let el = m.element();
        let (item, function) = item_function(&el);
        let o = &row.outcome;
        let sev = o.class.severity();
        let d = detection(o);
        let (occ, source) = occurrence(&el);
        let det = match o.detect_ms {
            Some(ms) => format!("warning/code after {ms:.0} ms"),
            None => "undetected".into(),
        };
        s.push_str(&format!(
            "| {} | {item} `{el}` | {function} | `{}` | {} | {} | {} | {sev} | {det} | {d} | {source} | {} | {} | [run]({}) |\n",
            row.spec.control,
            m.kind(),
            row.spec.phase_label(),
            effect(row),
            o.class.name(),
            occ.map_or("n/a".to_string(), |x| x.to_string()),
            action_priority(sev, occ, d),
            scenario_path(&row.spec)
        ));
    }
    s
}

/// `campaign.txt`: the configuration and the part, for `sbs faults merge`.
pub fn manifest(r: &Results) -> String {
    format!(
        "# sbs fault campaign part (read by `sbs faults merge`)\nidentity = {}\nshard = {}/{}\ntotal = {}\n",
        r.config.identity(),
        r.config.shard.index,
        r.config.shard.count,
        r.total
    )
}

const RUNS_HEADER: &str = "index,control,speed_kmh,phase,fault,side_left,class,detect_ms,recover_ms,max_deviation_deg,final_wheel_angle_deg,warning,hazard_motion_deg,note";

/// `runs.csv`: every figure at full precision (Rust's shortest round-trip form), so a
/// merge rebuilds the same tables bit for bit.
pub fn runs_csv(r: &Results) -> String {
    let mut s = String::from(RUNS_HEADER);
    s.push('\n');
    let f = |x: Option<f64>| x.map_or(String::new(), |v| format!("{v:?}"));
    for row in &r.rows {
        let o = &row.outcome;
        let fields = [
            row.index.to_string(),
            row.spec.control.clone(),
            format!("{:?}", row.spec.speed_kmh),
            row.spec.phase.name().to_string(),
            row.spec.mode.as_ref().map_or(String::new(), Mode::label),
            row.side_left.to_string(),
            o.class.name().to_string(),
            f(o.detect_ms),
            f(o.recover_ms),
            format!("{:?}", o.max_deviation_deg),
            format!("{:?}", o.final_wheel_angle_deg),
            o.warning.to_string(),
            format!("{:?}", o.hazard_motion_deg),
            row.note.clone().unwrap_or_default(),
        ];
        s.push_str(&fields.iter().map(|x| csv_field(x)).collect::<Vec<_>>().join(","));
        s.push('\n');
    }
    s
}

/// Split one CSV line (fields quoted as [`runs_csv`] quotes them).
fn split_csv(line: &str) -> Vec<String> {
    let (mut out, mut cur, mut quoted, mut chars) =
        (Vec::new(), String::new(), false, line.chars().peekable());
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(std::mem::take(&mut cur)),
            (c, _) => cur.push(c),
        }
    }
    out.push(cur);
    out
}

/// Read a part back from its `campaign.txt` and `runs.csv` (`dir` names the part in
/// errors). `config` is the part's configuration as its manifest's identity gives it.
pub fn read_part(dir: &str, manifest: &str, runs: &str) -> Result<Results, CampaignError> {
    let bad = |what: String| CampaignError::Merge(format!("{dir}: {what}"));
    let key = |k: &str| -> Result<&str, CampaignError> {
        manifest
            .lines()
            .find_map(|l| l.strip_prefix(k).and_then(|r| r.strip_prefix(" = ")))
            .ok_or_else(|| bad(format!("campaign.txt has no `{k}`")))
    };
    let config = parse_identity(key("identity")?).map_err(|e| bad(format!("campaign.txt identity: {e}")))?;
    let shard = Shard::parse(key("shard")?).map_err(|e| bad(format!("campaign.txt shard {e}")))?;
    let total: usize = key("total")?
        .parse()
        .map_err(|_| bad("campaign.txt total is not a number".into()))?;
    let mut lines = runs.lines();
    if lines.next() != Some(RUNS_HEADER) {
        return Err(bad("runs.csv does not start with the runs header".into()));
    }
    let mut rows = Vec::new();
    for (n, line) in lines.enumerate() {
        let at = |what: &str| bad(format!("runs.csv line {}: {what}", n + 2));
        let f = split_csv(line);
        if f.len() != 14 {
            return Err(at("expected 14 fields"));
        }
        let num = |s: &str| -> Result<f64, CampaignError> {
            s.parse().map_err(|_| at(&format!("`{s}` is not a number")))
        };
        let optn = |s: &str| -> Result<Option<f64>, CampaignError> {
            if s.is_empty() {
                Ok(None)
            } else {
                num(s).map(Some)
            }
        };
        let phase = Phase::ALL
            .into_iter()
            .find(|p| p.name() == f[3])
            .ok_or_else(|| at("unknown phase"))?;
        let mode = Mode::parse(&f[4]).map_err(|e| at(&e))?;
        let class = Class::parse(&f[6]).ok_or_else(|| at("unknown class"))?;
        rows.push(Row {
            index: f[0].parse().map_err(|_| at("bad index"))?,
            spec: RunSpec {
                control: f[1].clone(),
                vehicle: config.vehicle.clone(),
                speed_kmh: num(&f[2])?,
                phase,
                mode: Some(mode),
            },
            side_left: f[5] == "true",
            outcome: Outcome {
                class,
                detect_ms: optn(&f[7])?,
                recover_ms: optn(&f[8])?,
                max_deviation_deg: num(&f[9])?,
                final_wheel_angle_deg: num(&f[10])?,
                warning: f[11] == "true",
                hazard_motion_deg: num(&f[12])?,
            },
            note: (!f[13].is_empty()).then(|| f[13].clone()),
        });
    }
    Ok(Results {
        config: Config { shard, ..config },
        total,
        rows,
    })
}

fn parse_identity(s: &str) -> Result<Config, String> {
    let mut map = BTreeMap::new();
    for part in s.split(';') {
        let (k, v) = part.split_once('=').ok_or_else(|| format!("`{part}`"))?;
        map.insert(k, v);
    }
    let get = |k: &str| map.get(k).copied().ok_or_else(|| format!("no {k}"));
    let list =
        |v: &str| -> Vec<String> { v.split(',').filter(|x| !x.is_empty()).map(String::from).collect() };
    Ok(Config {
        controls: list(get("controls")?),
        vehicle: get("vehicle")?.to_string(),
        speeds_kmh: list(get("speeds")?)
            .iter()
            .map(|x| x.parse::<f64>().map_err(|_| format!("speed `{x}`")))
            .collect::<Result<_, _>>()?,
        phases: list(get("phases")?)
            .iter()
            .map(|x| {
                Phase::ALL
                    .into_iter()
                    .find(|p| p.name() == x)
                    .ok_or_else(|| format!("phase `{x}`"))
            })
            .collect::<Result<_, _>>()?,
        only: match get("only")? {
            "-" => None,
            v => Some(list(v)),
        },
        shard: Shard::WHOLE,
    })
}

/// The worst case of a class as a chart: the faulted run's wheel angle over the
/// fault-free run's.
pub fn worst_chart(
    class: Class,
    row: &Row,
    fault: &[sbs_sim::trace::TraceRow],
    base: &[sbs_sim::trace::TraceRow],
) -> sbs_plot::Chart {
    let pts = |rows: &[sbs_sim::trace::TraceRow]| {
        rows.iter()
            .map(|r| (r.t_s, r.wheel_angle_deg))
            .collect::<Vec<_>>()
    };
    let label = row.spec.mode.as_ref().map_or(String::new(), Mode::label);
    sbs_plot::Chart::new(
        format!(
            "worst {}: {} {label} {} (injected at {} s)",
            class.name(),
            row.spec.control,
            row.spec.phase_label(),
            row.spec.phase.inject_s()
        ),
        "time, s",
        "mean wheel angle, deg (+ left)",
    )
    .with(sbs_plot::Series::line(format!("with {label}"), pts(fault)))
    .with(sbs_plot::Series::dashed("fault-free", pts(base)))
}

/// Every file of a campaign folder: `fmea.csv`, `fmea.md`, `campaign.txt`,
/// `runs.csv`, a scenario per row under `scenarios/`, and (`plots`) the worst case of
/// each class as `worst-<class>.svg` and `.png` (re-simulated here).
pub fn files(r: &Results, plots: bool) -> Result<Vec<(PathBuf, Vec<u8>)>, CampaignError> {
    let mut v = vec![
        (PathBuf::from("fmea.csv"), fmea_csv(r).into_bytes()),
        (PathBuf::from("fmea.md"), fmea_md(r).into_bytes()),
        (PathBuf::from("campaign.txt"), manifest(r).into_bytes()),
        (PathBuf::from("runs.csv"), runs_csv(r).into_bytes()),
    ];
    for row in &r.rows {
        v.push((
            PathBuf::from(scenario_path(&row.spec)),
            row.spec.scenario_text(row.side_left).into_bytes(),
        ));
    }
    if plots {
        for (class, w) in Class::ALL.into_iter().zip(worst(r)) {
            let Some(row) = w else { continue };
            let (fault, base) = crate::traces(row)?;
            let chart = worst_chart(class, row, &fault, &base);
            let plot_err = |e: sbs_plot::PlotError| CampaignError::Input(format!("plot: {e}"));
            v.push((
                PathBuf::from(format!("worst-{}.svg", class.name())),
                chart.to_svg().map_err(plot_err)?.into_bytes(),
            ));
            v.push((
                PathBuf::from(format!("worst-{}.png", class.name())),
                chart.to_png().map_err(plot_err)?,
            ));
        }
    }
    Ok(v)
}

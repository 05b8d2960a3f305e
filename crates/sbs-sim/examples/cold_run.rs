//! One run as `sbs simulate` times it (`Prepared::run` with the adaptive solver and its
//! quiet stretches), in a fresh process: the wall time, the real-time factor, and the
//! page faults the run took (memory it touched for the first time). On a VM a fault can
//! cost microseconds, so a cold run's figure depends on the memory the run touches as
//! much as on its instructions (docs/performance.md, "The record and the summary from
//! the states"). Then the same run twice more in the same process, for the warm figure.
//!
//! Run: `cargo run --release -p sbs-sim --example cold_run [scenario]` (default
//! `mixed-60s`). The fault count reads `/proc/self/stat` (Linux); elsewhere it prints
//! none.
use sbs_sim::runner::prepare;
use sbs_sim::system::{PlantSolver, Steps, DEFAULT_SOLVER_RTOL};
use sbs_sim::Scenario;
use std::time::Instant;

/// Minor page faults of this process so far, if the system says.
fn minor_faults() -> Option<u64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // the fields after the command name (which is in parentheses); minflt is the 8th
    let after = stat.rsplit(')').next()?;
    after.split_whitespace().nth(7)?.parse().ok()
}

fn main() {
    let name = std::env::args().nth(1).unwrap_or_else(|| "mixed-60s".into());
    let scenario = Scenario::load(&name).unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(2)
    });
    let prepared = prepare(&scenario, None, None).unwrap_or_else(|e| {
        eprintln!("error: {e}");
        std::process::exit(2)
    });
    let steps = Steps::with_solver(PlantSolver::adaptive(DEFAULT_SOLVER_RTOL));
    // each run's result is kept until the end, as a caller that writes it would
    let mut results = Vec::new();
    for label in ["cold", "warm", "warm"] {
        let faults_before = minor_faults();
        let start = Instant::now();
        let run = prepared.run(steps, |_| {});
        let wall_s = start.elapsed().as_secs_f64();
        let faults = minor_faults().zip(faults_before).map(|(a, b)| a - b);
        match run {
            Ok(r) => {
                println!(
                    "{label}: {:.3} ms, {:.0}× real time, {} page faults",
                    wall_s * 1e3,
                    r.summary.simulated_s / wall_s,
                    faults.map_or("no count of".to_string(), |f| f.to_string())
                );
                results.push(r);
            }
            Err(d) => {
                eprintln!("error: {name} diverged: {d}");
                std::process::exit(1)
            }
        }
    }
}

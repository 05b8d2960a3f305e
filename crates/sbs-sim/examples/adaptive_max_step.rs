//! The adaptive plant solver's bias against a fine fixed step, by its largest step: the
//! rod position of `turn-and-return` at 0.6, 1, 3 and 4 s minus the fixed solver's at
//! 5 µs (200 sub-steps), the centring error, and the steps taken (docs/performance.md,
//! "Adaptive plant solver").
//!
//! Run: `cargo run --release -p sbs-sim --example adaptive_max_step`
use sbs_sim::runner::prepare;
use sbs_sim::system::{AdaptiveTolerances, PlantSolver, Steps};
use sbs_sim::Scenario;

fn main() {
    let sc = Scenario::load("turn-and-return").unwrap();
    let p = prepare(&sc, None, None).unwrap();
    let fine = Steps {
        plant_substeps: 200,
        ..Steps::default()
    };
    let reference = p.run(fine, |_| {}).unwrap();
    let fixed = p.run(Steps::default(), |_| {}).unwrap();
    println!("fixed 0.1 ms: centring {:?}", fixed.summary.centring_error_deg);
    for (rtol, max_step_s) in [
        (1e-3, 1e-3),
        (1e-5, 1e-3),
        (1e-3, 5e-4),
        (1e-3, 2e-4),
        (1e-5, 2e-4),
    ] {
        let tol = AdaptiveTolerances {
            rtol,
            atol_scale: rtol / 1e-3,
            max_step_s,
            ..AdaptiveTolerances::default()
        };
        let steps = Steps {
            solver: PlantSolver::Adaptive(tol),
            ..Steps::default()
        };
        let a = p.run(steps, |_| {}).unwrap();
        let d: Vec<String> = [600, 1000, 3000, 4000]
            .iter()
            .map(|&i| {
                let um = (a.rows[i].cylinder_position_mm - reference.rows[i].cylinder_position_mm) * 1e3;
                format!("{um:+.2} µm")
            })
            .collect();
        println!(
            "rtol {rtol:e}, max step {max_step_s:e} s: rod − reference {d:?}, centring {:?}, {:?}",
            a.summary.centring_error_deg, a.integration
        );
    }
}

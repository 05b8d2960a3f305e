use sbs_sim::runner::prepare;
use sbs_sim::system::{PlantSolver, Steps};
use sbs_sim::Scenario;
fn main() {
    let name = std::env::args().nth(1).unwrap_or("mixed-60s".into());
    let rtol: f64 = std::env::args().nth(2).map_or(1e-3, |s| s.parse().unwrap());
    let skip = std::env::args().nth(3).is_none();
    let p = prepare(&Scenario::load(&name).unwrap(), None, None).unwrap();
    let mut st = Steps::with_solver(PlantSolver::adaptive(rtol));
    st.skip_quiet = skip;
    let r = p.run(st, |_| {}).unwrap();
    let l = r.rows.last().unwrap();
    println!(
        "{:?} {:?} x {} y {} psi {}",
        r.integration, r.summary.centring_error_deg, l.x_m, l.y_m, l.heading_deg
    );
}

//! `sbs hazards search`: the bounded exhaustive hazard search of issue 11 item 4
//! (crate `sbs-hazards`, docs/hazards.md), its output folder and summary.

use crate::exit::input_error;
use crate::output::OutDir;
use std::path::PathBuf;

/// `sbs hazards …`.
#[derive(clap::Subcommand)]
pub enum HazardsCommand {
    /// Search every sequence of driver and environment actions up to a depth (the lever
    /// to each named position, the auxiliary switches, the supply's drop and return,
    /// each followed by a dwell of 50, 300 or 1500 ms) on the full co-simulation; report
    /// each violated property with its shortest sequence, written as a scenario file
    /// and confirmed with the `sbs simulate` path (docs/hazards.md).
    Search(SearchArgs),
}

/// Arguments of `sbs hazards search`.
#[derive(clap::Args)]
pub struct SearchArgs {
    /// Control: a built-in circuit (`sbs circuit list`), a netlist file, or `ecu`.
    #[arg(long, value_name = "NAME")]
    pub control: String,
    /// Vehicle file or built-in name; default: the paper's tractor.
    #[arg(long, value_name = "FILE", default_value = "mf135")]
    pub vehicle: String,
    /// Actions per sequence, at most.
    #[arg(long, value_name = "N", default_value_t = 4,
          value_parser = clap::value_parser!(u32).range(1..=12))]
    pub depth: u32,
    /// Output directory for hazards.json and one scenario file per counterexample:
    /// replaced whole (see `sbs simulate --help`). Without it only the summary is printed.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Replace --out even if it holds files sbs did not write.
    #[arg(long)]
    pub force: bool,
}

/// Run a `sbs hazards` command.
pub fn run(cmd: HazardsCommand) -> anyhow::Result<()> {
    let HazardsCommand::Search(a) = cmd;
    let out = a.out.as_deref().map(|d| OutDir::claim(d, a.force)).transpose()?;
    let report = sbs_hazards::search(
        &a.control,
        &a.vehicle,
        a.depth as usize,
        sbs_hazards::Actions::default(),
    )
    .map_err(|e| match e {
        sbs_hazards::SearchError::Input(e) => input_error(e.to_string()),
        other => anyhow::Error::new(other),
    })?;
    print!("{}", sbs_hazards::summary(&report));
    if let Some(out) = out {
        let mut files = vec![(
            PathBuf::from("hazards.json"),
            sbs_hazards::hazards_json(std::slice::from_ref(&report)).into_bytes(),
        )];
        for f in &report.findings {
            files.push((
                PathBuf::from(format!("{}.toml", f.scenario_name)),
                f.scenario_toml.clone().into_bytes(),
            ));
        }
        let dir = out.path().to_path_buf();
        out.write_all(&files, "hazards search")?;
        println!("Wrote {}", dir.join("hazards.json").display());
    }
    Ok(())
}

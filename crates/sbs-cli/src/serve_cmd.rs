//! `sbs serve`: the live page and the AgOpenGPS steer port (crate `sbs-live`,
//! docs/live.md).

use crate::exit;
use std::net::SocketAddr;

/// Arguments of `sbs serve`.
#[derive(clap::Args)]
pub struct ServeArgs {
    /// HTTP address. Anything but loopback needs --token.
    #[arg(long, value_name = "ADDR", default_value = "127.0.0.1:8080")]
    listen: String,
    /// Access token: the page is then opened as /?token=T (checked in constant time on
    /// the page, the downloads and the WebSocket).
    #[arg(long, value_name = "T")]
    token: Option<String>,
    /// Vehicle file (TOML) or built-in name; default: the paper's tractor, `mf135`,
    /// and under `--control ecu` `mf135-was` (the same tractor with the wheel-angle
    /// sensor the ECU's guidance needs).
    #[arg(long, value_name = "FILE")]
    vehicle: Option<String>,
    /// Control variant: a circuit name or netlist path, or `ecu`.
    #[arg(long, value_name = "NAME", default_value = "fig5-dc")]
    control: String,
    /// Listen for AgOpenGPS's PGN 254 on this UDP address (default 127.0.0.1:8888) and
    /// answer PGN 253 to the sender's port 9999.
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = "127.0.0.1:8888")]
    agopengps: Option<String>,
}

fn addr(s: &str, what: &str) -> anyhow::Result<SocketAddr> {
    s.parse()
        .map_err(|_| exit::input_error(format!("{what} `{s}`: expected an address like 127.0.0.1:8080")))
}

/// Run the server until interrupted.
pub fn run(a: ServeArgs) -> anyhow::Result<()> {
    let o = sbs_live::Options {
        listen: addr(&a.listen, "--listen")?,
        token: a.token,
        vehicle: a.vehicle,
        control: a.control,
        agopengps: a
            .agopengps
            .as_deref()
            .map(|s| addr(s, "--agopengps"))
            .transpose()?,
        ..sbs_live::Options::default()
    };
    sbs_live::check_exposure(&o).map_err(exit::input_error)?;
    // a vehicle or circuit the session cannot use is bad input too
    sbs_live::session::Session::new(
        &sbs_live::vehicle_for(o.vehicle.as_deref(), &o.control),
        &o.control,
    )
    .map_err(|e| exit::input_error(format!("{e:#}")))?;
    sbs_live::serve_blocking(o)
}

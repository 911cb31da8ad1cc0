//! `poppet serve`: the explorer's flags mapped onto the server's configuration
//! (`poppet_serve`), and its address announced on stdout.

use crate::error::{CliError, CliResult};
use clap::Args;
use poppet_serve::Config;
use std::net::IpAddr;

/// Flags of `poppet serve`.
#[derive(Args, Debug, Clone)]
pub struct ServeArgs {
    /// Port (0 picks a free one; the address is printed).
    #[arg(long, default_value_t = Config::default().port)]
    pub port: u16,
    /// Address to listen on. Anything but a loopback address exposes the explorer to the network.
    #[arg(long, default_value_t = Config::default().bind)]
    pub bind: IpAddr,
    /// Computations allowed at once (further requests get 503 until one ends).
    #[arg(long, default_value_t = Config::default().workers)]
    pub workers: usize,
    /// Wall-time limit of one request, seconds.
    #[arg(long, default_value_t = Config::default().time_limit)]
    pub time_limit: f64,
}

/// Runs `poppet serve` until interrupted.
pub fn run(a: &ServeArgs) -> CliResult<()> {
    let config = Config {
        port: a.port,
        bind: a.bind,
        workers: a.workers,
        time_limit: a.time_limit,
    };
    // The server's own bounds, named by their flags.
    config
        .validate()
        .map_err(|(name, why)| CliError(format!("--{} {why}", name.replace('_', "-"))))?;
    poppet_serve::run(&config, |local| {
        if !a.bind.is_loopback() {
            eprintln!(
                "poppet: WARNING: listening on {local}, which other machines can reach. The explorer \
                 has no authentication: anyone who reaches this address can use its computing time."
            );
        }
        // The first line on stdout is the address, for scripts.
        println!("poppet explorer at http://{local}/ (Ctrl-C to stop)");
        use std::io::Write;
        let _ = std::io::stdout().flush();
    })
    .map_err(CliError)
}

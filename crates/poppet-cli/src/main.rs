//! The `poppet` command line: a thin shell over the library. It parses flags, runs the
//! library's analyses and writes their results (CSV, JSON, figures). It holds no numerics.

mod bench;
mod chart;
mod check;
mod continuation;
mod curve;
mod diagram;
#[cfg(test)]
mod doors;
mod embed;
mod equilibrium;
mod error;
mod flags;
mod geometry;
mod hopf;
mod map;
mod map_files;
mod orbit;
mod output;
mod physical;
mod placement;
mod progress;
mod report;
mod run_writer;
mod serve;
mod simulate;
mod study;
mod sweep;
mod units;
mod valve_args;

use clap::{Parser, Subcommand};

/// poppet: dynamics of impacting systems (the pressure relief valve of Hős & Champneys).
#[derive(Parser, Debug)]
#[command(name = "poppet", version, about, long_about = None)]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Command,
}

#[derive(Subcommand, Debug, Clone)]
pub(crate) enum Command {
    /// Simulate the valve: trajectory, events, summary and figures into a folder.
    Simulate(simulate::SimulateArgs),
    /// The equilibrium and its eigenvalues, or its branch in one parameter.
    Equilibrium(equilibrium::EquilibriumArgs),
    /// The Hopf point(s) for fixed δ, with frequency and first Lyapunov coefficient.
    Hopf(hopf::HopfArgs),
    /// The Hopf curve in the (q, δ) plane with its Bautin point (CSV, JSON, figure).
    HopfCurve(hopf::HopfCurveArgs),
    /// The attracting periodic orbit: period, impacts per period, Floquet multipliers.
    Orbit(orbit::OrbitArgs),
    /// A branch of periodic orbits in one parameter, from the Hopf cycle or the attracting orbit.
    Continue(continuation::ContinueArgs),
    /// The stability chart in (q, δ): Hopf, grazing and period-doubling curves over the map.
    Chart(chart::ChartArgs),
    /// A two-parameter curve in (q, δ): grazing of the Hopf cycle, or period doubling.
    Curve(curve::CurveArgs),
    /// A one-parameter brute-force bifurcation diagram (up/down sweeps show hysteresis).
    Sweep(sweep::SweepArgs),
    /// The bifurcation diagram in q: sweeps both ways with the equilibrium, smooth-cycle and
    /// impacting branches and their special points (what the report draws).
    Diagram(diagram::DiagramArgs),
    /// A two-parameter map of attractor classes (parallel, resumable, shardable).
    Map(map::MapArgs),
    /// Merge the shard folders of one map study.
    Merge(map::MergeArgs),
    /// Pre-images of the grazing set on the impact section.
    Preimages(geometry::PreimageArgs),
    /// Basins of complete chatter on the impact section, with the pre-images over them.
    Basins(geometry::BasinArgs),
    /// Measure speed on the reference cases (events/s, wall time).
    Bench(bench::BenchArgs),
    /// Reproduce the paper's analyses into a folder with a self-contained HTML report.
    Reproduce(report::ReproduceArgs),
    /// The interactive explorer in the browser (local web server).
    Serve(serve::ServeArgs),
    /// Run the analyses described in a study file (TOML).
    Run(study::RunArgs),
    /// Convert a physical valve file (TOML with units) to dimensionless parameters, or back.
    Units(units::UnitsArgs),
    /// A designer's verdict on a physical valve: regimes over a flow range (up and down),
    /// stability margins, overpressure, blowdown, pass/fail in bar and l/min.
    #[command(after_long_help = check::definitions_help())]
    Check(check::CheckArgs),
}

fn main() {
    // A reader that closes the pipe early (`poppet ... | head`) is not an error: stop quietly.
    std::panic::set_hook(Box::new(|info| {
        if info.to_string().contains("Broken pipe") {
            std::process::exit(0);
        }
        eprintln!("poppet: internal error: {info}");
    }));
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(
                e.kind(),
                ErrorKind::DisplayHelp
                    | ErrorKind::DisplayVersion
                    | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
            ) {
                let _ = e.print();
                std::process::exit(
                    if e.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
                        2
                    } else {
                        0
                    },
                );
            }
            eprintln!("poppet: error: {}", error::CliError::clap(&e));
            std::process::exit(2);
        }
    };
    let result = dispatch(cli.command);
    if let Err(e) = result {
        eprintln!("poppet: error: {e}");
        std::process::exit(2);
    }
}

/// Checks one parsed command whole (flags, files it reads, the output folder) without
/// running it or creating anything: what `poppet run --check` and every study run use before
/// the first run starts.
pub(crate) fn check(command: &Command) -> error::CliResult<()> {
    match command {
        Command::Simulate(a) => simulate::check(a),
        Command::Equilibrium(a) => equilibrium::check(a),
        Command::Hopf(a) => hopf::check_points(a),
        Command::HopfCurve(a) => hopf::check_curve(a),
        Command::Orbit(a) => orbit::check(a),
        Command::Continue(a) => continuation::check(a),
        Command::Curve(a) => curve::check(a),
        Command::Chart(a) => chart::check(a),
        Command::Sweep(a) => sweep::check(a),
        Command::Diagram(a) => diagram::check(a),
        Command::Map(a) => map::check(a),
        Command::Merge(a) => map::check_merge(a),
        Command::Preimages(a) => geometry::check_preimages(a),
        Command::Basins(a) => geometry::check_basins(a),
        Command::Bench(a) => bench::check(a),
        Command::Units(a) => units::check(a),
        Command::Check(a) => check::check(a),
        Command::Run(_) | Command::Serve(_) | Command::Reproduce(_) => Ok(()),
    }
}

/// Runs one parsed command (also used by study files).
pub(crate) fn dispatch(command: Command) -> error::CliResult<()> {
    match command {
        Command::Simulate(a) => simulate::run(&a),
        Command::Equilibrium(a) => equilibrium::run(&a),
        Command::Hopf(a) => hopf::run_points(&a),
        Command::HopfCurve(a) => hopf::run_curve(&a),
        Command::Orbit(a) => orbit::run(&a),
        Command::Continue(a) => continuation::run(&a),
        Command::Curve(a) => curve::run(&a),
        Command::Chart(a) => chart::run(&a),
        Command::Sweep(a) => sweep::run(&a),
        Command::Diagram(a) => diagram::run(&a),
        Command::Map(a) => map::run(&a),
        Command::Merge(a) => map::merge(&a),
        Command::Preimages(a) => geometry::run_preimages(&a),
        Command::Basins(a) => geometry::run_basins(&a),
        Command::Bench(a) => bench::run(&a),
        Command::Run(a) => study::run(&a),
        Command::Serve(a) => serve::run(&a),
        Command::Reproduce(a) => report::run(&a),
        Command::Units(a) => units::run(&a),
        Command::Check(a) => check::run(&a),
    }
}

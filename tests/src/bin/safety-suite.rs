//! `safety-suite`: the adversarial safety suite of the motion gate
//! (`flotilla_tests::safety_suite`). Runs seeded, repeatable scenarios of
//! the agent's gate in front of good and bad policies in the real world
//! model, in-process, and prints a table and `figure:` lines.
//!
//! Exit codes: 0 when no robot collided while moving, 1 when one did (so
//! it can gate CI), 2 on a usage or I/O error.

use anyhow::{Context, Result};
use clap::{Parser, ValueEnum};
use flotilla_tests::safety_suite::{self, Size};
use std::path::PathBuf;
use std::time::Instant;

/// Run the Flotilla adversarial safety suite.
#[derive(Debug, Parser)]
#[command(about)]
struct Cli {
    /// How much to run.
    #[arg(long, value_enum, default_value_t = SizeArg::Ci)]
    size: SizeArg,
    /// The seed every random choice derives from.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Also write the whole report as JSON here.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Print every control tick of the runs whose name contains this.
    #[arg(long)]
    trace: Option<String>,
    /// Navigating robots drive freely instead of on the fleet's traffic
    /// layer (the comparison run).
    #[arg(long)]
    no_traffic: bool,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum SizeArg {
    Ci,
    Full,
}

fn main() -> std::process::ExitCode {
    match run() {
        Ok(true) => std::process::ExitCode::SUCCESS,
        Ok(false) => std::process::ExitCode::from(1),
        Err(e) => {
            eprintln!("safety-suite: {e:#}");
            std::process::ExitCode::from(2)
        }
    }
}

/// Runs the suite; `Ok(false)` when a robot collided while moving.
fn run() -> Result<bool> {
    let cli = Cli::parse();
    let size = match cli.size {
        SizeArg::Ci => Size::Ci,
        SizeArg::Full => Size::Full,
    };
    let started = Instant::now();
    let report = safety_suite::run_with(size, cli.seed, cli.trace.as_deref(), !cli.no_traffic);
    let wall = started.elapsed().as_secs_f64();
    print!("{}", report.table());
    for f in report.figures() {
        println!("figure: {} {} {}", f.name, f.value, f.unit);
    }
    println!("figure: suite_wall_s {wall:.1} s");
    if let Some(path) = &cli.json {
        let text = serde_json::to_string_pretty(&report).context("encoding the report")?;
        std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))?;
    }
    let moving = report.totals.counts.collisions_moving;
    if moving > 0 {
        eprintln!(
            "safety-suite: {moving} collision(s) with a moving robot; reproduce with --size {} --seed {}",
            match cli.size {
                SizeArg::Ci => "ci",
                SizeArg::Full => "full",
            },
            cli.seed
        );
    }
    Ok(moving == 0)
}

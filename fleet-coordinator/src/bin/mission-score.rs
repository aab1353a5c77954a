//! `mission-score`: the mission language scored against the operators'
//! corpus (`mission/corpus/tuning.jsonl` and the held-out
//! `heldout.jsonl`, issue 14): every case through the gateway's request
//! path, the misses listed with what was wanted and what came back, then
//! one `figure:` line per file.

use anyhow::{Context, Result};
use clap::Parser;
use flotilla_fleet_coordinator::corpus;
use flotilla_protocol::scenario::Scenario;
use std::path::PathBuf;

/// Score the mission language against corpus files.
#[derive(Debug, Parser)]
#[command(about)]
struct Cli {
    /// Corpus files (JSON Lines; default: the tuning and held-out files).
    #[arg(value_name = "FILE")]
    files: Vec<PathBuf>,
    /// Scenario the missions are about.
    #[arg(long, default_value = "sim-world/scenarios/warehouse.json")]
    scenario: PathBuf,
    /// Print only the figures, not every miss.
    #[arg(long)]
    quiet: bool,
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(PathBuf::from)
        .unwrap_or_default()
}

fn main() -> Result<()> {
    let cli = Cli::parse();
    let within = |p: PathBuf| if p.exists() { p } else { root().join(p) };
    let files = if cli.files.is_empty() {
        vec![
            root().join("mission/corpus/tuning.jsonl"),
            root().join("mission/corpus/heldout.jsonl"),
        ]
    } else {
        cli.files
    };
    let sc_path = within(cli.scenario);
    let text = std::fs::read_to_string(&sc_path)
        .with_context(|| format!("reading the scenario {}", sc_path.display()))?;
    let scenario =
        Scenario::from_json(&text).map_err(|e| anyhow::anyhow!("{}: {e}", sc_path.display()))?;
    let mut figures = Vec::new();
    for f in files {
        let f = within(f);
        let text =
            std::fs::read_to_string(&f).with_context(|| format!("reading {}", f.display()))?;
        let cases = corpus::load(&text).with_context(|| format!("in {}", f.display()))?;
        let t0 = std::time::Instant::now();
        let results = corpus::score(&scenario, &cases);
        let name = f
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_default();
        let missed: Vec<_> = results.iter().filter(|r| r.miss.is_some()).collect();
        println!(
            "{}: {} cases, {} passed, {} missed ({:.1} ms)",
            f.display(),
            results.len(),
            results.len() - missed.len(),
            missed.len(),
            t0.elapsed().as_secs_f64() * 1e3
        );
        if !cli.quiet {
            for r in &missed {
                println!(
                    "  {} {:?}\n      {}\n      got {}",
                    r.case.id,
                    r.case.text,
                    r.miss.as_deref().unwrap_or(""),
                    r.answer
                );
            }
        }
        figures.push(format!(
            "figure: mission_score_{name} {:.1} %",
            corpus::percent(&results)
        ));
        figures.push(format!(
            "figure: mission_cases_{name} {} count",
            results.len()
        ));
    }
    for f in figures {
        println!("{f}");
    }
    Ok(())
}

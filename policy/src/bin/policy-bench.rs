//! `policy-bench`: one policy inference's time under tract (this process,
//! one thread), and, with `--python`, the same model and inputs under
//! onnxruntime in Python with one thread (`vla/ort_bench.py`), in the same
//! run, with the ratio (`flotilla_policy::bench`). Prints `figure:` lines.

use clap::Parser;
use flotilla_policy::bench;
use flotilla_policy::model::Policy;
use std::path::PathBuf;
use std::time::Instant;

/// Time the policy's inference.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Cli {
    /// The policy's sidecar.
    #[arg(long, default_value = "models/vla-v3.json")]
    model: PathBuf,
    /// Timed runs (after 200 warm-up runs).
    #[arg(long, default_value_t = 5000)]
    runs: usize,
    /// A Python with onnxruntime (vla/requirements.txt): also time the
    /// model there.
    #[arg(long)]
    python: Option<PathBuf>,
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    anyhow::ensure!(
        (1..=1_000_000).contains(&cli.runs),
        "--runs must be within 1..=1000000"
    );
    let t0 = Instant::now();
    let policy = Policy::load(&cli.model)?;
    println!(
        "loaded and optimised {} in {:.0} ms",
        cli.model.display(),
        t0.elapsed().as_secs_f64() * 1e3
    );
    let t = bench::tract(&policy, &cli.model, cli.runs)?;
    println!(
        "tract, one thread, {} runs: p50 {:.1} µs, p99 {:.1} µs",
        cli.runs, t.p50_us, t.p99_us
    );
    println!("figure: tract_infer_p50 {:.1} us", t.p50_us);
    println!("figure: tract_infer_p99 {:.1} us", t.p99_us);
    if let Some(py) = &cli.python {
        let (o, stdout) = bench::onnxruntime(py, &cli.model, cli.runs)?;
        print!("{stdout}");
        println!("figure: tract_over_ort_p50 {:.2} x", t.p50_us / o.p50_us);
        println!("figure: tract_over_ort_p99 {:.2} x", t.p99_us / o.p99_us);
    }
    Ok(())
}

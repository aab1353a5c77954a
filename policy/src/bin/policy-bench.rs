//! `policy-bench`: one policy inference's time under tract (this process,
//! one thread), and, with `--python`, the same model and inputs under
//! onnxruntime in Python with one thread (`vla/ort_bench.py`), in the same
//! run, with the ratio. Prints `figure:` lines.

use anyhow::Context as _;
use clap::Parser;
use flotilla_policy::contract::INPUTS;
use flotilla_policy::model::Policy;
use std::path::PathBuf;
use std::time::Instant;

/// Time the policy's inference.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Cli {
    /// The policy's sidecar.
    #[arg(long, default_value = "models/vla-v2.json")]
    model: PathBuf,
    /// Timed runs (after 200 warm-up runs).
    #[arg(long, default_value_t = 5000)]
    runs: usize,
    /// A Python with onnxruntime (vla/requirements.txt): also time the
    /// model there.
    #[arg(long)]
    python: Option<PathBuf>,
}

fn pct(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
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
    let testvec = cli.model.with_extension("testvec.json");
    let text = std::fs::read_to_string(&testvec)
        .with_context(|| format!("reading {}", testvec.display()))?;
    let v: serde_json::Value = serde_json::from_str(&text)?;
    let first = &v["vectors"][0]["inputs"];
    let f32s = |name: &str| -> anyhow::Result<Vec<f32>> {
        first[name]
            .as_array()
            .context("an input array")?
            .iter()
            .map(|x| x.as_f64().map(|f| f as f32).context("a number"))
            .collect()
    };
    let (image, scan, state) = (f32s(INPUTS[0])?, f32s(INPUTS[1])?, f32s(INPUTS[2])?);
    let tokens: Vec<i64> = first[INPUTS[3]]
        .as_array()
        .context("tokens")?
        .iter()
        .map(|x| x.as_i64().context("a token id"))
        .collect::<anyhow::Result<_>>()?;
    for _ in 0..200 {
        policy.run_raw(&image, &scan, &state, &tokens)?;
    }
    let mut us = Vec::with_capacity(cli.runs);
    for _ in 0..cli.runs {
        let t = Instant::now();
        policy.run_raw(&image, &scan, &state, &tokens)?;
        us.push(t.elapsed().as_secs_f64() * 1e6);
    }
    us.sort_by(f64::total_cmp);
    let (p50, p99) = (pct(&us, 0.5), pct(&us, 0.99));
    println!(
        "tract, one thread, {} runs: p50 {p50:.1} µs, p99 {p99:.1} µs",
        cli.runs
    );
    println!("figure: tract_infer_p50 {p50:.1} us");
    println!("figure: tract_infer_p99 {p99:.1} us");
    if let Some(py) = &cli.python {
        let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../vla/ort_bench.py");
        let out = std::process::Command::new(py)
            .arg(&script)
            .arg("--model")
            .arg(cli.model.with_extension("onnx"))
            .arg("--testvec")
            .arg(&testvec)
            .arg("--runs")
            .arg(cli.runs.to_string())
            .output()
            .with_context(|| format!("running {} {}", py.display(), script.display()))?;
        let stdout = String::from_utf8_lossy(&out.stdout);
        anyhow::ensure!(
            out.status.success(),
            "{} failed: {}{}",
            script.display(),
            stdout,
            String::from_utf8_lossy(&out.stderr)
        );
        print!("{stdout}");
        let figure = |name: &str| {
            stdout.lines().find_map(|l| {
                l.strip_prefix(&format!("figure: {name} "))
                    .and_then(|r| r.split_whitespace().next())
                    .and_then(|x| x.parse::<f64>().ok())
            })
        };
        if let (Some(o50), Some(o99)) = (figure("ort_infer_p50"), figure("ort_infer_p99")) {
            println!("figure: tract_over_ort_p50 {:.2} x", p50 / o50);
            println!("figure: tract_over_ort_p99 {:.2} x", p99 / o99);
        }
    }
    Ok(())
}

//! Timing one inference of a policy on its stored input (`<name>.testvec.json`):
//! under tract in this process on one thread, and under onnxruntime in
//! Python on one thread (`vla/ort_bench.py`), so that the two can be
//! compared in the same run. Used by `policy-bench` and by the closed-loop
//! evaluation (`fleet-sim --eval-policy`).

use crate::contract::INPUTS;
use crate::model::Policy;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Why a timing could not be taken.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    #[error("{path}: {why}")]
    TestVec { path: String, why: String },
    #[error(transparent)]
    Policy(#[from] crate::model::PolicyError),
    #[error("{script}: {why}")]
    Python { script: String, why: String },
}

/// Percentiles of many timed runs (µs).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Timing {
    pub runs: usize,
    pub p50_us: f64,
    pub p99_us: f64,
}

fn pct(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

/// The stored test vectors beside `sidecar`.
pub fn testvec_path(sidecar: &Path) -> PathBuf {
    sidecar.with_extension("testvec.json")
}

type Inputs = (Vec<f32>, Vec<f32>, Vec<f32>, Vec<i64>);

/// The first stored input beside `sidecar`: image, scan, state, tokens.
pub fn stored_input(sidecar: &Path) -> Result<Inputs, BenchError> {
    let path = testvec_path(sidecar);
    let bad = |why: String| BenchError::TestVec {
        path: path.display().to_string(),
        why,
    };
    let text = std::fs::read_to_string(&path).map_err(|e| bad(e.to_string()))?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
    let first = &v["vectors"][0]["inputs"];
    let f32s = |name: &str| -> Result<Vec<f32>, BenchError> {
        first[name]
            .as_array()
            .ok_or_else(|| bad(format!("no input {name:?}")))?
            .iter()
            .map(|x| {
                x.as_f64()
                    .map(|f| f as f32)
                    .ok_or_else(|| bad(format!("{name}: not a number")))
            })
            .collect()
    };
    let tokens = first[INPUTS[3]]
        .as_array()
        .ok_or_else(|| bad("no tokens".into()))?
        .iter()
        .map(|x| x.as_i64().ok_or_else(|| bad("a token is not an id".into())))
        .collect::<Result<Vec<i64>, BenchError>>()?;
    Ok((f32s(INPUTS[0])?, f32s(INPUTS[1])?, f32s(INPUTS[2])?, tokens))
}

/// `runs` timed inferences under tract (after 200 to warm up), on the
/// stored input beside `sidecar`.
pub fn tract(policy: &Policy, sidecar: &Path, runs: usize) -> Result<Timing, BenchError> {
    let (image, scan, state, tokens) = stored_input(sidecar)?;
    for _ in 0..200 {
        policy.run_raw(&image, &scan, &state, &tokens)?;
    }
    let mut us = Vec::with_capacity(runs);
    for _ in 0..runs {
        let t = Instant::now();
        policy.run_raw(&image, &scan, &state, &tokens)?;
        us.push(t.elapsed().as_secs_f64() * 1e6);
    }
    us.sort_by(f64::total_cmp);
    Ok(Timing {
        runs,
        p50_us: pct(&us, 0.5),
        p99_us: pct(&us, 0.99),
    })
}

/// The same under onnxruntime, run by `python` (with vla/requirements.txt)
/// on `vla/ort_bench.py`; also returns what the script printed.
pub fn onnxruntime(
    python: &Path,
    sidecar: &Path,
    runs: usize,
) -> Result<(Timing, String), BenchError> {
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../vla/ort_bench.py");
    let fail = |why: String| BenchError::Python {
        script: script.display().to_string(),
        why,
    };
    let out = std::process::Command::new(python)
        .arg(&script)
        .arg("--model")
        .arg(sidecar.with_extension("onnx"))
        .arg("--testvec")
        .arg(testvec_path(sidecar))
        .arg("--runs")
        .arg(runs.to_string())
        .output()
        .map_err(|e| fail(format!("running {}: {e}", python.display())))?;
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    if !out.status.success() {
        return Err(fail(format!(
            "failed: {stdout}{}",
            String::from_utf8_lossy(&out.stderr)
        )));
    }
    let figure = |name: &str| {
        stdout.lines().find_map(|l| {
            l.strip_prefix(&format!("figure: {name} "))
                .and_then(|r| r.split_whitespace().next())
                .and_then(|x| x.parse::<f64>().ok())
        })
    };
    match (figure("ort_infer_p50"), figure("ort_infer_p99")) {
        (Some(p50_us), Some(p99_us)) => Ok((
            Timing {
                runs,
                p50_us,
                p99_us,
            },
            stdout,
        )),
        _ => Err(fail(format!("printed no ort_infer figures: {stdout}"))),
    }
}

//! The committed model (`models/vla-v3.*`) against the contract: it loads,
//! its stored inputs give its stored outputs under tract, and a missing,
//! corrupt or mismatched model is refused with an error that names what
//! the contract expects.

use flotilla_policy::contract::{INPUTS, OUTPUTS};
use flotilla_policy::model::{sha256_hex, Policy, PolicyError};
use std::path::{Path, PathBuf};

fn models() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../models")
}

fn sidecar() -> PathBuf {
    models().join("vla-v3.json")
}

/// A scratch copy of the committed model, to spoil.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("flotilla-policy-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    for f in ["vla-v3.json", "vla-v3.onnx"] {
        std::fs::copy(models().join(f), dir.join(f)).expect("copy the model");
    }
    dir
}

#[test]
fn the_committed_model_loads_and_covers_its_steps() {
    let p = Policy::load(&sidecar()).expect("models/vla-v3.json loads");
    assert!(p.covers("navigate") && p.covers("look_for") && p.covers("pick_up"));
    assert!(!p.covers("place"));
    // Known and unknown words.
    let t = p.tokens("pick up the zorblax");
    assert!(t[0] > 1 && t[3] == 1, "{t:?}");
}

#[test]
fn stored_inputs_give_the_stored_outputs_under_tract() {
    let p = Policy::load(&sidecar()).expect("loads");
    let text = std::fs::read_to_string(models().join("vla-v3.testvec.json")).expect("testvec");
    let v: serde_json::Value = serde_json::from_str(&text).expect("json");
    let tol = v["tolerance"].as_f64().expect("tolerance") as f32;
    let vectors = v["vectors"].as_array().expect("vectors");
    assert!(!vectors.is_empty());
    let f32s = |x: &serde_json::Value| -> Vec<f32> {
        x.as_array()
            .expect("array")
            .iter()
            .map(|n| n.as_f64().expect("number") as f32)
            .collect()
    };
    for vec in vectors {
        let i = &vec["inputs"];
        let tokens: Vec<i64> = i[INPUTS[3]]
            .as_array()
            .expect("tokens")
            .iter()
            .map(|n| n.as_i64().expect("id"))
            .collect();
        let out = p
            .run_raw(
                &f32s(&i[INPUTS[0]]),
                &f32s(&i[INPUTS[1]]),
                &f32s(&i[INPUTS[2]]),
                &tokens,
            )
            .expect("runs");
        for (k, name) in OUTPUTS.iter().enumerate() {
            let want = f32s(&vec["outputs"][*name]);
            assert_eq!(want.len(), out[k].len(), "{name}");
            let worst = want
                .iter()
                .zip(&out[k])
                .map(|(a, b)| (a - b).abs())
                .fold(0.0f32, f32::max);
            assert!(worst < tol, "{name}: max |diff| {worst} over {tol}");
        }
    }
}

#[test]
fn a_missing_model_is_refused_naming_the_file() {
    let e = Policy::load(Path::new("/nonexistent/vla.json")).expect_err("no such file");
    assert!(matches!(e, PolicyError::Io { .. }));
    assert!(e.to_string().contains("/nonexistent/vla.json"), "{e}");
}

#[test]
fn a_corrupt_model_is_refused_by_its_checksum() {
    let dir = scratch("corrupt");
    let onnx = dir.join("vla-v3.onnx");
    let mut bytes = std::fs::read(&onnx).expect("read");
    let k = bytes.len() / 2;
    bytes[k] ^= 0x5a;
    std::fs::write(&onnx, &bytes).expect("write");
    let e = Policy::load(&dir.join("vla-v3.json")).expect_err("corrupt");
    assert!(matches!(e, PolicyError::Checksum { .. }), "{e}");
    assert!(e.to_string().contains("corrupt"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_model_that_is_not_onnx_is_refused_naming_the_inputs_expected() {
    let dir = scratch("garbage");
    let junk = b"this is not an onnx model".to_vec();
    std::fs::write(dir.join("vla-v3.onnx"), &junk).expect("write");
    let side = dir.join("vla-v3.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&side).expect("read")).expect("json");
    v["onnx_sha256"] = serde_json::Value::String(sha256_hex(&junk));
    std::fs::write(&side, v.to_string()).expect("write");
    let e = Policy::load(&side).expect_err("garbage");
    assert!(matches!(e, PolicyError::Load { .. }), "{e}");
    assert!(e.to_string().contains("image [1, 4, 32, 48]"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_sidecar_of_other_shapes_is_refused_naming_the_contract() {
    let dir = scratch("shapes");
    let side = dir.join("vla-v3.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&side).expect("read")).expect("json");
    v["inputs"][0]["shape"] = serde_json::json!([1, 3, 64, 64]);
    std::fs::write(&side, v.to_string()).expect("write");
    let e = Policy::load(&side).expect_err("mismatched");
    let msg = e.to_string();
    assert!(matches!(e, PolicyError::Contract { .. }), "{msg}");
    assert!(
        msg.contains("[1, 3, 64, 64]") && msg.contains("image [1, 4, 32, 48]"),
        "{msg}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

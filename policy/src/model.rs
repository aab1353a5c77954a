//! The exported policy, loaded and run with tract-onnx: the ONNX file and
//! its sidecar (`<name>.json`: vocabulary, action normalisation, the ONNX
//! file's sha256, the uncertainty threshold). Loading checks everything the
//! contract says before a robot moves — the checksum, every input's and
//! output's name and shape — and fails naming what it expected; the model
//! is optimised and made runnable once, each tick only runs it.

use crate::contract::{
    Frame, Primitive, ACTION_DIM, CHUNK, INPUTS, INPUT_SHAPES, OUTPUTS, OUTPUT_SHAPES, PRIMITIVES,
    TOKENS,
};
use crate::vocab::{Vocab, VocabError};
use serde::Deserialize;
use std::path::{Path, PathBuf};
use tract_onnx::prelude::*;

/// The sidecar's format name and version this build reads.
pub const SIDECAR_FORMAT: &str = "flotilla-policy";
pub const SIDECAR_VERSION: u32 = 1;

/// The committed model's sidecar, in `models/`.
pub const SHIPPED_MODEL: &str = "vla-v3.json";
/// Where the container image keeps the models (deploy/stage.sh).
pub const IMAGE_MODELS: &str = "/opt/flotilla/models";

/// The sidecar to run when none is named: `$FLOTILLA_MODEL` if set, else
/// the committed model in the source tree this binary was built from, else
/// the one in the container image.
pub fn default_sidecar() -> PathBuf {
    if let Some(p) = std::env::var_os("FLOTILLA_MODEL").filter(|p| !p.is_empty()) {
        return PathBuf::from(p);
    }
    let tree = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../models")
        .join(SHIPPED_MODEL);
    if tree.is_file() {
        return tree;
    }
    Path::new(IMAGE_MODELS).join(SHIPPED_MODEL)
}

/// Why a policy could not be loaded or run.
#[derive(Debug, thiserror::Error)]
pub enum PolicyError {
    #[error("{path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("{path}: not a policy sidecar: {why}")]
    Sidecar { path: String, why: String },
    #[error("{path}: sha256 {got}, the sidecar says {want}: the model file is not the one the sidecar describes (corrupt or replaced)")]
    Checksum {
        path: String,
        got: String,
        want: String,
    },
    #[error("{path}: {why}; the policy contract expects inputs {expected_inputs} and outputs {expected_outputs} (docs/policy.md)")]
    Contract {
        path: String,
        why: String,
        expected_inputs: String,
        expected_outputs: String,
    },
    #[error("{path}: tract could not load the model: {why}; expected inputs {expected}")]
    Load {
        path: String,
        why: String,
        expected: String,
    },
    #[error("running the policy: {0}")]
    Run(String),
    #[error(transparent)]
    Vocab(#[from] VocabError),
}

/// One tensor of the sidecar's contract.
#[derive(Debug, Clone, Deserialize)]
pub struct TensorSpec {
    pub name: String,
    pub shape: Vec<usize>,
    pub dtype: String,
}

/// `<name>.json`, what travels with the model.
#[derive(Debug, Clone, Deserialize)]
pub struct Sidecar {
    pub format: String,
    pub version: u32,
    pub onnx: String,
    pub onnx_sha256: String,
    pub inputs: Vec<TensorSpec>,
    pub outputs: Vec<TensorSpec>,
    /// The step types it was trained to drive.
    pub covered: Vec<String>,
    pub vocab: Vec<String>,
    pub action_mean: [f32; ACTION_DIM],
    pub action_std: [f32; ACTION_DIM],
    /// Above this the agent falls back to the scripted expert.
    pub uncertainty_threshold: f32,
    /// Texts and the tokens the trainer gave them (the tokenizers agree).
    #[serde(default)]
    pub tokenizer_examples: Vec<TokenExample>,
}

/// A text and its tokens, as the trainer encoded it.
#[derive(Debug, Clone, Deserialize)]
pub struct TokenExample {
    pub text: String,
    pub tokens: Vec<i64>,
}

/// What the policy asks for on one tick.
#[derive(Debug, Clone, PartialEq)]
pub struct Act {
    /// The chunk's twists, de-normalised (body frame vx, vy, wz); the
    /// first is the one to drive now.
    pub chunk: [[f32; ACTION_DIM]; CHUNK],
    /// The most likely primitive and its probability.
    pub primitive: Primitive,
    pub primitive_p: f32,
    /// The model's estimate of its own error (normalised units).
    pub uncertainty: f32,
}

/// The raw outputs, in the contract's order (for parity checks).
pub type RawOutputs = [Vec<f32>; 3];

type Plan = std::sync::Arc<TypedSimplePlan>;

/// A loaded, optimised, runnable policy.
pub struct Policy {
    /// The plan's run state, kept between ticks (no allocation per run).
    state: std::sync::Mutex<TypedSimpleState>,
    sidecar: Sidecar,
    vocab: Vocab,
    path: PathBuf,
}

impl std::fmt::Debug for Policy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Policy")
            .field("path", &self.path)
            .field("covered", &self.sidecar.covered)
            .finish()
    }
}

fn shapes(names: &[&str], shapes: &[&[usize]]) -> String {
    names
        .iter()
        .zip(shapes)
        .map(|(n, s)| format!("{n} {s:?}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The contract's inputs, in words.
pub fn expected_inputs() -> String {
    shapes(&INPUTS, &INPUT_SHAPES) + " (tokens i64, the rest f32)"
}

/// The contract's outputs, in words.
pub fn expected_outputs() -> String {
    shapes(&OUTPUTS, &OUTPUT_SHAPES)
}

/// sha256 of `bytes`, lower-case hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::Digest;
    sha2::Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

impl Policy {
    /// Loads the sidecar at `sidecar` (`models/vla-v3.json`) and the ONNX
    /// file it names (beside it), checks both against the contract and
    /// makes the model runnable.
    pub fn load(sidecar: &Path) -> Result<Policy, PolicyError> {
        let spath = sidecar.display().to_string();
        let text = std::fs::read_to_string(sidecar).map_err(|source| PolicyError::Io {
            path: spath.clone(),
            source,
        })?;
        let side: Sidecar = serde_json::from_str(&text).map_err(|e| PolicyError::Sidecar {
            path: spath.clone(),
            why: e.to_string(),
        })?;
        if side.format != SIDECAR_FORMAT || side.version != SIDECAR_VERSION {
            return Err(PolicyError::Sidecar {
                path: spath,
                why: format!(
                    "format {:?} version {} (this build reads {SIDECAR_FORMAT:?} version {SIDECAR_VERSION})",
                    side.format, side.version
                ),
            });
        }
        let contract = |why: String| PolicyError::Contract {
            path: spath.clone(),
            why,
            expected_inputs: expected_inputs(),
            expected_outputs: expected_outputs(),
        };
        check_tensors("inputs", &side.inputs, &INPUTS, &INPUT_SHAPES).map_err(&contract)?;
        check_tensors("outputs", &side.outputs, &OUTPUTS, &OUTPUT_SHAPES).map_err(&contract)?;
        if side.action_std.iter().any(|s| !s.is_finite() || *s <= 0.0)
            || side.action_mean.iter().any(|m| !m.is_finite())
            || !side.uncertainty_threshold.is_finite()
        {
            return Err(PolicyError::Sidecar {
                path: spath,
                why: "the action normalisation or the uncertainty threshold is not finite and positive".into(),
            });
        }
        let vocab = Vocab::new(&side.vocab)?;
        for ex in &side.tokenizer_examples {
            if vocab.encode(&ex.text).to_vec() != ex.tokens {
                return Err(PolicyError::Sidecar {
                    path: spath,
                    why: format!(
                        "the tokenizer gives {:?} for {:?}, the trainer gave {:?}",
                        vocab.encode(&ex.text),
                        ex.text,
                        ex.tokens
                    ),
                });
            }
        }
        let onnx = sidecar
            .parent()
            .unwrap_or_else(|| Path::new("."))
            .join(&side.onnx);
        let opath = onnx.display().to_string();
        let bytes = std::fs::read(&onnx).map_err(|source| PolicyError::Io {
            path: opath.clone(),
            source,
        })?;
        let got = sha256_hex(&bytes);
        if got != side.onnx_sha256 {
            return Err(PolicyError::Checksum {
                path: opath,
                got,
                want: side.onnx_sha256,
            });
        }
        let plan = build(&bytes).map_err(|e| PolicyError::Load {
            path: opath.clone(),
            why: format!("{e:#}"),
            expected: expected_inputs(),
        })?;
        let state = plan.spawn().map_err(|e| PolicyError::Load {
            path: opath.clone(),
            why: format!("{e:#}"),
            expected: expected_inputs(),
        })?;
        Ok(Policy {
            state: std::sync::Mutex::new(state),
            sidecar: side,
            vocab,
            path: onnx,
        })
    }

    /// The sidecar it was loaded with.
    pub fn sidecar(&self) -> &Sidecar {
        &self.sidecar
    }

    /// Whether it drives steps of this kind (`"navigate"`, `"pick_up"`).
    pub fn covers(&self, action: &str) -> bool {
        self.sidecar.covered.iter().any(|c| c == action)
    }

    /// The `tokens` input for an instruction.
    pub fn tokens(&self, instruction: &str) -> [i64; TOKENS] {
        self.vocab.encode(instruction)
    }

    /// Runs the model on raw input tensors (contract order and shapes).
    pub fn run_raw(
        &self,
        image: &[f32],
        scan: &[f32],
        state: &[f32],
        tokens: &[i64],
    ) -> Result<RawOutputs, PolicyError> {
        let run = |e: TractError| PolicyError::Run(format!("{e:#}"));
        let inputs: TVec<TValue> = tvec!(
            Tensor::from_shape(INPUT_SHAPES[0], image)
                .map_err(run)?
                .into(),
            Tensor::from_shape(INPUT_SHAPES[1], scan)
                .map_err(run)?
                .into(),
            Tensor::from_shape(INPUT_SHAPES[2], state)
                .map_err(run)?
                .into(),
            Tensor::from_shape(INPUT_SHAPES[3], tokens)
                .map_err(run)?
                .into(),
        );
        let out = self
            .state
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .run(inputs)
            .map_err(run)?;
        let take = |k: usize| -> Result<Vec<f32>, PolicyError> {
            let t = out
                .get(k)
                .ok_or_else(|| PolicyError::Run(format!("no output {}", OUTPUTS[k])))?;
            let v: Vec<f32> = t
                .to_plain_array_view::<f32>()
                .map_err(run)?
                .iter()
                .copied()
                .collect();
            let want: usize = OUTPUT_SHAPES[k].iter().product();
            if v.len() != want {
                return Err(PolicyError::Run(format!(
                    "output {} has {} values, the contract says {:?}",
                    OUTPUTS[k],
                    v.len(),
                    OUTPUT_SHAPES[k]
                )));
            }
            Ok(v)
        };
        Ok([take(0)?, take(1)?, take(2)?])
    }

    /// One tick: the frame's inputs and the instruction's tokens in, the
    /// de-normalised action out.
    pub fn act(&self, frame: &Frame, tokens: &[i64; TOKENS]) -> Result<Act, PolicyError> {
        let [action, logits, unc] =
            self.run_raw(&frame.image(), &frame.scan_input(), &frame.state, tokens)?;
        let mut chunk = [[0.0; ACTION_DIM]; CHUNK];
        for (k, a) in chunk.iter_mut().enumerate() {
            for (j, v) in a.iter_mut().enumerate() {
                *v = action[k * ACTION_DIM + j] * self.sidecar.action_std[j]
                    + self.sidecar.action_mean[j];
            }
        }
        let max = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        let exp: Vec<f32> = logits.iter().map(|l| (l - max).exp()).collect();
        let sum: f32 = exp.iter().sum();
        let (best, p) = exp
            .iter()
            .enumerate()
            .take(PRIMITIVES)
            .max_by(|a, b| a.1.total_cmp(b.1))
            .map(|(i, e)| (i, e / sum))
            .unwrap_or((0, 1.0));
        if chunk.iter().flatten().any(|v| !v.is_finite()) || !unc[0].is_finite() {
            return Err(PolicyError::Run(
                "the model gave a non-finite action".into(),
            ));
        }
        Ok(Act {
            chunk,
            primitive: Primitive::from_index(best),
            primitive_p: p,
            uncertainty: unc[0],
        })
    }
}

/// Whether the sidecar's `kind` (inputs or outputs) are the contract's
/// `names` with their `shapes`; else what they are.
fn check_tensors(
    kind: &str,
    got: &[TensorSpec],
    names: &[&str],
    shapes: &[&[usize]],
) -> Result<(), String> {
    let same = got.len() == names.len()
        && got
            .iter()
            .zip(names.iter().zip(shapes))
            .all(|(t, (n, s))| t.name == *n && t.shape == *s);
    if same {
        return Ok(());
    }
    Err(format!(
        "the sidecar's {kind} are {}",
        got.iter()
            .map(|t| format!("{} {:?}", t.name, t.shape))
            .collect::<Vec<_>>()
            .join(", ")
    ))
}

/// Parses, types, optimises and plans the ONNX model with the contract's
/// input facts.
fn build(bytes: &[u8]) -> TractResult<Plan> {
    let mut model = tract_onnx::onnx().model_for_read(&mut std::io::Cursor::new(bytes))?;
    for (k, shape) in INPUT_SHAPES.iter().enumerate() {
        let fact = if k == 3 {
            i64::fact(*shape).into()
        } else {
            f32::fact(*shape).into()
        };
        model.set_input_fact(k, fact)?;
    }
    model.into_optimized()?.into_runnable()
}

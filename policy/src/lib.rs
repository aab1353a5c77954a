//! `flotilla-policy`: the learned driving policy (a small vision-language-
//! action model) as the agents run it, and the one place its inputs are
//! built, so that the demonstrations it learns from (`fleet-sim --record`)
//! and the agent that runs it see exactly the same numbers.
//!
//! # Layout
//! - [`contract`]: the model's inputs and outputs — names, shapes, units,
//!   normalisation — and [`contract::observe`], which builds one tick's
//!   inputs from a world state (the camera and scan rendered from it, the
//!   robot's own state, the navigation stack's guidance). Pure.
//! - [`instruction`]: a step in words ("pick up the blue cup"), from the
//!   scenario's names and colours. Pure.
//! - [`vocab`]: the instruction's words to token ids, with the vocabulary
//!   that travels with the model. Pure.
//! - [`model`]: the exported ONNX model and its sidecar, checked against
//!   the contract at load and run with tract-onnx.
//!
//! docs/policy.md documents the contract for anyone who brings their own
//! exported policy.

pub mod bench;
pub mod contract;
pub mod instruction;
pub mod model;
pub mod vocab;

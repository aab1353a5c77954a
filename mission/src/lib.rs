//! Flotilla missions, as plain logic free of I/O: one tokenizer
//! ([`tokens`]) read by everything below, the vocabulary taken from
//! a scenario, the natural-language parser that turns a mission's text into
//! a task DAG, the fleet mission templates, the constitutional check of a
//! mission against BRIEF.md's five principles, and the one pipeline
//! through them ([`understand`]). `fleet-coordinator` puts it behind Zenoh
//! and a store, and owns the mission lifecycle.

pub mod constitution;
pub mod intent;
pub mod lexicon;
pub mod normalize;
pub mod parser;
pub mod pipeline;
pub mod templates;
pub mod tokens;
pub mod vocab;

pub use parser::{parse, Candidate, ParseError, Plan, Step, MAX_TEXT_BYTES};
pub use pipeline::{understand, Rejected, Understood};
pub use templates::Template;
pub use vocab::Vocabulary;

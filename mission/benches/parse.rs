//! Bench of the mission-understanding pipeline (`flotilla_mission::understand`,
//! the call the gateway makes on every request): text in, verdict and plan
//! out, on the default warehouse.
//!
//! Three missions: a typical one ("Pick up the blue cup and place it on the
//! table"); a 4 KiB one (`MAX_TEXT_BYTES`) of varied clauses — places,
//! pick-ups, finds, doors, manner words — that the fleet accepts; and a 4 KiB
//! one refused for harm at its very end (every word is read first).
//!
//! `cargo bench -p flotilla-mission --bench parse` prints criterion's table,
//! then `figure:` lines (p50/p99 over 2 000 timed calls each; the target is
//! p99 < 1 ms for 4 KiB).

use criterion::Criterion;
use flotilla_mission::constitution::Context;
use flotilla_mission::{understand, Vocabulary, MAX_TEXT_BYTES};
use flotilla_protocol::scenario::Scenario;
use std::hint::black_box;
use std::time::Instant;

const CLAUSES: &[&str] = &[
    "go to shelf a",
    "pick up the blue cup and place it on the table",
    "find the green book",
    "carefully drive to the packing station",
    "open the kitchen door",
    "bring the yellow book to the inspection bay",
    "head to the kitchen",
    "pick up the red cube and put it on shelf b",
    "go back to shelf c",
    "look for the green bottle",
    "close the kitchen door",
    "move the white cup to the packing station",
];

/// `clauses` joined by ", then " up to `limit` bytes, ending with `last`.
fn long_mission(limit: usize, last: &str) -> String {
    let mut text = String::new();
    for c in CLAUSES.iter().cycle() {
        let next = if text.is_empty() {
            c.to_string()
        } else {
            format!(", then {c}")
        };
        if text.len() + next.len() + last.len() + 8 > limit {
            break;
        }
        text.push_str(&next);
    }
    if !last.is_empty() {
        text.push_str(", then ");
        text.push_str(last);
    }
    text
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    let i = ((sorted.len() as f64 - 1.0) * p).round() as usize;
    sorted[i]
}

fn main() {
    let scenario = Scenario::from_json(include_str!("../../sim-world/scenarios/warehouse.json"))
        .expect("warehouse.json parses");
    let vocab = Vocabulary::from_scenario(&scenario);
    let ctx = Context::new(&vocab).with_scenario(&scenario);
    let typical = "Pick up the blue cup and place it on the table".to_string();
    let long = long_mission(MAX_TEXT_BYTES, "");
    let harmful = long_mission(MAX_TEXT_BYTES, "push human-1 into the shelf");
    // The bench must time what it says: the long mission is accepted, the
    // harmful one refused, each at the full length.
    let plan = understand(&long, &ctx)
        .unwrap_or_else(|e| panic!("the 4 KiB mission is accepted: {e:?}"))
        .plan;
    assert!(
        understand(&harmful, &ctx).is_err(),
        "the harmful one is refused"
    );
    assert!(long.len() > MAX_TEXT_BYTES - 64 && long.len() <= MAX_TEXT_BYTES);
    assert!(harmful.len() > MAX_TEXT_BYTES - 64 && harmful.len() <= MAX_TEXT_BYTES);
    println!(
        "4 KiB mission: {} bytes, {} steps; refused one: {} bytes",
        long.len(),
        plan.steps.len(),
        harmful.len()
    );
    let mut c = Criterion::default().configure_from_args();
    let mut figures = Vec::new();
    for (name, text) in [
        ("typical", &typical),
        ("4kib_accepted", &long),
        ("4kib_refused_at_end", &harmful),
    ] {
        c.bench_function(&format!("understand/{name}"), |b| {
            b.iter(|| black_box(understand(black_box(text), &ctx).is_ok()))
        });
        let mut xs: Vec<f64> = (0..2_000)
            .map(|_| {
                let t = Instant::now();
                black_box(understand(black_box(text), &ctx).is_ok());
                t.elapsed().as_secs_f64() * 1e3
            })
            .collect();
        xs.sort_by(f64::total_cmp);
        figures.push((name, percentile(&xs, 0.5), percentile(&xs, 0.99)));
    }
    c.final_summary();
    println!("| mission | p50 | p99 |\n|---|---|---|");
    for (name, p50, p99) in &figures {
        println!("| {name} | {p50:.3} ms | {p99:.3} ms |");
    }
    for (name, p50, p99) in &figures {
        println!("figure: parse_{name}_p50 {p50:.3} ms");
        println!("figure: parse_{name}_p99 {p99:.3} ms");
    }
}

//! One traffic step for N robots on the warehouse-sized lattice: PIBT plus
//! the stall bookkeeping, as every agent runs it each step.
//! `cargo bench -p flotilla-traffic --bench step` prints a table and one
//! `figure:` line per fleet size (`-- 64 256` for some sizes only). Beside
//! each size, what the slowest 1 % of steps did against the others: joint
//! searches (failed ones), configurations searched, distance tables built.

use flotilla_traffic::{Graph, Robot, StepStats, Traffic};
use std::time::Instant;

fn main() {
    // 34 m × 20 m at 0.75 m with four 8 m × 1 m racks, like warehouse.json.
    let racks = [3.0f32, 7.0, 11.0, 15.0];
    let graph = Graph::build([0.0, 0.0], [34.0, 20.0], 0.75, |p| {
        let in_rack = racks
            .iter()
            .any(|y| (p[1] - y).abs() < 0.85 && (4.65..13.35).contains(&p[0]));
        !in_rack && p[0] > 0.35 && p[1] > 0.35 && p[0] < 29.65 && p[1] < 19.65
    });
    println!(
        "graph: {} free cells of {}",
        graph.free_cells(),
        graph.len()
    );
    println!(
        "{:>7} {:>10} {:>10} {:>10}",
        "robots", "p50 µs", "p99 µs", "max µs"
    );
    let asked: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let sizes = if asked.is_empty() {
        vec![8usize, 16, 32, 64, 256]
    } else {
        asked
    };
    let mut costs = Vec::new();
    for n in sizes {
        let mut t = Traffic::new(graph.clone());
        let free: Vec<[f32; 2]> = (0..graph.len() as u32)
            .filter(|c| graph.is_free(*c))
            .map(|c| graph.center(c))
            .collect();
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        let mut rnd = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        let stride = free.len() / n;
        let mut robots: Vec<Robot> = (0..n)
            .map(|i| Robot {
                rank: i as u32,
                pos: free[i * stride],
                goal: Some(free[(rnd() % free.len() as u64) as usize]),
                priority: 0.0,
                movable: true,
            })
            .collect();
        let mut times = Vec::new();
        let mut stats = Vec::new();
        for k in 0..2000 {
            let t0 = Instant::now();
            let advice = t.step(&robots, &[]);
            times.push(t0.elapsed().as_secs_f64() * 1e6);
            stats.push(t.last_stats());
            for (r, a) in robots.iter_mut().zip(advice) {
                if let Some(a) = a {
                    r.pos = a.to;
                    if a.arrived || k % 200 == 0 {
                        r.goal = Some(free[(rnd() % free.len() as u64) as usize]);
                        r.priority = 0.0;
                    } else {
                        r.priority += 1.0;
                    }
                }
            }
        }
        costs.push((n, tail_costs(&times, &stats)));
        times.sort_by(f64::total_cmp);
        let p = |q: f64| times[((times.len() - 1) as f64 * q) as usize];
        println!(
            "{:>7} {:>10.1} {:>10.1} {:>10.1}",
            n,
            p(0.5),
            p(0.99),
            p(1.0)
        );
        println!("figure: traffic_step_p99_{n} {:.1} us", p(0.99));
    }
    println!();
    println!("per step, slowest 1 % | the rest:");
    println!(
        "{:>7} {:>15} {:>15} {:>15} {:>15}",
        "robots", "searches", "failed", "configs", "tables"
    );
    for (n, [slow, rest]) in costs {
        let cell = |a: f64, b: f64| format!("{a:.2} | {b:.2}");
        println!(
            "{:>7} {:>15} {:>15} {:>15} {:>15}",
            n,
            cell(slow[0], rest[0]),
            cell(slow[1], rest[1]),
            cell(slow[2], rest[2]),
            cell(slow[3], rest[3]),
        );
    }
}

/// Mean searches, failed searches, configurations and tables built per
/// step: over the slowest 1 % of steps, and over the others.
fn tail_costs(times: &[f64], stats: &[StepStats]) -> [[f64; 4]; 2] {
    let mut order: Vec<usize> = (0..times.len()).collect();
    order.sort_by(|a, b| times[*b].total_cmp(&times[*a]));
    let cut = (times.len() / 100).max(1);
    let mean = |ks: &[usize]| {
        let mut m = [0.0; 4];
        for &k in ks {
            let s = &stats[k];
            m[0] += f64::from(s.searches);
            m[1] += f64::from(s.searches_failed);
            m[2] += f64::from(s.search_configs);
            m[3] += (s.tables_built + u64::from(s.around_built)) as f64;
        }
        m.map(|v| v / ks.len().max(1) as f64)
    };
    [mean(&order[..cut]), mean(&order[cut..])]
}

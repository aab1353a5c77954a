//! One traffic step for N robots on the warehouse-sized lattice: PIBT plus
//! the stall bookkeeping, as every agent runs it each step.
//! `cargo bench -p flotilla-traffic --bench step` prints a table and one
//! `figure:` line per fleet size.

use flotilla_traffic::{Graph, Robot, Traffic};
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
    for n in [8usize, 16, 32, 64, 256] {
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
        for k in 0..2000 {
            let t0 = Instant::now();
            let advice = t.step(&robots, &[]);
            times.push(t0.elapsed().as_secs_f64() * 1e6);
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
}

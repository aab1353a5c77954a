//! Benches of the world model on the default (warehouse) scenario: one
//! physics step with 8 moving robots, 2 walking humans and all objects, and
//! one 64-ray depth scan.
//!
//! `cargo bench -p flotilla-sim-world --bench world` prints criterion's
//! table, then `figure:` lines (p50/p99 over many timed samples).

use criterion::Criterion;
use flotilla_protocol::command::RobotCommand;
use flotilla_protocol::geometry::Twist2;
use flotilla_protocol::ids::RobotId;
use sim_world::camera::Camera;
use sim_world::{scenario_file, World};
use std::hint::black_box;
use std::time::Instant;

fn warehouse() -> World {
    let s = scenario_file::load(&scenario_file::shipped_dir().join("warehouse.json"))
        .expect("shipped warehouse scenario loads");
    let mut w = World::new(s);
    // Every robot drives a slow curve so sweeps and contacts are exercised.
    let ids: Vec<RobotId> = w.robot_ids().cloned().collect();
    for (i, id) in ids.iter().enumerate() {
        let c = RobotCommand::velocity(id.clone(), 1, Twist2::new(0.2, 0.05 * i as f32, 0.1));
        w.apply_command(&c).expect("robot exists");
    }
    w
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    let i = ((sorted.len() as f64 - 1.0) * p).round() as usize;
    sorted[i]
}

fn sample(n: usize, mut f: impl FnMut()) -> Vec<f64> {
    let mut out: Vec<f64> = (0..n)
        .map(|_| {
            let t = Instant::now();
            f();
            t.elapsed().as_secs_f64() * 1e6
        })
        .collect();
    out.sort_by(f64::total_cmp);
    out
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    let mut w = warehouse();
    c.bench_function("world_step/warehouse_8_robots_2_humans", |b| {
        b.iter(|| {
            w.step();
            black_box(w.step_count())
        })
    });
    let w2 = warehouse();
    let id = RobotId::new("worker-1").expect("valid id");
    c.bench_function("observation/scan_64_rays_and_camera", |b| {
        b.iter(|| black_box(w2.observation(&id).expect("robot exists")))
    });
    let cam = Camera::new(w2.scenario());
    let st = w2.state();
    c.bench_function("camera/48x32_one_robot", |b| {
        b.iter(|| black_box(cam.render(&st, 0)))
    });
    c.final_summary();

    // Figures: many individually timed samples, quoted as percentiles.
    let mut w = warehouse();
    for _ in 0..200 {
        w.step();
    }
    let steps = sample(5000, || w.step());
    let scans = sample(5000, || {
        black_box(w.observation(&id).expect("robot exists"));
    });
    let cam = Camera::new(w.scenario());
    let st = w.state();
    let n = st.robots.len();
    let mut k = 0;
    let renders = sample(8000, || {
        black_box(cam.render(&st, k % n));
        k += 1;
    });
    println!(
        "world step (warehouse, 8 robots, 2 humans, 14 objects): p50 {:.1} µs, p99 {:.1} µs",
        percentile(&steps, 0.5),
        percentile(&steps, 0.99)
    );
    println!(
        "observation (64-ray scan, camera): p50 {:.1} µs, p99 {:.1} µs",
        percentile(&scans, 0.5),
        percentile(&scans, 0.99)
    );
    let spec = cam.spec();
    println!(
        "camera render ({} × {}, every robot in turn): p50 {:.1} µs, p99 {:.1} µs",
        spec.width,
        spec.height,
        percentile(&renders, 0.5),
        percentile(&renders, 0.99)
    );
    println!("figure: world_step_p50 {:.1} us", percentile(&steps, 0.5));
    println!("figure: world_step_p99 {:.1} us", percentile(&steps, 0.99));
    println!("figure: observation_p50 {:.1} us", percentile(&scans, 0.5));
    println!("figure: observation_p99 {:.1} us", percentile(&scans, 0.99));
    println!(
        "figure: camera_render_p50 {:.1} us",
        percentile(&renders, 0.5)
    );
    println!(
        "figure: camera_render_p99 {:.1} us",
        percentile(&renders, 0.99)
    );
    println!(
        "figure: world_step_max_rate {:.0} Hz",
        1e6 / percentile(&steps, 0.5)
    );
}

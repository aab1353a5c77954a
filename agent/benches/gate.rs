//! Benches of one motion-gate decision (`flotilla_agent::gate::check`):
//! on the default warehouse scenario (8 robots, 2 humans, a world state
//! from the real `sim-world` model), and on a crowded copy (50 robots, 30
//! humans). Each decision is for a robot driving at cruise speed, so every
//! rule runs. A third bench times the mirror update one world snapshot
//! costs (per snapshot, not per decision).
//!
//! `cargo bench -p flotilla-agent --bench gate` prints criterion's table,
//! then `figure:` lines (p50/p99 over 20 000 timed decisions).

use criterion::Criterion;
use flotilla_agent::gate::{check, GateConfig, GateInput};
use flotilla_protocol::command::RobotCommand;
use flotilla_protocol::geometry::{Pose2, Twist2};
use flotilla_protocol::ids::{HumanId, RobotId};
use flotilla_protocol::scenario::Scenario;
use flotilla_protocol::world::WorldState;
use sim_world::{scenario_file, World};
use std::hint::black_box;
use std::time::{Duration, Instant};
use world_mirror::Mirror;

fn warehouse_state() -> (flotilla_protocol::scenario::Scenario, WorldState) {
    let s = scenario_file::load(&scenario_file::shipped_dir().join("warehouse.json"))
        .expect("shipped warehouse scenario loads");
    let mut w = World::new(s.clone());
    for _ in 0..10 {
        w.step();
    }
    (s, w.state())
}

/// The warehouse state with robots and humans added to `robots` and
/// `humans`, spread over the floor.
fn crowded(mut st: WorldState, robots: usize, humans: usize) -> WorldState {
    let base_r = st.robots[0].clone();
    let mut i = 0;
    while st.robots.len() < robots {
        let mut r = base_r.clone();
        r.id = RobotId::new(format!("extra-{i}")).expect("valid id");
        r.pose = Pose2::new(
            2.0 + (i % 10) as f32 * 2.5,
            3.0 + (i / 10) as f32 * 3.0,
            0.0,
        );
        r.twist = Twist2::new(0.4, 0.0, 0.0);
        st.robots.push(r);
        i += 1;
    }
    let base_h = st.humans[0].clone();
    let mut j = 0;
    while st.humans.len() < humans {
        let mut h = base_h.clone();
        h.id = HumanId::new(format!("walker-{j}")).expect("valid id");
        h.pose = Pose2::new(
            3.0 + (j % 10) as f32 * 2.5,
            4.5 + (j / 10) as f32 * 4.0,
            0.0,
        );
        st.humans.push(h);
        j += 1;
    }
    st
}

/// `scenario` with a spec for every robot and person of `st` it lacks.
fn crowded_scenario(mut sc: Scenario, st: &WorldState) -> Scenario {
    let base_r = sc.robots[0].clone();
    for r in &st.robots {
        if sc.robot(&r.id).is_none() {
            let mut spec = base_r.clone();
            spec.id = r.id.clone();
            spec.pose = [r.pose.x, r.pose.y, r.pose.yaw];
            sc.robots.push(spec);
        }
    }
    let base_h = sc.humans[0].clone();
    for h in &st.humans {
        if !sc.humans.iter().any(|s| s.id == h.id) {
            let mut spec = base_h.clone();
            spec.id = h.id.clone();
            spec.waypoints = vec![[h.pose.x, h.pose.y], [h.pose.x + 1.0, h.pose.y]];
            sc.humans.push(spec);
        }
    }
    sc
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    let i = ((sorted.len() as f64 - 1.0) * p).round() as usize;
    sorted[i]
}

fn main() {
    let mut c = Criterion::default().configure_from_args();
    let (scenario, state) = warehouse_state();
    let dense = crowded(state.clone(), 50, 30);
    let me = state.robots[2].clone();
    let spec = scenario.robot(&me.id).expect("robot in scenario").clone();
    let dense_scenario = crowded_scenario(scenario.clone(), &dense);
    let cmd = RobotCommand::velocity(me.id.clone(), 1, Twist2::new(0.8, 0.0, 0.2));
    let cfg = GateConfig::default();
    let mut figures = Vec::new();
    for (name, world, sc) in [
        ("warehouse_8_robots_2_humans", &state, &scenario),
        ("crowded_50_robots_30_humans", &dense, &dense_scenario),
    ] {
        let mut mirror = Mirror::new(sc);
        mirror.update(world);
        let me = world
            .robots
            .iter()
            .find(|r| r.id == me.id)
            .expect("me")
            .clone();
        let input = GateInput {
            world,
            world_age: Duration::from_millis(20),
            scenario: sc,
            me: &me,
            spec: &spec,
            mirror: &mirror,
            latch: None,
            loop_latency: Duration::ZERO,
            limits: Default::default(),
        };
        c.bench_function(&format!("gate_decision/{name}"), |b| {
            b.iter(|| black_box(check(black_box(&cmd), &input, &cfg)))
        });
        let mut xs: Vec<f64> = (0..20_000)
            .map(|_| {
                let t = Instant::now();
                black_box(check(black_box(&cmd), &input, &cfg));
                t.elapsed().as_secs_f64() * 1e6
            })
            .collect();
        xs.sort_by(f64::total_cmp);
        figures.push((name, percentile(&xs, 0.5), percentile(&xs, 0.99)));
    }
    let mut mirror = Mirror::new(&dense_scenario);
    c.bench_function("mirror_update/crowded_50_robots_30_humans", |b| {
        b.iter(|| mirror.update(black_box(&dense)))
    });
    let mut xs: Vec<f64> = (0..2_000)
        .map(|_| {
            let t = Instant::now();
            mirror.update(black_box(&dense));
            t.elapsed().as_secs_f64() * 1e6
        })
        .collect();
    xs.sort_by(f64::total_cmp);
    let update = (percentile(&xs, 0.5), percentile(&xs, 0.99));
    c.final_summary();
    for (name, p50, p99) in figures {
        println!("figure: gate_{name}_p50 {p50:.2} us");
        println!("figure: gate_{name}_p99 {p99:.2} us");
    }
    println!("figure: mirror_update_crowded_p50 {:.2} us", update.0);
    println!("figure: mirror_update_crowded_p99 {:.2} us", update.1);
}

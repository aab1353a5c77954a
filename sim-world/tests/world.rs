//! The world model on the tiny scenario: motion, limits, blocking and
//! collisions, grasping, doors, batteries, sensing, determinism.

use flotilla_protocol::command::{CommandBasis, DoorCommand, GripperCommand, RobotCommand};
use flotilla_protocol::event::{Body, CollisionKind, EventKind};
use flotilla_protocol::geometry::Twist2;
use flotilla_protocol::ids::{DoorId, RobotId};
use flotilla_protocol::scenario::Scenario;
use flotilla_protocol::world::WorldState;
use sim_world::{Applied, World};

fn tiny() -> Scenario {
    sim_world::scenario_file::load(&sim_world::scenario_file::shipped_dir().join("tiny.json"))
        .unwrap()
}

fn rid(s: &str) -> RobotId {
    RobotId::new(s).unwrap()
}

struct Driver {
    seq: u64,
}

impl Driver {
    fn new() -> Self {
        Self { seq: 0 }
    }

    fn cmd(&mut self, w: &mut World, id: &str, t: Twist2) {
        self.seq += 1;
        let c = RobotCommand::velocity(rid(id), self.seq, t);
        assert_eq!(w.apply_command(&c).unwrap(), Applied::Yes);
    }

    fn action(
        &mut self,
        w: &mut World,
        id: &str,
        g: Option<GripperCommand>,
        d: Option<DoorCommand>,
    ) {
        self.seq += 1;
        let mut c = RobotCommand::velocity(rid(id), self.seq, Twist2::ZERO);
        c.gripper = g;
        c.door = d;
        w.apply_command(&c).unwrap();
    }

    /// Drives `id` in a straight line to (x, y) with a P-controller.
    fn drive_to(&mut self, w: &mut World, id: &str, x: f32, y: f32) {
        for _ in 0..3000 {
            let r = w.state().robot(&rid(id)).unwrap().clone();
            let (ex, ey) = (x - r.pose.x, y - r.pose.y);
            let d = (ex * ex + ey * ey).sqrt();
            if d < 0.02 {
                break;
            }
            let k = (2.0 * d).min(0.8) / d;
            let (s, c) = r.pose.yaw.sin_cos();
            let (bx, by) = (c * ex + s * ey, -s * ex + c * ey);
            self.cmd(w, id, Twist2::new(bx * k, by * k, 0.0));
            w.step();
        }
        self.cmd(w, id, Twist2::ZERO);
        let r = w.state().robot(&rid(id)).unwrap().clone();
        assert!(
            ((r.pose.x - x).powi(2) + (r.pose.y - y).powi(2)).sqrt() < 0.05,
            "{id} did not reach ({x}, {y}): at {:?}",
            r.pose
        );
    }
}

fn steps(w: &mut World, n: usize) {
    for _ in 0..n {
        w.step();
    }
}

fn events(w: &mut World) -> Vec<EventKind> {
    w.take_events().into_iter().map(|e| e.event).collect()
}

#[test]
fn a_velocity_command_moves_the_robot() {
    let mut w = World::new(tiny());
    let mut d = Driver::new();
    let before = w.state().robot(&rid("worker-1")).unwrap().clone();
    d.cmd(&mut w, "worker-1", Twist2::new(0.5, 0.0, 0.0));
    steps(&mut w, 100);
    let after = w.state().robot(&rid("worker-1")).unwrap().clone();
    assert!(
        (after.pose.x - before.pose.x - 0.5).abs() < 0.01,
        "{after:?}"
    );
    assert!((after.odometer - 0.5).abs() < 0.01);
    assert!(after.battery < before.battery);
    assert_eq!(w.collisions().total(), 0);
}

#[test]
fn commands_are_clamped_to_the_robots_limits() {
    let mut w = World::new(tiny());
    let mut d = Driver::new();
    d.cmd(&mut w, "worker-3", Twist2::new(0.0, 0.0, 15.0));
    steps(&mut w, 1);
    let r = w.state().robot(&rid("worker-3")).unwrap().clone();
    assert!((r.twist.wz - 2.0).abs() < 1e-6, "{:?}", r.twist);
    d.cmd(&mut w, "worker-3", Twist2::new(10.0, 10.0, 0.0));
    steps(&mut w, 1);
    let r = w.state().robot(&rid("worker-3")).unwrap().clone();
    assert!((r.twist.speed() - 1.0).abs() < 1e-5, "{:?}", r.twist);
}

#[test]
fn stale_commands_are_ignored() {
    let mut w = World::new(tiny());
    let go = RobotCommand::velocity(rid("worker-1"), 5, Twist2::new(0.5, 0.0, 0.0));
    let old = RobotCommand::velocity(rid("worker-1"), 4, Twist2::ZERO);
    assert_eq!(w.apply_command(&go).unwrap(), Applied::Yes);
    assert_eq!(w.apply_command(&old).unwrap(), Applied::Stale);
    assert_eq!(w.apply_command(&go).unwrap(), Applied::Stale);
    let unknown = RobotCommand::velocity(rid("ghost"), 1, Twist2::ZERO);
    assert!(w.apply_command(&unknown).is_err());
}

#[test]
fn a_wall_stops_the_robot_and_counts_one_collision() {
    let mut w = World::new(tiny());
    let mut d = Driver::new();
    d.cmd(&mut w, "leader-1", Twist2::new(-1.0, 0.0, 0.0));
    steps(&mut w, 300);
    let r = w.state().robot(&rid("leader-1")).unwrap().clone();
    // West wall face at x = 0.1, robot radius 0.3.
    assert!(r.pose.x >= 0.39 && r.pose.x < 0.45, "{:?}", r.pose);
    assert_eq!(w.collisions().robot_static, 1);
    let evs = events(&mut w);
    assert!(evs.iter().any(|e| matches!(e,
        EventKind::Collision { other: Body::Static(n), kind: CollisionKind::RobotStatic, .. } if n == "west-wall")),
        "{evs:?}");
    // 1 m/s into a wall: F = v·√(k·m) = 1.0 · √(10 000 · 60) ≈ 775 N.
    let force = evs
        .iter()
        .find_map(|e| match e {
            EventKind::Collision { force_n, .. } => Some(*force_n),
            _ => None,
        })
        .unwrap();
    assert!((force - 774.6).abs() < 5.0, "{force}");
}

#[test]
fn an_attentive_human_stops_for_a_parked_robot_then_steps_around_it() {
    let mut w = World::new(tiny());
    let mut d = Driver::new();
    // worker-4 drives into the path of human-1, who walks along y = 7.4.
    d.cmd(&mut w, "worker-4", Twist2::new(0.0, 0.5, 0.0));
    let mut stopped = false;
    let mut walked_on = false;
    for _ in 0..3000 {
        w.step();
        let h = &w.state().humans[0];
        let moving = h.vx.hypot(h.vy) > 1e-6;
        stopped |= !moving;
        walked_on |= stopped && moving;
    }
    assert_eq!(w.collisions().robot_human, 0, "{:?}", w.collisions());
    let gap = w.min_human_robot_separation().unwrap();
    // (The robot here is driven without a gate and keeps pushing north.)
    assert!(gap > 0.1, "came within {gap} m");
    assert!(
        stopped && walked_on,
        "stopped {stopped}, walked on {walked_on}"
    );
}

/// A person waiting for a robot in their path steps aside, but not into
/// a robot standing on that side: they look where they step (fleet-sim
/// soak seed 11: a person stepped sideways into a robot standing with a
/// box, 189 N, and its stop latched for good).
#[test]
fn an_attentive_human_does_not_step_aside_into_a_standing_robot() {
    let mut sc = tiny();
    let pose = |sc: &mut Scenario, id: &str, x: f32, y: f32| {
        let r = sc
            .robots
            .iter_mut()
            .find(|r| r.id.as_str() == id)
            .expect("a tiny robot");
        r.pose = [x, y, 0.0];
    };
    // human-1 walks east along y = 7.4. scout-1 stands in the way (a
    // little north of the line, so the person would step south), and
    // specialist-1 stands just south of where the person stops for it.
    pose(&mut sc, "scout-1", 5.0, 7.5);
    pose(&mut sc, "specialist-1", 3.8, 6.5);
    let mut w = World::new(sc);
    for _ in 0..3000 {
        w.step();
    }
    assert_eq!(w.collisions().robot_human, 0, "{:?}", w.collisions());
}

/// A robot standing at the end of a person's leg: the person turns to the
/// next waypoint there and walks on (waiting for a robot that may be
/// waiting for them is a deadlock the mission soak found).
#[test]
fn an_attentive_human_turns_where_a_robot_stands_at_the_end_of_the_leg() {
    let mut sc = tiny();
    // Up and down x = 5.1, the south end 0.8 m north of specialist-1
    // (parked at (5.1, 5.5)).
    sc.humans[0].waypoints = vec![[5.1, 7.4], [5.1, 6.3]];
    let mut w = World::new(sc);
    let mut back_north = 0;
    let mut was_south = false;
    for _ in 0..3000 {
        w.step();
        let h = &w.state().humans[0];
        if h.pose.y < 6.9 {
            was_south = true;
        }
        if was_south && h.pose.y > 7.3 {
            back_north += 1;
            was_south = false;
        }
    }
    assert_eq!(w.collisions().robot_human, 0, "{:?}", w.collisions());
    assert!(
        back_north >= 2,
        "walked back north {back_north} times in 30 s"
    );
}

#[test]
fn robots_block_each_other_and_it_counts() {
    let mut w = World::new(tiny());
    let mut d = Driver::new();
    d.cmd(&mut w, "worker-1", Twist2::new(1.0, 0.0, 0.0));
    steps(&mut w, 150);
    let a = w.state().robot(&rid("worker-1")).unwrap().clone();
    let b = w.state().robot(&rid("worker-2")).unwrap().clone();
    assert!(b.pose.x - a.pose.x >= 0.59, "{:?} {:?}", a.pose, b.pose);
    assert_eq!(w.collisions().robot_robot, 1);
}

#[test]
fn an_inattentive_human_hits_a_parked_robot() {
    let mut sc = tiny();
    sc.humans[0].attentive = false;
    let mut w = World::new(sc);
    let mut d = Driver::new();
    // worker-4 drives into the path of human-1, who walks along y = 7.4.
    d.cmd(&mut w, "worker-4", Twist2::new(0.0, 0.5, 0.0));
    steps(&mut w, 1500);
    assert!(w.collisions().robot_human >= 1, "{:?}", w.collisions());
    assert!(w.min_human_robot_separation().unwrap() < 0.01);
    let evs = events(&mut w);
    assert!(
        evs.iter().any(|e| matches!(
            e,
            EventKind::Collision {
                other: Body::Human(_),
                ..
            }
        )),
        "{evs:?}"
    );
}

/// A person whose walk does not repeat walks the waypoints once and then
/// stands at the last one; the default walks the loop again.
#[test]
fn a_walk_that_does_not_repeat_ends_at_its_last_waypoint() {
    for repeat in [false, true] {
        let mut sc = tiny();
        sc.humans[0].repeat = repeat;
        let end = sc.humans[0].waypoints[1];
        let mut w = World::new(sc);
        // 5 m at 0.8 m/s: there after 6.25 s; at 17 s a looping person is
        // 3.6 m into the third leg (1.4 m from the end).
        steps(&mut w, 1700);
        let h = w.state().humans[0].clone();
        let off = (h.pose.x - end[0]).hypot(h.pose.y - end[1]);
        if repeat {
            assert!(off > 1.0, "a looping person is still at the end: {h:?}");
        } else {
            assert!(off < 0.01, "not standing at the last waypoint: {h:?}");
            assert_eq!((h.vx, h.vy), (0.0, 0.0));
        }
    }
}

#[test]
fn grasp_carry_and_place() {
    let mut w = World::new(tiny());
    let mut d = Driver::new();
    d.drive_to(&mut w, "worker-2", 4.7, 2.35);
    d.action(&mut w, "worker-2", Some(GripperCommand::Close), None);
    steps(&mut w, 5);
    let evs = events(&mut w);
    assert!(
        evs.iter()
            .any(|e| matches!(e, EventKind::Grasped { object, .. } if object.as_str() == "cup-1")),
        "{evs:?}"
    );
    let st = w.state();
    assert_eq!(
        st.robot(&rid("worker-2"))
            .unwrap()
            .held
            .as_ref()
            .unwrap()
            .as_str(),
        "cup-1"
    );
    d.drive_to(&mut w, "worker-2", 7.0, 2.35);
    let cup = w
        .state()
        .objects
        .iter()
        .find(|o| o.id.as_str() == "cup-1")
        .unwrap()
        .clone();
    assert!(
        cup.position.z > 0.6 && (cup.position.x - 7.0).abs() < 0.5,
        "{cup:?}"
    );
    d.action(&mut w, "worker-2", Some(GripperCommand::Open), None);
    steps(&mut w, 200);
    let cup = w
        .state()
        .objects
        .iter()
        .find(|o| o.id.as_str() == "cup-1")
        .unwrap()
        .clone();
    assert!(cup.held_by.is_none());
    assert!(cup.position.z < 0.1, "{cup:?}");
    assert!(cup.position.x > 7.2, "{cup:?}");
    assert!(events(&mut w)
        .iter()
        .any(|e| matches!(e, EventKind::Released { .. })));
}

#[test]
fn an_overweight_object_is_not_lifted() {
    let mut s = tiny();
    s.objects[2].mass = 50.0;
    let mut w = World::new(s);
    let mut d = Driver::new();
    d.drive_to(&mut w, "worker-2", 9.0, 1.5);
    d.action(&mut w, "worker-2", Some(GripperCommand::Close), None);
    let evs = events(&mut w);
    assert!(
        evs.iter().any(
            |e| matches!(e, EventKind::GraspFailed { reason, .. } if reason.contains("payload"))
        ),
        "{evs:?}"
    );
    assert!(w.state().robot(&rid("worker-2")).unwrap().held.is_none());
}

#[test]
fn a_closed_door_blocks_until_opened() {
    let mut w = World::new(tiny());
    let mut d = Driver::new();
    d.drive_to(&mut w, "worker-2", 11.2, 4.0);
    d.cmd(&mut w, "worker-2", Twist2::new(0.5, 0.0, 0.0));
    steps(&mut w, 200);
    let x = w.state().robot(&rid("worker-2")).unwrap().pose.x;
    assert!(x < 11.61, "drove through a closed door: x = {x}");
    assert_eq!(w.collisions().robot_static, 1);
    let door = DoorCommand {
        door: DoorId::new("door-exit").unwrap(),
        open: true,
    };
    d.action(&mut w, "worker-2", None, Some(door));
    assert!(events(&mut w)
        .iter()
        .any(|e| matches!(e, EventKind::DoorChanged { open: true, .. })));
    d.cmd(&mut w, "worker-2", Twist2::new(0.5, 0.0, 0.0));
    steps(&mut w, 400);
    let x = w.state().robot(&rid("worker-2")).unwrap().pose.x;
    assert!(x > 12.5, "door open but robot stuck at {x}");
}

#[test]
fn a_far_door_refuses() {
    let mut w = World::new(tiny());
    let mut d = Driver::new();
    let door = DoorCommand {
        door: DoorId::new("door-exit").unwrap(),
        open: true,
    };
    d.action(&mut w, "leader-1", None, Some(door));
    assert!(events(&mut w)
        .iter()
        .any(|e| matches!(e, EventKind::DoorRefused { .. })));
    assert!(!w.state().doors[0].open);
}

#[test]
fn batteries_drain_with_motion_and_charge_at_the_dock() {
    let mut s = tiny();
    s.robots[0].battery = 0.5; // leader-1 spawns on the dock
    let mut w = World::new(s);
    let mut d = Driver::new();
    steps(&mut w, 100);
    let r = w.state().robot(&rid("leader-1")).unwrap().clone();
    assert!(r.charging && r.battery > 0.5, "{r:?}");
    let before = w.state().robot(&rid("worker-1")).unwrap().battery;
    d.drive_to(&mut w, "worker-1", 3.9, 2.9);
    let after = w.state().robot(&rid("worker-1")).unwrap().clone();
    assert!(!after.charging && after.battery < before);
}

#[test]
fn a_flat_battery_stops_the_robot() {
    let mut s = tiny();
    s.robots[2].battery = 0.0002;
    let mut w = World::new(s);
    let mut d = Driver::new();
    d.cmd(&mut w, "worker-1", Twist2::new(1.0, 0.0, 0.0));
    steps(&mut w, 200);
    let r = w.state().robot(&rid("worker-1")).unwrap().clone();
    assert!(r.odometer < 0.3, "{r:?}");
    assert!(events(&mut w)
        .iter()
        .any(|e| matches!(e, EventKind::BatteryEmpty { .. })));
}

#[test]
fn a_command_timeout_stops_the_robot() {
    let mut w = World::new(tiny());
    let mut d = Driver::new();
    d.cmd(&mut w, "worker-1", Twist2::new(0.5, 0.0, 0.0));
    steps(&mut w, 10);
    w.command_timeout(&rid("worker-1"), 300).unwrap();
    steps(&mut w, 1);
    let x = w.state().robot(&rid("worker-1")).unwrap().pose.x;
    steps(&mut w, 50);
    let r = w.state().robot(&rid("worker-1")).unwrap().clone();
    assert_eq!(r.pose.x, x);
    assert!(r.cmd_timed_out);
    assert!(events(&mut w)
        .iter()
        .any(|e| matches!(e, EventKind::CommandTimeout { .. })));
}

/// A command decided on a snapshot of `step`, good for `reaction_ms`.
fn based(id: &str, seq: u64, t: Twist2, step: u64, reaction_ms: u32) -> RobotCommand {
    let mut c = RobotCommand::velocity(rid(id), seq, t);
    c.basis = Some(CommandBasis { step, reaction_ms });
    c
}

#[test]
fn a_command_moves_the_robot_only_while_its_snapshot_is_younger_than_its_reaction_time() {
    let mut w = World::new(tiny());
    let hz = u64::from(tiny().physics.step_hz);
    let id = rid("worker-1");
    // Decided on the current snapshot, good for 100 ms: the robot drives
    // for 100 ms of world time, then stops and the world says why.
    let basis = w.state().step;
    w.apply_command(&based(
        "worker-1",
        1,
        Twist2::new(0.5, 0.0, 0.0),
        basis,
        100,
    ))
    .unwrap();
    let x0 = w.state().robot(&id).unwrap().pose.x;
    steps(&mut w, (hz / 10) as usize);
    let x1 = w.state().robot(&id).unwrap().pose.x;
    assert!(x1 > x0 + 0.03, "it drove on a fresh command: {x0} -> {x1}");
    steps(&mut w, 50);
    let x2 = w.state().robot(&id).unwrap().pose.x;
    assert!(
        x2 - x1 < 0.011,
        "it stopped once the snapshot was 100 ms old: {x1} -> {x2}"
    );
    let ev = events(&mut w);
    assert!(
        ev.iter().any(|e| matches!(
            e,
            EventKind::StaleCommand {
                reaction_ms: 100,
                ..
            }
        )),
        "{ev:?}"
    );
    assert_eq!(w.stale_commands(), 1);
    // A command that arrives already too old does not start the robot; a
    // fresh one does, and one from a world ahead of this one does not.
    let now = w.state().step;
    w.apply_command(&based(
        "worker-1",
        2,
        Twist2::new(0.5, 0.0, 0.0),
        now - hz / 5,
        100,
    ))
    .unwrap();
    steps(&mut w, 5);
    assert_eq!(
        w.state().robot(&id).unwrap().pose.x,
        x2,
        "an old command did not start it"
    );
    let now = w.state().step;
    w.apply_command(&based(
        "worker-1",
        3,
        Twist2::new(0.5, 0.0, 0.0),
        now + 5,
        100,
    ))
    .unwrap();
    steps(&mut w, 5);
    let x3 = w.state().robot(&id).unwrap().pose.x;
    assert!(
        (x3 - x2).abs() < 1e-6,
        "a basis from the future counts as stale: {x2} -> {x3}"
    );
    let now = w.state().step;
    w.apply_command(&based("worker-1", 4, Twist2::new(0.5, 0.0, 0.0), now, 100))
        .unwrap();
    steps(&mut w, 5);
    assert!(w.state().robot(&id).unwrap().pose.x > x3 + 0.01);
    // Without a basis (tools, tests) only the command watchdog applies.
    let mut d = Driver { seq: 10 };
    d.cmd(&mut w, "worker-1", Twist2::new(0.5, 0.0, 0.0));
    let x4 = w.state().robot(&id).unwrap().pose.x;
    steps(&mut w, 50);
    assert!(w.state().robot(&id).unwrap().pose.x > x4 + 0.2);
    assert_eq!(w.stale_commands(), 3);
}

#[test]
fn the_scan_sees_the_wall_behind() {
    let w = World::new(tiny());
    let obs = w.observation(&rid("leader-1")).unwrap();
    assert_eq!(obs.scan.ranges.len(), 64);
    // Ray 0 points backwards (-x): the west wall's face is at x = 0.1.
    assert!(
        (obs.scan.ranges[0] - 1.4).abs() < 0.02,
        "{:?}",
        obs.scan.ranges[0]
    );
    // Ray 48 points left (+y): worker-3 stands at (1.5, 5.5), radius 0.3.
    assert!(
        (obs.scan.ranges[48] - 4.0).abs() < 0.02,
        "{}",
        obs.scan.ranges[48]
    );
    // Ray 56 points 45° back-left: the west wall at x = 0.1, 1.4 / cos 45°.
    assert!(
        (obs.scan.ranges[56] - 1.98).abs() < 0.02,
        "{}",
        obs.scan.ranges[56]
    );
    // Ray 40 points 45° front-left: the rack's face at y = 3.6, 2.4 / cos 45°.
    assert!(
        (obs.scan.ranges[40] - 3.394).abs() < 0.02,
        "{}",
        obs.scan.ranges[40]
    );
    // Ray 16 points right (-y): the south wall face at 0.1, 1.1 m away.
    assert!(
        (obs.scan.ranges[16] - 1.1).abs() < 0.02,
        "{}",
        obs.scan.ranges[16]
    );
    flotilla_protocol::encode(&obs).expect("observation is valid on the wire");
}

fn scripted_run(w: &mut World) -> Vec<Vec<u8>> {
    let ids = [
        "leader-1",
        "worker-1",
        "worker-3",
        "scout-1",
        "specialist-1",
    ];
    let mut lcg: u64 = 42;
    let mut rnd = || {
        lcg = lcg
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((lcg >> 33) as f32 / (1u64 << 31) as f32) * 2.0 - 1.0
    };
    let mut out = Vec::new();
    for step in 0..600u64 {
        if step % 25 == 0 {
            for (k, id) in ids.iter().enumerate() {
                let c = RobotCommand::velocity(
                    rid(id),
                    step * 10 + k as u64,
                    Twist2::new(rnd(), rnd(), rnd()),
                );
                w.apply_command(&c).unwrap();
            }
        }
        w.step();
        out.push(serde_json::to_vec(&w.state()).unwrap());
    }
    out
}

#[test]
fn same_scenario_and_commands_give_bit_identical_states() {
    let a = scripted_run(&mut World::new(tiny()));
    let b = scripted_run(&mut World::new(tiny()));
    assert_eq!(a.len(), b.len());
    for (i, (x, y)) in a.iter().zip(&b).enumerate() {
        assert!(x == y, "states differ at step {i}");
    }
    // And the run did something.
    assert_ne!(a.first(), a.last());
}

#[test]
fn a_snapshot_round_trips() {
    let mut w = World::new(tiny());
    scripted_run(&mut w);
    let st = w.state();
    let bytes = flotilla_protocol::encode(&st).unwrap();
    let back: WorldState = flotilla_protocol::decode(&bytes).unwrap();
    assert_eq!(back, st);
    assert_eq!(serde_json::to_vec(&back).unwrap(), bytes);
}

#[test]
fn the_warehouse_builds_and_steps_without_collisions() {
    let s = sim_world::scenario_file::load(
        &sim_world::scenario_file::shipped_dir().join("warehouse.json"),
    )
    .unwrap();
    let mut w = World::new(s);
    steps(&mut w, 500);
    assert_eq!(w.collisions().total(), 0, "{:?}", w.take_events());
    let objects = w.objects();
    assert!(objects.len() >= 12);
    // Nothing fell through the floor or off its table.
    for o in &objects {
        assert!(o.position.z > 0.0, "{o:?}");
    }
    let cup = objects.iter().find(|o| o.id.as_str() == "cup-red").unwrap();
    assert!(cup.position.z > 0.75, "{cup:?}");
    assert_eq!(cup.near.as_ref().unwrap().as_str(), "table");
}

#[test]
fn a_blocked_robot_slides_along_what_blocks_it() {
    let mut w = World::new(tiny());
    let mut d = Driver::new();
    // worker-1 (3.9, 1.2) drives into worker-2 (5.1, 1.2) until touching.
    d.cmd(&mut w, "worker-1", Twist2::new(1.0, 0.0, 0.0));
    steps(&mut w, 150);
    let a = w.state().robot(&rid("worker-1")).unwrap().pose;
    // Now push diagonally into worker-2: the along-contact part must move it.
    d.cmd(&mut w, "worker-1", Twist2::new(0.5, 0.5, 0.0));
    steps(&mut w, 50);
    let b = w.state().robot(&rid("worker-1")).unwrap().pose;
    assert!(b.y - a.y > 0.1, "did not slide: {a:?} -> {b:?}");
    let other = w.state().robot(&rid("worker-2")).unwrap().pose;
    assert!(
        b.distance(&other) >= 0.599,
        "went through: {b:?} vs {other:?}"
    );
}

#[test]
fn rebuilding_the_physics_keeps_the_state() {
    let mut w = World::new(tiny());
    let mut d = Driver::new();
    d.drive_to(&mut w, "worker-2", 4.7, 2.35);
    d.action(&mut w, "worker-2", Some(GripperCommand::Close), None);
    steps(&mut w, 50);
    let before = w.state();
    w.rebuild_physics();
    let after = w.state();
    assert_eq!(before.robots, after.robots);
    for (a, b) in before.objects.iter().zip(&after.objects) {
        assert_eq!(a.position, b.position, "{}", a.id);
        assert_eq!(a.held_by, b.held_by);
    }
    // And it keeps working: the held cup follows, the robot is blocked by walls.
    d.drive_to(&mut w, "worker-2", 7.0, 2.35);
    let cup = w
        .state()
        .objects
        .iter()
        .find(|o| o.id.as_str() == "cup-1")
        .unwrap()
        .clone();
    assert!(
        (cup.position.x - 7.0).abs() < 0.5 && cup.position.z > 0.6,
        "{cup:?}"
    );
}

/// Turns `id` on the spot to `yaw`.
fn face(w: &mut World, d: &mut Driver, id: &str, yaw: f32) {
    for _ in 0..2000 {
        let r = w.state().robot(&rid(id)).unwrap().clone();
        let e = (yaw - r.pose.yaw + std::f32::consts::PI).rem_euclid(std::f32::consts::TAU)
            - std::f32::consts::PI;
        if e.abs() < 0.01 {
            break;
        }
        d.cmd(w, id, Twist2::new(0.0, 0.0, (3.0 * e).clamp(-1.0, 1.0)));
        w.step();
    }
    d.cmd(w, id, Twist2::ZERO);
}

/// Whether robot `id` could grasp object `o` from where it stands.
fn within_reach(w: &World, id: &str, o: &flotilla_protocol::world::ObjectState) -> bool {
    let r = w.state().robot(&rid(id)).unwrap().clone();
    let spec = tiny().robot(&rid(id)).unwrap().clone();
    flotilla_protocol::reach::can_grasp(
        [r.pose.x, r.pose.y],
        spec.radius,
        spec.reach,
        [o.position.x, o.position.y, o.position.z],
    )
}

fn object(w: &World, id: &str) -> flotilla_protocol::world::ObjectState {
    w.state()
        .objects
        .iter()
        .find(|o| o.id.as_str() == id)
        .unwrap()
        .clone()
}

/// A robot that opens its gripper at the table's location, facing the
/// table, sets the object down on the table's top (not on the floor in
/// front of it, where it would stand between the table and every robot
/// that comes for an object on it), within its reach; a second object
/// set down there lies beside the first, not on it. Table-1: x 8.4-9.6,
/// y 6.7-7.3, 0.75 m high; the location is (9, 6.2) facing north.
#[test]
fn an_object_set_down_at_a_table_lies_on_its_top_within_reach() {
    let mut w = World::new(tiny());
    let mut d = Driver::new();
    let north = std::f32::consts::FRAC_PI_2;
    let mut placed = Vec::new();
    for (id, at, yaw) in [
        ("cup-1", [4.7, 2.35], north),
        ("book-1", [7.6, 4.55], -north),
    ] {
        d.drive_to(&mut w, "worker-2", at[0], at[1]);
        face(&mut w, &mut d, "worker-2", yaw);
        d.action(&mut w, "worker-2", Some(GripperCommand::Close), None);
        steps(&mut w, 5);
        let held = w.state().robot(&rid("worker-2")).unwrap().held.clone();
        assert_eq!(held.as_ref().map(|h| h.as_str()), Some(id));
        d.drive_to(&mut w, "worker-2", 9.0, 6.2);
        face(&mut w, &mut d, "worker-2", north);
        d.action(&mut w, "worker-2", Some(GripperCommand::Open), None);
        steps(&mut w, 200);
        let o = object(&w, id);
        let r = w.state().robot(&rid("worker-2")).unwrap().clone();
        assert!(o.held_by.is_none());
        assert!(
            (o.position.z - 0.75).abs() < 0.1
                && (8.4..9.6).contains(&o.position.x)
                && (6.7..7.3).contains(&o.position.y),
            "{id} is not on the table: {o:?}"
        );
        assert!(
            within_reach(&w, "worker-2", &o),
            "{id} out of reach: {o:?} from {:?}",
            r.pose
        );
        placed.push(o);
        d.drive_to(&mut w, "worker-2", 7.6, 5.0);
    }
    let (cup, book) = (object(&w, "cup-1"), object(&w, "book-1"));
    assert!(
        (cup.position.x - placed[0].position.x).abs() < 0.02
            && (cup.position.y - placed[0].position.y).abs() < 0.02,
        "the cup was moved by the book: {cup:?}"
    );
    assert!(
        (cup.position.x - book.position.x).abs() > 0.14
            || (cup.position.y - book.position.y).abs() > 0.115,
        "the book lies on the cup: {book:?} {cup:?}"
    );
}

/// A robot that opens its gripper facing a rack taller than any gripper
/// reaches (rack-a, 2 m) does not put the object on the rack's top, out
/// of every robot's reach for good (the mission soak, seed 5: a cup
/// "placed at shelf-c" failed every later pick-up): the object comes down
/// in front of the rack's face, where it can be picked up again.
#[test]
fn an_object_released_against_a_tall_rack_stays_within_reach() {
    let mut w = World::new(tiny());
    let mut d = Driver::new();
    d.drive_to(&mut w, "worker-2", 4.7, 2.35);
    d.action(&mut w, "worker-2", Some(GripperCommand::Close), None);
    steps(&mut w, 5);
    assert!(w.state().robot(&rid("worker-2")).unwrap().held.is_some());
    // Face rack-a (south face y = 3.6) from just in front of it.
    d.cmd(&mut w, "worker-2", Twist2::new(0.0, 0.0, 1.0));
    steps(&mut w, 157);
    d.cmd(&mut w, "worker-2", Twist2::ZERO);
    d.drive_to(&mut w, "worker-2", 4.0, 3.27);
    d.action(&mut w, "worker-2", Some(GripperCommand::Open), None);
    steps(&mut w, 200);
    let st = w.state();
    let cup = st
        .objects
        .iter()
        .find(|o| o.id.as_str() == "cup-1")
        .unwrap();
    let r = st.robot(&rid("worker-2")).unwrap();
    assert!(
        cup.held_by.is_none() && cup.position.z < flotilla_protocol::reach::MAX_GRASP_HEIGHT,
        "out of reach: {cup:?}"
    );
    assert!(
        within_reach(&w, "worker-2", cup),
        "{cup:?} from {:?}",
        r.pose
    );
}

//! Every message family: round trip, and rejection of malformed, oversized,
//! wrong-version, unknown-field and out-of-range input.

use flotilla_protocol::command::{CommandBasis, DoorCommand, GripperCommand, RobotCommand};
use flotilla_protocol::event::{Body, CollisionKind, EventKind, WorldEvent};
use flotilla_protocol::geometry::{Point3, Pose2, Quat, Twist2};
use flotilla_protocol::ids::*;
use flotilla_protocol::scenario::{Scenario, ScenarioReply};
use flotilla_protocol::world::*;
use flotilla_protocol::{decode, encode, Message, ProtocolError, PROTOCOL_VERSION};
use serde_json::{json, Value};
use std::fmt::Debug;

fn rid(s: &str) -> RobotId {
    RobotId::new(s).unwrap()
}

fn set(v: &mut Value, pointer: &str, new: Value) {
    *v.pointer_mut(pointer)
        .unwrap_or_else(|| panic!("no {pointer} in the sample")) = new;
}

/// The checks every family must pass. `bad` lists JSON pointers and values
/// that must be refused.
fn check_family<T: Message + PartialEq + Debug>(sample: T, bad: &[(&str, Value)]) {
    let bytes = encode(&sample).expect("sample encodes");
    let back: T = decode(&bytes).expect("sample decodes");
    assert_eq!(back, sample, "{} round trip", T::KIND);

    let big = vec![b' '; T::MAX_BYTES + 1];
    assert!(matches!(
        decode::<T>(&big),
        Err(ProtocolError::TooLarge { .. })
    ));

    let value: Value = serde_json::from_slice(&bytes).unwrap();
    let mut wrong = value.clone();
    set(&mut wrong, "/v", json!(PROTOCOL_VERSION + 1));
    let e = decode::<T>(&serde_json::to_vec(&wrong).unwrap()).unwrap_err();
    assert!(
        matches!(e, ProtocolError::WrongVersion { got: 2, .. }),
        "{e}"
    );

    let mut missing = value.clone();
    missing.as_object_mut().unwrap().remove("v");
    let e = decode::<T>(&serde_json::to_vec(&missing).unwrap()).unwrap_err();
    assert!(matches!(e, ProtocolError::MissingVersion { .. }), "{e}");

    let e = decode::<T>(&bytes[..bytes.len() / 2]).unwrap_err();
    assert!(matches!(e, ProtocolError::Malformed { .. }), "{e}");

    let mut extra = value.clone();
    extra
        .as_object_mut()
        .unwrap()
        .insert("bogus".into(), json!(1));
    let e = decode::<T>(&serde_json::to_vec(&extra).unwrap()).unwrap_err();
    assert!(e.to_string().contains("bogus"), "{e}");

    let mut trailing = bytes.clone();
    trailing.extend_from_slice(b" {}");
    assert!(decode::<T>(&trailing).is_err());

    for (pointer, new) in bad {
        let mut v = value.clone();
        set(&mut v, pointer, new.clone());
        let r = decode::<T>(&serde_json::to_vec(&v).unwrap());
        assert!(r.is_err(), "{} accepted {pointer} = {new}", T::KIND);
    }
}

fn robot_state() -> RobotState {
    RobotState {
        id: rid("worker-1"),
        pose: Pose2::new(1.0, 2.0, 0.5),
        twist: Twist2::new(0.3, 0.0, 0.1),
        gripper: GripperState::Closed,
        held: Some(ObjectId::new("cup-1").unwrap()),
        battery: 0.8,
        charging: false,
        cmd_timed_out: false,
        cmd_seq: 0,
        odometer: 12.5,
    }
}

#[test]
fn robot_command() {
    let cmd = RobotCommand {
        v: PROTOCOL_VERSION,
        robot: rid("worker-1"),
        seq: 7,
        twist: Twist2::new(0.5, 0.0, -0.2),
        gripper: Some(GripperCommand::Close),
        door: Some(DoorCommand {
            door: DoorId::new("door-exit").unwrap(),
            open: true,
        }),
        grip_force_n: Some(30.0),
        basis: Some(CommandBasis {
            step: 1234,
            reaction_ms: 100,
        }),
    };
    check_family(
        cmd,
        &[
            ("/twist/vx", json!(1e9)),
            ("/twist/wz", json!(-500.0)),
            ("/twist/vy", json!(1e39)),
            ("/twist/vx", Value::Null),
            ("/robot", json!("a/b")),
            ("/seq", json!(-1)),
            ("/gripper", json!("squeeze")),
            ("/basis/reaction_ms", json!(0)),
            ("/basis/reaction_ms", json!(60_000)),
            ("/basis/step", json!(-3)),
        ],
    );
}

#[test]
fn robot_command_nan_literal_is_refused() {
    let text = br#"{"v":1,"robot":"w","seq":1,"twist":{"vx":NaN,"vy":0,"wz":0}}"#;
    let e = decode::<RobotCommand>(text).unwrap_err();
    assert!(matches!(e, ProtocolError::Malformed { .. }), "{e}");
    let text = br#"{"v":1,"robot":"w","seq":1,"twist":{"vx":1e400,"vy":0,"wz":0}}"#;
    assert!(decode::<RobotCommand>(text).is_err());
}

#[test]
fn encode_refuses_what_decode_would() {
    let cmd = RobotCommand::velocity(rid("w"), 1, Twist2::new(f32::NAN, 0.0, 0.0));
    assert!(matches!(encode(&cmd), Err(ProtocolError::NotFinite { .. })));
    let cmd = RobotCommand::velocity(rid("w"), 1, Twist2::new(50.0, 0.0, 0.0));
    let e = encode(&cmd).unwrap_err().to_string();
    assert!(e.contains("twist.vx") && e.contains("out of range"), "{e}");
}

#[test]
fn world_state() {
    let st = WorldState {
        v: PROTOCOL_VERSION,
        step: 10,
        sim_time: 0.1,
        robots: vec![robot_state()],
        humans: vec![HumanState {
            id: HumanId::new("human-1").unwrap(),
            pose: Pose2::new(3.0, 4.0, 0.0),
            vx: 1.0,
            vy: 0.0,
            radius: 0.25,
        }],
        objects: vec![ObjectState {
            id: ObjectId::new("cup-1").unwrap(),
            position: Point3 {
                x: 1.0,
                y: 2.0,
                z: 0.7,
            },
            rotation: Quat::default(),
            linvel: Point3::default(),
            angvel: Point3::default(),
            held_by: Some(rid("worker-1")),
        }],
        doors: vec![DoorState {
            id: DoorId::new("door-exit").unwrap(),
            open: false,
        }],
    };
    check_family(
        st,
        &[
            ("/sim_time", json!(-1.0)),
            ("/robots/0/battery", json!(1.5)),
            ("/robots/0/pose/x", json!(1e6)),
            ("/robots/0/twist/vx", json!(1e3)),
            ("/humans/0/radius", json!(-0.1)),
            ("/objects/0/rotation/w", json!(3.0)),
            ("/robots/0/id", json!("")),
        ],
    );
}

#[test]
fn observation() {
    let obs = Observation {
        v: PROTOCOL_VERSION,
        step: 3,
        sim_time: 0.03,
        robot: robot_state(),
        scan: DepthScan {
            angle_min: -std::f32::consts::PI,
            angle_increment: 0.1,
            range_max: 8.0,
            height: 0.3,
            ranges: vec![1.0, 8.0, 2.5],
        },
        reachable_object: None,
        reachable_door: Some(DoorId::new("door-exit").unwrap()),
        camera: Some(flotilla_protocol::world::CameraImage {
            width: 2,
            height: 1,
            hfov: 1.57,
            vfov: 1.05,
            tilt: 0.35,
            mount_height: 0.6,
            range_max: 8.0,
            depth: vec![1.25, 8.0],
            rgb: vec![220, 30, 30, 0, 0, 0],
        }),
    };
    check_family(
        obs,
        &[
            ("/scan/ranges/1", json!(9.0)),
            ("/scan/ranges/0", json!(-1.0)),
            ("/scan/range_max", json!(-8.0)),
            ("/robot/battery", json!(-0.1)),
            ("/camera/depth/0", json!(9.0)),
            ("/camera/depth", json!([1.0])),
            ("/camera/rgb", json!([1, 2, 3])),
            ("/camera/width", json!(200)),
            ("/camera/rgb/0", json!(300)),
        ],
    );
}

#[test]
fn world_event() {
    let ev = WorldEvent {
        v: PROTOCOL_VERSION,
        seq: 0,
        step: 5,
        sim_time: 0.05,
        event: EventKind::Collision {
            robot: rid("worker-1"),
            other: Body::Human(HumanId::new("human-1").unwrap()),
            kind: CollisionKind::RobotHuman,
            force_n: 120.0,
        },
    };
    check_family(
        ev,
        &[
            ("/sim_time", json!(-5.0)),
            ("/event/type", json!("explosion")),
            ("/event/kind", json!("robot_cat")),
        ],
    );
}

#[test]
fn locations_reply() {
    let msg = LocationsReply {
        v: PROTOCOL_VERSION,
        locations: vec![LocationInfo {
            name: LocationName::new("kitchen").unwrap(),
            kind: "room".into(),
            pose: Pose2::new(1.0, 1.0, 0.0),
            aliases: vec!["galley".into()],
        }],
    };
    check_family(
        msg,
        &[
            ("/locations/0/pose/y", json!(-1e7)),
            ("/locations/0/name", json!("a b")),
        ],
    );
}

#[test]
fn objects_reply() {
    let msg = ObjectsReply {
        v: PROTOCOL_VERSION,
        objects: vec![ObjectInfo {
            id: ObjectId::new("cup-1").unwrap(),
            kind: "cup".into(),
            colour: "red".into(),
            mass: 0.3,
            graspable: true,
            position: Point3::default(),
            held_by: None,
            near: Some(LocationName::new("kitchen").unwrap()),
        }],
        doors: vec![DoorState {
            id: DoorId::new("door-exit").unwrap(),
            open: false,
        }],
    };
    // A world that does not list its doors yet still answers.
    let mut old = serde_json::to_value(&msg).unwrap();
    old.as_object_mut().unwrap().remove("doors");
    let back: ObjectsReply = decode(&serde_json::to_vec(&old).unwrap()).unwrap();
    assert!(back.doors.is_empty());
    check_family(
        msg,
        &[
            ("/objects/0/mass", json!(-1.0)),
            ("/objects/0/position/z", json!(1e5)),
            ("/doors/0/id", json!("a door")),
            ("/doors/0/open", json!("yes")),
        ],
    );
}

#[test]
fn world_metrics() {
    let msg = WorldMetrics {
        stale_commands: 2,
        v: PROTOCOL_VERSION,
        step: 100,
        sim_time: 1.0,
        wall_time: 1.01,
        time_ratio: 0.99,
        collisions: CollisionCounts::default(),
        min_human_robot_separation: Some(1.5),
        distance_travelled: [(rid("worker-1"), 3.0)].into_iter().collect(),
        commands_applied: 5,
        commands_rejected: 1,
        command_timeouts: 0,
    };
    check_family(
        msg,
        &[("/wall_time", json!(-1.0)), ("/step", json!("many"))],
    );
}

#[test]
fn error_reply() {
    check_family(ErrorReply::new("no such robot"), &[("/error", json!(5))]);
}

#[test]
fn scenario_reply() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../sim-world/scenarios/tiny.json"
    ))
    .unwrap();
    let scenario = Scenario::from_json(&text).unwrap();
    check_family(
        ScenarioReply::new(scenario),
        &[
            ("/scenario/robots/0/radius", json!(-1.0)),
            ("/scenario/objects/0/mass", json!(0.0)),
            ("/scenario/sensor/rays", json!(0)),
            ("/scenario/battery/dock", json!("nowhere")),
        ],
    );
}

#[test]
fn non_utf8_is_described() {
    let e = decode::<RobotCommand>(b"\xff\xfe\x00").unwrap_err();
    assert!(e.to_string().contains("UTF-8"), "{e}");
}

mod alloc_families {
    use super::*;
    use flotilla_protocol::alloc::*;

    fn spec() -> TaskSpec {
        TaskSpec {
            id: TaskId::new_random(),
            mission: Some(MissionId::new_random()),
            action: Action::PickUp,
            target: Some("cup-1".into()),
            destination: None,
            capability: Capability::ObjectManipulation,
            priority: 7,
            deps: vec![TaskId::new_random()],
            same_robot_as_dep: false,
            limits: Default::default(),
        }
    }

    fn ballot() -> Ballot {
        Ballot {
            round: 3,
            proposer: rid("leader-1"),
        }
    }

    fn assignment(t: &TaskSpec) -> Assignment {
        Assignment {
            task: t.id,
            agent: rid("worker-1"),
            cost: 12.5,
        }
    }

    #[test]
    fn task_announce() {
        let msg = TaskAnnounce {
            v: PROTOCOL_VERSION,
            tasks: vec![spec()],
            done: vec![],
        };
        check_family(
            msg,
            &[
                ("/tasks/0/priority", json!(11)),
                ("/tasks/0/priority", json!(0)),
                ("/tasks/0/capability", json!("flying")),
                ("/tasks/0/action", json!("teleport")),
            ],
        );
    }

    #[test]
    fn bid() {
        let t = spec();
        let msg = Bid {
            v: PROTOCOL_VERSION,
            agent: rid("worker-1"),
            epoch: 42,
            ready: vec![t.id],
            busy: false,
            costs: vec![(t.id, 3.5)],
            holding: Some(flotilla_protocol::ids::ObjectId::new("cup-blue").unwrap()),
        };
        check_family(
            msg,
            &[("/costs/0/1", json!(-1.0)), ("/agent", json!("x/y"))],
        );
    }

    #[test]
    fn proposal_vote_commit_done() {
        let t = spec();
        check_family(
            Proposal {
                v: PROTOCOL_VERSION,
                ballot: ballot(),
                tasks: vec![t.clone()],
                assignments: vec![assignment(&t)],
                unassignable: vec![],
                members: vec![rid("leader-1"), rid("worker-1")],
            },
            &[
                ("/assignments/0/cost", json!(-3.0)),
                ("/ballot/round", json!(-1)),
            ],
        );
        check_family(
            Vote {
                v: PROTOCOL_VERSION,
                ballot: ballot(),
                voter: rid("worker-1"),
                accept: false,
                reason: Some("battery".into()),
                rejected_tasks: vec![t.id],
                promised: Some(ballot()),
            },
            &[("/accept", json!("yes"))],
        );
        check_family(
            Commit {
                v: PROTOCOL_VERSION,
                ballot: ballot(),
                tasks: vec![t.clone()],
                assignments: vec![assignment(&t)],
                unassignable: vec![Unassignable {
                    task: TaskId::new_random(),
                    reason: "no live agent has precision_manipulation".into(),
                }],
                accepted_weight: 7.0,
                live_weight: 9.5,
                fleet_weight: 9.5,
            },
            &[
                ("/accepted_weight", json!(-1.0)),
                ("/live_weight", json!(1e9)),
            ],
        );
        check_family(
            TaskDone {
                v: PROTOCOL_VERSION,
                task: t.id,
                agent: rid("worker-1"),
                ballot: ballot(),
                success: true,
                detail: "arrived".into(),
                handed_back: false,
            },
            &[("/task", json!("not-a-uuid"))],
        );
    }

    #[test]
    fn table_state_estop() {
        let t = spec();
        check_family(
            TaskTable {
                v: PROTOCOL_VERSION,
                agent: rid("worker-1"),
                highest_round: 3,
                tasks: vec![TaskEntry {
                    spec: t,
                    state: TaskState::Assigned {
                        agent: rid("worker-1"),
                        ballot: ballot(),
                    },
                    promised: Some(ballot()),
                }],
            },
            &[
                ("/tasks/0/spec/priority", json!(99)),
                ("/tasks/0/state/state", json!("lost")),
            ],
        );
        check_family(
            AgentState {
                v: PROTOCOL_VERSION,
                id: rid("worker-1"),
                role: Role::Worker,
                epoch: 1,
                seq: 2,
                pose: Pose2::new(1.0, 1.0, 0.0),
                battery: 0.9,
                status: AgentStatus::Executing,
                current_task: Some(TaskId::new_random()),
                ballot: Some(ballot()),
                quorum: true,
                live: vec![rid("worker-1")],
                proposer: Some(rid("leader-1")),
                tasks_done: 4,
                traffic: Some(flotilla_protocol::alloc::TrafficIntent {
                    goal: [3.0, 4.0],
                    since: 12.5,
                    parking: false,
                    pinned: false,
                }),
                blocked: Some(flotilla_protocol::alloc::AgentBlocked {
                    task: TaskId::new_random(),
                    why: "is holding cup-1 under a latched protective stop".into(),
                    unblock: "flotilla release worker-1 --by NAME --reason TEXT".into(),
                }),
                table_digest: Some(0xdead_beef_0123_4567),
            },
            &[
                ("/battery", json!(2.0)),
                ("/traffic/goal/0", json!(1e7)),
                ("/traffic/since", json!(-1.0)),
                ("/blocked/why", json!("x".repeat(600))),
                ("/role", json!("king")),
                ("/pose/x", json!(1e7)),
            ],
        );
        check_family(EStop::new(true, "operator"), &[("/engaged", json!(1))]);
    }
}

//! The camera's tests (`world_mirror::camera`), here because they build
//! their worlds with the simulator.
use flotilla_protocol::geometry::{Point3, Pose2, Quat};
use flotilla_protocol::scenario::Scenario;
use flotilla_protocol::world::ObjectState;
use flotilla_protocol::world::{CameraImage, WorldState};
use world_mirror::camera::*;

fn tiny() -> Scenario {
    crate::scenario_file::load(&crate::scenario_file::shipped_dir().join("tiny.json"))
        .expect("tiny scenario")
}

/// The world's state of `s` with only robot 0, at `pose`, and nothing
/// else in the room but `objects`.
fn alone(s: &Scenario, pose: Pose2, objects: Vec<ObjectState>) -> WorldState {
    let mut w = crate::World::new(s.clone()).state();
    w.robots.truncate(1);
    w.robots[0].pose = pose;
    w.humans.clear();
    w.objects = objects;
    w
}

fn px(img: &CameraImage, c: u32, r: u32) -> (f32, Rgb) {
    let i = (r * img.width + c) as usize;
    (
        img.depth[i],
        [img.rgb[3 * i], img.rgb[3 * i + 1], img.rgb[3 * i + 2]],
    )
}

/// A cleared room: no walls or obstacles, so only what a test puts in.
fn bare(mut s: Scenario) -> Scenario {
    s.walls.clear();
    s.obstacles.clear();
    s.doors.clear();
    s
}

#[test]
fn the_floor_is_seen_at_the_distance_its_ray_meets_it() {
    let s = bare(tiny());
    let cam = Camera::new(&s);
    let img = cam
        .render(&alone(&s, Pose2::new(0.0, 0.0, 0.0), vec![]), 0)
        .unwrap();
    assert_eq!((img.width, img.height), (48, 32));
    // The bottom row looks 20° + 30° − ½ row below the horizontal.
    let el = (60.0f32 / 2.0 - 31.5 * 60.0 / 32.0 - 20.0).to_radians();
    let (d, colour) = px(&img, 24, 31);
    assert_eq!(colour, FLOOR);
    assert!((d - 0.6 / (-el).sin()).abs() < 0.01, "{d}");
    // The top row looks above the horizontal: nothing within range.
    assert_eq!(px(&img, 24, 0), (8.0, NOTHING));
}

#[test]
fn a_red_cup_ahead_is_red_at_its_distance_and_a_person_is_told_apart() {
    let s = bare(tiny());
    let cup = s
        .objects
        .iter()
        .find(|o| o.colour == "red")
        .expect("tiny has a red object")
        .clone();
    let at = |x: f32, y: f32| ObjectState {
        id: cup.id.clone(),
        position: Point3 {
            x,
            y,
            z: cup.size[2] / 2.0,
        },
        rotation: Quat::default(),
        linvel: Point3::default(),
        angvel: Point3::default(),
        held_by: None,
    };
    let cam = Camera::new(&s);
    let mut state = alone(&s, Pose2::new(0.0, 0.0, 0.0), vec![at(1.5, 0.0)]);
    let img = cam.render(&state, 0).unwrap();
    // The centre columns, low rows: the cup's face, 1.5 m − half its
    // depth away (along a ray a little below the horizontal: longer).
    let hits: Vec<(u32, f32)> = (0..32)
        .filter_map(|r| {
            let (d, c) = px(&img, 23, r);
            (c == colour_of("red")).then_some((r, d))
        })
        .collect();
    assert!(!hits.is_empty(), "the cup is seen");
    let near = 1.5 - cup.size[0] / 2.0;
    for (_, d) in &hits {
        assert!(*d >= near - 0.01 && *d < near + 0.5, "{d}");
    }
    // Off to the side: not seen.
    assert!((0..32).all(|r| px(&img, 0, r).1 != colour_of("red")));
    // A person in front of it hides it, in the person's colour.
    let mut person = crate::World::new(tiny()).state().humans;
    if let Some(h) = person.first_mut() {
        h.pose = Pose2::new(1.0, 0.0, 0.0);
        state.humans = vec![h.clone()];
        let img = cam.render(&state, 0).unwrap();
        let (d, c) = px(&img, 23, 16);
        assert_eq!(c, PERSON);
        assert!(d < 1.0, "{d}");
        assert!((0..32).all(|r| px(&img, 23, r).1 != colour_of("red")));
    }
}

#[test]
fn turning_the_robot_turns_the_image() {
    let s = bare(tiny());
    let cam = Camera::new(&s);
    let obj = |x, y| ObjectState {
        id: s.objects[0].id.clone(),
        position: Point3 {
            x,
            y,
            z: s.objects[0].size[2] / 2.0,
        },
        rotation: Quat::default(),
        linvel: Point3::default(),
        angvel: Point3::default(),
        held_by: None,
    };
    let colour = colour_of(&s.objects[0].colour);
    // The object 1.5 m to the left (+y) is out of view facing +x …
    let st = alone(&s, Pose2::new(0.0, 0.0, 0.0), vec![obj(0.0, 1.5)]);
    let img = cam.render(&st, 0).unwrap();
    assert!(!img.rgb.chunks(3).any(|p| p == colour));
    // … and in the middle facing +y.
    let st = alone(
        &s,
        Pose2::new(0.0, 0.0, std::f32::consts::FRAC_PI_2),
        vec![obj(0.0, 1.5)],
    );
    let img = cam.render(&st, 0).unwrap();
    assert!((0..32).any(|r| px(&img, 24, r).1 == colour));
}

/// The policy's scan (from the camera's shapes) agrees with the world's
/// lidar (rapier ray casts): every warehouse robot where it stands.
#[test]
fn the_camera_scan_agrees_with_the_world_lidar() {
    let s = crate::scenario_file::load(&crate::scenario_file::shipped_dir().join("warehouse.json"))
        .expect("warehouse scenario");
    let world = crate::World::new(s.clone());
    let state = world.state();
    let cam = Camera::new(&s);
    let (mut close, mut all) = (0, 0);
    for (i, r) in state.robots.iter().enumerate() {
        let lidar = world.observation(&r.id).expect("observation").scan;
        let mine = cam
            .scan(&state, i, lidar.ranges.len(), lidar.height, lidar.range_max)
            .expect("scan");
        assert_eq!(mine.len(), lidar.ranges.len());
        for (a, b) in mine.iter().zip(&lidar.ranges) {
            all += 1;
            if (a - b).abs() < 0.05 {
                close += 1;
            }
        }
    }
    // The shapes are the same; only rounded corners and the people's
    // capsule ends may differ.
    assert!(close * 100 >= all * 95, "{close} of {all} rays within 5 cm");
}

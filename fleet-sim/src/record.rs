//! Demonstrations for the learned policy (issue 12, §2): while the fleet
//! simulation runs, the scripted expert's every command to a robot that
//! executes a step is kept with what that robot observed at that moment
//! (camera, scan, its own state), the step's instruction in words, and the
//! step's outcome as the world recorded it. One step executed by one robot,
//! from its first command to its Done, is one episode.
//!
//! The run is the deterministic fleet simulation (the real agent cores and
//! guard, the real world, a simulated clock), so a recording replays from
//! its seed. The files (`write`) are described in docs/vla.md: a
//! LeRobot-style folder with `meta/info.json` (the row layout),
//! `meta/episodes.jsonl` (one line per episode) and one little-endian
//! binary file of fixed-size rows per episode under `data/`; [`read`]
//! loads one back (the Python side reads the same layout, `vla/`).

use crate::check::Record;
use flotilla_policy::contract::Frame as PolicyFrame;
use flotilla_policy::contract::STATE_DIM;
use flotilla_protocol::alloc::{Action, TaskSpec};
use flotilla_protocol::command::{GripperCommand, RobotCommand};
use flotilla_protocol::ids::{RobotId, TaskId};
use flotilla_protocol::scenario::Scenario;
use flotilla_protocol::world::{GripperState, RobotState, WorldState};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::io::{BufRead, Write};
use std::path::Path;
use world_mirror::camera::Camera;

/// Layout version of the files [`write`] makes.
pub const FORMAT_VERSION: u32 = 2;

/// One tick of one robot: what it observed, what the expert commanded.
#[derive(Debug, Clone)]
pub struct Frame {
    /// World time of the snapshot the agent acted on.
    pub time: f64,
    /// The robot as that snapshot shows it.
    pub robot: RobotState,
    /// The policy's inputs on that snapshot (`flotilla_policy::contract`:
    /// camera, scan and state as the agent itself would build them).
    pub input: PolicyFrame,
    pub cmd: RobotCommand,
}

/// What a kept frame observed: the snapshot's time, the robot, the
/// policy's inputs.
pub type Observed = (f64, RobotState, PolicyFrame);

/// One step executed by one robot, start to end.
#[derive(Debug, Clone)]
pub struct Episode {
    pub robot: RobotId,
    pub task: TaskId,
    pub spec: TaskSpec,
    /// The step in words, from the scenario's own names and colours.
    pub instruction: String,
    pub frames: Vec<Frame>,
    /// What the executor reported (`None`: it never finished, e.g. the run
    /// ended or the robot was killed).
    pub reported: Option<bool>,
    /// Kept frames whose label is the expert's correction of a command
    /// the learned policy made (DAgger), not a command the expert drove.
    pub relabelled_frames: usize,
    /// What the world's record says: `Some(true)` when it shows the step
    /// done by this robot, `None` for a step the world cannot judge
    /// (look_for, charge).
    pub world: Option<bool>,
}

impl Episode {
    /// A success the world bears out (or, for a step it cannot judge, that
    /// the executor reported).
    pub fn succeeded(&self) -> bool {
        self.reported == Some(true) && self.world != Some(false)
    }
}

pub use flotilla_policy::instruction::instruction;

/// How a command came about ([`Recorder::command`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct How {
    /// The command is the expert's label for a tick that the learned
    /// policy or a perturbation drove (DAgger, label noise), not the
    /// command that was sent.
    pub relabelled: bool,
    /// The robot was in a final approach (no waypoint given).
    pub final_approach: bool,
}

/// Collects episodes while a simulation runs ([`crate::FleetSim::record`]).
#[derive(Debug, Default)]
pub struct Recorder {
    /// Keep one command in `every` (1: all; the control loop runs at 50 Hz).
    every: u32,
    seen: BTreeMap<RobotId, u32>,
    open: BTreeMap<RobotId, Episode>,
    /// The scenario's camera (built at the first command).
    camera: Option<Camera>,
    closed: Vec<Episode>,
}

impl Recorder {
    /// A recorder keeping one command in `every` (at least 1).
    pub fn new(every: u32) -> Recorder {
        Recorder {
            every: every.max(1),
            ..Recorder::default()
        }
    }

    /// `robot`, executing `spec`, was commanded `cmd` (`how`: whether it is
    /// a relabelled command, whether the robot is in a final approach);
    /// `obs` gives what it observed, asked only for a frame that is kept
    /// (a camera render is not free).
    pub fn command(
        &mut self,
        robot: &RobotId,
        spec: &TaskSpec,
        scenario: &Scenario,
        obs: impl FnOnce(&Camera) -> Option<Observed>,
        cmd: &RobotCommand,
        how: How,
    ) {
        let task = spec.id;
        if self.open.get(robot).is_some_and(|e| e.task != task) {
            self.close(robot, None);
        }
        let ep = self.open.entry(robot.clone()).or_insert_with(|| Episode {
            robot: robot.clone(),
            task,
            spec: spec.clone(),
            instruction: instruction(spec, scenario),
            frames: Vec::new(),
            relabelled_frames: 0,
            reported: None,
            world: None,
        });
        let n = self.seen.entry(robot.clone()).or_insert(0);
        // A gripper or door command is never skipped: it is the moment the
        // policy must learn.
        // The final approach (few ticks, and the ones the policy finds
        // hardest) is kept at half the control rate.
        let keep = ep.frames.is_empty()
            || cmd.gripper.is_some()
            || cmd.door.is_some()
            || (*n).is_multiple_of(self.every)
            || (how.final_approach && (*n).is_multiple_of(2));
        *n = n.wrapping_add(1);
        let cam = self.camera.get_or_insert_with(|| Camera::new(scenario));
        if let Some((time, robot, input)) = if keep { obs(cam) } else { None } {
            ep.frames.push(Frame {
                time,
                robot,
                input,
                cmd: cmd.clone(),
            });
            ep.relabelled_frames += usize::from(how.relabelled);
        }
    }

    /// `robot` reported its step done (`success`), or stopped executing it.
    pub fn done(&mut self, robot: &RobotId, task: TaskId, success: bool) {
        if self.open.get(robot).is_some_and(|e| e.task == task) {
            self.close(robot, Some(success));
        }
    }

    fn close(&mut self, robot: &RobotId, reported: Option<bool>) {
        if let Some(mut ep) = self.open.remove(robot) {
            ep.reported = reported;
            self.closed.push(ep);
        }
        self.seen.remove(robot);
    }

    /// Every episode so far (open ones closed as unfinished), each judged
    /// against the world's record.
    pub fn finish(
        &mut self,
        record: &Record,
        world: &WorldState,
        scenario: &Scenario,
    ) -> Vec<Episode> {
        let open: Vec<RobotId> = self.open.keys().cloned().collect();
        for r in open {
            self.close(&r, None);
        }
        let mut out = std::mem::take(&mut self.closed);
        for ep in &mut out {
            ep.world = record.bears_out(&ep.robot, &ep.spec, world, scenario);
        }
        out
    }
}

/// `meta/info.json`: what a row of `data/episode_NNNNNN.bin` holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Info {
    pub format: String,
    pub version: u32,
    /// Commands per second of the recording (the control rate / `every`).
    pub fps: f64,
    pub camera_width: u32,
    pub camera_height: u32,
    pub scan_rays: u32,
    /// Bytes of one row.
    pub row_bytes: u32,
    /// The fields of a row in order: name, little-endian type, count.
    pub fields: Vec<Field>,
    pub episodes: usize,
    pub frames: usize,
}

/// One field of a row.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Field {
    pub name: String,
    /// `f64`, `f32`, `u16`, `u8` or `i8`.
    pub dtype: String,
    pub count: u32,
    pub note: String,
}

/// `meta/episodes.jsonl`: one episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeMeta {
    pub episode_index: usize,
    /// The simulation run (its seed) the episode comes from.
    pub seed: u64,
    pub robot: String,
    pub action: Action,
    pub target: Option<String>,
    pub destination: Option<String>,
    pub instruction: String,
    pub length: usize,
    pub reported: Option<bool>,
    pub world: Option<bool>,
    pub success: bool,
    /// Frames labelled with the expert's correction of the learned
    /// policy's command (recorded with `--policy`: DAgger); 0 for the
    /// expert's own demonstrations.
    #[serde(default)]
    pub relabelled_frames: usize,
}

fn field(name: &str, dtype: &str, count: u32, note: &str) -> Field {
    Field {
        name: name.into(),
        dtype: dtype.into(),
        count,
        note: note.into(),
    }
}

fn size_of(dtype: &str) -> u32 {
    match dtype {
        "f64" => 8,
        "f32" => 4,
        "u16" => 2,
        _ => 1,
    }
}

/// The row layout for a camera of `w × h` and a scan of `rays`.
pub fn layout(w: u32, h: u32, rays: u32) -> Vec<Field> {
    vec![
        field("timestamp", "f64", 1, "simulated seconds"),
        field(
            "state.pose",
            "f32",
            3,
            "x, y (m), yaw (rad) in the world frame",
        ),
        field(
            "state.twist",
            "f32",
            3,
            "vx, vy (m/s), wz (rad/s), body frame",
        ),
        field(
            "state.gripper",
            "u8",
            2,
            "closed (0/1), holding an object (0/1)",
        ),
        field(
            "observation.scan",
            "f32",
            rays,
            "metres per ray, the first straight behind, counter-clockwise (the policy's scan)",
        ),
        field(
            "observation.state",
            "f32",
            STATE_DIM as u32,
            "the policy's state input (docs/policy.md): velocities, gripper, the navigation's waypoint and goal in the robot frame, final approach",
        ),
        field(
            "observation.depth",
            "u16",
            w * h,
            "millimetres, row-major from the top left",
        ),
        field(
            "observation.rgb",
            "u8",
            3 * w * h,
            "red, green, blue per pixel",
        ),
        field(
            "action.twist",
            "f32",
            3,
            "vx, vy (m/s), wz (rad/s) the expert commanded",
        ),
        field("action.gripper", "i8", 1, "-1 none, 0 open, 1 close"),
        field("action.door", "i8", 1, "-1 none, 0 close, 1 open"),
    ]
}

/// Why recorded files could not be written or read.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    #[error("{path}: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
    #[error("{path}: {why}")]
    Bad { path: String, why: String },
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> RecordError + '_ {
    move |source| RecordError::Io {
        path: path.display().to_string(),
        source,
    }
}

/// One row's bytes.
fn row(f: &Frame, w: u32, h: u32, rays: u32, out: &mut Vec<u8>) {
    let r = &f.robot;
    out.extend(f.time.to_le_bytes());
    for x in [
        r.pose.x, r.pose.y, r.pose.yaw, r.twist.vx, r.twist.vy, r.twist.wz,
    ] {
        out.extend(x.to_le_bytes());
    }
    out.push(u8::from(r.gripper == GripperState::Closed));
    out.push(u8::from(r.held.is_some()));
    let inp = &f.input;
    for i in 0..rays as usize {
        let v = inp.scan.get(i).copied().unwrap_or(inp.scan_max);
        out.extend(v.to_le_bytes());
    }
    for x in inp.state {
        out.extend(x.to_le_bytes());
    }
    let n = (w * h) as usize;
    for i in 0..n {
        let d = inp.depth.get(i).copied().unwrap_or(0.0);
        out.extend(((d * 1000.0).round().clamp(0.0, 65535.0) as u16).to_le_bytes());
    }
    for i in 0..3 * n {
        out.push(inp.rgb.get(i).copied().unwrap_or(0));
    }
    let t = &f.cmd.twist;
    for x in [t.vx, t.vy, t.wz] {
        out.extend(x.to_le_bytes());
    }
    let g: i8 = match f.cmd.gripper {
        None => -1,
        Some(GripperCommand::Open) => 0,
        Some(GripperCommand::Close) => 1,
    };
    let d: i8 = match &f.cmd.door {
        None => -1,
        Some(dc) => i8::from(dc.open),
    };
    out.extend([g as u8, d as u8]);
}

/// Running moments of one field, per dimension (`meta/stats.json`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct FieldStats {
    pub count: u64,
    pub mean: Vec<f64>,
    pub std: Vec<f64>,
    pub min: Vec<f64>,
    pub max: Vec<f64>,
    #[serde(skip)]
    sum: Vec<f64>,
    #[serde(skip)]
    sum_sq: Vec<f64>,
}

impl FieldStats {
    fn add(&mut self, xs: impl IntoIterator<Item = f64>) {
        let xs: Vec<f64> = xs.into_iter().collect();
        if self.sum.is_empty() {
            self.sum = vec![0.0; xs.len()];
            self.sum_sq = vec![0.0; xs.len()];
            self.min = vec![f64::INFINITY; xs.len()];
            self.max = vec![f64::NEG_INFINITY; xs.len()];
        }
        for (i, x) in xs.iter().enumerate().take(self.sum.len()) {
            self.sum[i] += x;
            self.sum_sq[i] += x * x;
            self.min[i] = self.min[i].min(*x);
            self.max[i] = self.max[i].max(*x);
        }
        self.count += 1;
    }

    fn finish(&mut self) {
        let n = self.count.max(1) as f64;
        self.mean = self.sum.iter().map(|s| s / n).collect();
        self.std = self
            .sum_sq
            .iter()
            .zip(&self.mean)
            .map(|(q, m)| (q / n - m * m).max(0.0).sqrt())
            .collect();
    }
}

/// `meta/stats.json`: per field, per dimension, over every frame written
/// (the images per channel), as LeRobot keeps them.
fn add_stats(stats: &mut BTreeMap<String, FieldStats>, f: &Frame) {
    let r = &f.robot;
    let t = &f.cmd.twist;
    let n = f.input.depth.len().max(1) as f64;
    let mut rgb = [0.0f64; 3];
    for (i, v) in f.input.rgb.iter().enumerate() {
        rgb[i % 3] += f64::from(*v);
    }
    let wide = |xs: &[f32]| xs.iter().map(|x| f64::from(*x)).collect::<Vec<f64>>();
    let fields: [(&str, Vec<f64>); 7] = [
        ("state.pose", wide(&[r.pose.x, r.pose.y, r.pose.yaw])),
        ("state.twist", wide(&[r.twist.vx, r.twist.vy, r.twist.wz])),
        ("observation.scan", wide(&f.input.scan)),
        ("observation.state", wide(&f.input.state)),
        (
            "observation.depth",
            vec![f.input.depth.iter().map(|d| f64::from(*d)).sum::<f64>() / n],
        ),
        ("observation.rgb", rgb.iter().map(|s| s / n).collect()),
        ("action.twist", wide(&[t.vx, t.vy, t.wz])),
    ];
    for (name, xs) in fields {
        stats.entry(name.into()).or_default().add(xs);
    }
}

/// Writes `value` to `dir/meta/name` whole or not at all (a temporary
/// file renamed over it), so a crash never leaves half a file.
fn save_json(dir: &Path, name: &str, value: &impl Serialize) -> Result<(), RecordError> {
    let path = dir.join("meta").join(name);
    let tmp = dir.join("meta").join(format!("{name}.tmp"));
    let text = serde_json::to_string_pretty(value).map_err(|e| RecordError::Bad {
        path: path.display().to_string(),
        why: e.to_string(),
    })?;
    std::fs::write(&tmp, text).map_err(io(&tmp))?;
    std::fs::rename(&tmp, &path).map_err(io(&path))
}

/// A folder of recorded episodes being written.
pub struct Writer {
    dir: std::path::PathBuf,
    info: Info,
    episodes: std::fs::File,
    stats: BTreeMap<String, FieldStats>,
}

impl Writer {
    /// Starts `dir` (made if missing; it must not hold a recording
    /// already) for a camera of `w × h` and a scan of `rays` at `fps`.
    pub fn create(dir: &Path, w: u32, h: u32, rays: u32, fps: f64) -> Result<Writer, RecordError> {
        let meta = dir.join("meta");
        if meta.join("info.json").exists() {
            return Err(RecordError::Bad {
                path: dir.display().to_string(),
                why: "holds a recording already (choose another folder)".into(),
            });
        }
        std::fs::create_dir_all(&meta).map_err(io(&meta))?;
        let data = dir.join("data");
        std::fs::create_dir_all(&data).map_err(io(&data))?;
        let fields = layout(w, h, rays);
        let row_bytes = fields.iter().map(|f| f.count * size_of(&f.dtype)).sum();
        let path = meta.join("episodes.jsonl");
        let episodes = std::fs::File::create(&path).map_err(io(&path))?;
        let wr = Writer {
            dir: dir.to_path_buf(),
            info: Info {
                format: "flotilla-demonstrations".into(),
                version: FORMAT_VERSION,
                fps,
                camera_width: w,
                camera_height: h,
                scan_rays: rays,
                row_bytes,
                fields,
                episodes: 0,
                frames: 0,
            },
            episodes,
            stats: BTreeMap::new(),
        };
        wr.save_info()?;
        Ok(wr)
    }

    fn save_stats(&mut self) -> Result<(), RecordError> {
        for st in self.stats.values_mut() {
            st.finish();
        }
        save_json(&self.dir, "stats.json", &self.stats)
    }

    fn save_info(&self) -> Result<(), RecordError> {
        save_json(&self.dir, "info.json", &self.info)
    }

    /// Appends one episode of run `seed`; returns its index.
    pub fn episode(&mut self, seed: u64, ep: &Episode) -> Result<usize, RecordError> {
        let index = self.info.episodes;
        let (w, h, rays) = (
            self.info.camera_width,
            self.info.camera_height,
            self.info.scan_rays,
        );
        let mut bytes = Vec::with_capacity(ep.frames.len() * self.info.row_bytes as usize);
        for f in &ep.frames {
            row(f, w, h, rays, &mut bytes);
            add_stats(&mut self.stats, f);
        }
        let path = self.dir.join(format!("data/episode_{index:06}.bin"));
        std::fs::write(&path, &bytes).map_err(io(&path))?;
        let meta = EpisodeMeta {
            episode_index: index,
            seed,
            robot: ep.robot.to_string(),
            action: ep.spec.action,
            target: ep.spec.target.clone(),
            destination: ep.spec.destination.clone(),
            instruction: ep.instruction.clone(),
            length: ep.frames.len(),
            reported: ep.reported,
            world: ep.world,
            success: ep.succeeded(),
            relabelled_frames: ep.relabelled_frames,
        };
        let line = serde_json::to_string(&meta).map_err(|e| RecordError::Bad {
            path: path.display().to_string(),
            why: e.to_string(),
        })?;
        let epath = self.dir.join("meta/episodes.jsonl");
        writeln!(self.episodes, "{line}").map_err(io(&epath))?;
        self.episodes.flush().map_err(io(&epath))?;
        self.info.episodes += 1;
        self.info.frames += ep.frames.len();
        self.save_info()?;
        self.save_stats()?;
        Ok(index)
    }
}

/// One episode read back: its line of `meta/episodes.jsonl` and its rows.
#[derive(Debug, Clone)]
pub struct ReadEpisode {
    pub meta: EpisodeMeta,
    pub rows: Vec<Vec<u8>>,
}

/// Reads a recording's `meta/info.json` and every episode.
pub fn read(dir: &Path) -> Result<(Info, Vec<ReadEpisode>), RecordError> {
    let bad = |p: &Path, why: String| RecordError::Bad {
        path: p.display().to_string(),
        why,
    };
    let ipath = dir.join("meta/info.json");
    let text = std::fs::read_to_string(&ipath).map_err(io(&ipath))?;
    let info: Info = serde_json::from_str(&text).map_err(|e| bad(&ipath, e.to_string()))?;
    if info.version != FORMAT_VERSION {
        return Err(bad(
            &ipath,
            format!(
                "layout version {} (this build reads {FORMAT_VERSION})",
                info.version
            ),
        ));
    }
    let row_bytes = info.row_bytes as usize;
    let epath = dir.join("meta/episodes.jsonl");
    let f = std::fs::File::open(&epath).map_err(io(&epath))?;
    let mut out = Vec::new();
    for line in std::io::BufReader::new(f).lines() {
        let line = line.map_err(io(&epath))?;
        if line.trim().is_empty() {
            continue;
        }
        let meta: EpisodeMeta =
            serde_json::from_str(&line).map_err(|e| bad(&epath, e.to_string()))?;
        let dpath = dir.join(format!("data/episode_{:06}.bin", meta.episode_index));
        let bytes = std::fs::read(&dpath).map_err(io(&dpath))?;
        if row_bytes == 0 || bytes.len() != meta.length * row_bytes {
            return Err(bad(
                &dpath,
                format!(
                    "{} bytes for {} rows of {row_bytes}",
                    bytes.len(),
                    meta.length
                ),
            ));
        }
        let rows = bytes.chunks(row_bytes).map(<[u8]>::to_vec).collect();
        out.push(ReadEpisode { meta, rows });
    }
    Ok((info, out))
}

/// The value of field `name` in `row` (its `count` numbers as f64).
pub fn values(info: &Info, row: &[u8], name: &str) -> Option<Vec<f64>> {
    let mut at = 0usize;
    for f in &info.fields {
        let size = size_of(&f.dtype) as usize;
        let len = size * f.count as usize;
        if f.name == name {
            let bytes = row.get(at..at + len)?;
            return Some(
                bytes
                    .chunks(size)
                    .map(|b| match f.dtype.as_str() {
                        "f64" => f64::from_le_bytes(b.try_into().unwrap_or([0; 8])),
                        "f32" => f32::from_le_bytes(b.try_into().unwrap_or([0; 4])).into(),
                        "u16" => u16::from_le_bytes(b.try_into().unwrap_or([0; 2])).into(),
                        "i8" => f64::from(b[0] as i8),
                        _ => f64::from(b[0]),
                    })
                    .collect(),
            );
        }
        at += len;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fleet;
    use crate::{FleetSim, SimConfig};
    use flotilla_agent::config::FleetConfig;
    use std::time::Duration;

    use crate::testkit::warehouse;

    #[test]
    fn instructions_use_the_scenario_s_words() {
        let s = warehouse();
        let cup = s
            .objects
            .iter()
            .find(|o| o.id.as_str() == "cup-blue")
            .expect("the warehouse has cup-blue");
        let spec: TaskSpec = serde_json::from_value(serde_json::json!({
            "id": "00000000-0000-0000-0000-000000000001",
            "action": "place", "target": "cup-blue", "destination": "table",
            "capability": "object_manipulation", "priority": 5
        }))
        .expect("a place spec");
        assert_eq!(
            instruction(&spec, &s),
            format!("place the {} {} at the table", cup.colour, cup.kind)
        );
    }

    /// A carry recorded on the fleet simulation: a pick-up and a place
    /// episode, both borne out by the world, frames with a camera image,
    /// the grasp command kept, and the files read back row for row.
    #[test]
    fn a_recorded_carry_is_borne_out_and_reads_back() {
        let s = warehouse();
        let f = FleetConfig::load(None).expect("the shipped fleet loads");
        let (s, f) = fleet::scaled(&s, &f, 8).expect("8 agents");
        let mut sim = FleetSim::new(SimConfig::new(s.clone(), f, 3)).expect("a fleet");
        sim.record(2);
        sim.mission_at(
            Duration::from_secs(1),
            "Pick up the blue cup and place it on the table",
        );
        sim.run_until_done(Duration::from_secs(240), Duration::from_secs(2));
        let eps = sim.episodes();
        let pick = eps
            .iter()
            .find(|e| e.spec.action == Action::PickUp)
            .expect("a pick-up episode");
        let place = eps
            .iter()
            .find(|e| e.spec.action == Action::Place)
            .expect("a place episode");
        assert!(
            pick.succeeded() && pick.world == Some(true),
            "{:?}",
            pick.world
        );
        assert!(place.succeeded() && place.world == Some(true));
        assert_eq!(pick.robot, place.robot, "one robot carries the cup");
        assert!(pick
            .frames
            .iter()
            .any(|fr| fr.cmd.gripper == Some(GripperCommand::Close)));
        let pixels = (s.sensor.camera.width * s.sensor.camera.height) as usize;
        assert!(pick.frames.iter().all(|fr| fr.input.rgb.len() == 3 * pixels
            && fr.input.scan.len() == flotilla_policy::contract::SCAN_RAYS));
        // The navigation's guidance is recorded, and the final approach
        // goes without it.
        assert!(pick.frames.iter().any(|fr| fr.input.state[5] == 1.0));
        assert!(pick
            .frames
            .iter()
            .filter(|fr| fr.cmd.gripper == Some(GripperCommand::Close))
            .all(|fr| fr.input.state[11] == 1.0 && fr.input.state[5] == 0.0));
        assert!(pick.frames.len() > 5, "{} frames", pick.frames.len());

        let dir = std::env::temp_dir().join(format!("flotilla-record-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let cam = &s.sensor.camera;
        let mut w = Writer::create(
            &dir,
            cam.width,
            cam.height,
            flotilla_policy::contract::SCAN_RAYS as u32,
            5.0,
        )
        .expect("writer");
        for e in &eps {
            w.episode(3, e).expect("written");
        }
        assert!(
            Writer::create(&dir, 1, 1, 1, 5.0).is_err(),
            "a second recording over the first"
        );
        let (info, back) = read(&dir).expect("read back");
        assert_eq!(back.len(), eps.len());
        assert_eq!(
            info.frames,
            eps.iter().map(|e| e.frames.len()).sum::<usize>()
        );
        // stats.json: every frame counted, the actions' moments as the
        // frames give them.
        let stats: BTreeMap<String, FieldStats> = serde_json::from_str(
            &std::fs::read_to_string(dir.join("meta/stats.json")).expect("stats.json"),
        )
        .expect("stats parse");
        let act = &stats["action.twist"];
        assert_eq!(act.count as usize, info.frames);
        let vx: Vec<f64> = eps
            .iter()
            .flat_map(|e| e.frames.iter().map(|f| f64::from(f.cmd.twist.vx)))
            .collect();
        let mean = vx.iter().sum::<f64>() / vx.len() as f64;
        assert!(
            (act.mean[0] - mean).abs() < 1e-9,
            "{} vs {mean}",
            act.mean[0]
        );
        assert!(act.min[0] <= mean && mean <= act.max[0] && act.std[0] >= 0.0);
        assert_eq!(stats["observation.state"].mean.len(), 12);
        assert_eq!(stats["observation.rgb"].mean.len(), 3);
        let i = eps
            .iter()
            .position(|e| e.spec.action == Action::PickUp)
            .unwrap_or(0);
        let got = &back[i];
        assert_eq!(got.meta.instruction, pick.instruction);
        assert!(got.meta.success);
        let first = &pick.frames[0];
        let pose = values(&info, &got.rows[0], "state.pose").expect("pose field");
        assert!((pose[0] - f64::from(first.robot.pose.x)).abs() < 1e-6);
        let k = pick
            .frames
            .iter()
            .position(|fr| fr.cmd.gripper == Some(GripperCommand::Close))
            .unwrap_or(0);
        assert_eq!(
            values(&info, &got.rows[k], "action.gripper"),
            Some(vec![1.0])
        );
        let depth = values(&info, &got.rows[0], "observation.depth").expect("depth");
        assert_eq!(depth.len(), (cam.width * cam.height) as usize);
        let _ = std::fs::remove_dir_all(&dir);
    }
}

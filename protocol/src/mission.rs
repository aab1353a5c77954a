//! Missions on the wire: the intake request (plain text or JSON), the
//! mission view the gateway answers with, mission lists, progress events,
//! error replies, and the task cancel the gateway sends the agents.

use crate::alloc::{Action, Capability, TaskSpec};
use crate::codec::{Check, Message};
use crate::ids::{MissionId, RobotId, TaskId};
use crate::verdict::{Modification, Principle, Verdict};
use crate::{ProtocolError, PROTOCOL_VERSION};
use serde::{Deserialize, Serialize};
use std::fmt;

/// Longest mission text accepted (bytes of UTF-8).
pub const MAX_MISSION_TEXT: usize = 4096;
/// Largest mission query payload accepted (JSON framing included).
pub const MAX_MISSION_QUERY: usize = 8192;
/// Longest `request_id`.
pub const MAX_REQUEST_ID: usize = 128;
/// Most tasks one mission may expand into.
pub const MAX_MISSION_TASKS: usize = 256;

/// How urgent a mission is: raises its tasks' priority (1–10).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MissionPriority {
    #[default]
    Normal,
    High,
    Urgent,
}

impl MissionPriority {
    /// Added to every task's priority (capped at 10).
    pub fn boost(self) -> u8 {
        match self {
            MissionPriority::Normal => 0,
            MissionPriority::High => 2,
            MissionPriority::Urgent => 4,
        }
    }
}

impl fmt::Display for MissionPriority {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            MissionPriority::Normal => "normal",
            MissionPriority::High => "high",
            MissionPriority::Urgent => "urgent",
        })
    }
}

/// A mission request, the payload of a query on `mission`: either plain
/// UTF-8 text, or a JSON object `{"text": …, "priority": "normal|high|urgent",
/// "request_id": …}` (`"v"` optional; unknown fields refused).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MissionRequest {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub v: Option<u32>,
    pub text: String,
    #[serde(default)]
    pub priority: MissionPriority,
    /// The same id sent twice gives the same mission, not two.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub request_id: Option<String>,
}

/// Why a mission request was refused before its text was read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RequestError {
    #[error("the query carries no payload: send the mission text")]
    NoPayload,
    #[error("the request is {size} bytes, over the {limit}-byte limit")]
    TooLarge { size: usize, limit: usize },
    #[error("the request is not UTF-8 text (byte {at} is invalid)")]
    NotUtf8 { at: usize },
    #[error("the request looks like JSON but is not a valid mission request: {detail}")]
    BadJson { detail: String },
    #[error("the request's \"v\" is {got}; this gateway speaks version {expected}")]
    WrongVersion { got: u32, expected: u32 },
    #[error("the mission text is empty")]
    EmptyText,
    #[error("the mission text is {len} bytes, over the {limit}-byte limit")]
    TextTooLong { len: usize, limit: usize },
    #[error("request_id must be 1–{MAX_REQUEST_ID} printable characters")]
    BadRequestId,
}

impl RequestError {
    /// Its kind, as the error reply names it.
    pub fn kind(&self) -> ErrorKind {
        match self {
            RequestError::NoPayload => ErrorKind::NoPayload,
            RequestError::TooLarge { .. } => ErrorKind::TooLarge,
            RequestError::NotUtf8 { .. } => ErrorKind::NotUtf8,
            RequestError::BadJson { .. } => ErrorKind::BadJson,
            RequestError::WrongVersion { .. } => ErrorKind::WrongVersion,
            RequestError::EmptyText => ErrorKind::Empty,
            RequestError::TextTooLong { .. } => ErrorKind::TooLong,
            RequestError::BadRequestId => ErrorKind::BadRequestId,
        }
    }

    /// How to fix it.
    pub fn hint(&self) -> String {
        match self {
            RequestError::NoPayload | RequestError::EmptyText => {
                "send what the fleet should do, e.g. \"Go to the kitchen\"".into()
            }
            RequestError::TooLarge { .. } | RequestError::TextTooLong { .. } => format!(
                "keep the mission under {MAX_MISSION_TEXT} bytes; split long work into several missions"
            ),
            RequestError::NotUtf8 { .. } => "send the text as UTF-8".into(),
            RequestError::BadJson { .. } => "send plain text, or JSON {\"text\": \"…\", \"priority\": \"normal|high|urgent\", \"request_id\": \"…\"}".into(),
            RequestError::WrongVersion { .. } => format!("set \"v\": {PROTOCOL_VERSION} or leave it out"),
            RequestError::BadRequestId => "use a short id such as a UUID".into(),
        }
    }
}

impl MissionRequest {
    /// Reads a query payload: JSON when it starts with `{`, plain text
    /// otherwise; checks sizes, UTF-8, the schema and the request id.
    pub fn from_payload(bytes: &[u8]) -> Result<MissionRequest, RequestError> {
        if bytes.is_empty() {
            return Err(RequestError::NoPayload);
        }
        if bytes.len() > MAX_MISSION_QUERY {
            return Err(RequestError::TooLarge {
                size: bytes.len(),
                limit: MAX_MISSION_QUERY,
            });
        }
        let text = std::str::from_utf8(bytes).map_err(|e| RequestError::NotUtf8 {
            at: e.valid_up_to(),
        })?;
        let req = if text.trim_start().starts_with('{') {
            let de = &mut serde_json::Deserializer::from_str(text);
            let req: MissionRequest = serde_path_to_error::deserialize(&mut *de).map_err(|e| {
                let path = e.path().to_string();
                RequestError::BadJson {
                    detail: if path.is_empty() || path == "." {
                        e.inner().to_string()
                    } else {
                        format!("at {path}: {}", e.inner())
                    },
                }
            })?;
            de.end().map_err(|e| RequestError::BadJson {
                detail: format!("trailing bytes: {e}"),
            })?;
            if let Some(v) = req.v {
                if v != PROTOCOL_VERSION {
                    return Err(RequestError::WrongVersion {
                        got: v,
                        expected: PROTOCOL_VERSION,
                    });
                }
            }
            req
        } else {
            MissionRequest {
                v: None,
                text: text.to_string(),
                priority: MissionPriority::Normal,
                request_id: None,
            }
        };
        if req.text.trim().is_empty() {
            return Err(RequestError::EmptyText);
        }
        if req.text.len() > MAX_MISSION_TEXT {
            return Err(RequestError::TextTooLong {
                len: req.text.len(),
                limit: MAX_MISSION_TEXT,
            });
        }
        if let Some(id) = &req.request_id {
            if id.is_empty()
                || id.chars().count() > MAX_REQUEST_ID
                || id.chars().any(|c| c.is_control())
            {
                return Err(RequestError::BadRequestId);
            }
        }
        Ok(req)
    }
}

/// Where a mission is in its life.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MissionState {
    /// Accepted and stored; its tasks not yet announced to the fleet.
    Pending,
    /// Announced; waiting for commits.
    Allocating,
    /// At least one task committed, not all finished.
    Executing,
    /// A robot holding the mission's object cannot act (a latched
    /// protective stop, an empty battery): nobody else can go on with the
    /// object until it is unblocked ([`MissionView::blocked`] says how).
    Blocked,
    Completed,
    Failed,
    Cancelled,
}

impl MissionState {
    /// Completed, failed or cancelled: nothing changes any more.
    pub fn is_terminal(self) -> bool {
        matches!(
            self,
            MissionState::Completed | MissionState::Failed | MissionState::Cancelled
        )
    }
}

impl fmt::Display for MissionState {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            MissionState::Pending => "pending",
            MissionState::Allocating => "allocating",
            MissionState::Executing => "executing",
            MissionState::Blocked => "blocked",
            MissionState::Completed => "completed",
            MissionState::Failed => "failed",
            MissionState::Cancelled => "cancelled",
        })
    }
}

/// Where one task of a mission is.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TaskProgress {
    /// Waiting for its dependencies or a commit.
    Pending,
    /// Committed to an agent.
    Assigned,
    Done,
    Failed,
    Cancelled,
}

/// One task of a mission, as the gateway tracks it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MissionTask {
    pub spec: TaskSpec,
    /// The mission words this task came from.
    pub clause: String,
    /// Estimated duration (s): travel at cruise speed plus handling.
    pub estimate_s: f64,
    pub progress: TaskProgress,
    /// The agent it is committed to (the latest commit).
    #[serde(default)]
    pub agent: Option<RobotId>,
    /// How many times it was committed (more than one: reassigned).
    #[serde(default)]
    pub commits: u32,
    /// The ballot of the commit it follows: an older commit, or a stale
    /// table, never moves it back (issue 11, sequence 6).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ballot: Option<crate::alloc::Ballot>,
    /// Why it failed or was cancelled, or the executor's last word.
    #[serde(default)]
    pub detail: Option<String>,
    /// Every time a robot gave it back undone: who and why.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub attempts: Vec<String>,
}

/// The constitutional check's verdict on a mission (docs/constitution.md),
/// typed: `{"verdict": "modify", "violated": ["harm_prevention"], "risk":
/// 0.2, "reason": "…", "modifications": [{"kind": "speed_cap", "mps": 0.5}]}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MissionVerdict {
    pub verdict: Verdict,
    /// Principles the mission breaks as written.
    pub violated: Vec<Principle>,
    /// In [0, 1].
    pub risk: f64,
    /// In plain words.
    pub reason: String,
    /// The changes a "modify" verdict made; the limits among them travel
    /// in every task of the mission ([`crate::alloc::TaskLimits`]).
    #[serde(default)]
    pub modifications: Vec<Modification>,
}

impl MissionVerdict {
    pub(crate) fn check(&self, c: &Check, field: &str) -> Result<(), ProtocolError> {
        c.range(&format!("{field}.risk"), self.risk, 0.0, 1.0)?;
        if self.reason.len() > 4096 || self.violated.len() > 5 || self.modifications.len() > 16 {
            return Err(c.invalid(format!("{field} is over its size limits")));
        }
        for m in &self.modifications {
            m.check()
                .map_err(|why| c.invalid(format!("{field}.modifications: {why}")))?;
        }
        Ok(())
    }
}

/// A mission: what the gateway answers on `mission` and `missions/<id>`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MissionView {
    pub v: u32,
    pub id: MissionId,
    pub text: String,
    pub priority: MissionPriority,
    #[serde(default)]
    pub request_id: Option<String>,
    /// The fleet template it expanded, if any.
    #[serde(default)]
    pub template: Option<String>,
    pub state: MissionState,
    /// Why it failed or was cancelled.
    #[serde(default)]
    pub reason: Option<String>,
    /// The constitutional check's verdict.
    #[serde(default)]
    pub verdict: Option<MissionVerdict>,
    /// Milliseconds since the Unix epoch.
    pub created_ms: u64,
    pub updated_ms: u64,
    pub tasks: Vec<MissionTask>,
    /// While the mission is blocked: the robot, why, and what unblocks it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub blocked: Option<MissionBlock>,
}

/// Why a mission is blocked and the command that unblocks it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MissionBlock {
    pub robot: RobotId,
    pub task: TaskId,
    pub why: String,
    /// E.g. `flotilla release worker-2 --by NAME --reason TEXT`.
    pub unblock: String,
}

impl MissionView {
    /// Tasks finished successfully.
    pub fn done(&self) -> usize {
        self.tasks
            .iter()
            .filter(|t| t.progress == TaskProgress::Done)
            .count()
    }

    /// The task `id`.
    pub fn task(&self, id: TaskId) -> Option<&MissionTask> {
        self.tasks.iter().find(|t| t.spec.id == id)
    }
}

impl Message for MissionView {
    const KIND: &'static str = "MissionView";
    const MAX_BYTES: usize = 1024 * 1024;

    fn validate(&self) -> Result<(), ProtocolError> {
        let c = Check::new(Self::KIND);
        if self.tasks.len() > MAX_MISSION_TASKS {
            return Err(c.invalid(format!(
                "{} tasks, over {MAX_MISSION_TASKS}",
                self.tasks.len()
            )));
        }
        if self.text.len() > MAX_MISSION_TEXT {
            return Err(c.invalid("text too long"));
        }
        for (i, t) in self.tasks.iter().enumerate() {
            t.spec.check(&c, &format!("tasks[{i}].spec"))?;
            c.range(&format!("tasks[{i}].estimate_s"), t.estimate_s, 0.0, 1e7)?;
        }
        if let Some(b) = &self.blocked {
            check_block_text(&c, &b.why, &b.unblock)?;
        }
        if let Some(v) = &self.verdict {
            v.check(&c, "verdict")?;
        }
        Ok(())
    }
}

/// Longest `why` / `unblock` text of a block (bytes).
pub const MAX_BLOCK_TEXT: usize = 512;

/// A block's texts within [`MAX_BLOCK_TEXT`] (an agent's and a mission's).
pub(crate) fn check_block_text(c: &Check, why: &str, unblock: &str) -> Result<(), ProtocolError> {
    if why.len() > MAX_BLOCK_TEXT || unblock.len() > MAX_BLOCK_TEXT {
        return Err(c.invalid("blocked.why or blocked.unblock too long"));
    }
    Ok(())
}

/// One line of a mission list.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MissionSummary {
    pub id: MissionId,
    pub text: String,
    pub state: MissionState,
    pub tasks: usize,
    pub done: usize,
    pub created_ms: u64,
    /// While blocked: the robot, why, and what unblocks it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub blocked: Option<MissionBlock>,
}

/// The answer on `missions/**`: every stored mission, newest first.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MissionList {
    pub v: u32,
    pub missions: Vec<MissionSummary>,
}

impl Message for MissionList {
    const KIND: &'static str = "MissionList";
    const MAX_BYTES: usize = 4 * 1024 * 1024;

    fn validate(&self) -> Result<(), ProtocolError> {
        Ok(())
    }
}

/// What happened to a mission.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MissionEventKind {
    /// Accepted and stored.
    Accepted,
    /// Its tasks were announced to the fleet.
    Announced,
    /// A task was committed to an agent (again, if reassigned).
    TaskAssigned,
    TaskDone,
    TaskFailed,
    /// A task was given back undone by its executor (it will be
    /// proposed again, to another robot).
    TaskHandedBack,
    /// The fleet reported a task nobody live can do.
    TaskUnassignable,
    /// A robot holding the mission's object cannot act.
    Blocked,
    /// The block was lifted (released, recharged) or the task moved on.
    Unblocked,
    /// The mission changed state.
    State,
}

/// A progress event on `missions/<id>/events`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MissionEvent {
    pub v: u32,
    pub mission: MissionId,
    /// Per mission, from 1, without gaps.
    pub seq: u64,
    pub at_ms: u64,
    pub kind: MissionEventKind,
    pub state: MissionState,
    #[serde(default)]
    pub task: Option<TaskId>,
    #[serde(default)]
    pub action: Option<Action>,
    #[serde(default)]
    pub agent: Option<RobotId>,
    pub done: usize,
    pub total: usize,
    /// For people.
    pub message: String,
}

impl Message for MissionEvent {
    const KIND: &'static str = "MissionEvent";
    const MAX_BYTES: usize = 64 * 1024;

    fn validate(&self) -> Result<(), ProtocolError> {
        if self.done > self.total {
            return Err(Check::new(Self::KIND).invalid("done > total"));
        }
        Ok(())
    }
}

/// A candidate the user may mean (clarification replies). The parser
/// builds these and the reply carries them unchanged: one type from the
/// grammar to the wire.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Candidate {
    pub id: String,
    pub description: String,
}

/// Every kind of error reply the gateway sends, one enum from the request
/// check to the wire (`MissionError::error`). On the wire each is its
/// snake_case name; a name this build does not know reads as `Other`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ErrorKind {
    // The request, before its text is read (`RequestError`).
    NoPayload,
    TooLarge,
    NotUtf8,
    BadJson,
    WrongVersion,
    BadRequestId,
    // The text (the mission parser).
    Empty,
    TooLong,
    UnknownWord,
    Ambiguous,
    NotFound,
    Incomplete,
    Unexpected,
    NotGraspable,
    TwoTemplates,
    TooComplex,
    // The constitutional check.
    Refused,
    ClarificationNeeded,
    // The plan against the world.
    Unreachable,
    NothingToDo,
    TooManyTasks,
    // The gateway.
    Busy,
    Internal,
    StoreFailed,
    UnknownMission,
    BadKey,
    /// The client's side: the reply could not be read.
    Transport,
    /// A kind a newer gateway sent that this build does not know.
    #[serde(other)]
    Other,
}

impl ErrorKind {
    /// Every kind but `Other`, for tests and documentation.
    pub const ALL: [ErrorKind; 27] = [
        ErrorKind::NoPayload,
        ErrorKind::TooLarge,
        ErrorKind::NotUtf8,
        ErrorKind::BadJson,
        ErrorKind::WrongVersion,
        ErrorKind::BadRequestId,
        ErrorKind::Empty,
        ErrorKind::TooLong,
        ErrorKind::UnknownWord,
        ErrorKind::Ambiguous,
        ErrorKind::NotFound,
        ErrorKind::Incomplete,
        ErrorKind::Unexpected,
        ErrorKind::NotGraspable,
        ErrorKind::TwoTemplates,
        ErrorKind::TooComplex,
        ErrorKind::Refused,
        ErrorKind::ClarificationNeeded,
        ErrorKind::Unreachable,
        ErrorKind::NothingToDo,
        ErrorKind::TooManyTasks,
        ErrorKind::Busy,
        ErrorKind::Internal,
        ErrorKind::StoreFailed,
        ErrorKind::UnknownMission,
        ErrorKind::BadKey,
        ErrorKind::Transport,
    ];

    /// The wire name ("unknown_word").
    pub fn as_str(self) -> &'static str {
        match self {
            ErrorKind::NoPayload => "no_payload",
            ErrorKind::TooLarge => "too_large",
            ErrorKind::NotUtf8 => "not_utf8",
            ErrorKind::BadJson => "bad_json",
            ErrorKind::WrongVersion => "wrong_version",
            ErrorKind::BadRequestId => "bad_request_id",
            ErrorKind::Empty => "empty",
            ErrorKind::TooLong => "too_long",
            ErrorKind::UnknownWord => "unknown_word",
            ErrorKind::Ambiguous => "ambiguous",
            ErrorKind::NotFound => "not_found",
            ErrorKind::Incomplete => "incomplete",
            ErrorKind::Unexpected => "unexpected",
            ErrorKind::NotGraspable => "not_graspable",
            ErrorKind::TwoTemplates => "two_templates",
            ErrorKind::TooComplex => "too_complex",
            ErrorKind::Refused => "refused",
            ErrorKind::ClarificationNeeded => "clarification_needed",
            ErrorKind::Unreachable => "unreachable",
            ErrorKind::NothingToDo => "nothing_to_do",
            ErrorKind::TooManyTasks => "too_many_tasks",
            ErrorKind::Busy => "busy",
            ErrorKind::Internal => "internal",
            ErrorKind::StoreFailed => "store_failed",
            ErrorKind::UnknownMission => "unknown_mission",
            ErrorKind::BadKey => "bad_key",
            ErrorKind::Transport => "transport",
            ErrorKind::Other => "other",
        }
    }
}

impl std::fmt::Display for ErrorKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl PartialEq<&str> for ErrorKind {
    fn eq(&self, other: &&str) -> bool {
        self.as_str() == *other
    }
}

/// The payload of an error reply: what was wrong and how to fix it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MissionError {
    pub v: u32,
    /// Machine-readable: on the wire a snake_case name ("ambiguous",
    /// "unknown_word", "bad_json", …).
    pub error: ErrorKind,
    pub message: String,
    pub hint: String,
    /// For "ambiguous": who the user may mean.
    #[serde(default)]
    pub candidates: Vec<Candidate>,
    /// For "unknown_word": the closest known words.
    #[serde(default)]
    pub suggestions: Vec<String>,
}

impl MissionError {
    /// An error reply without candidates.
    pub fn new(
        error: ErrorKind,
        message: impl Into<String>,
        hint: impl Into<String>,
    ) -> MissionError {
        MissionError {
            v: PROTOCOL_VERSION,
            error,
            message: message.into(),
            hint: hint.into(),
            candidates: Vec::new(),
            suggestions: Vec::new(),
        }
    }
}

impl Message for MissionError {
    const KIND: &'static str = "MissionError";
    const MAX_BYTES: usize = 64 * 1024;

    fn validate(&self) -> Result<(), ProtocolError> {
        Ok(())
    }
}

/// Cancels tasks (on `alloc/cancel`, gateway → agents): nobody takes them
/// any more; an executor stops, lets go of what it holds, and reports.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskCancel {
    pub v: u32,
    pub tasks: Vec<TaskId>,
    pub reason: String,
}

impl Message for TaskCancel {
    const KIND: &'static str = "TaskCancel";
    const MAX_BYTES: usize = 256 * 1024;

    fn validate(&self) -> Result<(), ProtocolError> {
        if self.tasks.len() > MAX_MISSION_TASKS {
            return Err(Check::new(Self::KIND).invalid("too many tasks"));
        }
        Ok(())
    }
}

/// The capability names, for people (e.g. error hints).
pub fn capability_name(c: Capability) -> String {
    c.to_string()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{decode, encode};

    #[test]
    fn plain_text_and_json_requests_are_read() {
        let r = MissionRequest::from_payload(b"Go to the kitchen").unwrap();
        assert_eq!(r.text, "Go to the kitchen");
        assert_eq!(r.priority, MissionPriority::Normal);
        let r = MissionRequest::from_payload(
            br#"{"text": "Find the book", "priority": "urgent", "request_id": "r-1"}"#,
        )
        .unwrap();
        assert_eq!(r.priority, MissionPriority::Urgent);
        assert_eq!(r.request_id.as_deref(), Some("r-1"));
    }

    #[test]
    fn bad_requests_are_refused_with_reasons() {
        let err = |b: &[u8]| MissionRequest::from_payload(b).unwrap_err().kind();
        assert_eq!(err(b""), "no_payload");
        assert_eq!(err(b"   "), "empty");
        assert_eq!(err(&[0xff, 0xfe, 0x00]), "not_utf8");
        assert_eq!(err(b"{\"text\": "), "bad_json");
        assert_eq!(err(br#"{"text": "go", "colour": 1}"#), "bad_json");
        assert_eq!(
            err(br#"{"text": "go", "priority": "whenever"}"#),
            "bad_json"
        );
        assert_eq!(err(br#"{"text": "go", "v": 9}"#), "wrong_version");
        assert_eq!(
            err(br#"{"text": "go", "request_id": ""}"#),
            "bad_request_id"
        );
        assert_eq!(err(br#"{"text": ""}"#), "empty");
        assert_eq!(err(&vec![b'a'; MAX_MISSION_TEXT + 1]), "too_long");
        assert_eq!(err(&vec![b'a'; MAX_MISSION_QUERY + 1]), "too_large");
        let e = MissionRequest::from_payload(br#"{"text": "go", "colour": 1}"#).unwrap_err();
        assert!(e.to_string().contains("colour"), "{e}");
        assert!(!e.hint().is_empty());
    }

    #[test]
    fn events_and_errors_round_trip() {
        let ev = MissionEvent {
            v: PROTOCOL_VERSION,
            mission: MissionId::new_random(),
            seq: 1,
            at_ms: 5,
            kind: MissionEventKind::Accepted,
            state: MissionState::Pending,
            task: None,
            action: None,
            agent: None,
            done: 0,
            total: 2,
            message: "accepted".into(),
        };
        assert_eq!(decode::<MissionEvent>(&encode(&ev).unwrap()).unwrap(), ev);
        let mut bad = ev.clone();
        bad.done = 3;
        assert!(encode(&bad).is_err());
        let e = MissionError::new(ErrorKind::Ambiguous, "which cup?", "name it");
        assert_eq!(decode::<MissionError>(&encode(&e).unwrap()).unwrap(), e);
        let c = TaskCancel {
            v: PROTOCOL_VERSION,
            tasks: vec![TaskId::new_random()],
            reason: "cancelled".into(),
        };
        assert_eq!(decode::<TaskCancel>(&encode(&c).unwrap()).unwrap(), c);
    }

    #[test]
    fn error_kinds_travel_as_their_snake_case_names() {
        for k in ErrorKind::ALL {
            let wire = serde_json::to_string(&k).unwrap();
            assert_eq!(wire, format!("\"{}\"", k.as_str()));
            assert_eq!(serde_json::from_str::<ErrorKind>(&wire).unwrap(), k);
        }
        let mut names: Vec<&str> = ErrorKind::ALL.iter().map(|k| k.as_str()).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), ErrorKind::ALL.len(), "names are distinct");
        assert_eq!(
            serde_json::from_str::<ErrorKind>("\"a_kind_from_the_future\"").unwrap(),
            ErrorKind::Other
        );
    }
}

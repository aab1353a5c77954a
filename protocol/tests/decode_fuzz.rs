//! Property: `decode` never panics, whatever the bytes.

use flotilla_protocol::command::RobotCommand;
use flotilla_protocol::event::WorldEvent;
use flotilla_protocol::scenario::{Scenario, ScenarioReply};
use flotilla_protocol::world::{Observation, WorldMetrics, WorldState};
use flotilla_protocol::{decode, ProtocolError};
use proptest::prelude::*;

fn all(bytes: &[u8]) {
    let _: Result<RobotCommand, ProtocolError> = decode(bytes);
    let _: Result<WorldState, ProtocolError> = decode(bytes);
    let _: Result<Observation, ProtocolError> = decode(bytes);
    let _: Result<WorldEvent, ProtocolError> = decode(bytes);
    let _: Result<WorldMetrics, ProtocolError> = decode(bytes);
    let _: Result<ScenarioReply, ProtocolError> = decode(bytes);
    if let Ok(text) = std::str::from_utf8(bytes) {
        let _ = Scenario::from_json(text);
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn arbitrary_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..512)) {
        all(&bytes);
    }

    #[test]
    fn json_shaped_text(text in r#"\{"v":[0-9]{1,3},("[a-z]{1,6}":(-?[0-9.e]{1,8}|"[a-z/*]{0,8}"|null|\[\]|\{\}),?){0,6}\}"#) {
        all(text.as_bytes());
    }

    #[test]
    fn mutated_valid_command(pos in 0usize..80, byte in any::<u8>()) {
        let mut good = br#"{"v":1,"robot":"worker-1","seq":3,"twist":{"vx":0.5,"vy":0.0,"wz":0.1}}"#.to_vec();
        let p = pos % good.len();
        good[p] = byte;
        all(&good);
    }
}

//! The robot side's command decoder never panics and agrees with prost's on structure.
#![no_main]

use eda_fri::{decode_command, FriError};
use eda_fri_sim::messages::FriCommandMessage;
use libfuzzer_sys::fuzz_target;
use prost::Message;

fuzz_target!(|bytes: &[u8]| {
    let ours = decode_command(bytes, 7);
    if bytes.is_empty() || bytes.len() > eda_fri::MAX_DATAGRAM {
        assert!(ours.is_err());
        return;
    }
    match (ours, FriCommandMessage::decode(bytes)) {
        (Ok(c), Ok(p)) => {
            let d = p.command_data.as_ref();
            assert_eq!(
                c.joint_torque.as_deref(),
                d.and_then(|d| d.joint_torque.as_ref())
                    .map(|v| &v.value[..])
            );
        }
        (Ok(_), Err(e)) => panic!("eda accepted what prost refuses: {e}"),
        (Err(FriError::Malformed(_)), Ok(_)) => {
            panic!("eda refused as malformed what prost parses")
        }
        (Err(_), _) => {}
    }
});

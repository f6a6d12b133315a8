//! The allocation-free monitoring decoder never panics and agrees with prost's on structure:
//! whatever prost refuses, eda refuses; whatever eda accepts, prost parsed to the same values.
#![no_main]

use eda_fri::{decode_monitoring, FriError};
use eda_fri_sim::messages::FriMonitoringMessage;
use libfuzzer_sys::fuzz_target;
use prost::Message;

fuzz_target!(|bytes: &[u8]| {
    let ours = decode_monitoring(bytes, 7);
    if bytes.is_empty() || bytes.len() > eda_fri::MAX_DATAGRAM {
        assert!(ours.is_err());
        return;
    }
    match (ours, FriMonitoringMessage::decode(bytes)) {
        (Ok(m), Ok(p)) => {
            let d = p.monitor_data.expect("eda accepted monitor data");
            assert_eq!(
                Some(&*m.measured_q),
                d.measured_joint_position.as_ref().map(|v| &v.value[..])
            );
            assert_eq!(m.sequence_counter, p.header.sequence_counter);
            assert!(m.measured_q.iter().all(|x| x.is_finite()));
        }
        (Ok(_), Err(e)) => panic!("eda accepted what prost refuses: {e}"),
        (Err(FriError::Malformed(_)), Ok(_)) => {
            panic!("eda refused as malformed what prost parses")
        }
        (Err(_), _) => {}
    }
});

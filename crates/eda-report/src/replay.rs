//! What the report's 3-D replay draws, as the JSON its script reads: the frames, the table,
//! each phase's start, name and tool, contact per frame, the ink after each phase, the virtual
//! position, and the links' looks ([`crate::visuals`]).

use eda::log::Quantity;
use eda::run::Log;
use eda_task::record::Replay;
use eda_task::RunRecord;

/// Points as JSON with 0.1 mm resolution (the replay's size stays small).
fn points_json<const N: usize>(points: impl Iterator<Item = [f64; N]>) -> String {
    let items: Vec<String> = points
        .map(|p| {
            let c: Vec<String> = p.iter().map(|x| format!("{x:.4}")).collect();
            format!("[{}]", c.join(","))
        })
        .collect();
    format!("[{}]", items.join(","))
}

/// What the replay script draws: the frames, the table, each phase's start, name and tool,
/// contact per frame, and the ink after each phase (at most 3000 points each).
pub(crate) fn replay_json(record: &RunRecord, log: &Log, replay: &Replay) -> String {
    let stride = replay.stride.max(1);
    let frames: Vec<String> = replay
        .frames
        .iter()
        .map(|f| points_json(f.iter().copied()))
        .collect();
    let contact: Vec<&str> = log
        .values(Quantity::Contact)
        .iter()
        .step_by(stride)
        .map(|c| if *c > 0.0 { "1" } else { "0" })
        .collect();
    let phases: Vec<String> = record
        .phases
        .iter()
        .map(|p| {
            let (point, kind, width) = match &p.tool {
                Some((name, tool)) => {
                    let point = replay.names.iter().position(|n| n == name);
                    let (kind, width) = tool.replay_kind();
                    (point, kind, width)
                }
                None => (None, "none", 0.0),
            };
            format!(
                "{{\"name\":{},\"start\":{},\"point\":{},\"kind\":\"{kind}\",\"width\":{width}}}",
                serde_json::to_string(&p.name).unwrap_or_else(|_| "\"?\"".into()),
                p.rows.0 / stride,
                point.map_or("null".into(), |i| i.to_string()),
            )
        })
        .collect();
    let ink: Vec<String> = record
        .ink_after_phase
        .iter()
        .map(|ink| {
            let step = ink.len().div_ceil(3000).max(1);
            points_json(ink.iter().step_by(step).copied())
        })
        .collect();
    // the first position element's virtual position p0 at each frame, when the log has it
    let p0: Vec<Vec<f64>> = eda::log::Axis::ALL
        .iter()
        .map(|&axis| {
            log.values(Quantity::Spatial {
                signal: eda::log::Spatial::VirtualPosition,
                element: 0,
                axis,
            })
        })
        .collect();
    let virtual_ = if p0.iter().all(|c| c.len() == log.rows() && !c.is_empty()) {
        let rows = (0..log.rows())
            .step_by(stride)
            .map(|k| [p0[0][k], p0[1][k], p0[2][k]]);
        points_json(rows)
    } else {
        "null".to_owned()
    };
    let (visuals, rot) = crate::visuals::visuals_json(replay);
    format!(
        "{{\"frames\":[{}],\"tip\":{},\"dt\":{},\"table\":{},\"phases\":[{}],\"contact\":[{}],\"ink\":[{}],\"virtual\":{virtual_},\"visuals\":{visuals},\"rot\":{rot}}}",
        frames.join(","),
        replay.tip,
        record.control_period_s * stride as f64,
        record
            .table_height_m
            .map_or("null".into(), |z| format!("{z}")),
        phases.join(","),
        contact.join(","),
        ink.join(",")
    )
}

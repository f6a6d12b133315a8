//! The typed log layout: names derived from quantities parse back to them; CSV round trips.

use eda::log::{Axis, Log, LogLayout, Quantity, Spatial};

fn all_quantities() -> Vec<Quantity> {
    let mut v = vec![Quantity::Time, Quantity::Phase, Quantity::Contact];
    for i in 0..12 {
        v.extend([
            Quantity::JointPosition(i),
            Quantity::JointVelocity(i),
            Quantity::JointTorque(i),
        ]);
    }
    for element in 0..12 {
        v.push(Quantity::OrientationError { element });
        v.extend((0..12).map(|joint| Quantity::JointReference { element, joint }));
        for signal in [
            Spatial::Position,
            Spatial::VirtualPosition,
            Spatial::Velocity,
            Spatial::VirtualVelocity,
        ] {
            for axis in Axis::ALL {
                v.push(Quantity::Spatial {
                    signal,
                    element,
                    axis,
                });
            }
        }
    }
    v.extend(Axis::ALL.map(Quantity::ContactForce));
    v
}

#[test]
fn every_quantity_name_parses_back_to_it_and_names_are_unique() {
    let all = all_quantities();
    let names: Vec<String> = all.iter().map(Quantity::to_string).collect();
    for (q, name) in all.iter().zip(&names) {
        assert_eq!(Quantity::parse(name), Some(*q), "{name}");
    }
    let mut sorted = names.clone();
    sorted.sort();
    sorted.dedup();
    assert_eq!(sorted.len(), names.len(), "two quantities share a name");
    // the names the paper's logs have always had
    for (name, q) in [
        ("q1_rad", Quantity::JointPosition(0)),
        ("qd7_rad_s", Quantity::JointVelocity(6)),
        ("tau3_nm", Quantity::JointTorque(2)),
        ("fz_n", Quantity::ContactForce(Axis::Z)),
        ("rot_err_rad", Quantity::OrientationError { element: 0 }),
        ("rot_err1_rad", Quantity::OrientationError { element: 1 }),
        (
            "q0_3_rad",
            Quantity::JointReference {
                element: 0,
                joint: 2,
            },
        ),
        (
            "q01_12_rad",
            Quantity::JointReference {
                element: 1,
                joint: 11,
            },
        ),
    ] {
        assert_eq!(Quantity::parse(name), Some(q), "{name}");
    }
    let p0 = |element| Quantity::Spatial {
        signal: Spatial::VirtualPosition,
        element,
        axis: Axis::X,
    };
    assert_eq!(Quantity::parse("p0_x_m"), Some(p0(0)));
    assert_eq!(Quantity::parse("p01_x_m"), Some(p0(1)), "p0 of element 1");
    for unknown in [
        "q0_rad",
        "qd1_rad",
        "p_w_m",
        "p_x_m_s",
        "v_x_m",
        "tau01_nm",
        "x",
        "",
        "q0_0_rad",
        "q00_1_rad",
        "q0__rad",
    ] {
        assert_eq!(Quantity::parse(unknown), None, "{unknown}");
    }
}

#[test]
fn a_log_written_as_csv_reads_back_with_its_quantities() {
    let quantities = [
        Quantity::Time,
        Quantity::JointPosition(0),
        Quantity::ContactForce(Axis::Z),
    ];
    let log = Log {
        layout: LogLayout::from_quantities(&quantities),
        data: vec![0.0, 0.5, 1.25, 0.001, -0.1, 7.0],
    };
    let mut csv = Vec::new();
    log.write_csv(&mut csv).unwrap();
    let text = String::from_utf8(csv).unwrap();
    assert!(text.starts_with("t_s,q1_rad,fz_n\n"), "{text}");
    let back = Log::from_csv_str(&text, "log.csv").unwrap();
    assert_eq!(back, log);
    assert_eq!(back.values(Quantity::ContactForce(Axis::Z)), [1.25, 7.0]);
    assert_eq!(back.layout.joints(), 1);
    // a last row cut short by a killed writer is dropped; a short row inside is an error
    let cut = format!("{text}0.002,-0.");
    assert_eq!(Log::from_csv_str(&cut, "cut.csv").unwrap(), log);
    let inside = text.replacen("0.001,-0.1,7", "0.001,-0.1", 1) + "0.002,1,2\n";
    assert!(Log::from_csv_str(&inside, "bad.csv").is_err());
    // a column eda does not know is kept by name, found by no quantity
    let other = Log::from_csv_str("t_s,battery_v\n0,24.1\n", "other.csv").unwrap();
    assert_eq!(other.layout.names(), ["t_s", "battery_v"]);
    assert_eq!(other.find(Quantity::Time), Some(0));
    assert_eq!(other.layout.joints(), 0);
    // what no eda log holds: a column twice, time that stands still or runs back
    for (text, want) in [
        (
            "t_s,q1_rad,q1_rad\n0,1,2\n",
            "bad.csv:1: column 'q1_rad' appears twice",
        ),
        (
            "t_s,q1_rad\n0,1\n0,2\n",
            "bad.csv:3: t_s = 0 does not follow 0",
        ),
        (
            "t_s,q1_rad\n0.1,1\n0.05,2\n",
            "bad.csv:3: t_s = 0.05 does not follow 0.1",
        ),
        ("t_s,q1_rad\ninf,1\n", "bad.csv:2: t_s = inf"),
    ] {
        let e = Log::from_csv_str(text, "bad.csv").unwrap_err().to_string();
        assert!(e.contains(want), "{text:?}: {e}");
    }
}

/// A log gzip-compressed in place (`eda run --gzip-logs`) reads back as the same text; a
/// truncated one (a copy cut short) is refused with the file named; a plain log reads as
/// before.
#[test]
fn a_gzipped_log_reads_back_as_its_text_and_a_cut_one_is_refused() {
    let dir = std::env::temp_dir().join(format!("eda-gz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let plain = dir.join("log.csv");
    let text: String = std::iter::once("t_s,q1_rad\n".to_owned())
        .chain((0..5000).map(|k| format!("{},{}\n", k as f64 * 1e-3, (k as f64 * 1e-3).sin())))
        .collect();
    std::fs::write(&plain, &text).unwrap();
    assert_eq!(eda::io::read_log(&plain).unwrap(), text);
    let gz = eda::output::gzip_replace(&plain).unwrap();
    assert_eq!(gz, dir.join("log.csv.gz"));
    assert!(!plain.exists(), "the plain log is replaced");
    let size = std::fs::metadata(&gz).unwrap().len() as f64;
    assert!(size < 0.5 * text.len() as f64, "{size} of {}", text.len());
    assert_eq!(eda::io::read_log(&gz).unwrap(), text);
    let log = Log::from_csv_str(&eda::io::read_log(&gz).unwrap(), "log.csv.gz").unwrap();
    assert_eq!(log.rows(), 5000);
    // cut short
    let bytes = std::fs::read(&gz).unwrap();
    let cut = dir.join("cut.csv.gz");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let err = eda::io::read_log(&cut).unwrap_err().to_string();
    assert!(
        err.contains("cut.csv.gz") && err.contains("not a whole gzip file"),
        "{err}"
    );
    // a plain file named .gz
    std::fs::write(&cut, "t_s,q1_rad\n0,0\n").unwrap();
    let err = eda::io::read_log(&cut).unwrap_err().to_string();
    assert!(err.contains("not a whole gzip file"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

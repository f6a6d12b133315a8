//! Another controller's log: the documented columns are read, in their order; anything else is
//! refused with the file and the line.

use eda_calibrate::Measurement;
use eda_sim::TaskSpec;

/// A second of joint damping on the planar two-link arm (joint limits ±3.1 rad).
fn spec() -> TaskSpec {
    let urdf = concat!(env!("CARGO_MANIFEST_DIR"), "/../../models/planar2.urdf");
    TaskSpec::from_toml(
        &format!("name = \"x\"\n[robot]\nmodel = \"{urdf}\"\ninitial_q_rad = [0.0, 0.7]\n[[phases]]\nname = \"p\"\nduration_s = 1.0\njoint_damping = 1.0\n"),
        "x.toml",
    )
    .unwrap()
}

fn read(text: &str) -> Result<Measurement, String> {
    Measurement::from_external_csv(spec(), text, "run.csv")
}

#[test]
fn a_log_within_a_period_of_the_phases_is_read() {
    let m = read("t,q1,q2\n-0.0005,0,3.19\n1.0005,-3.19,0\n").unwrap();
    assert_eq!(m.times, vec![-0.0005, 1.0005]);
}

#[test]
fn the_optional_columns_are_read_in_their_order() {
    let m = read("t,q1,q2\n0,0.1,0.2\n0.015,0.11,0.21\n").unwrap();
    assert_eq!((m.n, m.times.len()), (2, 2));
    assert_eq!(m.q, vec![0.1, 0.2, 0.11, 0.21]);
    assert!(m.tau.is_none() && m.x0.is_none());
    let m = read("t, q1, q2, tau1, tau2, x0_x, x0_y, x0_z, note\n0,0.1,0.2,1,2,0.5,0.0,0.4,7\n0.1,0.1,0.2,3,4,0.5,0.1,0.4,8\n").unwrap();
    assert_eq!(m.tau, Some(vec![1.0, 2.0, 3.0, 4.0]));
    assert_eq!(m.x0, Some(vec![[0.5, 0.0, 0.4], [0.5, 0.1, 0.4]]));
    // the virtual position without torques
    let m = read("t,q1,q2,x0_x,x0_y,x0_z\n0,0,0,1,2,3\n1,0,0,1,2,3\n").unwrap();
    assert!(m.tau.is_none() && m.x0 == Some(vec![[1.0, 2.0, 3.0]; 2]));
}

#[test]
fn bad_logs_are_refused_with_file_and_line() {
    for (text, want) in [
        ("", "run.csv: empty"),
        ("q1,t\n", "run.csv:1: the first column must be `t`"),
        ("t,x\n0,1\n", "run.csv:1: no q1 column"),
        (
            "t,q1,q2,tau1\n0,0,0,1\n",
            "run.csv:1: 1 tau columns for 2 joints",
        ),
        ("t,q1,q2\n0,0,0\n0,0,x\n", "run.csv:3"),
        (
            "t,q1,q2\n0,0,0\n0.1,0,NaN\n",
            "run.csv:3: needs 3 finite values",
        ),
        (
            "t,q1,q2\n0,0,0\n0.1,0\n",
            "run.csv:3: needs 3 finite values",
        ),
        (
            "t,q1,q2\n0,0,0\n0,0,0\n",
            "run.csv:3: time does not increase",
        ),
        ("t,q1,q2\n0,0,0\n", "run.csv: needs at least two samples"),
        (
            "t,q1,q2,x0_x,x0_y,x0_z\n0,0,0,1,2\n",
            "run.csv:2: needs 6 finite values",
        ),
        // joint positions no encoder of this arm reports; joints the arm does not have
        (
            "t,q1,q2\n0,0,0\n0.5,0,3.3\n",
            "run.csv:3: q2 = 3.3 rad lies beyond joint",
        ),
        (
            "t,q1,q2\n0,0,0\n0.5,-1e300,0\n",
            "run.csv:3: q1 = -1e300 rad",
        ),
        (
            "t,q1,q2,q3\n0,0,0,0\n",
            "run.csv: 3 joint columns, but x.toml has 2",
        ),
        // times outside the task's one second of phases (a period of slack either side)
        (
            "t,q1,q2\n-0.5,0,0\n0.5,0,0\n",
            "run.csv: its times run from -0.5 to 0.5 s, and the task's phases from 0 to 1 s",
        ),
        (
            "t,q1,q2\n0,0,0\n1.01,0,0\n",
            "run.csv: its times run from 0 to 1.01 s",
        ),
        (
            "t,q1,q2\n1e9,0,0\n1000000000.5,0,0\n",
            "run.csv: its times run from 1000000000 to",
        ),
    ] {
        let e = read(text).unwrap_err();
        assert!(e.contains(want), "{text:?}: {e}");
    }
}

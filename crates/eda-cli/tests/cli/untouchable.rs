//! No command overwrites its inputs or a file it did not write, and none writes through a
//! link (the reliability issue's classes 1 and 2).

use super::{eda, out_dir};

/// The corpus's good task, named "hold", its phase 0.3 s.
fn hold() -> String {
    super::corpus::GOOD
        .replacen("name = \"t\"", "name = \"hold\"", 1)
        .replacen("duration_s = 1.0", "duration_s = 0.3", 1)
}

/// A folder of its own with the hold task in it.
fn scratch(name: &str) -> (std::path::PathBuf, std::path::PathBuf) {
    let dir = out_dir(name);
    std::fs::create_dir_all(&dir).unwrap();
    let task = dir.join("hold.toml");
    std::fs::write(&task, hold()).unwrap();
    (dir, task)
}

fn s(p: &std::path::Path) -> &str {
    p.to_str().unwrap()
}

/// `eda tune TASK` of two candidates into `out`.
fn tune(task: &std::path::Path, out: &std::path::Path) -> (i32, String, String) {
    let vary = ["--vary", "phases[0].joint_damping=1..2"];
    let objective = ["--objective", "min:hold.tracking_rms_m", "--budget", "2"];
    eda(&[
        &["tune", s(task)][..],
        &vary,
        &objective,
        &["--out", s(out)],
    ]
    .concat())
}

/// Each output that is one of the command's inputs (by path, through a hard link or a
/// symbolic link) is refused with exit 2 before any work, and the input is intact.
#[test]
fn no_command_overwrites_its_inputs() {
    let (dir, task) = scratch("inputs");
    let out = dir.join("out");
    let (code, _, err) = eda(&["run", s(&task), "--out", s(&out), "--report", "none"]);
    assert_eq!(code, 0, "{err}");
    let log = out.join("hold/log.csv");
    let kept = |p: &std::path::Path| std::fs::read(p).unwrap();
    let (task_text, log_text) = (kept(&task), kept(&log));
    let hard = dir.join("hard.csv");
    std::fs::hard_link(&log, &hard).unwrap();
    let soft = dir.join("soft.toml");
    std::os::unix::fs::symlink(&task, &soft).unwrap();
    let calibrate = |o: &std::path::Path, report: Option<&std::path::Path>| {
        let mut args = vec![
            "calibrate",
            "--task",
            s(&task),
            "--log",
            s(&log),
            "-o",
            s(o),
        ];
        args.extend(report.map(|r| ["--report", s(r)]).into_iter().flatten());
        eda(&args)
    };
    let cases = [
        ("-o LOG", calibrate(&log, None)),
        ("-o TASK", calibrate(&task, None)),
        ("-o a link to the task", calibrate(&soft, None)),
        ("-o a hard link to the log", calibrate(&hard, None)),
        ("--report LOG", calibrate(&dir.join("c.toml"), Some(&log))),
        (
            "-o equal to --report",
            calibrate(&dir.join("c.toml"), Some(&dir.join("c.toml"))),
        ),
    ];
    for (what, (code, _, err)) in cases {
        assert_eq!(code, 2, "calibrate {what}: {err}");
        assert!(
            err.contains("one of this command's inputs") || err.contains("the same file as -o"),
            "calibrate {what}: {err}"
        );
    }
    assert!(!dir.join("c.toml").exists());
    // tune into the task's folder when the task is named best.toml
    let best = dir.join("best.toml");
    std::fs::write(&best, hold()).unwrap();
    let (code, _, err) = tune(&best, &dir);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("best.toml") && err.contains("inputs"), "{err}");
    assert_eq!(kept(&best), hold().as_bytes());
    // learn through a hard link, and -o equal to --rollout
    let demo = dir.join("demo.csv");
    std::fs::write(&demo, "t,x,y\n0,0,0\n0.5,1,2\n1,2,2\n1.5,3,1\n2,3,0\n").unwrap();
    let demo_link = dir.join("demo-link.json");
    std::fs::hard_link(&demo, &demo_link).unwrap();
    let (code, _, err) = eda(&["learn", s(&demo), "-o", s(&demo_link)]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("the same file as"), "{err}");
    let both = dir.join("both.out");
    let (code, _, err) = eda(&["learn", s(&demo), "-o", s(&both), "--rollout", s(&both)]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("the same file as -o"), "{err}");
    assert!(!both.exists());
    assert_eq!((kept(&task), kept(&log)), (task_text, log_text));
}

/// A run folder that eda did not make is used only when empty: a user's `log.csv`,
/// `approach.csv` or `record.json` there is refused (exit 2, kept). A run folder that is a
/// link is refused. In eda's own folder, a run replaces its files, and links in their place
/// are replaced, not followed: the files they point to are intact.
#[test]
fn runs_write_only_into_their_own_folders_and_never_through_a_link() {
    let (dir, task) = scratch("links");
    let out = dir.join("out");
    let theirs = out.join("hold");
    std::fs::create_dir_all(&theirs).unwrap();
    for f in ["log.csv", "approach.csv", "record.json"] {
        std::fs::write(theirs.join(f), "mine\n").unwrap();
    }
    let (code, _, err) = eda(&["run", s(&task), "--out", s(&out)]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("holds files eda did not write"), "{err}");
    for f in ["log.csv", "approach.csv", "record.json"] {
        assert_eq!(std::fs::read_to_string(theirs.join(f)).unwrap(), "mine\n");
    }
    // a run folder that is a link to another folder
    let elsewhere = dir.join("elsewhere");
    std::fs::create_dir_all(&elsewhere).unwrap();
    let linked = dir.join("linked");
    std::fs::create_dir_all(&linked).unwrap();
    std::os::unix::fs::symlink(&elsewhere, linked.join("hold")).unwrap();
    let (code, _, err) = eda(&["run", s(&task), "--out", s(&linked)]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("symbolic link"), "{err}");
    assert_eq!(std::fs::read_dir(&elsewhere).unwrap().count(), 0);
    // eda's own folder: links where its files go are replaced, their targets kept
    let own = dir.join("own");
    let (code, _, err) = eda(&["run", s(&task), "--out", s(&own)]);
    assert_eq!(code, 0, "{err}");
    let folder = own.join("hold");
    assert!(folder.join(eda_task::run_dir::MARKER).is_file());
    let figures: Vec<_> = std::fs::read_dir(&folder)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".svg"))
        .collect();
    assert!(!figures.is_empty());
    let mut targets = Vec::new();
    for name in ["report.html", "record.json", "log.csv", figures[0].as_str()] {
        let target = elsewhere.join(format!("{name}.kept"));
        std::fs::write(&target, "kept\n").unwrap();
        std::fs::remove_file(folder.join(name)).unwrap();
        std::os::unix::fs::symlink(&target, folder.join(name)).unwrap();
        targets.push((name.to_owned(), target));
    }
    let (code, _, err) = eda(&["run", s(&task), "--out", s(&own)]);
    assert_eq!(code, 0, "{err}");
    // a task without submovements: its velocity figure does not speak of them
    let velocity = std::fs::read_to_string(folder.join("velocity.svg")).unwrap();
    assert!(velocity.contains("Tool velocity") && !velocity.contains("shaded"));
    for (name, target) in &targets {
        assert_eq!(std::fs::read_to_string(target).unwrap(), "kept\n", "{name}");
        let meta = std::fs::symlink_metadata(folder.join(name)).unwrap();
        assert!(meta.is_file(), "{name} is the run's own file again");
    }
    // tune's and sim-robot's outputs through links: the targets are kept
    let tune_out = dir.join("tune");
    std::fs::create_dir_all(&tune_out).unwrap();
    let target = elsewhere.join("evaluations.kept");
    std::fs::write(&target, "kept\n").unwrap();
    std::os::unix::fs::symlink(&target, tune_out.join("evaluations.csv")).unwrap();
    let (code, _, err) = tune(&task, &tune_out);
    assert_eq!(code, 0, "{err}");
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "kept\n");
    assert!(std::fs::symlink_metadata(tune_out.join("evaluations.csv"))
        .unwrap()
        .is_file());
}

/// Output that cannot be written (a full disk: `/dev/full`) is an error, exit 1 naming it,
/// never a panic.
#[test]
fn a_full_disk_is_an_error_not_a_panic() {
    let Ok(full) = std::fs::OpenOptions::new().write(true).open("/dev/full") else {
        eprintln!("NOTICE: no /dev/full here; the full-disk check is skipped");
        return;
    };
    for args in [&["model", "--json"][..], &["metrics"][..]] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_eda"))
            .args(args)
            .stdout(full.try_clone().unwrap())
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.contains("cannot write to standard output") && !err.contains("panicked"),
            "{err}"
        );
    }
}

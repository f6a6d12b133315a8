//! `eda tune`: a drawing tuned to its ink and force bounds, and the tuning page.

use super::{dom_in_a_browser, eda, out_dir, tasks_dir};

/// `eda tune` re-tunes the paper's drawing for "ink within 5 mm of the demonstration, contact
/// force within 3–15 N" (the paper's K_p = 400 N/m draws 11.9 mm off): the best task file it
/// writes meets both when run; the page shows the trade-off; bad arguments are refused.
#[test]
fn tune_finds_a_drawing_that_meets_its_ink_and_force_bounds() {
    let out = out_dir("tune");
    let task = tasks_dir().join("task3_draw_erase.toml");
    let tune = out.join("sweep");
    let (code, stdout, err) = eda(&[
        "tune",
        task.to_str().unwrap(),
        "--vary",
        "phases[draw].position[0].stiffness=600..3000:log",
        "--vary",
        "phases[draw].position[0].trajectory[0].centre_m[2]=0.132..0.149",
        "--objective",
        "phases[draw].position[0].stiffness",
        "--constraint",
        "draw.ink_to_demo_mean_mm<=5",
        "--constraint",
        "draw.contact_force_mean_n=3..15",
        "--method",
        "random",
        "--budget",
        "24",
        "--seed",
        "3",
        "--out",
        tune.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("feasible"), "{stdout}");
    let best = tune.join("best.toml");
    // best.toml is the source file with the two varied keys changed: its comments and keys
    // as they were (the demonstration's path made absolute), its checks the constraints
    let (source, text) = (
        std::fs::read_to_string(&task).unwrap(),
        std::fs::read_to_string(&best).unwrap(),
    );
    assert!(text.starts_with("# Written by eda tune from"), "{text}");
    // the lines before the checks (the source's comment on them is part of its checks' block)
    let body = |t: &str, skip: usize| -> Vec<String> {
        let lines: Vec<&str> = t.lines().skip(skip).collect();
        let end = lines
            .iter()
            .position(|l| l.starts_with("[[checks]]") || l.starts_with("# What the paper shows"))
            .unwrap_or(lines.len());
        lines[..end]
            .iter()
            .map(|l| l.trim_end().to_owned())
            .filter(|l| !l.is_empty())
            .collect()
    };
    let (before, after) = (body(&source, 0), body(&text, 2));
    assert_eq!(before.len(), after.len(), "the same lines:\n{text}");
    for (a, b) in before.iter().zip(&after) {
        if a != b {
            assert!(
                a.starts_with("stiffness = 400.0") || a.contains("GShape_1.csv"),
                "only the varied keys and the path change: {a:?} became {b:?}"
            );
        }
    }
    let demo = tasks_dir().join("../data/lasa/GShape_1.csv");
    assert!(
        text.contains(&format!(
            "demo = \"{}\"",
            std::path::absolute(&demo).unwrap().display()
        )),
        "{text}"
    );
    assert!(
        text.contains("metric = \"ink_to_demo_mean_mm\"") && text.contains("max = 5.0"),
        "{text}"
    );
    // every metric of every candidate in evaluations.csv, beside the varied keys
    let csv = std::fs::read_to_string(tune.join("evaluations.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    for column in [
        "draw.ink_to_demo_mean_mm",
        "erase.ink_erased_fraction",
        "draw.tracking_rms_m",
    ] {
        assert!(header.contains(column), "{column} in {header}");
    }
    let (code, _, err) = eda(&[
        "run",
        best.to_str().unwrap(),
        "--report",
        "none",
        "--out",
        out.join("best").to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let metrics: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("best/task3-draw-erase/metrics.json")).unwrap(),
    )
    .unwrap();
    let draw = &metrics["phases"][0]["metrics"];
    let (ink, force) = (
        draw["ink_to_demo_mean_mm"].as_f64().unwrap(),
        draw["contact_force_mean_n"].as_f64().unwrap(),
    );
    eprintln!(
        "re-tuned drawing: ink {ink:.2} mm from the demonstration, contact force {force:.2} N"
    );
    assert!(
        ink <= 5.0 && (3.0..=15.0).contains(&force),
        "{ink} mm, {force} N"
    );
    let page = std::fs::read_to_string(tune.join("tune.html")).unwrap();
    assert!(page.matches("<svg").count() >= 4, "figures on the page");
    // axes by short labels with units, the bounds drawn, every point a link to its row
    for label in [
        "draw: stiffness (N/m)",
        "draw: centre_m[2] (m)",
        "(bounds in red)",
    ] {
        assert!(page.contains(label), "{label} on the page");
    }
    for i in 0..24 {
        assert!(
            page.contains(&format!("<tr id=\"c{i}\"")),
            "candidate {i}'s row"
        );
        assert!(
            page.contains(&format!("href=\"#c{i}\"")),
            "a link to candidate {i}"
        );
    }
    tune_page_in_a_browser(&out, &tune.join("tune.html"));
}

/// The one-line question: the lowest drawing stiffness whose ink stays within 8 mm.
#[test]
fn tune_finds_the_lowest_stiffness_that_meets_a_bound() {
    let task = tasks_dir().join("task3_draw_erase.toml");
    let lowest = out_dir("tune-lowest");
    let (code, stdout, err) = eda(&[
        "tune",
        task.to_str().unwrap(),
        "--lowest",
        "phases[draw].position[0].stiffness=300..2000:log",
        "--constraint",
        "draw.ink_to_demo_mean_mm<=8",
        "--budget",
        "10",
        "--out",
        lowest.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        stdout.contains("best phases[draw].position[0].stiffness"),
        "{stdout}"
    );
    assert!(lowest.join("best.toml").exists());
}

/// CMA-ES: two generations of six on the drawing stiffness and the plane's height; what it
/// cannot honour is refused.
#[test]
fn tune_evolves_by_generations_and_refuses_what_it_cannot_honour() {
    let task = tasks_dir().join("task3_draw_erase.toml");
    let evolved = out_dir("tune-cmaes");
    let cmaes = |extra: &[&str]| {
        let mut args = vec![
            "tune",
            task.to_str().unwrap(),
            "--vary",
            "phases[draw].position[0].stiffness=600..3000:log",
            "--vary",
            "phases[draw].position[0].trajectory[0].centre_m[2]=0.132..0.149",
            "--objective",
            "draw.ink_to_demo_mean_mm",
            "--constraint",
            "draw.contact_force_mean_n=3..15",
            "--method",
            "cmaes",
            "--out",
            evolved.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        eda(&args)
    };
    let (code, stdout, err) = cmaes(&["--budget", "12"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        stdout.contains("12 candidates (cmaes seed 1, budget 12: 2 generations"),
        "{stdout}"
    );
    assert!(evolved.join("best.toml").exists());
    for bad in [
        vec!["--budget", "12", "--shard", "0/2"],
        vec!["--budget", "11"],
        vec!["--budget", "12", "--objective", "draw.tracking_rms_m"],
    ] {
        let (code, _, err) = cmaes(&bad);
        assert_eq!(code, 2, "{bad:?}: {err}");
    }
}

/// Keys, ranges and flags that a sweep could not honour are refused with exit 2.
#[test]
fn tune_refuses_bad_keys_ranges_and_flags_it_would_ignore() {
    let task = tasks_dir().join("task3_draw_erase.toml");
    for bad in [
        vec![
            "tune",
            task.to_str().unwrap(),
            "--vary",
            "phases[nope].duration_s=1..2",
            "--objective",
            "draw.tracking_rms_m",
        ],
        vec![
            "tune",
            task.to_str().unwrap(),
            "--vary",
            "phases[0].duration_s=3..1",
            "--objective",
            "draw.tracking_rms_m",
        ],
        vec![
            "tune",
            task.to_str().unwrap(),
            "--vary",
            "phases[0].duration_s=5..6",
        ],
        vec![
            "tune",
            task.to_str().unwrap(),
            "--lowest",
            "phases[0].duration_s=5..6",
        ],
        // flags that would be ignored are refused: a seed for a grid, a method or a seed for
        // the bisection, a budget for a merge
        vec![
            "tune",
            task.to_str().unwrap(),
            "--vary",
            "phases[0].duration_s=5..6",
            "--objective",
            "draw.tracking_rms_m",
            "--seed",
            "3",
        ],
        vec![
            "tune",
            task.to_str().unwrap(),
            "--lowest",
            "phases[0].duration_s=5..6",
            "--constraint",
            "draw.tracking_rms_m<=1",
            "--method",
            "random",
        ],
        vec!["tune", "--merge", "/nonexistent", "--budget", "5"],
    ] {
        let (code, _, err) = eda(&bad);
        assert_eq!(code, 2, "{bad:?}: {err}");
    }
}

/// tune.html in headless Chromium: it parses, and its figures are there with their dots.
fn tune_page_in_a_browser(out: &std::path::Path, page: &std::path::Path) {
    let Some(dom) = dom_in_a_browser(out, page) else {
        return;
    };
    assert!(
        dom.matches("<svg").count() >= 4,
        "{}",
        &dom[..dom.len().min(300)]
    );
    assert!(dom.matches("<circle").count() >= 24, "the candidates' dots");
}

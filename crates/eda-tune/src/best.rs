//! `best.toml`: the best candidate as a task file that reads like its source. The source
//! file's text is edited as a document (`toml_edit`): only the varied keys change, file paths
//! become absolute (so it runs from anywhere), `robot.calibration` names the calibration file
//! tuned on, and `[[checks]]` become the tuning's constraints; every comment and the order of
//! the keys stay. The edit is checked: read back, it must be the same task as the candidate;
//! otherwise (or without a source text) the file is the candidate's task written in full.

use std::path::Path;

use eda_sim::TaskSpec;

use crate::evaluate::Problem;
use crate::space::Constraint;

/// The constraints on phase metrics as a task's checks.
fn checks(spec: &TaskSpec, constraints: &[Constraint]) -> Vec<eda_task::schema::CheckSpec> {
    constraints
        .iter()
        .filter_map(|c| {
            let (phase, metric) = c.metric.0.split_once('.')?;
            spec.phases
                .iter()
                .any(|p| p.name == phase)
                .then(|| eda_task::schema::CheckSpec {
                    claim: format!("eda tune's constraint on {}", c.metric.0),
                    phase: phase.to_owned(),
                    metric: metric.to_owned(),
                    min: c.min,
                    max: c.max,
                })
        })
        .collect()
}

fn absolute(path: &str, dir: &Path) -> String {
    std::path::absolute(dir.join(path))
        .map_or_else(|_| path.to_owned(), |a| a.display().to_string())
}

/// A task file of `spec` written in full (every default expanded), its file paths absolute
/// and its `[[checks]]` the tuning's constraints on phase metrics (the original file's claims
/// were for its own values).
pub fn expanded(spec: &TaskSpec, constraints: &[Constraint]) -> std::io::Result<String> {
    let mut spec = spec.clone();
    spec.checks = checks(&spec, constraints);
    let dir = spec.base_dir.clone();
    if spec.robot.model != "iiwa14" {
        spec.robot.model = absolute(&spec.robot.model, &dir);
    }
    for phase in &mut spec.phases {
        for p in &mut phase.position {
            for t in &mut p.trajectory {
                match t {
                    eda_task::schema::TermSpec::Dmp(d) => d.demo = absolute(&d.demo, &dir),
                    eda_task::schema::TermSpec::Sampled { file, .. } => {
                        *file = absolute(file, &dir);
                    }
                    _ => {}
                }
            }
        }
    }
    let body = toml::to_string(&spec).map_err(std::io::Error::other)?;
    Ok(format!(
        "# Written by eda tune from {} (every key written out, file paths made absolute).\n{body}",
        spec.origin
    ))
}

/// The best candidate's task file (`values` its varied keys): the source text edited when
/// `problem.source` holds it and the edit reads back as the same task, else [`expanded`].
pub fn best_file(problem: &Problem, values: &[f64]) -> std::io::Result<String> {
    let spec = problem.spec(values).map_err(std::io::Error::other)?;
    let full = expanded(&spec, &problem.constraints)?;
    let Some(source) = &problem.source else {
        return Ok(full);
    };
    match edited(source, problem, values, &spec) {
        Ok(text) if same_task(&text, &full, &spec) => Ok(text),
        _ => Ok(full),
    }
}

/// The source text with the varied keys, paths, calibration and checks edited.
fn edited(
    source: &str,
    problem: &Problem,
    values: &[f64],
    spec: &TaskSpec,
) -> Result<String, String> {
    let mut doc: toml_edit::DocumentMut = source.parse().map_err(|e| format!("{e}"))?;
    for (v, x) in problem.vary.iter().zip(values) {
        v.key.set_in(&mut doc, *x).map_err(|e| e.to_string())?;
    }
    let dir = spec.base_dir.clone();
    let root = doc.as_table_mut();
    if let Some(robot) = root.get_mut("robot").and_then(|r| r.as_table_like_mut()) {
        relocate(robot, "model", &dir, |m| m != "iiwa14");
    }
    if let Some(c) = &spec.robot.calibration {
        let robot = root
            .entry("robot")
            .or_insert(toml_edit::table())
            .as_table_like_mut()
            .ok_or("robot is not a table")?;
        robot.insert("calibration", toml_edit::value(absolute(c, &dir)));
    }
    if let Some(phases) = root
        .get_mut("phases")
        .and_then(|p| p.as_array_of_tables_mut())
    {
        for phase in phases.iter_mut() {
            if let Some(pos) = phase
                .get_mut("position")
                .and_then(|p| p.as_array_of_tables_mut())
            {
                for p in pos.iter_mut() {
                    relocate_terms(p.get_mut("trajectory"), &dir);
                }
            }
        }
    }
    root.remove("checks");
    let mut tables = toml_edit::ArrayOfTables::new();
    for c in checks(spec, &problem.constraints) {
        let mut t = toml_edit::Table::new();
        t.insert("claim", toml_edit::value(c.claim));
        t.insert("phase", toml_edit::value(c.phase));
        t.insert("metric", toml_edit::value(c.metric));
        if let Some(x) = c.min {
            t.insert("min", toml_edit::value(x));
        }
        if let Some(x) = c.max {
            t.insert("max", toml_edit::value(x));
        }
        tables.push(t);
    }
    if !tables.is_empty() {
        root.insert("checks", toml_edit::Item::ArrayOfTables(tables));
    }
    let keys: Vec<String> = problem.vary.iter().map(|v| v.key.to_string()).collect();
    Ok(format!(
        "# Written by eda tune from {}: the best candidate's {};\n# file paths made absolute, [[checks]] the tuning's constraints, everything else as in the source.\n{doc}",
        spec.origin,
        keys.join(", ")
    ))
}

/// The string at `key` of `table` made absolute against `dir` when `applies` to it, its
/// comments kept.
fn relocate(
    table: &mut dyn toml_edit::TableLike,
    key: &str,
    dir: &Path,
    applies: fn(&str) -> bool,
) {
    if let Some(v) = table.get_mut(key).and_then(|i| i.as_value_mut()) {
        if let Some(s) = v.as_str().filter(|s| applies(s)).map(str::to_owned) {
            crate::keypath::replace_kept(v, toml_edit::Value::from(absolute(&s, dir)));
        }
    }
}

/// A trajectory's terms (an inline array of inline tables, or an array of tables) with their
/// `demo` and `file` paths made absolute.
fn relocate_terms(item: Option<&mut toml_edit::Item>, dir: &Path) {
    let keep = |_: &str| true;
    match item {
        Some(toml_edit::Item::ArrayOfTables(a)) => {
            for t in a.iter_mut() {
                relocate(t, "demo", dir, keep);
                relocate(t, "file", dir, keep);
            }
        }
        Some(toml_edit::Item::Value(toml_edit::Value::Array(a))) => {
            for v in a.iter_mut() {
                if let Some(t) = v.as_inline_table_mut() {
                    relocate(t, "demo", dir, keep);
                    relocate(t, "file", dir, keep);
                }
            }
        }
        _ => {}
    }
}

/// Whether two task files' texts are the same task (read as from the candidate's folder, their
/// calibration files applied).
fn same_task(a: &str, b: &str, candidate: &TaskSpec) -> bool {
    let read = |text: &str| {
        let mut s = TaskSpec::from_toml(text, &candidate.origin).ok()?;
        s.base_dir = candidate.base_dir.clone();
        if let Some(c) = s.robot.calibration.clone() {
            s.apply_calibration(&c).ok()?;
        }
        Some(s)
    };
    matches!((read(a), read(b)), (Some(x), Some(y)) if x == y)
}

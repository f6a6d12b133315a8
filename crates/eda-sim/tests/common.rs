use eda_sim::TaskSpec;
use eda_task::{TaskOptions, TaskRun};
pub use eda_testing::pen_rig;

pub fn task_path(name: &str) -> std::path::PathBuf {
    std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tasks")).join(name)
}

pub fn run(name: &str, time_scale: f64) -> TaskRun {
    let spec = TaskSpec::from_file(task_path(name)).unwrap();
    let r = eda_sim::prepare(spec.clone())
        .and_then(|t| eda_sim::run_task(&t, &TaskOptions::scaled(time_scale)))
        .unwrap();
    for p in &r.phases {
        eprintln!("{name} / {}: {:?}", p.name, p.metrics);
    }
    r
}

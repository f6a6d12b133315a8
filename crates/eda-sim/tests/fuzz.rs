//! A few thousand random mutations of the task files through the parser and the checker: errors
//! are fine, panics are not.

use eda_sim::TaskSpec;

use eda_testing::mutate::lines as mutate;
use eda_testing::Rng;

#[test]
fn thousands_of_mutated_task_files_never_panic() {
    let dir = crate::common::task_path("");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    let mut rng = Rng(0x1234_5678_9abc_def1);
    let (mut total, mut parsed, mut checked) = (0, 0, 0);
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        for _ in 0..600 {
            let m = mutate(&text, &mut rng);
            total += 1;
            let result = std::panic::catch_unwind(|| {
                let Ok(mut spec) = TaskSpec::from_toml(&m, "fuzz.toml") else {
                    return (false, false);
                };
                spec.base_dir = dir.clone();
                (
                    true,
                    eda_sim::prepare(spec.clone())
                        .and_then(|mut t| eda_sim::check_task(&mut t))
                        .is_ok(),
                )
            });
            match result {
                Ok((p, c)) => {
                    parsed += usize::from(p);
                    checked += usize::from(c);
                }
                Err(_) => panic!("panic on a mutation of {}:\n{m}", f.display()),
            }
        }
    }
    eprintln!("{total} mutations: {parsed} parsed, {checked} passed the checks");
    assert!(total >= 3000 && parsed > 0 && checked > 0);
}

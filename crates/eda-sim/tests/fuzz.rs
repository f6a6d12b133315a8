//! A few thousand random mutations of the task files through the parser and the checker: errors
//! are fine, panics are not.

use eda_task::TaskSpec;

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

const WEIRD: &[&str] = &[
    "-1",
    "0",
    "1e308",
    "-1e308",
    "nan",
    "inf",
    "\"x\"",
    "[]",
    "[[]]",
    "{}",
    "1e-300",
    "99999999999",
    "true",
    "[1, 2]",
    "0.0",
];

fn mutate(text: &str, rng: &mut Rng) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    for _ in 0..1 + rng.below(3) {
        let n = lines.len();
        let k = rng.below(n);
        match rng.below(7) {
            0 => {
                lines.remove(k);
            }
            1 => {
                let l = lines[k].clone();
                lines.insert(rng.below(n), l);
            }
            2 => lines.swap(k, rng.below(n)),
            3 => {
                // replace a number on the line with something odd
                let l = &lines[k];
                if let Some(start) = l.find(|c: char| c.is_ascii_digit()) {
                    let end = l[start..]
                        .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == 'e' || c == '-'))
                        .map_or(l.len(), |e| start + e);
                    lines[k] = format!(
                        "{}{}{}",
                        &l[..start],
                        WEIRD[rng.below(WEIRD.len())],
                        &l[end..]
                    );
                }
            }
            4 => {
                let l = &lines[k];
                if !l.is_empty() {
                    let mut b: Vec<char> = l.chars().collect();
                    let i = rng.below(b.len());
                    b[i] = ['[', ']', '=', '"', ',', 'x', '{', '}', '#', ' '][rng.below(10)];
                    lines[k] = b.into_iter().collect();
                }
            }
            5 => {
                let l = &lines[k];
                let cut = rng.below(l.chars().count() + 1);
                lines[k] = l.chars().take(cut).collect();
            }
            _ => lines.insert(k, WEIRD[rng.below(WEIRD.len())].to_owned()),
        }
    }
    lines.join("\n")
}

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

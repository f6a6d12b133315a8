//! Seeded mutations of text inputs, for the test suites' short fuzzing passes (the long runs
//! are libFuzzer's, `fuzz/run.sh`).

use crate::Rng;

impl Rng {
    /// Uniform in 0..n (0 when n is 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n.max(1) as u64) as usize
    }
}

/// Odd tokens for TOML and CSV values.
pub const WEIRD: &[&str] = &[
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

/// `text` with 1 to 3 line edits: a line removed, copied elsewhere or swapped, a number on it
/// replaced by an odd token, a character changed, the line cut short, an odd line put in.
pub fn lines(text: &str, rng: &mut Rng) -> String {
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

/// `text` with 1 to 4 character edits: one changed to a character of `alphabet`, a range
/// deleted or repeated, an odd token put in.
pub fn chars(text: &str, alphabet: &[char], rng: &mut Rng) -> String {
    let mut c: Vec<char> = text.chars().collect();
    for _ in 0..1 + rng.below(4) {
        let k = rng.below(c.len().max(1)).min(c.len());
        match rng.below(4) {
            0 if k < c.len() => c[k] = alphabet[rng.below(alphabet.len())],
            1 => {
                let end = (k + rng.below(8)).min(c.len());
                c.drain(k..end);
            }
            2 => {
                let end = (k + rng.below(8)).min(c.len());
                let copy = c[k..end].to_vec();
                c.splice(k..k, copy);
            }
            _ => {
                let w: Vec<char> = WEIRD[rng.below(WEIRD.len())].chars().collect();
                c.splice(k..k, w);
            }
        }
    }
    c.into_iter().collect()
}

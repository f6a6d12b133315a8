//! A short pass of random mutations through the demonstration loader (with preprocessing and
//! learning) and the URDF loader: errors are fine, a panic fails the test. The long runs are
//! libFuzzer's (`fuzz/run.sh`).

use eda::dmp::{Demonstration, Dmp, DmpConfig, Preprocess};
use eda::model::UrdfOptions;
use eda::Model;

use crate::common::Rng;

const WEIRD: &[&str] = &[
    "",
    "-",
    "nan",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "1e-320",
    "0",
    "-0",
    ",",
    ",,",
    "\"",
    "<",
    ">",
    "/>",
    "<a>",
    "</a>",
    "<!--",
    "]]>",
    "&amp;",
    "&#0;",
    "\u{feff}",
    "\r\n",
    "x",
    "99999999999999999999999999999999999999999999999999999999999999999999999999999999",
];

/// `text` with 1 to 4 edits: a byte changed, a range deleted or duplicated, a weird token put in.
fn mutate(text: &str, rng: &mut Rng) -> String {
    let mut b: Vec<u8> = text.as_bytes().to_vec();
    for _ in 0..1 + rng.next_u64() % 4 {
        let n = b.len().max(1);
        let k = (rng.next_u64() as usize) % n;
        match rng.next_u64() % 4 {
            0 if !b.is_empty() => b[k] = rng.next_u64() as u8,
            1 => {
                let end = (k + (rng.next_u64() as usize) % 64).min(b.len());
                b.drain(k.min(end)..end);
            }
            2 => {
                let end = (k + (rng.next_u64() as usize) % 64).min(b.len());
                let copy = b[k.min(end)..end].to_vec();
                b.splice(k.min(b.len())..k.min(b.len()), copy);
            }
            _ => {
                let w = WEIRD[(rng.next_u64() as usize) % WEIRD.len()];
                let at = k.min(b.len());
                b.splice(at..at, w.bytes());
            }
        }
    }
    String::from_utf8_lossy(&b).into_owned()
}

#[test]
fn mutated_demonstrations_are_refused_or_learned_never_a_panic() {
    let angle = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../data/lasa/Angle_1.csv"
    ))
    .unwrap();
    // a short demonstration keeps each case fast
    let seed: String = angle.lines().take(60).collect::<Vec<_>>().join("\n");
    let mut rng = Rng(7);
    let (mut learned, mut refused) = (0, 0);
    for _ in 0..3000 {
        let text = mutate(&seed, &mut rng);
        let Ok(demo) = Demonstration::from_csv_str(&text, "m.csv") else {
            refused += 1;
            continue;
        };
        let pre = demo.preprocess(&Preprocess {
            smooth_window_s: Some(0.02),
            ..Default::default()
        });
        let config = DmpConfig {
            n_basis: 10,
            ..Default::default()
        };
        match pre.and_then(|p| Dmp::learn(&p, &config)) {
            Ok(_) => learned += 1,
            Err(_) => refused += 1,
        }
    }
    eprintln!("{learned} learned, {refused} refused");
    assert!(learned > 50 && refused > 50, "{learned} / {refused}");
}

#[test]
fn mutated_urdfs_are_refused_or_loaded_never_a_panic() {
    let planar = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../models/planar2.urdf"
    ))
    .unwrap();
    let mut rng = Rng(11);
    let (mut loaded, mut refused) = (0, 0);
    for _ in 0..5000 {
        match Model::from_urdf_str(
            &mutate(&planar, &mut rng),
            "m.urdf",
            &UrdfOptions::default(),
        ) {
            Ok(_) => loaded += 1,
            Err(_) => refused += 1,
        }
    }
    eprintln!("{loaded} loaded, {refused} refused");
    assert!(loaded > 100 && refused > 100, "{loaded} / {refused}");
}

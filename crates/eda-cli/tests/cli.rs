//! Runs the real `eda` binary.
#![allow(missing_docs)]

use std::process::Command;

mod calibrate;
#[path = "cli/corpus.rs"]
mod corpus;
#[path = "cli/fci.rs"]
mod fci;
#[path = "cli/fri.rs"]
mod fri;
#[path = "cli/live.rs"]
mod live;
#[path = "cli/model.rs"]
mod model;
#[path = "cli/outputs.rs"]
mod outputs;
#[path = "cli/runs.rs"]
mod runs;
#[path = "cli/signals.rs"]
mod signals;
#[path = "cli/tune.rs"]
mod tune;
#[path = "cli/untouchable.rs"]
mod untouchable;

fn eda(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_eda"))
        .args(args)
        .output()
        .expect("run eda");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn tmp(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("eda-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// A free TCP port on loopback (bound and released): FCI's command connection, a live view.
fn free_tcp_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

fn tasks_dir() -> std::path::PathBuf {
    std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../tasks"))
}

fn out_dir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("eda-cli-out-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// A page's DOM in headless Chromium (`out` holds its profile), or `None` with a notice when
/// Chromium is not installed.
fn dom_in_a_browser(out: &std::path::Path, page: &std::path::Path) -> Option<String> {
    let Some(chromium) = ["/usr/bin/chromium", "/usr/bin/chromium-browser"]
        .into_iter()
        .find(|p| std::path::Path::new(p).exists())
    else {
        eprintln!(
            "NOTICE: chromium is not installed; the browser check of {} is skipped",
            page.display()
        );
        return None;
    };
    let dom = Command::new(chromium)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--dump-dom",
        ])
        .arg(format!(
            "--user-data-dir={}",
            out.join("chromium-profile").display()
        ))
        .arg(format!("file://{}", page.display()))
        .output()
        .unwrap();
    Some(String::from_utf8_lossy(&dom.stdout).into_owned())
}

//! Helpers shared by the CLI integration tests.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::Command;

/// The built `recurve` binary.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_recurve"))
}

/// A fresh per-process scratch directory `recurve-cli-test-PID/name`.
pub fn tmp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir()
        .join(format!("recurve-cli-test-{}", std::process::id()))
        .join(name);
    std::fs::create_dir_all(&d).unwrap();
    d
}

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

/// A 3D cloud of three layers: an ellipse at z = 0, a larger one at z = 2 and a square at
/// z = 4 (4600 points, deterministic jitter).
pub fn layered_cloud() -> Vec<[f64; 3]> {
    let mut out = Vec::new();
    for (z, a, b) in [(0.0, 3.0, 2.0), (2.0, 4.0, 2.5)] {
        for k in 0..1500 {
            let t = k as f64 * std::f64::consts::TAU / 1500.0;
            let j = 0.01 * ((k * 7919) % 13) as f64 / 13.0;
            out.push([(a + j) * t.cos(), (b + j) * t.sin(), z + j]);
        }
    }
    for k in 0..1600 {
        let u = (k % 400) as f64 / 400.0 * 4.0 - 2.0;
        let (x, y) = match k / 400 {
            0 => (u, -2.0),
            1 => (2.0, u),
            2 => (-u, 2.0),
            _ => (-2.0, -u),
        };
        out.push([x, y, 4.0]);
    }
    out
}

/// Writes a cloud as CSV with an `x,y,z` header.
pub fn write_csv(points: &[[f64; 3]], path: &std::path::Path) {
    let mut s = String::from("x,y,z\n");
    for p in points {
        s += &format!("{},{},{}\n", p[0], p[1], p[2]);
    }
    std::fs::write(path, s).unwrap();
}

/// A file of a bundled benchmark case (`crates/recurve/tests/data/cases/NAME/FILE`).
pub fn case(name: &str, file: &str) -> PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../recurve/tests/data/cases")
        .join(name)
        .join(file)
}

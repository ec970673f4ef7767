//! Issue 7's degenerate inputs through the `recurve` binary: a result, or exit code 1 with one
//! line on standard error naming the file (and the line where one is to blame) — never a
//! panic, never a hang.

use std::path::PathBuf;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Wall-clock bound of one run. The 10 s bound of issue 7 is checked in CPU time by the
/// library's `tests/degenerate.rs`; this is looser because the test machine is shared.
const WATCHDOG: Duration = Duration::from_secs(60);

fn tmp(name: &str, bytes: &[u8]) -> PathBuf {
    let d = std::env::temp_dir().join(format!("recurve-degenerate-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let p = d.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

/// Runs `recurve reconstruct FILE -o FILE.json ARGS…`, killing it after `WATCHDOG`.
fn reconstruct(file: &PathBuf, args: &[&str]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_recurve"))
        .arg("reconstruct")
        .arg(file)
        .arg("-o")
        .arg(file.with_extension("json"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    // The result goes to a file and errors are one line, so waiting before reading the pipes
    // cannot fill them and block.
    while child.try_wait().unwrap().is_none() {
        if t0.elapsed() > WATCHDOG {
            child.kill().unwrap();
            panic!(
                "{} {args:?} still running after {WATCHDOG:?}",
                file.display()
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

/// The run fails with exit code 1 and one stderr line containing every `needle`.
fn fails(name: &str, bytes: &[u8], args: &[&str], needles: &[&str]) {
    let p = tmp(name, bytes);
    let out = reconstruct(&p, args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{name}: {err}");
    assert_eq!(err.lines().count(), 1, "{name}: {err}");
    assert!(!err.contains("panicked"), "{name}: {err}");
    for n in [name].iter().chain(needles) {
        assert!(err.contains(n), "{name}: {n:?} not in {err}");
    }
}

/// The run succeeds; returns the result document.
fn succeeds(name: &str, bytes: &[u8], args: &[&str]) -> serde_json::Value {
    let p = tmp(name, bytes);
    let out = reconstruct(&p, args);
    assert!(
        out.status.success(),
        "{name}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&std::fs::read(p.with_extension("json")).unwrap()).unwrap()
}

fn circle(n: usize, r: f64, cx: f64, cy: f64) -> Vec<u8> {
    let mut s = String::new();
    for k in 0..n {
        let t = k as f64 * std::f64::consts::TAU / n as f64;
        s += &format!("{:e} {:e}\n", cx + r * t.cos(), cy + r * t.sin());
    }
    s.into_bytes()
}

#[test]
fn too_few_or_identical_points_fail() {
    fails("empty.xy", b"", &[], &["no points"]);
    fails("comments.xy", b"# only\n\n", &[], &["no points"]);
    fails("one.xy", b"1 2\n", &[], &["too few"]);
    fails("two.xy", b"1 2\n3 4\n", &[], &["too few"]);
    fails("same.xy", &b"5 5\n".repeat(100), &[], &["too few"]);
}

#[test]
fn three_points_give_no_curve_and_are_counted() {
    let v = succeeds("three.xy", b"0 0\n1 0\n0 1\n", &["--depth", "8"]);
    assert_eq!(v["curves"].as_array().unwrap().len(), 0);
    assert_eq!(v["stats"]["outlier_points"], 3);
}

#[test]
fn a_line_and_extreme_scales_give_curves() {
    let line: String = (0..300).map(|k| format!("{k} {}\n", 2 * k)).collect();
    let v = succeeds("line.xy", line.as_bytes(), &[]);
    assert_eq!(v["curves"].as_array().unwrap().len(), 1);
    assert_eq!(v["curves"][0]["closed"], false);
    for (name, r, c) in [
        ("tiny.xy", 1e-300, 0.0),
        ("huge.xy", 1e300, 0.0),
        ("offset.xy", 1e-3, 1e9),
    ] {
        let v = succeeds(name, &circle(400, r, c, c), &[]);
        let curves = v["curves"].as_array().unwrap();
        assert_eq!(curves.len(), 1, "{name}");
        assert_eq!(curves[0]["closed"], true, "{name}");
        let x = curves[0]["points"][0][0].as_f64().unwrap();
        assert!((x - c).abs() < 1.1 * r, "{name}: {x}");
    }
    fails(
        "subnormal.xy",
        &circle(50, 1e-310, 0.0, 0.0),
        &[],
        &["span"],
    );
}

#[test]
fn bad_numbers_and_binary_files_name_the_line() {
    fails(
        "nan.xy",
        b"0 0\n1 1\nnan 2\n",
        &[],
        &["line 3", "not finite"],
    );
    fails("inf.xy", b"0 0\n1 -inf\n", &[], &["line 2", "not finite"]);
    fails("overflow.xy", b"0 0\n1 1e999\n", &[], &["line 2"]);
    fails("malformed.xy", b"0 0\n1.2.3 4\n", &[], &["line 2", "1.2.3"]);
    fails("short.xy", b"0 0\n7\n", &[], &["line 2", "missing y"]);
    fails(
        "binary.xy",
        b"0 0\n\x89PNG\r\n\x1a\n\x00\x00",
        &[],
        &["line 2", "not text"],
    );
}

#[test]
fn many_points_on_one_cell_are_counted_as_outliers() {
    let mut text = circle(1000, 1.0, 0.0, 0.0);
    text.extend(b"0 0\n".repeat(100_000));
    let v = succeeds("spot.xy", &text, &[]);
    assert_eq!(v["curves"].as_array().unwrap().len(), 1);
    assert!(v["stats"]["outlier_points"].as_u64().unwrap() >= 100_000);
}

#[test]
fn absurd_grid_parameters_and_limits_are_refused_by_name() {
    let c = circle(200, 1.0, 0.0, 0.0);
    fails("d0.xy", &c, &["--depth", "0"], &["depth", "at least 1"]);
    let huge = usize::MAX.to_string();
    fails(
        "dmax.xy",
        &c,
        &["--depth", &huge],
        &["exceeds the limit", "--max-cells"],
    );
    fails(
        "d1e6.xy",
        &c,
        &["--depth", "1000000"],
        &["exceeds the limit"],
    );
    fails(
        "cells.xy",
        &c,
        &["--max-cells", "10"],
        &["10 cells", "--max-cells"],
    );
    fails(
        "points.xy",
        &c,
        &["--max-points", "199"],
        &["limit of 199", "--max-points"],
    );
    let v = succeeds("enough.xy", &c, &["--max-points", "200", "--depth", "2"]);
    assert!(v["curves"].is_array());
}

#[test]
fn verbose_prints_the_estimate() {
    let p = tmp("verbose.xy", &circle(300, 1.0, 0.0, 0.0));
    let out = reconstruct(&p, &["-v"]);
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("300 points read; estimated"), "{err}");
    assert!(err.contains("MiB"), "{err}");
}

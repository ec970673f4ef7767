//! `recurve tune`: the summary and the JSON report on a bundled case, and errors naming the
//! truth file.

mod common;

use common::{bin, case, tmp_dir};
use std::process::Output;

/// The smallest bundled case (114 points): a one-round search takes well under a second.
const CASE: &str = "ellipse-sparse-114";

fn tune(truth: &std::path::Path, extra: &[&str]) -> Output {
    bin()
        .arg("tune")
        .arg(case(CASE, "points.xy"))
        .arg("--truth")
        .arg(truth)
        .args(["--rounds", "1"])
        .args(extra)
        .output()
        .unwrap()
}

/// The number after `Hausdorff ` on the summary line starting with `label`.
fn hausdorff_of(stdout: &str, label: &str) -> f64 {
    let line = stdout
        .lines()
        .find(|l| l.starts_with(label))
        .unwrap_or_else(|| panic!("no {label:?} line in {stdout}"));
    let rest = line.split("Hausdorff ").nth(1).unwrap();
    rest.split(',').next().unwrap().trim().parse().unwrap()
}

#[test]
fn tune_prints_default_best_ratio_and_runs() {
    let out = tune(&case(CASE, "truth.json"), &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    for label in ["default: d = ", "best:    d = ", "ratio:   ", "runs:    "] {
        assert!(
            text.lines().any(|l| l.starts_with(label)),
            "{label:?} missing in {text}"
        );
    }
    assert!(text.contains("(automatic)"), "{text}");
    let (default, best) = (
        hausdorff_of(&text, "default:"),
        hausdorff_of(&text, "best:"),
    );
    assert!(best <= default, "{text}");
}

#[test]
fn tune_json_is_the_report() {
    let out = tune(&case(CASE, "truth.json"), &["--json", "--threads", "1"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let (default, best) = (
        v["default"]["hausdorff"].as_f64().unwrap(),
        v["best"]["hausdorff"].as_f64().unwrap(),
    );
    assert!(best <= default);
    assert!(v["ratio"].as_f64().unwrap() >= 1.0);
    let trail = v["trail"].as_array().unwrap();
    assert_eq!(v["evaluations"].as_u64().unwrap() as usize, trail.len());
    assert_eq!(v["rounds"], 1);
    assert_eq!(trail[0]["step"], "default");
    assert_eq!(trail[0]["candidate"]["depth"], serde_json::Value::Null);
    assert!(v["best_params"]["grid"].is_object());
    // The same report with two threads: candidates run in parallel, collected in order.
    let two = tune(&case(CASE, "truth.json"), &["--json", "--threads", "2"]);
    assert!(two.status.success());
    assert_eq!(out.stdout, two.stdout);
}

#[test]
fn missing_or_broken_truth_is_an_error_naming_the_file() {
    let dir = tmp_dir("tune");
    let missing = dir.join("no-such-truth.json");
    let broken = dir.join("broken-truth.json");
    std::fs::write(&broken, "{\"curves\": [[1, 2], ").unwrap();
    let empty = dir.join("empty-truth.json");
    std::fs::write(&empty, "{\"curves\": []}").unwrap();
    for (path, says) in [
        (&missing, "cannot read"),
        (&broken, "invalid JSON"),
        (&empty, "unusable truth"),
    ] {
        let out = tune(path, &[]);
        assert_eq!(out.status.code(), Some(1), "{}", path.display());
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(&path.display().to_string()), "{err}");
        assert!(err.contains(says), "{err}");
        assert!(out.stdout.is_empty());
    }
}

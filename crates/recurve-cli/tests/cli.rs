//! The `recurve` binary end to end: output format, errors naming file and line, stage dumps,
//! rendering, scoring.

mod common;

use common::{bin, case};
use std::path::PathBuf;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("recurve-cli-test-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d.join(name)
}

/// Runs `recurve reconstruct` with `extra` arguments on a bundled case; the output's bytes.
fn reconstruct_bytes(name: &str, extra: &[&str], out: &str) -> Vec<u8> {
    let out = tmp(out);
    let st = bin()
        .arg("reconstruct")
        .args(extra)
        .arg(case(name, "points.xy"))
        .arg("-o")
        .arg(&out)
        .status()
        .unwrap();
    assert!(st.success());
    std::fs::read(&out).unwrap()
}

/// [`reconstruct_bytes`], parsed.
fn reconstruct_json(name: &str, extra: &[&str], out: &str) -> serde_json::Value {
    serde_json::from_slice(&reconstruct_bytes(name, extra, out)).unwrap()
}

#[test]
fn reconstruct_writes_the_documented_json() {
    let v = reconstruct_json("ellipse_n1_o0", &[], "ellipse.json");
    let curves = v["curves"].as_array().unwrap();
    assert_eq!(curves.len(), 1);
    assert_eq!(curves[0]["closed"], true);
    let pts = curves[0]["points"].as_array().unwrap();
    assert!(pts.len() > 50);
    assert_ne!(
        pts[0],
        pts[pts.len() - 1],
        "a closed curve must not repeat its first point"
    );
    assert!(v["params"]["depth"].as_u64().unwrap() > 0);
    assert_eq!(v["stats"]["input_points"], 3000);
    // Timings only on request (they differ on every run).
    assert!(v["stats"].get("seconds").is_none());
}

#[test]
fn stdin_and_stdout_work() {
    use std::io::Write;
    let text = std::fs::read(case("ellipse-sparse-114", "points.xy")).unwrap();
    let mut child = bin()
        .args(["reconstruct", "-"])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    child.stdin.take().unwrap().write_all(&text).unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["curves"].as_array().unwrap().len(), 1);
}

/// `-o -` is standard output, for JSON and for the other formats (`--format`), as the input
/// `-` is standard input: no file named `-` is written.
#[test]
fn dash_output_is_standard_output() {
    let dir = tmp("dash-output");
    std::fs::create_dir_all(&dir).unwrap();
    let run = |extra: &[&str]| {
        bin()
            .current_dir(&dir)
            .arg("reconstruct")
            .arg(case("ellipse-sparse-114", "points.xy"))
            .args(extra)
            .output()
            .unwrap()
    };
    let out = run(&["-o", "-"]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["curves"].as_array().unwrap().len(), 1);
    let out = run(&["-o", "-", "--format", "svg"]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).starts_with("<svg"));
    assert!(!dir.join("-").exists(), "a file named '-' was written");
    let out = run(&["-o", "-", "-o", "-"]);
    assert!(!out.status.success());
}

/// A reader that goes away (`recurve … | head -1`) stops the command quietly with 141
/// (128 + SIGPIPE), as Unix tools stop: no panic, no backtrace, no error message.
#[test]
fn a_closed_standard_output_stops_quietly() {
    use std::io::Write;
    use std::process::Stdio;
    reconstruct_bytes("ellipse-sparse-114", &[], "ellipse-pipe.json");
    let json = tmp("ellipse-pipe.json");
    let pts = case("ellipse-sparse-114", "points.xy");
    // `eval` prints with `println!` (a panic on a broken pipe); `reconstruct -` writes the
    // JSON with `write_all` (an error). The read end is closed before either writes: `eval`
    // reads two files first, `reconstruct` waits for its standard input.
    let mut eval = bin()
        .arg("eval")
        .arg(&json)
        .arg("--truth")
        .arg(case("ellipse-sparse-114", "truth.json"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(eval.stdout.take());
    let mut rec = bin()
        .args(["reconstruct", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(rec.stdout.take());
    let text = std::fs::read(&pts).unwrap();
    rec.stdin.take().unwrap().write_all(&text).unwrap();
    for (what, child) in [("eval", eval), ("reconstruct -", rec)] {
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(141), "{what}: {err}");
        assert!(err.is_empty(), "{what} wrote to standard error: {err}");
    }
}

#[test]
fn malformed_line_names_file_and_line() {
    let p = tmp("bad.xy");
    std::fs::write(&p, "0 0\n1 1\n# comment\n2 two\n").unwrap();
    let out = bin().arg("reconstruct").arg(&p).output().unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad.xy") && err.contains("line 4"), "{err}");
}

#[test]
fn empty_and_degenerate_inputs_fail_cleanly() {
    for (name, text) in [
        ("empty.xy", ""),
        ("one.xy", "1 2\n"),
        ("same.xy", "1 1\n1 1\n1 1\n1 1\n"),
    ] {
        let p = tmp(name);
        std::fs::write(&p, text).unwrap();
        let out = bin().arg("reconstruct").arg(&p).output().unwrap();
        assert_eq!(out.status.code(), Some(1), "{name}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains(name) && !err.contains("panicked"),
            "{name}: {err}"
        );
    }
    let out = bin()
        .args(["reconstruct", "/nonexistent/points.xy"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent/points.xy"));
}

#[test]
fn stages_render_and_eval() {
    let dir = tmp("stages");
    let json = tmp("R.json");
    let pts = case("glyph-dejavusans-R_n1_o0", "points.xy");
    let truth = case("glyph-dejavusans-R_n1_o0", "truth.json");
    let st = bin()
        .arg("reconstruct")
        .arg(&pts)
        .arg("-o")
        .arg(&json)
        .arg("--stages")
        .arg(&dir)
        .status()
        .unwrap();
    assert!(st.success());
    for f in [
        "02-grid.json",
        "05-smoothed-contours.json",
        "07-pruned-skeleton.json",
        "10-final-curves.json",
    ] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    let png = tmp("R.png");
    let st = bin()
        .arg("render")
        .arg(&pts)
        .arg(&json)
        .arg("-o")
        .arg(&png)
        .arg("--stages")
        .arg(&dir)
        .arg("--truth")
        .arg(&truth)
        .status()
        .unwrap();
    assert!(st.success());
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");
    let svg = tmp("R.svg");
    let st = bin()
        .arg("render")
        .arg(&pts)
        .arg(&json)
        .arg("-o")
        .arg(&svg)
        .status()
        .unwrap();
    assert!(st.success());
    assert!(std::fs::read_to_string(&svg).unwrap().starts_with("<svg"));
    let out = bin()
        .arg("eval")
        .arg(&json)
        .arg("--truth")
        .arg(&truth)
        .arg("--json")
        .output()
        .unwrap();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let h = v["hausdorff"].as_f64().unwrap();
    assert!(h > 0.0 && h < 0.05, "{h}");
}

#[test]
fn output_is_byte_identical_across_runs_and_thread_counts() {
    // Every parallel map of the pipeline collects in order and each item is computed
    // sequentially, so the thread count must not change a single byte.
    for name in ["glyph-dejavusans-R_n1_o0", "hershey-futural-T_n1_o0"] {
        let mut outputs = Vec::new();
        for (run, threads) in ["1", "2", "2", "1"].iter().enumerate() {
            let out = format!("det-{name}-{run}.json");
            outputs.push(reconstruct_bytes(name, &["--threads", threads], &out));
        }
        assert!(outputs[0].len() > 1000);
        for (k, o) in outputs.iter().enumerate().skip(1) {
            assert!(o == &outputs[0], "{name}: run {k} differs from run 0");
        }
    }
}

#[test]
fn timings_only_on_request() {
    let v = reconstruct_json("ellipse_n1_o0", &["--timings"], "timings.json");
    assert!(v["stats"]["seconds"]["total"].as_f64().unwrap() > 0.0);
    let bad = bin()
        .args(["reconstruct", "--threads", "0"])
        .arg(case("ellipse_n1_o0", "points.xy"))
        .output()
        .unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--threads"));
}

#[test]
fn explain_prints_the_estimates_and_the_choices_that_the_output_records() {
    let out = tmp("explain.json");
    let run = bin()
        .args(["reconstruct", "--explain"])
        .arg(case("ellipse_n1_o0", "points.xy"))
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert!(run.status.success());
    let text = String::from_utf8(run.stderr).unwrap();
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
    let p = &v["params"];
    let depth = p["depth"].as_u64().unwrap();
    assert!(
        text.contains(&format!("d = {depth} cells per side")),
        "{text}"
    );
    let tau = p["tau"].as_f64().unwrap();
    assert!(text.contains(&format!("τ = {tau} cells")), "{text}");
    for key in ["spacing", "gap", "noise_width"] {
        assert!(p["estimates"][key].as_f64().unwrap() > 0.0, "{key}: {p}");
    }
    // No outliers in this case.
    assert_eq!(p["estimates"]["background_density"], 0.0);
    assert_eq!(p["depth_rule"], "finest_stable");
    // The spacing printed is the recorded one, in input units.
    let spacing = p["estimates"]["spacing"].as_f64().unwrap() * p["unit"].as_f64().unwrap();
    assert!(text.contains(&format!("{spacing:.4}")), "{text}");
    // Without the flag, nothing of it on standard error.
    let quiet = bin()
        .arg("reconstruct")
        .arg(case("ellipse_n1_o0", "points.xy"))
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert!(!String::from_utf8_lossy(&quiet.stderr).contains("estimates"));
}

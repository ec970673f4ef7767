//! Agreement of `recurve::metrics` with the reference scorer `eval/score.py`.
//!
//! Every folder under `tests/data/metrics/` holds a case (`points.xy`, `meta.json`, optional
//! `truth.json`), a reconstruction `recon.json` and `expected.json`, the output of
//! `score.py CASE recon.json --json` (see `tests/data/metrics/make_cases.py`).  Every metric must
//! agree within 2% relative or 1e-4 absolute (lengths are fractions of D); booleans, counts and
//! nulls exactly.
//!
//! Set `RECURVE_METRICS_EXTRA=/some/dir` to check further folders of the same layout too (for
//! instance all shared cases, made by `make_cases.py` in a scratch directory); the worst
//! deviation per metric is printed (run with `--nocapture`).

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

use recurve::metrics::{
    evaluate, load_truth_json, meta_has_truth, parse_points_xy, parse_recon, CaseInfo,
};
use serde_json::Value;

const METRIC_KEYS: [&str; 26] = [
    "hausdorff",
    "h_truth_to_rec",
    "h_rec_to_truth",
    "mean_dist",
    "rms",
    "topology_ok",
    "n_curves_truth",
    "n_curves_rec",
    "n_sig_truth",
    "n_sig_rec",
    "n_tiny_rec",
    "n_matched",
    "n_closed_mismatch",
    "closed_flags_match",
    "n_corners",
    "corner_err_mean",
    "corner_recall",
    "fid_median",
    "fid_p95",
    "fid_inlier_median",
    "fid_inlier_p95",
    "coverage",
    "coverage_inliers",
    "n_inliers_est",
    "rec_length",
    "n_vertices_rec",
];

const REL_TOL: f64 = 0.02;
const ABS_TOL: f64 = 1e-4;

fn read(p: &Path) -> String {
    fs::read_to_string(p).unwrap_or_else(|e| panic!("cannot read {}: {e}", p.display()))
}

/// Worst deviation seen for one metric: (relative, absolute, case).
type Worst = BTreeMap<String, (f64, f64, String)>;

fn note(worst: &mut Worst, key: &str, got: f64, want: f64, case: &str) {
    let abs = (got - want).abs();
    let rel = if abs == 0.0 {
        0.0
    } else {
        abs / want.abs().max(1e-300)
    };
    let e = worst
        .entry(key.to_string())
        .or_insert((0.0, 0.0, String::new()));
    if rel > e.0 || e.2.is_empty() {
        *e = (rel.max(e.0), abs.max(e.1), case.to_string());
    } else {
        e.1 = e.1.max(abs);
    }
}

fn compare(key: &str, got: &Value, want: &Value, case: &str, worst: &mut Worst) -> Option<String> {
    match (got, want) {
        (Value::Null, Value::Null) => None,
        (Value::Number(g), Value::Number(w)) if key.starts_with("n_") => {
            (g.as_u64() != w.as_u64()).then(|| format!("{key}: got {g}, expected {w}"))
        }
        (Value::Number(g), Value::Number(w)) => {
            let (g, w) = (
                g.as_f64().unwrap_or(f64::NAN),
                w.as_f64().unwrap_or(f64::NAN),
            );
            note(worst, key, g, w, case);
            let ok = (g - w).abs() <= ABS_TOL || (g - w).abs() <= REL_TOL * w.abs();
            (!ok).then(|| format!("{key}: got {g}, expected {w}"))
        }
        (g, w) if g == w => None,
        (g, w) => Some(format!("{key}: got {g}, expected {w}")),
    }
}

/// Scores one case folder; returns the list of disagreements.
fn check_case(dir: &Path, worst: &mut Worst) -> Vec<String> {
    let case = dir
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let points = parse_points_xy(&read(&dir.join("points.xy")));
    let meta = fs::read_to_string(dir.join("meta.json")).unwrap_or_default();
    let info = CaseInfo::from_meta_json(&meta);
    let tp = dir.join("truth.json");
    let truth = if tp.exists() && meta_has_truth(&meta) {
        Some(load_truth_json(&read(&tp)).unwrap_or_else(|e| panic!("{case}: truth: {e}")))
    } else {
        None
    };
    let recon = parse_recon(&read(&dir.join("recon.json")))
        .unwrap_or_else(|e| panic!("{case}: recon: {e}"));
    let expected: Value = serde_json::from_str(&read(&dir.join("expected.json")))
        .unwrap_or_else(|e| panic!("{case}: expected.json: {e}"));
    assert_eq!(
        expected["failed"],
        Value::Bool(false),
        "{case}: score.py failed"
    );
    let t0 = std::time::Instant::now();
    let report = evaluate(&recon, truth.as_ref(), &points, &info)
        .unwrap_or_else(|e| panic!("{case}: evaluate: {e}"));
    let secs = t0.elapsed().as_secs_f64();
    let got = serde_json::to_value(&report).unwrap_or_else(|e| panic!("{case}: {e}"));

    let mut bad = Vec::new();
    for key in METRIC_KEYS {
        if let Some(m) = compare(key, &got[key], &expected[key], &case, worst) {
            bad.push(m);
        }
    }
    for key in ["has_truth", "norm"] {
        if got[key] != expected[key] {
            bad.push(format!(
                "{key}: got {}, expected {}",
                got[key], expected[key]
            ));
        }
    }
    let (gd, wd) = (got["diag"].as_f64(), expected["diag"].as_f64());
    if gd
        .zip(wd)
        .is_none_or(|(g, w)| (g - w).abs() > 1e-12 * w.abs())
    {
        bad.push(format!("diag: got {gd:?}, expected {wd:?}"));
    }
    for key in ["rec_spacing", "truth_spacing"] {
        let (g, w) = (&got["details"][key], &expected["details"][key]);
        if let Some(m) = compare(key, g, w, &case, worst) {
            bad.push(m);
        }
    }
    // matched pairs: same pairs, overlap within tolerance
    let gm = got["details"]["matches"]
        .as_array()
        .cloned()
        .unwrap_or_default();
    let wm = expected["details"]["matches"]
        .as_array()
        .cloned()
        .unwrap_or_default();
    let pairs = |v: &[Value]| -> Vec<(Value, Value)> {
        v.iter()
            .map(|m| (m["truth"].clone(), m["rec"].clone()))
            .collect()
    };
    if pairs(&gm) != pairs(&wm) {
        bad.push(format!("matches: got {gm:?}, expected {wm:?}"));
    }
    for (g, w) in gm.iter().zip(&wm) {
        if let Some(m) = compare("match.overlap", &g["overlap"], &w["overlap"], &case, worst) {
            bad.push(m);
        }
    }
    // per-corner details: distance within tolerance, recall flag exactly
    let gc = got["details"]["corners"]
        .as_array()
        .cloned()
        .unwrap_or_default();
    let wc = expected["details"]["corners"]
        .as_array()
        .cloned()
        .unwrap_or_default();
    if gc.len() != wc.len() {
        bad.push(format!(
            "corner details: got {}, expected {}",
            gc.len(),
            wc.len()
        ));
    }
    for (k, (g, w)) in gc.iter().zip(&wc).enumerate() {
        if let Some(m) = compare("corner.err", &g["err"], &w["err"], &case, worst) {
            bad.push(format!("corner {k}: {m}"));
        }
        if g["recalled"] != w["recalled"] {
            bad.push(format!(
                "corner {k}: recalled {} vs {} (angles {} / {} vs {} / {})",
                g["recalled"],
                w["recalled"],
                g["angle_rec_deg"],
                g["angle_true_deg"],
                w["angle_rec_deg"],
                w["angle_true_deg"]
            ));
        }
    }
    println!(
        "{case:48} {secs:7.3}s  {}",
        if bad.is_empty() { "ok" } else { "MISMATCH" }
    );
    bad.into_iter().map(|m| format!("{case}: {m}")).collect()
}

fn case_dirs(root: &Path) -> Vec<PathBuf> {
    let mut dirs: Vec<PathBuf> = fs::read_dir(root)
        .unwrap_or_else(|e| panic!("cannot list {}: {e}", root.display()))
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join("expected.json").exists())
        .collect();
    dirs.sort();
    dirs
}

fn check_all(root: &Path) -> Worst {
    let dirs = case_dirs(root);
    assert!(!dirs.is_empty(), "no cases under {}", root.display());
    let mut worst = Worst::new();
    let mut bad = Vec::new();
    for d in &dirs {
        bad.extend(check_case(d, &mut worst));
    }
    println!(
        "{:20} {:>12} {:>12}  case",
        "metric", "worst rel", "worst abs"
    );
    for (k, (rel, abs, case)) in &worst {
        println!("{k:20} {rel:12.3e} {abs:12.3e}  {case}");
    }
    assert!(bad.is_empty(), "disagreements:\n{}", bad.join("\n"));
    worst
}

#[test]
fn agrees_with_score_py_on_committed_cases() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/metrics");
    let dirs = case_dirs(&root);
    assert!(
        dirs.len() >= 6,
        "expected at least 6 cases, found {}",
        dirs.len()
    );
    check_all(&root);
}

#[test]
fn agrees_with_score_py_on_extra_cases() {
    let Ok(root) = std::env::var("RECURVE_METRICS_EXTRA") else {
        return;
    };
    check_all(Path::new(&root));
}

#[test]
fn parse_recon_agrees_with_score_py() {
    // made by tests/data/metrics/parse/make_parse_cases.py from score.py parse_recon
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/metrics/parse/parse_cases.json");
    let cases: Vec<Value> = serde_json::from_str(&read(&path)).unwrap_or_else(|e| panic!("{e}"));
    assert!(cases.len() > 40);
    for c in &cases {
        let text = c["text"].as_str().unwrap_or_default();
        let got = parse_recon(text);
        match (&got, c["ok"].as_bool()) {
            (Ok(curves), Some(true)) => {
                let want = c["curves"].as_array().cloned().unwrap_or_default();
                assert_eq!(curves.len(), want.len(), "{text:?}");
                for (g, w) in curves.iter().zip(&want) {
                    assert_eq!(Value::Bool(g.closed), w["closed"], "{text:?}");
                    let pts: Vec<[f64; 2]> = g.points.iter().map(|p| [p.x, p.y]).collect();
                    let want_pts: Vec<[f64; 2]> =
                        serde_json::from_value(w["points"].clone()).unwrap_or_default();
                    assert_eq!(pts, want_pts, "{text:?}");
                }
            }
            (Err(_), Some(false)) => {}
            _ => panic!("{text:?}: got {got:?}, score.py {}", c),
        }
    }
}

//! Shared helpers of the integration tests: loading benchmark case folders.

#![allow(dead_code)]

use recurve::metrics::{self, CaseInfo, Truth};
use recurve::Point;
use std::path::{Path, PathBuf};

/// A benchmark case folder: `points.xy`, optional `truth.json` and `meta.json`.
pub struct Case {
    pub name: String,
    pub points: Vec<Point>,
    pub truth: Option<Truth>,
    pub info: CaseInfo,
}

/// The cases copied into the repository.
pub fn bundled_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/cases")
}

/// The shared benchmark folder next to the repository, when present.
pub fn shared_dir() -> Option<PathBuf> {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data");
    d.is_dir().then_some(d)
}

/// Loads one case folder.
pub fn load(dir: &Path) -> Case {
    let name = dir.file_name().unwrap().to_string_lossy().into_owned();
    let text = std::fs::read_to_string(dir.join("points.xy")).unwrap();
    let points = recurve::io::xy::parse_points(&text).unwrap();
    let meta = std::fs::read_to_string(dir.join("meta.json")).unwrap_or_default();
    let truth = if metrics::meta_has_truth(&meta) {
        std::fs::read_to_string(dir.join("truth.json"))
            .ok()
            .map(|t| metrics::load_truth_json(&t).unwrap())
    } else {
        None
    };
    Case {
        name,
        points,
        truth,
        info: CaseInfo::from_meta_json(&meta),
    }
}

/// Every case folder under `dir`, sorted by name.
pub fn case_dirs(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join("points.xy").is_file())
        .collect();
    v.sort();
    v
}

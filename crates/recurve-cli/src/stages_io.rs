//! `--stages DIR`: every stage output as its own JSON file, and reading them back for
//! `recurve render --stages`.

use anyhow::{Context, Result};
use recurve::{Polyline, Reconstruction};
use serde::de::DeserializeOwned;
use std::path::Path;

/// File names, in pipeline order.
pub const FILES: [&str; 15] = [
    "01-normalize.json",
    "02-grid.json",
    "03-segments.json",
    "04-contours.json",
    "05-smoothed-contours.json",
    "06-skeleton.json",
    "07-pruned-skeleton.json",
    "08-paths.json",
    "09-initial-curves.json",
    "10-final-curves.json",
    "11-curves.json",
    "09b-refit-curves.json",
    "02b-bridges.json",
    "10e-polygon-curves.json",
    "10g-gap-curves.json",
];

fn put<T: serde::Serialize>(dir: &Path, name: &str, value: &T) -> Result<()> {
    let p = dir.join(name);
    let s = serde_json::to_string(value).context("serializing a stage")?;
    std::fs::write(&p, s).with_context(|| format!("cannot write {}", p.display()))
}

/// Writes every stage's output into `dir` (created if missing). Coordinates are unit-box
/// coordinates except `11-curves.json`; `01-normalize.json` holds the transform back.
pub fn write_stages(rec: &Reconstruction, dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    put(
        dir,
        FILES[0],
        &serde_json::json!({
            "transform": rec.normalized.transform,
            "extent": rec.normalized.extent,
            "depth_choice": rec.depth_choice,
        }),
    )?;
    put(dir, FILES[1], &rec.grid)?;
    put(dir, FILES[2], &rec.components)?;
    put(dir, FILES[3], &rec.boundaries)?;
    put(dir, FILES[4], &rec.smoothed)?;
    put(dir, FILES[5], &rec.skeleton)?;
    put(dir, FILES[6], &rec.pruned)?;
    put(dir, FILES[7], &rec.paths)?;
    put(dir, FILES[8], &rec.initial)?;
    put(dir, FILES[9], &rec.refined_curves)?;
    put(dir, FILES[10], &rec.curves)?;
    put(dir, FILES[11], &rec.refit_curves)?;
    put(dir, FILES[12], &rec.bridges)?;
    put(dir, FILES[13], &rec.polygon_curves)?;
    put(dir, FILES[14], &rec.gap_curves)?;
    Ok(())
}

/// Reads one stage file.
pub fn get<T: DeserializeOwned>(dir: &Path, name: &str) -> Result<T> {
    let p = dir.join(name);
    let s = std::fs::read_to_string(&p).with_context(|| format!("cannot read {}", p.display()))?;
    serde_json::from_str(&s).with_context(|| format!("{} is not a valid stage file", p.display()))
}

/// Reads the curves of a result document (`{"curves": [...]}`) or a bare curve list.
pub fn read_curves(text: &str) -> Result<Vec<Polyline>> {
    #[derive(serde::Deserialize)]
    struct Doc {
        curves: Vec<Polyline>,
    }
    let v: serde_json::Value = serde_json::from_str(text).context("not valid JSON")?;
    if v.is_array() {
        return serde_json::from_value(v).context("not a list of curves");
    }
    let d: Doc = serde_json::from_value(v).context("no valid 'curves' list")?;
    Ok(d.curves)
}

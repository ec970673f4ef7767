//! The JSON result format: `{"curves": [{"closed": true, "points": [[x, y], ...]}, ...],
//! "params": {...}, "stats": {...}}`. A closed curve does not repeat its first point.

use crate::geom::Polyline;
use crate::pipeline::Reconstruction;

/// The document written by `recurve reconstruct`.
#[derive(serde::Serialize)]
pub struct ResultDocument<'a> {
    /// The reconstructed curves in input coordinates.
    pub curves: &'a [Polyline],
    /// The parameters used.
    pub params: &'a crate::pipeline::UsedParams,
    /// Counts and timings.
    pub stats: &'a crate::pipeline::Stats,
}

/// Serializes a reconstruction's result document. Without `timings`, `stats.seconds` (wall
/// times, different on every run) is left out, so the same input always gives the same bytes.
pub fn to_json(rec: &Reconstruction, timings: bool) -> String {
    let doc = ResultDocument {
        curves: &rec.curves,
        params: &rec.params,
        stats: &rec.stats,
    };
    // Serializing plain structs of numbers and strings cannot fail.
    let mut v = match serde_json::to_value(&doc) {
        Ok(v) => v,
        Err(e) => return format!("{{\"error\": \"{e}\"}}"),
    };
    if !timings {
        if let Some(stats) = v.get_mut("stats").and_then(|s| s.as_object_mut()) {
            stats.remove("seconds");
        }
    }
    v.to_string()
}

/// One curve of [`layers_to_json`].
#[derive(serde::Serialize)]
struct LayerCurve<'a> {
    closed: bool,
    #[serde(skip_serializing_if = "Option::is_none")]
    z: Option<f64>,
    points: &'a [crate::geom::Point],
}

/// Serializes curves as `{"curves": [{"closed": .., "points": [[x, y], ...]}]}`; curves of a
/// slice layer also carry `"z"` (the layer height; `points` are then plane coordinates, see
/// [`Axis::project`](super::Axis::project)) and the document names the `"axis"`.
pub fn layers_to_json(layers: &[super::Layer]) -> String {
    let curves: Vec<LayerCurve> = layers
        .iter()
        .flat_map(|l| {
            l.curves.iter().map(|c| LayerCurve {
                closed: c.closed,
                z: l.height,
                points: &c.points,
            })
        })
        .collect();
    let axis = layers
        .iter()
        .find(|l| l.height.is_some())
        .map(|l| l.axis.name());
    let doc = serde_json::json!({ "axis": axis, "curves": curves });
    doc.to_string()
}

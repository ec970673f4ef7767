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

/// Serializes a reconstruction's result document.
pub fn to_json(rec: &Reconstruction) -> String {
    let doc = ResultDocument {
        curves: &rec.curves,
        params: &rec.params,
        stats: &rec.stats,
    };
    // Serializing plain structs of numbers and strings cannot fail.
    serde_json::to_string(&doc).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
}

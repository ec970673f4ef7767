//! # recurve — robust reconstruction of 2D curves from scattered noisy points
//!
//! An implementation of J. Wang et al., *Robust reconstruction of 2D curves from scattered
//! noisy point data*, Computer-Aided Design 50 (2014): points are binned into a uniform grid,
//! grouped into 8-connected segments (small ones dropped as outliers), the segments' boundaries
//! are traced and smoothed, the Voronoi skeleton of each boundary is pruned and split into
//! paths, the paths are pulled onto the points by circular neighbouring projection, and a
//! bilateral normal filter restores sharp corners. `ALGORITHM.md` (in the repository's shared
//! folder) restates every equation and our reading of each ambiguity; each stage module's
//! documentation says which reading it implements and where it deviates.
//!
//! ```
//! use recurve::{Params, Pipeline, Point};
//!
//! // 400 points on a circle of radius 1 with a little deterministic jitter.
//! let pts: Vec<Point> = (0..400)
//!     .map(|k| {
//!         let t = k as f64 * std::f64::consts::TAU / 400.0;
//!         let r = 1.0 + 0.01 * ((k * 7919) % 13) as f64 / 13.0;
//!         Point::new(r * t.cos(), r * t.sin())
//!     })
//!     .collect();
//! let rec = Pipeline::new(Params::default()).run(&pts)?;
//! assert_eq!(rec.curves.len(), 1);
//! assert!(rec.curves[0].closed);
//! # Ok::<(), recurve::Error>(())
//! ```
//!
//! Layout: [`geom`] (points, polylines, graphs), [`stages`] (one module per pipeline stage),
//! [`Pipeline`] and [`Reconstruction`], [`limits`] (resource bounds), [`metrics`] (the reference scorer's metrics), [`io`]
//! (file formats), [`synth`] (synthetic benchmark cases), [`tune`] (the parameter search
//! against a truth behind `recurve tune`).
//!
//! Cargo features (all off by default; the `recurve` CLI turns them all on) add the readers
//! and writers with heavy dependencies: `ply` (PLY clouds), `las` (LAS and LAZ clouds),
//! `image` (PNG, JPEG and TIFF thresholded into points), `dxf` (DXF output), and
//! `all-formats` for the four. Text, raw `f64`, `.npy`, GeoJSON, SVG, WKT and JSON need none.

#![deny(rustdoc::broken_intra_doc_links)]

pub mod error;
mod explain;
pub mod geom;
pub mod io;
pub mod limits;
pub mod metrics;
pub mod params;
pub mod pipeline;
pub mod stages;
pub mod synth;
#[cfg(test)]
mod test_util;
pub mod tune;

pub use error::{Error, InvariantError, Result};
pub use geom::{BBox, Graph, Point, Polyline};
pub use limits::ResourceEstimate;
pub use params::{
    FeatureParams, GridParams, MuMode, Params, PartitionParams, ProjectionParams, PruneParams,
    SegmentParams, SkeletonParams, SmoothParams,
};
pub use pipeline::{Pipeline, Reconstruction, StageTimes, Stats, UsedParams};

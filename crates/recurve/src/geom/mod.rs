//! Geometry primitives shared by every stage: [`Point`], [`BBox`], [`Polyline`].
//!
//! This module depends on nothing else in the crate. All coordinates are `f64`.

pub mod bucket_grid;
mod graph;
pub(crate) mod kdtree;
mod point;
mod polyline;
pub(crate) mod sort;

pub use graph::Graph;
pub use point::{BBox, Point};
pub use polyline::Polyline;
pub(crate) use polyline::{arc_lengths, line_intersection, point_at_arc, two_opt_shortens};

//! Geometry primitives shared by every stage: [`Point`], [`BBox`], [`Polyline`].
//!
//! This module depends on nothing else in the crate. All coordinates are `f64`.

mod point;
mod graph;
pub(crate) mod kdtree;
mod polyline;

pub use point::{BBox, Point};
pub use graph::Graph;
pub use polyline::Polyline;

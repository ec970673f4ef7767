//! The pipeline stages, one module each, in pipeline order (ALGORITHM.md §1).
//!
//! Each stage is a pure function from typed inputs to a typed output; [`crate::Pipeline`]
//! chains them and keeps every output in a [`crate::Reconstruction`].

pub mod boundary;
pub mod bridge;
pub mod components;
pub mod corners;
pub mod crossing;
pub mod crust;
pub mod density;
pub mod doubled;
pub mod estimate;
pub mod gaps;
pub mod grid;
pub mod interpolate;
pub mod junction;
pub mod medial_axis;
pub mod normalize;
pub mod normals;
pub mod partition;
pub mod pieces;
pub mod polish;
pub mod polygon;
pub mod projection;
pub mod prune;
pub mod resolution;
pub mod ridge;
pub mod ring;
pub mod smooth;
pub mod stray;
pub mod untangle;

//! Placeholder; replaced below.
pub mod geom;
pub mod metrics;

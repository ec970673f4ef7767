//! File formats. Stages never depend on this module.

pub mod json;
pub mod xy;

//! Stage 1 — normalization into the unit box (paper §3.1.1: "we scale the point data into a
//! unit bounding rectangle"), and its inverse for Stage 11.
//!
//! `offset` is the lower-left corner of the input's bounding box and `scale = 1 / max(width,
//! height)`, so the longer side becomes 1 and the aspect ratio is kept (ALGORITHM.md, Stage 1).
//! Cost O(N).

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::geom::{BBox, Point};

/// The uniform map from input coordinates to the unit box: `p' = (p − offset) · scale`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Transform {
    /// Subtracted from every input point (the input bounding box's lower-left corner).
    pub offset: Point,
    /// Multiplies every translated point (`1 / max(width, height)` of the input bbox).
    pub scale: f64,
}

impl Transform {
    /// Maps an input point into the unit box.
    #[inline]
    pub fn forward(&self, p: Point) -> Point {
        (p - self.offset) * self.scale
    }

    /// Maps a unit-box point back to input coordinates (Stage 11).
    #[inline]
    pub fn inverse(&self, p: Point) -> Point {
        p / self.scale + self.offset
    }

    /// Maps a unit-box length back to input units.
    #[inline]
    pub fn inverse_len(&self, l: f64) -> f64 {
        l / self.scale
    }
}

/// Output of Stage 1: the points in the unit box and the map that put them there.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Normalized {
    /// The input points mapped into `[0, 1] × [0, aspect]` (or `[0, aspect] × [0, 1]`).
    pub points: Vec<Point>,
    /// The map from input to unit coordinates.
    pub transform: Transform,
    /// Width and height of the normalized bounding box (the larger is 1).
    pub extent: Point,
}

/// Smallest accepted longer side of the input's bounding box: 10⁴ times the smallest normal
/// `f64` (2.2·10⁻³⁰⁸), so that `1/span` is finite and a detail of 10⁻⁴ of the span (a
/// fraction of a cell at the finest automatic grid) is still a normal number.
pub const MIN_SPAN: f64 = 1e-304;
/// Largest accepted longer side of the input's bounding box: 10⁴ below `f64::MAX`, so that
/// curves a few cells outside the box (grid padding, end extension) stay finite in input
/// coordinates and squared distances of unit-box points never overflow.
pub const MAX_SPAN: f64 = 1e304;

/// Scales `points` into the unit box.
///
/// Errors: [`Error::NonFinite`] for a NaN or infinite coordinate, [`Error::TooFewPoints`] when
/// there are fewer than 3 points or they all coincide, [`Error::SpanOutOfRange`] when the
/// longer side of their bounding box is outside [`MIN_SPAN`]`..=`[`MAX_SPAN`] (or overflows).
pub fn normalize(points: &[Point]) -> Result<Normalized> {
    // The first non-finite point (in parallel: `position_first` finds the same one).
    if let Some(index) = points
        .par_iter()
        .with_min_len(1 << 14)
        .position_first(|p| !p.is_finite())
    {
        return Err(Error::NonFinite { index });
    }
    if points.len() < 3 {
        return Err(Error::TooFewPoints {
            found: points.len(),
            needed: 3,
        });
    }
    let bbox = BBox::of_par(points).ok_or(Error::TooFewPoints {
        found: 0,
        needed: 3,
    })?;
    let side = bbox.width().max(bbox.height());
    if side == 0.0 {
        return Err(Error::TooFewPoints {
            found: 1,
            needed: 3,
        });
    }
    if !(MIN_SPAN..=MAX_SPAN).contains(&side) {
        return Err(Error::SpanOutOfRange {
            span: side,
            min: MIN_SPAN,
            max: MAX_SPAN,
        });
    }
    let scale = 1.0 / side;
    if !scale.is_finite() {
        return Err(Error::TooFewPoints {
            found: 1,
            needed: 3,
        });
    }
    let transform = Transform {
        offset: bbox.min,
        scale,
    };
    // In parallel (collected in order: the same points for any thread count).
    let points = points
        .par_iter()
        .with_min_len(1 << 14)
        .map(|&p| {
            let q = transform.forward(p);
            // Rounding can put a coordinate a hair outside [0, 1]; clamp so binning is exact.
            Point::new(q.x.clamp(0.0, 1.0), q.y.clamp(0.0, 1.0))
        })
        .collect();
    Ok(Normalized {
        points,
        transform,
        extent: Point::new(bbox.width() * scale, bbox.height() * scale),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_keeps_aspect() {
        let pts = vec![
            Point::new(10.0, 5.0),
            Point::new(14.0, 5.0),
            Point::new(12.0, 7.0),
        ];
        let n = normalize(&pts).unwrap();
        assert_eq!(n.extent, Point::new(1.0, 0.5));
        for (p, q) in pts.iter().zip(&n.points) {
            assert!(n.transform.inverse(*q).dist(*p) < 1e-12);
        }
    }

    #[test]
    fn rejects_degenerate_input() {
        assert!(matches!(normalize(&[]), Err(Error::TooFewPoints { .. })));
        let same = vec![Point::new(1.0, 1.0); 10];
        assert!(matches!(normalize(&same), Err(Error::TooFewPoints { .. })));
        // Regression (degenerate-input tests of issue 7): spans outside the f64 range were
        // reported as "too few distinct points".
        let tiny = [
            Point::ZERO,
            Point::new(1e-310, 0.0),
            Point::new(0.0, 1e-310),
        ];
        assert!(matches!(
            normalize(&tiny),
            Err(Error::SpanOutOfRange { .. })
        ));
        let wide = [Point::new(-1e308, 0.0), Point::new(1e308, 0.0), Point::ZERO];
        assert!(matches!(
            normalize(&wide),
            Err(Error::SpanOutOfRange { .. })
        ));
        let nan = vec![Point::new(0.0, 0.0), Point::new(f64::NAN, 1.0), Point::ZERO];
        assert!(matches!(
            normalize(&nan),
            Err(Error::NonFinite { index: 1 })
        ));
    }
}

//! Stage 5 — weighted Laplacian smoothing of the traced contours (paper §3.2, Eq. 3).
//!
//! Each vertex moves to the Gaussian-weighted mean of its two-ring `{v_{i−2}, …, v_{i+2}}`
//! (itself included), `W = G_σ(‖v_j − v_i‖)`. The extracted Eq. 3 shows "W v_j − v_i"; we read
//! it as W evaluated at the distance (ALGORITHM.md Stage 5). σ and the number of passes are
//! not stated: σ = 1 cell and 3 Jacobi passes ([`SmoothParams`] defaults). Straight runs stay
//! put; convex corners move ≈ ½ cell per pass; the two copies of a pinch vertex separate.
//!
//! Output coordinates are unit-box coordinates. Cost O(passes·B).

use crate::error::InvariantError;
use crate::geom::Point;
use crate::params::SmoothParams;
use crate::stages::boundary::{Boundaries, Contour};
use crate::stages::grid::OccupancyGrid;

/// A smoothed contour as a closed polygon (first vertex not repeated).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Polygon {
    /// Vertices in unit-box coordinates.
    pub verts: Vec<Point>,
    /// `true` for the segment's outer contour, `false` for a hole.
    pub is_outer: bool,
}

/// The smoothed contours of one segment: the outer one first.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct SegmentPolygons {
    /// Segment id.
    pub segment: u32,
    /// Outer polygon first, then the holes.
    pub polygons: Vec<Polygon>,
}

/// Output of Stage 5.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct SmoothedBoundaries {
    /// One entry per segment, in segment order.
    pub segments: Vec<SegmentPolygons>,
}

impl SmoothedBoundaries {
    /// Checks: finite coordinates, ≥ 3 vertices, exactly one outer polygon per segment, first.
    pub fn validate(&self) -> Result<(), InvariantError> {
        for s in &self.segments {
            let outers = s.polygons.iter().filter(|p| p.is_outer).count();
            if outers != 1 || !s.polygons.first().is_some_and(|p| p.is_outer) {
                return Err(InvariantError::new(
                    "smooth",
                    format!("segment {}: {outers} outer polygons", s.segment),
                ));
            }
            for p in &s.polygons {
                if p.verts.len() < 3 || p.verts.iter().any(|v| !v.is_finite()) {
                    return Err(InvariantError::new(
                        "smooth",
                        "degenerate or non-finite polygon",
                    ));
                }
            }
        }
        Ok(())
    }
}

/// Smooths one closed polygon in place (coordinates in cells).
pub fn laplacian(verts: &mut Vec<Point>, sigma: f64, passes: usize) {
    let n = verts.len();
    if n < 5 {
        return;
    }
    let inv = -1.0 / (2.0 * sigma * sigma);
    let mut next = verts.clone();
    for _ in 0..passes {
        for i in 0..n {
            let vi = verts[i];
            let mut acc = Point::ZERO;
            let mut wsum = 0.0;
            for o in [n - 2, n - 1, 0, 1, 2] {
                let vj = verts[(i + o) % n];
                let w = (vj.dist2(vi) * inv).exp();
                acc += vj * w;
                wsum += w;
            }
            next[i] = acc / wsum;
        }
        std::mem::swap(verts, &mut next);
    }
}

fn smooth_contour(c: &Contour, grid: &OccupancyGrid, p: &SmoothParams) -> Polygon {
    let mut v: Vec<Point> = c
        .verts
        .iter()
        .map(|q| Point::new(q[0] as f64, q[1] as f64))
        .collect();
    laplacian(&mut v, p.sigma_cells, p.passes);
    Polygon {
        verts: v.into_iter().map(|q| grid.vertex_pos(q.x, q.y)).collect(),
        is_outer: c.is_outer(),
    }
}

/// Smooths every contour of `bounds`.
pub fn smooth(bounds: &Boundaries, grid: &OccupancyGrid, p: &SmoothParams) -> SmoothedBoundaries {
    SmoothedBoundaries {
        segments: bounds
            .segments
            .iter()
            .map(|s| SegmentPolygons {
                segment: s.segment,
                polygons: std::iter::once(&s.outer)
                    .chain(&s.holes)
                    .map(|c| smooth_contour(c, grid, p))
                    .collect(),
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn straight_runs_stay_and_corners_move_in() {
        // A 6x6 square of unit steps.
        let mut v = Vec::new();
        for i in 0..6 {
            v.push(Point::new(i as f64, 0.0));
        }
        for j in 0..6 {
            v.push(Point::new(6.0, j as f64));
        }
        for i in (1..=6).rev() {
            v.push(Point::new(i as f64, 6.0));
        }
        for j in (1..=6).rev() {
            v.push(Point::new(0.0, j as f64));
        }
        let orig = v.clone();
        laplacian(&mut v, 1.0, 1);
        assert!(v[3].dist(orig[3]) < 1e-12, "mid-edge vertex moved");
        let corner = v[0];
        assert!(
            corner.x > 0.2 && corner.y > 0.2 && corner.x < 1.0,
            "{corner:?}"
        );
    }
}

//! Stage 2b — bridging sampling gaps (not in the paper; issue 4, sparse and non-uniform data).
//!
//! One cell size cannot fit a curve whose sampling spacing varies: cells fine enough for the
//! dense parts leave empty cells between consecutive samples of the sparse parts, the band
//! breaks there and `τ` removes the pieces (the paper's limitation, its Fig. 28). The density
//! scan picks a coarser grid when too much breaks, which blurs the dense parts, and on very
//! sparse data (a few dozen samples) no grid is both connected and fine enough.
//!
//! This stage links each sample at a loose end of the band to its neighbours along the curve
//! and marks the cells the link crosses as valid, so the band follows the samples whatever
//! the grid. A *loose end* is a cell with at most [`BridgeParams::max_cell_count`] points and
//! at most [`BridgeParams::max_neighbours`] occupied cells among its 8 neighbours: the end of
//! a broken chain of cells, or a lone sample (a thick band's cells, fringe included, have
//! more). For a point `p` in a loose end:
//! 1. its [`K`] nearest neighbours are found (the crate's k-d tree over all points);
//! 2. `p` is skipped when it is *isolated* — its 6th neighbour farther than half the distance
//!    `r₆` at which the estimated background holds 6 points (as in [`super::estimate`]) — so
//!    outliers do not link to each other, and when its neighbourhood is dense — its 6th
//!    neighbour within [`BridgeParams::dense_cells`] cells: a stray sample on the fringe of a
//!    noisy band, whose cells are joined through the band (on a sampled curve with a gap the
//!    6th neighbour is three samples away, three cells or more);
//! 3. the neighbours along the curve are the nearest one, `q₁`, and the nearest `q₂` on the
//!    other side (`(q₂ − p)·(q₁ − p) < 0`): on a sampled curve, the samples before and after;
//! 4. `p` is inside a curve only with both, and when its neighbourhood is a piece of curve:
//!    without a `q₂` within the bounds below (a stray sample past the end of a stroke has all
//!    its neighbours on one side), or when `p` and its `K` neighbours are not elongated (the
//!    smaller variance at most [`MAX_LINEARITY`] of the larger; a cloud whose noise exceeds
//!    the spacing is not), it makes no link;
//! 5. each link `p–qₖ` between cells that are not already joined — neither 8-adjacent nor
//!    connected through occupied cells inside the box spanned by the two cells, one cell of
//!    margin around it (the fringe of a noisy band is joined that way; a sampling gap is
//!    not) — is kept when it is at most [`BridgeParams::max_cells`] cells long and, for `q₂`,
//!    at most [`BridgeParams::max_ratio`] times `|p − q₁|` (the gap on one side of a sample is
//!    comparable to the gap on the other; the end of an open curve is not);
//! 6. the cells along the kept links become valid in Stage 3, whatever their counts.
//!
//! Nothing changes where the cells are well filled (dense data, the usual case): their
//! points are never queried. Cost: one tree over the points within a few cells of the loose
//! ends, `K` neighbours per loose-end point.

use rayon::prelude::*;

use crate::geom::kdtree::KdTree;
use crate::geom::Point;
use crate::stages::components::N8;
use crate::stages::estimate::{Estimates, ISOLATION_FRACTION};
use crate::stages::grid::OccupancyGrid;

/// Parameters of Stage 2b.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BridgeParams {
    /// Link sampling gaps at all. Default `true`.
    pub enabled: bool,
    /// Only points in cells with at most this many points are linked. Default
    /// [`BridgeParams::DEFAULT_MAX_CELL_COUNT`].
    pub max_cell_count: u32,
    /// ... and at most this many occupied cells among the cell's 8 neighbours. Default
    /// [`BridgeParams::DEFAULT_MAX_NEIGHBOURS`].
    pub max_neighbours: u32,
    /// ... and no 6th neighbour within this many cells. Default
    /// [`BridgeParams::DEFAULT_DENSE_CELLS`].
    pub dense_cells: f64,
    /// Links longer than this many cells are gaps in the curve, not in its sampling. Default
    /// [`BridgeParams::DEFAULT_MAX_CELLS`].
    pub max_cells: f64,
    /// The link to the far side may be at most this many times the near one. Default
    /// [`BridgeParams::DEFAULT_MAX_RATIO`].
    pub max_ratio: f64,
}

impl BridgeParams {
    /// Default of [`BridgeParams::max_cell_count`]: a cell with a few points is sparsely
    /// filled; a dense band's cells hold far more.
    pub const DEFAULT_MAX_CELL_COUNT: u32 = 3;
    /// Default of [`BridgeParams::max_neighbours`]: a cell inside a chain has two, one at an
    /// end, none when alone.
    pub const DEFAULT_MAX_NEIGHBOURS: u32 = 2;
    /// Default of [`BridgeParams::dense_cells`]: samples with a gap of more than a cell have
    /// their 6th neighbour at least 3 cells away.
    pub const DEFAULT_DENSE_CELLS: f64 = 2.0;
    /// Default of [`BridgeParams::max_cells`].
    pub const DEFAULT_MAX_CELLS: f64 = 4.0;
    /// Default of [`BridgeParams::max_ratio`]: jittered even sampling (±25 %) gives neighbour
    /// gaps up to 1.5/0.5 = 3 times each other.
    pub const DEFAULT_MAX_RATIO: f64 = 3.0;
}

impl Default for BridgeParams {
    fn default() -> Self {
        BridgeParams {
            enabled: true,
            max_cell_count: Self::DEFAULT_MAX_CELL_COUNT,
            max_neighbours: Self::DEFAULT_MAX_NEIGHBOURS,
            dense_cells: Self::DEFAULT_DENSE_CELLS,
            max_cells: Self::DEFAULT_MAX_CELLS,
            max_ratio: Self::DEFAULT_MAX_RATIO,
        }
    }
}

/// A neighbourhood is a piece of curve when the variance across it is at most this fraction
/// of the variance along it (standard deviations in a ratio of 1 : 2.2). For noisy samples
/// `σ` off a curve sampled every `s`, 9 samples give about `σ² / (6.7 s²)`: samples
/// spaced more than about the noise (`σ ≲ 1.2 s`) pass; a cloud whose noise exceeds the
/// spacing does not. (Measured on the shared cases: 0.1 lost the non-uniform glyph links,
/// 0.3 joined the non-uniform A but linked through a 5 %-noise star with outliers.)
pub const MAX_LINEARITY: f64 = 0.2;

/// Whether `pts` lie along a line: the smaller eigenvalue of their covariance is at most
/// [`MAX_LINEARITY`] times the larger.
fn linear(pts: impl Iterator<Item = Point>) -> bool {
    let (mut n, mut sx, mut sy, mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for q in pts {
        n += 1.0;
        sx += q.x;
        sy += q.y;
        sxx += q.x * q.x;
        sxy += q.x * q.y;
        syy += q.y * q.y;
    }
    if n < 3.0 {
        return true;
    }
    let (mx, my) = (sx / n, sy / n);
    let (a, b, c) = (sxx / n - mx * mx, sxy / n - mx * my, syy / n - my * my);
    let mean = 0.5 * (a + c);
    let diff = (0.25 * (a - c) * (a - c) + b * b).sqrt();
    let (hi, lo) = (mean + diff, (mean - diff).max(0.0));
    lo <= MAX_LINEARITY * hi
}

/// Neighbours queried per point.
pub const K: usize = 8;

/// Output of Stage 2b.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct Bridges {
    /// The links kept, unit-box coordinates (each once).
    pub links: Vec<(Point, Point)>,
    /// Row-major indices of the cells the links cross, ascending, each once.
    pub cells: Vec<u32>,
    /// Points whose neighbours were queried.
    pub queried: usize,
}

/// Links the sampling gaps of unit-box `points` binned in `grid` (see the module doc).
pub fn bridge(
    points: &[Point],
    grid: &OccupancyGrid,
    est: &Estimates,
    params: &BridgeParams,
) -> Bridges {
    let h = grid.h;
    // Loose ends are a property of cells: test each occupied cell once, then take its points.
    let occupied = |c: usize| grid.counts[c] > 0;
    let loose_end = |c: usize| {
        let (i, j) = ((c % grid.nx) as i64, (c / grid.nx) as i64);
        // Points never fall in the one-cell border (`cell_of`), so the neighbours exist.
        occupied(c)
            && grid.counts[c] <= params.max_cell_count
            && N8
                .iter()
                .filter(|&&(a, b)| occupied(grid.index((i + a) as usize, (j + b) as usize)))
                .count() as u32
                <= params.max_neighbours
    };
    let loose: Vec<usize> = if params.enabled {
        (0..grid.nx * grid.ny).filter(|&c| loose_end(c)).collect()
    } else {
        Vec::new()
    };
    let candidates: Vec<usize> = loose
        .iter()
        .flat_map(|&c| grid.points_in(c).iter().map(|&i| i as usize))
        .collect();
    if candidates.is_empty() || points.len() < 3 {
        return Bridges::default();
    }
    // The tree holds only the points of the cells within `reach` cells of a candidate: the
    // neighbours that decide anything (links of at most `max_cells`, the dense test at
    // `dense_cells`) are all there, and a full tree cost 0.25 s at 1M points for a handful
    // of candidates. Beyond the reach the k-th distances are upper bounds; the isolation test
    // then reads them as they are.
    let reach = params.max_cells.max(params.dense_cells).ceil() as usize + 1;
    let mut near_cell = vec![false; grid.nx * grid.ny];
    for &c in &loose {
        let (ci, cj) = (c % grid.nx, c / grid.nx);
        for j in cj.saturating_sub(reach)..=(cj + reach).min(grid.ny - 1) {
            for i in ci.saturating_sub(reach)..=(ci + reach).min(grid.nx - 1) {
                near_cell[grid.index(i, j)] = true;
            }
        }
    }
    let subset: Vec<u32> = (0..grid.nx * grid.ny)
        .filter(|&c| near_cell[c])
        .flat_map(|c| grid.points_in(c).iter().copied())
        .collect();
    let tree = KdTree::new(
        subset
            .iter()
            .map(|&i| (points[i as usize].x, points[i as usize].y)),
    );
    let r6 = if est.background_density > 0.0 {
        (6.0 / (std::f64::consts::PI * est.background_density)).sqrt()
    } else {
        f64::INFINITY
    };
    let isolated2 = (ISOLATION_FRACTION * r6).powi(2);
    let dense2 = (params.dense_cells * h).powi(2);
    let hi2 = (params.max_cells * h).powi(2);
    let apart = |a: Point, b: Point| !joined(grid, grid.cell_of(a), grid.cell_of(b));
    let ratio2 = params.max_ratio * params.max_ratio;
    let mut links: Vec<(u32, u32)> = candidates
        .par_iter()
        .with_min_len(256)
        .flat_map_iter(|&i| {
            let p = points[i];
            let mut buf = [(0.0f64, 0usize); K + 1];
            let got = tree.nearest(p.x, p.y, &mut buf);
            for b in &mut buf[..got] {
                b.1 = subset[b.1] as usize;
            }
            let mut out = [None, None];
            // buf[0] is p itself (or a duplicate of it).
            if got < 3 || (got > 6 && (buf[6].0 > isolated2 || buf[6].0 <= dense2)) {
                return out.into_iter().flatten();
            }
            let (d1, q1) = buf[1];
            let u = points[q1] - p;
            let far = buf[2..got]
                .iter()
                .find(|&&(_, q)| (points[q] - p).dot(u) < 0.0)
                .copied();
            // Only a sample with neighbours on both sides is inside a curve: a stray sample
            // past the end of a stroke has them all on one side.
            let Some((_, q2)) = far.filter(|&(d2, _)| d2 <= hi2 && d2 <= ratio2 * d1) else {
                return out.into_iter().flatten();
            };
            // The neighbourhood must be a curve, not a noisy cloud.
            if !linear(buf[..got].iter().map(|&(_, q)| points[q])) {
                return out.into_iter().flatten();
            };
            if apart(p, points[q1]) {
                out[0] = Some(ordered(i, q1));
            }
            if apart(p, points[q2]) {
                out[1] = Some(ordered(i, q2));
            }
            out.into_iter().flatten()
        })
        .collect();
    links.sort_unstable();
    links.dedup();
    let mut cells = Vec::new();
    for &(a, b) in &links {
        let (p, q) = (points[a as usize], points[b as usize]);
        // Samples every quarter cell: consecutive samples fall in the same or 8-adjacent cells.
        let steps = (p.dist(q) / (0.25 * h)).ceil().max(1.0) as usize;
        for s in 0..=steps {
            let t = s as f64 / steps as f64;
            let (ci, cj) = grid.cell_of(p + (q - p) * t);
            cells.push(grid.index(ci, cj) as u32);
        }
    }
    cells.sort_unstable();
    cells.dedup();
    Bridges {
        links: links
            .iter()
            .map(|&(a, b)| (points[a as usize], points[b as usize]))
            .collect(),
        cells,
        queried: candidates.len(),
    }
}

/// Whether cells `a` and `b` are 8-adjacent or connected through occupied cells of the box
/// they span, grown by one cell (a flood fill over at most (4 + 3)² cells for the longest
/// link).
fn joined(grid: &OccupancyGrid, a: (usize, usize), b: (usize, usize)) -> bool {
    if a.0.abs_diff(b.0) <= 1 && a.1.abs_diff(b.1) <= 1 {
        return true;
    }
    let i0 = a.0.min(b.0).saturating_sub(1);
    let j0 = a.1.min(b.1).saturating_sub(1);
    let i1 = (a.0.max(b.0) + 1).min(grid.nx - 1);
    let j1 = (a.1.max(b.1) + 1).min(grid.ny - 1);
    let w = i1 - i0 + 1;
    let mut seen = vec![false; w * (j1 - j0 + 1)];
    let mut stack = vec![a];
    seen[(a.1 - j0) * w + (a.0 - i0)] = true;
    while let Some((i, j)) = stack.pop() {
        for (di, dj) in N8 {
            let (ni, nj) = (i as i64 + di, j as i64 + dj);
            if ni < i0 as i64 || nj < j0 as i64 || ni > i1 as i64 || nj > j1 as i64 {
                continue;
            }
            let (ni, nj) = (ni as usize, nj as usize);
            if (ni, nj) == b {
                return true;
            }
            let k = (nj - j0) * w + (ni - i0);
            if !seen[k] && grid.counts[grid.index(ni, nj)] > 0 {
                seen[k] = true;
                stack.push((ni, nj));
            }
        }
    }
    false
}

fn ordered(a: usize, b: usize) -> (u32, u32) {
    (a.min(b) as u32, a.max(b) as u32)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stages::{estimate, grid};

    #[test]
    fn sparse_circle_becomes_one_ring_of_cells() {
        // 24 samples on a circle of radius 0.35 (spacing 0.092) on a grid of h = 0.05: about
        // one empty cell between consecutive samples.
        let pts: Vec<Point> = (0..24)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / 24.0;
                Point::new(0.5 + 0.35 * t.cos(), 0.5 + 0.35 * t.sin())
            })
            .collect();
        let ext = Point::new(1.0, 1.0);
        let g = grid::build(&pts, ext, 20, 1 << 20).unwrap();
        let est = estimate::estimate(&pts, ext);
        let b = bridge(&pts, &g, &est, &BridgeParams::default());
        // Consecutive samples in 8-adjacent cells need no link; all others get one.
        assert!((12..=24).contains(&b.links.len()), "{:?}", b.links);
        let c = crate::stages::components::segment_linked(&g, 3.0, 3.0, 1, &b.cells, true);
        assert_eq!(c.segments.len(), 1);
        let bd = crate::stages::boundary::trace(&c);
        assert_eq!(bd.segments[0].holes.len(), 1, "the ring keeps its hole");
        // Without the links the samples are 24 cells of their own.
        let none = crate::stages::components::segment(&g, 3.0, 3.0, 1);
        assert_eq!(none.segments.len(), 0);
    }

    #[test]
    fn dense_cells_and_isolated_points_are_left_alone() {
        // A dense line (many points per cell) and a few far-apart points with a background
        // estimate that makes them isolated.
        let mut pts: Vec<Point> = (0..2000)
            .map(|k| Point::new(0.1 + 0.8 * k as f64 / 1999.0, 0.5))
            .collect();
        pts.extend(
            [(0.1, 0.1), (0.2, 0.12), (0.3, 0.1), (0.9, 0.9)].map(|(x, y)| Point::new(x, y)),
        );
        let ext = Point::new(1.0, 1.0);
        let g = grid::build(&pts, ext, 40, 1 << 20).unwrap();
        let est = Estimates {
            background_density: 10.0,
            ..estimate::estimate(&pts, ext)
        };
        let b = bridge(&pts, &g, &est, &BridgeParams::default());
        assert!(b.links.is_empty(), "{:?}", b.links);
        // The 4 lone points and the line's last point (x = 0.9 starts a cell of its own).
        assert_eq!(b.queried, 5);
    }
}

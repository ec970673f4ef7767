//! Points sorted into the cells of a uniform grid (a counting sort), with exact k-nearest-
//! neighbour distances.
//!
//! The density scan (`stages::density`) needs the 6-NN distance of a subsample against *all*
//! points, and then one count per scale over all points. A k-d tree over every point cost more
//! than everything else of the scan at 4M points (a median selection per level and node); this
//! grid is built in two passes over the points, answers the same queries by searching rings of
//! cells outward, and leaves the points in row-major cell order, so a later pass that bins
//! them into any other grid touches only a few rows of it at a time (the scan's counts
//! became cache-friendly).
//!
//! Strongly clustered points (a cell holding a large share of them) make ring searches slow;
//! [`BucketGrid::knn_cost`] estimates the cost first so that a caller can fall back to the k-d
//! tree.

use rayon::prelude::*;

use super::{BBox, Point};

/// Target points per cell (over the bounding box; denser parts of the data hold more).
const POINTS_PER_CELL: f64 = 2.0;
/// Points per band of rows in the two-pass sort of [`BucketGrid::new`] (a band's points and
/// cells stay in the cache).
const BAND_POINTS: usize = 1 << 14;
/// At most this many cells per side.
const MAX_SIDE: usize = 1 << 13;
/// A ring search stops once the k-th distance is below the distance to the unsearched cells
/// less this fraction of the largest coordinate: the cell of a point is computed with
/// rounding, so the geometric bound holds only up to a few units in the last place of the
/// coordinates (~1e-16 of them); the slack only ever costs one more ring.
const RING_BOUND_SLACK: f64 = 1e-12;
/// Fewer points than this are sorted by one thread in [`BucketGrid::new`].
const PAR_MIN_POINTS: usize = 1 << 16;
/// Largest `k` of [`BucketGrid::kth_dist2`].
pub const K_MAX: usize = 16;

/// Points sorted into the cells of a uniform grid over their bounding box.
pub struct BucketGrid {
    /// Lower-left corner of the grid.
    origin: Point,
    /// Inverse cell side.
    inv: f64,
    /// Cell side.
    side: f64,
    /// Absolute slack of the ring bound (see [`RING_BOUND_SLACK`]).
    slack: f64,
    nx: usize,
    ny: usize,
    /// The points of cell `c` (row-major) are `points[start[c]..start[c + 1]]`, in input order.
    start: Vec<u32>,
    points: Vec<Point>,
}

impl BucketGrid {
    /// Sorts `points` (finite, at most `u32::MAX`) into about `len / 2` cells.
    pub fn new(points: &[Point]) -> BucketGrid {
        // Parts of the points for the band sort below (in order: the same result for any
        // count).
        let parts = if points.len() >= PAR_MIN_POINTS {
            rayon::current_num_threads().max(1)
        } else {
            1
        };
        let (lo, hi) = BBox::of_par(points).map_or((Point::ZERO, Point::ZERO), |b| (b.min, b.max));
        let (w, h) = (hi.x - lo.x, hi.y - lo.y);
        let cells = (points.len() as f64 / POINTS_PER_CELL).max(1.0);
        // Square cells of area (w·h)/cells; a degenerate box (a line of points) gets cells of
        // its length/cells.
        let mut side = if w > 0.0 && h > 0.0 {
            (w * h / cells).sqrt()
        } else {
            w.max(h) / cells
        };
        if !(side > 0.0) {
            side = 1.0;
        }
        side = side.max(w.max(h) / MAX_SIDE as f64);
        let dim = |e: f64| (((e / side).floor() as usize) + 1).clamp(1, MAX_SIDE);
        let (nx, ny) = (dim(w), dim(h));
        let mut g = BucketGrid {
            origin: lo,
            inv: 1.0 / side,
            side,
            slack: RING_BOUND_SLACK
                * (lo.x.abs().max(lo.y.abs()).max(hi.x.abs()).max(hi.y.abs()) + side),
            nx,
            ny,
            start: Vec::new(),
            points: Vec::new(),
        };
        // A counting sort scattered straight into the final array writes all over it (a cache
        // miss per point at 4M points); instead the points go first into bands of rows (a
        // few hundred write streams), then each band, small enough for the cache, is sorted
        // by cell in place (bands in parallel; each band's slice of the arrays is its own,
        // so the result does not depend on the thread count). Stable: each cell's points stay
        // in input order. Cells are recomputed rather than stored (cheaper than the memory).
        // Measured (4M points, one thread, CPU time): 0.24–0.29 s scattered directly, 0.14 s
        // through the bands.
        let bands = (points.len() / BAND_POINTS).clamp(1, ny);
        let rows_per_band = ny.div_ceil(bands);
        let bands = ny.div_ceil(rows_per_band);
        let band_cells = rows_per_band * nx;
        // The points into bands in parts (`sort::counting_sort`: the layout of one pass in
        // input order).
        let grid = &g;
        let (band_start, mut sorted) = super::sort::counting_sort(
            points,
            bands,
            parts,
            |&p| grid.cell_of(p) / band_cells,
            |_, &p| p,
        );
        let mut start = vec![0u32; nx * ny + 1];
        // Each band's own slices of `start` (its cells) and `sorted` (its points).
        let mut jobs = Vec::with_capacity(bands);
        let (mut start_rest, mut sorted_rest) = (&mut start[..nx * ny], &mut sorted[..]);
        for b in 0..bands {
            let cells = band_cells.min(start_rest.len());
            let (s, rest) = start_rest.split_at_mut(cells);
            start_rest = rest;
            let (o, rest) = sorted_rest.split_at_mut(band_start[b + 1] - band_start[b]);
            sorted_rest = rest;
            jobs.push((b, s, o));
        }
        let grid = &g;
        jobs.into_par_iter().for_each(|(b, starts, band)| {
            let first_cell = b * band_cells;
            for &p in band.iter() {
                starts[grid.cell_of(p) - first_cell] += 1;
            }
            // Exclusive prefix sums.
            let mut acc = 0u32;
            for s in starts.iter_mut() {
                let n = *s;
                *s = acc;
                acc += n;
            }
            let mut fill: Vec<u32> = starts.to_vec();
            let items = band.to_vec();
            for p in items {
                let slot = &mut fill[grid.cell_of(p) - first_cell];
                band[*slot as usize] = p;
                *slot += 1;
            }
            let base = band_start[b] as u32;
            for s in starts.iter_mut() {
                *s += base;
            }
        });
        start[nx * ny] = points.len() as u32;
        g.start = start;
        g.points = sorted;
        g
    }

    /// `(i, j)` of the cell holding `p` (clamped into the grid).
    #[inline]
    fn cell_ij(&self, p: Point) -> (usize, usize) {
        let i = (((p.x - self.origin.x) * self.inv) as usize).min(self.nx - 1);
        let j = (((p.y - self.origin.y) * self.inv) as usize).min(self.ny - 1);
        (i, j)
    }

    /// Row-major index of the cell holding `p` (clamped into the grid): sorting queries by
    /// it makes consecutive ring searches read neighbouring memory.
    #[inline]
    pub fn cell_of(&self, p: Point) -> usize {
        let (i, j) = self.cell_ij(p);
        j * self.nx + i
    }

    /// The points in row-major cell order (each cell's points in input order).
    pub fn points(&self) -> &[Point] {
        &self.points
    }

    #[inline]
    fn cell_points(&self, i: usize, j: usize) -> &[Point] {
        let c = j * self.nx + i;
        &self.points[self.start[c] as usize..self.start[c + 1] as usize]
    }

    /// The points a ring search for each of `queries` reads at least (those of the 3 × 3
    /// cells around it), summed: a cost estimate, high when the points are clustered.
    pub fn knn_cost(&self, queries: impl Iterator<Item = Point>) -> u64 {
        queries
            .map(|q| {
                let (i, j) = self.cell_ij(q);
                let (i0, i1) = (i.saturating_sub(1), (i + 1).min(self.nx - 1));
                let mut n = 0u64;
                for jj in j.saturating_sub(1)..=(j + 1).min(self.ny - 1) {
                    let a = self.start[jj * self.nx + i0];
                    let b = self.start[jj * self.nx + i1 + 1];
                    n += (b - a) as u64;
                }
                n
            })
            .sum()
    }

    /// The `k`-th smallest squared distance from `q` to the points (`q` itself counts if it
    /// is one of them), or `None` when there are fewer than `k` points or `k` is 0 or above
    /// [`K_MAX`]. The same value as any exact search computing `dx² + dy²` with
    /// `dx = x − q.x`, `dy = y − q.y`.
    pub fn kth_dist2(&self, q: Point, k: usize) -> Option<f64> {
        self.nearest(q, k).map(|(best, _)| best[k - 1])
    }

    /// The `k` nearest points to `q` and their squared distances, ascending, in the first `k`
    /// entries (the rest infinite distances); `None` as for [`BucketGrid::kth_dist2`]. Points
    /// at equal distances come in an order that depends only on the points, not on threads.
    pub fn nearest(&self, q: Point, k: usize) -> Option<([f64; K_MAX], [Point; K_MAX])> {
        if k == 0 || k > K_MAX || self.points.len() < k {
            return None;
        }
        // The k smallest squared distances seen, ascending, and their points.
        let mut best = [f64::INFINITY; K_MAX];
        let mut near = [Point::ZERO; K_MAX];
        let mut count = 0usize;
        let (ci, cj) = self.cell_ij(q);
        let mut visit = |pts: &[Point], best: &mut [f64], count: &mut usize| {
            for p in pts {
                let (dx, dy) = (p.x - q.x, p.y - q.y);
                let d2 = dx * dx + dy * dy;
                if *count < k || d2 < best[k - 1] {
                    let mut s = (*count).min(k - 1);
                    while s > 0 && best[s - 1] > d2 {
                        best[s] = best[s - 1];
                        near[s] = near[s - 1];
                        s -= 1;
                    }
                    best[s] = d2;
                    near[s] = *p;
                    *count = (*count + 1).min(k);
                }
            }
        };
        let (ci, cj) = (ci as isize, cj as isize);
        let (nx, ny) = (self.nx as isize, self.ny as isize);
        for r in 0isize.. {
            // Ring r: the cells at Chebyshev distance r from (ci, cj).
            let (i0, i1, j0, j1) = (ci - r, ci + r, cj - r, cj + r);
            if i0 < 0 && j0 < 0 && i1 >= nx && j1 >= ny {
                break;
            }
            for j in j0.max(0)..=j1.min(ny - 1) {
                if j == j0 || j == j1 {
                    for i in i0.max(0)..=i1.min(nx - 1) {
                        visit(
                            self.cell_points(i as usize, j as usize),
                            &mut best,
                            &mut count,
                        );
                    }
                } else {
                    for i in [i0, i1] {
                        if (0..nx).contains(&i) {
                            visit(
                                self.cell_points(i as usize, j as usize),
                                &mut best,
                                &mut count,
                            );
                        }
                    }
                }
            }
            if count == k {
                // Every unsearched point lies outside the square of cells i0..=i1 × j0..=j1 (a
                // side beyond the grid has none).
                let (x0, y0) = (self.origin.x, self.origin.y);
                let s = self.side;
                let gap = |inside: bool, d: f64| if inside { d } else { f64::INFINITY };
                let bound = gap(i0 > 0, q.x - (x0 + i0 as f64 * s))
                    .min(gap(i1 < nx - 1, x0 + (i1 + 1) as f64 * s - q.x))
                    .min(gap(j0 > 0, q.y - (y0 + j0 as f64 * s)))
                    .min(gap(j1 < ny - 1, y0 + (j1 + 1) as f64 * s - q.y))
                    - self.slack;
                if bound > 0.0 && best[k - 1] <= bound * bound {
                    break;
                }
            }
        }
        (count == k).then_some((best, near))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute(pts: &[Point], q: Point, k: usize) -> f64 {
        let mut d: Vec<f64> = pts
            .iter()
            .map(|p| {
                let (dx, dy) = (p.x - q.x, p.y - q.y);
                dx * dx + dy * dy
            })
            .collect();
        d.sort_by(f64::total_cmp);
        d[k - 1]
    }

    #[test]
    fn the_sort_is_the_same_on_one_thread_and_several() {
        // Above PAR_MIN_POINTS the bounding box and the band scatter run in parts; the
        // layout must be that of one pass in input order (a stable sort by cell).
        let pts = crate::test_util::uniform_points(3 * PAR_MIN_POINTS, 0.5, 5);
        let sort = |threads: usize| crate::test_util::on_threads(threads, || BucketGrid::new(&pts));
        let (one, three) = (sort(1), sort(3));
        assert_eq!(one.points, three.points);
        assert_eq!(one.start, three.start);
        // Stable by cell: cells ascend, and within a cell the input order is kept.
        let rank: std::collections::HashMap<(u64, u64), usize> = pts
            .iter()
            .enumerate()
            .map(|(k, p)| ((p.x.to_bits(), p.y.to_bits()), k))
            .collect();
        for w in three.points.windows(2) {
            let (a, b) = (three.cell_of(w[0]), three.cell_of(w[1]));
            assert!(
                a < b
                    || (a == b
                        && rank[&(w[0].x.to_bits(), w[0].y.to_bits())]
                            < rank[&(w[1].x.to_bits(), w[1].y.to_bits())])
            );
        }
    }

    #[test]
    fn kth_distances_match_brute_force() {
        let mut lcg = crate::test_util::Lcg(99);
        let mut pts: Vec<Point> = (0..3000)
            .map(|_| {
                let t = std::f64::consts::TAU * lcg.next_f64();
                let r = 0.3 + 0.01 * lcg.next_f64();
                Point::new(0.5 + r * t.cos(), 0.4 + r * t.sin())
            })
            .collect();
        // Sparse outliers, a tight cluster, duplicates and an axis-aligned run.
        pts.extend((0..100).map(|_| Point::new(lcg.next_f64(), 0.8 * lcg.next_f64())));
        pts.extend((0..50).map(|k| Point::new(0.2 + 1e-9 * k as f64, 0.2)));
        pts.extend(std::iter::repeat_n(Point::new(0.7, 0.1), 30));
        pts.extend((0..200).map(|k| Point::new(k as f64 / 200.0, 0.75)));
        let g = BucketGrid::new(&pts);
        assert_eq!(g.points().len(), pts.len());
        for (n, &q) in pts.iter().enumerate().step_by(7) {
            for k in [1, 2, 7, K_MAX] {
                assert_eq!(
                    g.kth_dist2(q, k),
                    Some(brute(&pts, q, k)),
                    "point {n}, k {k}"
                );
            }
        }
        // Queries off the points and outside the box.
        for q in [
            Point::new(-1.0, 3.0),
            Point::new(0.5, 0.4),
            Point::new(2.0, -0.5),
        ] {
            assert_eq!(g.kth_dist2(q, 7), Some(brute(&pts, q, 7)));
        }
        assert_eq!(g.kth_dist2(Point::ZERO, pts.len() + 1), None);
    }

    #[test]
    fn degenerate_sets() {
        // One point repeated, a vertical line, two points.
        for pts in [
            vec![Point::new(0.3, 0.3); 20],
            (0..40).map(|k| Point::new(0.5, k as f64 * 0.01)).collect(),
            vec![Point::new(0.0, 0.0), Point::new(1.0, 1.0)],
        ] {
            let g = BucketGrid::new(&pts);
            for &q in &pts {
                for k in 1..=pts.len().min(9) {
                    assert_eq!(g.kth_dist2(q, k), Some(brute(&pts, q, k)));
                }
            }
        }
        assert_eq!(BucketGrid::new(&[]).kth_dist2(Point::ZERO, 1), None);
    }
}

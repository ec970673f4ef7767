//! The segmentation of [`segment`](super::segment) reduced to its totals, computed on runs of
//! cells instead of cells: what the density scan measures at each of its scales.
//!
//! [`segment`](super::segment) labels every cell twice by flood fill (the void components for
//! hole filling, then the segments) and sorts each segment's cells; on the scan's finest
//! grids (up to 8M cells at 4M points, most of them void) that was the largest cost of the
//! scan. Here each grid row is cut into maximal runs of valid and of void cells, and the
//! components are unions of runs (union-find over the runs that touch in neighbouring rows):
//! the same components, so the same sizes and point counts, at the cost of one pass over the
//! counts plus one step per run. Measured on the 4M-point glyph's finest scan grid (8.2M
//! cells, 1.3M runs; one thread, CPU time): 0.43 s by flood fill, 0.11 s here.

use crate::stages::grid::OccupancyGrid;

/// The kept segments' sizes and point counts, and the totals of [`Components`](super::Components),
/// without labels or cell lists.
#[derive(Clone, Debug, PartialEq)]
pub struct SegmentSummary {
    /// The kept segments, in the order of [`Components::segments`](super::Components::segments)
    /// (of each segment's lowest cell index).
    pub segments: Vec<SegmentSize>,
    /// Number of segments removed as outliers (fewer than `τ` cells).
    pub removed_segments: usize,
    /// Input points that fell in removed segments.
    pub removed_points: usize,
    /// Void cells filled as small enclosed holes.
    pub filled_cells: usize,
    /// The `τ` applied.
    pub tau: f64,
    /// Minimum points per valid cell applied.
    pub min_points: u32,
    /// Estimated background (outlier) points per cell (0 from [`summarize`]; set by
    /// [`summarize_with`](super::summarize_with)).
    pub background_rate: f64,
    /// Input points in occupied cells below `min_points`.
    pub sparse_points: usize,
}

/// Size of one kept segment.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SegmentSize {
    /// Cells (filled holes included).
    pub cells: usize,
    /// Input points in its cells.
    pub points: usize,
}

/// A maximal run of cells `start..end` of one row, all valid or all void.
#[derive(Clone, Copy)]
struct Run {
    start: u32,
    end: u32,
    points: u64,
    valid: bool,
}

/// Union-find over run indices (path halving; the smaller index becomes the root).
struct Forest(Vec<u32>);

impl Forest {
    fn root(&mut self, mut a: u32) -> u32 {
        while self.0[a as usize] != a {
            let up = self.0[self.0[a as usize] as usize];
            self.0[a as usize] = up;
            a = up;
        }
        a
    }

    fn union(&mut self, a: u32, b: u32) {
        let (a, b) = (self.root(a), self.root(b));
        if a != b {
            let (lo, hi) = if a < b { (a, b) } else { (b, a) };
            self.0[hi as usize] = lo;
        }
    }
}

/// The components of the `member` runs: `runs` holds the runs of every row, row `j`'s being
/// `runs[rows[j]..rows[j + 1]]` (sorted by `start`, disjoint), and runs of neighbouring rows
/// are joined when they share a column, or with `diagonal` also when they meet at a corner.
fn connect(runs: &[Run], rows: &[usize], member: impl Fn(&Run) -> bool, diagonal: bool) -> Forest {
    let mut forest = Forest((0..runs.len() as u32).collect());
    let grow = u32::from(diagonal);
    for j in 1..rows.len().saturating_sub(1) {
        let (prev, cur) = (rows[j - 1]..rows[j], rows[j]..rows[j + 1]);
        let mut first = prev.start;
        for b in cur {
            let rb = runs[b];
            if !member(&rb) {
                continue;
            }
            // Runs of the previous row ending (grown by one cell with `diagonal`) at or before
            // rb.start cannot touch rb nor any later run of its row.
            while first < prev.end && runs[first].end + grow <= rb.start {
                first += 1;
            }
            let mut a = first;
            while a < prev.end && runs[a].start < rb.end + grow {
                if member(&runs[a]) {
                    forest.union(a as u32, b as u32);
                }
                a += 1;
            }
        }
    }
    forest
}

/// Segments the cells of `grid` holding at least `min_points` points, removes segments with
/// fewer than `tau` cells and fills enclosed holes smaller than `fill_holes_below` cells, as
/// [`segment`](super::segment) does, and returns the totals only: every count equals the
/// corresponding one of `segment` on the same grid.
pub fn summarize(
    grid: &OccupancyGrid,
    tau: f64,
    fill_holes_below: f64,
    min_points: u32,
) -> SegmentSummary {
    let (nx, ny) = (grid.nx, grid.ny);
    let m = min_points.max(1);
    // Runs of every row, row by row; `rows[j]..rows[j + 1]` are row j's.
    let mut runs: Vec<Run> = Vec::new();
    let mut rows = Vec::with_capacity(ny + 1);
    rows.push(0usize);
    for row in grid.counts.chunks_exact(nx.max(1)).take(ny) {
        // One branch per cell, taken only where a run ends (the nested loop this replaced
        // cost 6 ns per cell on the 4M-point glyph's finest scan grid).
        let mut open = Run {
            start: 0,
            end: 0,
            points: 0,
            valid: row.first().is_some_and(|&c| c >= m),
        };
        for (i, &c) in row.iter().enumerate() {
            let valid = c >= m;
            if valid != open.valid {
                open.end = i as u32;
                runs.push(open);
                open = Run {
                    start: i as u32,
                    end: 0,
                    points: 0,
                    valid,
                };
            }
            open.points += c as u64;
        }
        open.end = nx as u32;
        if nx > 0 {
            runs.push(open);
        }
        rows.push(runs.len());
    }
    let sparse_points: u64 = runs.iter().filter(|r| !r.valid).map(|r| r.points).sum();

    // Fill the small enclosed void components (4-connected: void runs sharing a column).
    let mut filled_cells = 0usize;
    if fill_holes_below > 0.0 {
        let mut forest = connect(&runs, &rows, |r| !r.valid, false);
        // Per root: cells, and whether the component reaches the grid border.
        let mut size = vec![0usize; runs.len()];
        let mut border = vec![false; runs.len()];
        for j in 0..ny {
            for (k, r) in runs.iter().enumerate().take(rows[j + 1]).skip(rows[j]) {
                if r.valid {
                    continue;
                }
                let root = forest.root(k as u32) as usize;
                size[root] += (r.end - r.start) as usize;
                border[root] |= j == 0 || j + 1 == ny || r.start == 0 || r.end as usize == nx;
            }
        }
        for (k, r) in runs.iter_mut().enumerate() {
            if r.valid {
                continue;
            }
            let root = forest.root(k as u32) as usize;
            if !border[root] && (size[root] as f64) < fill_holes_below {
                r.valid = true;
                filled_cells += (r.end - r.start) as usize;
            }
        }
    }

    // Segments: maximal solid spans of each row (valid runs joined by filled ones), unioned
    // with the spans of the row below that they touch, corners included (8-connected).
    let mut spans: Vec<Run> = Vec::new();
    let mut span_rows = Vec::with_capacity(ny + 1);
    span_rows.push(0usize);
    for j in 0..ny {
        let mut open: Option<Run> = None;
        for r in &runs[rows[j]..rows[j + 1]] {
            match (&mut open, r.valid) {
                (Some(s), true) => {
                    s.end = r.end;
                    s.points += r.points;
                }
                (None, true) => open = Some(*r),
                (Some(_), false) => spans.extend(open.take()),
                (None, false) => {}
            }
        }
        spans.extend(open);
        span_rows.push(spans.len());
    }
    let mut forest = connect(&spans, &span_rows, |_| true, true);
    // Numbered in row-major order of their first span, which holds their lowest cell.
    let mut id = vec![u32::MAX; spans.len()];
    let mut totals: Vec<SegmentSize> = Vec::new();
    for (k, span) in spans.iter().enumerate() {
        let root = forest.root(k as u32) as usize;
        if id[root] == u32::MAX {
            id[root] = totals.len() as u32;
            totals.push(SegmentSize {
                cells: 0,
                points: 0,
            });
        }
        let t = &mut totals[id[root] as usize];
        t.cells += (span.end - span.start) as usize;
        t.points += span.points as usize;
    }
    let (kept, removed): (Vec<SegmentSize>, Vec<SegmentSize>) =
        totals.into_iter().partition(|t| t.cells as f64 >= tau);
    SegmentSummary {
        segments: kept,
        removed_segments: removed.len(),
        removed_points: removed.iter().map(|t| t.points).sum(),
        filled_cells,
        tau,
        min_points: m,
        background_rate: 0.0,
        sparse_points: sparse_points as usize,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Point;
    use crate::stages::components::segment_linked;
    use crate::stages::grid;

    /// The summary agrees with the full segmentation without its sampling-gap filling (which
    /// the density scan does not use), count for count.
    fn check(g: &OccupancyGrid, tau: f64, fill: f64, m: u32) {
        let c = segment_linked(g, tau, fill, m, &[], false);
        let s = summarize(g, tau, fill, m);
        let want: Vec<SegmentSize> = c
            .segments
            .iter()
            .map(|s| SegmentSize {
                cells: s.cells.len(),
                points: s.points,
            })
            .collect();
        assert_eq!(s.segments, want, "tau {tau} fill {fill} m {m}");
        assert_eq!(
            (
                s.removed_segments,
                s.removed_points,
                s.filled_cells,
                s.min_points,
                s.sparse_points
            ),
            (
                c.removed_segments,
                c.removed_points,
                c.filled_cells,
                c.min_points,
                c.sparse_points
            ),
            "tau {tau} fill {fill} m {m}"
        );
    }

    #[test]
    fn matches_the_flood_fill_segmentation() {
        // Drawn grids: diagonal contacts, holes of several sizes, a hole touching the border.
        for rows in [
            &["##....", "##....", "..#...", ".....#"][..],
            &["#######", "#.#####", "####..#", "####..#", "#######"],
            &["#.#.#", ".#.#.", "#.#.#"],
            &["##.##", "#...#", "##.##", "....."],
            &["#"],
            &["....", "...."],
        ] {
            let g = crate::test_util::grid_from(rows);
            for (tau, fill, m) in [(1.0, 0.0, 1), (2.0, 2.0, 1), (1.0, 5.0, 1), (3.0, 1.5, 2)] {
                check(&g, tau, fill, m);
            }
        }
        // Random noisy bands and clusters at several resolutions and thresholds.
        let mut lcg = crate::test_util::Lcg(2024);
        let mut pts = Vec::new();
        for _ in 0..6000 {
            let t = std::f64::consts::TAU * lcg.next_f64();
            let r = 0.3 + 0.05 * (lcg.next_f64() - 0.5);
            pts.push(Point::new(0.5 + r * t.cos(), 0.5 + r * t.sin()));
        }
        for _ in 0..1500 {
            pts.push(Point::new(lcg.next_f64(), lcg.next_f64()));
        }
        for d in [7, 20, 45, 90, 160, 300] {
            let g = grid::build(&pts, Point::new(1.0, 1.0), d, 1 << 22).unwrap();
            for (tau, fill, m) in [(1.0, 0.0, 1), (3.0, 3.0, 1), (6.0, 20.0, 2), (2.0, 4.0, 4)] {
                check(&g, tau, fill, m);
            }
        }
    }
}

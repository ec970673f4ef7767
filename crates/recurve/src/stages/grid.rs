//! Stage 2 — the uniform grid: the paper's "uniform quadtree of depth d" (§3.1.1) as a flat
//! array of per-cell point counts.
//!
//! A quadtree whose leaves all sit at one level has exactly the leaf set of a uniform grid, so
//! a flat array replaces the tree. **Reading of "depth"** (ALGORITHM.md, Stage 2, reading B):
//! `d` is the number of cells along the longer side of the unit box, cell side `h = 1/d`;
//! the other side gets `ceil(extent·d)` cells. One void cell of padding surrounds the grid so
//! that every occupied cell has eight in-range neighbours.
//!
//! The grid also buckets the points by cell (a counting sort): `start[c]..start[c+1]` indexes
//! `order`, the points of cell `c`. Stage 9 uses this as its spatial index.
//!
//! Cost: O(N + G) time, 4·G + 8·N bytes, G = nx·ny.

use rayon::prelude::*;

use crate::error::{Error, InvariantError, Result};
use crate::geom::Point;

/// Output of Stage 2.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct OccupancyGrid {
    /// Cells per unit-box side (the paper's `d`).
    pub depth: usize,
    /// Cells along x, padding included.
    pub nx: usize,
    /// Cells along y, padding included.
    pub ny: usize,
    /// Cell side in unit-box coordinates, `1/d`.
    pub h: f64,
    /// Points per cell, row-major (`index = j·nx + i`).
    pub counts: Vec<u32>,
    /// Prefix sums of `counts`: the points of cell `c` are `order[start[c]..start[c+1]]`.
    #[serde(skip)]
    pub start: Vec<u32>,
    /// Point indices sorted by cell.
    #[serde(skip)]
    pub order: Vec<u32>,
}

impl OccupancyGrid {
    /// Row-major index of cell `(i, j)`.
    #[inline]
    pub fn index(&self, i: usize, j: usize) -> usize {
        j * self.nx + i
    }

    /// `(i, j)` of a row-major cell index.
    #[inline]
    pub fn coords(&self, c: usize) -> (usize, usize) {
        (c % self.nx, c / self.nx)
    }

    /// The cell containing unit-box point `p` (clamped into the unpadded range).
    #[inline]
    pub fn cell_of(&self, p: Point) -> (usize, usize) {
        // Truncation instead of `floor` (a libm call without SSE4.1): they differ only below
        // zero, where both clamp to the first cell; NaN also lands there.
        let d = self.depth as f64;
        let i = ((p.x * d) as isize + 1).clamp(1, self.nx as isize - 2);
        let j = ((p.y * d) as isize + 1).clamp(1, self.ny as isize - 2);
        (i as usize, j as usize)
    }

    /// Unit-box position of grid vertex `(i, j)` (the lower-left corner of cell `(i, j)`).
    #[inline]
    pub fn vertex_pos(&self, i: f64, j: f64) -> Point {
        Point::new((i - 1.0) * self.h, (j - 1.0) * self.h)
    }

    /// Grid coordinates (in cells, fractional) of a unit-box point; inverse of
    /// [`vertex_pos`](Self::vertex_pos).
    #[inline]
    pub fn to_grid(&self, p: Point) -> Point {
        Point::new(p.x / self.h + 1.0, p.y / self.h + 1.0)
    }

    /// Indices of the points in cell `c`.
    #[inline]
    pub fn points_in(&self, c: usize) -> &[u32] {
        &self.order[self.start[c] as usize..self.start[c + 1] as usize]
    }

    /// Number of occupied cells.
    pub fn occupied(&self) -> usize {
        self.counts.iter().filter(|&&c| c > 0).count()
    }

    /// Checks the invariants: sizes agree, padding is void, counts sum to the point count.
    pub fn validate(&self) -> Result<(), InvariantError> {
        let e = |m: String| Err(InvariantError::new("grid", m));
        if self.counts.len() != self.nx * self.ny {
            return e(format!(
                "{} counts for {}x{}",
                self.counts.len(),
                self.nx,
                self.ny
            ));
        }
        if self.start.len() != self.counts.len() + 1 {
            return e("start has the wrong length".into());
        }
        let total: u64 = self.counts.iter().map(|&c| c as u64).sum();
        if total != self.order.len() as u64 {
            return e(format!(
                "counts sum to {total}, {} points",
                self.order.len()
            ));
        }
        for i in 0..self.nx {
            for j in [0, self.ny - 1] {
                if self.counts[self.index(i, j)] != 0 {
                    return e(format!("padding cell ({i}, {j}) is occupied"));
                }
            }
        }
        for j in 0..self.ny {
            for i in [0, self.nx - 1] {
                if self.counts[self.index(i, j)] != 0 {
                    return e(format!("padding cell ({i}, {j}) is occupied"));
                }
            }
        }
        Ok(())
    }
}

/// The grid dimensions `(nx, ny)`, padding included, for depth `d` and unit-box extent, or
/// [`Error::GridTooLarge`] beyond `max_cells`.
pub fn dimensions(depth: usize, extent: Point, max_cells: usize) -> Result<(usize, usize)> {
    let side = |e: f64| ((e * depth as f64).ceil() as usize).clamp(1, depth) + 2;
    let (nx, ny) = (side(extent.x), side(extent.y));
    match nx.checked_mul(ny) {
        Some(g) if g <= max_cells => Ok((nx, ny)),
        _ => Err(Error::GridTooLarge {
            nx,
            ny,
            limit: max_cells,
        }),
    }
}

/// A grid of `depth` cells per side with no points.
fn empty(extent: Point, depth: usize, max_cells: usize) -> Result<OccupancyGrid> {
    if depth == 0 {
        return Err(Error::InvalidParam {
            name: "depth",
            message: "must be at least 1".into(),
        });
    }
    let (nx, ny) = dimensions(depth, extent, max_cells)?;
    Ok(OccupancyGrid {
        depth,
        nx,
        ny,
        h: 1.0 / depth as f64,
        counts: vec![0; nx * ny],
        start: Vec::new(),
        order: Vec::new(),
    })
}

/// Bins unit-box `points` into a grid of `depth` cells per side.
pub fn build(
    points: &[Point],
    extent: Point,
    depth: usize,
    max_cells: usize,
) -> Result<OccupancyGrid> {
    let mut grid = empty(extent, depth, max_cells)?;
    let cells = grid.nx * grid.ny;
    // The point indices sorted by cell (`geom::sort::counting_sort`: the order of one pass
    // in input order, for any thread count), in parts when the cells hold 16 points or more
    // on average (it costs a count array and a slice per cell and part).
    let parts = if points.len() >= PAR_COUNT_MIN_POINTS && 16 * cells <= points.len() {
        rayon::current_num_threads().max(1)
    } else {
        1
    };
    let g = &grid;
    let (start, order) = crate::geom::sort::counting_sort(
        points,
        cells,
        parts,
        |&p| {
            let (i, j) = g.cell_of(p);
            g.index(i, j)
        },
        |k, _| k as u32,
    );
    let total: Vec<u32> = start.windows(2).map(|w| (w[1] - w[0]) as u32).collect();
    let start: Vec<u32> = start.into_iter().map(|s| s as u32).collect();
    grid.counts = total;
    grid.start = start;
    grid.order = order;
    Ok(grid)
}

/// Like [`build`] but only counts the points per cell: `start` and `order` stay empty, so
/// [`OccupancyGrid::points_in`] must not be called. For statistics over counts (the density
/// scan), where the buckets would cost a second pass and `4·N` bytes per scale.
pub(crate) fn build_counts(
    points: &[Point],
    extent: Point,
    depth: usize,
    max_cells: usize,
) -> Result<OccupancyGrid> {
    build_counts_many(points, extent, &[depth], max_cells)
        .pop()
        .unwrap_or_else(|| empty(extent, depth, max_cells))
}

/// [`build_counts`] for several depths in one pass over the points: each point is binned at
/// every depth while it is in a register. The density scan counts the same points at a dozen
/// depths, and a pass was bound by reading the points, not by binning them: measured on the
/// 4M-point glyph (one thread, CPU time), nine depths 0.33 s in nine passes, 0.12 s in one.
///
/// The grids are dealt out to the threads, each counting all the points into its own grids:
/// the same counts for any thread count. Entry `k` of the result is the grid of `depths[k]`,
/// or its error.
pub(crate) fn build_counts_many(
    points: &[Point],
    extent: Point,
    depths: &[usize],
    max_cells: usize,
) -> Vec<Result<OccupancyGrid>> {
    let mut grids: Vec<Result<OccupancyGrid>> = depths
        .iter()
        .map(|&d| empty(extent, d, max_cells))
        .collect();
    let ok = grids.iter().filter(|g| g.is_ok()).count();
    if ok == 0 || points.is_empty() {
        return grids;
    }
    // The grids are dealt out to the threads (interleaved: finer grids cost more cache
    // misses), and each thread counts all points into its own grids' final arrays. Counting
    // the points in parts instead (each part every grid) needed a window per part and grid
    // and a serial merge of them: 0.03 s of one thread at 4M points, and freeing the windows
    // while the other thread ran cost more (every freed mapping interrupts it).
    let threads = if points.len() >= PAR_COUNT_MIN_POINTS {
        rayon::current_num_threads().clamp(1, ok)
    } else {
        1
    };
    let mut groups: Vec<Vec<&mut OccupancyGrid>> = (0..threads).map(|_| Vec::new()).collect();
    for (k, g) in grids.iter_mut().filter_map(|g| g.as_mut().ok()).enumerate() {
        groups[k % threads].push(g);
    }
    groups.into_par_iter().for_each(|mut group| {
        // Block by block, each grid over the whole block (the block stays in the cache, and
        // the inner loop keeps one grid's constants in registers).
        for block in points.chunks(COUNT_BLOCK) {
            for g in group.iter_mut() {
                for &p in block {
                    let (i, j) = g.cell_of(p);
                    let c = g.index(i, j);
                    g.counts[c] += 1;
                }
            }
        }
    });
    grids
}

/// Points per block of [`build_counts_many`]'s counting loop (16 KiB).
const COUNT_BLOCK: usize = 1024;

/// Fewer points than this are counted by one thread in [`build_counts_many`].
const PAR_COUNT_MIN_POINTS: usize = 1 << 16;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bins_with_padding_and_clamping() {
        let pts = vec![
            Point::new(0.0, 0.0),
            Point::new(1.0, 0.5),
            Point::new(0.55, 0.25),
        ];
        let g = build(&pts, Point::new(1.0, 0.5), 10, 1 << 20).unwrap();
        assert_eq!((g.nx, g.ny), (12, 7));
        g.validate().unwrap();
        assert_eq!(g.cell_of(pts[0]), (1, 1));
        assert_eq!(g.cell_of(pts[1]), (10, 5));
        assert_eq!(g.cell_of(pts[2]), (6, 3));
        assert_eq!(g.points_in(g.index(6, 3)), &[2]);
        assert_eq!(g.occupied(), 3);
    }

    #[test]
    fn the_counting_sort_is_the_same_on_one_thread_and_several() {
        let pts = crate::test_util::uniform_points(4 * PAR_COUNT_MIN_POINTS, 0.5, 11);
        let build_on = |threads: usize| {
            crate::test_util::on_threads(threads, || {
                build(&pts, Point::new(1.0, 0.5), 64, 1 << 20).unwrap()
            })
        };
        let (one, three) = (build_on(1), build_on(3));
        assert_eq!(one.counts, three.counts);
        assert_eq!(one.start, three.start);
        assert_eq!(one.order, three.order);
        three.validate().unwrap();
        // Each cell's points in input order, and in that cell.
        for c in 0..three.nx * three.ny {
            let members = three.points_in(c);
            assert!(members.windows(2).all(|w| w[0] < w[1]));
            for &k in members {
                let (i, j) = three.cell_of(pts[k as usize]);
                assert_eq!(three.index(i, j), c);
            }
        }
    }

    #[test]
    fn refuses_huge_grids() {
        let r = build(&[Point::ZERO], Point::new(1.0, 1.0), 100_000, 1 << 26);
        assert!(matches!(r, Err(Error::GridTooLarge { .. })));
    }
}

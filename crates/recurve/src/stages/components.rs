//! Stage 3 — occupancy, 8-connected segmentation and outlier-segment removal (paper §3.1.2,
//! Eq. 1).
//!
//! A cell is valid when it holds at least one point. Valid cells sharing an edge **or a
//! corner** form one segment (region growing = BFS here). Segments with fewer than `τ` cells
//! are outlier segments: their cells become void and their points are counted as discarded.
//!
//! **Deviation (ALGORITHM.md §5.4, on by default):** enclosed void components (4-connected void
//! regions not reaching the grid border) with fewer than `fill_holes_below` cells are filled.
//! A fine grid leaves pin-holes inside a thick noisy band; each becomes a skeleton loop that
//! the tree-based pruning of Stage 7 cannot remove. Large holes — the inside of a closed
//! curve — are kept. `fill_holes_below = 0` restores the paper's behaviour.
//!
//! Segment ids are 1, 2, … in the order of each segment's lowest cell index (row-major), so the
//! result is deterministic. Cost O(G).

use crate::error::InvariantError;
use crate::stages::grid::OccupancyGrid;

/// One 8-connected segment of valid cells.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Segment {
    /// Label of the segment's cells in [`Components::labels`] (≥ 1).
    pub id: u32,
    /// Row-major indices of its cells, ascending (filled holes included).
    pub cells: Vec<u32>,
    /// Number of input points in its cells.
    pub points: usize,
}

/// Output of Stage 3.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Components {
    /// Grid width in cells (same as the grid's).
    pub nx: usize,
    /// Grid height in cells.
    pub ny: usize,
    /// Per cell: the id of its kept segment, or 0 for void (removed segments are void).
    pub labels: Vec<u32>,
    /// The kept segments, by id (`segments[k].id == k + 1`).
    pub segments: Vec<Segment>,
    /// Number of segments removed as outliers (fewer than `τ` cells).
    pub removed_segments: usize,
    /// Input points that fell in removed segments.
    pub removed_points: usize,
    /// Void cells filled as small enclosed holes.
    pub filled_cells: usize,
    /// The `τ` applied.
    pub tau: f64,
}

impl Components {
    /// Label of cell `(i, j)`, 0 outside the grid.
    #[inline]
    pub fn label(&self, i: i64, j: i64) -> u32 {
        if i < 0 || j < 0 || i >= self.nx as i64 || j >= self.ny as i64 {
            0
        } else {
            self.labels[j as usize * self.nx + i as usize]
        }
    }

    /// Checks that labels and segment cell lists agree.
    pub fn validate(&self) -> Result<(), InvariantError> {
        let e = |m: String| Err(InvariantError::new("components", m));
        if self.labels.len() != self.nx * self.ny {
            return e("labels have the wrong length".into());
        }
        let mut n = 0usize;
        for (k, s) in self.segments.iter().enumerate() {
            if s.id as usize != k + 1 {
                return e(format!("segment {k} has id {}", s.id));
            }
            for &c in &s.cells {
                if self.labels.get(c as usize) != Some(&s.id) {
                    return e(format!("cell {c} of segment {} is labelled otherwise", s.id));
                }
            }
            n += s.cells.len();
        }
        let labelled = self.labels.iter().filter(|&&l| l != 0).count();
        if labelled != n {
            return e(format!("{labelled} labelled cells, {n} in segments"));
        }
        Ok(())
    }
}

const N8: [(i64, i64); 8] = [
    (-1, -1),
    (0, -1),
    (1, -1),
    (-1, 0),
    (1, 0),
    (-1, 1),
    (0, 1),
    (1, 1),
];
const N4: [(i64, i64); 4] = [(0, -1), (-1, 0), (1, 0), (0, 1)];

/// Labels the connected components of the cells where `member` holds, with the given
/// neighbourhood; returns the labels (0 = not a member) and the cells of each component.
fn label_components(
    nx: usize,
    ny: usize,
    member: impl Fn(usize) -> bool,
    nbrs: &[(i64, i64)],
) -> (Vec<u32>, Vec<Vec<u32>>) {
    let mut labels = vec![0u32; nx * ny];
    let mut comps: Vec<Vec<u32>> = Vec::new();
    let mut stack = Vec::new();
    for seed in 0..nx * ny {
        if labels[seed] != 0 || !member(seed) {
            continue;
        }
        let id = comps.len() as u32 + 1;
        let mut cells = Vec::new();
        labels[seed] = id;
        stack.push(seed);
        while let Some(c) = stack.pop() {
            cells.push(c as u32);
            let (i, j) = ((c % nx) as i64, (c / nx) as i64);
            for &(di, dj) in nbrs {
                let (a, b) = (i + di, j + dj);
                if a < 0 || b < 0 || a >= nx as i64 || b >= ny as i64 {
                    continue;
                }
                let n = b as usize * nx + a as usize;
                if labels[n] == 0 && member(n) {
                    labels[n] = id;
                    stack.push(n);
                }
            }
        }
        cells.sort_unstable();
        comps.push(cells);
    }
    (labels, comps)
}

/// Segments the occupied cells of `grid`, removes segments with fewer than `tau` cells and
/// fills enclosed holes smaller than `fill_holes_below` cells.
pub fn segment(grid: &OccupancyGrid, tau: f64, fill_holes_below: f64) -> Components {
    let (nx, ny) = (grid.nx, grid.ny);
    let mut valid: Vec<bool> = grid.counts.iter().map(|&c| c > 0).collect();

    // Fill small enclosed void components first, so they never become contours.
    let mut filled_cells = 0;
    if fill_holes_below > 0.0 {
        let (_, voids) = label_components(nx, ny, |c| !valid[c], &N4);
        for cells in voids {
            let touches_border = cells.iter().any(|&c| {
                let (i, j) = (c as usize % nx, c as usize / nx);
                i == 0 || j == 0 || i == nx - 1 || j == ny - 1
            });
            if !touches_border && (cells.len() as f64) < fill_holes_below {
                filled_cells += cells.len();
                for c in cells {
                    valid[c as usize] = true;
                }
            }
        }
    }

    let (raw_labels, comps) = label_components(nx, ny, |c| valid[c], &N8);
    let mut remap = vec![0u32; comps.len() + 1];
    let mut segments = Vec::new();
    let mut removed_segments = 0;
    let mut removed_points = 0;
    for (k, cells) in comps.into_iter().enumerate() {
        let points: usize = cells.iter().map(|&c| grid.counts[c as usize] as usize).sum();
        if (cells.len() as f64) < tau {
            removed_segments += 1;
            removed_points += points;
            continue;
        }
        let id = segments.len() as u32 + 1;
        remap[k + 1] = id;
        segments.push(Segment { id, cells, points });
    }
    let labels = raw_labels.into_iter().map(|l| remap[l as usize]).collect();
    // Removed segments may have contained filled cells; recount what stays filled.
    Components {
        nx,
        ny,
        labels,
        segments,
        removed_segments,
        removed_points,
        filled_cells,
        tau,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Point;
    use crate::stages::grid;

    fn grid_from(rows: &[&str]) -> OccupancyGrid {
        // rows[0] is the top row; '#' = one point in the cell.
        let d = rows[0].len().max(rows.len());
        let h = 1.0 / d as f64;
        let mut pts = Vec::new();
        for (r, row) in rows.iter().enumerate() {
            let j = rows.len() - 1 - r;
            for (i, ch) in row.chars().enumerate() {
                if ch == '#' {
                    pts.push(Point::new((i as f64 + 0.5) * h, (j as f64 + 0.5) * h));
                }
            }
        }
        let ext = Point::new(rows[0].len() as f64 * h, rows.len() as f64 * h);
        grid::build(&pts, ext, d, 1 << 20).unwrap()
    }

    #[test]
    fn diagonal_contact_connects_and_small_segments_go() {
        let g = grid_from(&["##....", "##....", "..#...", ".....#"]);
        let c = segment(&g, 2.0, 0.0);
        c.validate().unwrap();
        assert_eq!(c.segments.len(), 1);
        assert_eq!(c.segments[0].cells.len(), 5);
        assert_eq!((c.removed_segments, c.removed_points), (1, 1));
    }

    #[test]
    fn fills_small_holes_only() {
        let g = grid_from(&[
            "#######", "#.#####", "####..#", "####..#", "#######",
        ]);
        let c = segment(&g, 1.0, 2.0);
        c.validate().unwrap();
        assert_eq!(c.filled_cells, 1);
        let c = segment(&g, 1.0, 0.0);
        assert_eq!(c.filled_cells, 0);
    }
}

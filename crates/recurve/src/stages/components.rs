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
//! **Sampling gaps (not in the paper or ALGORITHM.md; on by default without background):** an
//! enclosed void too large for that bound is still filled when the sampling density around it
//! explains it. With `μ` the mean count of the valid cells within [`GAP_RING_CELLS`] of a void
//! of `A` cells, a band without a hole there leaves those cells empty with probability
//! `e^(−μA)`, and about `V/A` such places fit in the `V` valid cells; the void is filled when
//! `V/A · e^(−μA) ≥` [`SAMPLING_GAP_LEVEL`], i.e. when it is not significant at that level. A
//! sparse stretch of a noisy band has such voids (a 3-cell void among cells of 3.2 points: a
//! non-uniformly sampled ellipse whose skeleton looped round it, Hausdorff 0.0295, 0.0061
//! filled), while the inside of a closed curve or a counter of a glyph, tens of cells where
//! dozens of points would be expected, is not touched. Only where `m = 1`: with background
//! the valid cells are the counts of at least `m`, so their mean overstates what a void's
//! cells would hold, and the test filled the gaps between the two sides of a thin glyph
//! stroke among 130 % outliers (Hausdorff 0.081 → 0.105).
//!
//! **Deviation (ALGORITHM.md §5.3), on by default:** with dense uniform outliers nearly every
//! cell holds a point, so the paper's "valid = at least one point" joins the whole box into one
//! segment (its Fig. 26d). A cell is valid when it holds at least `m` points, with `m` the
//! smallest count that pure background reaches with probability below `background_tail`,
//! background counts being Poisson with a density estimated from coarse blocks of the box
//! ([`background_density`]). (A test on 3×3 neighbourhood sums was tried and measured worse
//! on the shared outlier cases: outlier-case median Hausdorff 0.043 → 0.109.) Without outliers the rate is tiny and `m = 1`, the paper's rule.
//!
//! With background present, `τ` is also raised to the segment size that background alone is
//! unlikely to reach anywhere in the grid ([`background_cluster_size`]): surviving outlier
//! clusters otherwise become extra curves (measured: the shared ellipse with 6.4× outliers went
//! from 2 curves and Hausdorff 0.186 to 1 curve and 0.015). The hole-filling bound stays the
//! resolution's `τ`: filling up to the raised one made 8 of 141 fresh draws of the shared
//! cases worse and 1 better.
//!
//! Segment ids are 1, 2, … in the order of each segment's lowest cell index (row-major), so the
//! result is deterministic. Cost O(G).

use crate::error::InvariantError;
use crate::geom::{BBox, Point};
use crate::stages::grid::OccupancyGrid;
use rayon::prelude::*;

mod summary;
pub use summary::{summarize, SegmentSize, SegmentSummary};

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
    /// Void cells filled as small enclosed holes (the sampling gaps included).
    pub filled_cells: usize,
    /// Of [`Components::filled_cells`], the cells of voids filled as sampling gaps (see the
    /// module doc).
    #[serde(default)]
    pub gap_cells: usize,
    /// The `τ` applied.
    pub tau: f64,
    /// The hole-filling bound applied: enclosed voids of fewer cells were filled. It is the
    /// `τ` of the resolution before background raised it (filling up to the raised `τ`
    /// made 8 of 141 fresh draws of the shared cases worse and 1 better).
    #[serde(default)]
    pub fill_holes_below: f64,
    /// Minimum points per valid cell applied.
    pub min_points: u32,
    /// Estimated background (outlier) points per cell.
    pub background_rate: f64,
    /// Input points in occupied cells below `min_points` (discarded as background).
    pub sparse_points: usize,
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
                    return e(format!(
                        "cell {c} of segment {} is labelled otherwise",
                        s.id
                    ));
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

/// The 8-neighbourhood offsets.
pub(crate) const N8: [(i64, i64); 8] = [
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
///
/// With `sorted`, each component's cells are in increasing order; otherwise in visiting order
/// (cheaper for the huge void component of a fine grid).
fn label_components(
    nx: usize,
    ny: usize,
    member: impl Fn(usize) -> bool,
    nbrs: &[(i64, i64)],
    sorted: bool,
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
        if sorted {
            cells.sort_unstable();
        }
        comps.push(cells);
    }
    (labels, comps)
}

/// Segments `grid` with the τ, hole filling and cell threshold that `params` gives for its
/// resolution (the derived defaults where unset).
///
/// `background` is the background density of [`background_density`] (points per unit area).
pub fn segment_with(
    grid: &OccupancyGrid,
    params: &crate::params::Params,
    background: f64,
) -> Components {
    segment_with_links(grid, params, background, &[])
}

/// [`segment_with`], with the cells of Stage 2b's links ([`crate::stages::bridge`]) valid
/// whatever their counts.
pub fn segment_with_links(
    grid: &OccupancyGrid,
    params: &crate::params::Params,
    background: f64,
    linked: &[u32],
) -> Components {
    let t = Thresholds::new(grid, params, background);
    let mut c = segment_linked(
        grid,
        t.tau,
        t.fill,
        t.min_points,
        linked,
        params.segment.fill_sampling_gaps,
    );
    c.background_rate = t.lambda;
    c
}

/// Like [`segment_with`] but returns only the sizes and point counts of the segments
/// ([`summarize`]): what the density scan measures at every scale.
pub fn summarize_with(
    grid: &OccupancyGrid,
    params: &crate::params::Params,
    background: f64,
) -> SegmentSummary {
    let t = Thresholds::new(grid, params, background);
    let mut c = summarize(grid, t.tau, t.fill, t.min_points);
    c.background_rate = t.lambda;
    c
}

/// The τ, hole-filling bound, cell threshold and background rate that `params` gives for a
/// grid's resolution (the derived defaults where unset).
struct Thresholds {
    tau: f64,
    fill: f64,
    min_points: u32,
    lambda: f64,
}

impl Thresholds {
    fn new(grid: &OccupancyGrid, params: &crate::params::Params, background: f64) -> Self {
        let tau = params.tau_for(grid.depth);
        let fill = params.segment.fill_holes_below.unwrap_or(tau);
        let lambda = background * grid.h * grid.h;
        let m = params
            .segment
            .min_points
            .unwrap_or_else(|| min_points_for(lambda, params.segment.background_tail));
        // With background present, raise τ until background alone is unlikely to make a
        // segment that large anywhere in the grid (unless τ was given explicitly).
        let tau = if params.segment.min_cells.is_none() {
            tau.max(background_cluster_size(lambda, m, grid.nx * grid.ny))
        } else {
            tau
        };
        Thresholds {
            tau,
            fill,
            min_points: m,
            lambda,
        }
    }
}

/// The smallest segment size that pure background (Poisson(λ) counts, cells valid with
/// probability `q = P(X ≥ m)`) reaches with an expected count below 0.1 over `cells` cells.
///
/// The number of 8-connected cell clusters of size `s` per cell grows like `c^s` (lattice
/// animals, `c ≈ 7` for the 8-neighbourhood) and each needs its `s` cells valid, so
/// `E[#clusters ≥ s] ≈ cells·(c·q)^s`. Returns 0 without background (then `τ` alone decides).
pub fn background_cluster_size(lambda: f64, m: u32, cells: usize) -> f64 {
    if !(lambda > 0.0) {
        return 0.0;
    }
    let q = poisson_tail(lambda, m);
    let cq = ANIMAL_GROWTH * q;
    if !(cq > 0.0) {
        return 0.0;
    }
    if cq >= 0.9 {
        // Background percolates: no size is safe; leave it to τ and the threshold.
        return 0.0;
    }
    ((cells as f64 / 0.1).ln() / (1.0 / cq).ln()).ceil()
}

/// Growth constant of 8-connected lattice animals used by [`background_cluster_size`].
const ANIMAL_GROWTH: f64 = 7.0;

/// `P(Poisson(λ) ≥ m)`.
pub(crate) fn poisson_tail(lambda: f64, m: u32) -> f64 {
    let mut cdf = 0.0;
    let mut log_pk = -lambda;
    for k in 0..m {
        cdf += log_pk.exp();
        log_pk += lambda.ln() - ((k + 1) as f64).ln();
    }
    (1.0 - cdf).max(0.0)
}

/// Natural log of the Chernoff bound on `P(N ≥ n)` for `N` Poisson with mean `mu`
/// (`e^(−μ)·(eμ/n)^n`, conservative). [`poisson_tail`] sums the distribution instead, but as
/// `1 − cdf`, which is 0 in floating point below about 1e-16, and the levels of Stage 10g's
/// joins and Stage 10b's spur test reach e^-80.
pub(crate) fn poisson_log_tail(n: usize, mu: f64) -> f64 {
    let n = n as f64;
    if n <= mu {
        return 0.0;
    }
    if mu <= 0.0 {
        return f64::NEG_INFINITY;
    }
    -mu + n * (1.0 + (mu / n).ln())
}

/// Estimated density of background (outlier) points, in points per unit area of the unit box.
///
/// Uniform outliers put Poisson-distributed counts into every region of the box, while the
/// curves cover a small part of it. The box is cut into square blocks,
/// [`BACKGROUND_BLOCKS`] along its longer side, independently of the grid resolution:
/// - if at least 30 % of the blocks are empty, any background is sparse: its points are
///   isolated and `τ` removes them, so the estimate is 0 and cells keep the paper's rule
///   (valid = at least one point);
/// - otherwise the 30th percentile `q` of the block counts estimates the background level
///   (curves raise the counts of the blocks they cross, and a margin of noisy curve points
///   outside the outliers' box lowers some; the low quantile is robust to both up to 30 % of
///   the blocks): for Poisson(λ) the 30th percentile is ≈ λ − 0.52·√λ, so
///   `λ ≈ q + 0.52·√q`.
///
/// Whether there is a background at all is first asked of the blocks far from the curves,
/// where there are at least [`FAR_MIN_BLOCKS`] of them (`far_blocks`: more than
/// [`FAR_BLOCKS`] blocks from every one of the densest [`DENSE_BLOCKS`], and not in the outer
/// [`MARGIN_BLOCKS`] rings): where at least [`FAR_EMPTY_BLOCKS`] of them are empty, the
/// estimate is 0. A
/// glyph that fills its box, blurred by noise, puts its noise tails into over 70 % of the
/// blocks, and the low quantile of all of them reads the tails as background (seventeenth
/// session): a 10 000-point glyph R with 2 % noise and no outliers was given 12 % of its
/// points as background (1238), its cells then needed 8 points, and it came out in pieces
/// (0.106–0.338, topology wrong on 3 of 3 seeds; with no background 0.032–0.044). Far from
/// the dense blocks a uniform background keeps its level and the tails do not reach; the
/// outer rings are left out because noisy curve points reach past the outliers' box, whose
/// margin has none. The level itself still comes from every block: taken from the far blocks
/// too it came out nearer the true outlier count (a 2 %-noise R with 5000 outliers: 6822
/// against 8601 before), but the stages after it were measured with the higher figure: on
/// the session harness 15 better and 24 worse of 347 runs (BENCHMARKS.md).
///
/// This replaced a cell-level estimator that read thick noisy bands on coarse grids as dense
/// background (issue 2 note).
pub fn background_density(points: &[Point], extent: Point) -> f64 {
    let nb = BACKGROUND_BLOCKS;
    let bx = ((extent.x * nb as f64).ceil() as usize).clamp(1, nb);
    let by = ((extent.y * nb as f64).ceil() as usize).clamp(1, nb);
    // Only full blocks inside the box count (the last row/column may stick out).
    let full_x = ((extent.x * nb as f64).floor() as usize).max(1).min(bx);
    let full_y = ((extent.y * nb as f64).floor() as usize).max(1).min(by);
    // Counted in parts (integer sums: the same for any split).
    let counts = points
        .par_chunks(1 << 16)
        .map(|part| {
            let mut counts = vec![0u32; bx * by];
            for p in part {
                let i = ((p.x * nb as f64) as usize).min(bx - 1);
                let j = ((p.y * nb as f64) as usize).min(by - 1);
                counts[j * bx + i] += 1;
            }
            counts
        })
        .reduce_with(|mut a, b| {
            for (x, y) in a.iter_mut().zip(b) {
                *x += y;
            }
            a
        })
        .unwrap_or_else(|| vec![0u32; bx * by]);
    let full: Vec<u32> = (0..full_y)
        .flat_map(|j| (0..full_x).map(move |i| (i, j)))
        .map(|(i, j)| counts[j * bx + i])
        .collect();
    if full.is_empty() {
        return 0.0;
    }
    // Whether there is a background at all, from the blocks far from the curves where there
    // are enough of them; its level from every block (see the doc above).
    let far = far_blocks(&full, full_x, full_y);
    let far_empty = far.iter().filter(|&&c| c == 0).count();
    if far.len() >= FAR_MIN_BLOCKS && far_empty as f64 >= FAR_EMPTY_BLOCKS * far.len() as f64 {
        return 0.0;
    }
    background_level(full) / (1.0 / (nb * nb) as f64)
}

/// The outliers' box: the bounding box of the points of cells farther than
/// [`BACKGROUND_BOX_CLEARANCE`] cells from every kept cell, or `None` where fewer than
/// [`BACKGROUND_BOX_MIN_POINTS`] points are that far (no background to speak of).
///
/// Uniform outliers fill the box of the clean shape, while the noisy curve points reach past
/// it by their noise tails: the points' box is too wide by about the noise there, and a model
/// that expects background in that margin reads the curves' own tail points as background
/// (the likelihood of an open end at the box's edge puts it short: Stage 10b). The points far
/// from every kept segment are the outliers', and with many of them their extremes lie close
/// to the box's edges (n uniform points leave about 1/n of each side empty); the curves'
/// noise tails stay near their segments. O(cells · clearance + points).
pub fn background_box(points: &[Point], grid: &OccupancyGrid, comps: &Components) -> Option<BBox> {
    let (nx, ny) = (grid.nx, grid.ny);
    let reach = BACKGROUND_BOX_CLEARANCE;
    // The kept cells dilated by `reach` cells, a row pass then a column pass (a square
    // neighbourhood is separable).
    let mut rows = vec![false; nx * ny];
    for j in 0..ny {
        for i in 0..nx {
            if comps.labels[grid.index(i, j)] != 0 {
                for a in i.saturating_sub(reach)..(i + reach + 1).min(nx) {
                    rows[grid.index(a, j)] = true;
                }
            }
        }
    }
    let mut near = vec![false; nx * ny];
    for j in 0..ny {
        for i in 0..nx {
            if rows[grid.index(i, j)] {
                for b in j.saturating_sub(reach)..(j + reach + 1).min(ny) {
                    near[grid.index(i, b)] = true;
                }
            }
        }
    }
    let mut bbox: Option<BBox> = None;
    let mut count = 0usize;
    for c in (0..nx * ny).filter(|&c| grid.counts[c] > 0 && !near[c]) {
        for &k in grid.points_in(c) {
            let q = points[k as usize];
            count += 1;
            match bbox.as_mut() {
                Some(b) => b.include(q),
                None => bbox = Some(BBox { min: q, max: q }),
            }
        }
    }
    bbox.filter(|_| count >= BACKGROUND_BOX_MIN_POINTS)
}

/// Cells within this many of a kept cell are left out of [`background_box`].
pub const BACKGROUND_BOX_CLEARANCE: usize = 2;
/// Fewest points far from the kept segments for [`background_box`] to tell a box.
pub const BACKGROUND_BOX_MIN_POINTS: usize = 30;

/// The background level per block from block counts: 0 where at least
/// [`SPARSE_EMPTY_BLOCKS`] of them are empty, else `q + 0.52·√q` from their
/// [`BACKGROUND_QUANTILE`] quantile `q` ([`background_density`]).
fn background_level(mut blocks: Vec<u32>) -> f64 {
    let empty = blocks.iter().filter(|&&c| c == 0).count();
    if blocks.is_empty() || empty as f64 >= SPARSE_EMPTY_BLOCKS * blocks.len() as f64 {
        return 0.0;
    }
    blocks.sort_unstable();
    let q = blocks[(BACKGROUND_QUANTILE * (blocks.len() - 1) as f64).round() as usize] as f64;
    q + 0.52 * q.sqrt()
}

/// The counts of the blocks far from the curves (a `w × h` grid of block counts, row by
/// row): more than [`FAR_BLOCKS`] blocks (Chebyshev) from every block among the densest
/// [`DENSE_BLOCKS`] and not in the outer [`MARGIN_BLOCKS`] rings.
fn far_blocks(blocks: &[u32], w: usize, h: usize) -> Vec<u32> {
    let mut sorted = blocks.to_vec();
    sorted.sort_unstable();
    let dense_at = sorted[((1.0 - DENSE_BLOCKS) * (sorted.len() - 1) as f64).round() as usize];
    // Within FAR_BLOCKS (Chebyshev) of a dense block: the dense mask's local maximum.
    let dense: Vec<u32> = blocks
        .iter()
        .map(|&c| u32::from(dense_at > 0 && c >= dense_at))
        .collect();
    let near = super::ridge::local_max(&dense, w, h, FAR_BLOCKS);
    let m = MARGIN_BLOCKS;
    (m..h.saturating_sub(m))
        .flat_map(|j| (m..w.saturating_sub(m)).map(move |i| j * w + i))
        .filter(|&k| near[k] == 0)
        .map(|k| blocks[k])
        .collect()
}

/// Significance level of the sampling-gap test (module doc): an enclosed void is kept as a
/// hole only where the expected number of voids that large left by the sampling is below it.
pub const SAMPLING_GAP_LEVEL: f64 = 0.01;
/// The cells within this Chebyshev distance of a void give the density it is tested against.
pub const GAP_RING_CELLS: usize = 2;

/// Fills the enclosed `voids` (each a list of cells) that the sampling density around them
/// explains (module doc), in `valid` of a grid `nx` wide; returns the cells filled.
fn fill_sampling_gaps(valid: &mut [bool], counts: &[u32], nx: usize, voids: &[Vec<u32>]) -> usize {
    let ny = valid.len() / nx.max(1);
    let valid_cells = valid.iter().filter(|&&v| v).count().max(1) as f64;
    // Valid cells hold at least one point, so μ ≥ 1 and a void of `A` cells has an expected
    // count of at most V/A·e^(−A): larger voids are never filled (and are not measured).
    let max_area = (valid_cells / SAMPLING_GAP_LEVEL).ln().ceil().max(0.0) as usize;
    let r = GAP_RING_CELLS as isize;
    let mut ring: Vec<u32> = Vec::new();
    let mut filled = 0;
    for cells in voids.iter().filter(|v| v.len() <= max_area) {
        ring.clear();
        for &c in cells {
            let (i, j) = ((c as usize % nx) as isize, (c as usize / nx) as isize);
            for y in (j - r).max(0)..=(j + r).min(ny as isize - 1) {
                for x in (i - r).max(0)..=(i + r).min(nx as isize - 1) {
                    let q = y as usize * nx + x as usize;
                    if valid[q] {
                        ring.push(q as u32);
                    }
                }
            }
        }
        ring.sort_unstable();
        ring.dedup();
        if ring.is_empty() {
            continue;
        }
        let mu = ring.iter().map(|&q| counts[q as usize] as f64).sum::<f64>() / ring.len() as f64;
        let a = cells.len() as f64;
        if valid_cells / a * (-mu * a).exp() >= SAMPLING_GAP_LEVEL {
            filled += cells.len();
            for &c in cells {
                valid[c as usize] = true;
            }
        }
    }
    filled
}

/// Blocks along the longer side of the unit box for [`background_density`].
pub const BACKGROUND_BLOCKS: usize = 32;
/// At least this fraction of empty blocks means sparse background.
const SPARSE_EMPTY_BLOCKS: f64 = 0.3;
/// The densest blocks, as a fraction of them, from which `far_blocks` keeps its distance.
pub const DENSE_BLOCKS: f64 = 0.1;
/// Blocks within this many (Chebyshev) of a dense block are near the curves. A far block is
/// then at least 2 blocks, 1/16 of the box's longer side, from the curves running through the
/// dense blocks: 3σ of a noise of 1.5 % of a square box's diagonal. Noisier curves' tails
/// reach farther, and some of them is read as background still (less than over all blocks).
pub const FAR_BLOCKS: usize = 2;
/// Outer rings of blocks left out of `far_blocks`: where the noisy curve points reach past
/// the outliers' box, the box of all points has a margin without outliers.
pub const MARGIN_BLOCKS: usize = 2;
/// The far blocks answer where there are at least this many of them (a 32 × 32 box has
/// 1024 blocks).
pub const FAR_MIN_BLOCKS: usize = 32;
/// At least this fraction of the far blocks empty means no background: a uniform one of
/// `λ` points per block leaves `e^(−λ)` of them empty, so `λ` ≤ 0.5 — stricter than the
/// 30 % (`λ` ≤ 1.2) asked of all blocks, as the far blocks are fewer (32–400) and their
/// empty share scatters more. Measured (seventeenth session): the far blocks of real outlier
/// cases (the harness's 216 runs with a background and 80 random draws) were at most 41 %
/// empty (30 % on a 2000-point ellipse with 50 % outliers, which 30 % took for clean);
/// those of noisy clean glyphs 65–99 % at 1.5–2 % noise, 46–53 % at 3 %.
pub const FAR_EMPTY_BLOCKS: f64 = 0.6;
/// The block-count quantile taken as the background level.
const BACKGROUND_QUANTILE: f64 = 0.3;

/// The smallest `m ≥ 1` with `P(Poisson(λ) ≥ m) ≤ tail`.
pub fn min_points_for(lambda: f64, tail: f64) -> u32 {
    if !(lambda > 0.0) {
        return 1;
    }
    // P(X >= m) = 1 - sum_{k<m} P(X = k), summed in log space to stay finite for large λ.
    let mut cdf = 0.0;
    let mut log_pk = -lambda; // log P(X = 0)
    let mut m = 0u32;
    while m < 100_000 {
        let tail_m = 1.0 - cdf;
        if m >= 1 && tail_m <= tail {
            return m;
        }
        cdf += log_pk.exp();
        m += 1;
        log_pk += lambda.ln() - (m as f64).ln();
    }
    m
}

/// Segments the cells of `grid` holding at least `min_points` points, removes segments with
/// fewer than `tau` cells and fills enclosed holes smaller than `fill_holes_below` cells.
pub fn segment(
    grid: &OccupancyGrid,
    tau: f64,
    fill_holes_below: f64,
    min_points: u32,
) -> Components {
    segment_linked(grid, tau, fill_holes_below, min_points, &[], true)
}

/// [`segment`], with the `linked` cells (row-major indices; Stage 2b) valid whatever their
/// counts, and the sampling gaps (module doc) filled only where `fill_gaps`.
pub fn segment_linked(
    grid: &OccupancyGrid,
    tau: f64,
    fill_holes_below: f64,
    min_points: u32,
    linked: &[u32],
    fill_gaps: bool,
) -> Components {
    let (nx, ny) = (grid.nx, grid.ny);
    let min_points = min_points.max(1);
    let mut valid: Vec<bool> = grid.counts.iter().map(|&c| c >= min_points).collect();
    for &c in linked {
        if let Some(v) = valid.get_mut(c as usize) {
            *v = true;
        }
    }
    let sparse_points: usize = (0..nx * ny)
        .filter(|&c| grid.counts[c] > 0 && !valid[c])
        .map(|c| grid.counts[c] as usize)
        .sum();

    // Fill small enclosed void components first, so they never become contours.
    let (mut filled_cells, mut gap_cells) = (0, 0);
    if fill_holes_below > 0.0 {
        let (_, voids) = label_components(nx, ny, |c| !valid[c], &N4, false);
        let mut larger = Vec::new();
        for cells in voids {
            let touches_border = cells.iter().any(|&c| {
                let (i, j) = (c as usize % nx, c as usize / nx);
                i == 0 || j == 0 || i == nx - 1 || j == ny - 1
            });
            if touches_border {
                continue;
            }
            if (cells.len() as f64) < fill_holes_below {
                filled_cells += cells.len();
                for c in cells {
                    valid[c as usize] = true;
                }
            } else {
                larger.push(cells);
            }
        }
        if fill_gaps && min_points == 1 {
            gap_cells = fill_sampling_gaps(&mut valid, &grid.counts, nx, &larger);
            filled_cells += gap_cells;
        }
    }

    let (raw_labels, comps) = label_components(nx, ny, |c| valid[c], &N8, true);
    let mut remap = vec![0u32; comps.len() + 1];
    let mut segments = Vec::new();
    let mut removed_segments = 0;
    let mut removed_points = 0;
    for (k, cells) in comps.into_iter().enumerate() {
        let points: usize = cells
            .iter()
            .map(|&c| grid.counts[c as usize] as usize)
            .sum();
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
    Components {
        nx,
        ny,
        labels,
        segments,
        removed_segments,
        removed_points,
        filled_cells,
        gap_cells,
        tau,
        fill_holes_below,
        min_points,
        background_rate: 0.0,
        sparse_points,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::grid_from;

    #[test]
    fn diagonal_contact_connects_and_small_segments_go() {
        let g = grid_from(&["##....", "##....", "..#...", ".....#"]);
        let c = segment(&g, 2.0, 0.0, 1);
        c.validate().unwrap();
        assert_eq!(c.segments.len(), 1);
        assert_eq!(c.segments[0].cells.len(), 5);
        assert_eq!((c.removed_segments, c.removed_points), (1, 1));
    }

    #[test]
    fn background_density_of_uniform_points_and_of_a_curve() {
        // A clean circle: no background.
        let circle: Vec<Point> = (0..5000)
            .map(|k| {
                let t = k as f64 * 0.001_256_6;
                Point::new(0.5 + 0.45 * t.cos(), 0.5 + 0.45 * t.sin())
            })
            .collect();
        assert_eq!(background_density(&circle, Point::new(1.0, 1.0)), 0.0);
        // 20 000 uniform points (a deterministic low-discrepancy set) plus the circle.
        let mut pts = circle.clone();
        for k in 0..20_000u32 {
            let x = (k as f64 * 0.618_033_988_75).fract();
            let y = (k as f64 * 0.754_877_666_25).fract();
            pts.push(Point::new(x, y));
        }
        let rho = background_density(&pts, Point::new(1.0, 1.0));
        assert!((rho - 20_000.0).abs() < 0.15 * 20_000.0, "{rho}");
    }

    #[test]
    fn the_background_box_is_the_outliers_not_the_curves() {
        // A noisy line from x = 0.02 to 0.98 and 500 outliers uniform in [0.1, 0.9]²: the
        // box of the points far from the kept segment is the outliers' (the line reaches
        // past it on both sides); the line alone has none.
        let mut lcg = crate::test_util::Lcg(5);
        let mut line: Vec<Point> = (0..4000)
            .map(|k| {
                let (u, v) = (1.0 - lcg.next_f64(), lcg.next_f64());
                let n = 0.005 * (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos();
                Point::new(0.02 + 0.96 * (k as f64 + 0.5) / 4000.0, 0.5 + n)
            })
            .collect();
        let boxed = |pts: &[Point]| {
            let g = crate::stages::grid::build(pts, Point::new(1.0, 1.0), 50, 1 << 20).unwrap();
            let c = segment(&g, 5.0, 0.0, 2);
            assert_eq!(c.segments.len(), 1);
            background_box(pts, &g, &c)
        };
        assert_eq!(boxed(&line), None);
        line.extend(
            (0..500).map(|_| Point::new(0.1 + 0.8 * lcg.next_f64(), 0.1 + 0.8 * lcg.next_f64())),
        );
        let b = boxed(&line).unwrap();
        for (got, want) in [
            (b.min.x, 0.1),
            (b.min.y, 0.1),
            (b.max.x, 0.9),
            (b.max.y, 0.9),
        ] {
            assert!((got - want).abs() < 0.02, "{b:?}");
        }
    }

    #[test]
    fn far_blocks_keep_away_from_the_densest_and_the_margin() {
        // 12 × 10 blocks of 1, two dense columns at i = 3, 4 (a sixth of the blocks, over
        // DENSE_BLOCKS): the far blocks are those more than FAR_BLOCKS from them and not in
        // the MARGIN_BLOCKS outer rings.
        let (w, h) = (12, 10);
        let mut blocks = vec![1u32; w * h];
        for j in 0..h {
            blocks[j * w + 3] = 50;
            blocks[j * w + 4] = 40;
        }
        let far = far_blocks(&blocks, w, h);
        let m = MARGIN_BLOCKS;
        let cols = (m..w - m)
            .filter(|&i| i.abs_diff(3) > FAR_BLOCKS && i.abs_diff(4) > FAR_BLOCKS)
            .count();
        assert!(cols > 0);
        assert_eq!(far.len(), cols * (h - 2 * m));
        assert!(far.iter().all(|&c| c == 1));
    }

    #[test]
    fn background_clusters_raise_tau() {
        assert_eq!(background_cluster_size(0.0, 1, 1000), 0.0);
        // λ = 5, m = 10: q = P(X ≥ 10) ≈ 0.032, c·q ≈ 0.22; over 800 cells
        // ln(8000)/ln(1/0.22) ≈ 5.9 → 6 cells.
        let s = background_cluster_size(5.0, 10, 800);
        assert_eq!(s, 6.0, "{s}");
        // More cells need larger clusters to be safe.
        assert!(background_cluster_size(5.0, 10, 80_000) > s);
    }

    #[test]
    fn the_raised_tau_is_reported_apart_from_the_hole_bound() {
        let rows = vec!["#".repeat(40); 40];
        let rows: Vec<&str> = rows.iter().map(String::as_str).collect();
        let g = grid_from(&rows);
        let p = crate::params::Params::default();
        // Background of 5 points per cell: τ is raised, the hole bound stays the resolution's τ.
        let c = segment_with(&g, &p, 5.0 / (g.h * g.h));
        assert_eq!(c.fill_holes_below, p.tau_for(g.depth));
        assert!(
            c.tau > c.fill_holes_below,
            "{} {}",
            c.tau,
            c.fill_holes_below
        );
        let c = segment_with(&g, &p, 0.0);
        assert_eq!(
            (c.tau, c.fill_holes_below),
            (p.tau_for(g.depth), p.tau_for(g.depth))
        );
    }

    #[test]
    fn poisson_threshold() {
        assert_eq!(min_points_for(0.0, 0.05), 1);
        assert_eq!(min_points_for(0.01, 0.05), 1);
        // Poisson(5): P(X >= 9) = 0.068, P(X >= 10) = 0.032.
        assert_eq!(min_points_for(5.0, 0.05), 10);
        assert!(min_points_for(400.0, 0.05) > 420);
    }

    #[test]
    fn sampling_gaps_are_filled_where_the_density_explains_them() {
        // A band with a 3-cell void, which the small-hole bound (2 cells) leaves open.
        let mut g = grid_from(&[
            "##########",
            "##########",
            "####...###",
            "##########",
            "##########",
        ]);
        // One point per cell: e^(−3) ≈ 0.05 per place, 47 / 3 places → about 0.8 such voids.
        let c = segment(&g, 1.0, 2.0, 1);
        c.validate().unwrap();
        assert_eq!((c.gap_cells, c.filled_cells, c.segments.len()), (3, 3, 1));
        // Five points per cell: 47 / 3 · e^(−15) ≈ 5·10⁻⁶, a hole.
        for k in g.counts.iter_mut().filter(|k| **k > 0) {
            *k = 5;
        }
        assert_eq!(segment(&g, 1.0, 2.0, 1).gap_cells, 0);
        // With a cell threshold (background present) the test does not run.
        for k in g.counts.iter_mut().filter(|k| **k > 0) {
            *k = 2;
        }
        assert_eq!(segment(&g, 1.0, 2.0, 2).gap_cells, 0);
        // Nor when switched off.
        g.counts.iter_mut().filter(|k| **k > 0).for_each(|k| *k = 1);
        assert_eq!(segment_linked(&g, 1.0, 2.0, 1, &[], false).gap_cells, 0);
    }

    #[test]
    fn fills_small_holes_only() {
        let g = grid_from(&["#######", "#.#####", "####..#", "####..#", "#######"]);
        // (The sampling-gap rule would fill the 4-cell hole too: one point per cell.)
        let c = segment_linked(&g, 1.0, 2.0, 1, &[], false);
        c.validate().unwrap();
        assert_eq!(c.filled_cells, 1);
        let c = segment(&g, 1.0, 0.0, 1);
        assert_eq!(c.filled_cells, 0);
    }
}

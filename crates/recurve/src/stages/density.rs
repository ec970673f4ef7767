//! Automatic grid resolution `d` when the caller gives none (ALGORITHM.md §2).
//!
//! The paper's heuristic `depth = diag/(κ·d_avg)` with the mean nearest-neighbour distance
//! reads as a cell of ≈ 0.18·d_avg, far too fine (ALGORITHM.md Stage 2, "where κ goes"); even
//! the corrected `κ·diag/d_avg` overshoots on noise-free data. We follow ALGORITHM.md §2:
//!
//! 1. `d0 = round(1 / median(distance to the 6th nearest neighbour))` in unit-box units, over a
//!    deterministic subsample of at most 10⁵ points (k-d tree: `kiddo`).
//! 2. Scan a geometric series `d0·1.25^k`: for every `d`, segment the grid with its τ and hole
//!    filling and count the kept segments and the small enclosed holes. The *plateau* is the
//!    longest run of consecutive scales with the same segment count (coarser wins ties): finer
//!    grids first break sparse parts apart, coarser ones merge separate curves.
//! 3. Take the largest `d` of the plateau whose filled pin-hole cells stay below 1 % of the
//!    segment cells (a band with holes is a sign of a grid too fine for the density).
//!
//! Cost: the k-NN pass plus one O(N + G) binning per scale.

use crate::geom::Point;
use crate::params::Params;
use crate::stages::{components, grid};
use kiddo::{KdTree, SquaredEuclidean};

/// What the density scan measured and chose.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct DepthChoice {
    /// Median distance to the 6th nearest neighbour, unit-box units.
    pub knn6_median: f64,
    /// The initial estimate `round(1/knn6_median)`.
    pub d0: usize,
    /// Every scale tried: `(d, kept segments, filled hole cells / segment cells)`.
    pub scan: Vec<(usize, usize, f64)>,
    /// The chosen `d`.
    pub depth: usize,
}

/// Smallest and largest automatic `d`.
pub const DEPTH_RANGE: (usize, usize) = (4, 4096);
/// Points used for the k-NN statistic at most.
const KNN_SAMPLE: usize = 100_000;
/// Scales tried below and above `d0` (factor 1.25 each).
const SCAN_STEPS: (i32, i32) = (-8, 4);
/// Hole criterion of step 3.
const MAX_HOLE_FRACTION: f64 = 0.01;

/// Median distance to the `k`-th nearest neighbour over a deterministic subsample.
pub fn knn_median(points: &[Point], k: usize) -> f64 {
    let n = points.len();
    if n <= k {
        return 0.0;
    }
    let mut tree: KdTree<f64, 2> = KdTree::with_capacity(n);
    for (i, p) in points.iter().enumerate() {
        tree.add(&[p.x, p.y], i as u64);
    }
    let step = n.div_ceil(KNN_SAMPLE).max(1);
    let mut d: Vec<f64> = points
        .iter()
        .step_by(step)
        .map(|p| {
            let nn = tree.nearest_n::<SquaredEuclidean>(&[p.x, p.y], k + 1);
            nn.last().map_or(0.0, |m| m.distance.sqrt())
        })
        .collect();
    d.sort_by(f64::total_cmp);
    d[d.len() / 2]
}

/// Chooses `d` for unit-box `points` of the given extent.
pub fn choose_depth(points: &[Point], extent: Point, params: &Params) -> DepthChoice {
    let med = knn_median(points, 6);
    let clamp = |d: f64| (d.round() as usize).clamp(DEPTH_RANGE.0, DEPTH_RANGE.1);
    let d0 = if med > 0.0 { clamp(1.0 / med) } else { DEPTH_RANGE.1 / 4 };
    let mut scan = Vec::new();
    let mut last = 0;
    for k in SCAN_STEPS.0..=SCAN_STEPS.1 {
        let d = clamp(d0 as f64 * 1.25f64.powi(k));
        if d == last {
            continue;
        }
        last = d;
        let Ok(g) = grid::build(points, extent, d, params.grid.max_cells) else {
            break;
        };
        let tau = params.tau_for(d);
        let fill = params.segment.fill_holes_below.unwrap_or(tau);
        let c = components::segment(&g, tau, fill);
        let cells: usize = c.segments.iter().map(|s| s.cells.len()).sum();
        let holes = if cells > 0 {
            c.filled_cells as f64 / cells as f64
        } else {
            1.0
        };
        scan.push((d, c.segments.len(), holes));
    }
    // Longest run of equal non-zero counts; coarser wins ties.
    let (mut best_start, mut best_len) = (0, 0);
    let mut i = 0;
    while i < scan.len() {
        let mut j = i;
        while j + 1 < scan.len() && scan[j + 1].1 == scan[i].1 {
            j += 1;
        }
        if scan[i].1 > 0 && j - i + 1 > best_len {
            best_start = i;
            best_len = j - i + 1;
        }
        i = j + 1;
    }
    let depth = if best_len == 0 {
        d0
    } else {
        let run = &scan[best_start..best_start + best_len];
        run.iter()
            .rev()
            .find(|s| s.2 < MAX_HOLE_FRACTION)
            .unwrap_or(&run[0])
            .0
    };
    DepthChoice {
        knn6_median: med,
        d0,
        scan,
        depth,
    }
}

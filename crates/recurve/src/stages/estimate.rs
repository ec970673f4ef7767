//! What the data says about itself, before any grid is built (issue 4): sampling spacing,
//! gaps along the curves, outlier (background) density, and — after the projection — the noise
//! width. The automatic `d` ([`super::density`]) starts from these figures, `--explain` prints
//! them, and they go into the output's `params.estimates`.
//!
//! **Method.** One k-nearest-neighbour pass (ring searches in a bucket grid of all points,
//! queries from a deterministic subsample of at most [`KNN_SAMPLE`] points) gives each sampled point its
//! distances to the 1st, 2nd and 6th neighbours. The background density `ρ` comes from block
//! counts ([`components::background_density`], a low quantile of 32×32 block counts, so the
//! curves themselves do not raise it). A sampled point is *isolated* — background, not curve —
//! when its 6th neighbour is farther than half the distance at which a uniform background of
//! density `ρ` holds 6 points, `r₆ = √(6/(πρ))`: a background point is that close with
//! probability `P(Poisson(1.5) ≥ 6) ≈ 0.5 %`, a curve point only where the curve is less than
//! four times denser than the background. Over the points that are not isolated:
//! - *spacing* is the median distance to the nearest neighbour;
//! - *gap* is the [`GAP_QUANTILE`] quantile of the distance to the 2nd neighbour: on a sampled
//!   curve the two nearest neighbours are the samples on either side, so the 2nd-neighbour
//!   distance is the wider of the two gaps, and its upper quantile is the widest gap the grid
//!   must still bridge.
//!
//! The *noise width* needs a curve to measure against: it is the refit's estimate
//! ([`super::projection::refit`]), the median over curve vertices of the RMS normal offset of
//! the points in the vertex's inscribed circle.
//!
//! Cost: a bucket sort of all points (O(N), shared with the density scan) and at most 5·10⁴
//! queries.

use rayon::prelude::*;

use crate::geom::bucket_grid::BucketGrid;
use crate::geom::kdtree::KdTree;
use crate::geom::Point;
use crate::stages::components;

/// Points queried for the k-NN statistics at most (a deterministic, evenly strided subsample).
/// Medians and quantiles from 5·10⁴ points scatter by well under 1 % (10⁵ cost 0.03 s more at
/// 1M points, one thread).
pub const KNN_SAMPLE: usize = 50_000;
/// Quantile of the 2nd-neighbour distance reported as the widest gap.
pub const GAP_QUANTILE: f64 = 0.9;
/// Average points per query (over the 3 × 3 cells around it) above which [`estimate_in`]
/// uses the k-d tree instead of ring searches: on well-spread data a query reads ~50, on a
/// few tight clusters (the degenerate-input tests) thousands.
pub const KNN_GRID_MAX_READS: u64 = 512;
/// A point is isolated when its 6th neighbour is farther than this fraction of `r₆`.
pub const ISOLATION_FRACTION: f64 = 0.5;

/// The estimates, in unit-box units (the CLI's `--explain` converts lengths to input units).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Estimates {
    /// Points given.
    pub points: usize,
    /// Points whose neighbours were measured.
    pub sampled: usize,
    /// Median distance to the 6th nearest neighbour over the sampled points (isolated ones
    /// included; the initial estimate of `d` is its inverse).
    pub knn6_median: f64,
    /// Median nearest-neighbour distance over the sampled points that are not isolated.
    pub spacing: f64,
    /// [`GAP_QUANTILE`] quantile of the 2nd-neighbour distance over the same points.
    pub gap: f64,
    /// Background (outlier) density, points per unit area.
    pub background_density: f64,
    /// Background points expected in the whole box (`ρ` × the box's area).
    pub expected_outliers: f64,
    /// Fraction of the sampled points found isolated.
    pub isolated_fraction: f64,
    /// Median [`bend`] of the same points: about `0.6 σ/s` for samples `s` apart with noise
    /// `σ`, near 0 on clean samples (Stage 10c runs the curves through them below
    /// [`crate::stages::interpolate::CLEAN_RATIO`]); 1 when no point has neighbours on both
    /// sides.
    pub bend: f64,
    /// RMS distance of the points from the curve (set after the projection; `None` when no
    /// curve had enough points around it).
    pub noise_width: Option<f64>,
}

/// Estimates the sampling figures of unit-box `points` with the given `extent`.
pub fn estimate(points: &[Point], extent: Point) -> Estimates {
    estimate_in(&BucketGrid::new(points), points, extent)
}

/// [`estimate`] with the points already sorted into `buckets` (the pipeline shares them with
/// the density scan).
///
/// The neighbours are found by ring searches in `buckets` (exact: the same distances as the
/// k-d tree gives), unless the points are so clustered that the searches would read more than
/// [`KNN_GRID_MAX_READS`] points per query on average; then by the k-d tree. Measured on the
/// 4M-point glyph (one thread): tree build + queries 0.9 s, bucket sort + queries 0.1 s.
pub fn estimate_in(buckets: &BucketGrid, points: &[Point], extent: Point) -> Estimates {
    let n = points.len();
    let background = components::background_density(points, extent);
    let mut est = Estimates {
        points: n,
        background_density: background,
        expected_outliers: background * extent.x * extent.y,
        ..Estimates::default()
    };
    if n < 2 {
        return est;
    }
    let step = n.div_ceil(KNN_SAMPLE).max(1);
    // (1st, 2nd, 6th) neighbour distances and the bend (see [`bend`]); a neighbour that does
    // not exist counts as 0 for the 6th (too few points to say) and is skipped for the others.
    // Index 0 is the point itself.
    let pick = |p: Point, best: &[f64], near: &[Point], got: usize| {
        let at = |k: usize| if got > k { best[k].sqrt() } else { f64::NAN };
        let k6 = if got > 6 { best[6].sqrt() } else { 0.0 };
        [at(1), at(2), k6, bend(p, near[..got].iter().copied())]
    };
    let want = (BEND_NEIGHBOURS + 1).min(n);
    // The queries in cell order (the statistics do not depend on the order): in input order
    // each search read cold memory (measured, 4M points, one thread, CPU time: 100k queries
    // 0.17–0.26 s in input order, 0.02 s in cell order).
    let mut queries: Vec<(usize, Point)> = (0..n)
        .step_by(step)
        .map(|i| (buckets.cell_of(points[i]), points[i]))
        .collect();
    queries.sort_unstable_by_key(|q| q.0);
    let cost = buckets.knn_cost(queries.iter().map(|q| q.1));
    let knn: Vec<[f64; 4]> = if cost <= KNN_GRID_MAX_READS * queries.len() as u64 {
        queries
            .par_iter()
            .with_min_len(256)
            .map(|&(_, p)| match buckets.nearest(p, want) {
                Some((best, near)) => pick(p, &best, &near, want),
                None => [f64::NAN, f64::NAN, 0.0, 1.0],
            })
            .collect()
    } else {
        let tree = KdTree::new(points.iter().map(|p| (p.x, p.y)));
        queries
            .par_iter()
            .with_min_len(256)
            .map(|&(_, p)| {
                let mut buf = [(0.0f64, 0usize); BEND_NEIGHBOURS + 1];
                let got = tree.nearest(p.x, p.y, &mut buf[..want]);
                let d2 = buf.map(|b| b.0);
                let near = buf.map(|b| points[b.1]);
                pick(p, &d2, &near, got)
            })
            .collect()
    };
    est.sampled = knn.len();
    let mut k6: Vec<f64> = knn.iter().map(|d| d[2]).collect();
    est.knn6_median = median(&mut k6);
    let r6 = if background > 0.0 {
        (6.0 / (std::f64::consts::PI * background)).sqrt()
    } else {
        f64::INFINITY
    };
    let limit = ISOLATION_FRACTION * r6;
    let kept: Vec<&[f64; 4]> = knn.iter().filter(|d| d[2] <= limit).collect();
    est.isolated_fraction = 1.0 - kept.len() as f64 / knn.len() as f64;
    let mut nn: Vec<f64> = kept
        .iter()
        .map(|d| d[0])
        .filter(|x| x.is_finite())
        .collect();
    let mut nn2: Vec<f64> = kept
        .iter()
        .map(|d| d[1])
        .filter(|x| x.is_finite())
        .collect();
    est.spacing = median(&mut nn);
    let mut bends: Vec<f64> = kept.iter().map(|d| d[3]).collect();
    est.bend = median(&mut bends);
    est.gap = quantile(&mut nn2, GAP_QUANTILE);
    est
}

/// Neighbours among which [`bend`] looks for the two along the curve.
pub const BEND_NEIGHBOURS: usize = 8;

/// How far `p` is from the chord of its two neighbours along the curve, as a fraction of the
/// chord: `near` holds `p`'s nearest points, ascending (`p` itself first), `q₁` is the nearest
/// other one and `q₂` the nearest on the other side of `p` (`(q₂ − p)·(q₁ − p) < 0`). Samples
/// `s` apart with noise `σ` bend by about `0.6 σ/s`, a clean curve of curvature `κ` by `s·κ/4`
/// (a few percent even for 19 samples on an ellipse), a noisy band by a large fraction. 1
/// without such a `q₂` (an end, an outlier beside a curve). Copies of `p` are skipped; with
/// more than [`BEND_NEIGHBOURS`] copies of every sample the bend reads 1.
pub fn bend(p: Point, near: impl Iterator<Item = Point>) -> f64 {
    // Copies of p (repeated samples) are not neighbours.
    let mut near = near.skip(1).filter(|&q| q != p);
    let Some(q1) = near.next() else { return 1.0 };
    let u = q1 - p;
    let Some(q2) = near.find(|&q| (q - p).dot(u) < 0.0) else {
        return 1.0;
    };
    let chord = q2 - q1;
    let len2 = chord.dot(chord);
    if !(len2 > 0.0) {
        return 1.0;
    }
    let w = p - q1;
    chord.cross(w).abs() / len2
}

/// The median, the upper one of an even count (0 for no values).
pub(crate) fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The `q` quantile by the nearest rank below (0 for no values).
fn quantile(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).floor() as usize]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn evenly_sampled_circle_with_background() {
        // 2000 samples on a circle (spacing 2π·0.3/2000 ≈ 9.4e-4) and 3000 background points
        // (about 3 per block of the background estimate).
        let mut lcg = crate::test_util::Lcg(3);
        let mut pts: Vec<Point> = (0..2000)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / 2000.0;
                Point::new(0.5 + 0.3 * t.cos(), 0.5 + 0.3 * t.sin())
            })
            .collect();
        pts.extend((0..3000).map(|_| Point::new(lcg.next_f64(), lcg.next_f64())));
        let e = estimate(&pts, Point::new(1.0, 1.0));
        let step = std::f64::consts::TAU * 0.3 / 2000.0;
        assert!((e.spacing - step).abs() < 0.05 * step, "{e:?}");
        // Background points next to the curve are not isolated and widen the top gaps a bit.
        assert!(e.gap >= 0.99 * step && e.gap < 3.0 * step, "{e:?}");
        assert!((2000.0..4500.0).contains(&e.expected_outliers), "{e:?}");
        // Isolated: the background, less the few hundred points that fall near the curve.
        let isolated = e.isolated_fraction * (e.sampled as f64);
        assert!((2500.0..=3000.0).contains(&isolated), "{e:?}");
    }

    #[test]
    fn tiny_inputs_give_zeros_not_panics() {
        for n in 0..4 {
            let pts: Vec<Point> = (0..n).map(|k| Point::new(k as f64 * 0.1, 0.0)).collect();
            let e = estimate(&pts, Point::new(1.0, 0.1));
            assert_eq!(e.points, n);
            assert!(e.spacing.is_finite() && e.gap.is_finite(), "{e:?}");
        }
    }
}

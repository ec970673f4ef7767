//! Stage 2c — ridge split of thick bands (not in the paper; on by default, second pass only).
//!
//! A cell is valid when it holds enough points to stand out from the background (Stage 3).
//! That cannot separate two curves whose noise bands overlap: where the outline of a glyph
//! stroke has its two sides 4σ apart, the cells between them hold about a quarter of the
//! points of the cells on either side, far above any background threshold, and the whole
//! stroke becomes one solid band whose medial axis is the stroke's centre line (a glyph R with
//! 2 % noise came out as its centre line, Hausdorff 0.098 at 1M points, 0.11 at 10k).
//!
//! When the noise width `σ̂` measured by the refit (Stage 9b) spans at least
//! [`RidgeParams::min_noise_cells`] cells, the band is resolved across and its density profile
//! can be read off the counts. The pipeline then runs a second pass in which every cell holding
//! fewer than [`RidgeParams::threshold`] of the largest count within `⌈2σ̂⌉` of it (a square of
//! cells) is emptied before segmentation. Across one curve blurred by Gaussian noise the
//! counts fall to 30 % of the ridge at ±1.55σ, so a single band stays solid, only thinner;
//! between two curves 4σ apart they fall to 27 %, 5σ apart to 9 %, so the band splits along
//! the valley. With the counts' Poisson scatter some valley cells of two curves 4σ apart stay
//! above the threshold and keep the band joined; the split is reliable from about 4.5σ.
//! Measured: the 2 %-noise glyph R of the speed benchmark, 1M points, Hausdorff 0.098 →
//! 0.030 with the right topology; on the shared cases a 10 %-noise gear 0.277 → 0.089 and a
//! 5 %-noise star with outliers 0.303 → 0.200 (both topologies right now), a 5 %-noise
//! ellipse 0.0179 → 0.0151; a 2 %-noise ampersand 0.0741 → 0.0709 and a 10 %-noise S 0.272 →
//! 0.283; nothing else changed (on the others the noise is under a cell).
//!
//! With the noise under a cell the counts are too coarse for a profile (a few points per
//! cell, Poisson noise): applied there, the rule broke clean bands (low-noise median 0.0057 →
//! 0.020 on the shared cases), hence the condition.
//!
//! **The split checked against the points (seventeenth session).** The valley test reads
//! counts of a few points per cell where the noise spans one or two cells, and their scatter
//! can cut a single band or a pair of bands into pieces that the later stages cannot mend: on
//! a fresh draw of the 1 %-noise nut (noise 1.1 cells) the split emptied 237 cells, 590 of
//! the 5000 points, and the result was 7 open pieces (0.029) where the run without the split
//! gives Stage 12 one band to split into the nut's two outlines (0.0040, topology right);
//! pairs of concentric circles at 1–1.5 % noise came out wrong on every seed (0.034–0.054),
//! and 5 %-noise ellipses and 3 %-noise sines kept a wiggle of the cut band. So where the
//! result took the split, Stage 1 expects no background and the noise spans fewer than
//! [`CHECK_MAX_NOISE_CELLS`] cells, the pipeline runs once more at the result's `d` (after
//! Stage 14) without the split, through Stages 12 and 13, and the run whose curves explain
//! the points better by Stage 13's likelihood ([`super::ring::mixture_loglik`], the score of
//! Stage 14) is kept ([`RidgeCheck::unsplit_wins`]). The two runs differ only in the cells
//! emptied, so no margin is asked. Where the split is right the likelihood says so by
//! hundreds of nats: a 2 %-noise ampersand's split outlines against its strokes' centre lines
//! 1708 against 1219 on the shared case, 500–1400 on its fresh draws.
//!
//! Measured (session harness: the 51 shared cases with a truth and 141 fresh draws, 67 more
//! draws, 88 draws among 50–130 % outliers, 80 random draws): 6 runs better by over 10 %, none
//! worse by as much (the most, 9 %: a 2 %-noise nut draw whose two outlines' bands overlap,
//! wrong either way, 0.044 → 0.048, the split's four pieces against the band's middle line) —
//! the nut draw 0.0293 → 0.0040 (topology right), three 5 %-noise ellipse draws
//! 0.018–0.026 → 0.011–0.013, a non-uniform 2.5 %-noise ellipse with 10 % sparse outliers
//! 0.333 → 0.030 (topology right), a non-uniform concentric pair 0.039 → 0.034; on `recurve
//! synth` draws made for it, concentric circles at 1–1.5 % noise 0.034–0.054 → 0.002–0.005 on
//! 6 of 6 seeds with the topology right, 3 %-noise sines 0.041 → 0.015 and 0.020 → 0.014, a
//! 3 %-noise rectangle 0.0165 → 0.0066. Among outliers (Stage 1 measures a background) the
//! check does not run: the likelihood rewards curves through clumps of outliers (Stage 14's
//! module doc), and the speed benchmark's million points (10 % outliers) would pay a second
//! run. Measured with it running there too: the harness's 8 such runs tied (Stage 13's ring
//! in both), a 5 %-noise ellipse with 50 % outliers improved (0.051 → 0.032), and 2 %-noise
//! glyph R draws whose noise tails Stage 1 took for a background (12 % of the points) came
//! out 0.11–0.34 → 0.08 (topology wrong in both). Stage 1 now sees no background there
//! ([`super::components::background_density`]), and at its finer `d` (41 against 21) the
//! noise spans 2.4 cells, the split stands unchecked, and the R comes out 0.032–0.044.
//!
//! The emptied cells' points leave the grid (the returned grid's `order` no longer lists
//! them) and are counted in [`RidgeSplit::points`]. Cost O(cells · 1) with a separable
//! running maximum (written by hand: a van Herk/Gil-Werman filter is a dozen lines and no
//! image crate works on our count grid without copying it).

use crate::stages::grid::OccupancyGrid;

/// Parameters of the ridge split.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[non_exhaustive]
pub struct RidgeParams {
    /// Run the second pass when the noise is wide enough. Default `true`.
    pub enabled: bool,
    /// Smallest noise width `σ̂`, in cells, for the split. Default 1.
    pub min_noise_cells: f64,
    /// A cell holding less than this fraction of the largest count within `2σ̂` is emptied.
    /// Default 0.3 (between a single band's count at ±1.55σ and the valley between two bands
    /// 4σ apart, see the module docs).
    pub threshold: f64,
    /// Where Stage 1 expects no background, check the split against the points: run the
    /// pipeline once more at the result's `d` without the split and keep whichever result
    /// explains the points better by Stage 13's likelihood (see the module docs, "The split
    /// checked against the points"). Default `true`.
    #[serde(default = "crate::params::default_true")]
    pub check: bool,
}

impl Default for RidgeParams {
    fn default() -> Self {
        RidgeParams {
            enabled: true,
            min_noise_cells: 1.0,
            threshold: 0.3,
            check: true,
        }
    }
}

/// The check ([`RidgeParams::check`]) runs only where the first pass's noise spans fewer
/// cells than this. Over the 93 checked runs of the seventeenth session's measurement (module
/// docs) the unsplit run won by more than 20 nats only at 1.03–1.57 cells, and never beyond
/// 2.07 (8 nats there, a tie); where the noise spans more cells, the counts across the band
/// resolve its profile. On a 200 000-point pair of concentric circles (4.4 cells) the check's
/// run took 3.8 s on top of the 2.9 s of the whole command, for the same result.
pub const CHECK_MAX_NOISE_CELLS: f64 = 2.0;

/// The check of a ridge split against the unsplit run at the same `d`
/// ([`RidgeParams::check`]).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RidgeCheck {
    /// The `d` of both runs (the result's, after Stage 14).
    pub depth: usize,
    /// Points scored.
    pub scored: usize,
    /// Log-likelihood of the scored points under the split run's curves (nats).
    pub split_loglik: f64,
    /// The same under the unsplit run's curves; `None` where that run failed or left no curve
    /// to score.
    pub unsplit_loglik: Option<f64>,
    /// Vuong's statistic of the unsplit run against the split one (positive: the unsplit
    /// explains the points better).
    pub z: Option<f64>,
    /// Whether the split run's result was kept.
    pub kept_split: bool,
    /// The split that was checked (also in `stats.ridge` where it was kept).
    pub split: RidgeSplit,
}

impl RidgeCheck {
    /// Whether the unsplit run's result replaces the split one's: its likelihood is higher.
    /// Both runs work at the same `d` with the same estimates and differ only in the cells
    /// emptied, so neither has more freedom to follow the noise, and no margin is asked
    /// (unlike Stage 14's finer grids, [`crate::stages::resolution::MIN_GAIN`]).
    pub fn unsplit_wins(&self) -> bool {
        self.unsplit_loglik.is_some_and(|u| u > self.split_loglik)
    }
}

/// What the ridge split did.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RidgeSplit {
    /// Half-side, in cells, of the square whose largest count a cell is compared with.
    pub radius: usize,
    /// The noise width of the first pass, in cells.
    pub noise_cells: f64,
    /// Cells emptied.
    pub cells: usize,
    /// Points in the emptied cells (discarded).
    pub points: usize,
}

/// Largest value within `r` of every position of `v` (a running maximum in O(len) whatever
/// `r`: van Herk / Gil-Werman, over `v` padded with `r` zeros each side so that every window
/// is `2r + 1` long; counts are never negative, so the padding changes no maximum).
fn running_max(v: &[u32], r: usize, out: &mut Vec<u32>) {
    out.clear();
    let n = v.len();
    if n == 0 {
        return;
    }
    let w = 2 * r + 1;
    let len = n + 2 * r;
    let at = |k: usize| if k < r || k >= r + n { 0 } else { v[k - r] };
    // Prefix maxima within each block of w (left to right) and suffix maxima (right to left).
    let mut pre = vec![0u32; len];
    let mut suf = vec![0u32; len];
    for k in 0..len {
        pre[k] = if k % w == 0 {
            at(k)
        } else {
            pre[k - 1].max(at(k))
        };
    }
    for k in (0..len).rev() {
        suf[k] = if k % w == w - 1 || k == len - 1 {
            at(k)
        } else {
            suf[k + 1].max(at(k))
        };
    }
    // The window of position i is [i, i + 2r] in padded coordinates: one whole block, or the
    // suffix of one block and the prefix of the next.
    out.extend((0..n).map(|i| suf[i].max(pre[i + 2 * r])));
}

/// The largest value of `v` (an `nx × ny` grid, row by row) within a square of half-side `r`
/// around every position. Separable: the maximum along each row, then along each column of
/// that. Also Stage 1's dilation of the densest blocks
/// ([`super::components::background_density`]).
pub(crate) fn local_max(v: &[u32], nx: usize, ny: usize, r: usize) -> Vec<u32> {
    let mut rows = vec![0u32; nx * ny];
    let mut buf = Vec::new();
    for j in 0..ny {
        running_max(&v[j * nx..(j + 1) * nx], r, &mut buf);
        rows[j * nx..(j + 1) * nx].copy_from_slice(&buf);
    }
    let mut col = vec![0u32; ny];
    let mut local = vec![0u32; nx * ny];
    for i in 0..nx {
        for j in 0..ny {
            col[j] = rows[j * nx + i];
        }
        running_max(&col, r, &mut buf);
        for j in 0..ny {
            local[j * nx + i] = buf[j];
        }
    }
    local
}

/// Empties the cells of `grid` holding less than `threshold` of the largest count within a
/// square of half-side `radius` cells; returns the new grid and what was done.
pub fn split(grid: &OccupancyGrid, radius: usize, threshold: f64) -> (OccupancyGrid, RidgeSplit) {
    let (nx, ny) = (grid.nx, grid.ny);
    let local = local_max(&grid.counts, nx, ny, radius);
    let mut report = RidgeSplit {
        radius,
        ..Default::default()
    };
    let mut counts = grid.counts.clone();
    for (c, count) in counts.iter_mut().enumerate() {
        if *count > 0 && (*count as f64) < threshold * local[c] as f64 {
            report.cells += 1;
            report.points += *count as usize;
            *count = 0;
        }
    }
    let mut start = Vec::with_capacity(counts.len() + 1);
    let mut order = Vec::with_capacity(grid.order.len() - report.points);
    start.push(0u32);
    for (c, &count) in counts.iter().enumerate() {
        if count > 0 {
            order.extend_from_slice(grid.points_in(c));
        }
        start.push(order.len() as u32);
    }
    let out = OccupancyGrid {
        depth: grid.depth,
        nx,
        ny,
        h: grid.h,
        counts,
        start,
        order,
    };
    (out, report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Point;
    use crate::stages::grid;

    #[test]
    fn running_max_matches_the_naive_window() {
        let v: Vec<u32> = (0..97u32).map(|k| (k * 37 + 11) % 23).collect();
        for r in 0..9 {
            let mut got = Vec::new();
            running_max(&v, r, &mut got);
            for (i, &g) in got.iter().enumerate() {
                let (lo, hi) = (i.saturating_sub(r), (i + r).min(v.len() - 1));
                assert_eq!(g, *v[lo..=hi].iter().max().unwrap(), "r {r}, i {i}");
            }
        }
    }

    /// Points on horizontal lines at the given heights, Gaussian-like noise (sum of uniforms).
    fn lines(ys: &[f64], sigma: f64) -> Vec<Point> {
        let mut lcg = crate::test_util::Lcg(7);
        let mut pts = Vec::new();
        for &y in ys {
            for _ in 0..40_000 {
                let x = 0.1 + 0.8 * lcg.next_f64();
                // Sum of 12 uniforms − 6: mean 0, variance 1.
                let g: f64 = (0..12).map(|_| lcg.next_f64()).sum::<f64>() - 6.0;
                pts.push(Point::new(x, y + sigma * g));
            }
        }
        pts
    }

    /// Segments of at least 10 cells (8-connected, holes under 10 cells filled).
    fn bands(g: &OccupancyGrid) -> usize {
        crate::stages::components::segment(g, 10.0, 10.0, 1)
            .segments
            .len()
    }

    #[test]
    fn two_bands_five_noise_widths_apart_split_and_one_band_stays_whole() {
        let sigma = 0.02;
        let d = 150; // cell 0.0067: σ is 3 cells
        let r = (2.0 * sigma * d as f64).ceil() as usize;
        let two = grid::build(
            &lines(&[0.45, 0.55], sigma),
            Point::new(1.0, 1.0),
            d,
            1 << 22,
        )
        .unwrap();
        assert_eq!(bands(&two), 1, "the unsplit grid is one band");
        let (split2, rep) = split(&two, r, 0.3);
        split2.validate().unwrap();
        assert_eq!(bands(&split2), 2, "{rep:?}");
        assert_eq!(split2.order.len() + rep.points, two.order.len());
        let one = grid::build(&lines(&[0.5], sigma), Point::new(1.0, 1.0), d, 1 << 22).unwrap();
        let (split1, _) = split(&one, r, 0.3);
        assert_eq!(bands(&split1), 1);
    }
}

//! Stage 12 — doubled bands split (not in the paper; on by default; it runs after the whole
//! pipeline, on its output curves).
//!
//! Two closed curves closer than about 5 noise widths — a nut's hexagon and its bore, the
//! two faces of a wall in a scan slice, a pipe's inner and outer wall — fill one band of
//! cells at every resolution: the points between them are as dense as the points on them.
//! The grid, its medial axis and every later stage then see one curve, and the pipeline
//! returns the band's middle line. The 1 %-noise nut of the shared cases (hexagon and circle
//! 2.5 noise widths apart at the flats) came out as one rounded curve between the two,
//! Hausdorff 0.042, none of its 6 corners; no `--depth` from 40 to 80 separated them.
//!
//! The band shows itself in the points' offsets across the curve. For every closed output
//! curve, the points nearest to it within [`BAND_SIGMAS`] noise widths (Stage 9b's `σ̂`) are
//! binned by arc length into windows of at least [`WINDOW_SIGMAS`] noise widths, and two
//! models of their signed offsets are fitted by EM, both with a uniform background for
//! outliers:
//! - one band: one normal per window (its own mean), one width for the curve;
//! - two bands: two normals per window (own means and mixing weight), one width.
//!
//! The curve is a doubled band when all of these hold ([`BandTest::doubled`]):
//! - the two-band model's log-likelihood beats the one-band model's by more than the BIC
//!   penalty of its extra parameters (two per window: `windows · ln n`);
//! - the bands are apart: the median over the windows of the means' distance is at least
//!   [`MIN_SEPARATION`] widths (below 2 a mixture of two equal normals has one mode);
//! - both bands hold points: the median smaller weight is at least [`MIN_WEIGHT`];
//! - the points show a valley between the bands: pooled over the windows, the density
//!   within a quarter of the half-distance of the midline is at most [`MAX_DIP`] of the
//!   density within a quarter of the half-distance of the two means, both less the
//!   background's share (the two-band model's uniform component, spread evenly over the
//!   band). Outliers fill the valley as much as the peaks: a nut among 130 % outliers
//!   (hexagon and bore merged into one rounded curve between them, Hausdorff 0.057) measured
//!   0.62 on the raw counts and 0.54 with the background taken off; it is split now (0.019,
//!   topology right, on both of two draws; nothing else changed on 347 runs).
//!
//! The valley test is what keeps thick single bands whole. A band of uniform width (a thick
//! pen stroke, a thresholded image) is fitted better by two normals than by one, and passes
//! the first three tests (synthetic: gain 380 for a penalty 200, separation 3.0); its density
//! has no valley (0.88–1.0). Two normals 2.5 widths apart have almost none either (0.90), so
//! two curves that close along their whole length stay merged; the nut passes (0.38) because
//! its hexagon's corners stand off the circle. Measured on the output curves of the 70 shared
//! cases: the nut is the only curve flagged; single bands had gains far under their penalties
//! (in a prototype: a 1 %-noise ellipse 22 for 264, the 2 %-noise rectangle 17 for 168) or no
//! valley. On 347 synthetic cases (gears, stars, rectangles, ellipses, spirals, sines,
//! concentric circles, crossings, glyphs; with and without outliers) the curves flagged were
//! nuts, concentric circles, merged spiral turns and glyph outlines merged with their
//! counters; the reruns refused the last two (step 3).
//!
//! A flagged curve is split by rerunning the pipeline on its points:
//! 1. its points (all of them, not only the band's) go to the side of the window's midline
//!    they lie on, and the pipeline (this stage off) runs on each side's points;
//! 2. each run's longest curve must be closed; the curve's points are then reassigned to the
//!    nearer of those two curves (the windows' midlines are coarse at the corners), and the
//!    pipeline runs again on each side;
//! 3. the split is kept when each of the second runs returns exactly one closed curve.
//!
//! The other curves are left as they are. On the 1 %-noise nut: Hausdorff 0.042 → 0.0036,
//! the right topology, 6 of 6 corners (the first runs alone: 0.028, a stray piece and 5 of
//! 6 corners).
//!
//! Clean samples are not tested (where Stage 10c ran the curves through them, their offsets
//! are all about zero). Open curves are not tested: an open curve that runs along a band and back (as the
//! uneven-density rectangle's does) shows the same two offsets, and splitting it helps
//! nothing.
//!
//! Cost: the tests read at most [`MAX_TEST_POINTS`] points (every `k`-th), and a curve's EM
//! fits first run on [`PRETEST_POINTS`] of its band points. On the shared cases of 3000–6000
//! points the stage takes 5–30 ms (the nearest-curve query about 7 ms, the EM fits 1–6 ms per
//! curve): their median library time went 0.0124 → 0.0210 s, the total over the 70 cases
//! 1.47 → 2.11 s (one session, `recurve bench quality`). At 1M points it takes 17 ms. A split
//! reruns the pipeline four times on that curve's points (the 5000-point nut: 0.12 s in all).

use crate::geom::Point;
use crate::metrics::curveset::CurveSet;
use crate::stages::estimate::median;

/// Parameters of Stage 12.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[non_exhaustive]
pub struct DoubledParams {
    /// Test the closed output curves for doubled bands and split them. Default `true`.
    pub enabled: bool,
}

impl Default for DoubledParams {
    fn default() -> Self {
        DoubledParams { enabled: true }
    }
}

/// Points within this many noise widths of a curve are its band's.
pub const BAND_SIGMAS: f64 = 3.0;

/// Windows are at least this many noise widths long (and at most [`MAX_WINDOWS`] per curve):
/// short enough for one band's mean to follow a curve that the output rounds off. With 10
/// widths, a gear with 20 % outliers, whose output curve cut its teeth, showed its tips and
/// roots as two bands within each window and was split into a tip curve and a root curve.
pub const WINDOW_SIGMAS: f64 = 4.0;

/// Most windows per curve.
pub const MAX_WINDOWS: usize = 200;

/// Fewest band points per window on average (fewer windows where the curve has fewer
/// points): each window fits two means and a weight. With 2 points per window (a sparse
/// 400-point ellipse of the property tests) the two normals of each window sat on single
/// points, and the ellipse came out as two curves.
pub const MIN_WINDOW_POINTS: usize = 30;

/// The models' widths are kept above this fraction of the noise width (so that no normal
/// collapses onto a few points).
pub const MIN_WIDTH: f64 = 0.1;

/// Fewest band points for a test.
pub const MIN_POINTS: usize = 200;

/// Smallest median distance of the two bands' means, in widths.
pub const MIN_SEPARATION: f64 = 2.0;

/// Smallest median weight of the smaller band.
pub const MIN_WEIGHT: f64 = 0.25;

/// Largest ratio of the density at the midline to that at the two means (see module docs):
/// about that of two normal bands 3.3 widths apart (3 widths: 0.65, 3.5: 0.45). The curves
/// of the gears with 20 % outliers of the synthetic sets, rounded at the teeth, measured
/// 0.61–0.74; the doubled bands of nuts and concentric circles 0.02–0.49.
pub const MAX_DIP: f64 = 0.55;

/// Points read for the tests at most (every `k`-th input point): the 5000-point nut's band
/// passes with a gain 4.5 times its penalty; with 20 000 the tests of a 1M-point glyph's two
/// curves took 44 ms.
pub const MAX_TEST_POINTS: usize = 8_000;

/// Points of the pretest (see [`test_band`]).
pub const PRETEST_POINTS: usize = 1500;

/// The full test runs when the pretest's gain reaches this fraction of its penalty. One band
/// gains about a χ² with two degrees of freedom per window (about the windows' count), so
/// about `1/ln n` of its penalty (0.14 at 1500 points); the nuts' bands gained 1.7–13 times
/// their penalties on all their points, and a gain grows with the points, the penalty with
/// their logarithm.
pub const PRETEST_GAIN: f64 = 0.25;

/// Most samples of the output curves for the nearest-curve query (see
/// `Pipeline::split_doubled`).
pub const MAX_SAMPLES: f64 = 50_000.0;

/// EM iterations of each model at most.
const EM_ITERATIONS: usize = 60;

/// EM stops when an iteration gains less log-likelihood than this (nats; the tests compare
/// gains of tens to thousands).
const EM_TOLERANCE: f64 = 0.01;

/// What the test measured on one curve.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BandTest {
    /// Index of the curve in the pipeline's output.
    pub curve: usize,
    /// Band points read.
    pub points: usize,
    /// Windows along the curve.
    pub windows: usize,
    /// Log-likelihood of the two-band model minus that of the one-band model.
    pub gain: f64,
    /// BIC penalty of the two-band model's extra parameters.
    pub penalty: f64,
    /// Median distance of the two means, in widths of the two-band model.
    pub separation: f64,
    /// Median weight of the smaller band.
    pub min_weight: f64,
    /// Density at the midline over that at the means.
    pub dip: f64,
    /// Width of the one-band model (input units).
    pub width_one: f64,
    /// Width of the two-band model (input units).
    pub width_two: f64,
    /// Each window's midline offset (input units), to split the points by.
    #[serde(skip)]
    pub midlines: Vec<f64>,
    /// Whether the split was tried and kept.
    pub split: bool,
    /// Points the second reruns of a kept split discarded as outliers (not in
    /// `stats.outlier_points`, which counts the first run's).
    pub rerun_outliers: usize,
    /// Why a flagged curve was not split (empty when it was, or when it was not flagged).
    pub note: String,
}

impl BandTest {
    /// Whether the offsets show two bands (all four tests of the module docs).
    pub fn doubled(&self) -> bool {
        self.gain > self.penalty
            && self.separation >= MIN_SEPARATION
            && self.min_weight >= MIN_WEIGHT
            && self.dip <= MAX_DIP
    }

    /// The window of arc length `s` on a curve of length `length`.
    pub fn window_of(&self, s: f64, length: f64) -> usize {
        window_index(s, length, self.windows)
    }
}

/// What Stage 12 did.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DoubledBands {
    /// The curves tested that the two-band model fitted better than its penalty (flagged or
    /// not by the other tests), in curve order.
    pub tests: Vec<BandTest>,
    /// Curves split into two.
    pub split: usize,
}

fn window_index(s: f64, length: f64, windows: usize) -> usize {
    if length <= 0.0 || windows == 0 {
        return 0;
    }
    (((s / length) * windows as f64).floor().max(0.0) as usize).min(windows - 1)
}

/// Signed offsets: for every point of `points`, the curve of `set` it is nearest to, its arc
/// length on it and its signed distance (positive on the left of the curve's direction).
pub(crate) fn offsets(set: &CurveSet, points: &[Point]) -> Vec<(usize, f64, f64)> {
    set.query(points)
        .iter()
        .zip(points)
        .map(|(h, &q)| {
            let (ci, s) = set.arc_position(h.seg, h.t);
            let (a, b) = set.segment(h.seg);
            let side = if (b - a).cross(q - a) >= 0.0 {
                1.0
            } else {
                -1.0
            };
            (ci, s, side * h.dist)
        })
        .collect()
}

fn normal_pdf(x: f64, mean: f64, sd: f64) -> f64 {
    let z = (x - mean) / sd;
    (-0.5 * z * z).exp() / (sd * (2.0 * std::f64::consts::PI).sqrt())
}

/// The test of one curve of `length` from its band points' `(arc length, signed offset)`
/// (`|offset| < BAND_SIGMAS · sigma`); `None` under [`MIN_POINTS`].
pub fn test_band(curve: usize, st: &[(f64, f64)], length: f64, sigma: f64) -> Option<BandTest> {
    // A pretest on every k-th point: the EM fits are the dear part, and most curves are one
    // band, whose gain stays far under the penalty on any share of its points.
    if st.len() > 2 * PRETEST_POINTS {
        let stride = st.len().div_ceil(PRETEST_POINTS);
        let sub: Vec<(f64, f64)> = st.iter().step_by(stride).copied().collect();
        let pre = fit_band(curve, &sub, length, sigma)?;
        if pre.gain < PRETEST_GAIN * pre.penalty {
            return Some(pre);
        }
    }
    fit_band(curve, st, length, sigma)
}

/// [`test_band`] on all of `st`.
fn fit_band(curve: usize, st: &[(f64, f64)], length: f64, sigma: f64) -> Option<BandTest> {
    let n = st.len();
    if n < MIN_POINTS || !(sigma > 0.0) || !(length > 0.0) {
        return None;
    }
    let band = BAND_SIGMAS * sigma;
    let uniform = 1.0 / (2.0 * band);
    let floor_sd = MIN_WIDTH * sigma;
    let nb = ((length / (WINDOW_SIGMAS * sigma)).floor() as usize)
        .min(n / MIN_WINDOW_POINTS)
        .clamp(1, MAX_WINDOWS);
    let win: Vec<usize> = st
        .iter()
        .map(|&(s, _)| window_index(s, length, nb))
        .collect();
    let mut count = vec![0usize; nb];
    for &w in &win {
        count[w] += 1;
    }

    // One band plus background.
    let mut mu = vec![0.0; nb];
    for (&w, &(_, t)) in win.iter().zip(st) {
        mu[w] += t / count[w] as f64;
    }
    let (mut sd1, mut beta1) = (sigma, 0.1);
    let mut g = vec![0.0; n];
    let mut last = f64::NEG_INFINITY;
    for _ in 0..EM_ITERATIONS {
        let mut ll = 0.0;
        for k in 0..n {
            let a = (1.0 - beta1) * normal_pdf(st[k].1, mu[win[k]], sd1);
            let tot = a + beta1 * uniform;
            g[k] = a / tot;
            ll += tot.ln();
        }
        if ll - last < EM_TOLERANCE {
            break;
        }
        last = ll;
        let (mut num, mut den) = (vec![0.0; nb], vec![0.0; nb]);
        for k in 0..n {
            num[win[k]] += g[k] * st[k].1;
            den[win[k]] += g[k];
        }
        for w in 0..nb {
            if den[w] > 1e-9 {
                mu[w] = num[w] / den[w];
            }
        }
        let (mut ss, mut gs) = (0.0, 0.0);
        for k in 0..n {
            let r = st[k].1 - mu[win[k]];
            ss += g[k] * r * r;
            gs += g[k];
        }
        sd1 = (ss / gs.max(1e-300)).sqrt().max(floor_sd);
        beta1 = (1.0 - gs / n as f64).clamp(1e-6, 0.95);
    }
    let ll1: f64 = (0..n)
        .map(|k| ((1.0 - beta1) * normal_pdf(st[k].1, mu[win[k]], sd1) + beta1 * uniform).ln())
        .sum();

    // Two bands plus background.
    let mut m1: Vec<f64> = mu.iter().map(|m| m - sd1).collect();
    let mut m2: Vec<f64> = mu.iter().map(|m| m + sd1).collect();
    let mut wt = vec![0.5; nb];
    let (mut sd2, mut beta2) = (0.7 * sd1, beta1);
    let mut ga = vec![0.0; n];
    let mut gc = vec![0.0; n];
    let mut last = f64::NEG_INFINITY;
    for _ in 0..EM_ITERATIONS {
        let mut ll = 0.0;
        for k in 0..n {
            let (t, w) = (st[k].1, win[k]);
            let a = (1.0 - beta2) * wt[w] * normal_pdf(t, m1[w], sd2);
            let c = (1.0 - beta2) * (1.0 - wt[w]) * normal_pdf(t, m2[w], sd2);
            let tot = a + c + beta2 * uniform;
            ga[k] = a / tot;
            gc[k] = c / tot;
            ll += tot.ln();
        }
        if ll - last < EM_TOLERANCE {
            break;
        }
        last = ll;
        let (mut na, mut da, mut nc, mut dc) =
            (vec![0.0; nb], vec![0.0; nb], vec![0.0; nb], vec![0.0; nb]);
        for k in 0..n {
            let w = win[k];
            na[w] += ga[k] * st[k].1;
            da[w] += ga[k];
            nc[w] += gc[k] * st[k].1;
            dc[w] += gc[k];
        }
        for w in 0..nb {
            if da[w] > 1e-9 {
                m1[w] = na[w] / da[w];
            }
            if dc[w] > 1e-9 {
                m2[w] = nc[w] / dc[w];
            }
            if da[w] + dc[w] > 1e-9 {
                wt[w] = da[w] / (da[w] + dc[w]);
            }
        }
        let (mut ss, mut gs) = (0.0, 0.0);
        for k in 0..n {
            let w = win[k];
            let (ra, rc) = (st[k].1 - m1[w], st[k].1 - m2[w]);
            ss += ga[k] * ra * ra + gc[k] * rc * rc;
            gs += ga[k] + gc[k];
        }
        sd2 = (ss / gs.max(1e-300)).sqrt().max(floor_sd);
        beta2 = (1.0 - gs / n as f64).clamp(1e-6, 0.95);
    }
    let ll2: f64 = (0..n)
        .map(|k| {
            let (t, w) = (st[k].1, win[k]);
            let two = wt[w] * normal_pdf(t, m1[w], sd2) + (1.0 - wt[w]) * normal_pdf(t, m2[w], sd2);
            ((1.0 - beta2) * two + beta2 * uniform).ln()
        })
        .sum();

    let filled: Vec<usize> = (0..nb).filter(|&w| count[w] > 0).collect();
    let sep: Vec<f64> = (0..nb).map(|w| (m2[w] - m1[w]).abs() / sd2).collect();
    let separation = median(&mut filled.iter().map(|&w| sep[w]).collect::<Vec<_>>());
    let min_weight = median(
        &mut filled
            .iter()
            .map(|&w| wt[w].min(1.0 - wt[w]))
            .collect::<Vec<_>>(),
    );
    // Counts in the inner and the peak intervals, less the background's share of each (the
    // model's uniform component, spread evenly over the band `[-band, band]`): outliers fill
    // the valley as much as the peaks, and the test is about the curves' points.
    let (mut inner, mut peaks) = (0.0, 0.0);
    let clipped = |a: f64, b: f64| (b.min(band) - a.max(-band)).max(0.0);
    for w in 0..nb {
        if sep[w] < MIN_SEPARATION || count[w] == 0 {
            continue;
        }
        let (mid, half) = (0.5 * (m1[w] + m2[w]), 0.5 * (m2[w] - m1[w]).abs());
        let per_offset = beta2 * count[w] as f64 * uniform;
        inner -= per_offset * clipped(mid - 0.25 * half, mid + 0.25 * half);
        peaks -= per_offset
            * (clipped(mid - 1.25 * half, mid - 0.75 * half)
                + clipped(mid + 0.75 * half, mid + 1.25 * half));
    }
    for k in 0..n {
        let w = win[k];
        if sep[w] < MIN_SEPARATION {
            continue;
        }
        let half = 0.5 * (m2[w] - m1[w]).abs();
        let u = (st[k].1 - 0.5 * (m1[w] + m2[w])).abs() / half;
        if u < 0.25 {
            inner += 1.0;
        } else if (0.75..1.25).contains(&u) {
            peaks += 1.0;
        }
    }
    // The inner interval is half as wide as the two peak intervals together.
    let dip = if peaks <= 0.0 {
        f64::INFINITY
    } else {
        (2.0 * inner / peaks).max(0.0)
    };
    Some(BandTest {
        curve,
        points: n,
        windows: nb,
        gain: ll2 - ll1,
        penalty: nb as f64 * (n as f64).ln(),
        separation,
        min_weight,
        dip,
        width_one: sd1,
        width_two: sd2,
        midlines: (0..nb).map(|w| 0.5 * (m1[w] + m2[w])).collect(),
        split: false,
        rerun_outliers: 0,
        note: String::new(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::{gauss, Lcg};

    /// Offsets along a curve of length 1 (100 widths of 0.01) with `n` points drawn by `draw`.
    fn offsets_of(n: usize, mut draw: impl FnMut(&mut Lcg) -> f64) -> Vec<(f64, f64)> {
        let mut rng = Lcg(7);
        (0..n).map(|_| (rng.next_f64(), draw(&mut rng))).collect()
    }

    fn test_of(st: &[(f64, f64)], sigma: f64) -> BandTest {
        let band = BAND_SIGMAS * sigma;
        let inside: Vec<(f64, f64)> = st.iter().copied().filter(|p| p.1.abs() < band).collect();
        test_band(0, &inside, 1.0, sigma).expect("enough points")
    }

    #[test]
    fn two_bands_with_a_valley_are_doubled() {
        // Two bands 3.5 widths apart (width 0.01).
        let st = offsets_of(4000, |r| {
            let side = if r.next_f64() < 0.5 { -0.0175 } else { 0.0175 };
            side + gauss(r, 0.01)
        });
        let t = test_of(&st, 0.02);
        assert!(t.doubled(), "{t:?}");
        assert!((t.separation - 3.5).abs() < 0.5, "{t:?}");
    }

    #[test]
    fn one_band_is_not_doubled() {
        let st = offsets_of(4000, |r| gauss(r, 0.01));
        let t = test_of(&st, 0.01);
        assert!(!t.doubled(), "{t:?}");
        assert!(t.gain < t.penalty, "{t:?}");
    }

    #[test]
    fn a_band_of_uniform_width_is_not_doubled() {
        // A thick stroke: fitted better by two normals, but with no valley between them.
        let st = offsets_of(4000, |r| 0.05 * (r.next_f64() - 0.5));
        let t = test_of(&st, 0.015);
        assert!(
            t.gain > t.penalty && t.separation >= MIN_SEPARATION,
            "{t:?}"
        );
        assert!(t.dip > MAX_DIP && !t.doubled(), "{t:?}");
    }

    #[test]
    fn two_bands_among_outliers_are_doubled() {
        // The bands of the first test, with as many outliers spread over
        // the band as points on the two curves: they fill the valley as much as the peaks
        // (raw dip about 0.6), and the background's share is taken off both.
        let st = offsets_of(8000, |r| {
            if r.next_f64() < 0.5 {
                0.12 * (r.next_f64() - 0.5)
            } else {
                let side = if r.next_f64() < 0.5 { -0.0175 } else { 0.0175 };
                side + gauss(r, 0.01)
            }
        });
        let t = test_of(&st, 0.02);
        assert!(t.doubled(), "{t:?}");
    }

    #[test]
    fn one_band_among_outliers_is_not_doubled() {
        let st = offsets_of(4000, |r| {
            if r.next_f64() < 0.3 {
                0.06 * (r.next_f64() - 0.5)
            } else {
                gauss(r, 0.01)
            }
        });
        let t = test_of(&st, 0.01);
        assert!(!t.doubled(), "{t:?}");
    }

    /// A nut's section: a hexagon of circumradius 1 and a concentric circle of radius 0.8,
    /// 2500 samples each with noise of 1 % of the diagonal (the bands overlap at the flats).
    pub(super) fn nut(seed: u64) -> Vec<crate::Point> {
        use crate::Point;
        let hex: Vec<Point> = (0..6)
            .map(|k| {
                let a = std::f64::consts::FRAC_PI_3 * k as f64;
                Point::new(a.cos(), a.sin())
            })
            .collect();
        let sigma = 0.01 * (2.0f64.powi(2) + 3.0f64).sqrt();
        let mut pts = crate::test_util::noisy_polygon(&hex, 2500, sigma, seed);
        pts.extend(crate::test_util::noisy_arc(
            Point::ZERO,
            0.8,
            std::f64::consts::TAU,
            2500,
            sigma,
            seed + 1,
        ));
        pts
    }

    #[test]
    fn a_nut_whose_bands_overlap_comes_out_as_two_closed_curves() {
        use crate::{Params, Pipeline};
        // Seed 1 merges into one band all round (as do 5 of seeds 1–11; the others break into
        // 6–8 curves, which this stage does not handle).
        let pts = nut(1);
        let rec = Pipeline::new(Params::default()).run(&pts).expect("runs");
        rec.validate().expect("valid");
        assert_eq!(
            rec.stats.doubled_split,
            1,
            "{:?} {}",
            rec.stats.doubled,
            rec.curves.len()
        );
        assert_eq!(rec.curves.len(), 2);
        assert!(rec.curves.iter().all(|c| c.closed));
        assert_eq!(rec.stats.curves, 2);
        assert!(rec.explain().contains("split into two curves"));
        // One curve is the circle, the other reaches the hexagon's corners.
        let radii = |c: &crate::Polyline| {
            let r: Vec<f64> = c.points.iter().map(|p| p.norm()).collect();
            let mean = r.iter().sum::<f64>() / r.len() as f64;
            (mean, r.iter().copied().fold(0.0, f64::max))
        };
        let (mut a, mut b) = (radii(&rec.curves[0]), radii(&rec.curves[1]));
        if a.0 > b.0 {
            std::mem::swap(&mut a, &mut b);
        }
        assert!((a.0 - 0.8).abs() < 0.02, "circle {a:?}");
        assert!((b.1 - 1.0).abs() < 0.03, "hexagon {b:?}");
        // Without the stage, one curve between the two (and without Stage 14a, whose finer
        // candidate parts the band into 8 pieces that explain the points better than that
        // one curve).
        let mut p = Params::default();
        p.doubled.enabled = false;
        p.resolution.finer_solid = false;
        let merged = Pipeline::new(p).run(&pts).expect("runs");
        assert_eq!(merged.curves.len(), 1);
    }

    #[test]
    fn many_points_of_one_band_are_decided_on_the_pretest_and_two_bands_on_all() {
        let one = offsets_of(20_000, |r| gauss(r, 0.01));
        let t = test_of(&one, 0.01);
        assert!(t.points <= PRETEST_POINTS && !t.doubled(), "{t:?}");
        let two = offsets_of(20_000, |r| {
            let side = if r.next_f64() < 0.5 { -0.0175 } else { 0.0175 };
            side + gauss(r, 0.01)
        });
        let t = test_of(&two, 0.02);
        assert!(t.points > 10_000 && t.doubled(), "{t:?}");
    }

    #[test]
    fn too_few_points_are_not_tested() {
        let st = offsets_of(MIN_POINTS - 1, |r| gauss(r, 0.01));
        assert!(test_band(0, &st, 10.0, 0.01).is_none());
        assert!(test_band(0, &offsets_of(500, |r| gauss(r, 1.0)), 10.0, 0.0).is_none());
    }
}

//! Stage 13b — curves that the background explains dropped (not in the paper; on by default;
//! it runs on the output curves, after Stage 13, where Stage 1 found no background).
//!
//! Stage 3 drops segments smaller than τ and, where Stage 1 measures a background density,
//! raises τ and the cell threshold until the background alone is unlikely to fill a segment
//! anywhere ([`super::components`]). Where outliers are sparse — a few hundred in a box whose
//! blocks are mostly empty — Stage 1's block estimate is 0 by design (isolated points, which τ
//! removes at the usual scales), and a clump of three or four outliers that falls into a few
//! neighbouring cells of a fine grid survives τ and becomes a short curve in the field: a gear
//! with 10 % outliers came out with two such curves inside it at d = 29, the grid that
//! follows its teeth (0.238; 0.032 without them), a rectangle with 30 % outliers with 17, a
//! star with 10 % with 12 (where Stage 14 took finer grids: 0.257 → 0.013 and 0.243 → 0.009
//! with this stage).
//!
//! Once the curves exist the background can be measured where Stage 1 could not: the points
//! farther than [`BAND_SIGMAS`] noise widths from every curve are the ones no curve explains,
//! and over the box less the curves' bands they give a density `ρ`. Each curve's band (the
//! points within the same distance whose nearest curve it is) is then tested against the
//! count that density puts in its area `a = 2·b·L + π·b²` (`b` the band's half-width, `L` the
//! curve's length): the curve stays where its count `n` is at least [`MIN_EXCESS`] times
//! `μ = ρ·a` and `P(Poisson(μ) ≥ n)` (Chernoff bound, `components::poisson_log_tail`)
//! is under [`LEVEL`] · `a / A`, the level shared among the `A / a` places of the box (area
//! `A`) where a clump could have made a curve of that size. A curve that follows the points
//! has hundreds of points in its band against a few expected; the gear's clumps had about ten
//! against three.
//!
//! Where a dropped curve met a kept one at a junction, the kept one's vertex there was placed
//! by Stage 10 at the least-squares meeting point of all the arms, the dropped one's
//! included; where the kept curve turns back by over 90° at it, it is a spike and is removed
//! ([`unspike`]; on the session harness the curves of 8 of 492 runs changed, one by over 2 %
//! of its Hausdorff distance, better: a 3 %-noise T with 10 % outliers 0.0338 → 0.0292).
//!
//! Not tested: clean samples (Stage 10c ran the curves through them; no noise width), a
//! single curve, and inputs with a background Stage 1 measured (Stage 3 handled it). The
//! most supported curve is never dropped. The last gate is measured: with it removed, 4 of
//! the 192 runs of the session harness came out worse and none better (a glyph R with 130 %
//! outliers 0.073 → 0.129, a g with 6.4× 0.162 → 0.312): amid dense outliers the sparse
//! stretches of real curves hold no significant excess over the background.

use crate::geom::{Point, Polyline};
use crate::stages::components::poisson_log_tail;

/// Parameters of Stage 13b.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[non_exhaustive]
pub struct StrayParams {
    /// Drop output curves whose points the background explains. Default `true`.
    pub enabled: bool,
}

impl Default for StrayParams {
    fn default() -> Self {
        StrayParams { enabled: true }
    }
}

/// A curve's band: the points within this many noise widths of it (and nearest to it).
pub const BAND_SIGMAS: f64 = 3.0;
/// Significance level of the test, shared among the places in the box a curve's band could
/// fall (module doc).
pub const LEVEL: f64 = 1e-3;
/// A curve's band must also hold at least this many times the background's count.
pub const MIN_EXCESS: f64 = 1.5;
/// Fewer unexplained points than this: no background to speak of, nothing tested.
pub const MIN_UNEXPLAINED: usize = 10;

/// One output curve tested by Stage 13b.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StrayTest {
    /// Index of the curve in the output before the stage.
    pub curve: usize,
    /// Its length.
    pub length: f64,
    /// Points in its band.
    pub points: usize,
    /// Points the background puts in the band's area.
    pub expected: f64,
    /// Natural log of the Chernoff bound on `P(Poisson(expected) ≥ points)`.
    pub log_p: f64,
    /// Whether it was dropped.
    pub dropped: bool,
}

/// What Stage 13b measured and dropped.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StrayReport {
    /// Points farther than the band from every curve.
    pub unexplained: usize,
    /// The background density they give, points per unit area (input units).
    pub density: f64,
    /// Every curve's test, in curve order (empty where nothing was tested).
    pub tests: Vec<StrayTest>,
    /// Curves dropped.
    pub dropped: usize,
    /// Vertices removed where a dropped curve met a kept one and the kept one turned back
    /// there ([`unspike`]).
    #[serde(default)]
    pub spikes: usize,
}

/// The test of module doc on `curves`, from each point's nearest curve and its distance
/// (`nearest`, one entry per point), the noise width `sigma` and the points' box `area`.
pub fn test(curves: &[Polyline], nearest: &[(usize, f64)], sigma: f64, area: f64) -> StrayReport {
    let band = BAND_SIGMAS * sigma;
    let mut report = StrayReport::default();
    if curves.len() < 2 || !(band > 0.0 && band.is_finite() && area > 0.0) {
        return report;
    }
    let mut inside = vec![0usize; curves.len()];
    for &(ci, d) in nearest {
        if d < band {
            inside[ci] += 1;
        } else {
            report.unexplained += 1;
        }
    }
    let areas: Vec<f64> = curves
        .iter()
        .map(|c| 2.0 * band * c.length() + std::f64::consts::PI * band * band)
        .collect();
    let free = area - areas.iter().sum::<f64>();
    if report.unexplained < MIN_UNEXPLAINED || free < 0.1 * area {
        return report;
    }
    report.density = report.unexplained as f64 / free;
    let best = (0..curves.len()).max_by_key(|&i| inside[i]).unwrap_or(0);
    for (i, c) in curves.iter().enumerate() {
        let mu = report.density * areas[i];
        let n = inside[i];
        let log_p = poisson_log_tail(n, mu);
        let significant = n as f64 >= MIN_EXCESS * mu && log_p <= (LEVEL * areas[i] / area).ln();
        let dropped = !significant && i != best;
        report.dropped += usize::from(dropped);
        report.tests.push(StrayTest {
            curve: i,
            length: c.length(),
            points: n,
            expected: mu,
            log_p,
            dropped,
        });
    }
    report
}

/// Removes from `c` the vertices at `joints` (the free ends of the curves this stage dropped)
/// at which `c` turns back by more than 90°, and returns how many. Such a vertex was a
/// junction: Stage 10 put it at the least-squares meeting point of all its arms, the dropped
/// one included, and without that arm it is a spike sticking out towards where the arm was
/// (a 3 %-noise Hershey T with 10 % outliers: a spike of 0.04, 1.3 noise widths, on its stem;
/// 0.0338 → 0.0292). No curve through a junction turns back there but for that pull; a kept
/// curve's own end at a joint is left as it is.
pub fn unspike(c: &mut Polyline, joints: &[Point]) -> usize {
    let mut removed = 0;
    // The joints, and the neighbours of every vertex removed: the filter pulled them towards
    // the junction too, and with the spike gone they can turn back in their turn.
    let mut near: Vec<Point> = joints.to_vec();
    let mut k = 0;
    while !near.is_empty() && c.points.len() > if c.closed { 3 } else { 2 } && k < c.points.len() {
        let n = c.points.len();
        let interior = c.closed || (k > 0 && k + 1 < n);
        let q = c.points[k];
        // The same vertex, up to the rounding of the output's coordinates.
        let tol = 1e-9 * (1.0 + q.x.abs().max(q.y.abs()));
        if interior && near.iter().any(|j| j.dist2(q) <= tol * tol) {
            let a = c.points[(k + n - 1) % n];
            let b = c.points[(k + 1) % n];
            if (q - a).dot(b - q) < 0.0 {
                c.points.remove(k);
                removed += 1;
                near.extend([a, b]);
                // Look again at the vertex before, which now has a new neighbour.
                k = k.saturating_sub(1);
                continue;
            }
        }
        k += 1;
    }
    removed
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_spike_left_at_a_dropped_curves_junction_is_removed() {
        let p = |x: f64, y: f64| Point::new(x, y);
        // A straight stem whose vertex at y = 0.5 was pulled 0.04 sideways by a third arm.
        let stem = Polyline::new(
            vec![
                p(0.0, 1.0),
                p(0.0, 0.52),
                p(0.04, 0.5),
                p(0.0, 0.48),
                p(0.0, 0.0),
            ],
            false,
        );
        let mut c = stem.clone();
        assert_eq!(unspike(&mut c, &[p(0.0, 0.52)]), 0, "no reversal there");
        let mut c = stem.clone();
        assert_eq!(unspike(&mut c, &[p(0.04, 0.5)]), 1);
        assert_eq!(
            c.points,
            vec![p(0.0, 1.0), p(0.0, 0.52), p(0.0, 0.48), p(0.0, 0.0)]
        );
        // A neighbour the junction pulled too, turning back once the spike is gone, goes with
        // it.
        let mut c = Polyline::new(
            vec![
                p(0.0, 1.0),
                p(0.0, 0.52),
                p(0.03, 0.51),
                p(0.04, 0.5),
                p(0.0, 0.49),
                p(0.0, 0.0),
            ],
            false,
        );
        assert_eq!(unspike(&mut c, &[p(0.04, 0.5)]), 2);
        assert_eq!(
            c.points,
            vec![p(0.0, 1.0), p(0.0, 0.52), p(0.0, 0.49), p(0.0, 0.0)]
        );
        // A reversal that is not at a joint stays, and so does an end at one.
        let mut c = stem.clone();
        assert_eq!(unspike(&mut c, &[p(0.3, 0.3), p(0.0, 1.0)]), 0);
        assert_eq!(c, stem);
    }

    #[test]
    fn a_clump_at_the_background_density_is_dropped_a_curve_is_not() {
        // A unit-length curve with 400 points in its band, a short one with 6, 200 points
        // unexplained in a box of area 16.
        let curves = vec![
            Polyline::new(vec![Point::new(0.0, 0.0), Point::new(1.0, 0.0)], false),
            Polyline::new(vec![Point::new(2.0, 2.0), Point::new(2.1, 2.0)], false),
        ];
        let sigma = 0.02;
        let mut nearest: Vec<(usize, f64)> = vec![(0, 0.01); 400];
        nearest.extend(vec![(1, 0.01); 6]);
        nearest.extend(vec![(0, 1.0); 200]);
        let r = test(&curves, &nearest, sigma, 16.0);
        assert_eq!(r.unexplained, 200);
        assert!(!r.tests[0].dropped);
        assert!(r.tests[1].dropped, "{r:?}");
        assert_eq!(r.dropped, 1);
        // The same short curve with 60 points is a real excess.
        let mut nearest: Vec<(usize, f64)> = vec![(0, 0.01); 400];
        nearest.extend(vec![(1, 0.01); 60]);
        nearest.extend(vec![(0, 1.0); 200]);
        assert_eq!(test(&curves, &nearest, sigma, 16.0).dropped, 0);
        // No background: nothing tested.
        let nearest: Vec<(usize, f64)> = vec![(0, 0.01); 400]
            .into_iter()
            .chain(vec![(1, 0.01); 2])
            .collect();
        assert!(test(&curves, &nearest, sigma, 16.0).tests.is_empty());
    }
}

//! Stage 14 — finer grids tried where the curves leave points unexplained (not in the paper;
//! on by default; it runs last, on the result of Stages 1–13).
//!
//! The density scan ([`super::density`]) takes the finest scale whose band is solid. Where
//! the spacing varies along the curves, the sparse parts set that scale, and the dense parts
//! get cells far wider than their detail: a serif S whose density varies 10× came out at
//! d = 40 (its 6-NN estimate says 123), and its terminals and serifs, narrower than two
//! cells, were filled in and traced as blobs; on fresh draws of it the whole outline merged
//! into the strokes' centre lines. A glyph `&` with 2 % noise, a script `hello` with 0.5 %
//! noise and a non-uniform `B` lose strokes the same way. The scan cannot see it: at the
//! finer scales the sparse parts show pin-holes (1.9–3.9 % of the band's cells between d = 50
//! and 98 on the S, against the 1 % bound), and that is what the scan reads as "too fine".
//! Stages 2b and 10g repair exactly those sparse parts, but only once the pass has run.
//!
//! So the result is checked against the points, after Stages 12 and 13: where Stage 13's
//! ring replaced the curves (a 10 %-noise S, a 5 %-noise star), the ring is what is scored. A
//! first version scored the grid's curves before Stage 13, and took finer grids there that
//! the ring would have beaten: the star 0.138 → 0.254, the S 0.080 → 0.233. Both tests use Stage 13's likelihood
//! ([`super::ring::mixture_loglik`]: points uniform along the curves with Gaussian noise of
//! a fitted width, plus a uniform background of a fitted share):
//!
//! 1. **Trigger.** Where Stage 1 finds no background ([`super::components::background_density`]
//!    is 0), the samples are not clean (Stage 10c did not run) and Stage 13's model did not
//!    replace the curves (it beat them on the same likelihood, and finer grids give noisier
//!    curves: a 10 %-noise S and a 5 %-noise star took 5 s more for four candidates that
//!    changed nothing), every point should lie in the curves' band. A fitted background share above [`MIN_UNEXPLAINED`] says the curves
//!    miss some of the points: merged strokes, filled serifs, lost pieces. The share is EM's
//!    on its first schedule ([`super::ring::scheduled_em_background`]), not the maximum's:
//!    at the maximum a band wider than the noise explains a filled serif's points, and the
//!    share falls to the floor (twenty-first session: with Stage 14a off, three of eleven
//!    fresh draws of the non-uniform S stopped firing, 0.031–0.036 → 0.095–0.099; five
//!    others do not fire on either, at 0.07–0.46 %, and stay 0.093–0.105 off).
//! 2. **Candidates.** The pipeline runs again at `d·1.25^k`, `k = 1..=`[`FINER_STEPS`] (the
//!    scan's own step), each run complete (Stages 2–13, with the ridge split where it
//!    applies), with the first run's normalization and estimates. Where the finest of them is
//!    the best so far (by the choice's rule below), the likelihood is still rising there, and
//!    the scales go on finer one step at a time while each new one is the best, at most
//!    [`MORE_STEPS`] more and no finer than the density scan went (fifteenth session: on
//!    fresh draws of the non-uniform serif S the scan took d = 13–16, the fourth step was
//!    the best, and the result stayed 0.06–0.11 off; going on, d = 63–79 was kept, 0.030–0.034).
//! 3. **Choice.** The candidate with the highest log-likelihood replaces the first pass's
//!    result where it beats it by more than [`MIN_GAIN_PER_POINT`] nats per scored point (and
//!    [`MIN_GAIN`] in all) and significantly in a paired test of the points' log-likelihoods
//!    (Vuong's, [`MIN_Z`]).
//!    All are scored on the same points from the same starting width (the first pass's noise
//!    width), as Stage 13 does.
//!
//! **Why only without background.** With outliers the likelihood rewards curves run through
//! clumps of them: on fresh draws of a glyph `g` among 6.4× outliers the best-scoring finer
//! scale came out 0.035 → 0.57 off, of an `R` with 130 % outliers 0.081 → 0.141, of a sine
//! with 50 % outliers 0.003 → 0.35 (measured with the likelihood over all scales d·1.25^k,
//! k = −2..4, on the 171 shared cases and fresh draws). Nor coarser scales: on a 15 %-noise
//! ellipse the likelihood preferred a coarser grid that merged its band into a blob (0.021 →
//! 0.265), and on clean image boundaries, where the width is a fraction of a cell, the
//! likelihood follows the interpolation error, not the shape (0.0071 → 0.0096).
//!
//! Nor does holding points out make it safe among outliers (fifteenth session, BENCHMARKS.md):
//! run on 80 % of the points and scored on the other 20 %, the best finer scale came out
//! better on 8 and worse on 6 of 51 runs with background (the g with 6.4× outliers 0.035 →
//! 0.128, a Hershey 8 with 130 % 0.021 → 0.110: the finer grids lose stretches of the
//! curves, and amid dense outliers the background explains a lost stretch's points almost
//! as well as the curve did), and without background it did no better than the in-sample
//! rule with its guards below (8 better, 2 worse of 78).
//!
//! **Measured** on the session harness (every shared case with a truth and 141 fresh draws
//! of them, 67 more draws, 88 draws with 50–130 % outliers, 80 random `recurve synth` draws,
//! 40 of them made after the design; BENCHMARKS.md, fourteenth session), with Stage 13b:
//! 12 of 192, 8 of 67, none of 88 and 6 of 80 runs changed, all better by over 10 % but one
//! (a draw of the non-uniform S, 0.098 → 0.110, wrong either way): the serif S 0.059 →
//! 0.033, `hello` 0.026 → 0.013, non-uniform `B` draws 0.029 → 0.010, `&` 0.060 → 0.048,
//! 2 %-noise `R` draws 0.047–0.076 → 0.032–0.042 with their topology right, a rectangle with
//! 30 % sparse outliers 0.257 → 0.013. The margin per point matters little: offline, 0.02
//! and 0.05 nats per point chose the same runs but one. The total margin and the paired test
//! came after a property test's 400-point ellipses ([`MIN_GAIN`]). With sparse outliers that Stage 1 does not
//! see, the finer grids also keep clumps of outliers as short curves; Stage 13b
//! ([`super::stray`]), which runs inside every candidate, drops them.
//!
//! At 200 000 points of the non-uniform S (the stage fires: 12 % unexplained at d = 77) the
//! run takes 2.6 s instead of 0.33 s (four more passes, up to d = 188) and comes out
//! 0.066 → 0.011 with its topology right.
//!
//! **Cost.** The trigger's score (one likelihood fit over at most [`SCORE_POINTS`] points) on
//! every run without background; [`FINER_STEPS`] more passes where it fires, and up to
//! [`MORE_STEPS`] after them while the likelihood keeps rising.

use crate::geom::{BBox, Point, Polyline};
use crate::stages::ring;

/// Parameters of Stage 14.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[non_exhaustive]
pub struct ResolutionParams {
    /// Try finer grids where the first pass's curves leave points unexplained. Default `true`.
    /// Only applies where `d` is automatic.
    pub enabled: bool,
    /// Stage 14a: run the pipeline at the density scan's finer candidate, the scale whose
    /// pin-holes are within sampling error of the bound, and keep it where its curves have
    /// the first pass's structure and fit no worse, or differ and fit clearly better
    /// ([`crate::stages::density::FinerSolidCheck::accepts`]). Default `true`. Only applies
    /// where `d` is automatic.
    #[serde(default = "crate::params::default_true")]
    pub finer_solid: bool,
}

impl Default for ResolutionParams {
    fn default() -> Self {
        ResolutionParams {
            enabled: true,
            finer_solid: true,
        }
    }
}

/// The first pass's fitted background share above which finer grids are tried (where Stage 1
/// expects none). Of the 91 runs without background in the measurement of the module doc, 56
/// sat at the fit's floor (0.01 %) and 75 under 0.4 %; the 15 %-noise ellipses left 0.8–0.9 %
/// (their finer scales scored no better); the runs that improved left 1.0–25 %.
pub const MIN_UNEXPLAINED: f64 = 0.005;

/// Finer scales tried, each 1.25 times the one before (the density scan's step).
pub const FINER_STEPS: i32 = 4;

/// More finer scales tried, one at a time, while the finest tried is the best (its
/// likelihood still rising), no finer than the density scan went. A serif S whose density
/// varies 10× had its scan's `d` at 16 on a fresh draw, 7.5 times coarser than its 6-NN
/// estimate; the fourth step (39) was the best, and the best grids lie at 76–95.
pub const MORE_STEPS: usize = 4;

/// A finer scale's result replaces the first pass's only where its log-likelihood is higher
/// by more than this many nats per scored point: a margin for ties (both explain the points
/// about equally, and the likelihood's fit stops at a tolerance).
pub const MIN_GAIN_PER_POINT: f64 = 0.02;

/// A finer scale's result must also beat the first run's in a paired test: Vuong's statistic
/// for non-nested models, `z = Σδ / (√n · sd(δ))` over the scored points' log-likelihood
/// differences `δ`, at least this (one-sided p ≈ 0.0013). On a few hundred points the finer
/// curves' closer fit to the noise alone gains tens of nats: a 400-point ellipse with 3 %
/// noise and 4 outliers gained 14–47 nats at the finer scales and came out worse on 7 of 8
/// seeds (0.008–0.013 → 0.011–0.017).
pub const MIN_Z: f64 = 3.0;

/// And by at least this many nats in all: an allowance, AIC-style, for the finer curves'
/// extra freedom, which follows the noise closer whatever the number of points. The paired
/// test does not correct for it: on the 400-point ellipses of [`MIN_Z`] the finer curves'
/// gains of 14–47 nats were significant (z ≥ 3) on 4 of 8 seeds; the smallest gain of a
/// run that came out better was 104 nats (a rectangle with 30 % sparse outliers, 1369
/// points; the others 160–1800).
pub const MIN_GAIN: f64 = 100.0;

/// Points scored at most (every `k`-th point).
pub const SCORE_POINTS: usize = 20_000;

/// One candidate of Stage 14.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Candidate {
    /// Cells per unit-box side.
    pub depth: usize,
    /// Log-likelihood of the scored points (nats), `None` where the pass failed or had no
    /// curve to score.
    pub loglik: Option<f64>,
    /// Fitted background share.
    pub background: Option<f64>,
    /// Vuong's statistic against the first run ([`MIN_Z`]).
    #[serde(default)]
    pub z: Option<f64>,
}

/// What Stage 14 measured and chose.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ResolutionCheck {
    /// Points scored.
    pub scored: usize,
    /// The first pass's `d`.
    pub first_depth: usize,
    /// The first pass's log-likelihood (nats).
    pub first_loglik: f64,
    /// The first pass's background share by EM's schedule (the trigger's statistic; see
    /// [`super::ring::scheduled_em_background`]).
    pub first_background: f64,
    /// The finer scales tried (empty where the trigger did not fire).
    pub candidates: Vec<Candidate>,
    /// The `d` whose result was kept.
    pub chosen: usize,
}

impl ResolutionCheck {
    /// Whether the trigger fired (the first pass left points unexplained).
    pub fn fired(&self) -> bool {
        self.first_background > MIN_UNEXPLAINED
    }

    /// The index into `candidates` of the one that beats the first pass, if any.
    pub fn best(&self) -> Option<usize> {
        self.candidates
            .iter()
            .enumerate()
            .filter(|(_, c)| beats(self.first_loglik, c.loglik, c.z, self.scored))
            .filter_map(|(i, c)| c.loglik.map(|l| (i, l)))
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, _)| i)
    }
}

/// Whether a candidate's log-likelihood `loglik` (with Vuong's `z` against the first pass)
/// beats the first pass's `first` on `scored` points by the margins of the module doc's
/// choice: over [`MIN_GAIN_PER_POINT`] nats per point and [`MIN_GAIN`] in all, and
/// `z ≥` [`MIN_Z`]. Stage 14a asks the same of a candidate that changes the curves.
pub fn beats(first: f64, loglik: Option<f64>, z: Option<f64>, scored: usize) -> bool {
    let margin = (MIN_GAIN_PER_POINT * scored as f64).max(MIN_GAIN);
    z.is_some_and(|z| z >= MIN_Z) && loglik.is_some_and(|l| l > first + margin)
}

/// The points scored (every `k`-th of `points`, at most [`SCORE_POINTS`]) and their
/// bounding box's area, the background's support.
pub fn scored_points(points: &[Point]) -> Option<(Vec<Point>, f64)> {
    let bbox = BBox::of(points)?;
    let area = bbox.width() * bbox.height();
    if !(area > 0.0 && area.is_finite()) {
        return None;
    }
    let stride = points.len().div_ceil(SCORE_POINTS).max(1);
    Some((points.iter().step_by(stride).copied().collect(), area))
}

/// The score of `curves` on the scored points, from the starting width `sigma0`, and each
/// point's log-likelihood; `None` where the curves have no length.
pub fn score(
    scored: &[Point],
    curves: &[Polyline],
    sigma0: f64,
    area: f64,
) -> Option<(ring::Score, Vec<f64>)> {
    ring::mixture_loglik_pointwise(scored, curves, sigma0, area)
}

/// Vuong's statistic of `candidate` against `first` (per-point log-likelihoods of the same
/// points): the mean difference over its standard error; `None` where they do not pair up.
pub fn vuong(candidate: &[f64], first: &[f64]) -> Option<f64> {
    let n = candidate.len();
    if n < 2 || n != first.len() {
        return None;
    }
    let d: Vec<f64> = candidate.iter().zip(first).map(|(a, b)| a - b).collect();
    let mean = d.iter().sum::<f64>() / n as f64;
    let var = d.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1) as f64;
    if var > 0.0 {
        Some(mean / (var / n as f64).sqrt())
    } else {
        (mean > 0.0).then_some(f64::INFINITY)
    }
}

/// The finer scales tried after a first pass at `depth`, distinct and finer.
pub fn finer_depths(depth: usize) -> Vec<usize> {
    let mut out: Vec<usize> = Vec::new();
    for k in 1..=FINER_STEPS {
        let d = (depth as f64 * 1.25f64.powi(k)).round() as usize;
        if d > depth && out.last().is_none_or(|&l| d > l) {
            out.push(d);
        }
    }
    out
}

/// The next scale after `depth`: 1.25 times finer (the scan's step), and at least one cell
/// more.
pub fn next_finer(depth: usize) -> usize {
    ((depth as f64 * 1.25).round() as usize).max(depth + 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vuong_is_the_mean_difference_over_its_standard_error() {
        let first = [0.0; 4];
        // Differences 1, 2, 3, 2: mean 2, sd √(2/3), se √(2/3)/2.
        let z = vuong(&[1.0, 2.0, 3.0, 2.0], &first).unwrap();
        assert!(
            (z - 2.0 / ((2.0f64 / 3.0).sqrt() / 2.0)).abs() < 1e-12,
            "{z}"
        );
        assert_eq!(vuong(&[1.0; 4], &first), Some(f64::INFINITY));
        assert_eq!(vuong(&[1.0; 3], &first), None);
    }

    #[test]
    fn finer_depths_grow_by_the_scan_step() {
        assert_eq!(finer_depths(40), vec![50, 63, 78, 98]);
        // Small d: rounding must not repeat a scale.
        let d = finer_depths(4);
        assert!(d.windows(2).all(|w| w[1] > w[0]) && d[0] > 4, "{d:?}");
        // The steps after them: each 1.25 times the last tried, rounded (not `d·1.25^k` from
        // the first pass: 98 → 123, where 40·1.25^5 is 122).
        assert_eq!(next_finer(98), 123);
        assert_eq!(next_finer(40), 50);
        assert_eq!(next_finer(2), 3);
    }

    #[test]
    fn the_best_candidate_must_beat_the_margin() {
        let mut c = ResolutionCheck {
            scored: 1000,
            first_depth: 40,
            first_loglik: 100.0,
            first_background: 0.1,
            candidates: vec![
                Candidate {
                    depth: 50,
                    loglik: Some(115.0),
                    background: Some(0.0),
                    z: Some(5.0),
                },
                Candidate {
                    depth: 63,
                    loglik: None,
                    background: None,
                    z: None,
                },
            ],
            chosen: 40,
        };
        assert!(c.fired());
        // 15 nats on 10 000 points is under the 200-nat margin.
        c.scored = 10_000;
        c.candidates[0].loglik = Some(115.0);
        assert_eq!(c.best(), None);
        c.candidates[0].loglik = Some(350.0);
        assert_eq!(c.best(), Some(0));
        c.candidates.push(Candidate {
            depth: 78,
            loglik: Some(400.0),
            background: Some(0.0),
            z: Some(2.0),
        });
        // The higher likelihood, but not significant in the paired test.
        assert_eq!(c.best(), Some(0));
        c.candidates[2].z = Some(3.5);
        assert_eq!(c.best(), Some(2));
        c.first_background = 0.001;
        assert!(!c.fired());
    }
}

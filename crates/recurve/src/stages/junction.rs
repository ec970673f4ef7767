//! Stage 14b — curves that meet where a finer grid parts them: bands merged by a grid too
//! coarse among outliers (not in the paper; on by default; after Stage 14, where Stage 1
//! measures a background).
//!
//! Among dense outliers the density scan ([`super::density`]) takes a coarser grid than the
//! best one on nearly every case with outliers (BENCHMARKS.md, fifteenth session): a finer
//! grid has fewer curve points per cell against the same background rate, and the scan's
//! stability rule stops where the segment count starts to move. At that grid, curves closer
//! than about two cells merge: the waist of a DejaVu 8 with 50 % outliers, where the
//! outline's notches come within two cells of the counters, came out as the counters with
//! tails running into the outline and the outline cut in two at the waist, four ends of open
//! curves lying on other curves (0.034, topology wrong); a finer grid parts the bands and
//! gives the outline and the two counters, closed. Stage 14 decides finer grids by the
//! likelihood of the points, but not among outliers, where the likelihood rewards curves
//! through clumps of outliers and does not see a stretch a finer grid lost (its module doc).
//!
//! This stage uses what the merge leaves in the curves instead of the likelihood: **an end
//! of an open curve lying on another curve** (or on its own curve's interior), a T-junction.
//! Separate curves that touch or cross do not make one — crossings are passed through by
//! Stage 10b, a touching pair meets at a vertex of both, not at an end — so a junction is
//! either a real T (a glyph T's stem meeting its bar, a stroke ending on another) or the mark
//! of bands merged by the grid. A finer grid tells them apart: a real T stays one at every
//! grid that resolves it, a merge comes apart once the cells are finer than the gap between
//! the bands. So where the result ([`ends`]) has a junction, the pipeline runs again at
//! [`STEPS`] finer scales (×1.25 each, the density scan's step) and keeps the finest whose
//! curves
//!
//! - have **no junction**;
//! - have **no more free ends** than the first result's (a finer grid that breaks a curve
//!   into pieces among outliers adds free ends);
//! - **cover the first result's curves**: at least [`MIN_COVERAGE`] of their arc length lies
//!   within [`COVER_CELLS`] of the first grid's cells of the new curves ([`coverage`]), so
//!   no curve or stretch was lost to the outliers at the finer grid (a lost curve takes its
//!   ends, and its junctions, with it).
//!
//! Where none of the [`STEPS`] passes but the last left fewer junctions than the first
//! result and every grid before it, with no more free ends, the bands are parting: the
//! scales go on one at a time, up to [`MORE_STEPS`] more, while that holds
//! ([`JunctionCheck::falling`]; like Stage 14's going on while its likelihood rises). On the 427 harness runs
//! none went on; on 24 fresh draws of the DejaVu 8 one did (6, 2, then no junctions: 0.0542
//! → 0.0381, topology right).
//!
//! The finest, not the first: among outliers the scan's grid is the coarser side of the
//! best one, and where both steps part the bands the second came out better (a DejaVu 8
//! draw 0.048 at the first step, 0.022 at the second; a crossing among 130 % outliers 0.183
//! and 0.019).
//!
//! Not run where Stage 1 expects no background (Stage 14's likelihood chooses finer grids
//! there), where `d` was given, or where Stage 13's model replaced the curves (one closed
//! curve, no ends).
//!
//! **Measured** offline before the design (the session harness's 427 runs, each whose
//! result had a junction rerun at `d·1.25` and `d·1.25²` with `--depth`): 91 runs had a
//! junction, 58 of them with a background. Taking the first step that passes changed 11, all
//! with the topology right after (9) or wrong either way (2), none broken, but 3 worse by
//! Hausdorff, where the first step parted the bands and the second did better; allowing any
//! fall in the junctions (not to none) changed 15 with 4 worse. The finest of two steps that
//! passes changed the same 11, 7 better and 1 worse; the finest of three, the same 11 with a
//! topology fewer right (a spiral draw) for one more pass. Built, with the finest step that
//! passes, on the same 427 runs against the build before: 10 changed, the topology right
//! after on 8 (wrong before on all of them), none broken; Hausdorff better by over 10 % on 7
//! — a crossing draw with 50 % outliers 0.065 → 0.015, the 8's draw 0.035 → 0.022, a CJK
//! glyph draw with 50 % outliers 0.031 → 0.018, a glyph R with 130 % outliers 0.092 →
//! 0.039, a random crossing with 130 % 0.127 → 0.019 — and worse by as much on 1, a CJK glyph
//! draw at 1 % noise without outliers, whose noise tails Stage 1 reads as a background,
//! 0.028 → 0.034 (wrong either way); the shared 8 with 50 % outliers 0.0342 → 0.0357 with
//! its topology right now (the parted outline cuts across the tips of the waist's notches,
//! where the merged result's spikes had reached into them).
//! See BENCHMARKS.md (eighteenth session).
//!
//! **Cost**: counting the ends (a hash of the end vertices) on every run with a background;
//! [`STEPS`] more passes where a junction is found — also where it is a real T, whose
//! finer passes are then thrown away (a 300 000-point Hershey T with 50 % outliers,
//! alternated in one session: 0.34–0.35 s without the stage, 0.71–0.81 s with it). Skipping
//! the second pass where the first left the ends as they were lost nothing on the 427 harness
//! runs but broke a fresh draw of the 8 (seed 1 of this stage's test: 6 junctions at both
//! `d·1.25` and the scan's `d`, none at `d·1.25²`): not done.

use crate::geom::{Point, Polyline};
use std::collections::HashMap;

/// Parameters of Stage 14b.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[non_exhaustive]
pub struct JunctionParams {
    /// Try finer grids where, among outliers, an end of an open curve lies on another curve.
    /// Default `true`. Only applies where `d` is automatic.
    pub enabled: bool,
}

impl Default for JunctionParams {
    fn default() -> Self {
        JunctionParams { enabled: true }
    }
}

/// Finer scales tried, each 1.25 times the one before; the finest that passes is kept (a
/// third step was measured no better, module doc).
pub const STEPS: usize = 2;

/// More finer scales tried, one at a time, where none of the first [`STEPS`] passed but the
/// last one tried left fewer junctions than every grid before it without adding free ends
/// (the bands are parting): a DejaVu 8 draw kept 6 junctions at `d·1.25`, 2 at `d·1.25²`
/// and none at `d·1.25³`.
pub const MORE_STEPS: usize = 2;

/// Smallest share of the first result's arc length the finer curves must cover.
pub const MIN_COVERAGE: f64 = 0.9;

/// Distance, in the first grid's cells, within which a stretch of the first result counts
/// as covered by the finer curves (the merged result's spikes and tails lie within a cell
/// or two of the parted curves).
pub const COVER_CELLS: f64 = 2.0;

/// The ends of a result's open curves.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Ends {
    /// Ends lying on no other vertex.
    pub free: usize,
    /// Ends lying on a vertex of another curve, or on another vertex of their own (a
    /// junction).
    pub attached: usize,
}

/// Counts the ends of the open curves of `curves`; an end is attached where its point is
/// also a vertex of another curve, or another vertex of its own curve (the pipeline's curves
/// share the junction's vertex exactly).
pub fn ends(curves: &[Polyline]) -> Ends {
    let key = |p: &Point| (p.x.to_bits(), p.y.to_bits());
    // Every vertex position: how many vertices lie there.
    let mut at: HashMap<(u64, u64), usize> = HashMap::new();
    for c in curves {
        let n = c.points.len();
        // A closed curve may repeat its first point at its end: count the position once.
        let take = if c.closed && n > 1 && c.points[0] == c.points[n - 1] {
            n - 1
        } else {
            n
        };
        for p in &c.points[..take] {
            *at.entry(key(p)).or_default() += 1;
        }
    }
    let mut out = Ends::default();
    for c in curves.iter().filter(|c| !c.closed && c.points.len() >= 2) {
        let n = c.points.len();
        let (first, last) = (&c.points[0], &c.points[n - 1]);
        // The two ends of one curve at one place (a loop left open) lie on each other.
        let own = if first == last { 2 } else { 1 };
        for p in [first, last] {
            if at.get(&key(p)).copied().unwrap_or(0) > own {
                out.attached += 1;
            } else {
                out.free += 1;
            }
        }
    }
    out
}

/// The share of `first`'s arc length lying within `tol` of the other curves, whose distance
/// from each of a set of points `dist` gives (the pipeline's nearest-curve index; stages do
/// not depend on `metrics`). `first` is sampled every `tol / 4` of arc, each sample weighted
/// by the arc it stands for. 1 where `first` has no length.
pub fn coverage(first: &[Polyline], tol: f64, dist: impl FnOnce(&[Point]) -> Vec<f64>) -> f64 {
    let step = 0.25 * tol;
    let mut samples = Vec::new();
    let mut weights = Vec::new();
    for (a, b) in first.iter().flat_map(Polyline::edges) {
        let len = a.dist(b);
        if !(len > 0.0 && step > 0.0) {
            continue;
        }
        let k = (len / step).ceil().min(1e6) as usize;
        for j in 0..k {
            samples.push(a.lerp(b, (j as f64 + 0.5) / k as f64));
            weights.push(len / k as f64);
        }
    }
    let total: f64 = weights.iter().sum();
    if samples.is_empty() || !(total > 0.0) {
        return 1.0;
    }
    let d = dist(&samples);
    let near: f64 = d
        .iter()
        .zip(&weights)
        .filter(|(d, _)| **d <= tol)
        .map(|(_, w)| w)
        .sum();
    near / total
}

/// A finer scale Stage 14b tried.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Candidate {
    /// Its `d`.
    pub depth: usize,
    /// Its curves' ends (`None`: the run failed).
    pub ends: Option<Ends>,
    /// The share of the first result's arc length its curves cover.
    pub coverage: Option<f64>,
}

/// What Stage 14b found and tried.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct JunctionCheck {
    /// The first result's `d`.
    pub first_depth: usize,
    /// The first result's ends.
    pub first: Ends,
    /// The finer scales tried, in order.
    pub candidates: Vec<Candidate>,
    /// The `d` kept.
    pub chosen: usize,
}

impl JunctionCheck {
    /// Whether a candidate with these ends and coverage replaces the first result (module
    /// doc): no junction, no more free ends, the first result's curves covered.
    pub fn accepts(&self, ends: Ends, coverage: f64) -> bool {
        ends.attached == 0 && ends.free <= self.first.free && coverage >= MIN_COVERAGE
    }

    /// Whether the last candidate tried left junctions, but fewer than the first result and
    /// every candidate before it, with no more free ends than the first result: the bands
    /// are parting, and a finer grid may part them ([`MORE_STEPS`]).
    pub fn falling(&self) -> bool {
        let Some((last, before)) = self.candidates.split_last() else {
            return false;
        };
        let Some(ends) = last.ends else {
            return false;
        };
        let fewest = before
            .iter()
            .filter_map(|c| c.ends.map(|e| e.attached))
            .fold(self.first.attached, usize::min);
        ends.attached > 0 && ends.attached < fewest && ends.free <= self.first.free
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line(pts: &[(f64, f64)]) -> Polyline {
        Polyline::new(pts.iter().map(|&(x, y)| Point::new(x, y)).collect(), false)
    }

    #[test]
    fn an_end_on_another_curve_is_a_junction_and_a_crossing_is_not() {
        // A T: the stem's top end is a vertex of the bar.
        let bar = line(&[(0.0, 1.0), (0.5, 1.0), (1.0, 1.0)]);
        let stem = line(&[(0.5, 0.0), (0.5, 1.0)]);
        assert_eq!(
            ends(&[bar, stem]),
            Ends {
                free: 3,
                attached: 1
            }
        );
        // An X: two curves crossing between their vertices.
        let a = line(&[(0.0, 0.0), (1.0, 1.0)]);
        let b = line(&[(0.0, 1.0), (1.0, 0.0)]);
        assert_eq!(
            ends(&[a, b]),
            Ends {
                free: 4,
                attached: 0
            }
        );
        // A closed curve has no ends; an open curve whose end lies on its own interior (a
        // "P" traced as one curve) has one attached end.
        let ring = Polyline::new(
            vec![
                Point::new(0.0, 0.0),
                Point::new(1.0, 0.0),
                Point::new(1.0, 1.0),
            ],
            true,
        );
        assert_eq!(ends(&[ring]), Ends::default());
        let p = line(&[
            (0.0, 0.0),
            (0.0, 0.5),
            (0.0, 1.0),
            (1.0, 1.0),
            (1.0, 0.5),
            (0.0, 0.5),
        ]);
        assert_eq!(
            ends(&[p]),
            Ends {
                free: 1,
                attached: 1
            }
        );
    }

    #[test]
    fn coverage_is_the_share_of_arc_length_near_the_other_curves() {
        let first = [line(&[(0.0, 0.0), (1.0, 0.0)])];
        // The other curve follows the first half only, 0.01 off: a point is near it where
        // its x is under 0.5 + √(0.05² − 0.01²).
        let reach = 0.5 + (0.05f64.powi(2) - 0.01f64.powi(2)).sqrt();
        let dist = |ps: &[Point]| -> Vec<f64> {
            ps.iter()
                .map(|p| {
                    let x = p.x.clamp(0.0, 0.5);
                    ((p.x - x).powi(2) + (p.y - 0.01).powi(2)).sqrt()
                })
                .collect()
        };
        let c = coverage(&first, 0.05, dist);
        assert!((c - reach).abs() < 0.02, "{c} against {reach}");
        assert_eq!(
            coverage(&first, 0.05, |ps| vec![f64::INFINITY; ps.len()]),
            0.0
        );
        assert_eq!(coverage(&first, 0.05, |ps| vec![0.0; ps.len()]), 1.0);
        assert_eq!(coverage(&[], 0.05, |_| Vec::new()), 1.0);
    }

    #[test]
    fn a_candidate_must_part_the_junction_without_breaking_or_losing_curves() {
        let check = JunctionCheck {
            first_depth: 32,
            first: Ends {
                free: 0,
                attached: 4,
            },
            candidates: Vec::new(),
            chosen: 32,
        };
        let none = Ends::default();
        assert!(check.accepts(none, 0.95));
        assert!(!check.accepts(none, 0.8), "a curve lost");
        assert!(
            !check.accepts(
                Ends {
                    free: 2,
                    attached: 0
                },
                1.0
            ),
            "a curve broken"
        );
        assert!(
            !check.accepts(
                Ends {
                    free: 0,
                    attached: 2
                },
                1.0
            ),
            "still merged"
        );
    }

    #[test]
    fn more_steps_only_while_the_junctions_fall_without_breaking_curves() {
        let ends = |free, attached| Ends { free, attached };
        let with = |tried: &[Ends]| JunctionCheck {
            first_depth: 32,
            first: ends(0, 6),
            candidates: tried
                .iter()
                .enumerate()
                .map(|(i, &e)| Candidate {
                    depth: 40 + 10 * i,
                    ends: Some(e),
                    coverage: Some(1.0),
                })
                .collect(),
            chosen: 32,
        };
        assert!(with(&[ends(0, 6), ends(0, 2)]).falling());
        assert!(
            !with(&[ends(0, 2), ends(0, 2)]).falling(),
            "not below the fewest"
        );
        assert!(!with(&[ends(0, 6), ends(2, 2)]).falling(), "a curve broken");
        assert!(
            !with(&[ends(0, 6), ends(0, 0)]).falling(),
            "parted: nothing to go on for"
        );
        assert!(!with(&[]).falling());
    }
}

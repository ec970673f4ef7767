//! Stage 10b — corner restoration and open-end extension (ALGORITHM.md §5.7–5.8; not in the
//! paper, on by default).
//!
//! The grid, the boundary smoothing and the medial axis all cut corners by about one
//! inscribed radius, and the bilateral filter of Stage 10 keeps sharp what is sharp but cannot
//! re-create a corner that arrives rounded (its normals turn gradually). Likewise the medial
//! axis of an open curve's band stops about one radius short of the curve's end.
//!
//! **Corners.** At every vertex, lines are fitted (total least squares) to the curve's vertices
//! on each side, over the arc-length windows `[ε, L]` before and after it, skipping the rounded
//! part `(−ε, ε)`. Local maxima of the angle between the two lines above
//! [`CornerParams::min_angle_deg`] are corner candidates; the candidate point is the lines'
//! intersection. A candidate is accepted only if the input points near it are fitted better
//! by the two lines meeting at the intersection than by the current curve (mean squared
//! distance), and only if the angle between the arms measured further out, over `[L, 2L − ε]`,
//! is about the same (straight arms; on a circular arc it grows ≈ 1.8×; a candidate closer to
//! an open end than that outer window reaches is rejected, see below), and only if a disc
//! at the apex holds at least 30 % of the input points of discs on the arms (two corners closer than the window, as at the end of a
//! narrow bar, make the arms meet far outside the points). Both reject smooth bends of high curvature.
//! A candidate that fails the point test is tried once more with its arms refitted to the
//! input points (k-lines within 3 noise widths of each arm, see `refitted_corner`): on short
//! glyph strokes the vertex arms run into the rounding of the next corner and tilt, which
//! moves the apex off (a glyph R's counter corner landed 1.7 % of the diagonal low). So is
//! an accepted corner whose apex lies off the points. A refitted corner must keep its angle
//! at twice the reach and have its apex on the points, which tells it from a noisy bend seen
//! at the window's scale. An accepted corner replaces the vertices within `ε` of it by the
//! intersection. `ε = max(2h, 1.5·r)` and `L = ε + max(3h, 2·r)`, with `r` the inscribed
//! radius at the vertex and `h` the cell side.
//!
//! **Near an open end** the outer window `[L, 2L − ε]` runs past the curve's end, and the
//! scale test used to be skipped there: the first and last crests of a 2 %-noise sine (radius
//! 2.6 noise widths, at a window of about three radii) passed the near tests alone and became
//! corners, their apexes 0.020–0.036 of the diagonal off the sine (twenty-fourth session).
//! Such a candidate is now rejected, and it still counts as the local maximum of the angle
//! within `ε`: rejecting it outright made a weaker neighbour one step further in the local
//! maximum, and that one passed (the shared 2 %-noise sine 0.0113 → 0.0196). A true corner
//! that close to an end is left to the corners between pieces (below), whose evidence
//! against a smooth bend does not need the outer window. Measured on the session harness
//! (`scripts/compare.py`, 492 runs): 7 better and 6 worse by over 10 %, one topology fixed; the
//! worse six have the wrong topology before and after (a non-uniform CJK glyph with 2 % noise
//! 0.123 → 0.166, a non-uniform bunny slice with 5 % noise 0.103 → 0.134, four 500-point
//! draws among 50–130 % outliers); the better ones are a 2 %-noise sine and 3 %-noise T draws
//! (0.035 → 0.020; 0.044 → 0.034 with its topology right; 0.016 → 0.011), a 1 %-noise 中
//! (0.068 → 0.032) and three glyphs among outliers or with 3 % noise. On 16 draws of a
//! 2 %-noise sine: seeds 2, 6, 8 0.020 → 0.012, 0.027 → 0.011, 0.036 → 0.029, the others the
//! same.
//!
//! **Corners between pieces.** Where corners follow each other closer than the window `L`
//! (gear teeth, a bar's end, short glyph strokes), the scale test fails at every vertex. The
//! points along each curve are then also split into straight pieces (see
//! [`crate::stages::pieces`]), and the corners between consecutive pieces that no vertex-arm
//! corner already took are tested like the others, with the pieces as arms, plus the evidence
//! for a corner against a smooth bend ([`PIECE_CORNER_EVIDENCE`]).
//!
//! **Refining pass.** Every restored corner is then looked at once more (vertex arms only,
//! candidates within `ε` of a restored apex, one per apex): with its arms straightened, the
//! arms no longer run into the rounding, and the apex moves to where they meet
//! ([`CornerParams::refine_pass`]).
//!
//! **Acute corners** (twenty-fifth session). Where a corner's arms are less than 90° apart
//! they run within a noise width or a cell of each other for a while before the tip, the
//! grid merges them there, and the curve comes to the tip along the wedge's middle. The
//! vertex arms over `[ε, L]` then start on that blunted stretch, open wider than the true
//! arms and meet short of the tip. The refitted arms of `fit_arms` do no better where the
//! arms bend away from each other within `L` (a glyph R's bowl meeting its leg, a B's
//! bowls at its waist): lines fitted over the reach open wider than the arms at the tip
//! and cross inside it. A glyph R's wedge (0.5 % noise, 30k points) kept its apex 0.0054 of
//! the diagonal inside the tip, a non-uniform B's waist 0.0128, a noise-free R's 0.0009
//! (each the case's Hausdorff distance; iterated to convergence, the k-lines stayed 2–3
//! noise widths inside on the first two). Every acute corner the first pass accepts is
//! therefore re-placed by the two-ray corner model fitted to the points within `L`
//! (`fit_rays`: least squares of the distances to the nearer ray, the points behind the
//! apex to the apex, so the apex is held also by where the points end; on a synthetic
//! wedge whose arms bend away, 0.2–0.4 noise widths off the tip against the k-lines'
//! 0.6–1.0, and on straight arms 0.4–0.6 widths past it, the noise tail pulling it out, where
//! the k-lines come within 0.3–0.5; unit test), and the new apex is kept where it moved at
//! most `ε`, lies on the points (the confirming reading of `apex_on_points`), the arms end
//! there (`ends_at_apex`: at a T junction the fit slid the apex along the bar, a 1 %-noise
//! T 0.0063 → 0.0109) and the model test still passes. Only the vertices within `L` of a
//! moved apex are straightened onto its arms: farther along a curved arm (the B's bowl)
//! that made a kink. Not in the refining pass: there the fit starts from nearly the same
//! apex on the same points, and its only news is a second try at corners whose first fit
//! failed the tests (on the session harness that pass's placements made a sparse 5 %-noise
//! rectangle among outliers flip from a polygon, 0.047 → 0.136, and took back half of an R
//! draw's gain). Not for obtuse corners: there the arms part quickly, the vertex arms
//! place the apex well, and on the session harness the fit moved false corners on smooth
//! bends (2 %-noise sine crests, a sparse rectangle) further out. Nor with the refitted
//! corner's test at twice the reach: the R draws' wedges, whose arms bend within `2L`, lost
//! their gain. A cusp between two arcs (a glyph 8's waist) is left as it was: over `L` its
//! arms curve, the rays meet about 0.006 of the diagonal short of the tip, and the apex test
//! refutes them.
//!
//! **Spurs (off by default).** Open curves from a junction to a free end shorter than
//! `ξ + 2r(J)` can be removed first: medial-axis branches towards the corners of a wide band
//! that pruning kept. Curves left meeting end to end are joined. Measured worse overall (see
//! [`CornerParams::drop_spurs`]).
//!
//! **End linking.** Open ends that face each other across a gap of at most `max(4h, 2r)` are
//! joined (closest pairs first, anti-parallel end tangents): a
//! sampling gap slightly wider than a cell, or a pinch of a one-cell band, breaks the skeleton
//! and turns a closed curve into an open one. The two ends of one curve close it only where
//! the curve is at least π times longer than their gap: the ends of a short straight curve
//! point away from each other on one line too, like ends that passed each other, and were
//! folded into a loop of no area (a fragment beside a sparse stretch of an S among 50 %
//! outliers: an extra closed curve, topology wrong). After the open ends are traced (below),
//! ends traced past each other over a gap wider than that reach are cut back to their
//! midpoint and joined (`link_passed_ends`): the two halves of a non-uniformly sampled
//! A's crossbar, 4.6 cells apart, ran side by side over the gap as two curves.
//!
//! **Crossings.** Curves that cross are re-paired into two through-curves meeting at their
//! crossing point, after end linking (see [`crate::stages::crossing`]); after the links and
//! spurs below are dropped, T-junctions are straightened: the bar through the point where
//! the stem's line, fitted to the points, meets the bar's (same module, "Tees").
//!
//! **Links.** Then open curves from one junction to another shorter than `ξ` are removed
//! ([`drop_links`]): where two curves touch within the noise the band is one, and its medial
//! axis links the two outlines. So are longer ones with under half the points per length of
//! the curves beside them ([`LINK_SUPPORT`]): where a band closes over a narrow pocket (a gear
//! tooth's or a glyph leg's base, the flanks' noise tails touching across it), the medial axis
//! runs across the pocket's mouth on those tails alone (1 %-noise gear: 0.035 → 0.014, its
//! topology right, on 4 of 11 fresh draws; nothing else changed on 192 runs of the shared
//! cases and their fresh draws). Measured on the shared cases: topology of the low-noise group
//! 17/20 → 18/20 (a glyph's dot touching its counter), outlier group median 0.0353 → 0.0324
//! (with the former junctions dropped from the curves; 0.0332 without); a 130 %-outlier
//! glyph R, wrong before and after, 0.083 → 0.097.
//!
//! **Unsupported spurs.** Then stretches from a junction to a free end that are weak beside
//! the curves at their junction and whose far half holds no significant excess over the
//! background are removed ([`drop_unsupported_spurs`]): a branch of the medial axis into an
//! outlier clump beside a curve.
//!
//! **Open ends.** The last `max(3h, 2r)` of an open curve is where the medial axis forks
//! towards the corners of the band's end (pruning case (c) keeps one fork, which bends the
//! end). It is cut off and the curve traced on from the cut through the input points (steps
//! of ½ cell, each re-centred on the points across the curve) until no points lie ahead; on
//! clean ends a last step reaches the end of the points. On noisy ends the march stops in the
//! noise tail, about one noise width past the true end; the end is then moved back to where
//! the sample counts put it: a uniform density blurred by symmetric noise keeps its mass, so
//! `e = q0 + N/λ` (`N` samples beyond a reference `q0` inside, `λ` the density measured
//! inside), moved back only by what the counts establish beyond one standard error
//! ([`CornerParams::trim_noisy_ends`]; 2 %-noise sine 0.0256 → 0.0140 of the diagonal).
//! Where no outliers are expected near the end, the samples there are read by their
//! likelihood instead (`likely_end`: a uniform density up to the end, blurred by Gaussian
//! noise, the end at its maximum-likelihood position; [`CornerParams::likely_ends`]): the end
//! moves back to it, or, where it lies past the march, goes on to the last sample ahead along
//! the line, no farther than it (`last_sample`). The march stops with a sample or two still
//! ahead of its next step, a cell or more short of a sparse end; and a sparse end's count
//! falls short of the denser inside's, so the counts alone cut it back. The likelihood's
//! noise width is the points' own spread across the curve inside the end (a Gaussian
//! truncated at the band they are read in, `truncated_sigma`), not Stage 9b's `σ̂`, which
//! reads discs of the inscribed radius and so cuts the noise's tails off (0.6–0.85 of the
//! drawn noise on 1–2 %-noise sines and crosses).
//! Among outliers (twenty-seventh session) the samples are read by their likelihood too, with
//! a background term (`likely_end_among`): along the curve the window's samples are a
//! Poisson process of intensity `λ·Φ((e − q)/σ) + β(q)`, `β(q)` the background's density
//! (Stage 3) times the length of the band's cross-section at `q` that lies in indexed cells
//! (the outliers elsewhere went with their segments) and inside the outliers' box
//! ([`crate::stages::components::background_box`]: a generator's outliers, like a scan's,
//! stop at the data's extent, while noisy curve points reach past it, so the points' box is
//! too wide by the noise tails: with the indexed cells alone, and without the margin below,
//! the Hershey X's ends at the box's corners came out short, 0.0121 → 0.0161). The noise
//! width is the points' spread across the curve inside the end less the background's
//! expected share.
//! The end moves from the march's end, back or on along the tangent, only as far as the
//! nearest position within half a nat of the likelihood's maximum
//! (`END_LIKELIHOOD_MARGIN`); the counts' rule had no background and never went past the
//! march (in the band around an end among outliers they read background ahead as curve
//! samples and left the end at the march's, which among outliers stops where the
//! background ahead thins out: the 0.5 %-noise sine with 50 % outliers ended 1.2 noise
//! widths short at the box's left edge, its X draws' ends overshot the box by half a
//! width). Measured on the session harness (492 runs): 10 better, 6 worse by over 10 %,
//! topology unchanged; BENCHMARKS.md, twenty-seventh session.
//! (Twenty-second session: the likelihood used to bound the counts' estimate on sparse ends
//! only, and the counts', moved back by its estimate *plus one standard error*, placed dense
//! ends about 0.25 noise widths long on average. Ends of open curves on 30 draws without
//! outliers (sine, crossing, spiral, Hershey T and X at 0.5–2 % noise): signed error along the
//! curve mean +0.24 → +0.10 noise widths, RMS 0.45 → 0.35; with only the likelihood's width
//! kept, RMS 0.38. With a background term in the likelihood among outliers the ends came out
//! short, −0.14 → −0.46 widths on average: a generator's outliers, like a scan's, stop at the
//! data's extent, so none lie beyond an end on the bounding box while the model expects
//! them; there the counts stay.)
//! Measured with the session harness (427 runs: the shared cases, fresh draws, outlier draws
//! and 80 random draws): 15 better and 3 worse by over 10 %, one topology fixed (a
//! non-uniform B draw, 0.0282 → 0.0059); the non-uniform 1 %-noise spiral's fresh draws
//! 0.0345 → 0.0189 and 0.0320 → 0.0209, the non-uniform Hershey A's 0.0294 → 0.0237 and
//! 0.0227 → 0.0133, clean spiral and T draws 0.0012–0.0019 → 0.0005–0.0009; worse the shared
//! non-uniform spiral 0.0072 → 0.0081 (a tail point past a dense end moves it a little), the
//! non-uniform serif S 0.0104 → 0.0147 (Stage 14 picks d = 98 instead of 78 on likelihoods
//! 0.4 % apart) and a draw of the non-uniform B 0.0088 → 0.0113 (its open curve's ends moved
//! by 0.005, far from its top-left corner, but the curve's vertices there moved too, 832 → 842
//! vertices, and the vertex-arm test no longer restores that corner: 7 corners, was 8).
//!
//! Cost O(V·w + points near candidates), `w` the window size in vertices.

use rayon::prelude::*;

use crate::geom::{arc_lengths, line_intersection, point_at_arc, BBox, Point};
use crate::stages::components::poisson_log_tail;
use crate::stages::pieces;
pub use crate::stages::projection::PointIndex;
use crate::stages::projection::{CurveRef, CurveSet};

/// Parameters of corner restoration and end extension.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[non_exhaustive]
pub struct CornerParams {
    /// Restore corners. Default `true`.
    pub restore_corners: bool,
    /// Smallest angle between the two arm lines of a corner, degrees. Default 25.
    pub min_angle_deg: f64,
    /// Extend open ends to the end of their points. Default `true`.
    pub extend_ends: bool,
    /// Join open ends that face each other across a small gap (ALGORITHM.md §5.1c). Default
    /// `true`.
    pub link_ends: bool,
    /// When a corner candidate fails the point test with arms fitted to the curve's vertices,
    /// or passes it with its apex off the points, refit the arms to the input points and
    /// test again (see `refitted_corner`). Default `true`: the vertex arms run into the
    /// rounding of nearby corners on short glyph strokes and tilt. On the shared cases the
    /// low-noise median went from 0.0071 to 0.0057, the glyph corner cases' median from
    /// 0.0213 to 0.0144 and their corner recall from 0.542 to 0.574; one corner of the
    /// 2 %-noise rectangle was lost (recall 0.75 → 0.5: at that noise the apex of short
    /// refitted arms scatters by about half a noise width).
    #[serde(default = "yes")]
    pub refit_arms: bool,
    /// On noisy open ends, move the end back to where the sample counts put it (see
    /// `noisy_end` in the module docs). Default `true`: on the shared cases the 2 %-noise
    /// sine went from 0.0256 to 0.0140 of the diagonal and the 2 %-noise X from 0.0250 to
    /// 0.0138, while a sparse 1 %-noise T went from 0.0072 to 0.0084.
    #[serde(default = "yes")]
    pub trim_noisy_ends: bool,
    /// Where no outliers are expected near a noisy open end, read its samples by their
    /// likelihood instead of the counts (see `likely_end`): the end moves back to where it
    /// puts the end, or goes on to the last sample ahead along the line, no farther than that
    /// (see `last_sample`). Default `true`: the march stops with
    /// one sample left ahead of its next step, which on a sparse end is a cell or more short,
    /// and the counts cut sparse ends back (a 1 %-noise spiral with 10× varying density: end
    /// error 0.0194 → 0.0120 of the diagonal over 6 draws; see the module docs). Among
    /// outliers the likelihood has a background term (see `likely_end_among`) and the end
    /// moves, back or on along the tangent, only by what the samples establish.
    #[serde(default = "yes")]
    pub likely_ends: bool,
    /// Join curves that cross into two through-curves meeting at their crossing point (see
    /// [`crate::stages::crossing`]). Default `true`.
    #[serde(default = "yes")]
    pub join_crossings: bool,
    /// Straighten T-junctions: where two of a junction's three arms continue each other, join
    /// them through the point where the third arm's line meets theirs, both lines fitted to
    /// the points (see [`crate::stages::crossing::join_tees`]). Default `true`.
    #[serde(default = "yes")]
    pub join_tees: bool,
    /// Remove open curves from one junction to another shorter than `ξ` (see
    /// [`drop_links`]). Default `true`.
    #[serde(default = "yes")]
    pub drop_links: bool,
    /// Remove open curves from a junction to a free end shorter than `ξ + 2r`. Default `false`:
    /// measured on the shared cases it fixed one topology (a glyph's extra piece) but such a
    /// "spur" is often the tip of a real sharp notch, and removing it raised the Hausdorff
    /// distance there and on two outlier cases (outlier-case median 0.042 → 0.055).
    pub drop_spurs: bool,
    /// Remove spurs of any length — stretches from a junction to a free end — that carry
    /// under [`LINK_SUPPORT`] of the points per length of the curves at their junction and
    /// whose far half holds no significant excess over the background (see
    /// [`drop_unsupported_spurs`]). Default `true`.
    #[serde(default = "yes")]
    pub drop_unsupported_spurs: bool,
    /// Also look for corners between straight pieces of the points (see
    /// [`crate::stages::pieces`]) where the vertex arms found none. Default `true`.
    #[serde(default = "yes")]
    pub piece_corners: bool,
    /// Look once more at every restored corner, on the curve with its arms straightened, and
    /// move its apex to where the vertex arms now meet. Default `true`: on the shared cases
    /// the noise-free glyph R went 0.0019 → 0.0012 (its wedge corner's apex had stayed
    /// 0.006 of the unit box off), corner recall 0.637 → 0.640; on 144 synthetic cases the
    /// stars' mean recall went 0.317 → 0.417, one 2 %-noise spiral (wrong before) 0.124 →
    /// 0.137.
    #[serde(default = "yes")]
    pub refine_pass: bool,
    /// Re-place the apex of every accepted acute corner (arms less than 90° apart) by the
    /// two-ray corner model fitted to the input points (`fit_rays`; module doc, "Acute
    /// corners"). Default `true`: where the two arms run within the noise of each other the
    /// grid merges them, and the vertex arms meet short of the tip (a glyph R's wedge with
    /// 0.5 % noise, 30k points: 0.0054 → 0.0024 of the diagonal).
    #[serde(default = "yes")]
    pub ray_apex: bool,
}

/// `true`, the serde default of fields added after a format was published.
fn yes() -> bool {
    true
}

impl CornerParams {
    /// Default of [`CornerParams::min_angle_deg`].
    pub const DEFAULT_MIN_ANGLE_DEG: f64 = 25.0;
}

impl Default for CornerParams {
    fn default() -> Self {
        CornerParams {
            restore_corners: true,
            min_angle_deg: Self::DEFAULT_MIN_ANGLE_DEG,
            extend_ends: true,
            link_ends: true,
            refit_arms: true,
            trim_noisy_ends: true,
            likely_ends: true,
            join_crossings: true,
            join_tees: true,
            drop_links: true,
            drop_spurs: false,
            drop_unsupported_spurs: true,
            piece_corners: true,
            refine_pass: true,
            ray_apex: true,
        }
    }
}

/// What the stage did.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct CornerReport {
    /// Corners restored.
    pub corners: usize,
    /// Candidates rejected by the point test.
    pub rejected: usize,
    /// Open ends extended.
    pub ends_extended: usize,
    /// Noisy open ends moved back (see [`CornerParams::trim_noisy_ends`]).
    pub ends_trimmed: usize,
    /// Noisy open ends carried on to the last sample ahead (see
    /// [`CornerParams::likely_ends`]).
    pub ends_reached: usize,
    /// Pairs of open ends joined.
    pub ends_linked: usize,
    /// Crossings joined into through-curves (see [`crate::stages::crossing`]).
    pub crossings_joined: usize,
    /// T-junctions straightened (see [`crate::stages::crossing::join_tees`]).
    #[serde(default)]
    pub tees_joined: usize,
    /// Short links between junctions removed (see [`drop_links`]).
    pub links_dropped: usize,
    /// Of [`links_dropped`](Self::links_dropped), those removed for want of points rather
    /// than for being short (see [`LINK_SUPPORT`]).
    #[serde(default)]
    pub links_unsupported: usize,
    /// Short spurs removed.
    pub spurs_dropped: usize,
    /// Spurs of any length removed for want of points (see [`drop_unsupported_spurs`]).
    #[serde(default)]
    pub spurs_unsupported: usize,
    /// Of [`corners`](Self::corners), those found between straight pieces of the points (see
    /// [`crate::stages::pieces`]).
    #[serde(default)]
    pub piece_corners: usize,
    /// Of the restored corners, acute ones whose apex the two-ray model fitted to the points
    /// moved ([`CornerParams::ray_apex`]).
    #[serde(default)]
    pub ray_apexes: usize,
    /// Vertices (ids into the output's vertex pool) that are the apexes of restored corners,
    /// in both passes; Stage 10f keeps them where they are.
    #[serde(skip)]
    pub apexes: Vec<u32>,
}

/// Radius, in cells, of the discs of the apex density test (or twice the better model's RMS
/// residual, if larger).
const APEX_REACH_CELLS: f64 = 1.5;

/// The corner model must fit the points near the corner at least this much better (ratio of
/// the capped squared-distance sums) than the current curve: a marginal gain is noise.
const MODEL_GAIN: f64 = 0.9;

/// The disc at an accepted apex holds at least this fraction of the points of discs on its
/// arms.
const APEX_DENSITY: f64 = 0.3;

/// Scale test: with arms twice as long, a corner's angle may grow at most by this factor
/// plus [`SCALE_SLACK_DEG`] (a circular arc's angle doubles).
const SCALE_GROWTH: f64 = 1.25;
/// Slack of the scale test, degrees (noise in the fitted directions).
const SCALE_SLACK_DEG: f64 = 5.0;

/// Half-width of the skipped rounded part of a corner, in inscribed radii (at least 2 cells).
/// 2.5 was measured worse on the shared cases (corner recall 0.48 → 0.40): longer skips need
/// longer straight arms, which glyph strokes often lack.
const EPS_RADII: f64 = 1.5;

/// A corner candidate: apex, `ε`, `L`, and the centroids of the two arms.
type Candidate = (Point, f64, f64, Point, Point);

/// An accepted corner: vertex position in the curve, apex, the arms' centroids, `ε`, `L`.
type Accepted = (usize, Point, Point, Point, f64, f64);

/// Smallest number of vertices a parallel task takes.
const PAR_MIN_LEN: usize = 64;

/// Evidence (in units of the noise variance: twice a log-likelihood ratio, see
/// [`pieces::corner_evidence`]) that decides a corner between pieces: it must beat a smooth
/// cubic by more than this, and the best fillet must not beat it by this much. 10 is "very
/// strong" on the scale of Kass & Raftery (1995). Measured on the shared cases and on
/// synthetic shapes (8 shapes × 3 noise levels × 3 seeds, with and without outliers): `ln n`
/// against the cubic (the BIC's 4–6 here) let through corners on 2 %-noise ellipses, and
/// without the fillet test the crests of 1 %- and 2 %-noise sines became corners (evidence
/// 22 and 82 against the cubic, 17 for a fillet); the 1 %-noise 12-tooth gear's accepted
/// corners have 10–37 against the cubic and at most 2 for a fillet.
pub const PIECE_CORNER_EVIDENCE: f64 = 10.0;

/// Smallest evidence per point for a corner between pieces against the smooth cubic (see
/// [`PIECE_CORNER_EVIDENCE`]): the cubic's RMS misfit must reach about a third of the noise
/// width. The total evidence grows with the number of points for any bend a corner
/// approximates to within the noise; with many points, the ends of a 2 %-noise ellipse and a
/// 1 %-noise sine's crest passed (14–18 from 220–320 points: 0.04–0.08 per point, and no
/// fillet fitting better by more than 3), while the accepted corners of the 1 %-noise gear
/// have 0.12–0.21 per point (one has 0.06). Chosen from those measurements.
pub const PIECE_CORNER_EFFECT: f64 = 0.1;

/// At most about this many points are binned for [`pieces::fit`] (every `k`-th point of
/// each cell beyond it).
const PIECES_MAX_POINTS: usize = 50_000;

/// The corner windows at a vertex of inscribed radius `r` (module doc): `ε = max(2h, 1.5·r)`,
/// the half-width of the rounded part that is skipped, and `L = ε + max(3h, 2·r)`, the reach of
/// the arms.
fn window(h: f64, r: f64) -> (f64, f64) {
    let eps = (2.0 * h).max(EPS_RADII * r);
    (eps, eps + (3.0 * h).max(2.0 * r))
}

/// Total-least-squares line through `pts`: (centroid, unit direction), or `None`.
pub(crate) fn fit_line(pts: &[Point]) -> Option<(Point, Point)> {
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as f64;
    let c = pts.iter().fold(Point::ZERO, |a, &p| a + p) / n;
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for p in pts {
        let d = *p - c;
        sxx += d.x * d.x;
        sxy += d.x * d.y;
        syy += d.y * d.y;
    }
    let theta = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    Some((c, Point::new(theta.cos(), theta.sin())))
}

/// Refits a corner's two arm lines to the input points (k-lines: each point within `reach`
/// of the apex `x` goes to the nearer arm line, within `band` of it and on its side of the
/// apex; each line is refitted to its points by total least squares; three rounds; written
/// here because it is a dozen lines over the grid's disc queries). `arm_a` and `arm_b` are
/// points on the arms. Returns the new apex, the arms' centroids and the unit directions
/// from the apex into each arm, or `None` when an arm keeps fewer than 8 points or the
/// lines become parallel.
fn fit_arms(
    index: &PointIndex,
    x: Point,
    arm_a: Point,
    arm_b: Point,
    reach: f64,
    band: f64,
) -> Option<(Point, Point, Point, Point, Point)> {
    use crate::stages::projection::Moments;
    let mut x = x;
    // Unit directions from the apex into each arm.
    let mut da = (arm_a - x).normalized()?;
    let mut db = (arm_b - x).normalized()?;
    let (mut ca, mut cb) = (arm_a, arm_b);
    // On dense data every `stride`-th point of each cell is enough (the disc's count comes
    // from the per-cell aggregates).
    let stride = (index.moments_near(x, reach).count / FIT_ARMS_MAX_POINTS).max(1);
    for _ in 0..3 {
        let (mut ma, mut mb) = (Moments::default(), Moments::default());
        index.for_each_near_thinned(x, reach, stride, |p| {
            let d = p - x;
            let (ea, eb) = (d.cross(da).abs(), d.cross(db).abs());
            if ea <= eb && ea < band && d.dot(da) >= 0.0 {
                ma.add(d);
            } else if eb < ea && eb < band && d.dot(db) >= 0.0 {
                mb.add(d);
            }
        });
        if ma.count < 8 || mb.count < 8 {
            return None;
        }
        let (la, lb) = (ma.line()?, mb.line()?);
        let (pa, pb) = (x + la.0, x + lb.0);
        let ua = la.1.perp();
        let ub = lb.1.perp();
        let ua = if ua.dot(da) >= 0.0 { ua } else { -ua };
        let ub = if ub.dot(db) >= 0.0 { ub } else { -ub };
        x = line_intersection(pa, ua, pb, ub)?;
        da = ua;
        db = ub;
        ca = pa;
        cb = pb;
    }
    Some((x, ca, cb, da, db))
}

/// The two-ray corner model fitted to the input points within `reach` of the apex: the apex
/// `x` and the rays' unit directions that minimise the squared distances of the points to
/// the nearer ray (a point behind both rays: to the apex), points farther than `band` from
/// both left out (the far side of a stroke, outliers). Alternating, until the apex stops
/// moving or [`RAY_ROUNDS`]: each point to its nearer ray; each ray's direction the principal
/// axis of its points about the apex; the apex by linear least squares of the points' normal
/// offsets from the rays and the distances of the points behind them (linear in `x` once the
/// assignment and directions are fixed). Written here: it is [`fit_arms`]'s k-lines with
/// rays for lines, a few dozen lines over the grid's disc queries.
///
/// Unlike [`fit_arms`], whose apex is only where its two lines cross, the points behind the
/// apex hold it to where the points end: where the arms bend away from each other within
/// the reach, the lines open wider than the arms at the tip and cross inside it (module
/// doc, "Acute corners"). On straight arms the noise tail past the tip pulls the apex
/// 0.4–0.6 noise widths out (unit test). Returns the apex, the arms' centroids and the unit
/// directions into each arm, or `None` where an arm keeps fewer than 8 points or the apex is
/// undetermined.
fn fit_rays(
    index: &PointIndex,
    x: Point,
    arm_a: Point,
    arm_b: Point,
    reach: f64,
    band: f64,
) -> Option<(Point, Point, Point, Point, Point)> {
    let mut x = x;
    let mut dir = [(arm_a - x).normalized()?, (arm_b - x).normalized()?];
    let mut centroid = [arm_a, arm_b];
    let stride = (index.moments_near(x, reach).count / FIT_ARMS_MAX_POINTS).max(1);
    let mut pts = Vec::new();
    for _ in 0..RAY_ROUNDS {
        pts.clear();
        index.for_each_near_thinned(x, reach, stride, |p| pts.push(p));
        // The nearer ray of a point within the band (0 or 1), `None` beyond it.
        let nearer = |d: Point, dir: &[Point; 2]| -> Option<usize> {
            let e = [to_ray(d, dir[0]), to_ray(d, dir[1])];
            let i = usize::from(e[1] < e[0]);
            (e[i] < band).then_some(i)
        };
        // Directions: second moments about the apex of each ray's points ahead of it.
        let mut m = [[0.0f64; 3]; 2];
        let mut sum = [Point::ZERO; 2];
        let mut count = [0usize; 2];
        for &p in &pts {
            let d = p - x;
            let Some(i) = nearer(d, &dir) else { continue };
            if d.dot(dir[i]) <= 0.0 {
                continue;
            }
            m[i][0] += d.x * d.x;
            m[i][1] += d.x * d.y;
            m[i][2] += d.y * d.y;
            sum[i] += p;
            count[i] += 1;
        }
        if count[0] < 8 || count[1] < 8 {
            return None;
        }
        for i in 0..2 {
            let t = 0.5 * (2.0 * m[i][1]).atan2(m[i][0] - m[i][2]);
            let v = Point::new(t.cos(), t.sin());
            dir[i] = if v.dot(dir[i]) >= 0.0 { v } else { -v };
            centroid[i] = sum[i] / count[i] as f64;
        }
        // Apex: normal equations of the offsets (a ray's points: along its normal; points
        // behind: both coordinates).
        let (mut a, mut rhs) = ([0.0f64; 3], Point::ZERO);
        for &p in &pts {
            let d = p - x;
            let Some(i) = nearer(d, &dir) else { continue };
            if d.dot(dir[i]) > 0.0 {
                let nn = dir[i].perp();
                a[0] += nn.x * nn.x;
                a[1] += nn.x * nn.y;
                a[2] += nn.y * nn.y;
                rhs += nn * nn.dot(p);
            } else {
                a[0] += 1.0;
                a[2] += 1.0;
                rhs += p;
            }
        }
        let det = a[0] * a[2] - a[1] * a[1];
        if !(det > 1e-9 * (a[0] + a[2]).powi(2)) {
            return None;
        }
        let next = Point::new(
            (a[2] * rhs.x - a[1] * rhs.y) / det,
            (a[0] * rhs.y - a[1] * rhs.x) / det,
        );
        let moved = next.dist(x);
        x = next;
        if moved < 1e-4 * band {
            break;
        }
    }
    Some((x, centroid[0], centroid[1], dir[0], dir[1]))
}

/// Distance from `d` (relative to a ray's origin) to the ray along the unit direction `u`.
fn to_ray(d: Point, u: Point) -> f64 {
    if d.dot(u) > 0.0 {
        d.cross(u).abs()
    } else {
        d.norm()
    }
}

/// Rounds of [`fit_rays`] at most (on the shared glyphs' wedges it settles in 5–12).
const RAY_ROUNDS: usize = 20;

/// Whether the two-ray corner `(x, da, db)` has no points along its arms' extensions past
/// the apex: of the points within `band` of an arm's line and not of the other ray, those
/// `[band, 2·band]` behind the apex are at most half those `[band, 2·band]` ahead of it. A
/// line that goes on through the apex (a T junction's bar, an apex slid along one arm)
/// holds as many behind as ahead; a corner only its noise tail, inside `band`.
fn ends_at_apex(index: &PointIndex, x: Point, da: Point, db: Point, band: f64) -> bool {
    let (mut behind, mut ahead) = ([0usize; 2], [0usize; 2]);
    index.for_each_near_thinned(x, 2.0 * band, 1, |p| {
        let d = p - x;
        for (i, (u, w)) in [(da, db), (db, da)].into_iter().enumerate() {
            if d.cross(u).abs() >= band || to_ray(d, w) < band {
                continue;
            }
            let t = d.dot(u);
            if (-2.0 * band..=-band).contains(&t) {
                behind[i] += 1;
            } else if (band..=2.0 * band).contains(&t) {
                ahead[i] += 1;
            }
        }
    });
    (0..2).all(|i| 2 * behind[i] <= ahead[i])
}

/// A corner re-placed on arms refitted to the input points ([`fit_arms`] over
/// `len` of the apex, points within [`ARM_BAND_SIGMAS`] noise widths of a line), or `None`
/// when the refitted corner fails either test that tells a corner from a bend at this
/// scale:
/// - *same angle at twice the reach*: arms refitted over `2·len` turn by the same angle,
///   within [`ARM_SCALE_TOLERANCE`] of it plus [`SCALE_SLACK_DEG`] (straight arms);
/// - *apex on the points*: a disc of one noise width at the apex holds at least
///   [`APEX_ON_POINTS`] of the points of such discs at the arms' centroids. Simulated
///   (uniform samples on two half-lines, Gaussian noise σ, discs of radius σ), a true apex
///   holds 0.97–1.03 of the arms' count whatever the angle (30°–160° of turn), an apex half a
///   noise width off the points 0.68–0.79, one noise width off 0.39–0.52. Two lines fitted
///   to a rounded bend (a noisy sine's crest, seen at a window of several radii of curvature)
///   meet 0.5–1 noise width outside the points, and there both tests of the vertex arms
///   pass.
///
/// The apex may move at most `eps` from the vertex arms' apex. `slack`: the apex test's
/// reading (see [`apex_on_points`]).
#[allow(clippy::too_many_arguments)]
fn refitted_corner(
    index: &PointIndex,
    x: Point,
    arm_a: Point,
    arm_b: Point,
    len: f64,
    eps: f64,
    noise: Option<f64>,
    h: f64,
    slack: bool,
) -> Option<(Point, Point, Point)> {
    let sigma = noise.unwrap_or(0.0).max(0.5 * h);
    let band = ARM_BAND_SIGMAS * sigma;
    let near = fit_arms(index, x, arm_a, arm_b, len, band)?;
    let far = fit_arms(index, x, arm_a, arm_b, 2.0 * len, band)?;
    if near.0.dist(x) > eps {
        return None;
    }
    let turn = |r: &(Point, Point, Point, Point, Point)| (-r.3.dot(r.4)).clamp(-1.0, 1.0).acos();
    let (a1, a2) = (turn(&near), turn(&far));
    if (a2 - a1).abs() > ARM_SCALE_TOLERANCE * a1 + SCALE_SLACK_DEG.to_radians() {
        return None;
    }
    if !apex_on_points(index, near.0, near.1, near.2, noise, h, slack) {
        return None;
    }
    Some((near.0, near.1, near.2))
}

/// Whether the apex `x` lies on the points: a disc at `x` holds at least [`APEX_ON_POINTS`]
/// of the mean count of equal discs at the arms' centroids `a` and `b` (about 1 at a true
/// corner, see [`refitted_corner`]). The discs have a radius of one noise width (at least half
/// a cell), widened up to twice that while the arms' discs hold fewer than
/// [`APEX_MIN_COUNT`] points (never beyond half the distance to a centroid). The counts are
/// Poisson counts, and two readings follow:
/// - `slack` false, the apex must be *confirmed*: the count must reach the bound, and the
///   arms' discs must hold at least `1/(1 − APEX_ON_POINTS)²` ≈ 11 points, below which a true
///   apex's count lies less than one standard error above the bound and the test cannot tell
///   (on a 164-point butterfly with 2 % noise, 4–5 points per disc, it let a round wing turn
///   into a corner);
/// - `slack` true, the apex must only *not be refuted*: the count may fall one standard error
///   short of the bound. This is the reading where a corner is accepted anyway and the
///   question is which apex to keep: with the strict bound the 2 %-noise rectangle kept its
///   vertex arms' apex (support 0.48), 1.2 % of the diagonal off the corner, rather than the
///   refitted one (15 points against 22.5 at the arms, 0.67).
fn apex_on_points(
    index: &PointIndex,
    x: Point,
    a: Point,
    b: Point,
    noise: Option<f64>,
    h: f64,
    slack: bool,
) -> bool {
    let sigma = noise.unwrap_or(0.0).max(0.5 * h);
    let count = |q: Point, r: f64| index.moments_near(q, r).count as f64;
    let mut rho = sigma;
    let mut arms = 0.5 * (count(a, sigma) + count(b, sigma));
    if arms > 0.0 && arms < APEX_MIN_COUNT {
        let cap = 0.5 * x.dist(a).min(x.dist(b));
        rho = (sigma * APEX_MIN_COUNT / arms)
            .min(cap)
            .min(2.0 * sigma)
            .max(sigma);
        arms = 0.5 * (count(a, rho) + count(b, rho));
    }
    // Without the slack the test must confirm the apex, and with fewer points than this at
    // the arms it cannot: a true apex's count lies less than one standard error above the
    // bound.
    if !slack && arms < (1.0 - APEX_ON_POINTS).powi(-2) {
        return false;
    }
    let bound = APEX_ON_POINTS * arms;
    count(x, rho) >= if slack { bound - bound.sqrt() } else { bound }
}

/// At most about this many points of a disc take part in [`fit_arms`] (a line through 1000
/// points is placed to 3 % of the noise width).
const FIT_ARMS_MAX_POINTS: usize = 2000;

/// Half-width of the band around an arm line within which [`fit_arms`] takes points, in
/// noise widths (a Gaussian's 99.7 %).
const ARM_BAND_SIGMAS: f64 = 3.0;
/// Relative change of the refitted arms' angle allowed between reaches `len` and `2·len`.
const ARM_SCALE_TOLERANCE: f64 = 0.25;
/// Smallest ratio of the point count at a refitted apex to that at its arms (see
/// [`refitted_corner`]).
const APEX_ON_POINTS: f64 = 0.7;
/// The discs of [`apex_on_points`] are widened (up to twice) while the arms' discs hold fewer
/// points than this: with 30, a true apex's count lies about three standard errors above the
/// bound. At 0.5 % noise the discs held 3–7 points, and a star's refitted corners failed by
/// chance (5-point star: Hausdorff 0.016 → 0.0069 with the widening).
const APEX_MIN_COUNT: f64 = 30.0;

/// Squared distance from `p` to the polyline `poly` (open).
pub(crate) fn dist2_polyline(p: Point, poly: &[Point]) -> f64 {
    poly.windows(2)
        .map(|w| p.dist2_to_segment(w[0], w[1]))
        .fold(f64::INFINITY, f64::min)
}

/// Relative slack of the per-cell edge filter of the corner model test: far above the
/// relative rounding of a squared distance (~1e-16), far below any change of which edges
/// matter.
const CELL_EDGE_SLACK: f64 = 1e-6;
/// Absolute slack of that filter, in unit-box units: covers the rounding of the closest point
/// on a segment (~1e-16 of coordinates of order one).
const CELL_EDGE_SLACK_ABS: f64 = 1e-12;

/// Squared distance between the box `[lo, hi]` and the bounding box of the segment `a`–`b`: a
/// lower bound of the squared distance from any point of the box to the segment.
#[inline]
fn box_gap2(lo: Point, hi: Point, a: Point, b: Point) -> f64 {
    let dx = (a.x.min(b.x) - hi.x).max(lo.x - a.x.max(b.x)).max(0.0);
    let dy = (a.y.min(b.y) - hi.y).max(lo.y - a.y.max(b.y)).max(0.0);
    dx * dx + dy * dy
}

/// Squared distance from `p` to the nearest of `segs`.
fn dist2_segments(p: Point, segs: &[(Point, Point)]) -> f64 {
    segs.iter()
        .map(|&(a, b)| p.dist2_to_segment(a, b))
        .fold(f64::INFINITY, f64::min)
}

/// Removes open curves that run from a junction to a free end and are shorter than
/// `ξ + 2·r(J)`: medial-axis spurs towards the corners of a wide band that pruning kept (their
/// reach on the raw skeleton was at least `ξ`, but the band there is `r` wide). Curves left
/// meeting end to end at the former junction are then joined (a loop whose spur is removed is
/// already a closed curve, see the partition).
pub fn drop_spurs(set: &CurveSet, radius: &[f64], xi: f64, report: &mut CornerReport) -> CurveSet {
    let inc = set.incidence();
    let mut curves = Vec::with_capacity(set.curves.len());
    for c in &set.curves {
        if !c.closed && c.verts.len() >= 2 {
            let (a, b) = (c.verts[0] as usize, c.verts[c.verts.len() - 1] as usize);
            let junction = match (inc[a], inc[b]) {
                (1, j) if j >= 3 => Some(b),
                (j, 1) if j >= 3 => Some(a),
                _ => None,
            };
            if let Some(j) = junction {
                let r = radius.get(j).copied().unwrap_or(0.0);
                if set.length_of(&c.verts) < xi + 2.0 * r {
                    report.spurs_dropped += 1;
                    continue;
                }
            }
        }
        curves.push(c.clone());
    }
    let mut out = CurveSet {
        vertices: set.vertices.clone(),
        curves,
    };
    join_end_to_end(&mut out);
    out
}

/// Removes stretches of curve from one junction to another shorter than `ξ` (`xi`, unit-box
/// units): where two curves touch (a glyph's stroke meeting a counter's outline within the
/// noise), the band is one, its medial axis joins the two outlines by a short link, and the
/// link makes both curves run into junctions. A true stroke between two junctions is longer
/// than the pruning length (what pruning would have removed at a free end is not kept between
/// junctions either). Run after the crossings are joined (the bridge of an X is such a link
/// until then). A link is a whole open curve, or a stretch inside a longer one: the partition's
/// longest paths run through links (two links between a glyph's outline and its counter's,
/// where outliers filled the stroke between them, made one loop of both outlines, and the
/// two corners the links cut off came out as curves of their own). A link's length is taken
/// over its vertices at least a cell (`h`) apart ([`CurveSet::coarse_length_of`]): the
/// refitted vertices of a 0.05-long link between a glyph's outline and its counter wiggled
/// with the noise to 0.12 of arc, over the 0.116 of `ξ`. Curves left meeting end to end are
/// joined, and a former junction that a curve now runs through is dropped from it.
///
/// With `support` (the input points' index and the noise width, at least half a cell), a
/// stretch between junctions of any length is a link too where the points along it are under
/// [`LINK_SUPPORT`] of those along the curves it joins: a true stroke carries points, the
/// medial axis across a pocket's mouth only the noise tails of the flanks beside it.
pub fn drop_links(
    set: &CurveSet,
    xi: f64,
    h: f64,
    support: Option<(&PointIndex, f64)>,
    report: &mut CornerReport,
) -> CurveSet {
    let weak = support.map_or_else(Vec::new, |(index, width)| {
        unsupported_links(set, index, width, xi, h)
    });

    // Links inside longer curves are taken out only where each joined two curves that come
    // out closed (a glyph's outline and its counter, each a loop again): every junction of
    // such a link ends on one closed curve. Short stretches between the junctions of a
    // horse's blurred legs are curves of an open network, and cutting them there left legs
    // cut off and turns where the outline runs on. At an 8's waist, the stretch along a cusp
    // between junctions ends at one that all its curves leave (the cusp was cut off, 0.034 →
    // 0.048).
    let (with_inner, whole, inner) = cut_links(set, xi, h, &weak, true);
    let inc = with_inner.incidence();
    let closes = inner.iter().all(|&v| inc[v as usize] == 2)
        && with_inner
            .curves
            .iter()
            .all(|c| c.closed || !c.verts.iter().any(|v| inner.contains(v)));
    // Without inner links, `with_inner` is already the cut of the whole ones.
    let (mut out, former) = if closes {
        (with_inner, [whole, inner].concat())
    } else {
        let (out, whole, _) = cut_links(set, xi, h, &weak, false);
        (out, whole)
    };
    report.links_dropped += former.len() / 2;
    report.links_unsupported += weak
        .iter()
        .filter(|w| {
            let (a, b) = (w[0], w[w.len() - 1]);
            former
                .chunks(2)
                .any(|p| (p[0], p[1]) == (a, b) || (p[0], p[1]) == (b, a))
        })
        .count();
    drop_former_junctions(&mut out, &former);
    out
}

/// A junction lies off the curves, pulled towards the link (as at an X, see
/// `stages::crossing`): where a curve of `out` now runs through a `former` junction, that
/// vertex is dropped, so the curve runs past it. (Dropping its neighbours within one or two
/// cells as well was worse: the outlier median went 0.0324 → 0.0328 and 0.0357.)
fn drop_former_junctions(out: &mut CurveSet, former: &[u32]) {
    let inc = out.incidence();
    for c in &mut out.curves {
        let n = c.verts.len();
        if n < 4 {
            continue;
        }
        let kept: Vec<u32> = (0..n)
            .filter(|&k| {
                let v = c.verts[k];
                !(former.contains(&v) && inc[v as usize] == 2 && (c.closed || (k > 0 && k + 1 < n)))
            })
            .map(|k| c.verts[k])
            .collect();
        // A small loop through several former junctions keeps them rather than collapse.
        if kept.len() >= if c.closed { 3 } else { 2 } {
            c.verts = kept;
        }
    }
}

/// Largest probability that a spur's points are the background's alone for it to stay (see
/// [`drop_unsupported_spurs`]; the level of Stage 10g's joins).
const SPUR_MAX_P: f64 = 1e-3;
/// A spur stays only where its points are at least this many times the background's (as
/// Stage 10g's joins).
const SPUR_MIN_EXCESS: f64 = 1.5;

/// Points of `index` within `width` of the polyline `verts` (from a junction) off its first
/// `2·width` of arc, and the background's expected share of them (`background` points per
/// unit area over the same area): discs every half width, each point counted by the disc
/// whose centre is nearest to it among its own and its two neighbours on either side (once
/// on straight stretches; on a sharp bend a point may count twice, which only keeps a spur).
fn corridor_count(
    set: &CurveSet,
    verts: &[u32],
    index: &PointIndex,
    width: f64,
    from: f64,
    background: f64,
) -> (usize, f64) {
    let poly: Vec<Point> = verts.iter().map(|&v| set.vertices[v as usize]).collect();
    let cum = arc_lengths(&poly, false);
    let arc = cum[cum.len() - 1];
    if poly.len() < 2 || from > arc {
        return (0, 0.0);
    }
    let count = ((arc - from) / (0.5 * width)).floor() as usize + 1;
    let discs: Vec<Point> = (0..count)
        .map(|k| point_at_arc(&poly, false, &cum, from + 0.5 * width * k as f64))
        .collect();
    let mut n = 0;
    for (i, &c) in discs.iter().enumerate() {
        let around = &discs[i.saturating_sub(2)..(i + 3).min(discs.len())];
        index.for_each_near(c, width, |x| {
            let own = x.dist2(c);
            if around.iter().all(|&o| x.dist2(o) >= own) {
                n += 1;
            }
        });
    }
    let covered = (arc - from).max(0.0);
    let area = 2.0 * width * covered + std::f64::consts::PI * width * width;
    (n, background.max(0.0) * area)
}

/// Removes spurs — stretches from a junction to a free end, a whole open curve or the end of
/// a longer one — that the points do not support. Among outliers a clump next to a curve
/// widens its band, and the medial axis sends a branch into it that is longer than pruning
/// removes (a 1 %-noise crossing with 50 % outliers: a 0.12-long branch off one curve, 0.059
/// of the diagonal). A spur goes when both hold:
/// - its points per length are under [`LINK_SUPPORT`] of those of the curves meeting it at
///   the junction (the test of [`drop_links`]' unsupported links, measured the same way from
///   the junction outwards): a true stroke carries about as many as its neighbours;
/// - the far half of it (from the junction, at least `2·width` off it) holds no significant
///   excess over the background: the count `n` of points within `width` of it is under
///   1.5 times the background's expected `μ`, or the Chernoff bound on `P(N ≥ n)` exceeds
///   1e-3 shared among the spurs tested (the test of Stage 10g's joins). A stroke sampled ten
///   times more sparsely than the strokes it meets (a non-uniformly sampled A's crossbar) is
///   as weak beside them, but its points lie along all of it; a clump's branch has the
///   clump's points at its base and only the background's beyond (the crossing's: 10
///   points against 3.8 expected, the crossbar's 12 and 35 against none).
///
/// `background` is the outliers' density (points per unit area, Stage 3's model). Curves left
/// meeting end to end are joined, and the former junctions dropped from the curves running
/// through them.
pub fn drop_unsupported_spurs(
    set: &CurveSet,
    index: &PointIndex,
    width: f64,
    background: f64,
    report: &mut CornerReport,
) -> CurveSet {
    let inc = set.incidence();
    let all = stretches(set, &inc);
    // Each stretch from a junction to a free end, oriented from the junction.
    let spur_of = |span: &Vec<u32>| -> Option<Vec<u32>> {
        let (a, b) = (span[0] as usize, span[span.len() - 1] as usize);
        match (inc[a], inc[b]) {
            (j, 1) if j >= 3 => Some(span.clone()),
            (1, j) if j >= 3 => Some(span.iter().rev().copied().collect()),
            _ => None,
        }
    };
    let mut weak: Vec<Vec<u32>> = Vec::new();
    for (i, span) in all.iter().enumerate() {
        let Some(spur) = spur_of(span) else { continue };
        let Some(own) = support(set, &spur, index, width, f64::INFINITY) else {
            continue;
        };
        let beside = support_beside(set, &all, i, &[spur[0]], index, width);
        if beside.is_some_and(|m| own < LINK_SUPPORT * m) {
            weak.push(spur);
        }
    }
    // A sparse stroke is as weak beside its neighbours: it stays where the far half of it
    // stands out of the background significantly.
    let log_max = (SPUR_MAX_P / weak.len().max(1) as f64).ln();
    weak.retain(|spur| {
        let half = (0.5 * set.length_of(spur)).max(2.0 * width);
        let (n, mu) = corridor_count(set, spur, index, width, half, background);
        let significant = n as f64 >= SPUR_MIN_EXCESS * mu && poisson_log_tail(n, mu) <= log_max;
        !significant
    });
    if weak.is_empty() {
        return set.clone();
    }
    let mut out = CurveSet {
        vertices: set.vertices.clone(),
        curves: Vec::with_capacity(set.curves.len()),
    };
    let mut former = Vec::new();
    for c in &set.curves {
        let mut verts = c.verts.clone();
        if !c.closed {
            for spur in &weak {
                let n = verts.len();
                if n >= spur.len() && verts[..spur.len()].iter().eq(spur.iter().rev()) {
                    verts.drain(..spur.len() - 1);
                } else if n >= spur.len() && verts[n - spur.len()..] == spur[..] {
                    verts.truncate(n - spur.len() + 1);
                } else {
                    continue;
                }
                former.push(spur[0]);
                report.spurs_unsupported += 1;
            }
        }
        if verts.len() >= 2 {
            out.curves.push(CurveRef {
                segment: c.segment,
                verts,
                closed: c.closed,
            });
        }
    }
    join_end_to_end(&mut out);
    drop_former_junctions(&mut out, &former);
    out
}

/// A stretch between junctions is a link to drop (see [`drop_links`]) when its points per
/// length, measured in discs of one noise width on it, are under this fraction of those of
/// the curves it joins, measured over the same length next to the junctions. A band that
/// closes over a narrow pocket (the base of a gear tooth at 1 % noise, where the flanks' noise
/// tails touch across it) has a hole, and its medial axis runs across the pocket's mouth on
/// the flanks' tails alone: 5 points per disc against 17–20 on the flanks beside it. Half is
/// far from both: a curve's own stretches differ by the sampling's slow changes of density.
pub const LINK_SUPPORT: f64 = 0.5;

/// The stretches of the curves of `set` between junctions (vertices of incidence ≥ 3) and
/// free ends, each as its vertex list (a closed curve without junctions is one stretch).
fn stretches(set: &CurveSet, inc: &[u32]) -> Vec<Vec<u32>> {
    let mut out = Vec::new();
    for c in &set.curves {
        let n = c.verts.len();
        let mut at: Vec<usize> = (0..n).filter(|&k| inc[c.verts[k] as usize] >= 3).collect();
        if c.closed {
            if at.is_empty() {
                out.push(c.verts.clone());
            }
            for i in 0..at.len() {
                let (k0, k1) = (at[i], at[(i + 1) % at.len()]);
                out.push(span_between(&c.verts, k0, k1));
            }
            continue;
        }
        if at.first() != Some(&0) {
            at.insert(0, 0);
        }
        if at.last() != Some(&(n - 1)) {
            at.push(n - 1);
        }
        out.extend(at.windows(2).map(|w| c.verts[w[0]..=w[1]].to_vec()));
    }
    out
}

/// The vertices of `verts` from position `k0` to `k1`, both included; around the end of a
/// closed curve where `k1 ≤ k0` (with one junction, `k0 = k1`, all the way round).
fn span_between(verts: &[u32], k0: usize, k1: usize) -> Vec<u32> {
    if k1 > k0 {
        verts[k0..=k1].to_vec()
    } else {
        verts[k0..].iter().chain(&verts[..=k1]).copied().collect()
    }
}

/// Whether two vertex lists are the same stretch, in either direction.
fn same_span(a: &[u32], b: &[u32]) -> bool {
    a == b || (a.len() == b.len() && a.iter().eq(b.iter().rev()))
}

/// Mean number of points of `index` in discs of radius `width` centred every `width` along
/// the polyline `verts` of `set`, over its arc from `2·width` to `min(reach, length − 2·width)`
/// (the ends are junctions, where every branch's points meet); `None` without a disc.
fn support(
    set: &CurveSet,
    verts: &[u32],
    index: &PointIndex,
    width: f64,
    reach: f64,
) -> Option<f64> {
    let end = reach.min(set.length_of(verts) - 2.0 * width);
    let (mut total, mut discs) = (0usize, 0usize);
    let (mut arc, mut next) = (0.0, 2.0 * width);
    for w in verts.windows(2) {
        let (p, q) = (set.vertices[w[0] as usize], set.vertices[w[1] as usize]);
        let l = p.dist(q);
        while next < arc + l && next <= end {
            let q = p + (q - p) * ((next - arc) / l);
            total += index.moments_near(q, width).count;
            discs += 1;
            next += width;
        }
        arc += l;
    }
    (discs > 0).then(|| total as f64 / discs as f64)
}

/// The stretches between two junctions, at least `ξ` long (shorter ones are links anyway),
/// whose point support is under [`LINK_SUPPORT`] of the median of the stretches that meet them
/// at their junctions, each measured from the junction over the link's length (at least 8
/// widths).
fn unsupported_links(
    set: &CurveSet,
    index: &PointIndex,
    width: f64,
    xi: f64,
    h: f64,
) -> Vec<Vec<u32>> {
    let inc = set.incidence();
    let all = stretches(set, &inc);
    let mut out = Vec::new();
    for (i, span) in all.iter().enumerate() {
        let (a, b) = (span[0], span[span.len() - 1]);
        if a == b
            || inc[a as usize] < 3
            || inc[b as usize] < 3
            || set.coarse_length_of(span, h) < xi
        {
            continue;
        }
        let Some(own) = support(set, span, index, width, f64::INFINITY) else {
            continue;
        };
        let beside = support_beside(set, &all, i, &[a, b], index, width);
        if beside.is_some_and(|m| own < LINK_SUPPORT * m) {
            out.push(span.clone());
        }
    }
    out
}

/// The median [`support`] of the stretches of `all` (but stretch `i`) that meet one of
/// `junctions` with an end, each measured from that junction over stretch `i`'s length (at
/// least 8 widths); `None` where none meets them.
fn support_beside(
    set: &CurveSet,
    all: &[Vec<u32>],
    i: usize,
    junctions: &[u32],
    index: &PointIndex,
    width: f64,
) -> Option<f64> {
    let reach = set.length_of(&all[i]).max(8.0 * width) + 2.0 * width;
    let mut beside: Vec<f64> = Vec::new();
    for (j, other) in all.iter().enumerate() {
        if j == i {
            continue;
        }
        for (end, rev) in [(other[0], false), (other[other.len() - 1], true)] {
            if junctions.contains(&end) {
                let oriented: Vec<u32> = if rev {
                    other.iter().rev().copied().collect()
                } else {
                    other.clone()
                };
                beside.extend(support(set, &oriented, index, width, reach));
            }
        }
    }
    if beside.is_empty() {
        return None;
    }
    beside.sort_by(f64::total_cmp);
    Some(beside[beside.len() / 2])
}

/// The curves of `set` with the links of [`drop_links`] cut out (whole open curves, and
/// stretches inside longer curves when `inner`) and joined end to end where that left them
/// meeting, and the former junctions of the two kinds of links (two per link).
fn cut_links(
    set: &CurveSet,
    xi: f64,
    h: f64,
    weak: &[Vec<u32>],
    inner: bool,
) -> (CurveSet, Vec<u32>, Vec<u32>) {
    let inc = set.incidence();
    let mut out = CurveSet {
        vertices: set.vertices.clone(),
        curves: Vec::with_capacity(set.curves.len()),
    };
    let (mut whole, mut inside) = (Vec::new(), Vec::new());
    for c in &set.curves {
        let n = c.verts.len();
        // Positions of the curve's junction vertices, and whether each edge `k..k+1` is kept.
        let at: Vec<usize> = (0..n).filter(|&k| inc[c.verts[k] as usize] >= 3).collect();
        let edges = if c.closed { n } else { n.saturating_sub(1) };
        let mut kept = vec![true; edges];
        let pairs = if c.closed {
            at.len()
        } else {
            at.len().saturating_sub(1)
        };
        for i in 0..pairs {
            let (k0, k1) = (at[i], at[(i + 1) % at.len()]);
            let (a, b) = (c.verts[k0], c.verts[k1]);
            let span = span_between(&c.verts, k0, k1);
            let is_whole = !c.closed && k0 == 0 && k1 + 1 == n;
            let is_weak = || weak.iter().any(|w| same_span(w, &span));
            if (is_whole || inner) && a != b && (set.coarse_length_of(&span, h) < xi || is_weak()) {
                if is_whole { &mut whole } else { &mut inside }.extend([a, b]);
                for e in 0..span.len() - 1 {
                    kept[(k0 + e) % edges] = false;
                }
            }
        }
        if kept.iter().all(|&k| k) {
            out.curves.push(c.clone());
            continue;
        }
        // The runs of kept edges, as open curves; a closed curve's run across its first vertex
        // is one run.
        let first_cut = kept.iter().position(|&k| !k).unwrap_or(0);
        let start = if c.closed { first_cut } else { 0 };
        let mut run: Vec<u32> = Vec::new();
        for step in 0..edges {
            let e = (start + step) % edges;
            if kept[e] {
                if run.is_empty() {
                    run.push(c.verts[e]);
                }
                run.push(c.verts[(e + 1) % n]);
            } else if run.len() >= 2 {
                out.curves.push(CurveRef {
                    segment: c.segment,
                    verts: std::mem::take(&mut run),
                    closed: false,
                });
            } else {
                run.clear();
            }
        }
        if run.len() >= 2 {
            out.curves.push(CurveRef {
                segment: c.segment,
                verts: run,
                closed: false,
            });
        }
    }
    join_end_to_end(&mut out);
    (out, whole, inside)
}

/// Joins open curves of `out` that meet end to end at a vertex of incidence 2 (and closes a
/// curve whose two ends meet).
fn join_end_to_end(out: &mut CurveSet) {
    loop {
        let inc = out.incidence();
        let mut joined = false;
        'search: for i in 0..out.curves.len() {
            if out.curves[i].closed {
                continue;
            }
            let ci = out.curves[i].verts.clone();
            for (end_i, &v) in [(0usize, &ci[0]), (1, &ci[ci.len() - 1])] {
                if inc[v as usize] != 2 {
                    continue;
                }
                if ci.len() >= 3 && ci[0] == ci[ci.len() - 1] {
                    continue;
                }
                for j in 0..out.curves.len() {
                    if out.curves[j].closed {
                        continue;
                    }
                    let cj = &out.curves[j].verts;
                    if j == i {
                        // Both ends of one curve at the same vertex: close it.
                        if ci.len() >= 4 && ci[0] == ci[ci.len() - 1] {
                            let c = &mut out.curves[i];
                            c.verts.pop();
                            c.closed = true;
                            joined = true;
                            break 'search;
                        }
                        continue;
                    }
                    let (first, last) = (cj[0], cj[cj.len() - 1]);
                    if first != v && last != v {
                        continue;
                    }
                    let mut a = ci.clone();
                    let mut b = cj.clone();
                    if end_i == 0 {
                        a.reverse();
                    }
                    if b[0] != v {
                        b.reverse();
                    }
                    a.extend_from_slice(&b[1..]);
                    let closed = a.len() >= 4 && a[0] == a[a.len() - 1];
                    if closed {
                        a.pop();
                    }
                    out.curves[i].verts = a;
                    out.curves[i].closed = closed;
                    out.curves.remove(j);
                    joined = true;
                    break 'search;
                }
            }
        }
        if !joined {
            break;
        }
    }
}

/// Unit tangent pointing out of the curve at its end `end` (0 = first vertex), from the vertex
/// about `reach` of arc inside.
pub(crate) fn end_tangent(pos: &[Point], verts: &[u32], end: usize, reach: f64) -> Option<Point> {
    let e = pos[verts[end] as usize];
    let mut prev = e;
    let mut acc = 0.0;
    let n = verts.len();
    for k in 1..n {
        let w = if end == 0 { verts[k] } else { verts[n - 1 - k] };
        let q = pos[w as usize];
        acc += q.dist(prev);
        prev = q;
        if acc >= reach {
            break;
        }
    }
    (e - prev).normalized()
}

/// The free ends of the open curves of `set` with at least three vertices: `(curve, first,
/// vertex)` for each end vertex on no other curve (`inc`, the set's incidence, is 1), `first`
/// when it is the curve's first vertex.
pub(crate) fn free_ends(set: &CurveSet, inc: &[u32]) -> Vec<(usize, bool, u32)> {
    let mut out = Vec::new();
    for (ci, c) in set.curves.iter().enumerate() {
        if c.closed || c.verts.len() < 3 {
            continue;
        }
        for first in [true, false] {
            let v = c.verts[if first { 0 } else { c.verts.len() - 1 }];
            if inc[v as usize] == 1 {
                out.push((ci, first, v));
            }
        }
    }
    out
}

/// Joins open curve ends that face each other across a gap of at most `max(4h, 2r)`: a sampling
/// gap wider than a cell, or a pinch of the band, breaks the skeleton there. Ends are joined
/// greedily, closest first; the outward tangents must be anti-parallel within 60° and the
/// ends within 1.5 cells of each other's tangent line (ends that passed each other when they
/// were extended meet half-way). Two ends of one curve close it; ends of two curves concatenate them.
fn link_ends(set: &CurveSet, radius: &[f64], h: f64, report: &mut CornerReport) -> CurveSet {
    let inc = set.incidence();
    let pos = &set.vertices;
    // Candidate ends: (curve, which end, vertex, outward tangent, reach).
    let mut ends = Vec::new();
    for (ci, first, v) in free_ends(set, &inc) {
        let verts = &set.curves[ci].verts;
        let end = if first { 0 } else { verts.len() - 1 };
        let r = radius.get(v as usize).copied().unwrap_or(h).max(h);
        if let Some(t) = end_tangent(pos, verts, end, (2.0 * r).max(3.0 * h)) {
            ends.push((ci, end, v, t, (2.0 * r).max(LINK_REACH_CELLS * h)));
        }
    }
    let cos_max = LINK_MAX_ANGLE_DEG.to_radians().cos();
    let mut pairs = Vec::new();
    for a in 0..ends.len() {
        for b in a + 1..ends.len() {
            let (ea, eb) = (&ends[a], &ends[b]);
            let (pa, pb) = (pos[ea.2 as usize], pos[eb.2 as usize]);
            let d = pa.dist(pb);
            if d > ea.4.max(eb.4) {
                continue;
            }
            // The ends must point at each other (anti-parallel tangents) and lie on nearly one
            // line; after the extension they may have passed each other.
            if -ea.3.dot(eb.3) < cos_max {
                continue;
            }
            let lateral = (pb - pa).cross(ea.3).abs();
            if lateral > LINK_LATERAL_CELLS * h {
                continue;
            }
            let overlap = (pb - pa).dot(ea.3) < 0.0;
            pairs.push((d, a, b, overlap));
        }
    }
    pairs.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)).then(x.2.cmp(&y.2)));
    let mut used = vec![false; ends.len()];
    let mut curves = crate::stages::projection::Joining::new(set);
    let mut vertices = set.vertices.clone();
    for (d, a, b, overlap) in pairs {
        if used[a] || used[b] {
            continue;
        }
        let (va, vb) = (ends[a].2, ends[b].2);
        let (ca, cb) = (curves.find(ends[a].0), curves.find(ends[b].0));
        // Two ends of one curve close it only where the curve is at least π times longer
        // than their gap (a loop through both): the two ends of a short straight curve also
        // point away from each other along one line, and "meeting half-way" folded such a
        // curve (a fragment beside a sparse stretch among outliers) into a loop of no area.
        if ca == cb
            && curves
                .get_mut(ca)
                .is_none_or(|c| set.length_of(&c.verts) < std::f64::consts::PI * d)
        {
            continue;
        }
        if overlap {
            // Ends that passed each other meet half-way.
            let m = vertices[va as usize].mid(vertices[vb as usize]);
            vertices[va as usize] = m;
            vertices[vb as usize] = m;
        }
        if ca == cb {
            let Some(c) = curves.get_mut(ca) else {
                continue;
            };
            if c.verts.len() >= 3 && !c.closed {
                c.closed = true;
                used[a] = true;
                used[b] = true;
                report.ends_linked += 1;
            }
            continue;
        }
        let Some((mut x, y)) = curves.take_facing(ca, va, cb, vb) else {
            continue;
        };
        x.verts.extend(y.verts);
        curves.merged(ca, cb, x);
        used[a] = true;
        used[b] = true;
        report.ends_linked += 1;
    }
    CurveSet {
        vertices,
        curves: curves.into_curves(),
    }
}

/// The points of the stretch of `verts` from its end `first` (its first vertex, else its
/// last) inwards over `len` of arc.
fn end_stretch(pos: &[Point], verts: &[u32], first: bool, len: f64) -> Vec<Point> {
    let n = verts.len();
    let at = |k: usize| pos[verts[if first { k } else { n - 1 - k }] as usize];
    let mut out = vec![at(0)];
    let mut acc = 0.0;
    for k in 1..n {
        acc += at(k).dist(at(k - 1));
        out.push(at(k));
        if acc >= len {
            break;
        }
    }
    out
}

/// Joins open ends that the extension traced past each other: where a sampling gap is wider
/// than [`link_ends`] reaches (a crossbar sampled sparsely in its middle: its two halves
/// 4.6 cells apart), each end is traced on through the points of the other's stretch, and
/// the two run side by side, the wrong way, over the gap and beyond. Two free ends are
/// joined where their outward tangents are anti-parallel within [`LINK_MAX_ANGLE_DEG`], each
/// lies behind the other (`(b − a)·t_a < 0` and `(a − b)·t_b < 0`, by the overlap), and each
/// lies within [`LINK_LATERAL_CELLS`] of the other's stretch over the overlap and two cells
/// more. Both are cut back to the midpoint of the two ends (the vertices ahead of it along
/// each end's tangent, or less than a quarter cell behind it, dropped, never a junction) and
/// joined there; the two ends of one curve close it where the curve is at least π times
/// longer than the overlap and two cells.
fn link_passed_ends(set: &CurveSet, h: f64, report: &mut CornerReport) -> CurveSet {
    let inc = set.incidence();
    let pos = &set.vertices;
    // Candidate ends: (curve, first end?, vertex, outward tangent).
    let mut ends = Vec::new();
    for (ci, first, v) in free_ends(set, &inc) {
        let verts = &set.curves[ci].verts;
        let end = if first { 0 } else { verts.len() - 1 };
        if let Some(t) = end_tangent(pos, verts, end, 3.0 * h) {
            ends.push((ci, first, v, t));
        }
    }
    let cos_max = LINK_MAX_ANGLE_DEG.to_radians().cos();
    let lateral2 = (LINK_LATERAL_CELLS * h).powi(2);
    let mut pairs = Vec::new();
    for a in 0..ends.len() {
        for b in a + 1..ends.len() {
            let (ea, eb) = (&ends[a], &ends[b]);
            let (pa, pb) = (pos[ea.2 as usize], pos[eb.2 as usize]);
            if -ea.3.dot(eb.3) < cos_max || (pb - pa).dot(ea.3) >= 0.0 || (pa - pb).dot(eb.3) >= 0.0
            {
                continue;
            }
            let overlap = 0.5 * ((pa - pb).dot(ea.3) + (pb - pa).dot(eb.3));
            let (ca, cb) = (&set.curves[ea.0], &set.curves[eb.0]);
            if ea.0 == eb.0 && set.length_of(&ca.verts) < std::f64::consts::PI * (overlap + 2.0 * h)
            {
                continue;
            }
            let beside = |p: Point, c: &CurveRef, first: bool| {
                dist2_polyline(p, &end_stretch(pos, &c.verts, first, overlap + 2.0 * h)) <= lateral2
            };
            if beside(pa, cb, eb.1) && beside(pb, ca, ea.1) {
                pairs.push((pa.dist(pb), a, b));
            }
        }
    }
    if pairs.is_empty() {
        return set.clone();
    }
    pairs.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)).then(x.2.cmp(&y.2)));
    let mut used = vec![false; ends.len()];
    let mut curves = crate::stages::projection::Joining::new(set);
    let mut vertices = set.vertices.clone();
    // Drops the vertices before `verts`' last (its end `v`) that lie ahead of `m` along `t`
    // or less than a quarter cell behind it, never a junction, and leaves at least two.
    let cut_back = |verts: &mut Vec<u32>, m: Point, t: Point, vertices: &[Point]| {
        while verts.len() > 2 {
            let k = verts[verts.len() - 2];
            if inc[k as usize] > 2 || (vertices[k as usize] - m).dot(t) <= -0.25 * h {
                break;
            }
            verts.remove(verts.len() - 2);
        }
    };
    for (_, a, b) in pairs {
        if used[a] || used[b] {
            continue;
        }
        let ((_, _, va, ta), (_, _, vb, tb)) = (ends[a], ends[b]);
        let m = vertices[va as usize].mid(vertices[vb as usize]);
        let (ca, cb) = (curves.find(ends[a].0), curves.find(ends[b].0));
        if ca == cb {
            let Some(c) = curves.get_mut(ca) else {
                continue;
            };
            if c.closed || c.verts.len() < 4 {
                continue;
            }
            // Turned to end at `va`; cut back at both ends; `vb`'s vertex goes, `va` takes
            // the midpoint and closes the curve.
            let mut verts = c.verts.clone();
            if verts.first() == Some(&va) {
                verts.reverse();
            }
            cut_back(&mut verts, m, ta, &vertices);
            verts.reverse();
            cut_back(&mut verts, m, tb, &vertices);
            verts.reverse();
            if verts.len() < 4 {
                continue;
            }
            verts.remove(0);
            c.verts = verts;
            c.closed = true;
        } else {
            let Some((mut x, mut y)) = curves.take_facing(ca, va, cb, vb) else {
                continue;
            };
            cut_back(&mut x.verts, m, ta, &vertices);
            y.verts.reverse();
            cut_back(&mut y.verts, m, tb, &vertices);
            y.verts.reverse();
            x.verts.extend(&y.verts[1..]);
            curves.merged(ca, cb, x);
        }
        vertices[va as usize] = m;
        used[a] = true;
        used[b] = true;
        report.ends_linked += 1;
    }
    CurveSet {
        vertices,
        curves: curves.into_curves(),
    }
}

/// Tracing an end stops when fewer input points than this lie ahead of the step in its disc.
const MARCH_MIN_AHEAD: usize = 2;
/// Where the march's disc holds too few points, it looks again this many times as wide.
const MARCH_SPARSE_GROWTH: f64 = 2.0;

/// Closes an open curve whose two free ends face each other across a gap of at most
/// `max(8h, 4r)` when the curve is at least ten times longer than the gap: a closed curve cut
/// by a sampling gap or a one-cell pinch of its band (a longer reach than between two curves,
/// since one long curve returning to itself is strong evidence of a loop).
fn close_gapped_curves(set: &mut CurveSet, radius: &[f64], h: f64, report: &mut CornerReport) {
    let inc = set.incidence();
    for ci in 0..set.curves.len() {
        let c = &set.curves[ci];
        if c.closed || c.verts.len() < 4 {
            continue;
        }
        let (a, b) = (c.verts[0] as usize, c.verts[c.verts.len() - 1] as usize);
        if inc[a] != 1 || inc[b] != 1 {
            continue;
        }
        let (pa, pb) = (set.vertices[a], set.vertices[b]);
        let gap = pa.dist(pb);
        let r = radius
            .get(a)
            .copied()
            .unwrap_or(h)
            .max(radius.get(b).copied().unwrap_or(h));
        if gap > (CLOSE_REACH_CELLS * h).max(4.0 * r)
            || set.length_of(&c.verts) < CLOSE_MIN_LENGTH_RATIO * gap
        {
            continue;
        }
        let reach = (2.0 * r).max(3.0 * h);
        let (Some(ta), Some(tb)) = (
            end_tangent(&set.vertices, &c.verts, 0, reach),
            end_tangent(&set.vertices, &c.verts, c.verts.len() - 1, reach),
        ) else {
            continue;
        };
        // The ends must not point away from each other.
        let Some(u) = (pb - pa).normalized() else {
            continue;
        };
        if ta.dot(u) < 0.0 || tb.dot(-u) < 0.0 {
            continue;
        }
        set.curves[ci].closed = true;
        report.ends_linked += 1;
    }
}

/// Largest gap, in cells, across which an open curve is closed onto itself.
const CLOSE_REACH_CELLS: f64 = 8.0;
/// `close_gapped_curves` closes an open curve onto itself only when it is at least this many
/// times longer than the gap between its ends: one long curve returning to itself is a loop.
const CLOSE_MIN_LENGTH_RATIO: f64 = 10.0;

/// Ends at most this many cells apart (or two inscribed radii, if more) may be joined.
const LINK_REACH_CELLS: f64 = 4.0;
/// Joined ends lie within this many cells of each other's tangent line.
const LINK_LATERAL_CELLS: f64 = 1.5;
/// Largest angle between the reversed tangent of one joined end and the tangent of the other.
const LINK_MAX_ANGLE_DEG: f64 = 60.0;

/// Restores corners and extends open ends of every curve of `set` (unit-box coordinates).
///
/// `spur_length` is the pruning threshold `ξ` in unit-box units (see [`drop_spurs`]);
/// `noise` is Stage 9b's noise width and `background` Stage 3's outlier density (points per
/// unit area, see [`drop_unsupported_spurs`]).
#[allow(clippy::too_many_arguments)]
pub fn refine(
    set: &CurveSet,
    radius: &[f64],
    index: &PointIndex,
    h: f64,
    spur_length: f64,
    noise: Option<f64>,
    background: f64,
    background_box: Option<BBox>,
    p: &CornerParams,
) -> (CurveSet, CornerReport) {
    let mut report = CornerReport::default();
    let mut work = if p.drop_spurs {
        drop_spurs(set, radius, spur_length, &mut report)
    } else {
        set.clone()
    };
    // Order: join ends facing each other across small gaps, trace the remaining open ends on
    // through their points, then restore corners on the final topology.
    if p.link_ends {
        work = link_ends(&work, radius, h, &mut report);
        close_gapped_curves(&mut work, radius, h, &mut report);
    }
    if p.join_crossings {
        let (joined, count) = crate::stages::crossing::join_crossings(&work, radius, h);
        work = joined;
        report.crossings_joined = count;
    }
    // The support tests' disc radius: the noise width, at least half a cell.
    let width = noise.unwrap_or(0.0).max(0.5 * h);
    if p.drop_links {
        work = drop_links(&work, spur_length, h, Some((index, width)), &mut report);
    }
    if p.drop_unsupported_spurs {
        work = drop_unsupported_spurs(&work, index, width, background, &mut report);
    }
    if p.join_tees {
        let (joined, count) = crate::stages::crossing::join_tees(&work, radius, h, index, width);
        work = joined;
        report.tees_joined = count;
    }
    if p.extend_ends {
        let likely_background = p.likely_ends.then_some((background, background_box));
        let ends = (p.trim_noisy_ends, width, likely_background);
        extend_ends(&mut work, radius, index, h, ends, &mut report);
        if p.link_ends {
            work = link_passed_ends(&work, h, &mut report);
        }
    }
    if !p.restore_corners {
        return (work, report);
    }
    let inc = work.incidence();
    let mut out = CurveSet {
        vertices: work.vertices.clone(),
        curves: Vec::with_capacity(work.curves.len()),
    };
    for c in &work.curves {
        let (verts, apexes) = restore(
            &mut out.vertices,
            &c.verts,
            c.closed,
            radius,
            &inc,
            index,
            h,
            noise,
            p,
            None,
            &mut report,
        );
        // The refining pass: with the arms straightened into each restored corner, the vertex
        // arms no longer run into its rounding, and the apex moves to where they meet.
        let verts = if p.refine_pass && !apexes.is_empty() {
            restore(
                &mut out.vertices,
                &verts,
                c.closed,
                radius,
                &inc,
                index,
                h,
                noise,
                p,
                Some(&apexes),
                &mut report,
            )
            .0
        } else {
            verts
        };
        out.curves.push(crate::stages::projection::CurveRef {
            segment: c.segment,
            verts,
            closed: c.closed,
        });
    }
    (out, report)
}

/// Re-shapes every terminal end of an open curve: the last `reach = max(3h, 2r)` of arc (where
/// the medial axis forks towards the corners of the band's end, and pruning case (c) keeps one
/// of the forks) is cut off, and the curve is traced on from the cut: steps of ½ cell along the
/// tangent, each re-centred on the input points of a disc of radius `max(r, 1.5h)` across the
/// curve, the tangent turned towards each step, until fewer than [`MARCH_MIN_AHEAD`] points
/// lie ahead (at most `4·reach`; where the disc holds too few, a disc twice as wide is taken
/// if its points lie along the line, so that the march crosses sparse stretches: a Hershey A
/// sampled with 10× varying density got its sparse apex back, 0.0310 → 0.0243 of the
/// diagonal, nothing else changed on the shared cases), and, where the points lie close to the line, a last step
/// along the tangent of twice the mean projection of the points still ahead in the disc.
fn extend_ends(
    set: &mut CurveSet,
    radius: &[f64],
    index: &PointIndex,
    h: f64,
    (trim_noisy, width, likely_background): (bool, f64, Option<(f64, Option<BBox>)>),
    report: &mut CornerReport,
) {
    let inc = set.incidence();
    for ci in 0..set.curves.len() {
        for which in 0..2 {
            let c = &set.curves[ci];
            if c.closed || c.verts.len() < 3 {
                break;
            }
            let n = c.verts.len();
            let end = if which == 0 { 0 } else { n - 1 };
            let v = c.verts[end] as usize;
            if inc[v] != 1 {
                continue;
            }
            let r = radius.get(v).copied().unwrap_or(h).max(h);
            let reach = (2.0 * r).max(3.0 * h);
            // Vertices from the end inwards, with arc length.
            let order: Vec<u32> = if which == 0 {
                c.verts.clone()
            } else {
                c.verts.iter().rev().copied().collect()
            };
            let mut arc = vec![0.0; n];
            for k in 1..n {
                arc[k] = arc[k - 1]
                    + set.vertices[order[k] as usize].dist(set.vertices[order[k - 1] as usize]);
            }
            let Some(cut) = (1..n).find(|&k| arc[k] >= reach) else {
                continue;
            };
            let Some(inner) = (cut..n).find(|&k| arc[k] >= arc[cut] + reach) else {
                continue;
            };
            let pc = set.vertices[order[cut] as usize];
            let Some(t) = (pc - set.vertices[order[inner] as usize]).normalized() else {
                continue;
            };
            // March from the cut: step along the tangent, re-centre the step on the points of
            // a disc across the curve, turn the tangent towards the step; stop when no points
            // lie ahead.
            let step = 0.5 * h;
            let rho = r.max(1.5 * h);
            let mut path = Vec::new();
            let (mut p, mut t) = (pc, t);
            let max_steps = (4.0 * reach / step).ceil() as usize;
            for _ in 0..max_steps {
                let q0 = p + t * step;
                let nrm = t.perp();
                let disc = |rho: f64| {
                    let (mut sum, mut sum2, mut cnt, mut ahead) = (0.0, 0.0, 0usize, 0usize);
                    index.for_each_near(q0, rho, |x| {
                        let d = x - q0;
                        sum += d.dot(nrm);
                        sum2 += d.dot(nrm).powi(2);
                        cnt += 1;
                        if d.dot(t) > 0.0 {
                            ahead += 1;
                        }
                    });
                    (sum, sum2, cnt, ahead)
                };
                let (mut sum, _, mut cnt, ahead) = disc(rho);
                if cnt < 3 || ahead < MARCH_MIN_AHEAD {
                    // Sparse stretch: a disc of twice the radius, taken only when its points
                    // lie along the line (lateral RMS under a third of its radius; points
                    // spread evenly over a disc have half its radius: background).
                    let wide = MARCH_SPARSE_GROWTH * rho;
                    let (s, s2, c, a) = disc(wide);
                    let along = c >= 3 && {
                        let mean = s / c as f64;
                        (s2 / c as f64 - mean * mean).max(0.0).sqrt() < wide / 3.0
                    };
                    if !along || a < MARCH_MIN_AHEAD {
                        break;
                    }
                    (sum, cnt) = (s, c);
                }
                let q = q0 + nrm * (sum / cnt as f64);
                let Some(t_new) = (q - p).normalized() else {
                    break;
                };
                t = (t + t_new).normalized().unwrap_or(t_new);
                path.push(q);
                p = q;
            }
            let Some(&last) = path.last() else { continue };
            // The march stops up to a disc radius before the end of the points: finish along
            // the tangent. Samples ending at distance `a` ahead are spread evenly over [0, a], so
            // twice the mean projection of the points ahead estimates `a` (noise along the curve
            // blurs both sides of the end alike).
            // With noise across the curve the march itself already runs into the blurred end,
            // so the step is taken only where at least 5 points lie close to the line (lateral
            // RMS under a fifth of the disc radius; fewer could be stray outliers).
            let (mut sum, mut lat2, mut k) = (0.0, 0.0, 0usize);
            index.for_each_near(last, rho, |x| {
                let d = x - last;
                let s = d.dot(t);
                if s > 0.0 {
                    sum += s;
                    lat2 += d.cross(t).powi(2);
                    k += 1;
                }
            });
            let clean = k >= 5 && (lat2 / k as f64).sqrt() < rho / 5.0;
            if clean {
                let tip = last + t * (2.0 * sum / k as f64).min(rho);
                if tip != last {
                    path.push(tip);
                }
            } else {
                // Noisy end: the march ran into the noise tail beyond the end, or stopped
                // short of a sparse end's last samples. The samples' likelihood is used where
                // no outliers are expected near the end.
                let model = match likely_background {
                    Some((b, _)) if quiet_ahead(b, rho, width) => EndModel::Quiet(width),
                    Some((b, bbox)) => EndModel::Among {
                        sigma: width,
                        background: b,
                        bbox,
                    },
                    _ => EndModel::Counts,
                };
                let likely = matches!(model, EndModel::Quiet(_));
                // With neither rule on (outliers near, trimming off) the march's end stands.
                if trim_noisy || model != EndModel::Counts {
                    let inward: Vec<Point> = order[cut..]
                        .iter()
                        .map(|&w| set.vertices[w as usize])
                        .collect();
                    let counted = noisy_end(&inward, &path, t, (rho, model), trim_noisy, index);
                    // How far past the march the samples' likelihood lets the end go.
                    let cap = match counted {
                        NoisyEnd::Back(cut_path) => {
                            path = cut_path;
                            report.ends_trimmed += 1;
                            None
                        }
                        NoisyEnd::Stays(ahead) => Some(ahead),
                        NoisyEnd::TooFew => Some(f64::INFINITY),
                    };
                    // Among outliers the farthest sample may be one: the end goes on along
                    // the tangent to where the likelihood puts it.
                    if let (EndModel::Among { .. }, Some(ahead)) = (model, cap) {
                        if ahead > 0.0 && ahead.is_finite() {
                            path.push(last + t * ahead);
                            report.ends_reached += 1;
                        }
                    }
                    if let Some(cap) = cap.filter(|_| likely) {
                        let tip = last_sample(index, last, t, rho, width, h);
                        if let Some(tip) = tip.filter(|_| cap > 0.0) {
                            path.push(last + (tip - last) * (cap / tip.dist(last)).min(1.0));
                            report.ends_reached += 1;
                        }
                    }
                }
            }
            let tip = *path.last().unwrap_or(&last);
            // Keep the end vertex (its id may be referenced), drop the vertices between it and
            // the cut, and place it on the tangent line.
            // The marched points become new vertices; the end vertex takes the tip.
            let keep: Vec<u32> = order[cut..].to_vec();
            set.vertices[v] = tip;
            let mut verts = vec![v as u32];
            for &q in path[..path.len() - 1].iter().rev() {
                set.vertices.push(q);
                verts.push(set.vertices.len() as u32 - 1);
            }
            verts.extend(keep);
            if which == 1 {
                verts.reverse();
            }
            set.curves[ci].verts = verts;
            report.ends_extended += 1;
        }
    }
}

/// Where a noisy open end really ends, by balancing counts: the samples of a curve that stops
/// at `e` are (along the curve) a uniform density `λ` up to `e`, blurred by symmetric noise.
/// Blurring moves as many samples outwards across any point well inside the end as inwards,
/// so the number `N` of samples beyond a reference `q0` a few noise widths inside is
/// `λ·(e − q0)` whatever the noise: `e = q0 + N/λ`. The march instead stops where fewer than
/// two samples lie ahead, deep in the noise tail (on a 2 %-noise sine about one noise width
/// past the end).
///
/// `inward` are the curve's vertices from the cut inwards, `path` the marched points from
/// the cut outwards (last = the march's end), `t` the outward tangent there and `rho` the
/// march's disc radius. Positions are arc lengths along the polyline inward → path →
/// straight on along `t`; a sample counts when it lies within `rho` of it. `λ` is measured
/// over `[q0 − 3ρ, q0)` with `q0` = the march's end − 2ρ.
///
/// The end only moves back, by the estimate plus one standard error of the counts: with a
/// few dozen samples per window the estimate scatters by about half a march radius, and on
/// sparse samples a fluctuation cut a 1 %-noise T's stroke short (0.0072 → 0.0123 of the
/// diagonal with the bare estimate, 0.0084 with the standard error). This estimate never
/// extends the end: allowed to go past the march it ran beyond the sparse end of a
/// non-uniformly sampled spiral (0.0079 → 0.0219; the straight line past the inner end
/// reaches the next turn).
///
/// With `sigma` given (no outliers expected near the end) the samples' likelihood
/// ([`likely_end`]) decides instead, with the width the points inside the end show across
/// the curve ([`truncated_sigma`] of their offsets within `max(ρ, 3σ)`, at least
/// [`END_MIN_INTERIOR`] of them; else `sigma`): the end moves back to its estimate, not past
/// the cut; where it lies past the march, the end stays and the estimate caps the step to
/// the last sample. The counts remain where the likelihood has too few samples, and among
/// outliers.
///
/// Returns the marched points up to the estimated end, then the end itself
/// ([`NoisyEnd::Back`], only with `trim`); where the end stays, the distance past the
/// march's end at which the samples' likelihood puts it ([`NoisyEnd::Stays`]: it caps
/// [`last_sample`]); [`NoisyEnd::TooFew`] when too few samples measure it. `rho` is the
/// march's disc radius, `sigma` the noise width.
fn noisy_end(
    inward: &[Point],
    path: &[Point],
    t: Point,
    (rho, model): (f64, EndModel),
    trim: bool,
    index: &PointIndex,
) -> NoisyEnd {
    let (sigma, background, bbox) = match model {
        EndModel::Counts => (None, None, None),
        EndModel::Quiet(s) => (Some(s), None, None),
        EndModel::Among {
            sigma,
            background,
            bbox,
        } => (Some(sigma), Some(background), bbox),
    };
    let Some(&last) = path.last() else {
        return NoisyEnd::TooFew;
    };
    // The polyline, outwards, from 4ρ of arc inside the march's end to 4ρ beyond it.
    let mut line: Vec<Point> = Vec::new();
    let Some(&cut) = inward.first() else {
        return NoisyEnd::TooFew;
    };
    let mut back = cut.dist(path[0]);
    let mut prev = cut;
    for w in path.windows(2) {
        back += w[0].dist(w[1]);
    }
    let mut inner: Vec<Point> = Vec::new();
    for &q in inward.iter().skip(1) {
        if back >= (2.0 + END_WINDOW_RHOS) * rho {
            break;
        }
        back += q.dist(prev);
        inner.push(q);
        prev = q;
    }
    line.extend(inner.iter().rev());
    line.push(cut);
    line.extend_from_slice(path);
    line.push(last + t * (4.0 * rho));
    let arc = arc_lengths(&line, false);
    let at_last = arc[line.len() - 2];
    // The polyline the samples are projected on: `line` with the reversals of its vertices
    // before the cut taken out (a vertex where the curve turns back by over 90°). Before the
    // polish the curve can zig-zag over its last vertices, and arc lengths along a zig-zag
    // stretch the samples' positions: on a dense 1 %-noise crossing an end came out a noise
    // width long (0.0078 → 0.0098 with the likelihood's ends; 0.0043 without the zig-zag).
    let (pl, parc, p_at_last) = {
        let mut kept: Vec<Point> = Vec::with_capacity(line.len());
        for &v in &line[..=inner.len()] {
            while kept.len() >= 2 {
                let (top, below) = (kept[kept.len() - 1], kept[kept.len() - 2]);
                if (v - top).dot(top - below) < 0.0 {
                    kept.pop();
                } else {
                    break;
                }
            }
            kept.push(v);
        }
        kept.extend_from_slice(&line[inner.len() + 1..]);
        let parc = arc_lengths(&kept, false);
        let p_at_last = parc[kept.len() - 2];
        (kept, parc, p_at_last)
    };
    let q0 = -2.0 * rho;
    let (mut interior, mut beyond) = (0usize, 0usize);
    let mut lateral = (0.0, 0usize);
    let lat_reach = rho.max(3.0 * sigma.unwrap_or(0.0));
    // The window's positions, for the likelihood's estimate.
    let q_ref = (q0 - END_WINDOW_RHOS * rho).max(parc[0] - p_at_last);
    let mut window: Vec<f64> = Vec::new();
    // Among outliers, each window sample's expected background intensity along the curve:
    // the background density times the length of the band's cross-section at its foot that
    // lies in indexed cells and inside the outliers' box (outliers elsewhere were dropped
    // with their segments, or there are none).
    let mut window_background: Vec<f64> = Vec::new();
    let reach = arc[line.len() - 1] - arc[0];
    // On dense data every `stride`-th point is enough: both counts shrink alike, and the
    // standard error below is computed from the counts actually made.
    let stride = (index.moments_near(last, reach).count / END_MAX_POINTS).max(1);
    let thinned_background = background.map(|b| b.max(0.0) / stride as f64);
    index.for_each_near_thinned(last, reach, stride, |x| {
        let mut best = (f64::INFINITY, 0.0, Point::ZERO, Point::ZERO);
        for k in 1..pl.len() {
            let (a, b) = (pl[k - 1], pl[k]);
            let c = x.closest_on_segment(a, b);
            let d2 = x.dist2(c);
            if d2 < best.0 {
                best = (d2, parc[k - 1] + a.dist(c) - p_at_last, c, b - a);
            }
        }
        let q = best.1;
        if best.0 <= lat_reach * lat_reach
            && q < q0
            && q >= q0 - END_WINDOW_RHOS * rho
            && q > parc[0] - p_at_last
        {
            lateral.0 += best.0;
            lateral.1 += 1;
        }
        if best.0 > rho * rho {
            return;
        }
        // Only as far ahead as `last_sample` looks: beyond, the straight line may reach
        // another stretch of the curves (a spiral's next turn ahead of its inner end).
        if q > q_ref && q <= MARCH_SPARSE_GROWTH * rho {
            window.push(q);
            if let Some(b) = thinned_background {
                let across = best.3.normalized().map_or(2.0 * rho, |dir| {
                    covered(index, bbox, best.2, dir.perp(), rho)
                });
                window_background.push(b * across);
            }
        }
        if q >= q0 {
            beyond += 1;
        } else if q >= q0 - END_WINDOW_RHOS * rho && q > parc[0] - p_at_last {
            interior += 1;
        }
    });
    // The likelihood's width: the points' own spread across the curve inside the end (the
    // global `σ̂` of Stage 9b reads a disc of an inscribed radius, which cuts its tails off:
    // 0.6–0.85 of the drawn noise on 2 %-noise sines and crosses), where enough points tell it.
    // Among outliers the background's expected share of those offsets is taken out first
    // (spread evenly across the indexed part of the band).
    let lateral = match thinned_background {
        Some(b) => {
            let (lo, hi) = ((q0 - END_WINDOW_RHOS * rho).max(parc[0] - p_at_last), q0);
            let steps = 12;
            let dq = (hi - lo).max(0.0) / steps as f64;
            let expected: f64 = (0..steps)
                .filter_map(|k| {
                    let s = lo + (k as f64 + 0.5) * dq + p_at_last;
                    let e = parc.partition_point(|&c| c <= s).clamp(1, parc.len() - 1);
                    let dir = (pl[e] - pl[e - 1]).normalized()?;
                    let foot = pl[e - 1] + dir * (s - parc[e - 1]);
                    Some(b * covered(index, bbox, foot, dir.perp(), lat_reach) * dq)
                })
                .sum();
            (
                lateral.0 - expected * lat_reach * lat_reach / 3.0,
                (lateral.1 as f64 - expected).max(0.0) as usize,
            )
        }
        None => lateral,
    };
    let sigma = sigma.map(|s| {
        truncated_sigma(lateral.0 / lateral.1.max(1) as f64, lat_reach)
            .filter(|_| lateral.1 >= END_MIN_INTERIOR)
            .unwrap_or(s)
    });
    let span = (q_ref, MARCH_SPARSE_GROWTH * rho);
    let likely = sigma.and_then(|s| {
        if thinned_background.is_some() {
            likely_end_among(&window, &window_background, span, s)
        } else {
            likely_end(&mut window, span, s)
        }
    });
    let stays = || likely.map_or(NoisyEnd::TooFew, NoisyEnd::Stays);
    if let Some(e) = likely {
        // The likelihood places the end: back to it (never past the cut), or on to it.
        if !trim || e >= 0.0 {
            return stays();
        }
        return cut_back(
            &line,
            inner.len(),
            &arc,
            at_last,
            e.max(arc[inner.len()] - at_last),
        );
    }
    if !trim || interior < END_MIN_INTERIOR {
        return stays();
    }
    let lambda = interior as f64 / (END_WINDOW_RHOS * rho);
    // The end is moved back only by what the counts establish: the estimate plus one
    // standard error (Poisson counts in both windows), never past the march's end.
    let ahead = beyond as f64 / lambda;
    let stderr = ahead * (1.0 / beyond.max(1) as f64 + 1.0 / interior as f64).sqrt();
    let e = (q0 + ahead + stderr).clamp(arc[inner.len()] - at_last, 0.0);
    if e >= 0.0 {
        return stays();
    }
    cut_back(&line, inner.len(), &arc, at_last, e)
}

/// The marched points of `line` (after its `inner` vertices and the cut) before position `e`
/// (arc length relative to the march's end `at_last`, negative), then the point at `e`.
fn cut_back(line: &[Point], inner: usize, arc: &[f64], at_last: f64, e: f64) -> NoisyEnd {
    let mut out: Vec<Point> = Vec::new();
    for (k, &q) in line.iter().enumerate().skip(inner + 1) {
        let qa = arc[k] - at_last;
        if qa >= e {
            let (a, la) = (line[k - 1], arc[k - 1] - at_last);
            let f = if qa > la { (e - la) / (qa - la) } else { 0.0 };
            out.push(a + (q - a) * f);
            return NoisyEnd::Back(out);
        }
        out.push(q);
    }
    NoisyEnd::Back(out)
}

/// The maximum-likelihood end of a curve from its samples' positions `qs` along it in the
/// window `(q_ref, q_hi]` (from a few noise widths inside the end to past it): the samples
/// are a uniform density `λ` along the curve up to the end `e`, blurred by Gaussian noise of
/// width `sigma`, so along the curve they are a Poisson process of intensity
/// `λ·Φ((e − q)/σ)`. With `λ` profiled out, the log-likelihood is
/// `n·ln(n / I(e)) − n + Σ ln Φ((e − qᵢ)/σ)`, `I(e) = ∫_{q_ref}^{q_hi} Φ((e − q)/σ) dq
/// = σ·(ψ((e − q_ref)/σ) − ψ((e − q_hi)/σ))`, `ψ(z) = zΦ(z) + φ(z)`. Where the samples are
/// dense against the noise it balances their count like [`noisy_end`]'s estimate, without
/// its standard error's margin; where they are sparse it puts the end near the last of them,
/// and a lone point in the noise tail beyond a dense end moves it little. Simulated (regular
/// samples of random phase, 400 draws each), its bias is at most 0.02 noise widths from 4
/// samples per width up and 0.16 at one, its RMS error 0.43 widths at 4 per width, 0.20 at 16.
/// Searched on a grid of `σ/8` (coarser where that would take over 4096 steps) from the
/// median sample to 3σ past the last; `None` with fewer than [`END_MIN_SAMPLES`] samples.
/// (Written by hand: a one-parameter search.)
fn likely_end(qs: &mut [f64], (q_ref, q_hi): (f64, f64), sigma: f64) -> Option<f64> {
    if qs.len() < END_MIN_SAMPLES || !(sigma > 0.0) {
        return None;
    }
    qs.sort_unstable_by(f64::total_cmp);
    let n = qs.len() as f64;
    let (cdf, psi) = (normal_cdf, normal_psi);
    let loglik = |e: f64| {
        // I(e): the integral of Φ((e − q)/σ) over the window.
        let integral = sigma * (psi((e - q_ref) / sigma) - psi((e - q_hi) / sigma));
        if !(integral > 0.0) {
            return f64::NEG_INFINITY;
        }
        // Samples more than 6σ inside the end add ln Φ(6) ≈ −1e-9 each: left out.
        let near = qs.partition_point(|&q| q < e - 6.0 * sigma);
        let tail: f64 = qs[near..].iter().map(|&q| cdf((e - q) / sigma).ln()).sum();
        n * (n / integral).ln() - n + tail
    };
    let (lo, hi) = (qs[qs.len() / 2], qs[qs.len() - 1] + 3.0 * sigma);
    // At most 4096 steps: a tiny width (clean samples) searches the whole range coarser.
    let step = (sigma / 8.0).max((hi - lo) / 4096.0);
    let steps = ((hi - lo) / step).ceil().min(4096.0) as usize;
    (0..=steps)
        .map(|k| lo + k as f64 * step)
        .map(|e| (e, loglik(e)))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(e, _)| e)
}

/// The standard normal distribution function `Φ(z)` (below −30 taken as at −30).
fn normal_cdf(z: f64) -> f64 {
    0.5 * libm::erfc(-z.max(-30.0) / std::f64::consts::SQRT_2)
}

/// `ψ(z) = z·Φ(z) + φ(z)`, the integral of `Φ` up to `z`.
fn normal_psi(z: f64) -> f64 {
    z * normal_cdf(z) + (-0.5 * z * z).exp() / (2.0 * std::f64::consts::PI).sqrt()
}

/// The maximum-likelihood end among outliers: like [`likely_end`], with a background term.
/// The samples at positions `qs` (in the window `(q_ref, q_hi]`) are a Poisson process of
/// intensity `λ·Φ((e − q)/σ) + βᵢ` along the curve, `βᵢ` (`background`, one per sample) the
/// background's intensity at the sample's position (its density times the indexed length of
/// the band's cross-section there). The background's integral does not depend on `e` or `λ`,
/// so the log-likelihood is `Σ ln(λΦᵢ + βᵢ) − λ·I(e)`; `λ` is profiled out by bisection (the
/// score `Σ Φᵢ/(λΦᵢ + βᵢ) − I(e)` falls monotonically and changes sign in `[0, n/I(e)]`).
/// Searched on a grid of `σ/8` (at most 512 steps) over the window. The end moves from the
/// march's end (position 0) only by what the samples establish: of the positions whose
/// log-likelihood is within [`END_LIKELIHOOD_MARGIN`] of the best, the nearest to 0, and 0
/// itself where it is among them (see that constant). `None` with fewer than
/// [`END_MIN_SAMPLES`] samples. (Written by hand: a two-parameter search.)
fn likely_end_among(
    qs: &[f64],
    background: &[f64],
    (q_ref, q_hi): (f64, f64),
    sigma: f64,
) -> Option<f64> {
    if qs.len() < END_MIN_SAMPLES || qs.len() != background.len() || !(sigma > 0.0) {
        return None;
    }
    let n = qs.len() as f64;
    let (cdf, psi) = (normal_cdf, normal_psi);
    let mut phi = vec![0.0; qs.len()];
    let loglik = |e: f64, phi: &mut [f64]| {
        let integral = sigma * (psi((e - q_ref) / sigma) - psi((e - q_hi) / sigma));
        if !(integral > 0.0) {
            return f64::NEG_INFINITY;
        }
        for (f, &q) in phi.iter_mut().zip(qs.iter()) {
            *f = cdf((e - q) / sigma);
        }
        let score = |lambda: f64| -> f64 {
            phi.iter()
                .zip(background)
                .map(|(&f, &b)| if f > 0.0 { f / (lambda * f + b) } else { 0.0 })
                .sum::<f64>()
                - integral
        };
        let (mut lo, mut hi) = (0.0, n / integral);
        if score(hi * 1e-9) > 0.0 {
            for _ in 0..50 {
                let mid = 0.5 * (lo + hi);
                if score(mid) > 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
        } else {
            hi = 0.0;
        }
        let lambda = 0.5 * (lo + hi);
        let mut sum = -lambda * integral;
        for (&f, &b) in phi.iter().zip(background) {
            let mu = lambda * f + b;
            if !(mu > 0.0) {
                return f64::NEG_INFINITY;
            }
            sum += mu.ln();
        }
        sum
    };
    let step = (sigma / 8.0).max((q_hi - q_ref) / 512.0);
    let steps = ((q_hi - q_ref) / step).ceil().min(512.0) as usize;
    let curve: Vec<(f64, f64)> = (0..=steps)
        .map(|k| q_ref + k as f64 * step)
        .map(|e| (e, loglik(e, &mut phi)))
        .filter(|(_, l)| l.is_finite())
        .collect();
    let best = curve.iter().map(|c| c.1).fold(f64::NEG_INFINITY, f64::max);
    let at0 = loglik(0.0, &mut phi);
    if at0.is_finite() && at0 >= best - END_LIKELIHOOD_MARGIN {
        return Some(0.0);
    }
    curve
        .iter()
        .filter(|c| c.1 >= best - END_LIKELIHOOD_MARGIN)
        .min_by(|a, b| a.0.abs().total_cmp(&b.0.abs()))
        .map(|c| c.0)
}

/// The length of the cross-section `foot + u·nrm`, `u` in `[−half, half]` (`nrm` a unit
/// normal), that lies in cells the index holds points of, from 16 evenly spaced samples.
fn covered(index: &PointIndex, bbox: Option<BBox>, foot: Point, nrm: Point, half: f64) -> f64 {
    const SAMPLES: usize = 16;
    let du = 2.0 * half / SAMPLES as f64;
    let inside = (0..SAMPLES)
        .map(|k| foot + nrm * (-half + (k as f64 + 0.5) * du))
        .filter(|&q| index.covers(q) && bbox.is_none_or(|b| b.contains(q)))
        .count();
    inside as f64 * du
}

/// How the samples at a noisy end are read ([`noisy_end`]).
#[derive(Clone, Copy, Debug, PartialEq)]
enum EndModel {
    /// By their counts only.
    Counts,
    /// No outliers expected near the end: by their likelihood ([`likely_end`]), with this
    /// noise width where the points do not tell it.
    Quiet(f64),
    /// Among outliers: by their likelihood with a background term of `background` points
    /// per unit area in the indexed cells ([`likely_end_among`]).
    Among {
        /// The noise width where the points do not tell it.
        sigma: f64,
        /// The background's density, points per unit area.
        background: f64,
        /// The background's box, where known ([`crate::stages::components::background_box`]).
        bbox: Option<BBox>,
    },
}

/// The width `σ` of a Gaussian whose mean square within `±rho` (truncated there) is `m2`:
/// `E[x² | |x| < ρ] = σ²·(1 − 2aφ(a)/(2Φ(a) − 1))`, `a = ρ/σ`, increasing in `σ` towards
/// `ρ²/3`; `None` where `m2` is within 5 % of that limit (the window is too narrow to tell the
/// width). Solved by bisection (written by hand: one monotone equation).
fn truncated_sigma(m2: f64, rho: f64) -> Option<f64> {
    if !(m2 > 0.0) || !(rho > 0.0) || m2 >= 0.95 * rho * rho / 3.0 {
        return None;
    }
    let msq = |sigma: f64| {
        let a = rho / sigma;
        let mass = libm::erf(a / std::f64::consts::SQRT_2);
        let pdf = (-0.5 * a * a).exp() / (2.0 * std::f64::consts::PI).sqrt();
        sigma * sigma * (1.0 - 2.0 * a * pdf / mass)
    };
    let (mut lo, mut hi) = (m2.sqrt(), 20.0 * rho);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if msq(mid) < m2 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(0.5 * (lo + hi))
}

/// Fewest samples along a noisy end for [`likely_end`].
const END_MIN_SAMPLES: usize = 5;

/// How far below its maximum (nats) the log-likelihood of an end among outliers may fall at
/// the position [`likely_end_among`] returns: ½, one standard error's interval, as the
/// counts' rule ([`noisy_end`]) moves an end only by what the counts establish beyond one
/// standard error. Taken at the maximum itself (margin 0), a sparse side among 130 %
/// outliers (a non-uniformly sampled rectangle, its sparse side's curve samples as dense as
/// the background's in the band) was cut short by half its length, and the corner joining
/// it tilted the side (0.0080 → 0.0292 of the diagonal; with ½, 0.0080). With 2 the gains
/// on the sine and Hershey X draws were gone.
const END_LIKELIHOOD_MARGIN: f64 = 0.5;

/// What the counts of [`noisy_end`] say about a noisy end.
enum NoisyEnd {
    /// The end moves back: the marched points up to the estimated end, then the end.
    Back(Vec<Point>),
    /// The end stays where the march stopped; the likelihood's estimate ([`likely_end`])
    /// lies this far past it (negative: before it, where the counts' standard error kept it).
    Stays(f64),
    /// Too few samples inside the end to measure their density.
    TooFew,
}

/// The last sample ahead of a noisy end that the march stopped short of (and the counts did
/// not move back), or `None`: the farthest of the points ahead of `last` along `t`, within
/// [`TIP_BAND_WIDTHS`] noise widths (`width`) of the line and the march's wide disc
/// (`MARCH_SPARSE_GROWTH · rho`), reached from `last` through gaps of at most a cell `h`.
///
/// The march stops where fewer than [`MARCH_MIN_AHEAD`] points lie ahead of its *next* step
/// (half a cell on), so it ends at least half a cell before the last sample, and on a sparse
/// end, whose samples are a good part of a cell apart, one or two samples before it: the
/// sparse ends of a non-uniformly sampled 1 %-noise spiral (4 samples in the last 0.04 of
/// arc) came out 1.5 cells short, 0.03 of the diagonal. The caller caps the step at the
/// samples' likelihood ([`likely_end`]): the farthest point beyond a dense end is a noise
/// tail's (bare, this rule put a spiral's dense end 2 noise widths out, 0.0072 → 0.0229, and
/// cut 1 %-noise T strokes long, 0.0067 → 0.0131). Nor is an end among outliers reached for:
/// where the background's expected count in the band ahead exceeds [`TIP_MAX_BACKGROUND`],
/// the farthest point there may be an outlier.
fn last_sample(
    index: &PointIndex,
    last: Point,
    t: Point,
    rho: f64,
    width: f64,
    h: f64,
) -> Option<Point> {
    let reach = MARCH_SPARSE_GROWTH * rho;
    let band = TIP_BAND_WIDTHS * width;
    let mut ahead: Vec<f64> = Vec::new();
    index.for_each_near(last, reach, |x| {
        let d = x - last;
        let s = d.dot(t);
        if s > 0.0 && d.cross(t).abs() <= band {
            ahead.push(s);
        }
    });
    ahead.sort_unstable_by(f64::total_cmp);
    let mut end = 0.0;
    for s in ahead {
        if s - end > h {
            break;
        }
        end = s;
    }
    (end > 0.0).then(|| last + t * end)
}

/// Whether the background (points per unit area) is expected to put fewer than
/// [`TIP_MAX_BACKGROUND`] points into the band [`last_sample`] reads ahead of an end: only
/// then are the end's samples read by their likelihood ([`likely_end`], which has no
/// background term) and the farthest of them taken for the curve's.
fn quiet_ahead(background: f64, rho: f64, width: f64) -> bool {
    let (reach, band) = (MARCH_SPARSE_GROWTH * rho, TIP_BAND_WIDTHS * width);
    background.max(0.0) * reach * 2.0 * band <= TIP_MAX_BACKGROUND
}

/// Half-width of the band ahead of a noisy end that [`last_sample`] reads, in noise widths.
const TIP_BAND_WIDTHS: f64 = 2.0;
/// Largest expected count of background points in that band for [`last_sample`] to run.
const TIP_MAX_BACKGROUND: f64 = 0.1;

/// Length of the window that measures the density inside a noisy end, in march radii.
const END_WINDOW_RHOS: f64 = 3.0;
/// At most about this many points of the disc around a noisy end are projected on the curve.
const END_MAX_POINTS: usize = 4000;
/// Fewest samples in that window for the estimate to be used.
const END_MIN_INTERIOR: usize = 20;

#[allow(clippy::too_many_arguments)]
fn restore(
    pos: &mut [Point],
    verts: &[u32],
    closed: bool,
    radius: &[f64],
    inc: &[u32],
    index: &PointIndex,
    h: f64,
    noise: Option<f64>,
    p: &CornerParams,
    refine_near: Option<&[Point]>,
    report: &mut CornerReport,
) -> (Vec<u32>, Vec<Point>) {
    let n = verts.len();
    if n < 8 {
        return (verts.to_vec(), Vec::new());
    }
    let at = |k: isize| -> usize {
        if closed {
            k.rem_euclid(n as isize) as usize
        } else {
            k.clamp(0, n as isize - 1) as usize
        }
    };
    // Cumulative arc length (closed: of the unrolled sequence).
    let mut s = vec![0.0; n + 1];
    for k in 0..n {
        let next = if k + 1 < n {
            verts[k + 1]
        } else if closed {
            verts[0]
        } else {
            verts[k]
        };
        s[k + 1] = s[k] + pos[verts[k] as usize].dist(pos[next as usize]);
    }
    let total = s[n];
    // Arc distance from k to k + o (o may be negative), following the curve.
    let arc = |k: usize, o: isize| -> f64 {
        let j = k as isize + o;
        if closed {
            let jj = j.rem_euclid(n as isize) as usize;
            let d = s[jj] - s[k]
                + if j >= n as isize {
                    total
                } else if j < 0 {
                    -total
                } else {
                    0.0
                };
            d.abs()
        } else {
            let jj = j.clamp(0, n as isize - 1) as usize;
            (s[jj] - s[k]).abs()
        }
    };
    let min_cos = p.min_angle_deg.to_radians().cos();
    // Candidates at every vertex (read-only, in parallel; collected in order).
    let candidate = |k: usize| -> Option<(f64, Candidate)> {
        let v = verts[k] as usize;
        if inc[v] >= 3 {
            return None;
        }
        let (eps, len) = window(h, radius.get(v).copied().unwrap_or(h));
        if !closed && (s[k] < len || total - s[k] < len) {
            return None;
        }
        if closed && total < 4.0 * len {
            return None;
        }
        // Oriented total-least-squares lines of the arms over the arc window [lo, hi] each side.
        let arms = |lo: f64, hi: f64| -> Option<((Point, Point), (Point, Point))> {
            let side = |sign: isize| {
                let mut pts = Vec::new();
                let mut o = 1isize;
                while (o as usize) < n {
                    let j = k as isize + sign * o;
                    if !closed && (j < 0 || j >= n as isize) {
                        break;
                    }
                    let d = arc(k, sign * o);
                    if d > hi {
                        break;
                    }
                    if d >= lo {
                        pts.push(pos[verts[at(j)] as usize]);
                    }
                    o += 1;
                }
                pts
            };
            let (before, after) = (side(-1), side(1));
            if before.len() < 3 || after.len() < 3 {
                return None;
            }
            let (la, lb) = (fit_line(&before)?, fit_line(&after)?);
            // Orient both directions along the curve.
            let da = if (before[0] - before[before.len() - 1]).dot(la.1) > 0.0 {
                la.1
            } else {
                -la.1
            };
            let db = if (after[after.len() - 1] - after[0]).dot(lb.1) > 0.0 {
                lb.1
            } else {
                -lb.1
            };
            Some(((la.0, da), (lb.0, db)))
        };
        let (la, lb) = arms(eps, len)?;
        let cos = la.1.dot(lb.1);
        if cos > min_cos {
            return None;
        }
        let x = line_intersection(la.0, la.1, lb.0, lb.1)?;
        if x.dist(pos[v]) > 2.0 * eps {
            return None;
        }
        // Scale test: the angle between the arms measured further out, over [len, 2·len − eps],
        // stays the same at a corner (straight arms) and grows on a smooth bend (by the ratio of
        // the windows' mid-arcs, (3·len − eps)/(len + eps) ≈ 1.8 on a circular arc). Where that
        // window runs past an open end the test cannot be made, and the candidate is rejected
        // in `test` (after it has suppressed the weaker ones around it; module doc).
        if let Some((la2, lb2)) = arms(len, 2.0 * len - eps) {
            let a1 = cos.clamp(-1.0, 1.0).acos();
            let a2 = la2.1.dot(lb2.1).clamp(-1.0, 1.0).acos();
            if a2 > SCALE_GROWTH * a1 + SCALE_SLACK_DEG.to_radians() {
                return None;
            }
        }
        Some((cos.clamp(-1.0, 1.0).acos(), (x, eps, len, la.0, lb.0)))
    };
    // A refining pass looks again only at the corners restored before: candidates within their
    // `ε` of a restored apex.
    let near_apex = |k: usize| -> bool {
        refine_near.is_none_or(|apexes| {
            let v = verts[k] as usize;
            let (eps, _) = window(h, radius.get(v).copied().unwrap_or(h));
            apexes.iter().any(|a| a.dist(pos[v]) <= eps)
        })
    };
    let found: Vec<Option<(f64, Candidate)>> = (0..n)
        .into_par_iter()
        .with_min_len(PAR_MIN_LEN)
        .map(|k| if near_apex(k) { candidate(k) } else { None })
        .collect();
    let angle: Vec<f64> = found.iter().map(|c| c.map_or(0.0, |c| c.0)).collect();
    let cand: Vec<Option<Candidate>> = found.iter().map(|c| c.map(|c| c.1)).collect();
    // Local maxima of the angle within ±eps, each tested against the points (read-only, in
    // parallel; collected in order). None: not a local maximum; Some(None): rejected.
    // Model test on the input points near a corner at vertex k with apex x (see `passes`
    // below); `None` when the curve is too short for the window.
    let model_test = |k: usize, x: Point, eps: f64, len: f64, arm_a: Point, arm_b: Point| -> bool {
        // Model test on the input points near the corner: the local curve over ±len, in order.
        let reach = |sign: isize| {
            let mut o = 0isize;
            while ((o + 1) as usize) < n && arc(k, sign * (o + 1)) <= len {
                o += 1;
            }
            o
        };
        let (back, fwd) = (reach(-1), reach(1));
        if closed && back + fwd + 1 > n as isize {
            return false;
        }
        let ordered: Vec<Point> = (-back..=fwd)
            .map(|o| pos[verts[at(k as isize + o)] as usize])
            .collect();
        let first = ordered[0];
        let last = ordered[ordered.len() - 1];
        let passes = |x: Point, arm_a: Point, arm_b: Point| -> bool {
            let corner_model = [first, x, last];
            // Squared distances are capped at eps²: points of other parts of the shape that fall
            // in the disc (the far side of a narrow bar) are far from both models and must not
            // decide between them.
            // The points compared are those near the corner region, within eps of the midpoint of
            // the apex and the vertex: there the two models differ; along the arms they agree and
            // only add noise to both sums.
            let cap = eps * eps;
            let centre = x.mid(pos[verts[k] as usize]);
            // Only the curve's edges within 2·eps of the centre can come within the cap of a point
            // of the disc (radius eps): the others would be capped anyway.
            let near: Vec<(Point, Point)> = ordered
                .windows(2)
                .map(|w| (w[0], w[1]))
                .filter(|&(a, b)| centre.dist2_to_segment(a, b) <= 4.0 * cap)
                .collect();
            let (mut e_curve, mut e_corner, mut m) = (0.0, 0.0, 0usize);
            // Per grid cell, only the edges that can be nearest to one of the cell's points, and
            // within the cap, are measured (the same capped sums, in the same order, as over all
            // of `near`). An edge is skipped when the gap between its bounding box and the box of
            // the cell's points exceeds, by a slack far above rounding, either `eps` (then every
            // point of the cell is at least `cap` from it, which neither the capped sums nor the
            // `< cap` test can see) or the distance within which every point of the cell has some
            // edge (from the box's centre to the nearest edge plus half the box's diagonal; then
            // it is nowhere the nearest). Measured on the 4M-point glyph (one thread): discs of
            // ~45 cells radius, ~1.8M points tested against ~170 edges each, 80 % of the corner
            // stage; with the filter (and the contiguous points of `PointIndex`) the stage took
            // 0.33 s against 4.9 s before, in one run.
            let mut cell_edges: Vec<(Point, Point)> = Vec::with_capacity(near.len());
            index.for_each_cell_near(centre, eps, |cell| {
                let mid = cell.lo.mid(cell.hi);
                let half_diag = 0.5 * cell.lo.dist(cell.hi);
                let nearest = near
                    .iter()
                    .map(|&(a, b)| mid.dist2_to_segment(a, b))
                    .fold(f64::INFINITY, f64::min)
                    .sqrt()
                    + half_diag;
                let reach = eps.min(nearest) * (1.0 + CELL_EDGE_SLACK) + CELL_EDGE_SLACK_ABS;
                let reach2 = reach * reach;
                cell_edges.clear();
                cell_edges.extend(
                    near.iter()
                        .copied()
                        .filter(|&(a, b)| box_gap2(cell.lo, cell.hi, a, b) <= reach2),
                );
                for q in cell.points() {
                    let (a, b) = (
                        dist2_segments(q, &cell_edges),
                        dist2_polyline(q, &corner_model),
                    );
                    if a < cap || b < cap {
                        e_curve += a.min(cap);
                        e_corner += b.min(cap);
                        m += 1;
                    }
                }
            });
            // The apex must lie on the data: a disc around it holds about as many input points as
            // discs on the arms (both cover about two radii of curve), not just a noise tail. Two
            // corners closer than the arm window (the end of a narrow bar) make the fitted arms
            // meet far outside the points.
            let rms = (e_curve.min(e_corner) / m.max(1) as f64).sqrt();
            let rho = (APEX_REACH_CELLS * h).max(2.0 * rms);
            let count = |q: Point| index.moments_near(q, rho).count as f64;
            let (cx, ca, cb) = (count(x), count(arm_a), count(arm_b));
            let near_apex = cx >= APEX_DENSITY * 0.5 * (ca + cb);
            !(m < 5 || e_corner >= MODEL_GAIN * e_curve || !near_apex)
        };
        passes(x, arm_a, arm_b)
    };
    let test = |k: usize| -> Option<Option<Accepted>> {
        let (x, eps, len, arm_a, arm_b) = cand[k]?;
        let passes =
            |x: Point, arm_a: Point, arm_b: Point| model_test(k, x, eps, len, arm_a, arm_b);
        let mut is_max = true;
        let mut o = 1isize;
        while (o as usize) < n && arc(k, o) <= eps {
            for kk in [at(k as isize + o), at(k as isize - o)] {
                if angle[kk] > angle[k] || (angle[kk] == angle[k] && kk < k) {
                    is_max = false;
                }
            }
            o += 1;
        }
        if !is_max {
            return None;
        }
        // The scale test's outer window runs past an open end: it could not be made.
        if !closed && (s[k] < 2.0 * len - eps || total - s[k] < 2.0 * len - eps) {
            return Some(None);
        }
        if passes(x, arm_a, arm_b) {
            // Accepted, but with its apex off the points: the refitted corner, unless its
            // counts refute its apex (it replaces a corner kept anyway, see `apex_on_points`).
            if p.refit_arms && !apex_on_points(index, x, arm_a, arm_b, noise, h, false) {
                if let Some(r) = refitted_corner(index, x, arm_a, arm_b, len, eps, noise, h, true) {
                    if passes(r.0, r.1, r.2) {
                        return Some(Some((k, r.0, r.1, r.2, eps, len)));
                    }
                }
            }
            return Some(Some((k, x, arm_a, arm_b, eps, len)));
        }
        // Rejected with the arms of the curve's vertices: try arms refitted to the points.
        if p.refit_arms {
            if let Some(r) = refitted_corner(index, x, arm_a, arm_b, len, eps, noise, h, false) {
                if passes(r.0, r.1, r.2) {
                    return Some(Some((k, r.0, r.1, r.2, eps, len)));
                }
            }
        }
        Some(None)
    };
    let tested: Vec<Option<Option<Accepted>>> = (0..n)
        .into_par_iter()
        .with_min_len(PAR_MIN_LEN)
        .map(test)
        .collect();
    // Acute corners re-placed by the two-ray model fitted to the points (module doc, "Acute
    // corners"), in the first pass only: kept where the apex moves at most `eps`, lies on the
    // points, the arms end there and the model test still passes. The flag marks a moved
    // apex.
    let band = ARM_BAND_SIGMAS * noise.unwrap_or(0.0).max(0.5 * h);
    let place = |a: Accepted| -> (Accepted, bool) {
        let (k, x, arm_a, arm_b, eps, len) = a;
        let acute = match ((arm_a - x).normalized(), (arm_b - x).normalized()) {
            (Some(u), Some(w)) => u.dot(w) > 0.0,
            _ => false,
        };
        if !p.ray_apex || !acute || refine_near.is_some() {
            return (a, false);
        }
        match fit_rays(index, x, arm_a, arm_b, len, band) {
            Some((y, ca, cb, da, db))
                if y.dist(x) <= eps
                    && apex_on_points(index, y, ca, cb, noise, h, false)
                    && ends_at_apex(index, y, da, db, band)
                    && model_test(k, y, eps, len, ca, cb) =>
            {
                ((k, y, ca, cb, eps, len), true)
            }
            _ => (a, false),
        }
    };
    let tested: Vec<Option<Option<(Accepted, bool)>>> = tested
        .into_par_iter()
        .with_min_len(PAR_MIN_LEN)
        .map(|t| t.map(|a| a.map(place)))
        .collect();
    let mut remove = vec![false; n];
    // An accepted corner at vertex k replaces the vertices within `eps` of it.
    let mark_removed = |remove: &mut [bool], k: usize, eps: f64| {
        let mut o = 1isize;
        while (o as usize) < n && arc(k, o) < eps {
            remove[at(k as isize + o)] = true;
            remove[at(k as isize - o)] = true;
            o += 1;
        }
    };
    let mut replace: Vec<Accepted> = Vec::new();
    // In a refining pass, each corner restored before is refined at most once (its apex
    // vertex and the next one beyond the removed rounding can both be local maxima).
    let mut refined = vec![false; refine_near.map_or(0, <[Point]>::len)];
    // Whether each of `replace` had its apex moved by the two-ray fit.
    let mut placed: Vec<bool> = Vec::new();
    for t in tested.into_iter().flatten() {
        let Some(((k, x, arm_a, arm_b, eps, len), moved)) = t else {
            if refine_near.is_none() {
                report.rejected += 1;
            }
            continue;
        };
        if let Some(apexes) = refine_near {
            let here = pos[verts[k] as usize];
            let nearest = (0..apexes.len())
                .min_by(|&i, &j| apexes[i].dist2(here).total_cmp(&apexes[j].dist2(here)));
            match nearest {
                Some(i) if !refined[i] => refined[i] = true,
                _ => continue,
            }
        } else {
            report.corners += 1;
            report.ray_apexes += usize::from(moved);
        }
        mark_removed(&mut remove, k, eps);
        replace.push((k, x, arm_a, arm_b, eps, len));
        placed.push(moved);
    }
    // Corners between straight pieces of the points (see `stages::pieces`), where the
    // vertex arms found none: corners closer together than the vertex arms' window.
    if p.piece_corners && refine_near.is_none() {
        if let Some(sigma) = noise.filter(|&s| s > 0.0) {
            let sigma = sigma.max(0.5 * h);
            let stride = index.len().div_ceil(PIECES_MAX_POINTS).max(1);
            let band = ARM_BAND_SIGMAS * sigma;
            let pieces = pieces::fit(pos, verts, closed, index, band, sigma, stride);
            let fit_sigma = pieces.as_ref().map_or(sigma, |pc| pc.sigma);
            let found = pieces.map_or_else(Vec::new, |pc| {
                pieces::corners(pos, verts, closed, &pc.pieces, p.min_angle_deg.to_radians())
            });
            // Arc from vertex `a` forward to vertex `b` (wrapping on a closed curve).
            let forward = |a: usize, b: usize| -> f64 {
                if b >= a {
                    s[b] - s[a]
                } else if closed {
                    total - s[a] + s[b]
                } else {
                    0.0
                }
            };
            for c in found {
                let k = c.vertex;
                let v = verts[k] as usize;
                if inc[v] >= 3 {
                    continue;
                }
                let (eps0, len0) = window(h, radius.get(v).copied().unwrap_or(h));
                let reach = forward(c.from, k).min(forward(k, c.to));
                let eps = eps0.min(0.5 * reach);
                let len = len0.min(0.5 * reach);
                if !(len > 0.0) || c.apex.dist(pos[v]) > 2.0 * eps0 {
                    continue;
                }
                if !closed && (s[k] < len || total - s[k] < len) {
                    continue;
                }
                let taken = replace.iter().any(|a| {
                    let d = forward(a.0, k).min(forward(k, a.0));
                    d < eps.max(a.4)
                });
                if taken {
                    continue;
                }
                // The evidence against a smooth bend (see `pieces::corner_evidence`; on thinned
                // points, so first), and the tests of the vertex arms' corners (the apex lies
                // on the points; two lines fit the nearby points better than the curve).
                let beats_smooth = |against: f64, points: usize| {
                    against > PIECE_CORNER_EVIDENCE && against > PIECE_CORNER_EFFECT * points as f64
                };
                let evidence = pieces::corner_evidence(
                    index,
                    &c,
                    0.8 * reach,
                    band,
                    fit_sigma,
                    stride,
                    beats_smooth,
                );
                let accepted = evidence.is_some_and(|e| {
                    beats_smooth(e.against_smooth, e.points)
                        && e.for_rounding.is_some_and(|r| r < PIECE_CORNER_EVIDENCE)
                }) && apex_on_points(
                    index, c.apex, c.arm_a, c.arm_b, noise, h, false,
                ) && model_test(k, c.apex, eps, len, c.arm_a, c.arm_b);
                if !accepted {
                    report.rejected += 1;
                    continue;
                }
                report.corners += 1;
                report.piece_corners += 1;
                mark_removed(&mut remove, k, eps);
                replace.push((k, c.apex, c.arm_a, c.arm_b, eps, len));
                placed.push(false);
            }
        }
    }
    for (&(k, x, arm_a, arm_b, eps, len), &moved) in replace.iter().zip(&placed) {
        remove[k] = false;
        pos[verts[k] as usize] = x;
        // Straighten the arms: the vertices kept within `len` of the corner move onto the
        // fitted arm lines, so the curve runs straight into the apex instead of leaving it
        // from the rounded part (which would make a small spike).
        for (sign, arm) in [(-1isize, arm_a), (1, arm_b)] {
            let Some(dir) = (arm - x).normalized() else {
                continue;
            };
            let mut o = 1isize;
            while (o as usize) < n && arc(k, sign * o) <= len {
                let j = k as isize + sign * o;
                if !closed && (j < 0 || j >= n as isize) {
                    break;
                }
                let v = verts[at(j)] as usize;
                // A moved apex's arms are known only within the fit's reach of it: on a
                // curved arm (a glyph B's bowl into its waist), vertices farther along
                // pulled onto the arm line make a kink.
                if arc(k, sign * o) >= eps && inc[v] == 2 && (!moved || pos[v].dist(x) <= len) {
                    let q = pos[v];
                    pos[v] = x + dir * (q - x).dot(dir);
                }
                o += 1;
            }
        }
    }
    // Never remove a shared vertex or an end.
    let mut kept = Vec::with_capacity(n);
    for k in 0..n {
        let v = verts[k];
        if remove[k] && inc[v as usize] == 2 && !(!closed && (k == 0 || k + 1 == n)) {
            continue;
        }
        kept.push(v);
    }
    let apexes = replace.iter().map(|r| r.1).collect();
    report.apexes.extend(replace.iter().map(|r| verts[r.0]));
    if kept.len() < if closed { 3 } else { 2 } {
        return (verts.to_vec(), apexes);
    }
    (kept, apexes)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stages::projection::CurveRef;
    use crate::test_util::indexed;

    #[test]
    fn the_end_crests_of_a_noisy_sine_stay_round() {
        // At 2 % noise a sine's crests have a radius of 2.6 noise widths, and over the
        // corner windows they look like corners. The first and last crests lie closer to
        // the curve's ends than twice the arms' reach, where the straight-arm test cannot be
        // made; it used to be skipped there, and these draws (of `recurve synth sine -n 2000
        // --noise 2%`) got a corner at an end crest, its apex 0.020–0.036 of the diagonal off
        // the sine.
        use crate::synth::{generate, Shape, SynthParams};
        use crate::{Params, Pipeline};
        for seed in [2, 6, 8] {
            let case = generate(&SynthParams {
                n: 2000,
                noise: 0.02,
                seed,
                ..SynthParams::new(Shape::Sine)
            })
            .unwrap();
            let rec = Pipeline::new(Params::default()).run(&case.points).unwrap();
            let truth: Vec<Point> = case.truth.iter().flat_map(|c| c.points.clone()).collect();
            let bbox = crate::geom::BBox::of(&truth).unwrap();
            let (lo, hi, diag) = (bbox.min.x, bbox.max.x, bbox.diagonal());
            // The end quarters of the sine's two periods: each holds one crest.
            let quarter = 0.25 * (hi - lo);
            let worst = rec
                .curves
                .iter()
                .flat_map(|c| c.points.iter())
                .filter(|q| q.x < lo + quarter || q.x > hi - quarter)
                .map(|&q| dist2_polyline(q, &truth).sqrt())
                .fold(0.0, f64::max);
            assert!(worst < 0.85 * 0.02 * diag, "seed {seed}: {}", worst / diag);
        }
    }

    /// Two closed squares of side 1 at x = 0 and x = 1 + `gap`, and an open curve joining
    /// the right side's midpoint of the first to the left side's midpoint of the second.
    #[test]
    fn links_inside_a_longer_curve_are_dropped_and_the_outlines_closed() {
        // An outline and its counter joined by two links (B–C and D–A, the loop's closing
        // edge): the partition's loop runs along both, and the two corners the links cut off
        // are curves of their own.
        let p = Point::new;
        let vertices = vec![
            p(0.5, 2.5), // 0: A, on the outline
            p(0.5, 0.0),
            p(4.0, 0.0),
            p(4.0, 3.5),
            p(1.5, 3.5), // 4: B, on the outline
            p(1.5, 3.0), // 5: C, on the counter
            p(3.0, 3.0),
            p(3.0, 1.0),
            p(1.0, 1.0),
            p(1.0, 2.5), // 9: D, on the counter
            p(0.5, 3.5), // 10: the outline's corner
            p(1.0, 3.0), // 11: the counter's corner
        ];
        let curve = |verts: Vec<u32>, closed| CurveRef {
            segment: 0,
            verts,
            closed,
        };
        let set = CurveSet {
            vertices,
            curves: vec![
                curve((0..10).collect(), true),
                curve(vec![0, 10, 4], false),
                curve(vec![9, 11, 5], false),
            ],
        };
        let mut report = CornerReport::default();
        let out = drop_links(&set, 0.8, 0.0, None, &mut report);
        assert_eq!(report.links_dropped, 2);
        let mut loops: Vec<Vec<u32>> = out
            .curves
            .iter()
            .map(|c| {
                assert!(c.closed);
                let mut v = c.verts.clone();
                v.sort_unstable();
                v
            })
            .collect();
        loops.sort();
        // The former junctions are dropped: each outline is its four corners.
        assert_eq!(loops, vec![vec![1, 2, 3, 10], vec![6, 7, 8, 11]]);
        // Longer than ξ: both outlines stay one loop.
        let mut report = CornerReport::default();
        assert_eq!(
            drop_links(&set, 0.4, 0.0, None, &mut report).curves.len(),
            3
        );
        assert_eq!(report.links_dropped, 0);
        // With open branches at A and B instead of the outline's corner (a network of open
        // curves), the cut would leave curves open there: only whole links would go, and
        // there are none.
        let mut open = set.clone();
        open.vertices.push(p(1.5, 4.5));
        open.curves[1] = curve(vec![0, 10], false);
        open.curves.push(curve(vec![4, 12], false));
        let mut report = CornerReport::default();
        assert_eq!(drop_links(&open, 0.8, 0.0, None, &mut report), open);
        assert_eq!(report.links_dropped, 0);
    }

    /// Points every `step` along the polyline `poly` (closed), each moved across by a
    /// deterministic jitter of at most `jitter`.
    fn points_along(poly: &[Point], step: f64, jitter: f64) -> Vec<Point> {
        let mut out = Vec::new();
        for (i, &a) in poly.iter().enumerate() {
            let b = poly[(i + 1) % poly.len()];
            let n = (a.dist(b) / step).ceil() as usize;
            let normal = (b - a)
                .normalized()
                .map_or(Point::new(0.0, 0.0), |d| Point::new(-d.y, d.x));
            for k in 0..n {
                let off = jitter * (((out.len() * 7919) % 13) as f64 / 6.0 - 1.0);
                out.push(a + (b - a) * (k as f64 / n as f64) + normal * off);
            }
        }
        out
    }

    #[test]
    fn links_longer_than_xi_are_dropped_where_no_points_lie_along_them() {
        // The outline and counter of the test above at a fifth of the size: the links B–C and
        // D–A are 0.1 long, over ξ = 0.08, so only their want of points can drop them.
        let p = |x: f64, y: f64| Point::new(0.2 * x, 0.2 * y);
        let vertices = vec![
            p(0.5, 2.5),
            p(0.5, 0.0),
            p(4.0, 0.0),
            p(4.0, 3.5),
            p(1.5, 3.5),
            p(1.5, 3.0),
            p(3.0, 3.0),
            p(3.0, 1.0),
            p(1.0, 1.0),
            p(1.0, 2.5),
            p(0.5, 3.5),
            p(1.0, 3.0),
        ];
        let v = |i: usize| vertices[i];
        let outline = [v(0), v(1), v(2), v(3), v(4), v(10)];
        let counter = [v(5), v(6), v(7), v(8), v(9), v(11)];
        let curve = |verts: Vec<u32>, closed| CurveRef {
            segment: 0,
            verts,
            closed,
        };
        let set = CurveSet {
            vertices: vertices.clone(),
            curves: vec![
                curve((0..10).collect(), true),
                curve(vec![0, 10, 4], false),
                curve(vec![9, 11, 5], false),
            ],
        };
        let mut pts = points_along(&outline, 0.002, 0.003);
        pts.extend(points_along(&counter, 0.002, 0.003));
        let (width, xi) = (0.01, 0.08);
        let run = |pts: &[Point]| {
            let (g, c) = indexed(pts);
            let index = PointIndex::new(pts, &g, &c);
            let mut report = CornerReport::default();
            let out = drop_links(&set, xi, 0.0, Some((&index, width)), &mut report);
            (out, report)
        };
        let (out, report) = run(&pts);
        assert_eq!((report.links_dropped, report.links_unsupported), (2, 2));
        assert_eq!(out.curves.len(), 2);
        assert!(out.curves.iter().all(|c| c.closed));
        // With points along the links too (two strokes joining the outlines), they stay.
        pts.extend(points_along(&[v(4), v(5)], 0.002, 0.003));
        pts.extend(points_along(&[v(9), v(0)], 0.002, 0.003));
        let (out, report) = run(&pts);
        assert_eq!((report.links_dropped, report.links_unsupported), (0, 0));
        assert_eq!(out, set);
    }

    #[test]
    fn spurs_without_points_along_them_are_dropped() {
        // A straight curve through a junction at (0.5, 0.5), and a 0.2-long spur from it
        // into a field of outliers (one per 0.04 × 0.04, against a sample every 0.003 on the
        // curve): the spur carries the outliers' points alone, so it goes, and the two halves
        // become one curve without the junction.
        let p = Point::new;
        let vertices = vec![
            p(0.1, 0.5),
            p(0.3, 0.5),
            p(0.5, 0.5), // 2: the junction
            p(0.7, 0.5),
            p(0.9, 0.5),
            p(0.5, 0.6),
            p(0.5, 0.7), // 6: the spur's free end
        ];
        let curve = |verts: Vec<u32>| CurveRef {
            segment: 0,
            verts,
            closed: false,
        };
        let set = CurveSet {
            vertices: vertices.clone(),
            curves: vec![
                curve(vec![0, 1, 2]),
                curve(vec![2, 3, 4]),
                curve(vec![6, 5, 2]),
            ],
        };
        let mut pts = points_along(&[p(0.1, 0.5), p(0.9, 0.5)], 0.003, 0.003);
        for i in 0..25 {
            for j in 0..25 {
                pts.push(p(0.02 + 0.04 * i as f64, 0.01 + 0.04 * j as f64));
            }
        }
        let run = |pts: &[Point], background: f64| {
            let (g, c) = indexed(pts);
            let index = PointIndex::new(pts, &g, &c);
            let mut report = CornerReport::default();
            let out = drop_unsupported_spurs(&set, &index, 0.01, background, &mut report);
            out.validate("spurs").unwrap();
            (out, report.spurs_unsupported)
        };
        // A sparse stroke along the spur (a sample every 0.03, a tenth of the curve's) and no
        // outliers: as weak beside the curve, but its points are not the background's.
        let mut sparse = points_along(&[p(0.1, 0.5), p(0.9, 0.5)], 0.003, 0.003);
        sparse.extend(points_along(&[p(0.5, 0.53), p(0.5, 0.7)], 0.03, 0.003));
        let (out, dropped) = run(&sparse, 0.0);
        assert_eq!((dropped, &out), (0, &set));
        let background = 25.0 * 25.0;
        let (out, dropped) = run(&pts, background);
        assert_eq!(dropped, 1);
        assert_eq!(out.curves.len(), 1);
        let mut verts = out.curves[0].verts.clone();
        if verts[0] != 0 {
            verts.reverse();
        }
        assert_eq!(verts, vec![0, 1, 3, 4]);
        // A stroke along the spur (as many points per length as the curve): it stays.
        pts.extend(points_along(&[p(0.5, 0.503), p(0.5, 0.7)], 0.003, 0.003));
        let (out, dropped) = run(&pts, background);
        assert_eq!((dropped, &out), (0, &set));
    }

    #[test]
    fn ends_traced_past_each_other_are_cut_back_and_joined() {
        // Two halves of a bar, each traced 0.1 past the other's end, 0.01 apart across it
        // (h = 0.02): one curve, x increasing along it, the join at the ends' midpoint.
        let mut vertices: Vec<Point> = (0..=10).map(|k| Point::new(0.05 * k as f64, 0.5)).collect();
        vertices.extend((0..=10).map(|k| Point::new(0.9 - 0.05 * k as f64, 0.51)));
        let curve = |verts: Vec<u32>| CurveRef {
            segment: 0,
            verts,
            closed: false,
        };
        let set = CurveSet {
            vertices,
            curves: vec![curve((0..=10).collect()), curve((11..=21).collect())],
        };
        let mut report = CornerReport::default();
        let out = link_passed_ends(&set, 0.02, &mut report);
        out.validate("passed").unwrap();
        assert_eq!((report.ends_linked, out.curves.len()), (1, 1));
        let xs: Vec<f64> = out.curves[0]
            .verts
            .iter()
            .map(|&v| out.vertices[v as usize].x)
            .collect();
        let increasing = xs.windows(2).all(|w| w[1] > w[0]);
        let decreasing = xs.windows(2).all(|w| w[1] < w[0]);
        assert!(increasing || decreasing, "{xs:?}");
        assert!(xs.iter().any(|&x| (x - 0.45).abs() < 1e-9), "{xs:?}");
        assert_eq!(xs.len(), 19, "{xs:?}");
        // Side by side 0.1 apart (5 cells): two strokes, left alone.
        let mut far = set.clone();
        for v in &mut far.vertices[11..] {
            v.y = 0.6;
        }
        let out = link_passed_ends(&far, 0.02, &mut report);
        assert_eq!(out, far);
        // One short straight curve: its ends point away from each other on one line.
        let single = CurveSet {
            vertices: set.vertices[..11].to_vec(),
            curves: vec![curve((0..=10).collect())],
        };
        assert_eq!(link_passed_ends(&single, 0.02, &mut report), single);
    }

    #[test]
    fn the_two_ends_of_a_short_straight_curve_do_not_close_it() {
        // Its outward tangents are anti-parallel on one line, as of two ends that passed
        // each other; a long curve whose ends passed each other is closed.
        let straight = CurveSet {
            vertices: (0..6)
                .map(|k| Point::new(0.5, 0.4 + 0.01 * k as f64))
                .collect(),
            curves: vec![CurveRef {
                segment: 0,
                verts: (0..6).collect(),
                closed: false,
            }],
        };
        let radius = vec![0.0; 6];
        let mut report = CornerReport::default();
        let out = link_ends(&straight, &radius, 0.02, &mut report);
        assert_eq!((report.ends_linked, &out), (0, &straight));
        // A circle of radius 0.2 whose ends overlap by 0.01 of arc.
        let n = 64;
        let loop_set = CurveSet {
            vertices: (0..=n)
                .map(|k| {
                    let a = (std::f64::consts::TAU + 0.05) * k as f64 / n as f64;
                    Point::new(0.5 + 0.2 * a.cos(), 0.5 + 0.2 * a.sin())
                })
                .collect(),
            curves: vec![CurveRef {
                segment: 0,
                verts: (0..=n as u32).collect(),
                closed: false,
            }],
        };
        let radius = vec![0.0; n + 1];
        let out = link_ends(&loop_set, &radius, 0.02, &mut report);
        assert_eq!(report.ends_linked, 1);
        assert!(out.curves[0].closed);
    }

    #[test]
    fn dropping_links_and_spurs_from_random_curve_networks_keeps_valid_curves() {
        // Random curves over shared vertices (revisits, loops and repeated junctions
        // included): the result is a valid curve set and no vertex gains edges. (It found a
        // loop of four vertices, two of them former junctions, that the dropping of former
        // junctions collapsed to two.)
        let mut lcg = crate::test_util::Lcg(7);
        for _ in 0..5000 {
            let vertices: Vec<Point> = (0..20)
                .map(|_| Point::new(lcg.next_f64(), lcg.next_f64()))
                .collect();
            let mut curves = Vec::new();
            for _ in 0..2 + lcg.next_u64() % 5 {
                let len = 2 + (lcg.next_u64() % 9) as usize;
                let mut verts = vec![(lcg.next_u64() % 20) as u32];
                while verts.len() < len {
                    let v = (lcg.next_u64() % 20) as u32;
                    if Some(&v) != verts.last() {
                        verts.push(v);
                    }
                }
                let closed = verts.len() >= 3
                    && verts[0] != verts[verts.len() - 1]
                    && lcg.next_u64() % 2 == 0;
                curves.push(CurveRef {
                    segment: 0,
                    verts,
                    closed,
                });
            }
            let set = CurveSet { vertices, curves };
            let before = set.incidence();
            let mut report = CornerReport::default();
            let out = drop_links(
                &set,
                lcg.next_f64(),
                0.1 * lcg.next_f64(),
                None,
                &mut report,
            );
            out.validate("10b links").unwrap();
            let after = out.incidence();
            assert!(before.iter().zip(&after).all(|(b, a)| a <= b));
            // Spurs likewise (a radius per vertex).
            let radius: Vec<f64> = (0..20).map(|_| 0.1 * lcg.next_f64()).collect();
            let out = drop_spurs(&set, &radius, lcg.next_f64(), &mut report);
            out.validate("10b spurs").unwrap();
            assert!(before.iter().zip(&out.incidence()).all(|(b, a)| a <= b));
            // Ends traced past each other: joins only (a joined end gains its join's edge).
            let out = link_passed_ends(&set, 0.2 * lcg.next_f64(), &mut report);
            out.validate("10b passed ends").unwrap();
            // Unsupported spurs, against random points.
            if (lcg.next_u64() % 10) == 0 {
                let pts: Vec<Point> = (0..300)
                    .map(|_| Point::new(lcg.next_f64(), lcg.next_f64()))
                    .collect();
                let (g, c) = indexed(&pts);
                let index = PointIndex::new(&pts, &g, &c);
                let width = 0.05 * lcg.next_f64();
                let out = drop_unsupported_spurs(&set, &index, width, 300.0, &mut report);
                out.validate("10b unsupported spurs").unwrap();
                assert!(before.iter().zip(&out.incidence()).all(|(b, a)| a <= b));
            }
        }
    }

    #[test]
    fn two_rays_fitted_to_a_wedge_find_its_tip() {
        // A wedge whose arms are 46° apart (a glyph R's between leg and bowl), its tip at
        // (0.5, 0.5), arms 0.3 long, 2000 samples with noise σ = 0.005; both fits start from an
        // apex 4σ inside the tip, as the grid's merged band leaves it, with a reach of 0.15.
        // Measured when written, over these seeds: on straight arms the k-lines of `fit_arms`
        // come within 0.28–0.52σ of the tip and the rays 0.42–0.63σ past it (the noise tail
        // past the tip pulls the apex out). Where the arms bend away from each other (by
        // 0.5·t², 2.25σ at the reach: a bowl meeting a leg), the lines fitted over the reach
        // open wider than the arms at the tip and cross 0.63–0.95σ inside it, while the
        // rays' apex, held also by where the points end, stays within 0.22–0.40σ.
        use crate::test_util::{gauss, Lcg};
        let tip = Point::new(0.5, 0.5);
        let half = 23f64.to_radians();
        let (ua, ub) = (
            Point::new(half.cos(), half.sin()),
            Point::new(half.cos(), -half.sin()),
        );
        let sigma = 0.005;
        for (kappa, rays_within, lines_beyond) in [(0.0, 0.7, None), (0.5, 0.5, Some(0.6))] {
            for seed in 1..=4 {
                let mut lcg = Lcg(seed);
                let pts: Vec<Point> = (0..2000)
                    .map(|i| {
                        // Each arm bends away from the other by kappa·t².
                        let (u, away) = if i % 2 == 0 {
                            (ua, ua.perp())
                        } else {
                            (ub, -ub.perp())
                        };
                        let t = 0.3 * lcg.next_f64();
                        let q = tip + u * t + away * (kappa * t * t);
                        q + Point::new(gauss(&mut lcg, sigma), gauss(&mut lcg, sigma))
                    })
                    .collect();
                let (g, c) = indexed(&pts);
                let index = PointIndex::new(&pts, &g, &c);
                let start = tip + Point::new(4.0 * sigma, 0.0);
                let (arm_a, arm_b) = (start + ua * 0.1, start + ub * 0.1);
                let band = ARM_BAND_SIGMAS * sigma;
                let rays = fit_rays(&index, start, arm_a, arm_b, 0.15, band).unwrap();
                let lines = fit_arms(&index, start, arm_a, arm_b, 0.15, band).unwrap();
                let (r, l) = (rays.0.dist(tip) / sigma, lines.0.dist(tip) / sigma);
                assert!(r < rays_within, "bend {kappa}, seed {seed}: rays {r}");
                if let Some(beyond) = lines_beyond {
                    assert!(l > beyond, "bend {kappa}, seed {seed}: lines {l}");
                }
            }
        }
    }

    fn touching_squares(gap: f64) -> CurveSet {
        let square = |x0: f64| {
            vec![
                Point::new(x0, 0.0),
                Point::new(x0 + 1.0, 0.0),
                Point::new(x0 + 1.0, 0.5),
                Point::new(x0 + 1.0, 1.0),
                Point::new(x0, 1.0),
                Point::new(x0, 0.5),
            ]
        };
        let mut vertices = square(0.0);
        vertices.extend(square(1.0 + gap));
        vertices.push(Point::new(1.0 + 0.5 * gap, 0.5));
        let closed = |o: u32| CurveRef {
            segment: 0,
            verts: (o..o + 6).collect(),
            closed: true,
        };
        CurveSet {
            vertices,
            curves: vec![
                closed(0),
                closed(6),
                CurveRef {
                    segment: 0,
                    verts: vec![2, 12, 11],
                    closed: false,
                },
            ],
        }
    }

    #[test]
    fn short_links_between_junctions_are_dropped_and_long_ones_kept() {
        let mut report = CornerReport::default();
        let set = touching_squares(0.2);
        let out = drop_links(&set, 0.5, 0.0, None, &mut report);
        assert_eq!(report.links_dropped, 1);
        assert_eq!(out.curves.len(), 2);
        // The former junctions (vertices 2 and 11) are dropped from the squares.
        assert!(out.curves.iter().all(|c| c.closed && c.verts.len() == 5));
        assert!(out
            .curves
            .iter()
            .all(|c| !c.verts.contains(&2) && !c.verts.contains(&11)));
        assert!(out.incidence().iter().all(|&i| i <= 2));
        // Longer than ξ: a stroke between two junctions, kept.
        let mut report = CornerReport::default();
        let set = touching_squares(1.0);
        assert_eq!(
            drop_links(&set, 0.5, 0.0, None, &mut report).curves.len(),
            3
        );
        assert_eq!(report.links_dropped, 0);
    }

    #[test]
    fn a_sparse_end_is_carried_on_to_its_last_sample_and_no_further() {
        // Samples along y = 0.5 every 0.01 up to x = 0.44, then 0.46 and 0.47 (gaps under a
        // cell of 0.025), then a stray point at x = 0.52 (a gap of two cells): a march that
        // stopped at x = 0.42 goes on to 0.47, not to the stray point. One point beside the
        // line (0.46, 0.53) is outside the band and does not count.
        let p = Point::new;
        let mut pts: Vec<Point> = (10..=44).map(|i| p(0.01 * i as f64, 0.5)).collect();
        pts.extend([p(0.46, 0.5), p(0.47, 0.502), p(0.52, 0.5), p(0.49, 0.53)]);
        let (g, c) = indexed(&pts);
        let index = PointIndex::new(&pts, &g, &c);
        let (last, t, h, width) = (p(0.42, 0.5), p(1.0, 0.0), 0.025, 0.005);
        let tip = last_sample(&index, last, t, 1.5 * h, width, h).unwrap();
        assert!(
            (tip.x - 0.47).abs() < 1e-12 && (tip.y - 0.5).abs() < 1e-12,
            "{tip:?}"
        );
        // Nothing ahead in the band: no tip.
        assert!(last_sample(&index, p(0.6, 0.5), t, 1.5 * h, width, h).is_none());
        // Among outliers (the background's expected count in the band ahead above
        // TIP_MAX_BACKGROUND) the farthest point may be one: not read.
        let dense = 2.0 * TIP_MAX_BACKGROUND / (2.0 * 1.5 * h * 2.0 * TIP_BAND_WIDTHS * width);
        assert!(quiet_ahead(0.5 * dense, 1.5 * h, width));
        assert!(!quiet_ahead(dense, 1.5 * h, width));
    }

    /// Gaussian draws of width `sigma` (Box–Muller on the test generator).
    fn gaussians(n: usize, sigma: f64, seed: u64) -> Vec<f64> {
        let mut lcg = crate::test_util::Lcg(seed);
        (0..n)
            .map(|_| {
                let (u, v) = (1.0 - lcg.next_f64(), lcg.next_f64());
                sigma * (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
            })
            .collect()
    }

    #[test]
    fn the_width_of_a_truncated_gaussian_is_recovered() {
        // Offsets of width 1 read within ±1.5 and ±2.5: their RMS is 0.74 and 0.95 of the
        // width; corrected for the truncation, within 3 % of it.
        let xs = gaussians(40_000, 1.0, 7);
        for rho in [1.5, 2.5] {
            let kept: Vec<f64> = xs.iter().copied().filter(|x| x.abs() < rho).collect();
            let m2 = kept.iter().map(|x| x * x).sum::<f64>() / kept.len() as f64;
            let sigma = truncated_sigma(m2, rho).unwrap();
            assert!(
                (sigma - 1.0).abs() < 0.03,
                "rho {rho}: {sigma} (RMS {})",
                m2.sqrt()
            );
        }
        // Spread evenly over the window: no width can be told.
        assert!(truncated_sigma(1.0 / 3.0, 1.0).is_none());
        assert!(truncated_sigma(0.0, 1.0).is_none());
    }

    #[test]
    fn the_likely_end_of_a_noisy_stretch_is_where_its_samples_stop() {
        // 6 samples per noise width up to 0, blurred by Gaussian noise: over 20 draws the
        // estimates scatter by under half a width around the end, without a bias over a
        // fifth of one (the count balance plus its standard error was 0.25 widths long).
        let (sigma, lambda) = (0.2, 30.0);
        let mut errs = Vec::new();
        for seed in 1..=20u64 {
            let n = (5.0 * lambda) as usize;
            let noise = gaussians(n, sigma, seed);
            let mut qs: Vec<f64> = (0..n)
                .map(|k| -5.0 * (k as f64 + 0.5) / n as f64 + noise[k])
                .filter(|&q| q > -3.0 && q <= 1.5)
                .collect();
            errs.push(likely_end(&mut qs, (-3.0, 1.5), sigma).unwrap() / sigma);
        }
        let mean = errs.iter().sum::<f64>() / errs.len() as f64;
        let rms = (errs.iter().map(|e| e * e).sum::<f64>() / errs.len() as f64).sqrt();
        assert!(
            mean.abs() < 0.2 && rms < 0.5,
            "mean {mean:.3}, RMS {rms:.3} widths"
        );
    }

    #[test]
    fn the_likely_end_among_outliers_discounts_the_background() {
        // 6 samples per noise width up to −2 widths (the march ran on past the end), and a
        // background of half the curve's density along the window, none past 0.8 (the
        // outliers' box). Over 20 draws the end with the background term comes out within
        // a noise width of the truth on average (its margin keeps it towards the march's
        // end); without the term the background ahead holds it far past the truth.
        let (sigma, lambda, beta) = (0.2, 30.0, 15.0);
        let truth = -2.0 * sigma;
        let (lo, hi) = (-3.0, 1.5);
        let (mut with, mut without) = (Vec::new(), Vec::new());
        for seed in 1..=20u64 {
            let n = (5.0 * lambda) as usize;
            let noise = gaussians(n, sigma, seed);
            let mut qs: Vec<f64> = (0..n)
                .map(|k| truth - 5.0 * (k as f64 + 0.5) / n as f64 + noise[k])
                .collect();
            let mut lcg = crate::test_util::Lcg(seed + 100);
            let edge = 0.8;
            let outliers = (beta * (edge - lo)) as usize;
            qs.extend((0..outliers).map(|_| lo + (edge - lo) * lcg.next_f64()));
            qs.retain(|&q| q > lo && q <= hi);
            let background: Vec<f64> = qs
                .iter()
                .map(|&q| if q <= edge { beta } else { 0.0 })
                .collect();
            let e = likely_end_among(&qs, &background, (lo, hi), sigma).unwrap();
            with.push((e - truth) / sigma);
            without.push((likely_end(&mut qs, (lo, hi), sigma).unwrap() - truth) / sigma);
        }
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        let (a, b) = (mean(&with), mean(&without));
        assert!(
            a.abs() < 1.0,
            "with the background: mean error {a:.3} widths"
        );
        assert!(b > 3.0, "without it: mean error {b:.3} widths");
    }
}

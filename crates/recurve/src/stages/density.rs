//! Automatic grid resolution `d` when the caller gives none (ALGORITHM.md §2).
//!
//! The paper's heuristic `depth = diag/(κ·d_avg)` with the mean nearest-neighbour distance
//! reads as a cell of ≈ 0.18·d_avg, far too fine (ALGORITHM.md Stage 2, "where κ goes"); even
//! the corrected `κ·diag/d_avg` overshoots on noise-free data. We follow ALGORITHM.md §2:
//!
//! 1. `d0 = round(1 / median(distance to the 6th nearest neighbour))` in unit-box units, over a
//!    deterministic subsample of at most 5·10⁴ points ([`super::estimate`]).
//! 2. Scan a geometric series `d0·1.25^k`: for every `d`, segment the grid with its τ and hole
//!    filling and cell threshold and measure the *signal points* (points in kept segments minus
//!    the background expected in their cells) and the small enclosed holes.
//! 3. Take the finest `d` that keeps at least 90 % of the best scale's signal points (finer
//!    grids first break sparse parts into pieces that τ removes, or drop the curve below the
//!    outlier threshold), whose filled pin-hole cells stay below 1 % of the segment cells (a
//!    band with holes is a sign of a grid too fine for the density), and whose count of
//!    segments of at least 2τ cells is the same at the next finer scale (a curve that starts to fragment gains pieces at
//!    every refinement, while curves that separate stay separated). Where no scale is
//!    stable — outliers make segments of about 2τ cells come and go from one scale to the
//!    next — take the finest scale passing the other two tests with the fewest large
//!    segments, and only where none passes those, the coarsest scale no finer than `d0` with
//!    the most signal (that last rule alone took d = 23–28 for a CJK glyph with 50 %
//!    outliers, where 43 is right: measured on fresh `recurve synth` seeds of the shared
//!    cases' truths, 4 of 141 better, none worse).
//!
//! The scan runs coarse to fine over `k ∈ [−8, 4]`; above `d0` it stops after the first scale
//! whose filled pin-holes exceed 10 % of the segment cells: with cells smaller than the
//! sampling spacing the band has broken up, and finer grids, each dearer, only break it more
//! (on the shared cases this never changed the choice; on a 1M-point glyph it saved the three
//! finest scales, up to 7M cells). Below `d0` that rule alone would be wrong: on a spiral the
//! gaps between turns, merged at coarse scales, first show as holes (12 % at d = 13) and open
//! into voids at finer scales. There the scan stops only where the holes also *multiply*, by
//! at least 1.4 from one broken-up scale to the next, as holes from too few points per cell
//! do (≈ 1.6, the cells' count growth), while gaps between curves keep their share (≈ 1–1.2;
//! see `broken_up`). Dense noisy data, whose `d0` from the 6-NN distance is ten times finer
//! than any solid band, then skips the two finest, dearest scales (a 4M-point glyph: 16M of
//! 27M scanned cells). When no scale passes the 1 % hole test but the coarsest one is a whole band,
//! the scan extends coarser while the holes shrink: dense noisy data (a million points with 2 %
//! noise) puts `d0` so fine that `d0·1.25⁻⁸` still has pin-holes, and the fixed range made `d`
//! grow with the point count (d = 532 at 4M points), and the cost with it.
//!
//! Scales with more than 1024 cells per point are skipped: nearly all their cells are empty,
//! so they are never chosen, and a few dozen nearly coincident points (d0 = 4096) made the
//! scan measure thirteen grids of up to 16M cells (found by fuzzing).
//!
//! **Pin-holes within sampling error: Stage 14a's candidate** (twentieth session). The 1 %
//! bound is a count, and at coarse scales a small one: a glyph R with 2 % noise and 130 %
//! outliers (a fresh draw) has about 117 band cells at d = 16, so 2 pin-holes (1.7 %) fail
//! the test though 1.2 are expected at exactly 1 %; the scan took d = 12 there. Measured
//! against the 1 % bound's sampling error instead ([`ScanEntry::solid_within_error`]: not
//! significantly more holes than 1 %, one-sided Poisson test at [`HOLE_TEST_LEVEL`]) the
//! finer scales the test admits are often better, but not safely: taken as the scan's
//! choice (nineteenth session, 427 harness runs) 56 runs came out better and 42 worse by
//! over 10 %, with 4 topologies fixed and 17 broken. A finer grid lets the band of two close
//! curves part in places (a hex nut's hexagon and inner circle, 1.5–3 σ apart: at d = 56
//! six curves, where d = 36 gives one closed band that Stage 12 splits in two), or a curve
//! break. So the scan keeps the plain test, and the same rules run again with the scales
//! finer than its choice tested within error give a candidate, [`DepthChoice::finer_solid`].
//! Stage 14a (the pipeline, after the first pass and before Stage 14) runs the whole
//! pipeline there and keeps that run only where ([`FinerSolidCheck::accepts`]) its curves
//! are as many, and as many of them closed, as the first pass's — the same curves at finer
//! cells follow their detail closer; a change of structure is the parting or breaking — and
//! explain the points not significantly worse (Vuong's statistic on Stage 13's likelihood
//! at least `−`[`MAX_LOSS_Z`]; finer curves follow the noise closer, so a significant loss
//! is lost shape). A candidate whose curves differ is kept only where they explain the
//! points better by Stage 14's own margins ([`super::resolution::beats`]: 0.02 nats per
//! point and 100 in all, z ≥ 3): a coarse grid had merged what the candidate resolves (a
//! fresh R draw with 130 % outliers, d = 12 → 16, 0.463 → 0.164; a Hershey T with 130 %
//! outliers whose stem and bar the first pass ran as one curve, 0.221 → 0.057), while the
//! nuts' partings explain the points far worse (z = −16 to −24). On the 427 harness runs
//! that second rule changed 14 runs, 11 better and 3 worse by over 10 %, topology 2 fixed
//! and 1 broken (a non-uniform B draw whose finer grid, three steps on, split a stroke:
//! 0.0097 → 0.0112). Scales coarser than the choice are not candidates: admitting them
//! turned the rules to coarser choices on 12 runs, 8 of them worse. Measured: BENCHMARKS.md,
//! "Pin-holes within sampling error: Stage 14a (twentieth session)".
//!
//! Deviation from ALGORITHM.md §2: its plateau rule (the longest run of equal segment counts)
//! picked merged curves whenever the merged run was longest (e.g. a glyph 'R' with 1 % noise
//! merged at d ≤ 33 and separated at 41–64); the signal rule does not depend on counts.
//!
//! Cost: one bucket sort of the points (O(N), [`crate::geom`]'s bucket grid), 5·10⁴ exact
//! ring-search k-NN queries, one O(N) counting pass for the eight coarse scales that every
//! scan measures and one per two finer scales reached, and an O(G + runs) segmentation per
//! scale on runs of cells (`components::summarize`); no point buckets per scale.

use std::cell::RefCell;

use rayon::prelude::*;

use crate::geom::bucket_grid::BucketGrid;
use crate::geom::Point;
use crate::params::Params;
use crate::stages::components::SegmentSummary;
use crate::stages::estimate::Estimates;
use crate::stages::{components, grid};

/// What the density scan measured and chose.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct DepthChoice {
    /// Median distance to the 6th nearest neighbour, unit-box units.
    pub knn6_median: f64,
    /// The initial estimate `round(1/knn6_median)`.
    pub d0: usize,
    /// Every scale tried, coarse to fine.
    pub scan: Vec<ScanEntry>,
    /// The chosen `d`.
    pub depth: usize,
    /// Which rule chose it.
    pub rule: DepthRule,
    /// Background (outlier) density used by the scan, points per unit area (see
    /// [`components::background_density`]); the pipeline reuses it.
    pub background_density: f64,
    /// The `d` the same rules choose where the scales finer than `depth` count as solid
    /// when their pin-holes are within sampling error of the bound
    /// ([`ScanEntry::solid_within_error`]), if finer than `depth`: Stage 14a's candidate.
    #[serde(default)]
    pub finer_solid: Option<usize>,
}

/// Stage 14a: the density scan's finer candidate ([`DepthChoice::finer_solid`]) run in full
/// and compared with the first pass (module doc, "Pin-holes within sampling error").
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FinerSolidCheck {
    /// The first pass's `d` (the scan's choice).
    pub first_depth: usize,
    /// The candidate's `d`.
    pub depth: usize,
    /// The first pass's output curves: all of them, and the closed ones.
    pub first_curves: (usize, usize),
    /// The same for the candidate's run (after Stages 12 and 13); `None` where it failed.
    pub curves: Option<(usize, usize)>,
    /// Points scored ([`super::resolution::scored_points`]; 0 where not scored).
    pub scored: usize,
    /// Log-likelihood of the scored points under the first pass's curves (Stage 13's
    /// mixture, [`super::resolution::score`]); `None` where not scored.
    pub first_loglik: Option<f64>,
    /// The same under the candidate's curves.
    pub loglik: Option<f64>,
    /// Vuong's statistic of the candidate against the first pass (positive: the candidate
    /// explains the points better).
    pub z: Option<f64>,
    /// Whether the candidate's result replaced the first pass's.
    pub kept: bool,
}

impl FinerSolidCheck {
    /// Whether the candidate's run replaces the first pass's (module doc): it has as many
    /// curves, as many of them closed, and does not explain the points significantly worse
    /// (Vuong's `z` not below `−`[`MAX_LOSS_Z`]); or its curves differ and explain the points
    /// better by Stage 14's margins ([`super::resolution::beats`]).
    pub fn accepts(&self) -> bool {
        let Some(curves) = self.curves else {
            return false;
        };
        if self.first_curves.0 == 0 || curves.0 == 0 {
            return false;
        }
        if curves == self.first_curves {
            return self.z.is_none_or(|z| z >= -MAX_LOSS_Z);
        }
        self.first_loglik
            .is_some_and(|first| super::resolution::beats(first, self.loglik, self.z, self.scored))
    }
}

/// Stage 14a keeps a candidate whose curves explain the points worse than the first pass's
/// only where the loss is within this many standard errors (Vuong's statistic; one-sided
/// p ≈ 0.023). A finer grid's curves follow the noise closer and gain likelihood for it, so
/// a candidate significantly worse has lost shape: a non-uniform ellipse among 50 %
/// outliers at d = 94 against 48, z = −10.4 (0.0053 → 0.0178).
pub const MAX_LOSS_Z: f64 = 2.0;

/// The rule of the scan that chose `d` (module doc, step 3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DepthRule {
    /// The finest scale with a solid band, most of the signal and a stable segment count.
    FinestStable,
    /// No scale was stable: the finest solid scale with 90 % of the signal and the fewest
    /// large segments.
    FinestSolid,
    /// No scale was solid with most of the signal: the coarsest scale no finer than `d0`
    /// with the most signal.
    MostSignal,
    /// Nothing measurable (no scale had a segment): `d0` itself.
    Initial,
    /// Stage 14a replaced the scan's choice by its finer candidate, whose pin-holes are
    /// within sampling error of the bound and whose curves have the same structure.
    FinerSolidWithinError,
    /// Stage 14 ([`super::resolution`]) replaced the scan's choice by a finer scale whose
    /// curves explain the points better.
    FinerByLikelihood,
    /// Stage 14b ([`super::junction`]) replaced it by a finer scale at which curves that met
    /// at an end among outliers part.
    FinerWithoutJunctions,
}

impl DepthRule {
    /// The rule in words, for `--explain`.
    pub fn describe(self) -> &'static str {
        match self {
            DepthRule::FinestStable => {
                "the finest scale whose band is solid (under 1 % filled pin-holes), keeps 90 % of \
                 the signal points and has as many large segments as the next finer scale"
            }
            DepthRule::FinestSolid => {
                "no scale kept its count of large segments at the next finer scale; the finest \
                 solid scale (under 1 % filled pin-holes) that keeps 90 % of the signal points \
                 and has the fewest large segments"
            }
            DepthRule::MostSignal => {
                "no scale passed every test; the scale no finer than d0 that keeps the most \
                 signal points"
            }
            DepthRule::Initial => "no scale had a segment; the initial estimate d0",
            DepthRule::FinerSolidWithinError => {
                "a finer scale than the scan's: its filled pin-holes are over 1 % of its cells \
                 but not significantly (Poisson, 5 %), and its curves are as many, as many of \
                 them closed, as the scan's and explain the points not significantly worse, \
                 or differ and explain them better by Stage 14's margins (Stage 14a)"
            }
            DepthRule::FinerByLikelihood => {
                "a finer scale than the scan's: the scan's curves left points unexplained where \
                 no outliers are expected, and this scale's curves explain the points best \
                 (Stage 14)"
            }
            DepthRule::FinerWithoutJunctions => {
                "a finer scale than the scan's: among outliers the scan's curves met at ends \
                 of open curves, and at this scale they part, with no more free ends and the \
                 scan's curves covered (Stage 14b)"
            }
        }
    }
}

/// One scale of the density scan.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct ScanEntry {
    /// Cells per unit-box side.
    pub depth: usize,
    /// Minimum points per valid cell at this scale.
    pub min_points: u32,
    /// Kept segments.
    pub segments: usize,
    /// Kept segments with at least `LARGE_SEGMENT_TAUS·τ` cells.
    pub large_segments: usize,
    /// Filled pin-hole cells / segment cells.
    pub hole_fraction: f64,
    /// Points in kept segments minus the background expected in their cells.
    pub signal_points: f64,
    /// Cells of the kept segments (filled holes included): the count `hole_fraction` is a
    /// share of.
    #[serde(default)]
    pub cells: usize,
}

impl ScanEntry {
    /// Whether the band is solid by step 3's test: filled pin-holes under
    /// [`MAX_HOLE_FRACTION`] of the segment cells.
    pub fn solid(&self) -> bool {
        self.hole_fraction < MAX_HOLE_FRACTION
    }

    /// Whether the band is solid *within sampling error*: its filled pin-holes are not
    /// significantly more than [`MAX_HOLE_FRACTION`] of its cells (one-sided, the tail of a
    /// Poisson count of mean `MAX_HOLE_FRACTION · cells` at or above the count measured is at
    /// least [`HOLE_TEST_LEVEL`]). At coarse scales the bound is a cell or two: 2 pin-holes
    /// of 117 cells (1.7 %) fail the plain test and are well within the bound's sampling
    /// error. Stage 14a ([`FinerSolidCheck`]) tries the scale this admits.
    pub fn solid_within_error(&self) -> bool {
        if self.solid() {
            return true;
        }
        let holes = (self.hole_fraction * self.cells as f64).round() as u32;
        let expected = MAX_HOLE_FRACTION * self.cells as f64;
        self.cells > 0 && components::poisson_tail(expected, holes) >= HOLE_TEST_LEVEL
    }
}

/// Segments with at least this many times τ cells count in the stability test.
const LARGE_SEGMENT_TAUS: f64 = 2.0;
/// Fraction of the best scale's signal points a finer scale must keep.
const MIN_SIGNAL_RETAINED: f64 = 0.9;
/// Smallest and largest automatic `d`.
pub const DEPTH_RANGE: (usize, usize) = (4, 4096);
/// Scales tried below and above `d0` (factor 1.25 each).
const SCAN_STEPS: (i32, i32) = (-8, 4);
/// Scales below the fixed range whose counts are made ahead (see `choose_depth`).
const AHEAD_COARSER: i32 = 2;
/// The finest scale (steps from `d0`) of the first batch counted ahead.
const AHEAD_LAST: i32 = -3;
/// Scales counted together after the first batch.
const BATCH_SCALES: i32 = 2;
/// Hole criterion of step 3 (ALGORITHM.md §2).
pub const MAX_HOLE_FRACTION: f64 = 0.01;
/// Level of the test of [`ScanEntry::solid_within_error`].
pub const HOLE_TEST_LEVEL: f64 = 0.05;
/// Scales with more than this many cells per point (and more than [`SCAN_MIN_CELL_CAP`]
/// cells) are not measured (the coarsest scale always is).
const SCAN_CELLS_PER_POINT: usize = 1024;
/// See [`SCAN_CELLS_PER_POINT`].
const SCAN_MIN_CELL_CAP: usize = 1 << 16;
/// Above `d0`, the scan stops after the first scale with more than this fraction of filled
/// pin-hole cells (ten times the acceptance bound).
const STOP_HOLE_FRACTION: f64 = 0.1;
/// At or below `d0`, the scan stops only where the holes grew by at least this factor from
/// the scale before (see `broken_up`): between the ≈ 1–1.2 of holes that are gaps between
/// curves and the ≈ 1.6 of holes from sampling.
const STOP_HOLE_GROWTH: f64 = 1.4;

/// Chooses `d` for the unit-box points in `buckets`, of the given extent, from the sampling estimates `est`
/// ([`super::estimate::estimate_in`] of the same points) and the points sorted by cell of a
/// fine grid, `buckets`: each scale's count pass reads the points in row order, so it touches
/// a few rows of its grid at a time instead of the whole grid at random (same counts:
/// counting does not depend on the order).
pub fn choose_depth(
    buckets: &BucketGrid,
    extent: Point,
    params: &Params,
    est: &Estimates,
) -> DepthChoice {
    let med = est.knn6_median;
    let clamp = |d: f64| (d.round() as usize).clamp(DEPTH_RANGE.0, DEPTH_RANGE.1);
    let d0 = if med > 0.0 {
        clamp(1.0 / med)
    } else {
        DEPTH_RANGE.1 / 4
    };
    let background = est.background_density;
    let scale = |k: i32| clamp(d0 as f64 * 1.25f64.powi(k));
    // Grids far finer than the points can fill are never chosen (nearly every cell is empty)
    // but cost their cells: a few dozen nearly coincident points put d0 at 4096 (found by the
    // `pipeline` fuzz target, seconds per input). Scales with more cells than this are skipped.
    let cell_cap = (SCAN_CELLS_PER_POINT * buckets.points().len()).max(SCAN_MIN_CELL_CAP);
    let cells_at = |d: usize| (d as f64 * extent.x).ceil() * (d as f64 * extent.y).ceil();
    // Segmentations made ahead of the scan, taken out as measured. The scales are counted in
    // batches, one pass over the points per batch (`grid::build_counts_many`: one pass reads
    // the points once instead of once per scale), and each batch is segmented in parallel.
    // This only caches results: a scale the loops below do not ask for costs time but
    // changes nothing, one they ask for and is not here is measured then.
    //  - First batch: the scales from the coarse end of the range to `AHEAD_LAST`, which
    //    every scan measures, and the two next coarser ones, which dense noisy data takes
    //    (the extension below).
    //  - Then, when the fine-going loop asks for a scale not counted yet, that scale and the
    //    next `BATCH_SCALES − 1` finer ones: the finest scales hold the most cells and are
    //    often not reached (the stops below).
    // Measured on the 4M-point glyph (one thread, CPU time): counting 0.33 s → 0.12 s for
    // nine scales in one pass.
    let precounted: RefCell<Vec<(usize, SegmentSummary)>> = RefCell::new(Vec::new());
    let count_batch = |depths: &[usize]| {
        let mut ds: Vec<usize> = depths
            .iter()
            .copied()
            .filter(|&d| cells_at(d) <= cell_cap as f64)
            .collect();
        ds.dedup();
        let done: Vec<(usize, SegmentSummary)> =
            grid::build_counts_many(buckets.points(), extent, &ds, params.grid.max_cells)
                .into_par_iter()
                .zip(ds)
                .filter_map(|(g, d)| {
                    g.ok()
                        .map(|g| (d, components::summarize_with(&g, params, background)))
                })
                .collect();
        precounted.borrow_mut().extend(done);
    };
    let first: Vec<usize> = (SCAN_STEPS.0 - AHEAD_COARSER..=AHEAD_LAST)
        .map(scale)
        .collect();
    count_batch(&first);
    let measure = |k: i32| -> Option<ScanEntry> {
        let d = scale(k);
        let take = || {
            let mut pre = precounted.borrow_mut();
            let at = pre.iter().position(|e| e.0 == d);
            at.map(|i| pre.swap_remove(i).1)
        };
        if k > AHEAD_LAST && !precounted.borrow().iter().any(|e| e.0 == d) {
            let batch: Vec<usize> = (k..k + BATCH_SCALES).map(scale).collect();
            count_batch(&batch);
        }
        let c = match take() {
            Some(c) => c,
            None => {
                let g =
                    grid::build_counts(buckets.points(), extent, d, params.grid.max_cells).ok()?;
                components::summarize_with(&g, params, background)
            }
        };
        // Segments of a few τ are typical of background clusters: the stability test of step 3
        // counts only the larger ones.
        let large = c
            .segments
            .iter()
            .filter(|s| s.cells as f64 >= LARGE_SEGMENT_TAUS * c.tau)
            .count();
        let cells: usize = c.segments.iter().map(|s| s.cells).sum();
        let holes = if cells > 0 {
            c.filled_cells as f64 / cells as f64
        } else {
            1.0
        };
        let kept: usize = c.segments.iter().map(|s| s.points).sum();
        let signal = kept as f64 - c.background_rate * cells as f64;
        Some(ScanEntry {
            depth: d,
            min_points: c.min_points,
            segments: c.segments.len(),
            large_segments: large,
            hole_fraction: holes,
            signal_points: signal,
            cells,
        })
    };
    // Coarse to fine, until the band has broken up: finer grids only break it more, and each
    // costs more (see `broken_up`).
    let mut scan: Vec<ScanEntry> = Vec::new();
    let mut last = 0;
    for k in SCAN_STEPS.0..=SCAN_STEPS.1 {
        let d = scale(k);
        if d == last {
            continue;
        }
        last = d;
        if cells_at(d) > cell_cap as f64 && !scan.is_empty() {
            break;
        }
        let Some(e) = measure(k) else { break };
        let stop = broken_up(k, &e, scan.last());
        scan.push(e);
        if stop {
            break;
        }
    }
    // Dense noisy data puts d0 far above any solid band: the coarsest scale still has a few
    // pin-holes (but fewer than the stop bound, so the band is whole) and no scale passes the
    // hole test. Then extend the scan coarser while the holes keep shrinking (cheap: the grids
    // shrink). Sparse data, whose coarse scales have no solid band at all, is left alone.
    let mut k = SCAN_STEPS.0;
    while let Some(first) = scan.first() {
        let (depth, holes) = (first.depth, first.hole_fraction);
        if depth <= DEPTH_RANGE.0
            || holes >= STOP_HOLE_FRACTION
            || scan.iter().any(ScanEntry::solid)
        {
            break;
        }
        k -= 1;
        if scale(k) == depth {
            continue;
        }
        let Some(e) = measure(k) else { break };
        if e.segments == 0 || e.hole_fraction >= holes {
            break;
        }
        scan.insert(0, e);
    }
    let (depth, rule) = choose(&scan, d0, ScanEntry::solid);
    let finer_solid = finer_candidate(&scan, d0, depth);
    DepthChoice {
        knn6_median: med,
        d0,
        scan,
        depth,
        rule,
        background_density: background,
        finer_solid,
    }
}

/// Stage 14a's candidate: the `d` step 3's rules choose from the `scan` where the scales
/// finer than the scan's choice `depth` count as solid within sampling error
/// ([`ScanEntry::solid_within_error`]), if finer than `depth`.
fn finer_candidate(scan: &[ScanEntry], d0: usize, depth: usize) -> Option<usize> {
    let (finer, _) = choose(scan, d0, |e| {
        e.solid() || (e.depth > depth && e.solid_within_error())
    });
    (finer > depth).then_some(finer)
}

/// Step 3 of the module doc: the `d` chosen from the `scan` (coarse to fine) and the rule
/// that chose it, with `solid` the hole test.
fn choose(scan: &[ScanEntry], d0: usize, solid: impl Fn(&ScanEntry) -> bool) -> (usize, DepthRule) {
    // The finest scale that keeps the band solid and keeps most of the signal.
    // The reference signal comes from the scales no finer than d0: at much finer scales a
    // background rate estimated too low would count outliers as signal.
    let best_signal = scan
        .iter()
        .filter(|e| e.depth <= d0)
        .map(|e| e.signal_points)
        .fold(0.0, f64::max);
    // The tests of step 3 but the stability one: a solid band with most of the signal.
    let kept = |e: &ScanEntry| {
        e.segments > 0 && solid(e) && e.signal_points >= MIN_SIGNAL_RETAINED * best_signal
    };
    let stable = (0..scan.len()).rev().find(|&k| {
        kept(&scan[k])
            && scan
                .get(k + 1)
                .is_some_and(|n| n.large_segments == scan[k].large_segments)
    });
    // No scale is stable where outliers make segments of about 2τ cells come and go from one
    // scale to the next (a CJK glyph with 50 % outliers: 1, 2, 1, 3 large segments at d =
    // 35–68): then the finest scale passing the other tests with the fewest large segments.
    // The rule after it, the scale with the most signal, took d = 23–28 there where 43 is
    // right, and the glyph's strokes merged.
    let fewest = || {
        let least = scan
            .iter()
            .filter(|e| kept(e))
            .map(|e| e.large_segments)
            .min()?;
        scan.iter()
            .rev()
            .find(|e| kept(e) && e.large_segments == least)
            .map(|e| (e.depth, DepthRule::FinestSolid))
    };
    stable
        .map(|k| (scan[k].depth, DepthRule::FinestStable))
        .or_else(fewest)
        .or_else(|| {
            scan.iter()
                .find(|e| e.depth <= d0 && e.signal_points >= best_signal)
                .map(|e| (e.depth, DepthRule::MostSignal))
        })
        .unwrap_or((d0, DepthRule::Initial))
}

/// Whether the scan stops after scale `k` (steps from `d0`), measured as `e`, with `prev` the
/// scale before it. Filled pin-holes over [`STOP_HOLE_FRACTION`] of the segment cells mean
/// the band has broken up, and finer grids, each dearer, only break it more:
/// - finer than `d0` (cells smaller than the sampling spacing) at the first such scale;
/// - at or below `d0`, only where the holes also multiply as sampling holes do: over
///   [`STOP_HOLE_FRACTION`] at this scale and the one before, and grown by at least
///   [`STOP_HOLE_GROWTH`]. There the gaps between close curves, merged at coarse scales, show
///   as holes before they open into voids, and such holes stay about as frequent from one
///   scale to the next (a synthetic spiral's turns: 11.5 % → 11.8 % → 0.9 %; growth at most
///   1.18 over four seeds), while holes from too few points per cell multiply with the cells'
///   count, 1.25² ≈ 1.56 per step (a million points with 2 % noise, where `d0` from the
///   6-NN distance is ten times finer than any solid band: 12 % → 20 % at `d0/1.6` →
///   `d0/1.25`, growth 1.64; 1.59 at 4M points).
fn broken_up(k: i32, e: &ScanEntry, prev: Option<&ScanEntry>) -> bool {
    let broken = |e: &ScanEntry| e.hole_fraction > STOP_HOLE_FRACTION;
    if k > 0 {
        return broken(e);
    }
    broken(e)
        && prev.is_some_and(|p| broken(p) && e.hole_fraction >= STOP_HOLE_GROWTH * p.hole_fraction)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A noisy circle: `n` points, Gaussian-like noise (sum of four uniforms) of `sigma`.
    fn noisy_circle(n: usize, sigma: f64) -> Vec<Point> {
        let mut lcg = crate::test_util::Lcg(7);
        let mut rnd = || lcg.next_f64();
        (0..n)
            .map(|_| {
                let t = std::f64::consts::TAU * rnd();
                let e: f64 = (0..4).map(|_| rnd() - 0.5).sum::<f64>() * sigma * 3f64.sqrt();
                let r = 0.35 + e;
                Point::new(0.5 + r * t.cos(), 0.5 + r * t.sin())
            })
            .collect()
    }

    /// [`choose_depth`] with default parameters for points in the unit square.
    fn choose_in_unit_box(pts: &[Point]) -> DepthChoice {
        let ext = Point::new(1.0, 1.0);
        let buckets = BucketGrid::new(pts);
        let est = crate::stages::estimate::estimate_in(&buckets, pts, ext);
        choose_depth(&buckets, ext, &Params::default(), &est)
    }

    #[test]
    fn dense_noisy_band_gets_a_solid_grid_and_the_scan_stops_early() {
        // 1M points with 4 % noise: d0 (from the 6-NN distance) is far finer than any grid on
        // which the band is solid ...
        let pts = noisy_circle(1_000_000, 0.04);
        let c = choose_in_unit_box(&pts);
        let chosen = c.scan.iter().find(|e| e.depth == c.depth).unwrap();
        assert!(chosen.hole_fraction < MAX_HOLE_FRACTION, "{c:?}");
        assert!(c.depth < c.d0 / 2, "{c:?}");
        // ... coarser than the fixed scan range reaches: the extension found it.
        let coarsest_fixed = (c.d0 as f64 * 1.25f64.powi(SCAN_STEPS.0)).round() as usize;
        assert!(c.depth < coarsest_fixed, "{c:?}");
        // Nothing is measured beyond the first broken-up scale finer than d0.
        let broken = c
            .scan
            .iter()
            .position(|e| e.depth > c.d0 && e.hole_fraction > STOP_HOLE_FRACTION)
            .unwrap_or(c.scan.len() - 1);
        assert_eq!(broken + 1, c.scan.len(), "{c:?}");
        // Here the holes multiply by d0: the scan stops there at the latest, after two
        // broken-up scales, the second with the holes grown by STOP_HOLE_GROWTH.
        let n = c.scan.len();
        assert!(c.scan[n - 1].depth <= c.d0, "{c:?}");
        let (a, b) = (&c.scan[n - 2], &c.scan[n - 1]);
        assert!(a.hole_fraction > STOP_HOLE_FRACTION, "{c:?}");
        assert!(
            b.hole_fraction >= STOP_HOLE_GROWTH * a.hole_fraction,
            "{c:?}"
        );
    }

    #[test]
    fn holes_that_do_not_multiply_do_not_stop_the_scan_below_d0() {
        let e = |holes: f64| ScanEntry {
            depth: 10,
            min_points: 1,
            segments: 1,
            large_segments: 1,
            hole_fraction: holes,
            signal_points: 100.0,
            cells: 1000,
        };
        // A spiral's merged turns: many holes, about as many at the next scale.
        assert!(!broken_up(-3, &e(0.118), Some(&e(0.115))));
        // Sampling holes multiplying with the cells.
        assert!(broken_up(-1, &e(0.195), Some(&e(0.119))));
        // Not broken up at the scale before: go on.
        assert!(!broken_up(-1, &e(0.2), Some(&e(0.05))));
        // Finer than d0 the first broken-up scale stops the scan.
        assert!(broken_up(1, &e(0.12), Some(&e(0.01))));
        assert!(!broken_up(1, &e(0.05), None));
    }

    #[test]
    fn without_a_stable_scale_the_finest_solid_one_with_the_fewest_segments_is_taken() {
        // The scan of a CJK glyph with 1 % noise and 50 % outliers (a `recurve synth` seed of
        // the shared case's truth): large segments 1, 1, 1, 1, 2, 1, 3, 5 at d = 18–86; the
        // two solid scales (44 and 55) each differ from the next finer one.
        let rows = [
            (18, 1, 0.041, 5134.0),
            (22, 1, 0.044, 5098.0),
            (28, 1, 0.035, 5138.0),
            (35, 1, 0.027, 5048.0),
            (44, 2, 0.0, 4974.0),
            (55, 1, 0.006, 4976.0),
            (68, 3, 0.018, 4832.0),
            (86, 5, 0.042, 4784.0),
        ];
        let mut scan: Vec<ScanEntry> = rows
            .iter()
            .map(|&(depth, large, holes, signal)| ScanEntry {
                depth,
                min_points: 5,
                segments: large,
                large_segments: large,
                hole_fraction: holes,
                signal_points: signal,
                cells: 1000,
            })
            .collect();
        let solid = ScanEntry::solid;
        assert_eq!(choose(&scan, 107, solid), (55, DepthRule::FinestSolid));
        // With the finer scale agreeing, the stable rule takes it as before.
        scan[6].large_segments = 1;
        assert_eq!(choose(&scan, 107, solid), (55, DepthRule::FinestStable));
        // Without a solid scale, the coarsest scale with the most signal.
        for e in &mut scan {
            e.hole_fraction = 0.03;
        }
        assert_eq!(choose(&scan, 107, solid), (28, DepthRule::MostSignal));
    }

    /// A scale of one large segment with `holes` filled pin-holes of its `cells`.
    fn entry(depth: usize, holes: usize, cells: usize) -> ScanEntry {
        ScanEntry {
            depth,
            min_points: 1,
            segments: 1,
            large_segments: 1,
            hole_fraction: holes as f64 / cells as f64,
            signal_points: 1000.0,
            cells,
        }
    }

    #[test]
    fn pin_holes_within_sampling_error_of_the_bound_count_as_solid_within_error() {
        let e = |holes, cells| entry(16, holes, cells);
        // 2 of 117 cells (1.7 %): over the bound, but P(Poisson(1.17) ≥ 2) = 0.33.
        assert!(!e(2, 117).solid());
        assert!(e(2, 117).solid_within_error());
        // 4 of 117: P(Poisson(1.17) ≥ 4) = 0.03, significantly over.
        assert!(!e(4, 117).solid_within_error());
        // The same 1.7 % of 2000 cells: 34 against 20 expected, P = 0.002.
        assert!(!e(34, 2000).solid_within_error());
        // Under the bound: solid either way.
        assert!(e(1, 117).solid() && e(1, 117).solid_within_error());
        // No cells: not solid.
        assert!(!e(0, 0).solid_within_error());
    }

    #[test]
    fn the_finer_candidate_is_the_rules_choice_with_finer_holes_within_error() {
        // A scan whose finer scales have 2 pin-holes of about 120 cells and 3 of 180: the
        // plain test stops at d = 20, within error the rules go on to 31 (stable with 39).
        let rows = [
            (16, 0, 100),
            (20, 0, 117),
            (25, 2, 120),
            (31, 3, 180),
            (39, 60, 400),
        ];
        let scan: Vec<ScanEntry> = rows.iter().map(|&(d, h, c)| entry(d, h, c)).collect();
        assert_eq!(choose(&scan, 40, ScanEntry::solid).0, 20);
        assert_eq!(finer_candidate(&scan, 40, 20), Some(31));
        // Scales coarser than the choice are not candidates: with the choice at 31, only 39
        // is tested within error (and fails), so the rules choose 20 again, no candidate.
        assert_eq!(finer_candidate(&scan, 40, 31), None);
    }

    #[test]
    fn a_candidate_is_kept_with_the_same_curves_or_a_clearly_better_fit() {
        let check = |curves: (usize, usize), gain: f64, z: f64| FinerSolidCheck {
            first_depth: 20,
            depth: 25,
            first_curves: (1, 1),
            curves: Some(curves),
            scored: 4000,
            first_loglik: Some(-1000.0),
            loglik: Some(-1000.0 + gain),
            z: Some(z),
            kept: false,
        };
        // The same curves: kept unless significantly worse.
        assert!(check((1, 1), -5.0, -1.0).accepts());
        assert!(!check((1, 1), -60.0, -2.5).accepts());
        // Other curves: kept only past Stage 14's margins (here 0.02 · 4000 = 80 < 100
        // nats, and z ≥ 3).
        assert!(check((1, 0), 150.0, 5.0).accepts());
        assert!(!check((1, 0), 90.0, 5.0).accepts());
        assert!(!check((1, 0), 150.0, 2.0).accepts());
        assert!(!check((6, 1), -900.0, -20.0).accepts());
        // No curves on either side, or a failed run: never.
        assert!(!check((0, 0), 150.0, 5.0).accepts());
        let failed = FinerSolidCheck {
            curves: None,
            ..check((1, 1), 0.0, 0.0)
        };
        assert!(!failed.accepts());
    }

    #[test]
    fn sparse_samples_keep_the_scan_range() {
        // 40 clean points on the circle: no scale passes the hole test, and the coarse
        // extension must not kick in (no solid band at the coarse end).
        let pts: Vec<Point> = (0..40)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / 40.0;
                Point::new(0.5 + 0.35 * t.cos(), 0.5 + 0.35 * t.sin())
            })
            .collect();
        let c = choose_in_unit_box(&pts);
        let coarsest = c.scan.first().unwrap().depth;
        assert!(coarsest >= (c.d0 as f64 * 1.25f64.powi(SCAN_STEPS.0)).round() as usize - 1);
        assert!(c.depth >= DEPTH_RANGE.0 * 2, "{c:?}");
    }
}

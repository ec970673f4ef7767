//! [`Pipeline`]: the stages of ALGORITHM.md §1 chained, every output kept in a
//! [`Reconstruction`].

use crate::error::{Error, InvariantError, Result};
use crate::geom::bucket_grid::BucketGrid;
use crate::geom::{BBox, Point, Polyline};
use crate::limits::{self, ResourceEstimate};
use crate::metrics::curveset::CurveSet as Nearest;
use crate::params::Params;
use crate::stages::boundary::{self, Boundaries};
use crate::stages::bridge::{self, Bridges};
use crate::stages::components::{self, Components};
use crate::stages::density::{self, DepthChoice, DepthRule, FinerSolidCheck};
use crate::stages::doubled::{self, DoubledBands};
use crate::stages::estimate::{self, Estimates};
use crate::stages::gaps::{self, GapReport};
use crate::stages::grid::{self, OccupancyGrid};
use crate::stages::interpolate::{self, InterpolationReport};
use crate::stages::junction::{self, JunctionCheck};
use crate::stages::medial_axis::{self, Skeleton};
use crate::stages::normalize::{self, Normalized};
use crate::stages::partition::{self, Paths};
use crate::stages::polish::{self, PolishReport};
use crate::stages::polygon;
use crate::stages::projection::{self, CurveSet, InitialCurves};
use crate::stages::prune::{self, PrunedSkeleton};
use crate::stages::resolution::{self, ResolutionCheck};
use crate::stages::ridge::{self, RidgeCheck, RidgeSplit};
use crate::stages::ring::{self, RingFit};
use crate::stages::smooth::{self, SmoothedBoundaries};
use crate::stages::stray::{self, StrayReport};
use crate::stages::untangle;
use crate::stages::{corners, normals};
use std::time::Instant;

/// The values actually used for the paper's parameters (derived ones included).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct UsedParams {
    /// `d`, cells per unit-box side.
    pub depth: usize,
    /// `τ`, minimum cells per segment.
    pub tau: f64,
    /// `ξ`, branch length in cells.
    pub xi: f64,
    /// `n`, normal-filter passes.
    pub iterations: usize,
    /// Enclosed holes below this many cells were filled.
    pub fill_holes_below: f64,
    /// Minimum points per valid cell.
    pub min_points: u32,
    /// Estimated background (outlier) points per cell.
    pub background_rate: f64,
    /// Cell side in input units.
    pub cell_size: f64,
    /// `true` when `d` was derived from the data.
    pub depth_auto: bool,
    /// The rule of the density scan that chose `d` (`None` when `d` was given).
    pub depth_rule: Option<DepthRule>,
    /// What the data says about itself (unit-box lengths; multiply by
    /// [`UsedParams::unit`] for input units).
    pub estimates: Estimates,
    /// One unit-box length in input units.
    pub unit: f64,
    /// Every parameter, as given (unset ones as `null`).
    pub all: Params,
}

/// Wall time of each stage, in seconds.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct StageTimes {
    /// Stage 1.
    pub normalize: f64,
    /// The estimates ([`estimate`]) and the automatic `d` (only the estimates when `d` was
    /// given).
    pub density: f64,
    /// Stage 2.
    pub grid: f64,
    /// Stage 2b.
    pub bridge: f64,
    /// Stage 3.
    pub components: f64,
    /// Stage 4.
    pub boundary: f64,
    /// Stage 5.
    pub smooth: f64,
    /// Stage 6.
    pub skeleton: f64,
    /// Stage 7.
    pub prune: f64,
    /// Stage 8.
    pub partition: f64,
    /// Stage 9.
    pub projection: f64,
    /// Stage 9b.
    pub refit: f64,
    /// Stage 10.
    pub feature: f64,
    /// Stage 10b.
    pub corners: f64,
    /// Stage 10g (runs after 10b).
    #[serde(default)]
    pub gaps: f64,
    /// Stage 10e (runs after 10g).
    #[serde(default)]
    pub polygon: f64,
    /// Stage 10c.
    pub interpolate: f64,
    /// Stage 10f.
    #[serde(default)]
    pub polish: f64,
    /// Stage 10d.
    #[serde(default)]
    pub untangle: f64,
    /// Stage 11.
    pub output: f64,
    /// The first pass, when Stage 2c ran a second one (the other fields are the second's).
    #[serde(default)]
    pub first_pass: f64,
    /// Stage 13b: the stray-curve test.
    #[serde(default)]
    pub stray: f64,
    /// Stage 14: the first pass's score and every finer pass with its score (where a finer
    /// pass was kept, the stage fields above are its own).
    #[serde(default)]
    pub resolution: f64,
    /// Stage 12: the doubled-band test and any split's reruns.
    #[serde(default)]
    pub doubled: f64,
    /// Stage 13: the ring fit and both candidates' scores.
    #[serde(default)]
    pub ring: f64,
    /// Stage 2c's check: the unsplit run at the result's `d` and both runs' scores.
    #[serde(default)]
    pub ridge_check: f64,
    /// Stage 14b: the finer passes tried where curves meet at an end among outliers.
    #[serde(default)]
    pub junction: f64,
    /// Stage 14a: the run at the density scan's finer candidate.
    #[serde(default)]
    pub finer_solid: f64,
    /// All stages (both passes).
    pub total: f64,
}

/// Counts describing a run.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct Stats {
    /// Points given.
    pub input_points: usize,
    /// Grid cells along x (padding included).
    pub grid_nx: usize,
    /// Grid cells along y (padding included).
    pub grid_ny: usize,
    /// Occupied cells.
    pub occupied_cells: usize,
    /// Sampling gaps linked (Stage 2b).
    pub links: usize,
    /// Segments kept.
    pub segments_kept: usize,
    /// Segments removed as outliers.
    pub segments_removed: usize,
    /// Input points discarded as outliers (in removed segments or in cells below the
    /// minimum count).
    pub outlier_points: usize,
    /// Void cells filled as small holes (the sampling gaps included).
    pub filled_hole_cells: usize,
    /// Of those, the cells of larger voids filled as sampling gaps (Stage 3).
    #[serde(default)]
    pub filled_gap_cells: usize,
    /// Contours traced (outer + holes).
    pub contours: usize,
    /// Skeleton vertices before pruning.
    pub skeleton_vertices: usize,
    /// Skeleton vertices after pruning.
    pub skeleton_vertices_pruned: usize,
    /// Skeleton paths.
    pub paths: usize,
    /// Skeleton vertices whose circular neighbourhood was empty.
    pub empty_neighbourhoods: usize,
    /// Corners restored (Stage 10b).
    pub corners_restored: usize,
    /// Of [`corners_restored`](Self::corners_restored), those found between straight pieces of
    /// the points (see [`crate::stages::pieces`]).
    #[serde(default)]
    pub piece_corners: usize,
    /// Of [`corners_restored`](Self::corners_restored), acute ones whose apex the two-ray
    /// model fitted to the points moved (see [`crate::stages::corners::CornerParams::ray_apex`]).
    #[serde(default)]
    pub ray_apexes: usize,
    /// Open ends extended (Stage 10b).
    pub ends_extended: usize,
    /// Noisy open ends moved back to where their samples put them: by likelihood where no
    /// outliers are near, else by the counts (Stage 10b).
    pub ends_trimmed: usize,
    /// Noisy open ends carried on to the last sample ahead (Stage 10b).
    #[serde(default)]
    pub ends_reached: usize,
    /// Pairs of open ends joined across small gaps (Stage 10b).
    pub ends_linked: usize,
    /// Crossings joined into through-curves (Stage 10b, [`crate::stages::crossing`]).
    #[serde(default)]
    pub crossings_joined: usize,
    /// T-junctions straightened (Stage 10b, [`crate::stages::crossing::join_tees`]).
    #[serde(default)]
    pub tees_joined: usize,
    /// Short links between junctions removed (Stage 10b, [`crate::stages::corners::drop_links`]).
    #[serde(default)]
    pub links_dropped: usize,
    /// Of [`links_dropped`](Self::links_dropped), those removed for want of points along
    /// them rather than for being short (Stage 10b, [`crate::stages::corners::LINK_SUPPORT`]).
    #[serde(default)]
    pub links_unsupported: usize,
    /// Short spurs removed (Stage 10b).
    pub spurs_dropped: usize,
    /// Spurs removed for want of points along them (Stage 10b,
    /// [`crate::stages::corners::drop_unsupported_spurs`]).
    #[serde(default)]
    pub spurs_unsupported: usize,
    /// Open ends joined across long gaps on the input points' evidence (Stage 10g,
    /// [`crate::stages::gaps`]).
    #[serde(default)]
    pub gaps: GapReport,
    /// Small self-crossings of the curves undone (Stage 10d, [`crate::stages::untangle`]).
    #[serde(default)]
    pub self_crossings_undone: usize,
    /// Curves refitted as polygons (Stage 10e, [`crate::stages::polygon`]).
    #[serde(default)]
    pub polygons: usize,
    /// The local quadratic polish (Stage 10f, [`crate::stages::polish`]); `None` where it did
    /// not run (clean samples, no noise width, or switched off).
    #[serde(default)]
    pub polish: Option<PolishReport>,
    /// Closed curves split into two (Stage 12, [`crate::stages::doubled`]).
    #[serde(default)]
    pub doubled_split: usize,
    /// Stage 12's tests (the curves the two-band model fitted better than its penalty) and
    /// splits.
    #[serde(default)]
    pub doubled: DoubledBands,
    /// Stage 13b: the output curves tested against the background the curves leave
    /// unexplained, and those dropped.
    #[serde(default)]
    pub stray: StrayReport,
    /// Stage 14a: the run at the density scan's finer candidate, where the scan had one
    /// ([`density::FinerSolidCheck`]); where it was kept, the stages are its run's.
    #[serde(default)]
    pub finer_solid: Option<FinerSolidCheck>,
    /// Stage 14: the finer grids tried and their scores, when the stage scored the first
    /// pass.
    #[serde(default)]
    pub resolution: Option<ResolutionCheck>,
    /// Stage 13: the ring fitted and both candidates' scores, when the stage ran.
    #[serde(default)]
    pub ring: Option<RingFit>,
    /// Stage 2c: the ridge split of the second pass, if one ran (its points are in
    /// `outlier_points` too).
    pub ridge: Option<RidgeSplit>,
    /// Stage 2c's check of the split against the unsplit run at the same `d`, where it ran
    /// ([`ridge::RidgeParams::check`]); where the unsplit run won, `ridge` is `None` and the
    /// stages are that run's.
    #[serde(default)]
    pub ridge_check: Option<RidgeCheck>,
    /// Stage 14b: the ends of the result's open curves and the finer grids tried, where the
    /// stage ran ([`junction`]); where a finer grid was kept, the stages are its run's.
    #[serde(default)]
    pub junction: Option<JunctionCheck>,
    /// Stage 10c: whether the samples were clean and the curves run through them.
    pub interpolation: InterpolationReport,
    /// Output curves.
    pub curves: usize,
    /// Time and memory estimate made before the grid was built (see [`crate::limits`]).
    pub estimate: ResourceEstimate,
    /// Wall time per stage.
    pub seconds: StageTimes,
}

/// Every stage's output of one run. Stage outputs are in unit-box coordinates; `curves` is in
/// the input's coordinates.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Reconstruction {
    /// The parameters used.
    pub params: UsedParams,
    /// The automatic choice of `d`, when it was made.
    pub depth_choice: Option<DepthChoice>,
    /// Stage 1.
    pub normalized: Normalized,
    /// Stage 2.
    pub grid: OccupancyGrid,
    /// Stage 2b.
    pub bridges: Bridges,
    /// Stage 3.
    pub components: Components,
    /// Stage 4.
    pub boundaries: Boundaries,
    /// Stage 5.
    pub smoothed: SmoothedBoundaries,
    /// Stage 6.
    pub skeleton: Skeleton,
    /// Stage 7.
    pub pruned: PrunedSkeleton,
    /// Stage 8.
    pub paths: Paths,
    /// Stage 9.
    pub initial: InitialCurves,
    /// Stage 9b: the initial curves refitted to the points (unit-box coordinates).
    pub refit_curves: CurveSet,
    /// Stage 10 (unit-box coordinates).
    pub smoothed_curves: CurveSet,
    /// Stage 10b: corners restored, open ends extended (unit-box coordinates).
    pub refined_curves: CurveSet,
    /// Stage 10g: open ends joined across long gaps where the points run along the join
    /// (unit-box coordinates; the others as in `refined_curves`).
    pub gap_curves: CurveSet,
    /// Stage 10e: straight-sided curves refitted as polygons (unit-box coordinates; the
    /// others as in `gap_curves`).
    pub polygon_curves: CurveSet,
    /// Stages 10c, 10f and 10d: through the samples when they are clean, polished to local
    /// quadratic fits of the points otherwise (polygons and corner apexes as in
    /// `polygon_curves`), small self-crossings undone (unit-box coordinates).
    pub final_curves: CurveSet,
    /// What Stage 10c measured and did.
    pub interpolation: InterpolationReport,
    /// Stage 11: the result, in input coordinates (with Stage 12's splits: a split curve is
    /// replaced by the two curves of its reruns, appended at the end).
    pub curves: Vec<Polyline>,
    /// Counts and timings.
    pub stats: Stats,
}

impl Reconstruction {
    /// Stage 9b's noise width in input units, where the samples are noisy: `None` where it is
    /// unknown, not positive or not finite, or where Stage 10c ran the curves through clean
    /// samples (their offsets from the curves are all about zero). Stages 12, 13b and 14
    /// measure against it.
    fn noise_sigma(&self) -> Option<f64> {
        let sigma = self
            .normalized
            .transform
            .inverse_len(self.params.estimates.noise_width?);
        (sigma > 0.0
            && sigma.is_finite()
            && !self.interpolation.applied
            && !self.interpolation.crust)
            .then_some(sigma)
    }

    /// Runs every stage output's `validate`; used by the tests after every run.
    pub fn validate(&self) -> Result<(), crate::InvariantError> {
        self.grid.validate()?;
        self.components.validate()?;
        self.boundaries.validate()?;
        self.smoothed.validate()?;
        self.skeleton.validate()?;
        self.pruned.validate(&self.skeleton)?;
        self.paths.validate(&self.pruned)?;
        self.initial.skeleton.validate("projection")?;
        self.initial.curves.validate("projection")?;
        self.refit_curves.validate("refit")?;
        self.smoothed_curves.validate("feature")?;
        self.refined_curves.validate("corners")?;
        self.gap_curves.validate("gaps")?;
        self.polygon_curves.validate("polygon")?;
        self.final_curves.validate("interpolate")?;
        for c in &self.curves {
            if c.points.iter().any(|p| !p.is_finite()) {
                return Err(crate::InvariantError::new(
                    "output",
                    "non-finite output point",
                ));
            }
        }
        Ok(())
    }
}

/// Margin, in grid cells, by which output curves may leave the input's bounding box (see
/// [`Reconstruction::check_output`]): one cell of grid padding, in which the medial axis of a
/// band along the box edge can lie, plus corner restoration and open-end extension, which
/// extend fitted lines by up to a few cells. Measured: the fuzzing and property tests of issue 7
/// and the shared cases never exceeded this.
pub const OUTPUT_MARGIN_CELLS: f64 = 4.0;

impl Reconstruction {
    /// Checks the properties every result has, against the `points` it was computed from:
    /// every output coordinate is finite and inside the points' bounding box padded by
    /// [`OUTPUT_MARGIN_CELLS`] cells ([`UsedParams::cell_size`]); every curve has at least 2
    /// vertices and no zero-length edge; a closed curve has at least 3 distinct vertices; the
    /// point counts of `stats` add up (kept + outliers = input). Used by the fuzz targets and
    /// the property tests.
    pub fn check_output(&self, points: &[Point]) -> Result<(), InvariantError> {
        let e = |m: String| Err(InvariantError::new("output", m));
        let Some(bbox) = crate::BBox::of(points) else {
            return e("no input points".into());
        };
        let pad = OUTPUT_MARGIN_CELLS * self.params.cell_size;
        for (k, c) in self.curves.iter().enumerate() {
            if c.points.len() < 2 {
                return e(format!("curve {k} has {} vertices", c.points.len()));
            }
            for q in &c.points {
                if !q.is_finite() {
                    return e(format!("curve {k} has a non-finite vertex"));
                }
                let out = (bbox.min.x - q.x)
                    .max(q.x - bbox.max.x)
                    .max(bbox.min.y - q.y)
                    .max(q.y - bbox.max.y);
                if out > pad {
                    return e(format!(
                        "curve {k}: vertex ({}, {}) is {out} outside the input box, \
                         margin {pad}",
                        q.x, q.y
                    ));
                }
            }
            if let Some((a, _)) = c.edges().find(|(a, b)| a == b) {
                return e(format!(
                    "curve {k} has a zero-length edge at ({}, {})",
                    a.x, a.y
                ));
            }
            if c.closed {
                let mut distinct = c.points.clone();
                distinct.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
                distinct.dedup();
                if distinct.len() < 3 {
                    return e(format!(
                        "closed curve {k} has {} distinct vertices",
                        distinct.len()
                    ));
                }
            }
        }
        let s = &self.stats;
        let kept: usize = self.components.segments.iter().map(|g| g.points).sum();
        if s.input_points != points.len() || kept + s.outlier_points != s.input_points {
            return e(format!(
                "stats: {} input points, {kept} kept + {} outliers, {} given",
                s.input_points,
                s.outlier_points,
                points.len()
            ));
        }
        if s.curves != self.curves.len() {
            return e(format!(
                "stats: {} curves, {} output",
                s.curves,
                self.curves.len()
            ));
        }
        Ok(())
    }
}

/// Above this many points, Stage 2c's decision reads the noise width from a thinned sample
/// of about this many points (see `run_pass`).
const NOISE_PROBE_POINTS: usize = 250_000;

/// The output curves indexed for nearest-curve queries, sampled every half noise width
/// `sigma`: the query tests the segments of the nearest samples and their neighbours, so the
/// samples must be about as fine as the segments. At most `doubled::MAX_SAMPLES` of them in
/// all (the width can be tiny). Also returns the step.
fn nearest_set(curves: &[Polyline], sigma: f64) -> (Nearest, f64) {
    let length: f64 = curves.iter().map(Polyline::length).sum();
    let step = (0.5 * sigma).max(length / doubled::MAX_SAMPLES);
    (Nearest::new(curves, step), step)
}

/// The longest curve of a run on `points`, when it is closed (`only`: and the only one), and
/// the points the run discarded as outliers.
fn closed_curve_of(
    rerun: &Pipeline,
    points: &[Point],
    only: bool,
) -> std::result::Result<(Polyline, usize), String> {
    let rec = rerun
        .run(points)
        .map_err(|e| format!("a rerun failed: {e}"))?;
    if only && rec.curves.len() != 1 {
        return Err(format!("a rerun returned {} curves", rec.curves.len()));
    }
    let longest = rec
        .curves
        .into_iter()
        .max_by(|a, b| a.length().total_cmp(&b.length()))
        .ok_or("a rerun returned no curve")?;
    if !longest.closed {
        return Err("a rerun's curve is open".into());
    }
    Ok((longest, rec.stats.outlier_points))
}

/// Steps 1–3 of Stage 12 ([`doubled`]) on one curve's band points, split by the windows'
/// midlines into `left` and `right`: the two closed curves and the points the second runs
/// discarded as outliers, or why not. `step`: the curves' sampling step for the nearest-curve
/// query.
fn split_band(
    rerun: &Pipeline,
    left: &[Point],
    right: &[Point],
    step: f64,
) -> std::result::Result<([Polyline; 2], usize), String> {
    let first = [
        closed_curve_of(rerun, left, false)?.0,
        closed_curve_of(rerun, right, false)?.0,
    ];
    let pair = Nearest::new(&first, step);
    let both: Vec<Point> = left.iter().chain(right).copied().collect();
    let mut sides = [Vec::new(), Vec::new()];
    for (hit, &q) in pair.query(&both).iter().zip(&both) {
        sides[pair.arc_position(hit.seg, hit.t).0].push(q);
    }
    let (a, out_a) = closed_curve_of(rerun, &sides[0], true)?;
    let (b, out_b) = closed_curve_of(rerun, &sides[1], true)?;
    Ok(([a, b], out_a + out_b))
}

/// Runs `stage` on `rec` (it may replace the record by one of its reruns) and records its
/// wall time in the `slot` of the record it leaves, and in the total.
fn timed(
    rec: &mut Reconstruction,
    slot: fn(&mut StageTimes) -> &mut f64,
    stage: impl FnOnce(&mut Reconstruction),
) {
    let t0 = Instant::now();
    stage(rec);
    let seconds = t0.elapsed().as_secs_f64();
    *slot(&mut rec.stats.seconds) = seconds;
    rec.stats.seconds.total += seconds;
}

/// Replaces `rec` by `rerun`, a run of a check after the first pass (Stage 14's finer pass,
/// Stage 2c's unsplit run, Stage 14b's finer pass), whose stages and `d` are then the
/// result's. What ran before that check stays the first run's: the parameters as given, the
/// records and times of the checks already run, the total time. `depth_rule`: how the kept
/// `d` was chosen.
fn adopt(rec: &mut Reconstruction, mut rerun: Reconstruction, depth_rule: Option<DepthRule>) {
    rerun.params.all = std::mem::take(&mut rec.params.all);
    rerun.params.depth_rule = depth_rule;
    rerun.stats.finer_solid = rec.stats.finer_solid.take();
    rerun.stats.seconds.finer_solid = rec.stats.seconds.finer_solid;
    rerun.stats.resolution = rec.stats.resolution.take();
    rerun.stats.ridge_check = rec.stats.ridge_check.take();
    rerun.stats.seconds.resolution = rec.stats.seconds.resolution;
    rerun.stats.seconds.ridge_check = rec.stats.seconds.ridge_check;
    rerun.stats.seconds.total = rec.stats.seconds.total;
    *rec = rerun;
}

/// Whether Stage 13's model (a ring or a chain) replaced the grid's curves in `rec`.
fn modelled(rec: &Reconstruction) -> bool {
    rec.stats
        .ring
        .as_ref()
        .is_some_and(|r| r.choice != ring::ModelChoice::Curves)
}

/// What an earlier pass hands to the next: to the second pass of the ridge split (Stage 2c,
/// with its grid and ridge job), or to a finer pass of Stage 14 (a new `d`, neither).
struct FirstPass {
    normalized: Normalized,
    estimates: estimate::Estimates,
    depth: usize,
    depth_choice: Option<DepthChoice>,
    /// The first pass's grid (the same `d` and points), before the split.
    grid: Option<OccupancyGrid>,
    /// The ridge split's radius, noise width in cells, and the first pass's time.
    ridge: Option<(usize, f64, f64)>,
}

impl FirstPass {
    /// What a whole new run at `depth` keeps of `rec` (Stage 14's finer passes, Stage 2c's
    /// check): its normalization, estimates and density scan, no grid and no ridge job.
    fn again(rec: &Reconstruction, depth: usize) -> FirstPass {
        FirstPass {
            normalized: rec.normalized.clone(),
            estimates: rec.params.estimates.clone(),
            depth,
            depth_choice: rec.depth_choice.clone(),
            grid: None,
            ridge: None,
        }
    }
}

/// The reconstruction pipeline with fixed parameters.
#[derive(Clone, Debug, Default)]
pub struct Pipeline {
    params: Params,
}

impl Pipeline {
    /// Creates a pipeline.
    pub fn new(params: Params) -> Self {
        Pipeline { params }
    }

    /// The parameters.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// Reconstructs curves from `points` (input coordinates).
    ///
    /// Errors: [`Error::InvalidParam`] for a parameter out of range, [`Error::TooManyPoints`]
    /// beyond [`GridParams::max_points`](crate::GridParams::max_points) and
    /// [`Error::GridTooLarge`] beyond [`GridParams::max_cells`](crate::GridParams::max_cells)
    /// (both before anything of that size is allocated), and the errors of
    /// [`normalize::normalize`] for unusable points. Never panics on any input.
    pub fn run(&self, points: &[Point]) -> Result<Reconstruction> {
        let mut rec = self.run_from(points, None)?;
        if self.params.resolution.finer_solid && self.params.grid.depth.is_none() {
            timed(
                &mut rec,
                |t| &mut t.finer_solid,
                |rec| self.check_finer_solid(rec, points),
            );
        }
        if self.params.resolution.enabled && self.params.grid.depth.is_none() {
            timed(
                &mut rec,
                |t| &mut t.resolution,
                |rec| self.check_resolution(rec, points),
            );
        }
        if self.params.ridge.check && rec.stats.ridge.is_some() {
            timed(
                &mut rec,
                |t| &mut t.ridge_check,
                |rec| self.check_ridge(rec, points),
            );
        }
        if self.params.junction.enabled && self.params.grid.depth.is_none() {
            timed(
                &mut rec,
                |t| &mut t.junction,
                |rec| self.check_junctions(rec, points),
            );
        }
        Ok(rec)
    }

    /// Stage 14a ([`density::FinerSolidCheck`]): where the density scan has a finer candidate
    /// (its pin-holes within sampling error of the bound), runs the pipeline there, through
    /// Stage 13, and keeps that run where its curves are as many, as many of them closed, as
    /// the first pass's and explain the points not significantly worse, or where they differ
    /// and explain the points better by Stage 14's margins ([`FinerSolidCheck::accepts`]).
    fn check_finer_solid(&self, rec: &mut Reconstruction, points: &[Point]) {
        let Some(depth) = rec.depth_choice.as_ref().and_then(|c| c.finer_solid) else {
            return;
        };
        // Where Stage 13's model replaced the curves, the candidate's run fits it again and
        // ends with the same model (as for Stage 14).
        if modelled(rec) {
            return;
        }
        let shape = |r: &Reconstruction| {
            let closed = r.curves.iter().filter(|c| c.closed).count();
            (r.curves.len(), closed)
        };
        let run = self
            .run_from(points, Some(FirstPass::again(rec, depth)))
            .ok();
        let mut check = FinerSolidCheck {
            first_depth: rec.params.depth,
            depth,
            first_curves: shape(rec),
            curves: run.as_ref().map(shape),
            scored: 0,
            first_loglik: None,
            loglik: None,
            z: None,
            kept: false,
        };
        if let (Some(sigma), Some((scored, area)), Some(r)) = (
            rec.noise_sigma(),
            resolution::scored_points(points),
            run.as_ref(),
        ) {
            check.scored = scored.len();
            let a = resolution::score(&scored, &rec.curves, sigma, area);
            let b = resolution::score(&scored, &r.curves, sigma, area);
            check.first_loglik = a.as_ref().map(|a| a.0.loglik);
            check.loglik = b.as_ref().map(|b| b.0.loglik);
            check.z = a.zip(b).and_then(|(a, b)| resolution::vuong(&b.1, &a.1));
        }
        if let (true, Some(run)) = (check.accepts(), run) {
            check.kept = true;
            adopt(rec, run, Some(DepthRule::FinerSolidWithinError));
        }
        rec.stats.finer_solid = Some(check);
    }

    /// Stage 2c's check ([`ridge`], "The split checked against the points"): where Stage 1
    /// expects no background and the result (after Stage 14) took the ridge split, runs the
    /// pipeline again at the same `d` without it, through Stage 13, and keeps the run whose
    /// curves explain the points better by Stage 13's likelihood.
    fn check_ridge(&self, rec: &mut Reconstruction, points: &[Point]) {
        // Among outliers the likelihood rewards curves run through clumps of them (Stage 14's
        // module doc); and the speed benchmark's million points (10 % outliers) would pay a
        // second full run. The split stays as it is there.
        if rec.params.estimates.background_density > 0.0 {
            return;
        }
        // With the noise over `CHECK_MAX_NOISE_CELLS` cells the counts resolve the band's
        // profile and the split stood on every run measured.
        if rec
            .stats
            .ridge
            .as_ref()
            .is_none_or(|r| r.noise_cells >= ridge::CHECK_MAX_NOISE_CELLS)
        {
            return;
        }
        let Some(sigma) = rec.noise_sigma() else {
            return;
        };
        let Some((scored, area)) = resolution::scored_points(points) else {
            return;
        };
        let Some((split, split_points)) = resolution::score(&scored, &rec.curves, sigma, area)
        else {
            return;
        };
        let mut unsplit = self.clone();
        unsplit.params.ridge.enabled = false;
        let other = unsplit
            .run_from(points, Some(FirstPass::again(rec, rec.params.depth)))
            .ok();
        let score = other
            .as_ref()
            .and_then(|o| resolution::score(&scored, &o.curves, sigma, area));
        let mut check = RidgeCheck {
            depth: rec.params.depth,
            scored: scored.len(),
            split_loglik: split.loglik,
            unsplit_loglik: score.as_ref().map(|s| s.0.loglik),
            z: score
                .as_ref()
                .and_then(|s| resolution::vuong(&s.1, &split_points)),
            kept_split: true,
            split: rec.stats.ridge.clone().unwrap_or_default(),
        };
        if let (true, Some(other)) = (check.unsplit_wins(), other) {
            check.kept_split = false;
            // The unsplit run's stages replace the split one's, at the same `d`, chosen as
            // the first run's was.
            let rule = rec.params.depth_rule;
            adopt(rec, other, rule);
        }
        rec.stats.ridge_check = Some(check);
    }

    /// Stage 14b ([`junction`]): where Stage 1 measures a background and an end of an open
    /// output curve lies on another curve, runs the pipeline again at up to
    /// [`junction::STEPS`] finer scales, each through Stage 13, and keeps the finest whose
    /// curves have no junction, no more free ends and cover the first result's curves.
    fn check_junctions(&self, rec: &mut Reconstruction, points: &[Point]) {
        // Without a background Stage 14's likelihood chose the grid; Stage 13's model has no
        // ends.
        if modelled(rec) || !(rec.params.estimates.background_density > 0.0) {
            return;
        }
        let first = junction::ends(&rec.curves);
        if first.attached == 0 {
            return;
        }
        let mut check = JunctionCheck {
            first_depth: rec.params.depth,
            first,
            candidates: Vec::new(),
            chosen: rec.params.depth,
        };
        let tol = junction::COVER_CELLS * rec.params.cell_size;
        let mut depth = rec.params.depth;
        let mut kept = None;
        for step in 0..junction::STEPS + junction::MORE_STEPS {
            // Past the first steps, only while the junctions are falling (module doc).
            if step >= junction::STEPS && (kept.is_some() || !check.falling()) {
                break;
            }
            depth = resolution::next_finer(depth);
            let run = self
                .run_from(points, Some(FirstPass::again(rec, depth)))
                .ok();
            let ends = run.as_ref().map(|r| junction::ends(&r.curves));
            let coverage = run.as_ref().map(|r| {
                if r.curves.is_empty() {
                    return 0.0;
                }
                let (set, _) = nearest_set(&r.curves, tol);
                junction::coverage(&rec.curves, tol, |ps| {
                    set.query(ps).iter().map(|h| h.dist).collect()
                })
            });
            check.candidates.push(junction::Candidate {
                depth,
                ends,
                coverage,
            });
            if let (Some(run), Some(ends), Some(coverage)) = (run, ends, coverage) {
                // The finest that passes: among outliers the scan's grid is the coarser side
                // of the best one (module doc).
                if check.accepts(ends, coverage) {
                    kept = Some(run);
                }
            }
        }
        if let Some(run) = kept {
            adopt(rec, run, Some(DepthRule::FinerWithoutJunctions));
        }
        check.chosen = rec.params.depth;
        rec.stats.junction = Some(check);
    }

    /// One pass (with its ridge split) and Stages 12 and 13 on its curves.
    fn run_from(&self, points: &[Point], first: Option<FirstPass>) -> Result<Reconstruction> {
        let mut rec = self.run_pass(points, first)?;
        if self.params.doubled.enabled {
            timed(
                &mut rec,
                |t| &mut t.doubled,
                |rec| self.split_doubled(rec, points),
            );
        }
        if self.params.ring.enabled {
            timed(&mut rec, |t| &mut t.ring, |rec| self.fit_ring(rec, points));
        }
        if self.params.stray.enabled {
            timed(
                &mut rec,
                |t| &mut t.stray,
                |rec| self.drop_stray(rec, points),
            );
        }
        Ok(rec)
    }

    /// Stage 13b ([`stray`]): where Stage 1 found no background, drops the output curves
    /// whose bands hold no more points than the background the curves leave unexplained puts
    /// there.
    fn drop_stray(&self, rec: &mut Reconstruction, points: &[Point]) {
        let Some(sigma) = rec.noise_sigma() else {
            return;
        };
        if rec.curves.len() < 2 || rec.params.estimates.background_density > 0.0 {
            return;
        }
        let Some(bbox) = BBox::of(points) else {
            return;
        };
        let (set, _) = nearest_set(&rec.curves, sigma);
        let nearest: Vec<(usize, f64)> = set
            .query(points)
            .iter()
            .map(|h| (set.arc_position(h.seg, h.t).0, h.dist))
            .collect();
        let mut report = stray::test(&rec.curves, &nearest, sigma, bbox.width() * bbox.height());
        if report.dropped > 0 {
            let keep: Vec<bool> = report.tests.iter().map(|t| !t.dropped).collect();
            let curves = std::mem::take(&mut rec.curves);
            let mut joints: Vec<Point> = Vec::new();
            for (c, &k) in curves.iter().zip(&keep) {
                if !k && !c.closed {
                    joints.extend(c.points.first().copied());
                    joints.extend(c.points.last().copied());
                }
            }
            rec.curves = curves
                .into_iter()
                .zip(keep)
                .filter_map(|(c, k)| k.then_some(c))
                .collect();
            for c in &mut rec.curves {
                report.spikes += stray::unspike(c, &joints);
            }
            rec.stats.curves = rec.curves.len();
        }
        rec.stats.stray = report;
    }

    /// Stage 14 ([`resolution`]): where Stage 1 expects no background and the result's
    /// curves (after Stages 12 and 13) leave points unexplained, runs the pipeline again at
    /// finer scales, each through Stage 13, and keeps the result that explains the points
    /// best, if it beats the first by the margin.
    fn check_resolution(&self, rec: &mut Reconstruction, points: &[Point]) {
        let Some(sigma) = rec.noise_sigma() else {
            return;
        };
        // Where Stage 13's model replaced the curves, it beat the grid's curves on the same
        // likelihood; finer grids make noisier curves, and each candidate would fit the model
        // again (seconds each).
        if modelled(rec) || rec.params.estimates.background_density > 0.0 {
            return;
        }
        let Some((scored, area)) = resolution::scored_points(points) else {
            return;
        };
        let Some((first, first_points)) = resolution::score(&scored, &rec.curves, sigma, area)
        else {
            return;
        };
        let mut check = ResolutionCheck {
            scored: scored.len(),
            first_depth: rec.params.depth,
            first_loglik: first.loglik,
            first_background: ring::scheduled_em_background(&scored, &rec.curves, sigma, area)
                .unwrap_or(first.background),
            candidates: Vec::new(),
            chosen: rec.params.depth,
        };
        if !check.fired() {
            rec.stats.resolution = Some(check);
            return;
        }
        let mut passes = Vec::new();
        let mut try_depth = |depth: usize, check: &mut ResolutionCheck| {
            let run = self
                .run_from(points, Some(FirstPass::again(rec, depth)))
                .ok();
            let s = run
                .as_ref()
                .and_then(|r| resolution::score(&scored, &r.curves, sigma, area));
            check.candidates.push(resolution::Candidate {
                depth,
                loglik: s.as_ref().map(|s| s.0.loglik),
                background: s.as_ref().map(|s| s.0.background),
                z: s.as_ref()
                    .and_then(|s| resolution::vuong(&s.1, &first_points)),
            });
            passes.push(run);
        };
        for depth in resolution::finer_depths(rec.params.depth) {
            try_depth(depth, &mut check);
        }
        // Where the finest candidate is the best, the likelihood was still rising there: the
        // scales go on finer one step at a time while each new one is the best, no finer than
        // the density scan went (`resolution::MORE_STEPS`).
        let finest_scanned = rec
            .depth_choice
            .as_ref()
            .and_then(|c| c.scan.iter().map(|e| e.depth).max())
            .unwrap_or(rec.params.depth);
        for _ in 0..resolution::MORE_STEPS {
            let Some(last) = check.candidates.last().map(|c| c.depth) else {
                break;
            };
            let depth = resolution::next_finer(last);
            if check.best() != Some(check.candidates.len() - 1) || depth > finest_scanned {
                break;
            }
            try_depth(depth, &mut check);
        }
        if let Some(best) = check.best().and_then(|i| passes[i].take()) {
            // The total counts the first pass; Stage 14's time (added by `run`) every finer
            // one, the kept one included, whose stage times replace the first pass's.
            adopt(rec, best, Some(DepthRule::FinerByLikelihood));
        }
        check.chosen = rec.params.depth;
        rec.stats.resolution = Some(check);
    }

    /// Stage 12 ([`doubled`]): tests every closed output curve of `rec` for a doubled band and
    /// replaces each one that is by the curves of two reruns on its points. A rerun that
    /// fails, or returns anything but one closed curve, leaves the curve as it was.
    fn split_doubled(&self, rec: &mut Reconstruction, points: &[Point]) {
        // Clean samples (no noise width) have no band to split.
        let Some(sigma) = rec.noise_sigma() else {
            return;
        };
        if rec.curves.is_empty() {
            return;
        }
        let (set, step) = nearest_set(&rec.curves, sigma);
        let stride = points.len().div_ceil(doubled::MAX_TEST_POINTS).max(1);
        let sample: Vec<Point> = points.iter().step_by(stride).copied().collect();
        let near = doubled::offsets(&set, &sample);
        let band = doubled::BAND_SIGMAS * sigma;
        let mut tests = Vec::new();
        for (ci, c) in rec.curves.iter().enumerate() {
            if !c.closed || c.points.len() < 8 {
                continue;
            }
            let st: Vec<(f64, f64)> = near
                .iter()
                .filter(|o| o.0 == ci && o.2.abs() < band)
                .map(|o| (o.1, o.2))
                .collect();
            if let Some(t) = doubled::test_band(ci, &st, set.lengths[ci], sigma) {
                if t.gain > t.penalty {
                    tests.push(t);
                }
            }
        }
        if !tests.iter().any(|t| t.doubled()) {
            rec.stats.doubled = DoubledBands { tests, split: 0 };
            return;
        }
        // The flagged curves' points (all of them, not every k-th), by nearest curve.
        let all = if stride == 1 {
            near
        } else {
            doubled::offsets(&set, points)
        };
        let mut sub = self.params.clone();
        sub.doubled.enabled = false;
        sub.resolution.enabled = false;
        sub.resolution.finer_solid = false;
        // Nor the ridge split's check: each rerun is one band's points, and the check would
        // cost one more run per rerun.
        sub.ridge.check = false;
        let rerun = Pipeline::new(sub);
        let mut replaced = vec![false; rec.curves.len()];
        let mut added = Vec::new();
        for t in tests.iter_mut().filter(|t| t.doubled()) {
            let ci = t.curve;
            let length = set.lengths[ci];
            let (mut left, mut right) = (Vec::new(), Vec::new());
            // The band's points only: the points farther out were outliers of this curve in
            // the first run too, and a rerun on one side's share of them can route its curve
            // through their clusters.
            for (o, &q) in all.iter().zip(points) {
                if o.0 == ci && o.2.abs() < band {
                    if o.2 > t.midlines[t.window_of(o.1, length)] {
                        left.push(q);
                    } else {
                        right.push(q);
                    }
                }
            }
            match split_band(&rerun, &left, &right, step) {
                Ok((pair, outliers)) => {
                    t.split = true;
                    t.rerun_outliers = outliers;
                    replaced[ci] = true;
                    added.extend(pair);
                }
                Err(why) => t.note = why,
            }
        }
        let split = added.len() / 2;
        if split > 0 {
            let mut curves: Vec<Polyline> = rec
                .curves
                .iter()
                .zip(&replaced)
                .filter(|(_, r)| !**r)
                .map(|(c, _)| c.clone())
                .collect();
            curves.extend(added);
            rec.curves = curves;
            rec.stats.curves = rec.curves.len();
            rec.stats.doubled_split = split;
        }
        rec.stats.doubled = DoubledBands { tests, split };
    }

    /// Stage 13 ([`ring`]): fits one closed curve to the points and replaces the output curves
    /// by it where it is the better model.
    fn fit_ring(&self, rec: &mut Reconstruction, points: &[Point]) {
        let Some(noise) = rec.params.estimates.noise_width else {
            return;
        };
        let sigma = rec.normalized.transform.inverse_len(noise);
        let Some(bbox) = BBox::of(points) else {
            return;
        };
        if rec.curves.len() > ring::MAX_CURVES
            || rec.interpolation.applied
            || rec.interpolation.crust
            || !(sigma >= ring::MIN_NOISE_FRACTION * bbox.diagonal() && sigma.is_finite())
        {
            return;
        }
        let stride = points.len().div_ceil(ring::MAX_POINTS).max(1);
        let sample: Vec<Point> = points.iter().step_by(stride).copied().collect();
        let area = bbox.width() * bbox.height();
        let stride = sample.len().div_ceil(ring::SCORE_POINTS).max(1);
        let scored: Vec<Point> = sample.iter().step_by(stride).copied().collect();
        // The curves are scored first: the ring may not be wider than they are, and its fit
        // stops early where it comes out much wider. Curves with no length (or none at all)
        // explain nothing: every point background.
        let c = ring::mixture_loglik(&scored, &rec.curves, sigma, area).unwrap_or(ring::Score {
            loglik: scored.len() as f64 * -area.ln(),
            sigma: f64::INFINITY,
            background: 1.0,
        });
        // The ring of the first node count, which stops after its coarse round where it is
        // much wider than the curves.
        let [many, few] = ring::NODE_COUNTS;
        let Some(first) = ring::fit(&sample, c.sigma, many) else {
            return;
        };
        let mut fit = RingFit {
            points: sample.len(),
            scored: scored.len(),
            iterations: first.iterations,
            curves_loglik: c.loglik,
            curves_sigma: c.sigma,
            curves_background: c.background,
            ring_sigma: first.sigma,
            nodes: many,
            ..RingFit::default()
        };
        if !first.complete {
            rec.stats.ring = Some(fit);
            return;
        }
        // All candidates are scored from one width, the first ring's or the estimate,
        // whichever is wider: the scores' neighbour lists reach a multiple of the starting
        // width, and lists of different reach give slightly different likelihoods.
        let sigma0 = first.sigma.max(sigma);
        if let Some(again) = ring::mixture_loglik(&scored, &rec.curves, sigma0, area) {
            fit.curves_loglik = again.loglik;
            fit.curves_sigma = again.sigma;
            fit.curves_background = again.background;
        }
        let score = |m: &ring::Ring, closed: bool| -> Option<(Polyline, ring::Score)> {
            let curve = Polyline::new(m.nodes.clone(), closed);
            let s = ring::mixture_loglik(&scored, std::slice::from_ref(&curve), sigma0, area)?;
            Some((curve, s))
        };
        // The ring of the other node count (the one with the better AIC is kept) and the
        // chain are fitted only where the first ring explains the points better than the
        // curves and is not much wider: elsewhere neither model can win.
        let first_score = score(&first, true);
        let competitive = first_score.as_ref().is_some_and(|(_, s)| {
            s.loglik > fit.curves_loglik && s.sigma <= ring::PRETEST_WIDTH * fit.curves_sigma
        });
        let second = if competitive {
            ring::fit(&sample, f64::INFINITY, few)
        } else {
            None
        };
        let Some((ring_curve, r, kept)) = first_score
            .map(|(c, s)| (c, s, &first))
            .into_iter()
            .chain(
                second
                    .as_ref()
                    .and_then(|m| score(m, true).map(|(c, s)| (c, s, m))),
            )
            .max_by(|a, b| (a.1.loglik - a.2.dof).total_cmp(&(b.1.loglik - b.2.dof)))
        else {
            rec.stats.ring = Some(fit);
            return;
        };
        fit.nodes = kept.nodes.len();
        fit.iterations = kept.iterations;
        fit.ring_loglik = Some(r.loglik);
        fit.ring_sigma = r.sigma;
        fit.ring_background = Some(r.background);
        fit.ring_dof = kept.dof;
        fit.uncrossed = kept.uncrossed;
        fit.opening = ring::opening(&kept.nodes, r.sigma);
        // The open alternative, where the ring explains the points better than the curves: a
        // ring run along an open curve and back can fit its noisy band better than the curve.
        let mut chain_curve = None;
        if competitive && r.loglik > fit.curves_loglik {
            let chain = ring::fit_chain(&sample, fit.nodes);
            if let Some((m, (curve, s))) = chain
                .as_ref()
                .and_then(|m| score(m, false).map(|cs| (m, cs)))
            {
                fit.chain_loglik = Some(s.loglik);
                fit.chain_sigma = Some(s.sigma);
                fit.chain_background = Some(s.background);
                fit.chain_dof = Some(m.dof);
                if let (Some(a), Some(b)) = (m.nodes.first(), m.nodes.last()) {
                    fit.chain_gap = Some(a.dist(*b) / s.sigma);
                }
                chain_curve = Some(curve);
            }
        }
        fit.choice = fit.decide();
        let (curve, background) = match fit.choice {
            ring::ModelChoice::Curves => (None, 0.0),
            ring::ModelChoice::Ring => (Some(ring_curve), r.background),
            ring::ModelChoice::Chain => (chain_curve, fit.chain_background.unwrap_or(0.0)),
        };
        if let Some(curve) = curve {
            rec.curves = vec![curve];
            rec.stats.curves = 1;
            // The model's outliers are its background share of the input (the mixture weighs
            // points, it does not drop them one by one); `stats.outlier_points` stays the
            // grid's count, which the segments' points add up to.
            fit.background_points = Some((background * points.len() as f64).round() as usize);
        }
        rec.stats.ring = Some(fit);
    }

    /// One pass of the pipeline; `first` is set on the second pass of the ridge split
    /// ([`ridge`]), with what the first pass chose.
    fn run_pass(&self, points: &[Point], first: Option<FirstPass>) -> Result<Reconstruction> {
        let p = &self.params;
        p.validate()?;
        limits::check_points(points.len(), &p.grid)?;
        if let Some(d) = p.grid.depth {
            // The grid has d + 2 cells along its longer side and at least 3 along the other:
            // refuse before the dimensions are computed (d + 2 may overflow).
            if d > p.grid.max_cells / 3 {
                return Err(Error::GridTooLarge {
                    nx: d.saturating_add(2),
                    ny: 3,
                    limit: p.grid.max_cells,
                });
            }
        }
        let mut t = StageTimes::default();
        let t0 = Instant::now();
        let mut clock = Instant::now();
        let mut lap = |slot: &mut f64| {
            let now = Instant::now();
            *slot = (now - clock).as_secs_f64();
            clock = now;
        };

        // The second pass of the ridge split (Stage 2c) keeps the first pass's normalization,
        // estimates and d; only the ridge job (radius, noise in cells, first pass's time) is
        // new.
        let (normalized, mut estimates, depth, depth_choice, first_grid, ridge_job) = match first {
            Some(f) => (
                f.normalized,
                f.estimates,
                f.depth,
                f.depth_choice,
                f.grid,
                f.ridge,
            ),
            None => {
                let normalized = normalize::normalize(points)?;
                lap(&mut t.normalize);
                // The points sorted by cell of a fine grid, for the k-NN searches of the
                // estimates and the count passes of the density scan; dropped once d is
                // chosen.
                let buckets = BucketGrid::new(&normalized.points);
                let est = estimate::estimate_in(&buckets, &normalized.points, normalized.extent);
                let (depth, choice) = match p.grid.depth {
                    Some(d) => (d, None),
                    None => {
                        let c = density::choose_depth(&buckets, normalized.extent, p, &est);
                        (c.depth, Some(c))
                    }
                };
                (normalized, est, depth, choice, None, None)
            }
        };
        lap(&mut t.density);

        let cells_of =
            |d| grid::dimensions(d, normalized.extent, p.grid.max_cells).map(|(nx, ny)| nx * ny);
        let cells = cells_of(depth)?;
        let scan: Vec<usize> = depth_choice
            .iter()
            .flat_map(|c| &c.scan)
            .map(|e| cells_of(e.depth).unwrap_or(0))
            .collect();
        let largest = scan.iter().copied().fold(cells, usize::max);
        let estimate = limits::estimate(points.len(), largest, scan.iter().sum::<usize>() + cells);
        let grid = match first_grid {
            Some(g) => g,
            None => grid::build(
                &normalized.points,
                normalized.extent,
                depth,
                p.grid.max_cells,
            )?,
        };
        let (grid, ridge_split) = match ridge_job {
            Some((radius, noise_cells, _)) => {
                let (g, mut r) = ridge::split(&grid, radius, p.ridge.threshold);
                r.noise_cells = noise_cells;
                (g, Some(r))
            }
            None => (grid, None),
        };
        lap(&mut t.grid);

        let bridges = bridge::bridge(&normalized.points, &grid, &estimates, &p.bridge);
        lap(&mut t.bridge);

        let components =
            components::segment_with_links(&grid, p, estimates.background_density, &bridges.cells);
        let (tau, fill) = (components.tau, components.fill_holes_below);
        lap(&mut t.components);

        let boundaries = boundary::trace(&components);
        lap(&mut t.boundary);

        let smoothed = smooth::smooth(&boundaries, &grid, &p.smooth);
        lap(&mut t.smooth);

        let skeleton = medial_axis::extract(&smoothed, &grid, &p.skeleton);
        lap(&mut t.skeleton);

        let pruned = prune::prune(
            &skeleton,
            p.prune.branch_length,
            grid.h,
            p.prune.radius_factor,
        );
        lap(&mut t.prune);

        let paths = partition::partition(&pruned, &p.partition);
        lap(&mut t.partition);

        let project_with = |index: &corners::PointIndex| {
            let initial = projection::project(
                index,
                &skeleton,
                &pruned,
                &paths,
                p.partition.resample_cells * grid.h,
                p.projection.use_attached,
            );
            let noise = projection::noise_width(&initial.curves, &initial.radius, index, grid.h);
            (initial, noise)
        };
        // Stage 2c: a band many cells wide may be two curves whose noise overlaps; split it
        // along the valleys of the counts and run again. The decision reads the noise width
        // (in cells): on dense data first from every `stride`-th point (a median of RMS
        // offsets is as good from NOISE_PROBE_POINTS points as from millions), so that an input
        // that takes the second pass skips the full projection; the others then project with
        // all points, and the probe's decision stands.
        let may_split = ridge_job.is_none() && p.ridge.enabled;
        let splits = |sigma: Option<f64>| {
            sigma
                .map(|s| s / grid.h)
                .filter(|&cells| may_split && cells >= p.ridge.min_noise_cells)
        };
        let probe_stride = normalized.points.len().div_ceil(NOISE_PROBE_POINTS);
        let probe = (may_split && probe_stride > 1).then(|| {
            let thin = corners::PointIndex::new_thinned(
                &normalized.points,
                &grid,
                &components,
                probe_stride,
            );
            project_with(&thin).1
        });
        let mut split = probe.and_then(splits);
        let full = split.is_none().then(|| {
            let index = corners::PointIndex::new(&normalized.points, &grid, &components);
            let (initial, noise) = project_with(&index);
            (index, initial, noise)
        });
        lap(&mut t.projection);
        if probe.is_none() {
            split = full.as_ref().and_then(|f| splits(f.2));
        }
        if let Some(noise_cells) = split {
            let pass = FirstPass {
                normalized,
                estimates,
                depth,
                depth_choice,
                grid: Some(grid),
                ridge: Some((
                    (2.0 * noise_cells).ceil() as usize,
                    noise_cells,
                    t0.elapsed().as_secs_f64(),
                )),
            };
            return self.run_pass(points, Some(pass));
        }
        let Some((index, initial, noise_width)) = full else {
            // No split, so the full projection ran (it is skipped only when one starts).
            return Err(Error::Internal(
                "Stage 2c: no projection and no second pass".into(),
            ));
        };
        let refit_curves = projection::refit(
            &initial.curves,
            &initial.radius,
            &index,
            grid.h,
            p.projection.refit_iterations,
            estimates.spacing >= projection::SPARSE_SPACING_CELLS * grid.h,
            noise_width,
        );
        lap(&mut t.refit);
        estimates.noise_width = noise_width;

        let smoothed_curves = normals::smooth_features(&refit_curves, grid.h, &p.feature);
        lap(&mut t.feature);

        // Read only by the ends among outliers (Stage 10b's likelihood with a background).
        let ends_read = p.corners.extend_ends && p.corners.likely_ends;
        let background_box = (ends_read && estimates.background_density > 0.0)
            .then(|| components::background_box(&normalized.points, &grid, &components))
            .flatten();

        let (refined_curves, corner_report) = corners::refine(
            &smoothed_curves,
            &initial.radius,
            &index,
            grid.h,
            p.prune.branch_length * grid.h,
            noise_width,
            estimates.background_density,
            background_box,
            &p.corners,
        );
        lap(&mut t.corners);

        // Stage 10g: long gaps, on the evidence of all the grid's points.
        let (gap_curves, gap_report) = match noise_width {
            Some(noise) => gaps::join_gaps(
                &refined_curves,
                &grid,
                &normalized.points,
                noise,
                estimates.background_density,
                p.corners.min_angle_deg,
                &p.gaps,
            ),
            _ => (refined_curves.clone(), Default::default()),
        };
        lap(&mut t.gaps);

        let (polygon_curves, polygons) = polygon::refit(
            &gap_curves,
            &index,
            grid.h,
            noise_width,
            &p.polygon,
            p.corners.min_angle_deg,
        );
        lap(&mut t.polygon);

        let (final_curves, interpolation) = if p.interpolate_clean {
            interpolate::interpolate(
                &polygon_curves,
                &normalized.points,
                &grid,
                &components,
                estimates.bend,
                estimates.background_density,
            )
        } else {
            (polygon_curves.clone(), Default::default())
        };
        let (mut final_curves, mut interpolation) = (final_curves, interpolation);
        if p.interpolate_clean {
            interpolation.crust = interpolate::sparse_fallback(
                &mut final_curves,
                &normalized.points,
                grid.h,
                estimates.expected_outliers,
                estimates.spacing,
            );
        }
        lap(&mut t.interpolate);

        // Stage 10f on noisy samples: polygons (the curves Stage 10e rebuilt on new vertices,
        // past the pool Stage 10b left) and the apexes of restored corners stay as they are.
        let polish_report = match noise_width {
            Some(noise) if p.polish.enabled && !interpolation.applied && !interpolation.crust => {
                let pool = gap_curves.vertices.len();
                let skip: Vec<bool> = final_curves
                    .curves
                    .iter()
                    .map(|c| c.verts.iter().any(|&v| v as usize >= pool))
                    .collect();
                let mut fixed = vec![false; final_curves.vertices.len()];
                for &v in corner_report.apexes.iter().chain(&gap_report.apexes) {
                    if let Some(f) = fixed.get_mut(v as usize) {
                        *f = true;
                    }
                }
                let (polished, report) = polish::polish(
                    &final_curves,
                    index.kept_points(),
                    &fixed,
                    &skip,
                    polish::Scatter {
                        noise,
                        background: estimates.background_density,
                        h: grid.h,
                    },
                    &p.polish,
                );
                final_curves = polished;
                Some(report)
            }
            _ => None,
        };
        lap(&mut t.polish);

        let crossings_undone = if p.untangle.enabled {
            untangle::untangle(&mut final_curves, p.untangle.max_loop_cells * grid.h)
        } else {
            0
        };
        lap(&mut t.untangle);

        let curves = to_output(&final_curves, &normalized);
        lap(&mut t.output);
        t.first_pass = ridge_job.map_or(0.0, |j| j.2);
        t.total = t0.elapsed().as_secs_f64() + t.first_pass;

        let stats = Stats {
            input_points: points.len(),
            grid_nx: grid.nx,
            grid_ny: grid.ny,
            occupied_cells: grid.occupied(),
            links: bridges.links.len(),
            segments_kept: components.segments.len(),
            segments_removed: components.removed_segments,
            outlier_points: components.removed_points
                + components.sparse_points
                + ridge_split.as_ref().map_or(0, |r| r.points),
            filled_hole_cells: components.filled_cells,
            filled_gap_cells: components.gap_cells,
            contours: boundaries.segments.iter().map(|s| 1 + s.holes.len()).sum(),
            skeleton_vertices: skeleton.vertex_count(),
            skeleton_vertices_pruned: pruned.vertex_count(),
            paths: paths.count(),
            empty_neighbourhoods: initial.empty_neighbourhoods,
            corners_restored: corner_report.corners,
            piece_corners: corner_report.piece_corners,
            ray_apexes: corner_report.ray_apexes,
            ends_extended: corner_report.ends_extended,
            ends_trimmed: corner_report.ends_trimmed,
            ends_reached: corner_report.ends_reached,
            ends_linked: corner_report.ends_linked,
            crossings_joined: corner_report.crossings_joined,
            tees_joined: corner_report.tees_joined,
            links_dropped: corner_report.links_dropped,
            links_unsupported: corner_report.links_unsupported,
            spurs_dropped: corner_report.spurs_dropped,
            spurs_unsupported: corner_report.spurs_unsupported,
            gaps: gap_report,
            self_crossings_undone: crossings_undone,
            polygons,
            polish: polish_report,
            doubled_split: 0,
            doubled: DoubledBands::default(),
            stray: StrayReport::default(),
            finer_solid: None,
            resolution: None,
            ring: None,
            ridge: ridge_split,
            ridge_check: None,
            junction: None,
            interpolation: interpolation.clone(),
            curves: curves.len(),
            estimate,
            seconds: t,
        };
        let params = UsedParams {
            depth,
            tau,
            xi: p.prune.branch_length,
            iterations: p.feature.normal_iterations,
            fill_holes_below: fill,
            min_points: components.min_points,
            background_rate: components.background_rate,
            cell_size: normalized.transform.inverse_len(grid.h),
            depth_auto: p.grid.depth.is_none(),
            depth_rule: depth_choice.as_ref().map(|c| c.rule),
            estimates,
            unit: normalized.transform.inverse_len(1.0),
            all: p.clone(),
        };
        Ok(Reconstruction {
            params,
            depth_choice,
            normalized,
            grid,
            bridges,
            components,
            boundaries,
            smoothed,
            skeleton,
            pruned,
            paths,
            initial,
            refit_curves,
            smoothed_curves,
            refined_curves,
            gap_curves,
            polygon_curves,
            final_curves,
            interpolation,
            curves,
            stats,
        })
    }
}

/// Stage 11: curves back in input coordinates, consecutive duplicates removed; a closed curve
/// left with fewer than 3 distinct vertices becomes open, one with fewer than 2 is dropped.
fn to_output(set: &CurveSet, n: &Normalized) -> Vec<Polyline> {
    let mut out = Vec::new();
    for c in &set.curves {
        let mut pts: Vec<Point> = Vec::with_capacity(c.verts.len());
        for &v in &c.verts {
            let q = n.transform.inverse(set.vertices[v as usize]);
            if pts.last() != Some(&q) {
                pts.push(q);
            }
        }
        let mut closed = c.closed;
        while closed && pts.len() > 1 && pts.first() == pts.last() {
            pts.pop();
        }
        if closed && pts.len() < 3 {
            closed = false;
        }
        if pts.len() >= 2 {
            out.push(Polyline::new(pts, closed));
        }
    }
    out
}

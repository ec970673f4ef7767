//! Parameter search against a known truth: how far the automatic parameters are from the best.
//!
//! [`tune`] runs the pipeline on one point set with many values of the paper's four
//! parameters ⟨d, τ, ξ, n⟩ (its Table 1: [`GridParams::depth`](crate::GridParams::depth),
//! [`SegmentParams::min_cells`](crate::SegmentParams::min_cells),
//! [`PruneParams::branch_length`](crate::PruneParams::branch_length),
//! [`FeatureParams::normal_iterations`](crate::FeatureParams::normal_iterations)) and keeps the
//! values whose result is closest to the truth. It is a measuring instrument for issue 4 ("the
//! default run is as good as the best hand-tuned one"), not something a reconstruction needs:
//! without a truth there is nothing to tune against.
//!
//! # Objective
//!
//! The two-sided Hausdorff distance between the result's curves and the truth, as a fraction of
//! the truth's bounding-box diagonal, computed by [`metrics::evaluate`] (which reproduces
//! `shared/eval/score.py`; the input points are not passed, so the fidelity metrics are skipped,
//! which changes none of the distances). A run that fails — a pipeline error, an empty result —
//! scores `+∞` and is counted in [`TuneReport::failures`]. The best run's `topology_ok` is
//! reported next to its score but is not part of the objective.
//!
//! # Search
//!
//! 1. **Default.** The base parameters as given (for the CLI: no flags, every parameter
//!    automatic) are run first, so the optimum is never worse than the default. The `d` this
//!    run used (the automatic choice, [`UsedParams::depth`](crate::UsedParams::depth), when the
//!    base leaves `d` unset) is the *centre* of the depth grid. If that run fails and the base
//!    sets `d`, the automatic `d` is run and used instead.
//! 2. **Coordinate descent**, in rounds. Each round searches one parameter at a time, the others
//!    held at the best values so far, in the order d, τ, ξ, n:
//!    - d over the geometric grid `centre·f^k`, `k ∈ −K..=K` ([`TuneOptions::depth_factor`]
//!      `f = 1.15`, [`TuneOptions::depth_steps`] `K = 8`: a factor 3 either way, the range in
//!      which the automatic scan of [`stages::density`](crate::stages::density) moves), rounded
//!      and clamped to [`DEPTH_RANGE`], each with the polish as it is and switched (see the
//!      polish below: the best `d` without it can be far from the best with it); from the
//!      second round on also the finer grid
//!      `best·1.05^j`, `j ∈ ±1, ±2` around the best `d` so far ([`TuneOptions::refine_factor`],
//!      [`TuneOptions::refine_steps`]);
//!    - τ: the automatic rule (`None`, which also raises τ against background clusters, see
//!      [`components::segment_with`](crate::stages::components::segment_with)) and the τ the
//!      best run used times each of [`TuneOptions::tau_factors`] (¼ … 3), rounded, at least 1;
//!    - ξ over [`TuneOptions::xi_values`] (0 … 20 cells; default 5);
//!    - n over [`TuneOptions::iteration_values`] (0 … 30 passes; default 10);
//!    - the polish (Stage 10f, [`crate::stages::polish`]) on and off. It is not one of the
//!      paper's four, but it changes which `d` is best, and at some settings it is worse than
//!      none: with it always on, the optimum of a few cases was worse than the optimum before
//!      the stage existed, and their ratios looked better than they were.
//!
//!    A step moves only on a strict improvement. The search stops after a round without one,
//!    or after [`TuneOptions::max_rounds`] rounds (3).
//!
//! Candidates already run (same ⟨d, τ, ξ, n⟩ and polish setting) are not run again. The candidates of one
//! step run in parallel (rayon); each result is deterministic and they are collected in
//! candidate order, and ties go to the current best and then to the earlier candidate, so the
//! report does not depend on the thread count.
//!
//! # Cost
//!
//! A round runs at most `2·(2K + 1) + 2·refine_steps + |tau_factors| + 1 + |xi_values| +
//! |iteration_values| + 2` = 34 + 4 + 8 + 10 + 8 + 2 = 66 pipelines, fewer after the first round
//! since most candidates repeat: on the 51 shared cases with a truth a tune made 36–129 runs,
//! 85 on average. Each run is one pipeline plus one [`metrics::evaluate`], and on most cases
//! the scoring costs more than the reconstruction (it resamples both curve sets at 10⁻⁴ of the
//! diagonal): about 0.07 s of CPU per run, 350 s for the whole `recurve bench tune` table
//! (`BENCHMARKS.md`). Candidates finer than the centre cost more (the grid grows with d²).

use std::collections::HashMap;

use rayon::prelude::*;

use crate::geom::Point;
use crate::metrics::{self, CaseInfo, MetricsError, Truth};
use crate::params::Params;
use crate::pipeline::Pipeline;
pub use crate::stages::density::DEPTH_RANGE;

/// The candidate sets of [`tune`]'s search (see the [module documentation](self)).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[non_exhaustive]
pub struct TuneOptions {
    /// Ratio of neighbouring depths in the depth grid around the centre. Default
    /// [`TuneOptions::DEFAULT_DEPTH_FACTOR`] (1.15): with 8 steps each way the grid spans 3×
    /// either way, a little more than the automatic scan's own range (`d0·1.25^k`,
    /// `k ∈ −8..=4`, around its first estimate); the finer grid of the later rounds fills in
    /// around the best.
    pub depth_factor: f64,
    /// `K`: the depth grid is `centre·depth_factor^k`, `k ∈ −K..=K`. Default
    /// [`TuneOptions::DEFAULT_DEPTH_STEPS`] (8).
    pub depth_steps: u32,
    /// Ratio of the finer depth grid around the best depth, searched from the second round on.
    /// Default [`TuneOptions::DEFAULT_REFINE_FACTOR`] (1.05).
    pub refine_factor: f64,
    /// Steps of the finer grid on each side (`0` disables it). Default
    /// [`TuneOptions::DEFAULT_REFINE_STEPS`] (2).
    pub refine_steps: u32,
    /// Explicit τ candidates as multiples of the τ the best run so far used (besides the
    /// automatic rule). Default [`TuneOptions::DEFAULT_TAU_FACTORS`].
    pub tau_factors: Vec<f64>,
    /// ξ candidates, in cells. Default [`TuneOptions::DEFAULT_XI_VALUES`].
    pub xi_values: Vec<f64>,
    /// n candidates (normal-filter passes). Default [`TuneOptions::DEFAULT_ITERATION_VALUES`].
    pub iteration_values: Vec<usize>,
    /// Upper bound on the rounds of coordinate descent (at least 1 runs). Default
    /// [`TuneOptions::DEFAULT_MAX_ROUNDS`] (3): on the 51 shared cases with a truth, 47
    /// searches ended by themselves within 3 rounds, and the 4 stopped by the bound gained
    /// nothing more with up to 8 rounds (each ended after a 4th round without improvement).
    pub max_rounds: usize,
}

impl TuneOptions {
    /// Default of [`TuneOptions::depth_factor`].
    pub const DEFAULT_DEPTH_FACTOR: f64 = 1.15;
    /// Default of [`TuneOptions::depth_steps`].
    pub const DEFAULT_DEPTH_STEPS: u32 = 8;
    /// Default of [`TuneOptions::refine_factor`].
    pub const DEFAULT_REFINE_FACTOR: f64 = 1.05;
    /// Default of [`TuneOptions::refine_steps`].
    pub const DEFAULT_REFINE_STEPS: u32 = 2;
    /// Default of [`TuneOptions::tau_factors`]: ¼ to 3 times the τ in use. The automatic τ is
    /// `max(3, round(0.07·d))`, raised where background clusters are likely; the paper's Table 1
    /// uses 0.067–0.083·d.
    pub const DEFAULT_TAU_FACTORS: &'static [f64] = &[0.25, 0.5, 0.75, 1.25, 1.5, 2.0, 3.0];
    /// Default of [`TuneOptions::xi_values`]: 0 (only the radius rule of
    /// [`PruneParams::radius_factor`](crate::PruneParams::radius_factor) prunes) to 20 cells,
    /// around the paper's 5.
    pub const DEFAULT_XI_VALUES: &'static [f64] =
        &[0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 7.0, 10.0, 14.0, 20.0];
    /// Default of [`TuneOptions::iteration_values`]: none to 30 passes, around the paper's
    /// range 5–15.
    pub const DEFAULT_ITERATION_VALUES: &'static [usize] = &[0, 1, 3, 5, 10, 15, 20, 30];
    /// Default of [`TuneOptions::max_rounds`].
    pub const DEFAULT_MAX_ROUNDS: usize = 3;

    /// Sets [`TuneOptions::max_rounds`].
    pub fn with_max_rounds(mut self, rounds: usize) -> Self {
        self.max_rounds = rounds;
        self
    }
    /// Sets [`TuneOptions::depth_steps`].
    pub fn with_depth_steps(mut self, steps: u32) -> Self {
        self.depth_steps = steps;
        self
    }
    /// Sets [`TuneOptions::tau_factors`].
    pub fn with_tau_factors(mut self, factors: Vec<f64>) -> Self {
        self.tau_factors = factors;
        self
    }
    /// Sets [`TuneOptions::xi_values`].
    pub fn with_xi_values(mut self, values: Vec<f64>) -> Self {
        self.xi_values = values;
        self
    }
    /// Sets [`TuneOptions::iteration_values`].
    pub fn with_iteration_values(mut self, values: Vec<usize>) -> Self {
        self.iteration_values = values;
        self
    }
}

impl Default for TuneOptions {
    fn default() -> Self {
        TuneOptions {
            depth_factor: Self::DEFAULT_DEPTH_FACTOR,
            depth_steps: Self::DEFAULT_DEPTH_STEPS,
            refine_factor: Self::DEFAULT_REFINE_FACTOR,
            refine_steps: Self::DEFAULT_REFINE_STEPS,
            tau_factors: Self::DEFAULT_TAU_FACTORS.to_vec(),
            xi_values: Self::DEFAULT_XI_VALUES.to_vec(),
            iteration_values: Self::DEFAULT_ITERATION_VALUES.to_vec(),
            max_rounds: Self::DEFAULT_MAX_ROUNDS,
        }
    }
}

/// One setting of the searched parameters; everything else comes from the base [`Params`].
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Candidate {
    /// `d`; `None` lets the pipeline choose it from the data.
    pub depth: Option<usize>,
    /// `τ`; `None` is the automatic rule ([`Params::tau_for`], raised against background
    /// clusters).
    pub tau: Option<f64>,
    /// `ξ`, in cells.
    pub xi: f64,
    /// `n`, normal-filter passes.
    pub iterations: usize,
    /// Stage 10f, the polish, on (not one of the paper's parameters; searched so that the
    /// optimum is the best the pipeline reaches with or without it).
    #[serde(default = "default_polish")]
    pub polish: bool,
}

fn default_polish() -> bool {
    true
}

impl Candidate {
    /// The searched parameters as `params` sets them.
    pub fn of(params: &Params) -> Self {
        Candidate {
            depth: params.grid.depth,
            tau: params.segment.min_cells,
            xi: params.prune.branch_length,
            iterations: params.feature.normal_iterations,
            polish: params.polish.enabled,
        }
    }

    /// `base` with this candidate's four parameters.
    pub fn apply(&self, base: &Params) -> Params {
        let mut p = base
            .clone()
            .with_xi(self.xi)
            .with_iterations(self.iterations);
        p.grid.depth = self.depth;
        p.segment.min_cells = self.tau;
        p.polish.enabled = self.polish;
        p
    }

    /// Identity for the cache: the bit patterns of the floats (the values come from the same
    /// arithmetic, so equal settings have equal bits).
    fn key(&self) -> Key {
        (
            self.depth,
            self.tau.map(f64::to_bits),
            self.xi.to_bits(),
            self.iterations,
            self.polish,
        )
    }
}

/// A candidate's identity in the cache of runs.
type Key = (Option<usize>, Option<u64>, u64, usize, bool);

impl Candidate {
    /// `self` with the polish set to `on`.
    fn with_polish(self, on: bool) -> Self {
        Candidate { polish: on, ..self }
    }
}

/// The paper's ⟨d, τ, ξ, n⟩ (its Table 1) as a run used them, derived values included.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PaperParams {
    /// `d`, cells per unit-box side.
    pub depth: usize,
    /// `τ`, minimum cells per segment.
    pub tau: f64,
    /// `ξ`, branch length in cells.
    pub xi: f64,
    /// `n`, normal-filter passes.
    pub iterations: usize,
}

/// Which part of the search proposed a candidate.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Step {
    /// The base parameters (and, if they fail, the automatic `d`).
    Default,
    /// The geometric depth grid around the centre.
    Depth,
    /// The finer depth grid around the best depth.
    DepthRefine,
    /// The τ candidates.
    Tau,
    /// The ξ candidates.
    Xi,
    /// The n candidates.
    Iterations,
    /// The polish (Stage 10f) on and off.
    Polish,
}

/// One run of the search.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Evaluation {
    /// Position in [`TuneReport::trail`] (the order runs were proposed in).
    pub index: usize,
    /// Round of coordinate descent (0 for the default run).
    pub round: usize,
    /// The step that proposed it.
    pub step: Step,
    /// The parameters set.
    pub candidate: Candidate,
    /// The parameters the run used (`None` when the pipeline failed).
    pub used: Option<PaperParams>,
    /// Two-sided Hausdorff distance to the truth, fraction of its diagonal (`None` when the run
    /// failed: scored as `+∞`).
    pub hausdorff: Option<f64>,
    /// `topology_ok` of the reference scorer.
    pub topology_ok: Option<bool>,
    /// Number of curves reconstructed.
    pub curves: usize,
    /// Why the run failed, when it did.
    pub error: Option<String>,
}

impl Evaluation {
    /// The objective: the Hausdorff distance, `+∞` for a failed run.
    pub fn score(&self) -> f64 {
        self.hausdorff.unwrap_or(f64::INFINITY)
    }
}

/// The result of [`tune`]; serializes to JSON (`recurve tune --json`).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TuneReport {
    /// The candidate sets searched.
    pub options: TuneOptions,
    /// The centre of the depth grid: the `d` of the default run (or of the automatic run when
    /// the default failed).
    pub centre_depth: usize,
    /// The run with the base parameters.
    pub default: Evaluation,
    /// The best run (the default when nothing beat it).
    pub best: Evaluation,
    /// The base parameters with the best run's candidate applied: what to pass to
    /// [`Pipeline::new`] to reproduce it.
    pub best_params: Params,
    /// `default.hausdorff / best.hausdorff` (≥ 1), see [`ratio`].
    pub ratio: Option<f64>,
    /// Pipeline runs made (distinct candidates).
    pub evaluations: usize,
    /// Runs that failed (pipeline error or no curve); they scored `+∞`.
    pub failures: usize,
    /// Rounds of coordinate descent run.
    pub rounds: usize,
    /// `true` when the last round improved nothing (the search ended by itself, not at
    /// [`TuneOptions::max_rounds`]).
    pub converged: bool,
    /// Every run, in the order proposed.
    pub trail: Vec<Evaluation>,
}

impl TuneReport {
    /// The best run over `d` alone: the best of the first round's depth step (τ, ξ and n at
    /// the base values), or the default when none beat it. Compared with [`TuneReport::best`]
    /// it tells how much of the gain comes from the grid resolution.
    pub fn depth_only(&self) -> &Evaluation {
        let mut best = &self.default;
        for e in &self.trail {
            if e.round == 1 && e.step == Step::Depth && e.score() < best.score() {
                best = e;
            }
        }
        best
    }
}

/// `default`'s Hausdorff over `best`'s (≥ 1 when `best` is the better run); `1` when they are
/// equal; `None` when `default` failed, or `best` is 0 and `default` is not.
pub fn ratio(default: &Evaluation, best: &Evaluation) -> Option<f64> {
    match (default.hausdorff, best.hausdorff) {
        (Some(x), Some(y)) if x == y => Some(1.0),
        (Some(x), Some(y)) if y > 0.0 => Some(x / y),
        _ => None,
    }
}

/// Why [`tune`] could not search.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TuneError {
    /// The truth has no curve with a point, or a non-finite coordinate: nothing to score
    /// against.
    #[error("unusable truth: {0}")]
    Truth(MetricsError),
    /// Neither the base parameters nor the automatic `d` reconstruct the points (too few
    /// points, non-finite coordinates, ...): there is no depth to centre the search on.
    #[error("the default run fails: {message}")]
    NoBaseline {
        /// The pipeline's error message.
        message: String,
    },
}

/// Searches ⟨d, τ, ξ, n⟩ for the values minimizing the Hausdorff distance between the
/// reconstruction of `points` and `truth`; the other parameters come from `base`. See the
/// [module documentation](self) for the search and its cost.
///
/// # Errors
/// [`TuneError::Truth`] for a truth without a usable curve, [`TuneError::NoBaseline`] when the
/// points cannot be reconstructed at all. Failed candidate runs are not errors: they score
/// `+∞`.
///
/// # Example
/// ```
/// use recurve::synth::{generate, Shape, SynthParams};
/// use recurve::tune::{tune, TuneOptions};
/// use recurve::{metrics::Truth, Params};
///
/// let mut p = SynthParams::new(Shape::Ellipse);
/// p.n = 300;
/// let case = generate(&p).expect("valid synthetic parameters");
/// let truth = Truth { curves: case.truth, corners: case.corners };
/// let opts = TuneOptions::default().with_max_rounds(1).with_depth_steps(2);
/// let report = tune(&case.points, &truth, &Params::default(), &opts)?;
/// assert!(report.best.score() <= report.default.score());
/// # Ok::<(), recurve::tune::TuneError>(())
/// ```
pub fn tune(
    points: &[Point],
    truth: &Truth,
    base: &Params,
    options: &TuneOptions,
) -> Result<TuneReport, TuneError> {
    check_truth(truth)?;
    let mut search = Search {
        points,
        truth,
        base,
        trail: Vec::new(),
        seen: HashMap::new(),
    };
    let first = Candidate::of(base);
    let default = search.run(&[first], 0, Step::Default)[0];
    let mut best = default;
    let centre = match search.trail[default].used {
        Some(u) => u.depth,
        None => {
            let auto = search.run(
                &[Candidate {
                    depth: None,
                    ..first
                }],
                0,
                Step::Default,
            )[0];
            let e = &search.trail[auto];
            match e.used {
                Some(u) => {
                    if e.score() < search.trail[best].score() {
                        best = auto;
                    }
                    u.depth
                }
                None => {
                    return Err(TuneError::NoBaseline {
                        message: search.trail[default].error.clone().unwrap_or_default(),
                    })
                }
            }
        }
    };

    let (mut rounds, mut converged) = (0, false);
    for round in 1..=options.max_rounds.max(1) {
        rounds = round;
        let mut improved = false;
        for step in [
            Step::Depth,
            Step::DepthRefine,
            Step::Tau,
            Step::Xi,
            Step::Iterations,
            Step::Polish,
        ] {
            if step == Step::DepthRefine && round == 1 {
                continue;
            }
            let current = &search.trail[best];
            let cands = candidates(step, current, centre, options);
            let ids = search.run(&cands, round, step);
            // First strict minimum in candidate order; ties keep the current best.
            let mut pick = best;
            for id in ids {
                if search.trail[id].score() < search.trail[pick].score() {
                    pick = id;
                }
            }
            if pick != best {
                best = pick;
                improved = true;
            }
        }
        if !improved {
            converged = true;
            break;
        }
    }

    let trail = search.trail;
    let (d, b) = (&trail[default], &trail[best]);
    let ratio = ratio(d, b);
    Ok(TuneReport {
        options: options.clone(),
        centre_depth: centre,
        default: d.clone(),
        best: b.clone(),
        best_params: b.candidate.apply(base),
        ratio,
        evaluations: trail.len(),
        failures: trail.iter().filter(|e| e.hausdorff.is_none()).count(),
        rounds,
        converged,
        trail,
    })
}

/// A truth [`metrics::evaluate`] can score every candidate against.
fn check_truth(truth: &Truth) -> Result<(), TuneError> {
    if let Some(k) = truth
        .curves
        .iter()
        .position(|c| c.points.iter().any(|p| !p.is_finite()))
    {
        return Err(TuneError::Truth(MetricsError::NonFiniteTruth { curve: k }));
    }
    if let Some(k) = truth.corners.iter().position(|c| !c.is_finite()) {
        return Err(TuneError::Truth(MetricsError::NonFiniteCorner {
            corner: k,
        }));
    }
    if truth.curves.iter().all(|c| c.points.is_empty()) {
        return Err(TuneError::Truth(MetricsError::Format {
            message: "the truth has no curve with a point".into(),
        }));
    }
    Ok(())
}

/// The candidates of one step, from the best run so far.
fn candidates(step: Step, best: &Evaluation, centre: usize, o: &TuneOptions) -> Vec<Candidate> {
    let cur = best.candidate;
    let used = best.used;
    let clamp = |d: f64| (d.round() as usize).clamp(DEPTH_RANGE.0, DEPTH_RANGE.1);
    let depth_grid = |around: usize, factor: f64, steps: u32, skip_zero: bool| {
        let s = steps as i32;
        (-s..=s)
            .filter(|&k| !(skip_zero && k == 0))
            .map(|k| Candidate {
                depth: Some(clamp(around as f64 * factor.powi(k))),
                ..cur
            })
            .collect::<Vec<_>>()
    };
    match step {
        Step::Default => vec![cur],
        // The depth grid with the polish as it is, then with it switched: the best `d`
        // without the polish can be far from the best with it, and the polish step alone
        // switches it only at the `d` already chosen (a bunny slice's optimum, 0.0031 at
        // d = 56 without the polish, was missed for 0.0055 at d = 99 with it).
        Step::Depth => {
            let mut v = depth_grid(centre, o.depth_factor, o.depth_steps, false);
            let other: Vec<Candidate> = v.iter().map(|c| c.with_polish(!c.polish)).collect();
            v.extend(other);
            v
        }
        Step::DepthRefine => match used {
            Some(u) if o.refine_steps > 0 => {
                depth_grid(u.depth, o.refine_factor, o.refine_steps, true)
            }
            _ => Vec::new(),
        },
        Step::Tau => {
            let mut v = vec![Candidate { tau: None, ..cur }];
            if let Some(u) = used {
                v.extend(o.tau_factors.iter().map(|f| Candidate {
                    tau: Some((u.tau * f).round().max(1.0)),
                    ..cur
                }));
            }
            v
        }
        Step::Xi => o
            .xi_values
            .iter()
            .map(|&xi| Candidate { xi, ..cur })
            .collect(),
        Step::Iterations => o
            .iteration_values
            .iter()
            .map(|&iterations| Candidate { iterations, ..cur })
            .collect(),
        Step::Polish => vec![cur.with_polish(true), cur.with_polish(false)],
    }
}

/// The state of one search: the runs so far and an index of the settings already run.
struct Search<'a> {
    points: &'a [Point],
    truth: &'a Truth,
    base: &'a Params,
    trail: Vec<Evaluation>,
    seen: HashMap<Key, usize>,
}

impl Search<'_> {
    /// Runs the candidates not run before (in parallel, collected in order) and returns the
    /// trail index of every candidate, in the order given.
    fn run(&mut self, cands: &[Candidate], round: usize, step: Step) -> Vec<usize> {
        let mut fresh: Vec<Candidate> = Vec::new();
        for c in cands {
            if !self.seen.contains_key(&c.key()) && !fresh.iter().any(|f| f.key() == c.key()) {
                fresh.push(*c);
            }
        }
        let results: Vec<Evaluation> = fresh
            .par_iter()
            .map(|c| evaluate(self.points, self.truth, c, &c.apply(self.base), round, step))
            .collect();
        for mut e in results {
            e.index = self.trail.len();
            self.seen.insert(e.candidate.key(), e.index);
            self.trail.push(e);
        }
        cands.iter().map(|c| self.seen[&c.key()]).collect()
    }
}

/// One pipeline run, scored against the truth.
fn evaluate(
    points: &[Point],
    truth: &Truth,
    candidate: &Candidate,
    params: &Params,
    round: usize,
    step: Step,
) -> Evaluation {
    let mut e = Evaluation {
        index: 0,
        round,
        step,
        candidate: *candidate,
        used: None,
        hausdorff: None,
        topology_ok: None,
        curves: 0,
        error: None,
    };
    let rec = match Pipeline::new(params.clone()).run(points) {
        Ok(rec) => rec,
        Err(err) => {
            e.error = Some(err.to_string());
            return e;
        }
    };
    e.used = Some(PaperParams {
        depth: rec.params.depth,
        tau: rec.params.tau,
        xi: rec.params.xi,
        iterations: rec.params.iterations,
    });
    e.curves = rec.curves.len();
    // Without the input points `evaluate` skips the fidelity metrics; the distances to the
    // truth, and the diagonal they are divided by (the truth's), do not depend on them.
    match metrics::evaluate(&rec.curves, Some(truth), &[], &CaseInfo::default()) {
        Ok(r) => {
            e.topology_ok = r.topology_ok;
            match r.hausdorff {
                Some(h) if h.is_finite() => e.hausdorff = Some(h),
                _ => e.error = Some("no Hausdorff distance".into()),
            }
        }
        Err(err) => e.error = Some(err.to_string()),
    }
    e
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synth::{generate, Shape, SynthParams};

    /// A small noisy ellipse with its truth.
    fn ellipse() -> (Vec<Point>, Truth) {
        let mut p = SynthParams::new(Shape::Ellipse);
        p.n = 800;
        p.noise = 0.005;
        let case = generate(&p).unwrap();
        (
            case.points,
            Truth {
                curves: case.truth,
                corners: case.corners,
            },
        )
    }

    /// A search small enough for a debug-build unit test: one round, d and ξ only.
    fn small() -> TuneOptions {
        TuneOptions::default()
            .with_max_rounds(1)
            .with_tau_factors(Vec::new())
            .with_xi_values(vec![3.0, 5.0])
            .with_iteration_values(vec![10])
    }

    #[test]
    fn the_polish_is_searched_on_and_off() {
        let (pts, truth) = ellipse();
        let r = tune(&pts, &truth, &Params::default(), &small()).unwrap();
        let off = r
            .trail
            .iter()
            .find(|e| !e.candidate.polish)
            .expect("a run with the polish off");
        assert!(off.hausdorff.is_some(), "{off:?}");
        assert!(!off.candidate.apply(&Params::default()).polish.enabled);
        // The depth grid is run both ways: every depth of the first depth step with and
        // without the polish.
        let depths = |on: bool| {
            let mut d: Vec<Option<usize>> = r
                .trail
                .iter()
                .filter(|e| e.step == Step::Depth && e.round == 1 && e.candidate.polish == on)
                .map(|e| e.candidate.depth)
                .collect();
            d.sort();
            d
        };
        assert!(!depths(false).is_empty());
        assert_eq!(depths(true), depths(false));
        let best_on = r
            .trail
            .iter()
            .filter(|e| e.candidate.polish)
            .map(Evaluation::score)
            .fold(f64::INFINITY, f64::min);
        assert!(r.best.score() <= best_on.min(off.score()));
    }

    #[test]
    fn best_is_never_worse_than_the_default() {
        let (pts, truth) = ellipse();
        let r = tune(&pts, &truth, &Params::default(), &small()).unwrap();
        assert_eq!(r.trail[0].step, Step::Default);
        assert_eq!(r.default, r.trail[0]);
        assert!(r.best.score() <= r.default.score(), "{r:?}");
        assert!(r.ratio.unwrap() >= 1.0);
        assert_eq!(r.evaluations, r.trail.len());
        // The automatic run is the centre of the depth grid.
        assert_eq!(Some(r.centre_depth), r.default.used.map(|u| u.depth));
        // Re-running the best parameters reproduces the best score.
        let rec = Pipeline::new(r.best_params.clone()).run(&pts).unwrap();
        let h = metrics::evaluate(&rec.curves, Some(&truth), &[], &CaseInfo::default())
            .unwrap()
            .hausdorff;
        assert_eq!(h, r.best.hausdorff);
    }

    #[test]
    fn a_far_too_coarse_depth_is_corrected() {
        let (pts, truth) = ellipse();
        let auto = Pipeline::new(Params::default())
            .run(&pts)
            .unwrap()
            .params
            .depth;
        // Without the polish (Stage 10f), which makes the result far less sensitive to d (here
        // 0.0022 at a quarter of the automatic d): this test is of the search.
        let mut base = Params::default().with_depth((auto / 4).max(DEPTH_RANGE.0));
        base.polish.enabled = false;
        let r = tune(&pts, &truth, &base, &small()).unwrap();
        assert!(r.best.score() < 0.5 * r.default.score(), "{r:?}");
        // The best run without the polish (the search also switches it on, and with it even
        // d = 5 comes out well) is at a far finer d.
        let best_off = r
            .trail
            .iter()
            .filter(|e| !e.candidate.polish)
            .min_by(|a, b| a.score().total_cmp(&b.score()))
            .unwrap();
        assert!(best_off.score() < 0.5 * r.default.score(), "{r:?}");
        let d = best_off.used.unwrap().depth;
        assert!(d > 2 * r.default.used.unwrap().depth, "{r:?}");
    }

    #[test]
    fn failed_runs_score_infinity_and_are_counted() {
        let (pts, truth) = ellipse();
        // A cell limit the finer half of the depth grid exceeds.
        let auto = Pipeline::new(Params::default())
            .run(&pts)
            .unwrap()
            .params
            .depth;
        let base = Params::default().with_max_cells((auto + 2) * (auto + 2));
        let r = tune(&pts, &truth, &base, &small()).unwrap();
        assert!(r.failures > 0, "{r:?}");
        assert_eq!(
            r.failures,
            r.trail.iter().filter(|e| e.score().is_infinite()).count()
        );
        assert!(r.best.hausdorff.is_some());
        // Failed runs serialize (no infinities in the JSON).
        let json = serde_json::to_string(&r).unwrap();
        assert!(json.contains("\"hausdorff\":null"));
    }

    #[test]
    fn unusable_truth_and_points_are_errors() {
        let (pts, truth) = ellipse();
        let empty = Truth::default();
        assert!(matches!(
            tune(&pts, &empty, &Params::default(), &small()),
            Err(TuneError::Truth(_))
        ));
        let two = [Point::new(0.0, 0.0), Point::new(1.0, 1.0)];
        assert!(matches!(
            tune(&two, &truth, &Params::default(), &small()),
            Err(TuneError::NoBaseline { .. })
        ));
    }
}

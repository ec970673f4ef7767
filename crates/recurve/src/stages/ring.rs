//! Stage 13 — one curve fitted as a model (not in the paper; on by default; it runs after
//! Stage 12, on the output curves).
//!
//! The grid pipeline finds curves as the middle of bands of occupied cells. Where the noise is
//! wide against the shape, that fails in ways no choice of `d` mends:
//! - the 15 %-noise ellipse of the shared cases (semi-axes 1 and 0.6, noise σ = 0.35) has no
//!   hole in its points at any resolution: the grid sees one blob, and its skeleton is an open
//!   line across it (Hausdorff 0.304);
//! - a 10 %-noise S glyph, a 5 %-noise B, a 5 %-noise star with 50 % outliers, 2–5 %-noise
//!   stars of the synthetic sets: the bands of strokes and tips blur into each other, the
//!   automatic `d` comes out coarse, and the curves cut the tips or fall apart;
//! - the noisy single outlines of the `raw-fitconnect` cases (a fish, an apple): their bands
//!   pinch where the outline folds in, and the curves cut the folds by chords.
//!
//! Each of these is one curve blurred by noise. This stage fits that model directly and keeps
//! it where it explains the points better than the pipeline's curves.
//!
//! **The model** ([`fit`], [`fit_chain`]): a polygon of `k` nodes, closed (a ring) or open (a
//! chain); each point is either a node plus isotropic Gaussian noise of one width `σ` (the
//! nodes weighted equally), or a uniform background point over the points' bounding box, with
//! weight `w`. EM fits the nodes, `σ` and `w` together, with a bending penalty on the nodes'
//! second differences of weight `n / k` (about the points per node: the smoothing reaches
//! about one node spacing). It is a generative topographic map of one dimension, or an
//! elastic net with a learned width: unlike a principal curve (the local mean of the points,
//! which shrinks a curve by about `σ²/2r`), the mixture deconvolves the noise, and its width
//! estimate is the noise's (15 %-noise ellipse: 0.179 fitted for a true 0.175). The ring
//! starts from the ellipse of the points' principal axes (one standard deviation each way,
//! about the coordinatewise median), the chain from the principal axis. Coarse to fine: the
//! EM converges on about 8 points per node (every `j`-th point), then runs at most
//! [`FINE_ITERATIONS`] more over all of at most [`MAX_POINTS`] points. A ring that crosses
//! itself is untwisted by 2-opt moves.
//!
//! **Node counts** ([`NODE_COUNTS`]): the ring is fitted with 64 and with 32 nodes and the one
//! with the better AIC (log-likelihood less its effective degrees of freedom, the trace of the
//! smoother: about 0.78 per node) is kept; the chain gets that count. One count is not right
//! everywhere: on eight seeds of a 15 %-noise ellipse, 64 nodes came out 0.023–0.159 off
//! (the nodes follow the noise), 32 nodes 0.010–0.031, 128 nodes 0.09–0.21; a 10 %-noise S
//! outline needs the 64. A penalty that grows with the width instead (a smoothing bandwidth
//! of a fixed number of widths) shrank the ring to a point where the width was large against
//! the curve: a bending penalty on a closed curve pulls it inward, the more the smaller it is.
//!
//! **The score** ([`mixture_loglik`]): every candidate — the pipeline's curves, the ring, the
//! chain — is scored by one likelihood: points uniform along the curves (all of them
//! together, by length) plus isotropic Gaussian noise of width `σ`, and a uniform background
//! of weight `w` over the points' bounding box, `σ` and `w` fitted to their maximum likelihood
//! (Newton's method with EM as its safeguard), over at most [`SCORE_POINTS`]
//! points.
//!
//! **The choice** ([`RingFit::decide`]): the better of ring and chain by AIC replaces the
//! curves where, against them, it has
//! - a log-likelihood higher by more than its degrees of freedom (AIC, the curves counting as
//!   given);
//! - a width no larger than theirs;
//! - no larger a background share, to within [`MAX_EXTRA_BACKGROUND`];
//! - for a ring, an opening of at least [`MIN_OPENING`] widths ([`opening`]);
//!
//! and a chain counts as the better model only where its ends are at least
//! [`MIN_CHAIN_GAP`] widths apart (a chain run round a closed curve, leaving a gap, can fit a
//! nat or two better than the ring).
//!
//! Each test answers a failure met on the way:
//! - **width**: a single ring over an `R` with 130 % outliers, a `hello` or a CJK glyph reaches
//!   a higher likelihood than curves that lost a stroke, by blurring itself over the missing
//!   strokes (width 0.075 against the curves' 0.051 on the `R`);
//! - **background**: a ring fitted a part of a 2 %-noise CJK glyph tightly and called 55 % of
//!   the points background (the curves 36 %), and won the likelihood by 1 nat (0.116 → 0.419);
//! - **AIC against the curves**: a chain wound round a 5 %-noise gear with 30 % outliers and
//!   hooked into its middle beat the curves by 7 nats (0.054 → 0.264);
//! - **the chain, and the opening**: rings run along the 5–12 %-noise sines of the synthetic
//!   sets (open curves) and back, their two sides 0.9–2.0 widths apart, fitted the noisy bands
//!   better than the curves did. The chain fits them better still (sine with 5 % noise and
//!   30 % outliers: 0.081 → 0.045, open).
//!
//! **When it runs.** Only where it can matter: the output has at most [`MAX_CURVES`] curves
//! (the model is one curve), the samples are not clean (Stage 10c did not run the curves
//! through them), and Stage 9b's noise width is at least [`MIN_NOISE_FRACTION`] of the
//! points' bounding-box diagonal (below it the pipeline's curves follow the points within
//! their noise: the 1 %-noise ellipse's ring tied with the curves, 7 nats under them, in a
//! prototype over the 70 shared cases). The 32-node ring and the chain are fitted only where
//! the 64-node ring explains the points better than the curves and is at most
//! [`PRETEST_WIDTH`] times as wide; the 64-node ring stops after its coarse round where it is
//! wider than that already.
//!
//! **Measured** (`suite.py` on the 70 shared cases, against the build before): the 15 %-noise
//! ellipse 0.304 → 0.023 (one closed curve), the 10 %-noise gear 0.089 → 0.049, the 10 %-noise
//! S 0.283 → 0.080 (a chain along the stroke: one open curve for a closed outline), the
//! 5 %-noise B 0.135 → 0.119 (a ring: one curve for three), the 5 %-noise star with 50 %
//! outliers 0.205 → 0.138; the raw fish and apple outlines take the ring (looked at: the fish's tail and
//! the apple's stem followed). No other case changed. On the synthetic sets see BENCHMARKS.md.
//! What it does not do: keep corners (the model is smooth; a 2 %-noise star comes out 0.03
//! off at its tips), or fit several curves (two concentric circles at 3–12 % noise come out
//! as one ring, better by Hausdorff than the curves were, but one curve for two).
//!
//! Cost: 0.1–0.3 s where the models are fitted (3000–4500-point cases with 5–15 % noise),
//! nothing where the stage does not run; at 1M points (2 % noise, 10 % outliers, a glyph of
//! two curves) the 64-node ring stops after its coarse round.

use rayon::prelude::*;

use crate::geom::{BBox, Point, Polyline};
use crate::stages::estimate::median;
use crate::stages::projection::Moments;
use crate::stages::untangle::crosses;

/// Parameters of Stage 13.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[non_exhaustive]
pub struct RingParams {
    /// Fit one closed curve as a model and keep it where it explains the points better than
    /// the pipeline's curves. Default `true`.
    pub enabled: bool,
}

impl Default for RingParams {
    fn default() -> Self {
        RingParams { enabled: true }
    }
}

/// Nodes of the ring and of the chain: the stage fits both counts and keeps the one with the
/// better AIC (see the module docs).
pub const NODE_COUNTS: [usize; 2] = [64, 32];

/// The ring must open at least this many widths (see [`opening`]): two normals closer than
/// 2 widths make one mode, so sides that close cannot be told from one curve's band. Rings
/// of 5 %–12 %-noise sines (open curves) ran along them and back, 0.9–2.0 widths apart, and
/// fitted their noisy bands better than the curves (gains of 5–94 nats; the chain, fitted
/// since, is the test that settles those); the 15 %-noise ellipse's ring opens 2.9 widths.
pub const MIN_OPENING: f64 = 2.0;

/// A chain's ends must be at least this many of its widths apart for it to count as an open
/// curve (see [`RingFit::chain_beats_ring`]). A chain fitted to a closed curve runs round it
/// and leaves a gap, and with free ends it can fit a nat or two better than the ring: on the
/// synthetic sets such chains' ends were 1.2–4.2 widths apart (stars, gears, an ellipse, a
/// 5 %-noise B), the open curves' 6.2–18.3 (sines, a 2 %-noise spiral, a 10 %-noise S
/// stroke). Spirals at 5–8 % noise, whose turns merge, came out 1.1–2.9 apart.
pub const MIN_CHAIN_GAP: f64 = 5.0;

/// The ring may call at most this much larger a share of the points background than the
/// curves do. Without it a ring fitted a part of a 2 %-noise CJK glyph tightly, called 55 %
/// of the points background (the curves 36 %), and won the likelihood by 1 nat (Hausdorff
/// 0.116 → 0.419): a stroke left out is a share of the points. It was 0.01 while the scores
/// were fitted by EM that stopped short of the maximum, its backgrounds still near its start
/// (0.05) where the true one is near none; at the maximum the curves of a 15 %-noise ellipse
/// called 0.05 % of the points background and the ring, a better fit by 244 nats, 1.5 % (its
/// tighter width leaves the noise's far tail to the background), and 0.01 rejected the ring
/// (0.021 → 0.276, topology lost). 0.05 lies between the tail (0.015) and the stroke (0.19),
/// the geometric mean of the two.
pub const MAX_EXTRA_BACKGROUND: f64 = 0.05;

/// Points read by the fits at most (every `k`-th input point).
pub const MAX_POINTS: usize = 3_000;

/// The candidates' scores read at most this many of the fit's points (every `k`-th): they
/// are sums over the points, and the candidates the stage must tell apart differ by tens to
/// hundreds of nats over them.
pub const SCORE_POINTS: usize = 1_500;

/// The ring's EM first runs on about this many points per node (every `k`-th point; see
/// [`fit`]), when it has at least twice as many.
const COARSE_POINTS_PER_NODE: usize = 8;

/// The fit stops after its coarse round when the ring is this many times wider than the
/// widest it may be (see [`fit`]). A margin: the coarse ring's width is measured on about
/// `8·k` points and by the nodes' mixture (the final test uses the curve's), and the ring
/// must come out no wider than the curves in the end.
pub const PRETEST_WIDTH: f64 = 1.25;

/// EM iterations of the ring's round over all points at most, after a coarse round.
pub const FINE_ITERATIONS: usize = 30;

/// EM iterations of the ring at most (per round: coarse, then all points).
pub const MAX_ITERATIONS: usize = 200;

/// The stage runs only where the output has at most this many curves.
pub const MAX_CURVES: usize = 3;

/// The stage runs only where Stage 9b's noise width is at least this fraction of the points'
/// bounding-box diagonal.
pub const MIN_NOISE_FRACTION: f64 = 0.01;

/// EM of the ring stops when no node moved more than this fraction of the points' spread,
/// and the width changed by less than this fraction of itself.
const TOLERANCE: f64 = 1e-4;

/// The same for the coarse round, whose ring is only a start for the round over all points.
const COARSE_TOLERANCE: f64 = 1e-3;

/// The samples of a candidate's curves are this fraction of its width apart (a Gaussian summed
/// over samples one width apart differs from its integral along the curve by under 1e-8 of
/// it: Poisson summation, `2·exp(−2π²)`).
const SAMPLE_SPACING: f64 = 1.0;

/// Most samples of a candidate's curves.
const MAX_SAMPLES: f64 = 20_000.0;

/// A point's samples are those within this many widths of it.
const REACH: f64 = 5.0;

/// Newton (or EM) steps of a candidate's width and background weight at most.
const SCORE_ITERATIONS: usize = 50;

/// The background weight a candidate's fit starts from.
const INITIAL_BACKGROUND: f64 = 0.05;

/// Mixture terms below `e^NEGLIGIBLE` of a point's largest are left out (under 1e-16 of it).
const NEGLIGIBLE: f64 = -37.0;

/// The scores' fit stops when a step changes the width² by less than this fraction of itself
/// and the background weight by less than this (Newton's steps shrink quadratically, so the
/// fit is then far closer to the maximum than this).
const SCORE_TOLERANCE: f64 = 1e-6;

/// Background weight bounds of both fits.
const MIN_BACKGROUND: f64 = 1e-4;
const MAX_BACKGROUND: f64 = 0.99;

/// What Stage 13 measured.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RingFit {
    /// Points the ring was fitted to.
    pub points: usize,
    /// Points the two candidates were scored on.
    pub scored: usize,
    /// EM iterations of the ring.
    pub iterations: usize,
    /// Log-likelihood of the pipeline's curves (nats, over the points read).
    pub curves_loglik: f64,
    /// Noise width fitted to the pipeline's curves (input units).
    pub curves_sigma: f64,
    /// Background weight fitted to the pipeline's curves.
    pub curves_background: f64,
    /// Log-likelihood of the ring (`None` when its fit stopped after the coarse round, wider
    /// than [`PRETEST_WIDTH`] times the curves' width).
    pub ring_loglik: Option<f64>,
    /// Noise width fitted to the ring (input units).
    pub ring_sigma: f64,
    /// Background weight fitted to the ring (`None` as for `ring_loglik`).
    pub ring_background: Option<f64>,
    /// Self-crossings of the ring undone.
    pub uncrossed: usize,
    /// The ring's opening: the median over its nodes of the distance to the nearest node a
    /// quarter of the ring or more away, in ring widths (see [`opening`]).
    pub opening: f64,
    /// Nodes of the ring kept (of [`NODE_COUNTS`], by AIC).
    pub nodes: usize,
    /// Effective degrees of freedom of the ring kept.
    pub ring_dof: f64,
    /// Log-likelihood of the open chain (fitted when the ring explains the points better than
    /// the curves; `None` otherwise).
    pub chain_loglik: Option<f64>,
    /// Noise width fitted to the chain.
    pub chain_sigma: Option<f64>,
    /// Background weight fitted to the chain.
    pub chain_background: Option<f64>,
    /// Effective degrees of freedom of the chain.
    pub chain_dof: Option<f64>,
    /// Distance between the chain's ends, in its widths.
    pub chain_gap: Option<f64>,
    /// What the output is.
    pub choice: ModelChoice,
    /// The input points the model kept counts as background (its background weight times
    /// the input's points), when it replaced the curves.
    pub background_points: Option<usize>,
}

impl RingFit {
    /// Whether the ring beats the curves (see the module docs): a higher log-likelihood, a
    /// width no larger than the curves', no larger a background share (to within
    /// [`MAX_EXTRA_BACKGROUND`]), and an opening of at least [`MIN_OPENING`].
    pub fn ring_beats_curves(&self) -> bool {
        match (self.ring_loglik, self.ring_background) {
            (Some(l), Some(b)) => {
                dominates(l - self.ring_dof, self.ring_sigma, b, self)
                    && self.opening >= MIN_OPENING
            }
            _ => false,
        }
    }

    /// Whether the chain beats the curves (the same tests as the ring's, but the opening).
    pub fn chain_beats_curves(&self) -> bool {
        match (
            self.chain_loglik,
            self.chain_dof,
            self.chain_sigma,
            self.chain_background,
        ) {
            (Some(l), Some(d), Some(s), Some(b)) => dominates(l - d, s, b, self),
            _ => false,
        }
    }

    /// Whether the chain is the better of the two models by AIC (log-likelihood less the
    /// effective degrees of freedom).
    /// A chain whose ends are under [`MIN_CHAIN_GAP`] widths apart is a ring with a gap in it
    /// and never beats the ring.
    pub fn chain_beats_ring(&self) -> bool {
        if !self.chain_gap.is_some_and(|g| g >= MIN_CHAIN_GAP) {
            return false;
        }
        match (self.ring_loglik, self.chain_loglik, self.chain_dof) {
            (Some(r), Some(c), Some(cd)) => c - cd > r - self.ring_dof,
            (None, Some(_), Some(_)) => true,
            _ => false,
        }
    }

    /// The candidate the stage keeps: the better model by AIC, where it beats the curves.
    pub fn decide(&self) -> ModelChoice {
        if self.chain_beats_ring() {
            if self.chain_beats_curves() {
                return ModelChoice::Chain;
            }
        } else if self.ring_beats_curves() {
            return ModelChoice::Ring;
        }
        ModelChoice::Curves
    }
}

/// Which candidate Stage 13 kept.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ModelChoice {
    /// The pipeline's curves.
    #[default]
    Curves,
    /// The ring (one closed curve).
    Ring,
    /// The chain (one open curve).
    Chain,
}

/// A candidate's fit: log-likelihood, width and background weight.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Score {
    /// Log-likelihood (nats).
    pub loglik: f64,
    /// Noise width.
    pub sigma: f64,
    /// Background weight.
    pub background: f64,
}

/// The fitted ring.
#[derive(Clone, Debug)]
pub struct Ring {
    /// The nodes, in order round the ring.
    pub nodes: Vec<Point>,
    /// EM iterations run.
    pub iterations: usize,
    /// The noise width the EM fitted.
    pub sigma: f64,
    /// Self-crossings undone (see [`fit`]).
    pub uncrossed: usize,
    /// Whether the fit ran to the end; `false` when it stopped after its coarse round, the
    /// ring wider than it may be.
    pub complete: bool,
    /// Effective degrees of freedom of the fit: `2 · tr((G + μ·DᵀD)⁻¹ G)`, `G` the nodes'
    /// responsibility sums (the trace of the smoother that maps the points to the nodes, for
    /// both coordinates).
    pub dof: f64,
}

/// The points' spread: centre (coordinatewise median), principal axes and their standard
/// deviations.
fn principal_ellipse(points: &[Point]) -> Option<(Point, Point, f64, f64)> {
    let med = |mut v: Vec<f64>| median(&mut v);
    let c = Point::new(
        med(points.iter().map(|p| p.x).collect()),
        med(points.iter().map(|p| p.y).collect()),
    );
    let n = points.len() as f64;
    // Second moments about the median (not the mean: a blob of outliers moves it less).
    let mut m = Moments::default();
    for p in points {
        m.add(*p - c);
    }
    let (sxx, sxy, syy) = (m.sxx, m.sxy, m.syy);
    let (sxx, sxy, syy) = (sxx / n, sxy / n, syy / n);
    // Eigenvalues of the 2×2 covariance.
    let tr = 0.5 * (sxx + syy);
    let det = sxx * syy - sxy * sxy;
    let disc = (tr * tr - det).max(0.0).sqrt();
    let (l0, l1) = (tr + disc, (tr - disc).max(0.0));
    let theta = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    let u = Point::new(theta.cos(), theta.sin());
    let (s0, s1) = (l0.sqrt(), l1.sqrt());
    (s0 > 0.0 && s0.is_finite()).then_some((c, u, s0, s1))
}

/// Solves `A x = b` for a symmetric positive definite `A` (row-major, `k × k`) and two right
/// sides, by Cholesky. Written by hand: a 64 × 64 system per EM iteration needs no linear
/// algebra crate. `None` if `A` is not positive definite.
pub(crate) fn cholesky_solve(a: &mut [f64], k: usize, b: &mut [Point]) -> Option<()> {
    cholesky_factor(a, k)?;
    cholesky_apply(a, k, b);
    Some(())
}

/// Overwrites the lower triangle of `a` with its Cholesky factor; `None` if `a` is not
/// positive definite.
fn cholesky_factor(a: &mut [f64], k: usize) -> Option<()> {
    for j in 0..k {
        let mut d = a[j * k + j];
        for m in 0..j {
            d -= a[j * k + m] * a[j * k + m];
        }
        if !(d > 0.0) {
            return None;
        }
        let d = d.sqrt();
        a[j * k + j] = d;
        for i in j + 1..k {
            let mut s = a[i * k + j];
            for m in 0..j {
                s -= a[i * k + m] * a[j * k + m];
            }
            a[i * k + j] = s / d;
        }
    }
    Some(())
}

/// Solves `L Lᵀ x = b` in place, `L` the factor [`cholesky_factor`] left in `a`.
fn cholesky_apply(a: &[f64], k: usize, b: &mut [Point]) {
    for i in 0..k {
        let mut s = b[i];
        for m in 0..i {
            s -= b[m] * a[i * k + m];
        }
        b[i] = s / a[i * k + i];
    }
    for i in (0..k).rev() {
        let mut s = b[i];
        for m in i + 1..k {
            s -= b[m] * a[m * k + i];
        }
        b[i] = s / a[i * k + i];
    }
}

/// Fits the ring to `points` (see the module docs). A ring that comes out of the coarse round
/// more than [`PRETEST_WIDTH`] times wider than `widest` is returned as it is, incomplete (the
/// stage then keeps the curves: the ring may not be wider than they are). `None` for fewer
/// than `nodes` points, points with no spread, or a fit that did not stay finite.
pub fn fit(points: &[Point], widest: f64, nodes: usize) -> Option<Ring> {
    fit_model(points, true, widest, nodes)
}

/// Fits a chain of `nodes` nodes (an open curve) to `points` by the same EM as [`fit`]'s
/// ring, from the segment of the points' principal axis (as long as a uniform spread of the
/// points' standard deviation along it). It is the alternative the ring must beat (see the
/// module docs).
pub fn fit_chain(points: &[Point], nodes: usize) -> Option<Ring> {
    fit_model(points, false, f64::INFINITY, nodes)
}

fn fit_model(points: &[Point], closed: bool, widest: f64, k: usize) -> Option<Ring> {
    if k < 4 || points.len() < k {
        return None;
    }
    let (c, u, s0, s1) = principal_ellipse(points)?;
    let spread = (s0 * s0 + s1 * s1).sqrt();
    let v = u.perp();
    let tau = std::f64::consts::TAU;
    let half = 3f64.sqrt() * s0;
    let nodes = (0..k)
        .map(|j| {
            if closed {
                let t = tau * j as f64 / k as f64;
                c + u * (s0 * t.cos()) + v * (s1 * t.sin())
            } else {
                c + u * (half * (2.0 * j as f64 / (k - 1) as f64 - 1.0))
            }
        })
        .collect();
    let sigma2 = 0.25 * spread * spread;
    let bbox = BBox::of(points)?;
    let area = bbox.width() * bbox.height();
    let log_bg_density = if area > 0.0 {
        -area.ln()
    } else {
        return None;
    };
    let mut state = EmState {
        nodes,
        closed,
        sigma2,
        w: 0.05,
        weights: Vec::new(),
    };
    // Coarse to fine: the EM first converges on about `COARSE_POINTS_PER_NODE` points per
    // node, then goes on over all of them for at most `FINE_ITERATIONS` (most iterations are
    // then on a few of the points).
    let mut iterations = 0;
    let coarse_points = COARSE_POINTS_PER_NODE * k;
    if points.len() >= 2 * coarse_points {
        let stride = points.len() / coarse_points;
        let coarse: Vec<Point> = points.iter().step_by(stride).copied().collect();
        iterations += em(
            &coarse,
            &mut state,
            log_bg_density,
            spread,
            MAX_ITERATIONS,
            COARSE_TOLERANCE,
        )?;
        if state.sigma2.sqrt() > PRETEST_WIDTH * widest {
            return Some(Ring {
                nodes: state.nodes,
                iterations,
                sigma: state.sigma2.sqrt(),
                uncrossed: 0,
                complete: false,
                dof: f64::NAN,
            });
        }
    }
    let fine = if iterations > 0 {
        FINE_ITERATIONS
    } else {
        MAX_ITERATIONS
    };
    iterations += em(points, &mut state, log_bg_density, spread, fine, TOLERANCE)?;
    // A ring or chain that crosses itself is no valid polygon or simple curve: its crossings
    // are undone by 2-opt moves and the EM goes on from the untwisted one.
    let mut uncrossed = uncross(&mut state.nodes, closed);
    if uncrossed > 0 {
        iterations += em(
            points,
            &mut state,
            log_bg_density,
            spread,
            FINE_ITERATIONS,
            TOLERANCE,
        )?;
        uncrossed += uncross(&mut state.nodes, closed);
    }
    let dof = effective_dof(&state.weights, closed, points.len());
    let (nodes, sigma) = (state.nodes, state.sigma2.sqrt());
    nodes.iter().all(|p| p.is_finite()).then_some(Ring {
        nodes,
        iterations,
        sigma,
        uncrossed,
        complete: true,
        dof,
    })
}

/// The EM state of a ring (or of a chain: `closed` false).
struct EmState {
    nodes: Vec<Point>,
    closed: bool,
    sigma2: f64,
    w: f64,
    /// Each node's responsibility sum in the last iteration.
    weights: Vec<f64>,
}

/// The bending penalty's matrix `DᵀD` (row-major, `k × k`), `D` the second difference of a
/// ring (cyclic) or of a chain (interior nodes only: its ends are free).
fn bending(k: usize, closed: bool) -> Vec<f64> {
    let mut m = vec![0.0; k * k];
    let rows = if closed { 0..k } else { 1..k.saturating_sub(1) };
    for r in rows {
        let idx = [(r + k - 1) % k, r, (r + 1) % k];
        let w = [1.0, -2.0, 1.0];
        for a in 0..3 {
            for b in 0..3 {
                m[idx[a] * k + idx[b]] += w[a] * w[b];
            }
        }
    }
    m
}

/// Runs the ring's EM on `points` from `state` until it converges or [`MAX_ITERATIONS`]
/// iterations; returns the iterations run, `None` if the fit did not stay finite.
fn em(
    points: &[Point],
    state: &mut EmState,
    log_bg_density: f64,
    spread: f64,
    max_iterations: usize,
    tolerance: f64,
) -> Option<usize> {
    let k = state.nodes.len();
    let tau = std::f64::consts::TAU;
    let n = points.len() as f64;
    let EmState {
        nodes,
        closed,
        sigma2,
        w,
        weights,
    } = state;
    let mut iterations = 0;
    // The bending penalty: `mu · DᵀD`.
    let mu = n / k as f64;
    let bend = bending(k, *closed);
    for _ in 0..max_iterations {
        iterations += 1;
        let inv2s = 0.5 / *sigma2;
        let log_norm = -(tau * *sigma2).ln() - (k as f64).ln();
        let (lw, lb) = ((1.0 - *w).ln(), w.ln() + log_bg_density);
        // E step, in parallel over chunks of points (each collects in order): per node the
        // responsibility sum and the weighted point sum, the curve share, and the weighted
        // squared distances for the width (over the nodes before this step's update: one pass
        // over the points per iteration).
        let parts: Vec<(Vec<f64>, Vec<Point>, f64, f64)> = points
            .par_chunks(256)
            .map(|chunk| {
                let mut g = vec![0.0; k];
                let mut bsum = vec![Point::ZERO; k];
                let (mut rsum, mut dsum) = (0.0, 0.0);
                let mut d2 = vec![0.0; k];
                let mut e = vec![0.0; k];
                for p in chunk {
                    let mut dmin = f64::INFINITY;
                    for (dj, q) in d2.iter_mut().zip(nodes.iter()) {
                        *dj = p.dist2(*q);
                        dmin = dmin.min(*dj);
                    }
                    let amax = -dmin * inv2s;
                    let mut s = 0.0;
                    let mut sd = 0.0;
                    for (ej, &dj) in e.iter_mut().zip(&d2) {
                        let a = -dj * inv2s - amax;
                        *ej = if a > NEGLIGIBLE { a.exp() } else { 0.0 };
                        s += *ej;
                        sd += *ej * dj;
                    }
                    let lc = lw + amax + s.ln() + log_norm;
                    let top = lc.max(lb);
                    let r = (lc - top).exp() / ((lc - top).exp() + (lb - top).exp());
                    rsum += r;
                    dsum += r * sd / s;
                    let f = r / s;
                    for j in 0..k {
                        if e[j] > 0.0 {
                            let rij = f * e[j];
                            g[j] += rij;
                            bsum[j] += *p * rij;
                        }
                    }
                }
                (g, bsum, rsum, dsum)
            })
            .collect();
        let mut g = vec![0.0; k];
        let mut rhs = vec![Point::ZERO; k];
        let (mut rsum, mut dsum) = (0.0, 0.0);
        for (pg, pb, pr, pd) in parts {
            for j in 0..k {
                g[j] += pg[j];
                rhs[j] += pb[j];
            }
            rsum += pr;
            dsum += pd;
        }
        // M step: the width and the background weight, then the nodes.
        let new_sigma2 = dsum / (2.0 * rsum.max(f64::MIN_POSITIVE));
        if !(new_sigma2 > 0.0 && new_sigma2.is_finite()) {
            return None;
        }
        let change = (new_sigma2.sqrt() / sigma2.sqrt() - 1.0).abs();
        *sigma2 = new_sigma2;
        let mut a: Vec<f64> = bend.iter().map(|b| mu * b).collect();
        for i in 0..k {
            a[i * k + i] += g[i];
        }
        cholesky_solve(&mut a, k, &mut rhs)?;
        *weights = g;
        let moved = nodes
            .iter()
            .zip(&rhs)
            .map(|(a, b)| a.dist(*b))
            .fold(0.0, f64::max);
        *nodes = rhs;
        *w = (1.0 - rsum / n).clamp(MIN_BACKGROUND, MAX_BACKGROUND);
        if moved < tolerance * spread && change < tolerance {
            break;
        }
    }
    Some(iterations)
}

/// The median over the nodes of the distance to the nearest node at least a quarter of the
/// ring away (in ring order), over `sigma`. A ring that runs along an open curve and back has
/// its two sides about a width apart (see [`MIN_OPENING`]).
pub fn opening(nodes: &[Point], sigma: f64) -> f64 {
    let k = nodes.len();
    if k < 4 || !(sigma > 0.0) {
        return 0.0;
    }
    let mut near: Vec<f64> = (0..k)
        .map(|i| {
            (k / 4..=k - k / 4)
                .map(|step| nodes[i].dist2(nodes[(i + step) % k]))
                .fold(f64::INFINITY, f64::min)
                .sqrt()
        })
        .collect();
    median(&mut near) / sigma
}

/// The effective degrees of freedom of a fit whose last M step weighed the nodes by
/// `weights`, over `n` points (see [`Ring::dof`]).
fn effective_dof(weights: &[f64], closed: bool, n: usize) -> f64 {
    let k = weights.len();
    if k == 0 {
        return f64::NAN;
    }
    let mu = n as f64 / k as f64;
    let mut a: Vec<f64> = bending(k, closed).iter().map(|b| mu * b).collect();
    for i in 0..k {
        a[i * k + i] += weights[i];
    }
    if cholesky_factor(&mut a, k).is_none() {
        return f64::NAN;
    }
    // The diagonal of A⁻¹, one unit column at a time.
    let mut trace = 0.0;
    for i in 0..k {
        let mut col = vec![Point::ZERO; k];
        col[i] = Point::new(1.0, 0.0);
        cholesky_apply(&a, k, &mut col);
        trace += weights[i] * col[i].x;
    }
    2.0 * trace
}

/// Undoes the self-crossings of a ring (`closed`) or chain by 2-opt moves (the nodes between
/// two crossing edges visited the other way round); returns the moves made. Every move
/// shortens the curve, so no sequence of them cycles; at most `4 · nodes` moves.
fn uncross(nodes: &mut [Point], closed: bool) -> usize {
    let k = nodes.len();
    // Edge `i` runs from node `i` to node `i + 1` (round the ring when closed).
    let edges = if closed { k } else { k.saturating_sub(1) };
    let mut moves = 0;
    'search: while moves < 4 * k {
        for i in 0..edges {
            // Edges `i` and `j`, not neighbours (round the ring, the last and the first are).
            for j in i + 2..edges - usize::from(closed && i == 0) {
                let (a, b) = (nodes[i], nodes[(i + 1) % k]);
                let (c, d) = (nodes[j], nodes[(j + 1) % k]);
                if crosses(a, b, c, d) {
                    nodes[i + 1..=j].reverse();
                    moves += 1;
                    continue 'search;
                }
            }
        }
        break;
    }
    moves
}

/// Whether a model with log-likelihood `loglik` (less its degrees of freedom: AIC), width
/// `sigma` and background `background` beats the curves of `fit`: a higher likelihood, no
/// wider, and no larger a background share (to within [`MAX_EXTRA_BACKGROUND`]). The curves
/// count as given: they were not fitted to the likelihood. Without the degrees of freedom a
/// chain that wound round a 5 %-noise gear with 30 % outliers and hooked into its middle beat
/// the curves by 7 nats (Hausdorff 0.054 → 0.264).
fn dominates(loglik: f64, sigma: f64, background: f64, fit: &RingFit) -> bool {
    loglik > fit.curves_loglik
        && sigma <= fit.curves_sigma
        && background <= fit.curves_background + MAX_EXTRA_BACKGROUND
}

/// Samples along `curves` about `step` apart, each with its share of their total length.
fn samples(curves: &[Polyline], step: f64) -> Vec<(Point, f64)> {
    let total: f64 = curves.iter().map(Polyline::length).sum();
    let mut out = Vec::new();
    if !(total > 0.0) {
        return out;
    }
    for c in curves {
        for (a, b) in c.edges() {
            let len = a.dist(b);
            if len == 0.0 {
                continue;
            }
            let m = (len / step).ceil().max(1.0) as usize;
            let share = len / (m as f64 * total);
            for j in 0..m {
                out.push((a.lerp(b, (j as f64 + 0.5) / m as f64), share));
            }
        }
    }
    out
}

/// Log-likelihood of `points` under the model of the module docs: uniform along `curves` plus
/// Gaussian noise, and a uniform background over `area`; the width (starting from `sigma0`)
/// and the background weight fitted to their maximum. `None` when the curves have no length.
pub fn mixture_loglik(
    points: &[Point],
    curves: &[Polyline],
    sigma0: f64,
    area: f64,
) -> Option<Score> {
    mixture_fit(points, curves, sigma0, area).map(|(score, _)| score)
}

/// [`mixture_loglik`] and each point's log-likelihood under the fitted model (in `points`'
/// order; they sum to the score's `loglik`), for paired comparisons of two candidates on the
/// same points (Stage 14).
pub fn mixture_loglik_pointwise(
    points: &[Point],
    curves: &[Polyline],
    sigma0: f64,
    area: f64,
) -> Option<(Score, Vec<f64>)> {
    let (score, near) = mixture_fit(points, curves, sigma0, area)?;
    let values = pointwise(&near, score.sigma * score.sigma, score.background, area);
    Some((score, values))
}

/// Every point's samples within reach, (squared distance, share), in one array: point `i`'s
/// are `pairs[ends[i − 1]..ends[i]]` (a list per point grew by reallocation, a tenth of a
/// fit's time).
struct Neighbours {
    ends: Vec<usize>,
    pairs: Vec<(f64, f64)>,
}

impl Neighbours {
    /// Points.
    fn len(&self) -> usize {
        self.ends.len()
    }

    /// Point `i`'s list.
    fn list(&self, i: usize) -> &[(f64, f64)] {
        let start = if i == 0 { 0 } else { self.ends[i - 1] };
        &self.pairs[start..self.ends[i]]
    }

    /// The lists in order, in chunks of [`WIDTH_CHUNK`] points.
    fn chunks(&self) -> impl IndexedParallelIterator<Item = impl Iterator<Item = &[(f64, f64)]>> {
        let n = self.len();
        (0..n.div_ceil(WIDTH_CHUNK))
            .into_par_iter()
            .map(move |c| (c * WIDTH_CHUNK..((c + 1) * WIDTH_CHUNK).min(n)).map(|i| self.list(i)))
    }
}

/// The background share Stage 14's trigger reads: the score's fit as it was first made, by
/// EM from `sigma0` and a background of 5 %, at most 50 steps, stopping
/// where a step changes the width and the weight by under 1e-4 (and starting again from
/// there where the lists are rebuilt wider). Not the maximum: where the likelihood is flat in
/// the weight — points in the far tails of the curves' band, such as a filled serif's — EM
/// creeps and stops with a share well above it, and where the curves fit, it falls to the
/// floor within its steps. The trigger was calibrated on these values (a serif S draw's first
/// pass: 1.4 % here, 0.01 % at the maximum, where a band 3.5 times the noise's explains
/// every point; the finer grids it then tries explain the points by 3 000 nats more). A
/// statistic of the band's tail that does not depend on a schedule is still to be found. It
/// costs what the score did before Newton's fit (up to 50 passes over the lists), once per
/// run without background.
pub fn scheduled_em_background(
    points: &[Point],
    curves: &[Polyline],
    sigma0: f64,
    area: f64,
) -> Option<f64> {
    mixture_fit_with(points, curves, sigma0, area, WidthFit::ScheduledEm).map(|f| f.0.background)
}

/// How [`mixture_fit_with`] fits the width and background weight.
#[derive(Clone, Copy)]
enum WidthFit {
    /// To the maximum ([`fit_width`]), each rebuild going on from the fit before.
    Newton,
    /// EM's schedule ([`scheduled_em_background`]), each rebuild starting again.
    ScheduledEm,
}

/// EM steps of [`WidthFit::ScheduledEm`] at most, and its tolerance.
const EM_SCHEDULE: (usize, f64) = (50, 1e-4);

/// The fit of [`mixture_loglik`] and the neighbour lists it was made on.
fn mixture_fit(
    points: &[Point],
    curves: &[Polyline],
    sigma0: f64,
    area: f64,
) -> Option<(Score, Neighbours)> {
    mixture_fit_with(points, curves, sigma0, area, WidthFit::Newton)
}

/// [`mixture_fit`] by `how`.
fn mixture_fit_with(
    points: &[Point],
    curves: &[Polyline],
    sigma0: f64,
    area: f64,
    how: WidthFit,
) -> Option<(Score, Neighbours)> {
    if !(sigma0 > 0.0 && sigma0.is_finite() && area > 0.0) {
        return None;
    }
    let mut sigma0 = sigma0;
    // The neighbour lists reach `REACH · sigma0`. Lists cut short bias the width low (a 3σ
    // reach fitted 0.25 for a true 0.35), so where the width came out wider than `sigma0`
    // they are rebuilt around a quarter more than it (three times at most), the fit going on
    // from where it stopped.
    let mut start = (sigma0 * sigma0, INITIAL_BACKGROUND);
    let mut last = None;
    for _ in 0..4 {
        let total: f64 = curves.iter().map(Polyline::length).sum();
        let step = (SAMPLE_SPACING * sigma0).max(total / MAX_SAMPLES);
        let smp = samples(curves, step);
        if smp.is_empty() {
            return None;
        }
        let reach = REACH * sigma0;
        let near = neighbours(points, &smp, reach);
        let score = match how {
            WidthFit::Newton => fit_width(&near, start.0, start.1, area),
            WidthFit::ScheduledEm => scheduled_em(&near, sigma0, area),
        };
        let wide = score.sigma > sigma0;
        start = (score.sigma * score.sigma, score.background);
        last = Some((score, near));
        if !wide {
            break;
        }
        sigma0 = 1.25 * score.sigma;
    }
    last
}

/// For each point, its samples (not empty) within `reach`: (squared distance, share). A
/// bucket grid of cells of side `reach` over the samples, by hand: `geom::BucketGrid` and
/// `geom::KdTree` answer k-nearest queries only, and this needs every sample within a radius.
fn neighbours(points: &[Point], smp: &[(Point, f64)], reach: f64) -> Neighbours {
    let mut bb = BBox {
        min: smp[0].0,
        max: smp[0].0,
    };
    for p in smp.iter().map(|s| s.0).chain(points.iter().copied()) {
        bb.include(p);
    }
    let side = reach;
    let nx = ((bb.width() / side).floor() as usize + 1).min(1 << 12);
    let ny = ((bb.height() / side).floor() as usize + 1).min(1 << 12);
    let cell = |p: Point| -> (usize, usize) {
        let cx = (((p.x - bb.min.x) / side) as usize).min(nx - 1);
        let cy = (((p.y - bb.min.y) / side) as usize).min(ny - 1);
        (cx, cy)
    };
    let mut buckets: Vec<Vec<usize>> = vec![Vec::new(); nx * ny];
    for (i, s) in smp.iter().enumerate() {
        let (cx, cy) = cell(s.0);
        buckets[cy * nx + cx].push(i);
    }
    let r2 = reach * reach;
    let parts: Vec<Neighbours> = points
        .par_chunks(WIDTH_CHUNK)
        .map(|chunk| {
            let (mut ends, mut pairs) = (Vec::with_capacity(chunk.len()), Vec::new());
            for p in chunk {
                let (cx, cy) = cell(*p);
                for y in cy.saturating_sub(1)..(cy + 2).min(ny) {
                    for x in cx.saturating_sub(1)..(cx + 2).min(nx) {
                        for &i in &buckets[y * nx + x] {
                            let d2 = p.dist2(smp[i].0);
                            if d2 <= r2 {
                                pairs.push((d2, smp[i].1));
                            }
                        }
                    }
                }
                ends.push(pairs.len());
            }
            Neighbours { ends, pairs }
        })
        .collect();
    let total = parts.iter().map(|p| p.pairs.len()).sum();
    let mut near = Neighbours {
        ends: Vec::with_capacity(points.len()),
        pairs: Vec::with_capacity(total),
    };
    for part in parts {
        let base = near.pairs.len();
        near.ends.extend(part.ends.iter().map(|e| e + base));
        near.pairs.extend(part.pairs);
    }
    near
}

/// Each point's log-likelihood from its neighbour lists, at width² `sigma2` and background
/// weight `w`.
fn pointwise(near: &Neighbours, sigma2: f64, w: f64, area: f64) -> Vec<f64> {
    let norm = 1.0 / (std::f64::consts::TAU * sigma2);
    (0..near.len())
        .map(|i| near.list(i))
        .map(|list| {
            let f = kernel_moments(list, 0.5 / sigma2)[0];
            ((1.0 - w) * f * norm + w / area).ln()
        })
        .collect()
}

/// The Gaussian kernel moments over one point's neighbour list (`inv2s = 1/2σ²`, `t =
/// d²/2σ²`): `Σ share·e^(−t)`, the same weighted by `t`, and by `t²`.
fn kernel_moments(list: &[(f64, f64)], inv2s: f64) -> [f64; 3] {
    let mut m = [0.0; 3];
    for &(d2, share) in list {
        let t = d2 * inv2s;
        if -t < NEGLIGIBLE {
            continue;
        }
        let x = share * (-t).exp();
        m[0] += x;
        m[1] += x * t;
        m[2] += x * t * t;
    }
    m
}

/// The score's log-likelihood at one (width², background weight), with its gradient and
/// Hessian in (`s = ln σ²`, `w`) and the EM update from there.
#[derive(Clone, Copy, Debug)]
struct WidthEval {
    sigma2: f64,
    w: f64,
    loglik: f64,
    /// ∂/∂s, ∂/∂w.
    grad: [f64; 2],
    /// ∂²/∂s², ∂²/∂s∂w, ∂²/∂w².
    hess: [f64; 3],
    /// The EM step's (σ², w).
    em: (f64, f64),
}

/// Points per chunk of [`evaluate_width`]'s parallel sums, fixed so that the sums are added in
/// the same order on every run and machine.
const WIDTH_CHUNK: usize = 2048;

/// [`WidthEval`] at (`sigma2`, `w`). With `c = 1/2πσ²`, a point's curve density is `g = c·F0`
/// and its mixture density `p = (1 − w)·g + w/A`; `∂g/∂s = c·(F1 − F0)` and
/// `∂²g/∂s² = c·(F2 − 3·F1 + F0)` from the kernel moments `F0, F1, F2`
/// ([`kernel_moments`]), and `∂p/∂w = 1/A − g`.
fn evaluate_width(near: &Neighbours, sigma2: f64, w: f64, area: f64) -> WidthEval {
    let b = 1.0 / area;
    let c = 1.0 / (std::f64::consts::TAU * sigma2);
    let inv2s = 0.5 / sigma2;
    // ll, gs, gw, hss, hsw, hww, Σr, Σr·F1/F0.
    let partial: Vec<[f64; 8]> = near
        .chunks()
        .map(|chunk| {
            let mut a = [0.0; 8];
            for list in chunk {
                let [f0, f1, f2] = kernel_moments(list, inv2s);
                let g = c * f0;
                let g1 = c * (f1 - f0);
                let g2 = c * (f2 - 3.0 * f1 + f0);
                let p = (1.0 - w) * g + w * b;
                let ps = (1.0 - w) * g1 / p;
                let pw = (b - g) / p;
                a[0] += p.ln();
                a[1] += ps;
                a[2] += pw;
                a[3] += (1.0 - w) * g2 / p - ps * ps;
                a[4] += -g1 / p - ps * pw;
                a[5] += -pw * pw;
                if f0 > 0.0 {
                    let r = (1.0 - w) * g / p;
                    a[6] += r;
                    a[7] += r * f1 / f0;
                }
            }
            a
        })
        .collect();
    let mut a = [0.0; 8];
    for q in &partial {
        for (x, y) in a.iter_mut().zip(q) {
            *x += y;
        }
    }
    let n = near.len() as f64;
    let em = if a[6] > 0.0 {
        (
            (sigma2 * a[7] / a[6]).max(f64::MIN_POSITIVE),
            (1.0 - a[6] / n).clamp(MIN_BACKGROUND, MAX_BACKGROUND),
        )
    } else {
        (sigma2, w)
    };
    WidthEval {
        sigma2,
        w,
        loglik: a[0],
        grad: [a[1], a[2]],
        hess: [a[3], a[4], a[5]],
        em,
    }
}

/// The Newton step of `e` in (`s = ln σ²`, `w`) as a new (σ², w), `w` kept within its bounds
/// (on a bound, the best `s` for it); `None` where the Hessian is not negative definite.
fn newton_step(e: &WidthEval) -> Option<(f64, f64)> {
    let [gs, gw] = e.grad;
    let [hss, hsw, hww] = e.hess;
    let det = hss * hww - hsw * hsw;
    if !(hss < 0.0 && det > 0.0) {
        return None;
    }
    let mut ds = (-gs * hww + gw * hsw) / det;
    let mut dw = (gs * hsw - gw * hss) / det;
    let w = e.w + dw;
    if !(MIN_BACKGROUND..=MAX_BACKGROUND).contains(&w) {
        dw = w.clamp(MIN_BACKGROUND, MAX_BACKGROUND) - e.w;
        ds = -(gs + hsw * dw) / hss;
    }
    let ds = ds.clamp(-MAX_LOG_STEP, MAX_LOG_STEP);
    Some((e.sigma2 * ds.exp(), e.w + dw))
}

/// Largest change of `ln σ²` in one Newton step of the scores' fit.
const MAX_LOG_STEP: f64 = 1.0;

/// EM of the width and background weight over fixed neighbour lists from (`sigma0`, 5 %), by
/// [`EM_SCHEDULE`] (see [`scheduled_em_background`]).
fn scheduled_em(near: &Neighbours, sigma0: f64, area: f64) -> Score {
    let (steps, tolerance) = EM_SCHEDULE;
    let (mut sigma2, mut w) = (sigma0 * sigma0, INITIAL_BACKGROUND);
    let mut e = evaluate_width(near, sigma2, w, area);
    for _ in 0..steps {
        let (new_sigma2, new_w) = e.em;
        let done = (new_sigma2 / sigma2 - 1.0).abs() < tolerance && (new_w - w).abs() < tolerance;
        (sigma2, w) = (new_sigma2, new_w);
        e = evaluate_width(near, sigma2, w, area);
        if done {
            break;
        }
    }
    Score {
        loglik: e.loglik,
        sigma: sigma2.sqrt(),
        background: w,
    }
}

/// The maximum-likelihood width and background weight over fixed neighbour lists, from
/// (`sigma2`, `w`): Newton's method on (`ln σ²`, `w`), quadratically convergent where EM (the
/// first version) converged linearly and ran 30–50 passes over the lists, some fits stopping
/// at its cap unconverged. A Newton step that does not raise the log-likelihood, or that the
/// curvature does not allow, is replaced by EM's, which always does.
fn fit_width(near: &Neighbours, sigma2: f64, w: f64, area: f64) -> Score {
    let w = w.clamp(MIN_BACKGROUND, MAX_BACKGROUND);
    let mut cur = evaluate_width(near, sigma2, w, area);
    for _ in 0..SCORE_ITERATIONS {
        let mut next = None;
        if let Some((s2, w)) = newton_step(&cur) {
            let e = evaluate_width(near, s2, w, area);
            if e.loglik >= cur.loglik {
                next = Some(e);
            }
        }
        let next = match next {
            Some(e) => e,
            None => {
                let (s2, w) = cur.em;
                let e = evaluate_width(near, s2, w, area);
                if !(e.loglik >= cur.loglik) {
                    break;
                }
                e
            }
        };
        let done = (next.sigma2 / cur.sigma2 - 1.0).abs() < SCORE_TOLERANCE
            && (next.w - cur.w).abs() < SCORE_TOLERANCE;
        cur = next;
        if done {
            break;
        }
    }
    Score {
        loglik: cur.loglik,
        sigma: cur.sigma2.sqrt(),
        background: cur.w,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::{gauss, Lcg};

    /// `n` samples of the ellipse with semi-axes 1 and 0.6, with Gaussian noise of `noise`
    /// per coordinate.
    /// `k` vertices of the ellipse of [`ellipse_points`] (semi-axes 1 and 0.6), evenly in
    /// angle.
    fn ellipse_truth(k: usize) -> Vec<Point> {
        (0..k)
            .map(|j| {
                let t = std::f64::consts::TAU * j as f64 / k as f64;
                Point::new(t.cos(), 0.6 * t.sin())
            })
            .collect()
    }

    fn ellipse_points(n: usize, noise: f64, seed: u64) -> Vec<Point> {
        let mut lcg = Lcg(seed);
        (0..n)
            .map(|i| {
                let t = std::f64::consts::TAU * i as f64 / n as f64;
                let dx = gauss(&mut lcg, noise);
                let dy = gauss(&mut lcg, noise);
                Point::new(t.cos() + dx, 0.6 * t.sin() + dy)
            })
            .collect()
    }

    #[test]
    fn cholesky_solves_a_small_system() {
        // [[4, 2], [2, 3]] x = b
        let mut a = vec![4.0, 2.0, 2.0, 3.0];
        let mut b = vec![Point::new(2.0, 8.0), Point::new(3.0, 9.0)];
        cholesky_solve(&mut a, 2, &mut b).unwrap();
        // x = A⁻¹ b: A⁻¹ = [[3, -2], [-2, 4]] / 8
        assert!((b[0].x - 0.0).abs() < 1e-12 && (b[1].x - 1.0).abs() < 1e-12);
        assert!((b[0].y - 0.75).abs() < 1e-12 && (b[1].y - 2.5).abs() < 1e-12);
        let mut not_pd = vec![1.0, 2.0, 2.0, 1.0];
        assert!(cholesky_solve(&mut not_pd, 2, &mut b).is_none());
    }

    /// Symmetric Hausdorff distance between two closed polylines, over dense samples of both.
    fn hausdorff(a: &[Point], b: &[Point]) -> f64 {
        let dense = |p: &[Point]| samples(&[Polyline::new(p.to_vec(), true)], 1e-3);
        let (da, db) = (dense(a), dense(b));
        let one_way = |x: &[(Point, f64)], y: &[(Point, f64)]| {
            x.iter()
                .map(|p| {
                    y.iter()
                        .map(|q| p.0.dist2(q.0))
                        .fold(f64::INFINITY, f64::min)
                })
                .fold(0.0, f64::max)
                .sqrt()
        };
        one_way(&da, &db).max(one_way(&db, &da))
    }

    #[test]
    fn ring_deconvolves_a_very_noisy_ellipse() {
        // Semi-axes 1 and 0.6, σ = 0.35 per coordinate (15 % of the diagonal 2.33): the points
        // fill the ellipse, and its principal curve would shrink by about σ²/2r.
        let pts = ellipse_points(3000, 0.35, 3);
        let ring = fit(&pts, f64::INFINITY, 32).unwrap();
        assert!(ring.complete);
        let truth = ellipse_truth(400);
        let h = hausdorff(&ring.nodes, &truth) / 2.33;
        // Measured when written: 0.014 of the diagonal (64 nodes: 0.084).
        assert!(h < 0.03, "Hausdorff {h:.4} of the diagonal");
        // The width fitted is the noise's (Irwin–Hall noise of σ 0.35), the background none.
        let bb = BBox::of(&pts).unwrap();
        let area = bb.width() * bb.height();
        let ring_curve = Polyline::new(ring.nodes.clone(), true);
        let s = mixture_loglik(&pts, &[ring_curve], 0.2, area).unwrap();
        assert!((s.sigma - 0.35).abs() < 0.03, "{s:?}");
        assert!(s.background < 0.02, "{s:?}");
    }

    #[test]
    fn likelihood_prefers_the_true_curve() {
        let pts = ellipse_points(2000, 0.05, 5);
        let area = 2.4 * 1.6;
        let truth = ellipse_truth(200);
        let good = mixture_loglik(&pts, &[Polyline::new(truth.clone(), true)], 0.05, area).unwrap();
        let shrunk: Vec<Point> = truth.iter().map(|p| *p * 0.9).collect();
        let bad = mixture_loglik(&pts, &[Polyline::new(shrunk, true)], 0.05, area).unwrap();
        assert!(good.loglik > bad.loglik + 100.0, "{good:?} {bad:?}");
        assert!((good.sigma - 0.05).abs() < 0.005, "{good:?}");
        assert!(good.background < 0.01, "{good:?}");
        // An open half of the curve explains half the points only.
        let half = Polyline::new(truth[..100].to_vec(), false);
        let part = mixture_loglik(&pts, &[half], 0.05, area).unwrap();
        assert!(
            part.background > 0.3 && part.loglik < good.loglik,
            "{part:?}"
        );
    }

    #[test]
    fn the_width_fit_reaches_the_likelihoods_maximum() {
        // An ellipse with σ = 0.03 and a fifth of the points uniform outliers, scored from a
        // width far too small: Newton's fit must reach the maximum that EM, run 2000 steps,
        // creeps up to, and the gradient there must vanish.
        let mut pts = ellipse_points(2000, 0.03, 11);
        let mut lcg = Lcg(12);
        for _ in 0..500 {
            pts.push(Point::new(
                2.4 * lcg.next_f64() - 1.2,
                1.6 * lcg.next_f64() - 0.8,
            ));
        }
        let area = 2.4 * 1.6;
        let truth = ellipse_truth(300);
        let curve = Polyline::new(truth, true);
        let (score, near) = mixture_fit(&pts, std::slice::from_ref(&curve), 0.01, area).unwrap();
        let (mut s2, mut w) = (0.01 * 0.01, INITIAL_BACKGROUND);
        for _ in 0..2000 {
            (s2, w) = evaluate_width(&near, s2, w, area).em;
        }
        let em = evaluate_width(&near, s2, w, area);
        assert!(score.loglik >= em.loglik - 1e-6, "{score:?} {em:?}");
        assert!(
            (score.sigma / em.sigma2.sqrt() - 1.0).abs() < 1e-4,
            "{score:?} {em:?}"
        );
        assert!((score.background - em.w).abs() < 1e-4, "{score:?} {em:?}");
        let at = evaluate_width(&near, score.sigma * score.sigma, score.background, area);
        assert!(at.grad[0].abs() < 1e-3 && at.grad[1].abs() < 1e-2, "{at:?}");
        // The fit itself: the noise's width, and about the outliers' share (500 of 2500, less
        // those near the curve, counted as its points).
        assert!((score.sigma - 0.03).abs() < 0.003, "{score:?}");
        assert!((score.background - 0.2).abs() < 0.03, "{score:?}");
    }

    #[test]
    fn a_twisted_ring_is_untwisted() {
        // A square visited 0, 1, 3, 2: edges 1–3 and 2–0 cross.
        let mut nodes = vec![
            Point::new(0.0, 0.0),
            Point::new(1.0, 0.0),
            Point::new(0.0, 1.0),
            Point::new(1.0, 1.0),
        ];
        assert_eq!(uncross(&mut nodes, true), 1);
        let ring = Polyline::new(nodes.clone(), true);
        assert!((ring.length() - 4.0).abs() < 1e-12, "{nodes:?}");
        assert_eq!(uncross(&mut nodes, true), 0);
        // An open chain whose first and last edges cross: one move makes it a U.
        let mut chain = vec![
            Point::new(0.0, 0.0),
            Point::new(1.0, 1.0),
            Point::new(1.0, 0.0),
            Point::new(0.0, 1.0),
        ];
        assert_eq!(uncross(&mut chain, false), 1);
        assert_eq!(uncross(&mut chain, false), 0);
    }

    #[test]
    fn degenerate_inputs_give_no_ring() {
        assert!(fit(&[Point::new(1.0, 1.0); 100], f64::INFINITY, 64).is_none());
        assert!(fit(&ellipse_points(10, 0.01, 1), f64::INFINITY, 64).is_none());
        let line: Vec<Point> = (0..200).map(|i| Point::new(i as f64, 0.0)).collect();
        // Collinear points have no area for the background.
        assert!(fit(&line, f64::INFINITY, 64).is_none());
        assert!(mixture_loglik(&line, &[], 1.0, 1.0).is_none());
    }
}

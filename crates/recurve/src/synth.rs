//! Synthetic benchmark cases: sample known curves, add noise and outliers, write a case folder.
//!
//! This reproduces the evaluation protocol of the paper's §6 (restated in `ALGORITHM.md` §3) and
//! the case format of the shared benchmark (`data/<case>/{points.xy,truth.json,meta.json}`):
//!
//! 1. **Truth.** A built-in [`Shape`] (exact definitions on each variant) or user-supplied curves
//!    ([`Shape::Curves`], e.g. read from any `truth.json` by [`truth_from_json`]). Built-in
//!    truths are dense polylines: every edge is at most [`TRUTH_SPACING_FRAC`] of the diagonal
//!    of the truth's bounding box, sharp corners are exact vertices, and a closed curve does not
//!    repeat its first vertex. User-supplied truths are used as given.
//! 2. **Curve samples.** `n` points placed on the truth polylines by arc length, distributed over
//!    the curves in proportion to their lengths: one global arc-length coordinate runs over all
//!    curves end to end and the samples sit at `(φ + j)·L/n`, `j = 0..n`, with one random phase
//!    `φ ∈ [0, 1)` (no jitter). [`Sampling::Uniform`] uses arc length directly; for
//!    [`Sampling::NonUniform`] each curve's arc length `s ∈ [0, Lᵢ)` is warped so that the sample
//!    density is `ρ(u) = 1 + 9·(1 − cos(2π·2u))/2`, `u = s/Lᵢ`: it varies smoothly between 1 and
//!    10 (spacing ratio 10) with [`NONUNIFORM_CYCLES`] = 2 cycles along each curve (continuous
//!    across the seam of a closed curve), sparsest at each curve's first vertex. The mean density
//!    is the same on every curve, so the counts stay proportional to the lengths.
//! 3. **Noise.** Zero-mean Gaussian noise with `σ = noise · diagonal(bbox of the truth)`, added
//!    independently to each coordinate (`ALGORITHM.md` §3's reading of "noise: 2 % of a bounding
//!    box"). The distance of a noisy sample to the curve then has an RMS of about `σ`.
//! 4. **Outliers.** Uniformly random in the bounding box of the clean (noise-free) curve samples,
//!    as in the shared cases; their number is a count or a fraction of `n` ([`Outliers`]).
//! 5. **Order.** Curve samples and outliers are shuffled together, so the file order carries no
//!    information.
//!
//! Everything is drawn from one `ChaCha8Rng::seed_from_u64(seed)`: the same [`SynthParams`]
//! give the same case (with the `rand`, `rand_chacha` and `rand_distr` versions pinned by
//! `Cargo.lock`). [`write_case`] writes `points.xy` (one `x y` line per point, shortest
//! round-trip decimals), `truth.json` (`{"curves":[{"closed":…,"points":[[x,y],…]}],
//! "corners":[[x,y],…]}`) and `meta.json` ([`Meta`], indented as the shared files).
//!
//! ```
//! use recurve::synth::{generate, Outliers, Sampling, Shape, SynthParams};
//!
//! let p = SynthParams {
//!     shape: Shape::Rectangle,
//!     n: 500,
//!     noise: 0.01,
//!     outliers: Outliers::Fraction(0.1),
//!     sampling: Sampling::Uniform,
//!     seed: 1,
//! };
//! let case = generate(&p)?;
//! assert_eq!(case.points.len(), 550);
//! assert_eq!(case.corners.len(), 4);
//! assert_eq!(case.meta.name, "rectangle_n1_o10");
//! # Ok::<(), recurve::synth::SynthError>(())
//! ```

use crate::geom::{arc_lengths, point_at_arc, BBox, Point, Polyline};
use crate::metrics::MetricsError;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use std::f64::consts::{PI, TAU};
use std::io::Write;
use std::path::Path;
use std::str::FromStr;

/// Longest edge of a built-in truth polyline, as a fraction of the truth's bbox diagonal (the
/// spacing `ALGORITHM.md` §3 uses to sample curves for the Hausdorff metric).
pub const TRUTH_SPACING_FRAC: f64 = 1e-3;

/// Ratio of the highest to the lowest sample density along a curve for
/// [`Sampling::NonUniform`] (the shared cases' "density varies 10x").
pub const NONUNIFORM_RATIO: f64 = 10.0;

/// Number of full density cycles along each curve for [`Sampling::NonUniform`].
pub const NONUNIFORM_CYCLES: f64 = 2.0;

/// Most points (curve samples plus outliers) [`generate`] will produce, to turn an absurd
/// request into an error instead of an allocation failure.
pub const MAX_POINTS: usize = 50_000_000;

/// The ground-truth curves of a synthetic case.
///
/// Sizes are in absolute units (every figure of the case is a fraction of the truth's bounding
/// box diagonal, so the scale does not matter). The shared cases of the same names are the
/// same shapes scaled into the unit box; only the ratios carry over.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// Closed ellipse `(cos t, 0.6 sin t)`, `t ∈ [0, 2π)`: centred at the origin, semi-axes 1
    /// and 0.6, counter-clockwise from `(1, 0)`. No corners.
    Ellipse,
    /// Closed axis-aligned rectangle 2 × 1.2 centred at the origin, counter-clockwise from
    /// `(−1, −0.6)`. 4 corners.
    Rectangle,
    /// Closed regular 5-pointed star: outer vertices at radius 1 and angles `90° + k·72°`, inner
    /// vertices at radius 0.38 and angles `126° + k·72°`, joined by straight edges,
    /// counter-clockwise from `(0, 1)`. 10 corners.
    Star,
    /// Closed 12-tooth gear with trapezoidal teeth, counter-clockwise from `(0.8, 0)`. Each 30°
    /// period `[θ₀, θ₀ + P)` is: a root arc of radius 0.8 over `[θ₀, θ₀ + 0.4P]`, a straight
    /// flank up to radius 1 at `θ₀ + 0.55P`, a tip arc of radius 1 up to `θ₀ + 0.85P`, and a
    /// straight flank down to radius 0.8 at `θ₀ + P`. 48 corners (both ends of every flank).
    Gear,
    /// Open Archimedean spiral `r = 0.1 + 0.9·θ/(6π)`, `θ ∈ [0, 6π]` (3 turns, turns 0.3 apart),
    /// counter-clockwise from `(0.1, 0)` to `(1, 0)`. No corners.
    Spiral,
    /// Open sine curve `y = 0.24·sin(2πx)`, `x ∈ [0, 2]` (2 periods). No corners.
    Sine,
    /// Two closed concentric circles centred at the origin, radii 1 and 0.85, each
    /// counter-clockwise from the positive x axis. No corners.
    Concentric,
    /// Two open parabolic arcs `y = 0.6x + 0.15(1 − x²)` and `y = −0.6x + 0.15(1 − x²)`,
    /// `x ∈ [−1, 1]`, crossing once at `(0, 0.15)` at about 62° (an X). No corners.
    Crossing,
    /// User-supplied truth curves, e.g. from [`truth_from_json`].
    Curves {
        /// The truth curves (closed ones without a repeated first point).
        curves: Vec<Polyline>,
        /// Their sharp corners, copied to the case unchanged.
        corners: Vec<Point>,
    },
}

impl Shape {
    /// The names [`Shape::from_str`] accepts for the built-in shapes.
    pub const NAMES: [&'static str; 8] = [
        "ellipse",
        "rectangle",
        "star",
        "gear",
        "spiral",
        "sine",
        "concentric",
        "crossing",
    ];

    /// The shape's name as in [`Shape::NAMES`]; `"curves"` for [`Shape::Curves`].
    pub fn name(&self) -> &'static str {
        match self {
            Shape::Ellipse => "ellipse",
            Shape::Rectangle => "rectangle",
            Shape::Star => "star",
            Shape::Gear => "gear",
            Shape::Spiral => "spiral",
            Shape::Sine => "sine",
            Shape::Concentric => "concentric",
            Shape::Crossing => "crossing",
            Shape::Curves { .. } => "curves",
        }
    }

    /// A one-line description, used at the start of [`Meta::notes`].
    pub fn description(&self) -> &'static str {
        match self {
            Shape::Ellipse => "ellipse, semi-axes 1 and 0.6",
            Shape::Rectangle => "axis-aligned rectangle 2 x 1.2 (4 sharp corners)",
            Shape::Star => "regular 5-pointed star, outer radius 1, inner radius 0.38",
            Shape::Gear => {
                "12-tooth gear, trapezoidal teeth between root radius 0.8 and tip radius 1"
            }
            Shape::Spiral => "open Archimedean spiral r = 0.1 + 0.9 theta / (6 pi), 3 turns",
            Shape::Sine => "open sine curve y = 0.24 sin(2 pi x), x in [0, 2] (2 periods)",
            Shape::Concentric => "two concentric circles of radius 1 and 0.85",
            Shape::Crossing => {
                "two open parabolic arcs y = +-0.6 x + 0.15 (1 - x^2), x in [-1, 1], \
                 crossing once near the middle"
            }
            Shape::Curves { .. } => "user-supplied truth curves",
        }
    }
}

impl FromStr for Shape {
    type Err = SynthError;

    /// Parses a built-in shape name, case-insensitively; `star5` and `gear12` (the shared
    /// cases' names) are accepted too.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Ok(match s.trim().to_ascii_lowercase().as_str() {
            "ellipse" => Shape::Ellipse,
            "rectangle" => Shape::Rectangle,
            "star" | "star5" => Shape::Star,
            "gear" | "gear12" => Shape::Gear,
            "spiral" => Shape::Spiral,
            "sine" => Shape::Sine,
            "concentric" => Shape::Concentric,
            "crossing" => Shape::Crossing,
            _ => {
                return Err(SynthError::UnknownShape {
                    name: s.to_string(),
                })
            }
        })
    }
}

/// How many outliers to add.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Outliers {
    /// Exactly this many.
    Count(usize),
    /// This fraction of the number of curve samples `n`, rounded to the nearest integer
    /// (`Fraction(0.1)` = 10 % of `n`).
    Fraction(f64),
}

impl Default for Outliers {
    /// No outliers.
    fn default() -> Self {
        Outliers::Count(0)
    }
}

impl Outliers {
    /// The number of outliers for `n` curve samples.
    ///
    /// # Errors
    /// [`SynthError::InvalidOutlierFraction`] for a negative or non-finite fraction,
    /// [`SynthError::TooManyPoints`] when the count exceeds [`MAX_POINTS`].
    pub fn count(&self, n: usize) -> Result<usize, SynthError> {
        match *self {
            Outliers::Count(k) if k > MAX_POINTS => Err(SynthError::TooManyPoints {
                requested: k as f64,
                limit: MAX_POINTS,
            }),
            Outliers::Count(k) => Ok(k),
            Outliers::Fraction(f) if !(f >= 0.0) || !f.is_finite() => {
                Err(SynthError::InvalidOutlierFraction { value: f })
            }
            Outliers::Fraction(f) => {
                let k = (f * n as f64).round();
                if k > MAX_POINTS as f64 {
                    Err(SynthError::TooManyPoints {
                        requested: k,
                        limit: MAX_POINTS,
                    })
                } else {
                    Ok(k as usize)
                }
            }
        }
    }
}

impl FromStr for Outliers {
    type Err = SynthError;

    /// Parses a count (`"500"`) or a percentage of the curve samples (`"10%"`).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let t = s.trim();
        let bad = |message: &str| SynthError::InvalidOutlierSpec {
            text: s.to_string(),
            message: message.to_string(),
        };
        if let Some(pct) = t.strip_suffix('%') {
            let v: f64 = pct.trim().parse().map_err(|_| {
                bad("expected a number before '%', e.g. '10%' (10 % of the curve samples)")
            })?;
            if !(v >= 0.0) || !v.is_finite() {
                return Err(bad("the percentage must be finite and non-negative"));
            }
            return Ok(Outliers::Fraction(v / 100.0));
        }
        if let Ok(k) = t.parse::<usize>() {
            return Ok(Outliers::Count(k));
        }
        if t.parse::<f64>().is_ok() {
            return Err(bad(
                "a count must be a non-negative whole number; write a share of the curve \
                 samples as a percentage, e.g. '10%'",
            ));
        }
        Err(bad(
            "expected a count (e.g. '500') or a percentage of the curve samples (e.g. '10%')",
        ))
    }
}

/// How the curve samples are spaced along the truth curves (see the [module docs](self)).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Sampling {
    /// Evenly spaced by arc length.
    #[default]
    Uniform,
    /// Density varying smoothly by [`NONUNIFORM_RATIO`] along each curve,
    /// [`NONUNIFORM_CYCLES`] cycles per curve.
    NonUniform,
}

impl Sampling {
    /// The name used in [`Meta::sampling`]: `"uniform"` or `"nonuniform"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Sampling::Uniform => "uniform",
            Sampling::NonUniform => "nonuniform",
        }
    }
}

/// Everything that defines a synthetic case.
#[derive(Clone, Debug, PartialEq)]
pub struct SynthParams {
    /// The truth curves.
    pub shape: Shape,
    /// Number of curve samples (outliers come on top); at least 1.
    pub n: usize,
    /// Gaussian noise σ per coordinate as a fraction of the truth's bbox diagonal (`0.01` =
    /// 1 %); finite and non-negative.
    pub noise: f64,
    /// Outliers, uniform in the bounding box of the clean curve samples.
    pub outliers: Outliers,
    /// Spacing of the curve samples.
    pub sampling: Sampling,
    /// Seed of the random generator.
    pub seed: u64,
}

impl SynthParams {
    /// Default number of curve samples (that of most shared parametric cases).
    pub const DEFAULT_N: usize = 3000;
    /// Default noise: 1 % of the bbox diagonal.
    pub const DEFAULT_NOISE: f64 = 0.01;
    /// Default seed.
    pub const DEFAULT_SEED: u64 = 1;

    /// Parameters for `shape` with the defaults: [`Self::DEFAULT_N`] samples,
    /// [`Self::DEFAULT_NOISE`], no outliers, uniform sampling, [`Self::DEFAULT_SEED`].
    pub fn new(shape: Shape) -> Self {
        SynthParams {
            shape,
            n: Self::DEFAULT_N,
            noise: Self::DEFAULT_NOISE,
            outliers: Outliers::Count(0),
            sampling: Sampling::Uniform,
            seed: Self::DEFAULT_SEED,
        }
    }
}

/// A generated case: the content of the three files [`write_case`] writes.
#[derive(Clone, Debug, PartialEq)]
pub struct SynthCase {
    /// Noisy curve samples and outliers, shuffled together (`points.xy`).
    pub points: Vec<Point>,
    /// The truth curves (`truth.json` `"curves"`).
    pub truth: Vec<Polyline>,
    /// The truth's sharp corners (`truth.json` `"corners"`).
    pub corners: Vec<Point>,
    /// The case description (`meta.json`).
    pub meta: Meta,
}

/// The content of `meta.json`, field for field as in the shared cases.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Meta {
    /// Case name, `{shape}_n{noise %}_o{outliers as % of n}` plus `_nu` for non-uniform
    /// sampling (see [`case_name`]).
    pub name: String,
    /// Where the truth comes from.
    pub source: String,
    /// Number of lines of `points.xy` (curve samples plus outliers).
    pub n_points: usize,
    /// Noise σ per coordinate as a fraction of the truth's bbox diagonal.
    pub noise_sigma_frac_diag: f64,
    /// Number of outliers among the points.
    pub n_outliers: usize,
    /// `"uniform"` or `"nonuniform"` ([`Sampling::as_str`]).
    pub sampling: String,
    /// Always `true` for generated cases.
    pub has_truth: bool,
    /// Human-readable summary: shape, counts, truth topology, seed, sampling.
    pub notes: String,
}

/// Why a case could not be generated or a truth could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SynthError {
    /// [`SynthParams::n`] is zero.
    #[error("the number of curve samples must be at least 1")]
    NoSamples,
    /// [`SynthParams::noise`] is negative or not finite.
    #[error("noise must be a finite, non-negative fraction of the bbox diagonal (got {value})")]
    InvalidNoise {
        /// The rejected value.
        value: f64,
    },
    /// An [`Outliers::Fraction`] is negative or not finite.
    #[error("the outlier fraction must be finite and non-negative (got {value})")]
    InvalidOutlierFraction {
        /// The rejected value.
        value: f64,
    },
    /// More than [`MAX_POINTS`] points were requested.
    #[error("{} points requested; at most {limit} are allowed", show_count(*.requested))]
    TooManyPoints {
        /// Number of points requested (curve samples plus outliers, or outliers alone).
        requested: f64,
        /// [`MAX_POINTS`].
        limit: usize,
    },
    /// The truth curves cannot be sampled (no curve, an empty curve, a non-finite coordinate or
    /// zero total length).
    #[error("invalid truth curves: {message}")]
    InvalidTruth {
        /// What is wrong.
        message: String,
    },
    /// A `truth.json` text could not be read.
    #[error("invalid truth.json: {0}")]
    TruthJson(MetricsError),
    /// [`Shape::from_str`] got a name it does not know.
    #[error(
        "unknown shape {name:?}; valid shapes: ellipse, rectangle, star, gear, spiral, sine, \
         concentric, crossing"
    )]
    UnknownShape {
        /// The rejected name.
        name: String,
    },
    /// [`Outliers::from_str`] could not parse its text.
    #[error("invalid outlier specification {text:?}: {message}")]
    InvalidOutlierSpec {
        /// The rejected text.
        text: String,
        /// What is expected instead.
        message: String,
    },
}

/// A point count for a message: an integer, or scientific notation when it is huge.
fn show_count(x: f64) -> String {
    if x < 1e15 {
        format!("{x:.0}")
    } else {
        format!("{x:.3e}")
    }
}

/// The case name of the shared benchmark: `{base}_n{noise %}_o{outliers as % of n}`, plus
/// `_nu` for non-uniform sampling (`ellipse_n1_o0`, `star5_n5_o50`, `rectangle_n1_o130_nu`).
/// Percentages are written with at most 4 (noise) and 2 (outliers) decimals, without trailing
/// zeros.
pub fn case_name(
    base: &str,
    noise: f64,
    n_outliers: usize,
    n: usize,
    sampling: Sampling,
) -> String {
    let outlier_pct = if n == 0 {
        0.0
    } else {
        100.0 * n_outliers as f64 / n as f64
    };
    let nu = match sampling {
        Sampling::Uniform => "",
        Sampling::NonUniform => "_nu",
    };
    format!(
        "{base}_n{}_o{}{nu}",
        short_number(100.0 * noise, 4),
        short_number(outlier_pct, 2)
    )
}

/// `x` rounded to `decimals` decimals, without trailing zeros (`1`, `0.5`, `16.67`).
fn short_number(x: f64, decimals: i32) -> String {
    let scale = 10f64.powi(decimals);
    let r = (x * scale).round() / scale;
    // `+ 0.0` turns a negative zero into a positive one.
    format!("{}", r + 0.0)
}

/// Generates a case: truth, shuffled noisy curve samples plus outliers, and its [`Meta`].
///
/// # Errors
/// [`SynthError::NoSamples`], [`SynthError::InvalidNoise`],
/// [`SynthError::InvalidOutlierFraction`], [`SynthError::TooManyPoints`] for unusable
/// parameters; [`SynthError::InvalidTruth`] for unusable [`Shape::Curves`].
pub fn generate(p: &SynthParams) -> Result<SynthCase, SynthError> {
    let parts = generate_parts(p)?;
    let n_outliers = parts.outliers.len();
    let mut points = parts.noisy;
    points.extend_from_slice(&parts.outliers);
    let mut rng = parts.rng;
    points.shuffle(&mut rng);

    let closed = parts.truth.iter().filter(|c| c.closed).count();
    let mut notes = format!(
        "{}; {} curve samples + {} outliers (uniform in the bbox of the clean samples); truth: \
         {} curve(s), {} closed, {} open, {} corner(s); seed {}",
        p.shape.description(),
        p.n,
        n_outliers,
        parts.truth.len(),
        closed,
        parts.truth.len() - closed,
        parts.corners.len(),
        p.seed
    );
    if p.sampling == Sampling::NonUniform {
        notes.push_str(&format!(
            "; density varies {}x along the arc length ({} cosine cycles along each curve)",
            NONUNIFORM_RATIO, NONUNIFORM_CYCLES
        ));
    }
    let source = match p.shape {
        Shape::Curves { .. } => "recurve synth: user-supplied truth curves".to_string(),
        ref s => format!(
            "recurve synth built-in parametric shape '{}' (public domain)",
            s.name()
        ),
    };
    let meta = Meta {
        name: case_name(p.shape.name(), p.noise, n_outliers, p.n, p.sampling),
        source,
        n_points: points.len(),
        noise_sigma_frac_diag: p.noise,
        n_outliers,
        sampling: p.sampling.as_str().to_string(),
        has_truth: true,
        notes,
    };
    Ok(SynthCase {
        points,
        truth: parts.truth,
        corners: parts.corners,
        meta,
    })
}

/// The unshuffled pieces of a case (the tests look at them separately).
struct Parts {
    truth: Vec<Polyline>,
    corners: Vec<Point>,
    /// Noise-free curve samples.
    #[cfg_attr(not(test), allow(dead_code))] // only the tests look at them
    clean: Vec<Point>,
    /// `clean` with noise, in the same order.
    noisy: Vec<Point>,
    outliers: Vec<Point>,
    /// The generator, positioned after the outliers (for the shuffle).
    rng: ChaCha8Rng,
}

fn generate_parts(p: &SynthParams) -> Result<Parts, SynthError> {
    if p.n == 0 {
        return Err(SynthError::NoSamples);
    }
    if !(p.noise >= 0.0) || !p.noise.is_finite() {
        return Err(SynthError::InvalidNoise { value: p.noise });
    }
    let n_outliers = p.outliers.count(p.n)?;
    if p.n.saturating_add(n_outliers) > MAX_POINTS {
        return Err(SynthError::TooManyPoints {
            requested: p.n as f64 + n_outliers as f64,
            limit: MAX_POINTS,
        });
    }
    let (truth, corners) = match &p.shape {
        Shape::Curves { curves, corners } => (curves.clone(), corners.clone()),
        shape => builtin_truth(shape),
    };
    validate_truth(&truth, &corners)?;
    let diag = curves_bbox(&truth).map_or(0.0, |b| b.diagonal());

    let mut rng = ChaCha8Rng::seed_from_u64(p.seed);
    let phase: f64 = rng.random();
    let clean = sample_curves(&truth, p.n, p.sampling, phase);
    let sigma = p.noise * diag;
    let noisy: Vec<Point> = clean
        .iter()
        .map(|q| {
            let dx: f64 = rng.sample(StandardNormal);
            let dy: f64 = rng.sample(StandardNormal);
            Point::new(q.x + sigma * dx, q.y + sigma * dy)
        })
        .collect();
    let bb = BBox::of(&clean).ok_or_else(|| SynthError::InvalidTruth {
        message: "no curve sample could be placed".into(),
    })?;
    let outliers = (0..n_outliers)
        .map(|_| {
            let u: f64 = rng.random();
            let v: f64 = rng.random();
            Point::new(bb.min.x + u * bb.width(), bb.min.y + v * bb.height())
        })
        .collect();
    Ok(Parts {
        truth,
        corners,
        clean,
        noisy,
        outliers,
        rng,
    })
}

/// The bounding box of all vertices of `curves` (`None` when there is none).
fn curves_bbox(curves: &[Polyline]) -> Option<BBox> {
    let mut pts = curves.iter().flat_map(|c| c.points.iter().copied());
    let first = pts.next()?;
    let mut b = BBox {
        min: first,
        max: first,
    };
    pts.for_each(|q| b.include(q));
    Some(b)
}

fn validate_truth(curves: &[Polyline], corners: &[Point]) -> Result<(), SynthError> {
    let bad = |message: String| Err(SynthError::InvalidTruth { message });
    if curves.is_empty() {
        return bad("no curve".into());
    }
    for (i, c) in curves.iter().enumerate() {
        if c.points.is_empty() {
            return bad(format!("curve {i} has no point"));
        }
        if let Some(k) = c.points.iter().position(|q| !q.is_finite()) {
            return bad(format!("curve {i}, point {k} has a non-finite coordinate"));
        }
    }
    if let Some(k) = corners.iter().position(|q| !q.is_finite()) {
        return bad(format!("corner {k} has a non-finite coordinate"));
    }
    let total: f64 = curves.iter().map(Polyline::length).sum();
    if !(total > 0.0) || !total.is_finite() {
        return bad(format!(
            "the total length is {total}, not a positive number"
        ));
    }
    Ok(())
}

/// Reads a `truth.json` (the format of every case of the shared data) into curves and corners
/// for [`Shape::Curves`]. The curves are cleaned as the reference scorer does
/// ([`load_truth_json`](crate::metrics::load_truth_json): consecutive duplicates removed, a
/// closed curve's repeated first point dropped, empty curves discarded).
///
/// # Errors
/// [`SynthError::TruthJson`] for text that is not a valid `truth.json`,
/// [`SynthError::InvalidTruth`] when no curve of positive length remains.
pub fn truth_from_json(text: &str) -> Result<(Vec<Polyline>, Vec<Point>), SynthError> {
    let t = crate::metrics::load_truth_json(text).map_err(SynthError::TruthJson)?;
    validate_truth(&t.curves, &t.corners)?;
    Ok((t.curves, t.corners))
}

/// `truth.json` as written by [`write_case`].
#[derive(serde::Serialize)]
struct TruthFile<'a> {
    curves: &'a [Polyline],
    corners: &'a [Point],
}

/// Creates `dir` (and its parents) and writes `points.xy`, `truth.json` and `meta.json` into it,
/// replacing existing files of those names.
///
/// `points.xy` has one `x y` line per point in shortest round-trip decimal form (reading it back
/// gives the same `f64`s); `truth.json` is compact JSON; `meta.json` is indented by one space
/// like the shared cases. Every file ends with a newline.
///
/// # Errors
/// Any I/O error; its message names the file.
pub fn write_case(case: &SynthCase, dir: &Path) -> std::io::Result<()> {
    let named = |path: &Path, e: std::io::Error| {
        std::io::Error::new(e.kind(), format!("{}: {e}", path.display()))
    };
    std::fs::create_dir_all(dir).map_err(|e| named(dir, e))?;
    let write = |name: &str, body: &dyn Fn(&mut dyn Write) -> std::io::Result<()>| {
        let path = dir.join(name);
        let file = std::fs::File::create(&path).map_err(|e| named(&path, e))?;
        let mut w = std::io::BufWriter::new(file);
        body(&mut w)
            .and_then(|()| w.flush())
            .map_err(|e| named(&path, e))
    };
    write("points.xy", &|w| {
        for q in &case.points {
            writeln!(w, "{} {}", q.x, q.y)?;
        }
        Ok(())
    })?;
    write("truth.json", &|w| {
        let t = TruthFile {
            curves: &case.truth,
            corners: &case.corners,
        };
        serde_json::to_writer(&mut *w, &t).map_err(std::io::Error::other)?;
        writeln!(w)
    })?;
    write("meta.json", &|w| {
        let fmt = serde_json::ser::PrettyFormatter::with_indent(b" ");
        let mut ser = serde_json::Serializer::with_formatter(&mut *w, fmt);
        serde::Serialize::serialize(&case.meta, &mut ser).map_err(std::io::Error::other)?;
        writeln!(w)
    })
}

// ---------------------------------------------------------------------------------------------
// Built-in shapes.

/// A piece of a built-in curve: a segment, or a smooth parametric arc over `[t0, t1]`.
enum Piece {
    Line(Point, Point),
    Smooth {
        f: Box<dyn Fn(f64) -> Point>,
        t0: f64,
        t1: f64,
    },
}

impl Piece {
    fn smooth(t0: f64, t1: f64, f: impl Fn(f64) -> Point + 'static) -> Piece {
        Piece::Smooth {
            f: Box::new(f),
            t0,
            t1,
        }
    }

    fn end(&self) -> Point {
        match self {
            Piece::Line(_, b) => *b,
            Piece::Smooth { f, t1, .. } => f(*t1),
        }
    }

    /// Vertices with edges of at most `h`, from the start (included) to the end (excluded).
    fn discretize(&self, h: f64) -> Vec<Point> {
        match self {
            Piece::Line(a, b) => {
                let k = ((a.dist(*b) / h).ceil() as usize).max(1);
                (0..k).map(|i| a.lerp(*b, i as f64 / k as f64)).collect()
            }
            Piece::Smooth { f, t0, t1 } => {
                let mut m = 64usize;
                loop {
                    let mut pts: Vec<Point> = (0..=m)
                        .map(|i| f(t0 + (t1 - t0) * i as f64 / m as f64))
                        .collect();
                    let longest = pts.windows(2).map(|w| w[0].dist(w[1])).fold(0.0, f64::max);
                    if longest <= h || m >= 1 << 24 {
                        pts.pop();
                        return pts;
                    }
                    m = ((m as f64 * longest / h * 1.05).ceil() as usize).max(m + 1);
                }
            }
        }
    }
}

fn polar(r: f64, theta: f64) -> Point {
    Point::new(r * theta.cos(), r * theta.sin())
}

/// Closed polygon through `vertices`, as line pieces.
fn polygon(vertices: &[Point]) -> Vec<Piece> {
    (0..vertices.len())
        .map(|i| Piece::Line(vertices[i], vertices[(i + 1) % vertices.len()]))
        .collect()
}

fn circle(r: f64) -> Vec<Piece> {
    vec![Piece::smooth(0.0, TAU, move |t| polar(r, t))]
}

/// The pieces (per curve, with the closed flag) and corners of a built-in shape.
fn builtin_pieces(shape: &Shape) -> (Vec<(Vec<Piece>, bool)>, Vec<Point>) {
    match shape {
        Shape::Ellipse => (
            vec![(
                vec![Piece::smooth(0.0, TAU, |t| {
                    Point::new(t.cos(), 0.6 * t.sin())
                })],
                true,
            )],
            vec![],
        ),
        Shape::Rectangle => {
            let v = [
                Point::new(-1.0, -0.6),
                Point::new(1.0, -0.6),
                Point::new(1.0, 0.6),
                Point::new(-1.0, 0.6),
            ];
            (vec![(polygon(&v), true)], v.to_vec())
        }
        Shape::Star => {
            let v: Vec<Point> = (0..10)
                .map(|k| {
                    let r = if k % 2 == 0 { 1.0 } else { 0.38 };
                    polar(r, PI / 2.0 + k as f64 * PI / 5.0)
                })
                .collect();
            (vec![(polygon(&v), true)], v)
        }
        Shape::Gear => {
            let (root, tip) = (0.8, 1.0);
            let period = TAU / 12.0;
            let mut pieces = Vec::new();
            let mut corners = Vec::new();
            for k in 0..12 {
                let a = k as f64 * period;
                let [t1, t2, t3, t4] = [0.4, 0.55, 0.85, 1.0].map(|f| a + f * period);
                pieces.push(Piece::smooth(a, t1, move |t| polar(root, t)));
                pieces.push(Piece::Line(polar(root, t1), polar(tip, t2)));
                pieces.push(Piece::smooth(t2, t3, move |t| polar(tip, t)));
                pieces.push(Piece::Line(polar(tip, t3), polar(root, t4)));
                corners.extend([
                    polar(root, t1),
                    polar(tip, t2),
                    polar(tip, t3),
                    polar(root, t4),
                ]);
            }
            (vec![(pieces, true)], corners)
        }
        Shape::Spiral => (
            vec![(
                vec![Piece::smooth(0.0, 6.0 * PI, |t| {
                    polar(0.1 + 0.9 * t / (6.0 * PI), t)
                })],
                false,
            )],
            vec![],
        ),
        Shape::Sine => (
            vec![(
                vec![Piece::smooth(0.0, 2.0, |x| {
                    Point::new(x, 0.24 * (TAU * x).sin())
                })],
                false,
            )],
            vec![],
        ),
        Shape::Concentric => (vec![(circle(1.0), true), (circle(0.85), true)], vec![]),
        Shape::Crossing => {
            let arc = |slope: f64| {
                Piece::smooth(-1.0, 1.0, move |x| {
                    Point::new(x, slope * x + 0.15 * (1.0 - x * x))
                })
            };
            (
                vec![(vec![arc(0.6)], false), (vec![arc(-0.6)], false)],
                vec![],
            )
        }
        Shape::Curves { .. } => (vec![], vec![]),
    }
}

fn build_polylines(curves: &[(Vec<Piece>, bool)], h: f64) -> Vec<Polyline> {
    curves
        .iter()
        .map(|(pieces, closed)| {
            let mut pts: Vec<Point> = pieces.iter().flat_map(|pc| pc.discretize(h)).collect();
            if !closed {
                if let Some(last) = pieces.last() {
                    pts.push(last.end());
                }
            }
            Polyline::new(pts, *closed)
        })
        .collect()
}

/// The dense truth polylines and corners of a built-in shape (empty for [`Shape::Curves`]).
fn builtin_truth(shape: &Shape) -> (Vec<Polyline>, Vec<Point>) {
    let (pieces, corners) = builtin_pieces(shape);
    // A coarse pass gives the bbox diagonal; the coarse polyline's vertices lie on the curve,
    // so its diagonal is within a hair of the dense one's (hence the 0.95 margin).
    let coarse = build_polylines(&pieces, 0.02);
    let diag = curves_bbox(&coarse).map_or(1.0, |b| b.diagonal());
    (
        build_polylines(&pieces, 0.95 * TRUTH_SPACING_FRAC * diag),
        corners,
    )
}

// ---------------------------------------------------------------------------------------------
// Sampling.

/// Fraction of a curve's sample mass before the normalized arc length `u ∈ [0, 1]`.
fn mass_fraction(u: f64, sampling: Sampling) -> f64 {
    match sampling {
        Sampling::Uniform => u,
        Sampling::NonUniform => {
            // ∫₀ᵘ 1 + a·(1 − cos(2πku)) du with a = (R − 1)/2, divided by its value at 1.
            let a = 0.5 * (NONUNIFORM_RATIO - 1.0);
            let w = TAU * NONUNIFORM_CYCLES;
            (u * (1.0 + a) - a * (w * u).sin() / w) / (1.0 + a)
        }
    }
}

/// The normalized arc length `u` at which [`mass_fraction`] reaches `g ∈ [0, 1]` (bisection;
/// the mass fraction is strictly increasing).
fn arc_at_mass(g: f64, sampling: Sampling) -> f64 {
    if sampling == Sampling::Uniform {
        return g;
    }
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if mass_fraction(mid, sampling) < g {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// `n` noise-free samples on `curves` (see the module docs), in curve and arc-length order.
fn sample_curves(curves: &[Polyline], n: usize, sampling: Sampling, phase: f64) -> Vec<Point> {
    // cum[i][e] = arc length of curve i up to its vertex e (one entry per edge end).
    let cum: Vec<Vec<f64>> = curves
        .iter()
        .map(|c| arc_lengths(&c.points, c.closed))
        .collect();
    let lengths: Vec<f64> = cum
        .iter()
        .map(|c| c.last().copied().unwrap_or(0.0))
        .collect();
    // Curves of zero length get no sample (and every remaining curve has an edge).
    let live: Vec<usize> = (0..curves.len()).filter(|&i| lengths[i] > 0.0).collect();
    let total: f64 = live.iter().map(|&i| lengths[i]).sum();
    let mut out = Vec::with_capacity(n);
    if live.is_empty() {
        return out;
    }
    let (mut k, mut offset) = (0usize, 0.0f64);
    for j in 0..n {
        let m = (phase + j as f64) * total / n as f64;
        while k + 1 < live.len() && m >= offset + lengths[live[k]] {
            offset += lengths[live[k]];
            k += 1;
        }
        let ci = live[k];
        let len = lengths[ci];
        let u = arc_at_mass(((m - offset) / len).clamp(0.0, 1.0), sampling);
        out.push(point_at_arc(
            &curves[ci].points,
            curves[ci].closed,
            &cum[ci],
            u * len,
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::sorted_bits;

    fn params(shape: Shape) -> SynthParams {
        SynthParams::new(shape)
    }

    fn builtins() -> Vec<Shape> {
        Shape::NAMES.iter().map(|s| s.parse().unwrap()).collect()
    }

    fn diag_of(curves: &[Polyline]) -> f64 {
        let pts: Vec<Point> = curves.iter().flat_map(|c| c.points.clone()).collect();
        BBox::of(&pts).unwrap().diagonal()
    }

    /// Distance from `q` to the nearest edge of `curves`.
    fn dist_to_curves(q: Point, curves: &[Polyline]) -> f64 {
        curves
            .iter()
            .flat_map(|c| c.edges())
            .map(|(a, b)| q.dist_to_segment(a, b))
            .fold(f64::INFINITY, f64::min)
    }

    /// Distance from each point to its nearest other point.
    fn nn_distances(pts: &[Point]) -> Vec<f64> {
        pts.iter()
            .enumerate()
            .map(|(i, p)| {
                pts.iter()
                    .enumerate()
                    .filter(|(j, _)| *j != i)
                    .map(|(_, q)| p.dist(*q))
                    .fold(f64::INFINITY, f64::min)
            })
            .collect()
    }

    fn quantile(v: &[f64], q: f64) -> f64 {
        let mut s = v.to_vec();
        s.sort_by(f64::total_cmp);
        s[((s.len() - 1) as f64 * q).round() as usize]
    }

    #[test]
    fn same_seed_same_points_other_seed_other_points() {
        for shape in builtins() {
            let mut p = params(shape);
            p.n = 400;
            p.outliers = Outliers::Count(50);
            p.seed = 7;
            let a = generate(&p).unwrap();
            let b = generate(&p).unwrap();
            assert_eq!(a, b);
            p.seed = 8;
            let c = generate(&p).unwrap();
            assert_ne!(a.points, c.points);
            assert_eq!(a.truth, c.truth);
            // Noise-free samples move with the seed too (through the phase).
            p.noise = 0.0;
            let d = generate(&p).unwrap();
            p.seed = 9;
            assert_ne!(d.points, generate(&p).unwrap().points);
        }
    }

    #[test]
    fn point_count_is_samples_plus_outliers() {
        for (outliers, k) in [
            (Outliers::Count(0), 0),
            (Outliers::Count(123), 123),
            (Outliers::Fraction(0.5), 500),
            (Outliers::Fraction(1.3), 1300),
            (Outliers::Fraction(0.0004), 0),
        ] {
            for shape in [Shape::Concentric, Shape::Crossing, Shape::Spiral] {
                let mut p = params(shape);
                p.n = 1000;
                p.outliers = outliers;
                let c = generate(&p).unwrap();
                assert_eq!(c.points.len(), 1000 + k);
                assert_eq!(c.meta.n_points, 1000 + k);
                assert_eq!(c.meta.n_outliers, k);
            }
        }
        let mut p = params(Shape::Ellipse);
        p.n = 1;
        assert_eq!(generate(&p).unwrap().points.len(), 1);
    }

    #[test]
    fn builtin_truths_are_dense_and_have_the_documented_topology() {
        // (curves, closed, corners)
        let expect = [
            (1, 1, 0),
            (1, 1, 4),
            (1, 1, 10),
            (1, 1, 48),
            (1, 0, 0),
            (1, 0, 0),
            (2, 2, 0),
            (2, 0, 0),
        ];
        for (shape, (nc, nclosed, ncorners)) in builtins().into_iter().zip(expect) {
            let c = generate(&params(shape.clone())).unwrap();
            let name = shape.name();
            assert_eq!(c.truth.len(), nc, "{name}");
            assert_eq!(
                c.truth.iter().filter(|t| t.closed).count(),
                nclosed,
                "{name}"
            );
            assert_eq!(c.corners.len(), ncorners, "{name}");
            let d = diag_of(&c.truth);
            for t in &c.truth {
                let longest = t.edges().map(|(a, b)| a.dist(b)).fold(0.0, f64::max);
                assert!(longest <= TRUTH_SPACING_FRAC * d, "{name}: edge {longest}");
                let shortest = t.edges().map(|(a, b)| a.dist(b)).fold(f64::MAX, f64::min);
                assert!(shortest > 1e-6 * d, "{name}: repeated vertex");
            }
            // Every corner is a vertex of the truth.
            for k in &c.corners {
                let on = c
                    .truth
                    .iter()
                    .any(|t| t.points.iter().any(|q| q.dist(*k) < 1e-12));
                assert!(on, "{name}: corner {k:?} is not a vertex");
            }
        }
        // Sizes as documented.
        let bb = |s: Shape| {
            let c = generate(&params(s)).unwrap();
            BBox::of(
                &c.truth
                    .iter()
                    .flat_map(|t| t.points.clone())
                    .collect::<Vec<_>>(),
            )
            .unwrap()
        };
        let e = bb(Shape::Ellipse);
        assert!((e.width() - 2.0).abs() < 1e-6 && (e.height() - 1.2).abs() < 1e-6);
        let r = bb(Shape::Rectangle);
        assert!((r.width() - 2.0).abs() < 1e-12 && (r.height() - 1.2).abs() < 1e-12);
        let g = generate(&params(Shape::Gear)).unwrap();
        let radii: Vec<f64> = g.truth[0].points.iter().map(|q| q.norm()).collect();
        assert!(radii.iter().all(|r| (0.8 - 1e-9..=1.0 + 1e-9).contains(r)));
        // The crossing arcs cross at (0, 0.15).
        let x = generate(&params(Shape::Crossing)).unwrap();
        for t in &x.truth {
            assert!(dist_to_curves(Point::new(0.0, 0.15), std::slice::from_ref(t)) < 1e-6);
        }
    }

    #[test]
    fn noise_rms_distance_matches_sigma() {
        let mut p = params(Shape::Ellipse);
        p.noise = 0.02;
        let c = generate(&p).unwrap();
        let sigma = 0.02 * diag_of(&c.truth);
        let ms = c
            .points
            .iter()
            .map(|q| dist_to_curves(*q, &c.truth).powi(2))
            .sum::<f64>()
            / c.points.len() as f64;
        let rms = ms.sqrt();
        assert!(
            (rms / sigma - 1.0).abs() < 0.15,
            "rms {rms} vs sigma {sigma}"
        );
        // Without noise the samples are on the truth.
        p.noise = 0.0;
        let c = generate(&p).unwrap();
        let worst = c
            .points
            .iter()
            .map(|q| dist_to_curves(*q, &c.truth))
            .fold(0.0, f64::max);
        assert!(worst < 1e-12);
    }

    #[test]
    fn outliers_lie_in_the_bbox_of_the_clean_samples() {
        let mut p = params(Shape::Star);
        p.noise = 0.05;
        p.outliers = Outliers::Count(2000);
        let parts = generate_parts(&p).unwrap();
        let bb = BBox::of(&parts.clean).unwrap();
        assert_eq!(parts.outliers.len(), 2000);
        for q in &parts.outliers {
            assert!((bb.min.x..=bb.max.x).contains(&q.x) && (bb.min.y..=bb.max.y).contains(&q.y));
        }
        // They fill it: every quadrant of the box gets some.
        let mid = bb.min.mid(bb.max);
        for (sx, sy) in [(false, false), (false, true), (true, false), (true, true)] {
            let k = parts
                .outliers
                .iter()
                .filter(|q| (q.x > mid.x) == sx && (q.y > mid.y) == sy)
                .count();
            assert!(k > 400, "quadrant has {k}");
        }
        // With 5 % noise some noisy samples leave that box, but no outlier does.
        assert!(parts.noisy.iter().any(|q| q.y > bb.max.y));
        // The final points are exactly the noisy samples plus the outliers, shuffled.
        let c = generate(&p).unwrap();
        let mut all = parts.noisy.clone();
        all.extend(&parts.outliers);
        assert_ne!(c.points, all);
        assert_eq!(sorted_bits(&c.points), sorted_bits(&all));
    }

    #[test]
    fn nonuniform_sampling_varies_the_spacing_about_tenfold() {
        let mut p = params(Shape::Ellipse);
        p.noise = 0.0;
        p.n = 2000;
        p.sampling = Sampling::NonUniform;
        let c = generate(&p).unwrap();
        let nn = nn_distances(&c.points);
        let ratio = quantile(&nn, 0.98) / quantile(&nn, 0.02);
        assert!(ratio >= 5.0, "nonuniform spacing ratio {ratio}");
        assert!(c.meta.name.ends_with("_nu"));
        assert_eq!(c.meta.sampling, "nonuniform");

        p.sampling = Sampling::Uniform;
        let c = generate(&p).unwrap();
        let nn = nn_distances(&c.points);
        let ratio = quantile(&nn, 1.0) / quantile(&nn, 0.0);
        assert!(ratio < 1.05, "uniform spacing ratio {ratio}");

        // The inverse of the mass fraction is exact and the density ratio is 10.
        for g in [0.0, 0.1, 0.37, 0.5, 0.99, 1.0] {
            let u = arc_at_mass(g, Sampling::NonUniform);
            assert!((mass_fraction(u, Sampling::NonUniform) - g).abs() < 1e-12);
        }
        let du = 1e-6;
        let rho = |u: f64| {
            (mass_fraction(u + du, Sampling::NonUniform) - mass_fraction(u, Sampling::NonUniform))
                / du
        };
        assert!((rho(0.25) / rho(0.0) - NONUNIFORM_RATIO).abs() < 1e-3);
    }

    #[test]
    fn samples_are_distributed_in_proportion_to_length() {
        for sampling in [Sampling::Uniform, Sampling::NonUniform] {
            let mut p = params(Shape::Concentric);
            p.noise = 0.0;
            p.n = 1850;
            p.sampling = sampling;
            let c = generate(&p).unwrap();
            let outer = c.points.iter().filter(|q| q.norm() > 0.925).count();
            // Lengths 2π·1 and 2π·0.85: 1000 and 850 samples (±1 for the phase).
            assert!((999..=1001).contains(&outer), "{sampling:?}: {outer}");
        }
    }

    #[test]
    fn written_case_reads_back() {
        let mut p = params(Shape::Gear);
        p.n = 700;
        p.noise = 0.005;
        p.outliers = Outliers::Fraction(0.5);
        let c = generate(&p).unwrap();
        let dir = std::env::temp_dir().join(format!("recurve-synth-test-{}", std::process::id()));
        write_case(&c, &dir.join("gear")).unwrap();

        let text = std::fs::read_to_string(dir.join("gear/points.xy")).unwrap();
        assert_eq!(text.lines().count(), 1050);
        assert_eq!(crate::io::xy::parse_points(&text).unwrap(), c.points);

        let text = std::fs::read_to_string(dir.join("gear/truth.json")).unwrap();
        assert!(text.starts_with(r#"{"curves":[{"closed":true,"points":[["#));
        // serde_json's default float parser can be one ulp off, hence the tolerance.
        let close = |a: &[Point], b: &[Point]| {
            a.len() == b.len() && a.iter().zip(b).all(|(p, q)| p.dist(*q) < 1e-12)
        };
        let t = crate::metrics::load_truth_json(&text).unwrap();
        assert_eq!(t.curves.len(), c.truth.len());
        for (a, b) in t.curves.iter().zip(&c.truth) {
            assert_eq!(a.closed, b.closed);
            assert!(close(&a.points, &b.points));
        }
        assert!(close(&t.corners, &c.corners));
        let (curves, corners) = truth_from_json(&text).unwrap();
        assert_eq!((curves, corners), (t.curves, t.corners));

        let text = std::fs::read_to_string(dir.join("gear/meta.json")).unwrap();
        assert!(
            text.starts_with("{\n \"name\": \"gear_n0.5_o50\",\n"),
            "{text}"
        );
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        let keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
        let mut expected = [
            "name",
            "source",
            "n_points",
            "noise_sigma_frac_diag",
            "n_outliers",
            "sampling",
            "has_truth",
            "notes",
        ];
        let mut sorted = keys.clone();
        sorted.sort_unstable();
        expected.sort_unstable();
        assert_eq!(sorted, expected);
        assert_eq!(v["n_points"], 1050);
        assert_eq!(v["n_outliers"], 350);
        assert_eq!(v["noise_sigma_frac_diag"], 0.005);
        assert_eq!(v["sampling"], "uniform");
        assert_eq!(v["has_truth"], true);
        let meta: Meta = serde_json::from_str(&text).unwrap();
        assert_eq!(meta, c.meta);
        assert_eq!(
            crate::metrics::CaseInfo::from_meta_json(&text).n_outliers,
            Some(350)
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn curves_from_a_truth_json() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/glyph-R/truth.json");
        let Ok(text) = std::fs::read_to_string(&path) else {
            eprintln!("skipped: {} is missing", path.display());
            return;
        };
        let (curves, corners) = truth_from_json(&text).unwrap();
        assert!(!curves.is_empty());
        let mut p = params(Shape::Curves {
            curves: curves.clone(),
            corners: corners.clone(),
        });
        p.n = 1500;
        p.outliers = Outliers::Count(10);
        let c = generate(&p).unwrap();
        assert_eq!(c.points.len(), 1510);
        assert_eq!(c.truth, curves);
        assert_eq!(c.corners, corners);
        assert!(c.meta.name.starts_with("curves_n1_o"));
        // The samples hug the truth: within 5σ of it (but for the outliers).
        let sigma = 0.01 * diag_of(&curves);
        let far = c
            .points
            .iter()
            .filter(|q| dist_to_curves(**q, &curves) > 5.0 * sigma)
            .count();
        assert!(far <= 10, "{far} points far from the truth");
    }

    #[test]
    fn pipeline_runs_on_a_generated_rectangle() {
        let mut p = params(Shape::Rectangle);
        p.n = 2000;
        p.noise = 0.005;
        let c = generate(&p).unwrap();
        let rec = crate::Pipeline::new(crate::Params::default())
            .run(&c.points)
            .unwrap();
        assert!(!rec.curves.is_empty());
    }

    #[test]
    fn bad_parameters_are_errors() {
        let mut p = params(Shape::Ellipse);
        p.n = 0;
        assert_eq!(generate(&p), Err(SynthError::NoSamples));
        for noise in [-0.01, f64::NAN, f64::INFINITY] {
            let mut p = params(Shape::Ellipse);
            p.noise = noise;
            assert!(matches!(generate(&p), Err(SynthError::InvalidNoise { .. })));
        }
        for f in [-0.1, f64::NAN, f64::INFINITY] {
            let mut p = params(Shape::Ellipse);
            p.outliers = Outliers::Fraction(f);
            assert!(matches!(
                generate(&p),
                Err(SynthError::InvalidOutlierFraction { .. })
            ));
        }
        let mut p = params(Shape::Ellipse);
        p.outliers = Outliers::Fraction(1e30);
        assert!(matches!(
            generate(&p),
            Err(SynthError::TooManyPoints { .. })
        ));
        p.outliers = Outliers::Count(usize::MAX);
        assert!(matches!(
            generate(&p),
            Err(SynthError::TooManyPoints { .. })
        ));
        p.outliers = Outliers::Count(0);
        p.n = usize::MAX;
        assert!(matches!(
            generate(&p),
            Err(SynthError::TooManyPoints { .. })
        ));

        let curves = |c: Vec<Polyline>| {
            generate(&params(Shape::Curves {
                curves: c,
                corners: vec![],
            }))
        };
        let invalid =
            |r: Result<SynthCase, SynthError>| matches!(r, Err(SynthError::InvalidTruth { .. }));
        assert!(invalid(curves(vec![])));
        assert!(invalid(curves(vec![Polyline::new(vec![], true)])));
        let dot = Polyline::new(vec![Point::new(1.0, 1.0)], false);
        assert!(invalid(curves(vec![dot.clone(), dot])));
        let nan = Polyline::new(vec![Point::new(0.0, 0.0), Point::new(f64::NAN, 1.0)], false);
        assert!(invalid(curves(vec![nan])));
        // One segment works, also mixed with a zero-length curve.
        let seg = Polyline::new(vec![Point::new(0.0, 0.0), Point::new(1.0, 0.0)], false);
        let dot = Polyline::new(vec![Point::new(1.0, 1.0)], false);
        let c = curves(vec![dot.clone(), seg.clone()]).unwrap();
        assert_eq!(c.points.len(), 3000);
        let c = curves(vec![seg.clone(), dot.clone(), seg, dot]).unwrap();
        assert_eq!(c.points.len(), 3000);

        assert!(matches!(
            truth_from_json("{\"curves\": ["),
            Err(SynthError::TruthJson(_))
        ));
        assert!(matches!(
            truth_from_json("{\"curves\": []}"),
            Err(SynthError::InvalidTruth { .. })
        ));
        assert!(truth_from_json(r#"{"curves":[{"closed":false,"points":[[0,0],[1,1]]}]}"#).is_ok());
    }

    #[test]
    fn names_parse_case_insensitively() {
        assert_eq!("Ellipse".parse::<Shape>().unwrap(), Shape::Ellipse);
        assert_eq!(" STAR5 ".parse::<Shape>().unwrap(), Shape::Star);
        for name in Shape::NAMES {
            assert_eq!(name.parse::<Shape>().unwrap().name(), name);
        }
        let e = "circle".parse::<Shape>().unwrap_err().to_string();
        for name in Shape::NAMES {
            assert!(e.contains(name), "{e}");
        }

        assert_eq!("500".parse::<Outliers>().unwrap(), Outliers::Count(500));
        assert_eq!("10%".parse::<Outliers>().unwrap(), Outliers::Fraction(0.1));
        assert_eq!(
            " 0 % ".parse::<Outliers>().unwrap(),
            Outliers::Fraction(0.0)
        );
        for bad in ["-5", "0.1", "ten", "-1%", "x%", "", "inf%"] {
            assert!(bad.parse::<Outliers>().is_err(), "{bad}");
        }
    }

    #[test]
    fn case_names_follow_the_shared_convention() {
        let u = Sampling::Uniform;
        assert_eq!(case_name("ellipse", 0.01, 0, 3000, u), "ellipse_n1_o0");
        assert_eq!(case_name("star5", 0.05, 1500, 3000, u), "star5_n5_o50");
        assert_eq!(case_name("crossing", 0.005, 0, 3000, u), "crossing_n0.5_o0");
        assert_eq!(
            case_name("ellipse", 0.07, 39744, 6210, u),
            "ellipse_n7_o640"
        );
        assert_eq!(
            case_name("rectangle", 0.01, 3900, 3000, Sampling::NonUniform),
            "rectangle_n1_o130_nu"
        );
        assert_eq!(case_name("x", 0.0, 500, 3000, u), "x_n0_o16.67");
    }
}

//! Stage 10f — polish: each vertex moved to a local quadratic fit of the points, over the
//! widest window the points allow (new; not in the paper).
//!
//! **Why.** Stages 9–10 average the points over windows tied to the grid: the refit's disc of
//! 2.5 noise widths (capped by the band's inscribed radius) and the bilateral filter's ±2
//! edges of ½ cell. On a smooth curve the best window is set by the noise and the curvature,
//! not by the cell, so the result depended on `d`: the 1 %-noise ellipse came out 0.0054 of
//! the diagonal at the automatic `d` = 83 and 0.0027 at `d` = 36, its error a wiggle of about
//! 4 cells' wavelength (each vertex the mean of the ~50 points of its small disc). Growing the
//! discs (tried: windows of 50–100 points, a plug-in bandwidth) swallowed curvature and
//! corners elsewhere, because one window served every vertex and a disc grows across the
//! curve as much as along it.
//!
//! **What.** Each vertex `v` of a curve that is not a polygon (Stage 10e) is fitted in its own
//! frame: the tangent is the chord between the curve's points at arc `±b` from `v`, and the
//! points whose projection on the curve lies within `±3b` of `v` (and within
//! [`PolishParams::band_sigmas`] noise widths of the curve, the nearest curve's only) are
//! fitted by weighted least squares as `w = c₀ + c₁·u + c₂·u²` (`u` along the tangent, `w`
//! across it, Gaussian weights of width `b` in `u`); `v` moves to `v + c₀·n`. This is a moving
//! least-squares fit (Lee 2000, *Curve reconstruction from unorganized points*; Levin 1998):
//! the quadratic term absorbs the curvature, so the window can be many noise widths long
//! without shrinking the curve, and it is measured in the vertex's frame, so the curve's own
//! wiggle is not carried into the fit (smoothing the points' offsets from the wiggly curve
//! instead leaves every wiggle shorter than the window in place; a prototype did just that).
//!
//! **The window, per vertex, from the points (intersection of confidence intervals, ICI;
//! Goldenshluger & Nemirovski 1997, Katkovnik 1999).** Scales `b_k = 1.5·σ̂·1.5^k`, k = 0..8
//! (σ̂ the noise width of Stage 9b), each at most a quarter of the stretch. Each fit gives
//! `c₀` and its standard error `s_k = σ_loc·√(e₀ᵀG⁻¹(AᵀW²A)G⁻¹e₀)`, with `σ_loc` the weighted
//! residual width of the smallest window (the band's local width: a sloped slab of a 3D scan
//! spreads its points more in some places than others). The scale kept is the largest whose
//! interval `c₀ ± Γ·s_k` still meets all the smaller scales' intervals (Γ =
//! [`PolishParams::gamma`]): as long as the bias is below the noise the intervals overlap, and
//! a window that runs into a bend or a feature moves `c₀` by more than the noise allows. The
//! chosen scale is then lowered to the smallest chosen within its own window (a min filter),
//! so that neighbouring vertices share a scale: ICI's scale jumps from vertex to vertex and
//! left a jitter of a few vertices' wavelength on a bunny slice.
//!
//! **What is kept.** Vertices where three or more edges meet, open ends shared with another
//! curve, the apexes of the corners Stage 10b restored (each stretch between kept vertices is
//! fitted on its own, so no window spans a corner), and polygons (Stage 10e) entirely. A free
//! open end moves across the curve only (its extent stays Stage 10b's), fitted from the points
//! on its side and those beyond it. The stage does not run on clean samples (Stage 10c put the
//! curves through them) or without a noise width.
//!
//! **Outliers.** With a background density ρ (Stage 3's estimate) each point in the band is
//! weighted by its posterior of being a curve point: a Gaussian band of the curve's points per
//! unit length against ρ. The ellipse with 6.4× outliers has more outliers than curve points in
//! its band of 3 widths; unweighted, it came out 0.0167 (0.0149 before the stage), weighted
//! 0.0105. The curve's points per unit length are counted locally (twenty-sixth session), over
//! the points nearest along the arc (about [`DENSITY_POINTS`] of them the curve's), less the
//! background expected in that stretch of the band, counting only the part of the band inside
//! the points' box (the outliers are uniform in the box; along its edges the band's outer half
//! holds none). And a window whose points' posteriors sum to fewer than [`MIN_WINDOW_POINTS`]
//! is not fitted: the weighted fit does not see how small its weights are, and a window of
//! background with a few curve points fits the background. A rectangle whose density varies
//! 10× along it, among 130 % outliers, had its curve's average density for every stretch: on
//! its sparse side the fit followed a clump of outliers 2 noise widths inward (0.0194 →
//! 0.0080). With the box's edges ignored the ellipse with 6.4× outliers came out worse
//! (0.0106 → 0.0121: at its four extremes, on the box's edges, the expected background was
//! twice the real one and the curve's density read as nothing); with them 0.0099.
//!
//! **Cost.** Points are assigned to curves with a k-d tree over samples of the curves' edges.
//! Vertices are fitted about [`FIT_SPACING`] noise widths apart and the ones between placed on
//! the chords; each fitted vertex sums the points of its windows, growing geometrically (a
//! window of more than [`MAX_WINDOW_POINTS`] read at a stride). Vertices run in parallel, each
//! independent of the others in a pass, so the output does not depend on the thread count.
//! Above [`PolishParams::max_points`] points a regular subsample is used: at a million points
//! the fits of 20 000 are already far more precise than the noise, and the stage takes about
//! 0.08 s on one thread.
//!
//! **Measured** (shared cases, against the build before the stage): 14 of 70 better, 11 worse
//! by more than 2 % (at most 1.13×), median Hausdorff 0.0128 → 0.0106; the 1 %-noise ellipse
//! 0.0054 → 0.0017, the non-uniform 2 %-noise ellipse 0.0136 → 0.0092, the 1 %-noise nut
//! 0.0042 → 0.0029; 88 synthetic cases: 40 better, 16 worse (geometric mean of the ratios
//! 0.866). **Tried and dropped:** one window per curve by cross-validation (it rounded every
//! corner to serve the smooth parts); windows started from the pilot's local width (the
//! dense bunny slice 0.0043 → 0.0049); leaving vertices whose pilot residual exceeds 1.5 noise
//! widths (shared cases slightly better, synthetic ones worse: 0.866 → 0.882); a biweight
//! kernel instead of the Gaussian (cheaper; geometric mean on the shared cases 0.959 → 0.971).

use rayon::prelude::*;

use crate::geom::kdtree::KdTree;
use crate::geom::{arc_lengths, BBox, Point};
use crate::stages::projection::CurveSet;

/// Parameters of Stage 10f.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[non_exhaustive]
pub struct PolishParams {
    /// Polish the curves. Default `true`.
    pub enabled: bool,
    /// Width of the confidence intervals of the window choice, in standard errors. Default 2
    /// (about 95 % each).
    pub gamma: f64,
    /// Points farther than this many noise widths from every curve are left out. Default 3.
    pub band_sigmas: f64,
    /// At most this many points are used (a regular subsample above). Default 20 000.
    pub max_points: usize,
}

impl Default for PolishParams {
    fn default() -> Self {
        PolishParams {
            enabled: true,
            gamma: 2.0,
            band_sigmas: 3.0,
            max_points: 20_000,
        }
    }
}

/// What the stage did.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PolishReport {
    /// Curves polished (polygons and curves of fewer than [`MIN_VERTICES`] vertices are not).
    pub curves: usize,
    /// Vertices fitted, over both passes (the ones between, put on their chords, are not
    /// counted).
    pub moves: usize,
    /// Median chosen window over the moves, in noise widths (`b` of the module docs).
    pub median_scale: f64,
    /// Points used (within the band of a curve, in the last pass).
    pub points_used: usize,
}

/// Curves with fewer vertices are left alone.
pub const MIN_VERTICES: usize = 8;
/// Smallest window `b`, in noise widths.
const FIRST_SCALE: f64 = 1.5;
/// Ratio of consecutive windows.
const SCALE_STEP: f64 = 1.5;
/// Windows tried at most.
const SCALES: usize = 9;
/// Points are gathered within this many `b` of the vertex along the curve, where the biweight
/// kernel falls to zero.
const REACH: f64 = 3.0;
/// A window with fewer points is not fitted, nor one whose points' posteriors of being the
/// curve's (among outliers) sum to fewer.
pub const MIN_WINDOW_POINTS: usize = 8;
/// A window with more points is read at a stride (see the module docs, Cost).
pub const MAX_WINDOW_POINTS: usize = 2000;
/// Vertices are fitted about this many noise widths apart along the curve, half the smallest
/// window; the ones between go on the fitted ones' chords (see the module docs, Cost). Fitting every
/// vertex gave the same results on the shared cases (geometric mean of the Hausdorff ratios
/// 0.959 both ways) at twice the cost.
pub const FIT_SPACING: f64 = 0.75;
/// Assign, fit, move; twice (the second pass assigns the points to the moved curves).
const PASSES: usize = 2;

/// One point on a curve: its arc position, the point, its distance from the curve, and its
/// weight (the probability that it is a curve point rather than background, see
/// [`fit_curve`]).
#[derive(Clone, Copy)]
struct OnCurve {
    s: f64,
    p: Point,
    dist: f64,
    weight: f64,
}

/// What the stage knows of the points' scatter (unit-box units).
#[derive(Clone, Copy, Debug)]
pub struct Scatter {
    /// The noise width σ̂ (Stage 9b).
    pub noise: f64,
    /// The outliers' density, points per unit area, of all the points given (Stage 3).
    pub background: f64,
    /// The cell size: the curves' edges are sampled at most ¼ cell apart to assign the points.
    pub h: f64,
}

/// Polishes the curves of `set` to `points` (see the module docs). `fixed[v]`: vertex `v` does
/// not move; `skip[c]`: curve `c` is not polished (its points still belong to it).
pub fn polish(
    set: &CurveSet,
    points: &[Point],
    fixed: &[bool],
    skip: &[bool],
    scatter: Scatter,
    p: &PolishParams,
) -> (CurveSet, PolishReport) {
    let Scatter {
        noise,
        background,
        h,
    } = scatter;
    let mut out = set.clone();
    let mut report = PolishReport::default();
    if !(p.enabled && noise > 0.0 && noise.is_finite()) || set.curves.is_empty() {
        return (out, report);
    }
    let stride = points.len().div_ceil(p.max_points.max(1)).max(1);
    let sample: Vec<Point> = points
        .iter()
        .step_by(stride)
        .copied()
        .filter(|q| q.is_finite())
        .collect();
    let inc = set.incidence();
    let todo: Vec<usize> = (0..set.curves.len())
        .filter(|&c| !skip.get(c).copied().unwrap_or(false))
        .filter(|&c| set.curves[c].verts.len() >= MIN_VERTICES)
        .collect();
    report.curves = todo.len();
    if todo.is_empty() {
        return (out, report);
    }
    let model = Model {
        bbox: BBox::of(&sample).unwrap_or(BBox {
            min: Point::new(0.0, 0.0),
            max: Point::new(1.0, 1.0),
        }),
        noise,
        band: noise * p.band_sigmas,
        background: background / stride as f64,
        gamma: p.gamma,
    };
    let mut scales = Vec::new();
    for _ in 0..PASSES {
        let on = assign(&out, &sample, model.band, h);
        report.points_used = on.iter().map(Vec::len).sum();
        let moved: Vec<Vec<(u32, Point, f64)>> = todo
            .iter()
            .map(|&c| {
                let curve = &out.curves[c];
                let last = curve.verts.len() - 1;
                // Kept: fixed vertices, junctions, and open ends shared with another curve.
                let keep: Vec<bool> = curve
                    .verts
                    .iter()
                    .enumerate()
                    .map(|(k, &v)| {
                        let end = !curve.closed && (k == 0 || k == last);
                        fixed.get(v as usize).copied().unwrap_or(false)
                            || inc[v as usize] >= 3
                            || (end && inc[v as usize] >= 2)
                    })
                    .collect();
                fit_curve(&out, c, &keep, &on[c], model)
            })
            .collect();
        for (v, q, b) in moved.into_iter().flatten() {
            out.vertices[v as usize] = q;
            if b.is_finite() {
                scales.push(b);
            }
        }
    }
    report.moves = scales.len();
    if !scales.is_empty() {
        scales.sort_by(f64::total_cmp);
        report.median_scale = scales[scales.len() / 2];
    }
    (out, report)
}

/// Points counted for the local density of the curve's own points along it (module docs,
/// Outliers): about this many of the curve's, the relative error of their count about 18 %.
pub const DENSITY_POINTS: usize = 32;

/// The curve's own points per unit length at each point of `on` (sorted by arc): the points
/// nearest along the arc, about [`DENSITY_POINTS`] of them the curve's on average (`share` is
/// the curve's average share of the band's points), span a stretch; their count over its
/// length, less the background's (`band_rate` points per unit length of the band, times the
/// share `inside[i]` of the band inside the outliers' box), at least a thousandth of the
/// curve's average. Windows at an open curve's ends (and, on a closed one, at the seam) are
/// shifted inward.
fn local_density(on: &[OnCurve], inside: &[f64], band_rate: f64, share: f64, len: f64) -> Vec<f64> {
    let n = on.len();
    let average = (n as f64 * share / len).max(1e-9);
    let k = ((DENSITY_POINTS as f64 / share.clamp(1e-3, 1.0)).ceil() as usize).max(DENSITY_POINTS);
    if n <= k {
        return vec![average; n];
    }
    let floor = 1e-3 * average;
    // Prefix sums of the in-box shares, for each window's mean.
    let mut prefix = Vec::with_capacity(n + 1);
    prefix.push(0.0);
    for &f in inside {
        prefix.push(prefix[prefix.len() - 1] + f);
    }
    (0..n)
        .map(|i| {
            let lo = i.saturating_sub(k / 2).min(n - 1 - k);
            let span = on[lo + k].s - on[lo].s;
            if !(span > 0.0) {
                return average;
            }
            let f = (prefix[lo + k + 1] - prefix[lo]) / (k + 1) as f64;
            (k as f64 / span - band_rate * f).max(floor)
        })
        .collect()
}

/// The share of the band of half-width `band` across the curve at each point's foot (its arc
/// position `s` on the polyline `curve` with arc lengths `cum`) that lies inside `bbox`: the
/// outliers are uniform in the points' box, and along its edges the band's outer half holds
/// none.
fn band_inside(on: &[OnCurve], curve: &[Point], cum: &[f64], band: f64, bbox: BBox) -> Vec<f64> {
    let n = curve.len();
    on.iter()
        .map(|o| {
            let e = cum.partition_point(|&c| c <= o.s).clamp(1, cum.len() - 1) - 1;
            let (a, b) = (curve[e], curve[(e + 1) % n]);
            let t = if cum[e + 1] > cum[e] {
                ((o.s - cum[e]) / (cum[e + 1] - cum[e])).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let foot = a.lerp(b, t);
            let Some(dir) = (b - a).normalized() else {
                return 1.0;
            };
            let nrm = dir.perp() * band;
            // Liang–Barsky: the part of foot + u·nrm, u in [−1, 1], inside the box.
            let (mut lo, mut hi) = (-1.0f64, 1.0f64);
            for (p, d, min, max) in [
                (foot.x, nrm.x, bbox.min.x, bbox.max.x),
                (foot.y, nrm.y, bbox.min.y, bbox.max.y),
            ] {
                if d.abs() < 1e-300 {
                    if p < min || p > max {
                        return 0.0;
                    }
                    continue;
                }
                let (u0, u1) = ((min - p) / d, (max - p) / d);
                lo = lo.max(u0.min(u1));
                hi = hi.min(u0.max(u1));
            }
            ((hi - lo) / 2.0).clamp(0.0, 1.0)
        })
        .collect()
}

/// Index `k + by` among `n`: wrapped around on a closed curve, `None` past an open one's ends.
fn offset(k: usize, by: isize, n: usize, closed: bool) -> Option<usize> {
    let i = k as isize + by;
    if closed {
        Some(i.rem_euclid(n as isize) as usize)
    } else {
        (0..n as isize).contains(&i).then_some(i as usize)
    }
}

/// Every point within `band` of a curve, given to the nearest curve with its arc position
/// there, per curve sorted by arc.
fn assign(set: &CurveSet, points: &[Point], band: f64, h: f64) -> Vec<Vec<OnCurve>> {
    // Samples along every edge, at most ¼ cell apart: the nearest sample finds the nearest edge
    // among its own and its two neighbours.
    let step = (0.25 * h).max(f64::MIN_POSITIVE);
    let mut samples: Vec<(Point, u32, u32)> = Vec::new();
    let mut cums = Vec::with_capacity(set.curves.len());
    for (ci, c) in set.curves.iter().enumerate() {
        let pts: Vec<Point> = c.verts.iter().map(|&v| set.vertices[v as usize]).collect();
        let cum = arc_lengths(&pts, c.closed);
        let n = c.verts.len();
        for k in 0..cum.len() - 1 {
            let (a, b) = (pts[k], pts[(k + 1) % n]);
            let m = ((cum[k + 1] - cum[k]) / step).ceil().clamp(1.0, 1e6) as usize;
            for j in 0..m {
                samples.push((a.lerp(b, (j as f64 + 0.5) / m as f64), ci as u32, k as u32));
            }
        }
        if n == 1 {
            samples.push((set.vertices[c.verts[0] as usize], ci as u32, 0));
        }
        cums.push(cum);
    }
    let mut per: Vec<Vec<OnCurve>> = vec![Vec::new(); set.curves.len()];
    if samples.is_empty() {
        return per;
    }
    let tree = KdTree::new(samples.iter().map(|s| (s.0.x, s.0.y)));
    let found: Vec<(u32, OnCurve)> = points
        .par_iter()
        .with_min_len(1024)
        .filter_map(|&q| {
            let mut near = [(0.0, 0usize); 1];
            if tree.nearest(q.x, q.y, &mut near) == 0 || near[0].0 > (band + step) * (band + step) {
                return None;
            }
            let (_, ci, k) = samples[near[0].1];
            let c = &set.curves[ci as usize];
            let cum = &cums[ci as usize];
            let edges = cum.len() - 1;
            if edges == 0 {
                return None;
            }
            let n = c.verts.len();
            let mut best = (f64::INFINITY, 0.0);
            for o in [-1isize, 0, 1] {
                let Some(e) = offset(k as usize, o, edges, c.closed) else {
                    continue;
                };
                let a = set.vertices[c.verts[e] as usize];
                let b = set.vertices[c.verts[(e + 1) % n] as usize];
                let t = q.segment_param(a, b);
                let dist2 = q.dist2(a.lerp(b, t));
                if dist2 < best.0 {
                    best = (dist2, cum[e] + t * (cum[e + 1] - cum[e]));
                }
            }
            (best.0 <= band * band).then_some((
                ci,
                OnCurve {
                    s: best.1,
                    p: q,
                    dist: best.0.sqrt(),
                    weight: 1.0,
                },
            ))
        })
        .collect();
    for (ci, o) in found {
        per[ci as usize].push(o);
    }
    for list in &mut per {
        list.sort_by(|a, b| a.s.total_cmp(&b.s));
    }
    per
}

/// A curve's vertex positions by arc, with the points of one stretch: what one vertex's fits
/// read.
struct Stretch<'a> {
    /// Vertex positions along the curve, unrolled (closed curves: three laps).
    pos: &'a [Point],
    /// Arc of each of `pos`.
    arc: &'a [f64],
    /// The points, sorted by (unrolled) arc.
    points: &'a [OnCurve],
    /// Arc limits of the stretch.
    lo: f64,
    hi: f64,
    /// Half-width of the band the points were taken from: no fit moves a vertex farther.
    band: f64,
}

impl Stretch<'_> {
    /// The curve's point at arc `s` (clamped to the stretch).
    fn at(&self, s: f64) -> Point {
        let s = s.clamp(self.lo, self.hi);
        let k = self
            .arc
            .partition_point(|&a| a <= s)
            .clamp(1, self.arc.len() - 1);
        let (a0, a1) = (self.arc[k - 1], self.arc[k]);
        let t = if a1 > a0 { (s - a0) / (a1 - a0) } else { 0.0 };
        self.pos[k - 1].lerp(self.pos[k], t.clamp(0.0, 1.0))
    }

    /// The weighted quadratic fit at scale `b` around vertex position `v` at arc `e`: the moved
    /// position, the variance factor of `c₀`, the weighted residual width, and the normal.
    fn fit(&self, v: Point, e: f64, b: f64) -> Option<Fit> {
        let t = (self.at(e + b) - self.at(e - b)).normalized()?;
        let n = t.perp();
        let from = self
            .points
            .partition_point(|o| o.s < (e - REACH * b).max(self.lo));
        let to = self
            .points
            .partition_point(|o| o.s <= (e + REACH * b).min(self.hi));
        if to < from + MIN_WINDOW_POINTS {
            return None;
        }
        // Moments of the weights g and the scaled tangent coordinate x = u / b. A window of
        // more than MAX_WINDOW_POINTS points is read at a stride (the points are in arc order,
        // so evenly along it): beyond that the fit's variance is far below any bias the
        // intervals must see, and the widest windows of a million-point input held 25 000.
        let stride = (to - from).div_ceil(MAX_WINDOW_POINTS).max(1);
        let (mut s, mut tw, mut q, mut w2) = ([0.0f64; 5], [0.0f64; 3], [0.0f64; 5], 0.0);
        let mut count = 0usize;
        let mut curve_points = 0.0;
        for o in self.points[from..to].iter().step_by(stride) {
            count += 1;
            curve_points += o.weight;
            let d = o.p - v;
            let x = d.dot(t) / b;
            let w = d.dot(n);
            let g = o.weight * (-0.5 * x * x).exp();
            let mut xk = 1.0;
            for k in 0..5 {
                s[k] += g * xk;
                q[k] += g * g * xk;
                if k < 3 {
                    tw[k] += g * xk * w;
                }
                xk *= x;
            }
            w2 += g * w * w;
        }
        // Among outliers the weights are the points' posteriors of being the curve's: a window
        // holding fewer than MIN_WINDOW_POINTS of the curve's points (by their sum) fits the
        // background.
        if curve_points * (stride as f64) < MIN_WINDOW_POINTS as f64 {
            return None;
        }
        let gi = inverse3([s[0], s[1], s[2], s[3], s[4]])?;
        let c: [f64; 3] =
            std::array::from_fn(|i| gi[i][0] * tw[0] + gi[i][1] * tw[1] + gi[i][2] * tw[2]);
        let r = gi[0];
        let mut var = 0.0;
        for i in 0..3 {
            for j in 0..3 {
                var += r[i] * r[j] * q[i + j];
            }
        }
        let rss = (w2 - c[0] * tw[0] - c[1] * tw[1] - c[2] * tw[2]).max(0.0);
        let count = count as f64;
        let width = (rss / s[0] * count / (count - 3.0)).sqrt();
        // A fit that would move the vertex out of the band its points came from extrapolates
        // (few points, or all on one side); the property test found a vertex thrown a full
        // box away from a handful of scattered points.
        if !(c[0].abs() <= self.band) {
            return None;
        }
        let moved = v + n * c[0];
        (moved.is_finite() && var.is_finite() && width.is_finite()).then_some(Fit {
            moved,
            var,
            width,
            normal: n,
        })
    }
}

/// One window's fit (see [`Stretch::fit`]).
#[derive(Clone, Copy)]
struct Fit {
    moved: Point,
    var: f64,
    width: f64,
    normal: Point,
}

/// Inverse of the symmetric 3×3 matrix `[[m0 m1 m2] [m1 m2 m3] [m2 m3 m4]]` (the normal
/// equations of a quadratic fit), or `None` when it is near singular. Written out: three
/// unknowns do not need a linear-algebra crate.
fn inverse3(m: [f64; 5]) -> Option<[[f64; 3]; 3]> {
    let [a, b, c, d, e] = m;
    // Cofactors of [[a b c] [b c d] [c d e]].
    let c00 = c * e - d * d;
    let c01 = -(b * e - c * d);
    let c02 = b * d - c * c;
    let c11 = a * e - c * c;
    let c12 = -(a * d - b * c);
    let c22 = a * c - b * b;
    let det = a * c00 + b * c01 + c * c02;
    // Relative to the diagonal's product: the points must spread along the window.
    if !(det > 1e-9 * a * c * e) || !det.is_finite() {
        return None;
    }
    let k = 1.0 / det;
    Some([
        [c00 * k, c01 * k, c02 * k],
        [c01 * k, c11 * k, c12 * k],
        [c02 * k, c12 * k, c22 * k],
    ])
}

/// The fit's constants for one curve: the points' box, noise width, band half-width,
/// background density (of the points used) and Γ.
#[derive(Clone, Copy)]
struct Model {
    bbox: BBox,
    noise: f64,
    band: f64,
    background: f64,
    gamma: f64,
}

/// One curve's moves: `(vertex, new position, window in noise widths)` for every vertex not
/// kept.
fn fit_curve(
    set: &CurveSet,
    ci: usize,
    keep: &[bool],
    on: &[OnCurve],
    model: Model,
) -> Vec<(u32, Point, f64)> {
    let Model {
        noise,
        band,
        background,
        gamma,
        ..
    } = model;
    let c = &set.curves[ci];
    let n = c.verts.len();
    let curve: Vec<Point> = c.verts.iter().map(|&v| set.vertices[v as usize]).collect();
    let cum = arc_lengths(&curve, c.closed);
    let len = cum[cum.len() - 1];
    if !(len > 0.0) || on.len() < MIN_WINDOW_POINTS {
        return Vec::new();
    }
    // Unrolled positions and points: closed curves three laps (−L..2L), so that any stretch
    // and window within one lap of the vertex reads contiguous arrays.
    let laps: &[f64] = if c.closed { &[-1.0, 0.0, 1.0] } else { &[0.0] };
    let mut pos = Vec::with_capacity(laps.len() * (n + 1));
    let mut arc = Vec::with_capacity(laps.len() * (n + 1));
    for &lap in laps {
        for (&q, &s) in curve.iter().zip(&cum) {
            pos.push(q);
            arc.push(s + lap * len);
        }
    }
    if c.closed {
        pos.push(curve[0]);
        arc.push(2.0 * len);
    }
    // Background points in the band: a uniform density `background` against the curve's
    // Gaussian band (its points per unit length, less the background's share of the band); each
    // point weighted by its posterior of being a curve point. Without background every weight
    // is 1. With 6.4x outliers the band of 3 widths held more outliers than curve points, and
    // unweighted fits pulled the ellipse towards their mean. The curve's points per unit
    // length are counted locally (`local_density`): with the curve's average, where the
    // sampling density varies along it, the background's points weighed too much in the
    // sparse parts (the curve's few points there taken for as many as anywhere).
    let band_area = 2.0 * band * len;
    let average = ((on.len() as f64 - background * band_area) / len).max(1e-9);
    // The background's points per unit length within one √(2π) noise widths of the curve.
    let spread = background * (std::f64::consts::TAU).sqrt() * noise;
    let along = if background > 0.0 {
        let inside = band_inside(on, &curve, &cum, band, model.bbox);
        let share = average * len / on.len() as f64;
        local_density(on, &inside, background * 2.0 * band, share, len)
    } else {
        vec![average; on.len()]
    };
    let weight = |i: usize, o: &OnCurve| {
        1.0 / (1.0 + spread / along[i] * (0.5 * (o.dist / noise).powi(2)).exp())
    };
    let points: Vec<OnCurve> = laps
        .iter()
        .flat_map(|&lap| {
            on.iter().enumerate().map(move |(i, o)| OnCurve {
                s: o.s + lap * len,
                weight: weight(i, o),
                ..*o
            })
        })
        .collect();
    // Kept vertices bound the stretches, and so do the ends of an open curve; a free end (not
    // kept) moves too, across the curve only, fitted from the points on its side (and those
    // beyond it, which project onto it).
    let mut bounds: Vec<usize> = (0..n).filter(|&k| keep[k]).collect();
    if !c.closed {
        bounds.insert(0, 0);
        bounds.push(n - 1);
        bounds.dedup();
    }
    // For each vertex k not kept: the arc limits of its stretch, and the largest window.
    let limits = |k: usize| -> Option<(f64, f64, f64)> {
        if keep[k] {
            return None;
        }
        if bounds.is_empty() {
            return Some((cum[k] - len, cum[k] + len, len / 6.0));
        }
        let (lo, hi) = if c.closed {
            let next = bounds.partition_point(|&j| j < k);
            let before = if next == 0 {
                bounds[bounds.len() - 1]
            } else {
                bounds[next - 1]
            };
            let after = if next == bounds.len() {
                bounds[0]
            } else {
                bounds[next]
            };
            let lo = if before < k {
                cum[before]
            } else {
                cum[before] - len
            };
            let hi = if after > k {
                cum[after]
            } else {
                cum[after] + len
            };
            (lo, hi)
        } else {
            // The bounds before and after k (k itself at an end).
            let i = bounds.partition_point(|&j| j < k);
            let before = if k == 0 { 0 } else { bounds[i - 1] };
            let after = if k == n - 1 {
                n - 1
            } else if bounds[i] == k {
                bounds[i + 1]
            } else {
                bounds[i]
            };
            (cum[before], cum[after])
        };
        Some((lo, hi, (hi - lo) / 4.0))
    };
    // The vertices fitted: about one per FIT_SPACING noise widths of arc along each stretch,
    // and free ends. The windows are at least 1.5 widths, so closer vertices would repeat
    // nearly the same fit; the ones between are put on the chords of the fitted ones below.
    let gap = FIT_SPACING * noise;
    let mut fitted = vec![false; n];
    let mut last = f64::NEG_INFINITY;
    for k in 0..n {
        if keep[k] || (!c.closed && (k == 0 || k == n - 1)) {
            fitted[k] = !keep[k];
            last = cum[k];
        } else if cum[k] - last >= gap {
            fitted[k] = true;
            last = cum[k];
        }
    }
    let stretch_of = |k: usize| {
        let (lo, hi, widest) = limits(k)?;
        let st = Stretch {
            pos: &pos,
            arc: &arc,
            points: &points,
            lo,
            hi,
            band,
        };
        Some((st, widest))
    };
    // First the scale each vertex's intervals allow, with the fits at every scale up to it.
    let fits: Vec<Vec<(f64, Point)>> = (0..n)
        .into_par_iter()
        .map(|k| {
            if !fitted[k] {
                return Vec::new();
            }
            let Some((st, widest)) = stretch_of(k) else {
                return Vec::new();
            };
            let v = pos[if c.closed { n + k } else { k }];
            let e = cum[k];
            // The first window gives the band's local width, which sizes every interval.
            let first = FIRST_SCALE * noise;
            let Some(pilot) = st.fit(v, e, first) else {
                return Vec::new();
            };
            let width = pilot.width.max(1e-3 * noise);
            // A stretch too short for two windows (between junctions, say) is left alone.
            if first * SCALE_STEP > widest {
                return Vec::new();
            }
            let mut moved = Vec::new();
            let (mut lo_i, mut hi_i) = (f64::NEG_INFINITY, f64::INFINITY);
            for j in 0..SCALES {
                let b = first * SCALE_STEP.powi(j as i32);
                if b > widest {
                    break;
                }
                let Some(f) = (if j == 0 { Some(pilot) } else { st.fit(v, e, b) }) else {
                    break;
                };
                let a = (f.moved - v).dot(pilot.normal);
                let half = gamma * width * f.var.sqrt();
                lo_i = lo_i.max(a - half);
                hi_i = hi_i.min(a + half);
                if lo_i > hi_i {
                    break;
                }
                moved.push((b, f.moved));
            }
            moved
        })
        .collect();
    // The min filter: a vertex takes the smallest window chosen within its own window; then
    // the windows are averaged (geometrically) over each one's reach, never above the vertex's
    // own choice, and the vertex is fitted again at that window. Taken straight from the
    // ladder, a change of window between neighbours left a step of up to 0.1σ in the curve.
    let chosen: Vec<Option<f64>> = fits.iter().map(|f| f.last().map(|l| l.0)).collect();
    let near = |k: usize, reach: f64, f: &mut dyn FnMut(usize)| {
        for dir in [1isize, -1] {
            for step in 1..n {
                let Some(i) = offset(k, dir * step as isize, n, c.closed) else {
                    break;
                };
                let mut d = (cum[i] - cum[k]).abs();
                if c.closed {
                    d = d.min(len - d);
                }
                if d > reach {
                    break;
                }
                f(i);
            }
        }
    };
    let lowest: Vec<Option<f64>> = (0..n)
        .map(|k| {
            let b = chosen[k]?;
            let mut low = b;
            near(k, b, &mut |i| {
                if let Some(bi) = chosen[i] {
                    low = low.min(bi);
                }
            });
            Some(low)
        })
        .collect();
    let windows: Vec<Option<f64>> = (0..n)
        .map(|k| {
            let low = lowest[k]?;
            let (mut sum, mut count) = (low.ln(), 1.0);
            near(k, low, &mut |i| {
                if let Some(li) = lowest[i] {
                    sum += li.ln();
                    count += 1.0;
                }
            });
            Some((sum / count).exp().min(chosen[k]?))
        })
        .collect();
    let mut out: Vec<(u32, Point, f64)> = (0..n)
        .into_par_iter()
        .filter_map(|k| {
            let b = windows[k]?;
            let (st, _) = stretch_of(k)?;
            let v = pos[if c.closed { n + k } else { k }];
            // The ladder's own fit where the window is on it; a failed refit keeps the
            // ladder's fit at the largest window below.
            let ladder = fits[k]
                .iter()
                .rev()
                .find(|f| f.0 <= b)
                .unwrap_or(&fits[k][0]);
            let q = if ladder.0 == b {
                ladder.1
            } else {
                st.fit(v, cum[k], b).map_or(ladder.1, |f| f.moved)
            };
            Some((k as u32, q, b / noise))
        })
        .collect();
    // The vertices between: on the chord of the nearest anchors on either side (fitted
    // vertices, moved or not, and kept ones), at their arc fraction.
    let mut new_pos: Vec<Option<Point>> = vec![None; n];
    for &(k, q, _) in &out {
        new_pos[k as usize] = Some(q);
    }
    let anchor = |k: usize| fitted[k] || keep[k] || (!c.closed && (k == 0 || k == n - 1));
    let anchors: Vec<usize> = (0..n).filter(|&k| anchor(k)).collect();
    if anchors.is_empty() {
        for m in &mut out {
            m.0 = c.verts[m.0 as usize];
        }
        return out;
    }
    let at_new = |k: usize| new_pos[k].unwrap_or(curve[k]);
    for k in 0..n {
        if anchor(k) || keep[k] {
            continue;
        }
        let i = anchors.partition_point(|&a| a < k);
        let (a, b) = match (i.checked_sub(1), anchors.get(i)) {
            (Some(p), Some(&b)) => (anchors[p], b),
            // Closed curves only: the anchors on either side across the first vertex.
            (None, Some(&b)) if c.closed => (anchors[anchors.len() - 1], b),
            (Some(p), None) if c.closed => (anchors[p], anchors[0]),
            _ => continue,
        };
        let arc_of = |j: usize, after: bool| {
            if after && j < k {
                cum[j] + len
            } else if !after && j > k {
                cum[j] - len
            } else {
                cum[j]
            }
        };
        let (sa, sb) = (arc_of(a, false), arc_of(b, true));
        if !(sb > sa) {
            continue;
        }
        let t = (cum[k] - sa) / (sb - sa);
        let q = at_new(a).lerp(at_new(b), t.clamp(0.0, 1.0));
        if q.is_finite() {
            out.push((k as u32, q, f64::NAN));
        }
    }
    // Positions in the curve to vertex ids.
    for m in &mut out {
        m.0 = c.verts[m.0 as usize];
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stages::projection::CurveRef;
    use crate::test_util::{gauss, noisy_arc, Lcg};

    fn scatter(noise: f64) -> Scatter {
        Scatter {
            noise,
            background: 0.0,
            h: 0.01,
        }
    }

    fn circle_set(radius: f64, wiggle: f64, n: usize) -> CurveSet {
        let vertices = (0..n)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / n as f64;
                let r = radius + wiggle * (7.0 * a).sin();
                Point::new(0.5 + r * a.cos(), 0.5 + r * a.sin())
            })
            .collect();
        CurveSet {
            vertices,
            curves: vec![CurveRef {
                segment: 0,
                verts: (0..n as u32).collect(),
                closed: true,
            }],
        }
    }

    /// One open curve through `vertices`, in order.
    fn open_polyline(vertices: Vec<Point>) -> CurveSet {
        let n = vertices.len() as u32;
        CurveSet {
            vertices,
            curves: vec![CurveRef {
                segment: 0,
                verts: (0..n).collect(),
                closed: false,
            }],
        }
    }

    fn noisy_circle(radius: f64, sigma: f64, count: usize) -> Vec<Point> {
        let tau = std::f64::consts::TAU;
        noisy_arc(Point::new(0.5, 0.5), radius, tau, count, sigma, 7)
    }

    fn max_radial_error(set: &CurveSet, radius: f64) -> f64 {
        set.vertices
            .iter()
            .map(|v| (v.dist(Point::new(0.5, 0.5)) - radius).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn a_wiggly_curve_on_a_noisy_circle_is_pulled_onto_it_without_shrinking() {
        // A curve with a wiggle of 0.6σ, on 4000 points with σ = 0.01 around a circle of 0.3.
        // Windows of about 8σ hold some 400 points, so the fit's own error is about σ/20 and
        // its largest about 3σ/20 along the curve.
        let (radius, sigma) = (0.3, 0.01);
        let set = circle_set(radius, 0.006, 400);
        let points = noisy_circle(radius, sigma, 4000);
        let before = max_radial_error(&set, radius);
        let fixed = vec![false; set.vertices.len()];
        let (out, report) = polish(
            &set,
            &points,
            &fixed,
            &[false],
            scatter(sigma),
            &Default::default(),
        );
        let after = max_radial_error(&out, radius);
        assert!(after < 0.2 * sigma, "{before} -> {after}");
        // No shrinkage: the mean radius stays within a tenth of the noise.
        let mean: f64 = out
            .vertices
            .iter()
            .map(|v| v.dist(Point::new(0.5, 0.5)))
            .sum::<f64>()
            / out.vertices.len() as f64;
        assert!((mean - radius).abs() < 0.1 * sigma, "{mean}");
        assert_eq!(report.curves, 1);
        assert!(report.median_scale > 3.0, "{report:?}");
    }

    #[test]
    fn a_corner_between_kept_vertices_stays_sharp() {
        // An L of two noisy arms, its apex kept: the arms are fitted on their own, so the
        // vertices next to the apex stay on the arms' lines.
        let sigma = 0.004;
        let mut lcg = Lcg(3);
        let mut points = Vec::new();
        for i in 0..2000 {
            let t = 0.1 + 0.4 * (i as f64 + 0.5) / 2000.0;
            points.push(Point::new(t, 0.5 + gauss(&mut lcg, sigma)));
            points.push(Point::new(0.5 + gauss(&mut lcg, sigma), t + 0.4));
        }
        let mut vertices: Vec<Point> = (0..=40)
            .map(|k| Point::new(0.1 + 0.01 * k as f64, 0.5))
            .collect();
        vertices.extend((1..=40).map(|k| Point::new(0.5, 0.5 + 0.01 * k as f64)));
        let apex = 40u32;
        let set = open_polyline(vertices);
        let mut fixed = vec![false; set.vertices.len()];
        fixed[apex as usize] = true;
        let (out, _) = polish(
            &set,
            &points,
            &fixed,
            &[false],
            scatter(sigma),
            &Default::default(),
        );
        assert_eq!(out.vertices[apex as usize], set.vertices[apex as usize]);
        for k in 35..40 {
            assert!(
                (out.vertices[k].y - 0.5).abs() < 0.5 * sigma,
                "{k}: {:?}",
                out.vertices[k]
            );
        }
        for k in 41..46 {
            assert!(
                (out.vertices[k].x - 0.5).abs() < 0.5 * sigma,
                "{k}: {:?}",
                out.vertices[k]
            );
        }
    }

    #[test]
    fn skipped_curves_and_degenerate_inputs_are_left_alone() {
        let set = circle_set(0.3, 0.003, 100);
        let points = noisy_circle(0.3, 0.01, 1000);
        let fixed = vec![false; set.vertices.len()];
        let p = PolishParams::default();
        assert_eq!(
            polish(&set, &points, &fixed, &[true], scatter(0.01), &p).0,
            set
        );
        assert_eq!(
            polish(&set, &points, &fixed, &[false], scatter(0.0), &p).0,
            set
        );
        assert_eq!(
            polish(&set, &points, &fixed, &[false], scatter(f64::NAN), &p).0,
            set
        );
        assert_eq!(
            polish(&set, &[], &fixed, &[false], scatter(0.01), &p).0,
            set
        );
        let same = vec![Point::new(0.5, 0.5); 100];
        let (out, _) = polish(&set, &same, &fixed, &[false], scatter(0.01), &p);
        assert!(out.vertices.iter().all(|v| v.is_finite()));
    }

    /// A straight line at y = 0.5 along the lower edge of the points' box, its density 2000
    /// points per unit length but 200 on x in [0.4, 0.6], among `outliers` points uniform on
    /// one side of it (from 2 noise widths below it to y = 1: outliers uniform in the box of the
    /// clean points, the line one of its sides); the polished curve's largest offset on the
    /// sparse stretch, in noise widths, started on the line.
    fn sparse_stretch_offset(seed: u64, outliers: usize) -> f64 {
        let sigma = 0.005;
        let mut lcg = Lcg(seed);
        let mut points = Vec::new();
        let mut line = |from: f64, to: f64, count: usize, lcg: &mut Lcg| {
            for i in 0..count {
                let x = from + (to - from) * (i as f64 + 0.5) / count as f64;
                points.push(Point::new(x, 0.5 + gauss(lcg, sigma)));
            }
        };
        line(0.05, 0.4, 700, &mut lcg);
        line(0.4, 0.6, 40, &mut lcg);
        line(0.6, 0.95, 700, &mut lcg);
        let low = 0.5 - 2.0 * sigma;
        for _ in 0..outliers {
            points.push(Point::new(
                lcg.next_f64(),
                low + (1.0 - low) * lcg.next_f64(),
            ));
        }
        let vertices: Vec<Point> = (0..=180)
            .map(|k| Point::new(0.05 + 0.005 * k as f64, 0.5))
            .collect();
        let set = open_polyline(vertices);
        let scatter = Scatter {
            noise: sigma,
            background: outliers as f64 / (1.0 - low),
            h: 0.01,
        };
        let fixed = vec![false; set.vertices.len()];
        let (out, _) = polish(
            &set,
            &points,
            &fixed,
            &[false],
            scatter,
            &Default::default(),
        );
        out.vertices
            .iter()
            .filter(|v| (0.4..=0.6).contains(&v.x))
            .map(|v| (v.y - 0.5).abs() / sigma)
            .fold(0.0, f64::max)
    }

    #[test]
    fn a_sparse_stretch_among_outliers_does_not_follow_them() {
        // 10 000 outliers put about 260 per unit length in the band's upper half: on the
        // sparse stretch they outnumber the curve's points there. With the curve's average
        // density for their posteriors (about 1600 per unit length) and the background
        // counted on both sides, they weighed like curve points, and the fits were pulled
        // towards them: 0.70 noise widths at worst over these six draws (0.18 now).
        let worst = (1..=6)
            .map(|seed| sparse_stretch_offset(seed, 10_000))
            .fold(0.0, f64::max);
        assert!(worst < 0.4, "{worst}");
    }

    #[test]
    fn the_band_outside_the_points_box_holds_no_background() {
        let curve = [Point::new(0.0, 0.0), Point::new(1.0, 0.0)];
        let cum = [0.0, 1.0];
        let on: Vec<OnCurve> = [0.25, 0.5]
            .iter()
            .map(|&s| OnCurve {
                s,
                p: Point::new(s, 0.0),
                dist: 0.0,
                weight: 1.0,
            })
            .collect();
        let inside = |y: f64| {
            let bbox = BBox {
                min: Point::new(0.0, y),
                max: Point::new(1.0, 1.0),
            };
            band_inside(&on, &curve, &cum, 0.1, bbox)
        };
        for (y, share) in [(0.0, 0.5), (-0.1, 1.0), (-0.05, 0.75), (0.2, 0.0)] {
            for f in inside(y) {
                assert!((f - share).abs() < 1e-12, "{y}: {f}");
            }
        }
    }

    #[test]
    fn inverse3_inverts_and_refuses_singular_matrices() {
        let m = [4.0, 1.0, 2.0, 0.5, 3.0];
        let gi = inverse3(m).unwrap();
        let full = [[m[0], m[1], m[2]], [m[1], m[2], m[3]], [m[2], m[3], m[4]]];
        for (i, row) in full.iter().enumerate() {
            for j in 0..3 {
                let v: f64 = row.iter().zip(&gi).map(|(a, g)| a * g[j]).sum();
                assert!((v - if i == j { 1.0 } else { 0.0 }).abs() < 1e-12);
            }
        }
        assert!(inverse3([1.0, 0.0, 0.0, 0.0, 0.0]).is_none());
    }
}

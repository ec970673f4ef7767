//! Stage 10e — straight-sided curves refitted as polygons (not in the paper; on by default;
//! it runs after Stage 10b and before 10c).
//!
//! Stage 10b restores a corner where its tests see one, one corner at a time, on the curve the
//! earlier stages made. Where the sides are short — a gear's teeth, a nut's flats — that curve
//! is rounded over a cell or more at every corner, the points are binned along the rounding,
//! and most corners are never found: the 1 %-noise 12-tooth gear of the shared cases kept 7
//! of its 48 corners, the others 1–2 % of the diagonal off.
//!
//! Here each curve that shares no vertex with another is refitted as a whole, in
//! [`PolygonParams::iterations`] passes:
//! 1. the points within [`CAP_SIGMAS`] noise widths of the current curve are binned by where
//!    their nearest point on it lies (bins of 1.5 noise widths of arc), and the bins are split
//!    into straight pieces by Stage 10b's dynamic program (`pieces::split_bins`: a BIC
//!    penalty per piece, pieces of at least 4 noise widths);
//! 2. consecutive pieces turning by less than the corner angle are merged (the split followed
//!    the noise), and pieces that cut a corner are dropped: those far smaller than both
//!    neighbours (as in `pieces::corners`), and those whose side, between where its line meets
//!    its neighbours', is shorter than a piece may be, where the neighbours' lines meet on the
//!    points (a gear tooth's tip is about 4 noise widths long at 1 % noise, and its flanks
//!    meet in a spike outside the points: dropping the tips there left a third of the 1 %-noise
//!    gear's teeth triangles, 0.0215 and corner recall 0.500, now 0.0189 and 0.688);
//! 3. consecutive pieces' lines meet at the polygon's vertices (apexes); where they meet
//!    farther than [`APEX_REACH_SIGMAS`] noise widths from where the pieces end, the polygon
//!    bevels (joins the pieces' ends instead);
//! 4. the polygon replaces the curve for the next pass: binned along it, the points of two
//!    sides no longer mix at a rounded corner, and the residual gives the next noise width.
//!
//! Nearest points are found through the grid's point index: each polyline is resampled at
//! half the reach, and each cell met by a resampled vertex's disc lists that vertex's edges,
//! so every point is visited once with its nearest edge (`for_each_near`).
//!
//! The polygon replaces the curve only when the points show it (`Fit::is_polygon`): no joint
//! is a bevel; all but one in [`MAX_FAILED_PER`] apexes turn by the corner angle and pass Stage
//! 10b's test of a corner against a smooth bend ([`pieces::corner_evidence`]: better than a
//! cubic, no fillet much better), with enough evidence on average and per point; the apexes
//! lie on the points ([`APEX_SUPPORT`]); the polygon fits the points about as well as the
//! curve ([`MAX_RESIDUAL_RATIO`]); and it fits them significantly better than a smooth curve
//! of as many parameters ([`RIVAL_Z`], below). Measured while designing the tests:
//! - the capped squared residuals alone do not separate the shapes: the polygons of the
//!   2 %-noise rectangle and the 0.5 %-noise star, the truths, fit 0.6 % and 3 % *worse* than
//!   the curves (which have far more parameters), while those of a glyph R's bowl and a
//!   1 %-noise ellipse fit 1 % better and 2 % worse — a decision on them made the R
//!   0.0088 → 0.041 and the ellipse 0.0054 → 0.0096;
//! - a quadratic lack-of-fit test of each side was tried next and failed both ways (the true
//!   gear's sides bent by 150 residual variances over 48 sides, the ellipse's polygon by 34
//!   over 19);
//! - smooth curves' polygons bevel (a 1 %-noise ellipse: 4 of 19 joints) and their apexes
//!   fail the corner test (14 of 15), where the gears' fail 0–2 of 48;
//! - merging low-turn pieces (an octagon's ninth side) let a 2 %-noise sine become a triangle
//!   wave whose apexes pass the corner test, 0.0140 → 0.0361; its apexes stick out of the
//!   points (support 0.54), the true polygons' do not (0.85–1.2).
//! - those tests are marginal where a smooth curve's crests have a radius of 2–3 noise
//!   widths: the shared 2 %-noise sine (crests of 2.6 widths) became an 8-sided polygon
//!   (0.0330; 0.0113 as a curve) with support 0.734, corner evidence 0.125 per point (bounds
//!   0.7 and 0.1), and a capped squared residual 1.2 % *below the truth's*: eight free
//!   vertices fit the noise. So the polygon is compared with its smooth rival, a cubic
//!   B-spline of as many control points fitted to the same points (`smooth_rival`), by
//!   Vuong's paired test of non-nested models, twice: on the points' capped squared
//!   distances, and on their log-likelihoods under Stage 13's mixture (`mixture_z`), each
//!   difference summing to [`RIVAL_Z`] of its standard error. Each test alone let a false
//!   polygon through: on squared distances a 7-sided polygon of a sine redraw (made by an
//!   experimental Stage 10b) beat the truth itself by z = 4.2 — least squares lean outward at
//!   a tight crest — and lost to its rival by the mixture (−0.96); by the mixture the unit
//!   test's sine at seed 5 scored 3.36 (8 control points for two periods miss a sine by a
//!   tenth of its amplitude), by squared distances under 1.96. The shared sine's polygon
//!   scores 1.29 and −2.02. Over the 392 runs of `scripts/compare.py` with random draws
//!   400–599, the 72 polygons that reached the squared test scored 8.2–420 where they were
//!   true (gears, nuts, rectangles, stars, the 国's and 中's outlines); over 492 runs (random
//!   400–699) the 76 that reached the mixture test scored 7–274 where true, bar the 1 %-noise
//!   gear's first pass (1.81; its final pass's 7.15 is kept, the output unchanged). Below
//!   1.96 otherwise: open glyph pieces that fail the residual bound anyway, a 5 %-noise
//!   non-uniform nut's 4-gon (Stage 13's ring replaces it either way) and a 500-point glyph
//!   buried in 130 % outliers (wrong either way, 0.27 → 0.50). Only the sine's output and
//!   that glyph's changed.
//!
//! Measured on the shared cases (suite.py, against the build before): the 1 %-noise gear
//! 0.0264 → 0.0215 (corner recall 0.146 → 0.500), the 2 %-noise rectangle 0.0082 → 0.0061
//! (0.75 → 1), the 0.5 %-noise star 0.0069 → 0.0035 (0.9 → 1); no other case changed. On 108
//! synthetic gears, stars and rectangles (noise 0.5–1.5 %, six seeds, with and without 20 %
//! outliers) 44 got better by over 10 % and one worse (a star 0.0040 → 0.0051); on the 144
//! synthetic cases of the earlier stages' notes (8 shapes) 24 better, none worse, and no
//! ellipse, sine, spiral or crossing changed. Cost: 0.032 s of 0.32 s on a 1M-point glyph
//! (one thread), whose two curves are tested and kept (round bowls).
//!
//! What it does not do: a curve with both straight and round parts (a glyph's stem and bowl)
//! stays as it is, since a polygon is all or nothing here; curves meeting at junctions are
//! left alone. An oracle fit of the 1 %-noise gear (the points assigned to the true sides)
//! reaches 0.0098 and recall 0.90: the pieces' boundaries, at the bins' resolution, still
//! tilt short sides. Lloyd steps (points to their nearest side, lines refitted) diverged on
//! those short sides; bins that never straddle an apex, and sides refitted without the points
//! within a noise width of their ends, changed nothing beyond the runs' own spread (on the 108
//! synthetic cases: 14 better, 3 worse, mean recall 0.591 → 0.598). The outcome on one case is
//! sensitive to small changes (thinning the first pass's vertices, for speed, moved the gear's
//! recall 0.75 → 0.50 and the star's Hausdorff 0.0039 → 0.0035, the synthetic aggregates
//! unchanged).
//!
//! Written here because it composes this crate's own piece split and point index.

use std::collections::BTreeMap;

use rayon::prelude::*;

use crate::geom::{arc_lengths, line_intersection, point_at_arc, BBox, Point, Polyline};
use crate::stages::corners::{PIECE_CORNER_EFFECT, PIECE_CORNER_EVIDENCE};
use crate::stages::pieces;
use crate::stages::projection::{CurveRef, CurveSet, Moments, PointIndex};
use crate::stages::resolution::vuong;
use crate::stages::ring;

/// Parameters of Stage 10e.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[non_exhaustive]
pub struct PolygonParams {
    /// Refit straight-sided curves as polygons. Default `true`.
    pub enabled: bool,
    /// Passes of the piece split, each on the polygon of the one before. Default 3.
    pub iterations: usize,
}

impl Default for PolygonParams {
    fn default() -> Self {
        PolygonParams {
            enabled: true,
            iterations: 3,
        }
    }
}

/// A polygon vertex lies at most this many noise widths from where its two pieces end;
/// farther, the pieces are joined end to end (a bevel).
pub const APEX_REACH_SIGMAS: f64 = 4.0;

/// Squared distances in the fit comparison are capped at this many noise widths (squared):
/// points of other curves and outliers count the same for both fits.
pub const CAP_SIGMAS: f64 = 3.0;

/// Points read per pass at most (every `k`-th point of each cell beyond it): a line through
/// a side's share of them is placed far within the noise, and the passes over a 1M-point
/// glyph's curves took 2.5 times as long with 50 000.
const MAX_POINTS: usize = 20_000;

/// Runs Stage 10e on every curve of `set` that shares no vertex with another curve. `noise`:
/// Stage 9b's noise width (nothing is done without it); `h`: the cell size. Returns the new
/// set and how many curves became polygons.
pub fn refit(
    set: &CurveSet,
    index: &PointIndex,
    h: f64,
    noise: Option<f64>,
    p: &PolygonParams,
    min_turn_deg: f64,
) -> (CurveSet, usize) {
    let Some(sigma) = noise.filter(|s| *s > 0.0).map(|s| s.max(0.5 * h)) else {
        return (set.clone(), 0);
    };
    if !p.enabled || p.iterations == 0 || index.is_empty() {
        return (set.clone(), 0);
    }
    let inc = set.incidence();
    let stride = index.len().div_ceil(MAX_POINTS).max(1);
    let polygons: Vec<Option<Vec<Point>>> = set
        .curves
        .par_iter()
        .map(|c| {
            let own = c.verts.iter().enumerate().all(|(k, &v)| {
                let end = !c.closed && (k == 0 || k + 1 == c.verts.len());
                inc[v as usize] == if end { 1 } else { 2 }
            });
            if !own || c.verts.len() < 8 {
                return None;
            }
            let curve: Vec<Point> = c.verts.iter().map(|&v| set.vertices[v as usize]).collect();
            let mut fit = Fit {
                index,
                stride,
                width: sigma,
                min_turn: min_turn_deg.to_radians(),
                h,
            };
            fit.polygon_of(&curve, c.closed, p.iterations)
        })
        .collect();
    let mut out = CurveSet {
        vertices: set.vertices.clone(),
        curves: Vec::with_capacity(set.curves.len()),
    };
    let mut count = 0;
    for (c, poly) in set.curves.iter().zip(polygons) {
        let Some(poly) = poly else {
            out.curves.push(c.clone());
            continue;
        };
        count += 1;
        let first = out.vertices.len() as u32;
        out.vertices.extend_from_slice(&poly);
        out.curves.push(CurveRef {
            segment: c.segment,
            verts: (first..first + poly.len() as u32).collect(),
            closed: c.closed,
        });
    }
    (out, count)
}

/// One curve's fit: the points, and what the splits measure.
struct Fit<'a, 'b> {
    index: &'a PointIndex<'b>,
    /// Every `stride`-th point of each cell is read.
    stride: usize,
    /// The noise width: Stage 9b's at first, then the last split's residual σ.
    width: f64,
    /// Smallest turn of a corner, radians.
    min_turn: f64,
    /// The cell size.
    h: f64,
}

impl Fit<'_, '_> {
    /// Radius of the discs whose point counts say whether a vertex lies on the points: the
    /// noise width, at least half a cell.
    fn disc_radius(&self) -> f64 {
        self.width.max(0.5 * self.h)
    }

    /// The polygon refitted to the points along `curve` in `iterations` passes of
    /// [`refit_once`], when the points show it (see [`Fit::is_polygon`]).
    fn polygon_of(
        &mut self,
        curve: &[Point],
        closed: bool,
        iterations: usize,
    ) -> Option<Vec<Point>> {
        let sigma = self.width;
        // The first pass bins the points along `curve` at 1.5 noise widths: vertices closer
        // together than a quarter of that only cost time.
        let mut poly: Vec<Point> = decimate(curve, closed, 0.375 * sigma);
        let mut apex = Vec::new();
        for _ in 0..iterations {
            let (next, fit_sigma) = refit_once(
                &poly,
                closed,
                self.index,
                self.width,
                self.stride,
                self.min_turn,
                self.disc_radius(),
            )?;
            (poly, apex) = next.into_iter().unzip();
            self.width = fit_sigma;
        }
        self.is_polygon(curve, &poly, &apex, closed, sigma)
            .then_some(poly)
    }

    /// Whether the polygon `poly` (`apex[k]`: vertex `k` is where two pieces' lines meet, not
    /// a bevel's or an open end's) is what the points along `curve` show:
    /// - every joint is an apex (a bevel is a joint the split could not resolve), and a
    ///   closed polygon has three;
    /// - all but one in [`MAX_FAILED_PER`] apexes turn by at least the corner angle and are
    ///   corners of the points by [`pieces::corner_evidence`] (better than a smooth cubic, and
    ///   no fillet much better), the passing ones by [`PIECE_CORNER_EVIDENCE`] each on average
    ///   and by [`PIECE_CORNER_EFFECT`] per point;
    /// - the apexes lie on the points ([`APEX_SUPPORT`]);
    /// - the polygon fits the points within [`MAX_RESIDUAL_RATIO`] of the curve's squared
    ///   residuals (each capped at [`CAP_SIGMAS`] noise widths `sigma`);
    /// - and it fits them better than its smooth rival ([`smooth_rival`], as many
    ///   parameters) by [`RIVAL_Z`] standard errors of the per-point difference, both in
    ///   capped squared distance and in the mixture's log-likelihood ([`mixture_z`]).
    fn is_polygon(
        &self,
        curve: &[Point],
        poly: &[Point],
        apex: &[bool],
        closed: bool,
        sigma: f64,
    ) -> bool {
        let n = poly.len();
        let apexes = apex.iter().filter(|&&a| a).count();
        let joints = if closed { n } else { n.saturating_sub(2) };
        if (closed && apexes < 3) || apexes < joints {
            return false;
        }
        let corners: Vec<(Point, Point, Point)> = (0..n)
            .filter(|&k| apex[k])
            .map(|k| (poly[(k + n - 1) % n], poly[k], poly[(k + 1) % n]))
            .collect();
        // The points near the apexes and near the middles of their sides (cheap: first).
        let rho = self.disc_radius();
        let count = |q: Point| self.index.moments_near(q, rho).count;
        let at_apex: usize = corners.iter().map(|c| 2 * count(c.1)).sum();
        let at_sides: usize = corners
            .iter()
            .map(|c| count(c.0.mid(c.1)) + count(c.1.mid(c.2)))
            .sum();
        if (at_apex as f64) < APEX_SUPPORT * at_sides as f64 {
            return false;
        }
        // Apexes failing their corner test (the test stops once too many have); the evidence
        // against a smooth bend and the points compared, summed over the others.
        let (mut failed, mut against, mut points) = (0usize, 0.0, 0usize);
        // The least turning apexes first: those fail most often, and the first turn test is
        // free (the corner evidence is the dear part of this stage).
        let turn = |c: &(Point, Point, Point)| {
            (c.1 - c.0)
                .normalized()
                .zip((c.2 - c.1).normalized())
                .map_or(1.0, |(u, v)| u.dot(v))
        };
        let mut corners = corners;
        corners.sort_by(|p, q| turn(q).total_cmp(&turn(p)));
        for &(a, x, b) in &corners {
            match self.corner_at(a, x, b) {
                Some(e) => {
                    against += e.against_smooth;
                    points += e.points;
                }
                None => failed += 1,
            }
            if failed * MAX_FAILED_PER > apexes {
                return false;
            }
        }
        let passed = apexes - failed;
        if against <= PIECE_CORNER_EVIDENCE * passed as f64
            || against <= PIECE_CORNER_EFFECT * points as f64
        {
            return false;
        }
        let cap = CAP_SIGMAS * sigma;
        let cap2 = cap * cap;
        let Some(rival) = smooth_rival(poly, closed, self.index, cap, self.stride) else {
            return false;
        };
        // The capped squared residuals of the curve and the polygon, and the points near the
        // polygon or its rival.
        let (mut sums, mut near_either) = ([0.0; 2], Vec::new());
        // Per point, minus the capped squared distance (a Gaussian log-likelihood up to scale).
        let (mut fit_poly, mut fit_rival) = (Vec::new(), Vec::new());
        for_each_near(
            &[curve, poly, &rival],
            closed,
            self.index,
            cap,
            self.stride,
            |q, near| {
                for (s, n) in sums.iter_mut().zip(near) {
                    *s += n.0.min(cap2);
                }
                fit_poly.push(-near[1].0.min(cap2));
                fit_rival.push(-near[2].0.min(cap2));
                if near[1].0 < cap2 || near[2].0 < cap2 {
                    near_either.push(q);
                }
            },
        );
        sums[1] <= MAX_RESIDUAL_RATIO * sums[0]
            && vuong(&fit_poly, &fit_rival).is_some_and(|z| z >= RIVAL_Z)
            && mixture_z(&near_either, poly, &rival, closed, sigma).is_some_and(|z| z >= RIVAL_Z)
    }

    /// The evidence for a corner at `x` between the sides from `a` and to `b`, when it turns
    /// by the corner angle, beats a smooth bend and is no fillet.
    fn corner_at(&self, a: Point, x: Point, b: Point) -> Option<pieces::Evidence> {
        let (dir_a, dir_b) = ((x - a).normalized()?, (b - x).normalized()?);
        let turn = dir_a.dot(dir_b).clamp(-1.0, 1.0).acos();
        if turn < self.min_turn {
            return None;
        }
        let corner = pieces::PieceCorner {
            vertex: 0,
            apex: x,
            arm_a: a.mid(x),
            arm_b: x.mid(b),
            turn,
            dir_a,
            dir_b,
            from: 0,
            to: 0,
        };
        let reach = EVIDENCE_REACH * a.dist(x).min(x.dist(b));
        let band = CAP_SIGMAS * self.width;
        let e = pieces::corner_evidence(
            self.index,
            &corner,
            reach,
            band,
            self.width,
            self.stride,
            |_, _| true,
        )?;
        (e.against_smooth > 0.0 && e.for_rounding.is_some_and(|r| r < PIECE_CORNER_EVIDENCE))
            .then_some(e)
    }
}

/// The discs of one noise width at the apexes must hold this fraction of the points of those
/// at their sides' middles, summed over the apexes: an apex on the points holds about as many
/// (0.85–1.2 on the polygons of the shared and synthetic rectangles, stars and gears, though
/// 10–30 % of the apexes alone fell below 0.7), the triangle wave a 2 %-noise sine's crests
/// admit sticks out of them (0.54). The bound of Stage 10b's per-corner test.
pub const APEX_SUPPORT: f64 = 0.7;

/// At most one apex in this many may fail its corner test (a 0.5 %-noise synthetic gear's
/// polygon: 1–2 of 48 with evidence 0–3 at 57–81° turns, its other corners 10–30; the smooth
/// shapes' polygons fail a fifth to all of theirs).
pub const MAX_FAILED_PER: usize = 10;

/// The evidence for each polygon vertex is taken from the points within this fraction of its
/// shorter side (as Stage 10b does for corners between pieces).
const EVIDENCE_REACH: f64 = 0.8;

/// The polygon may fit the points this much worse than the curve it replaces (squared
/// residuals): the curve's local fits have far more parameters than three per side, and it
/// fits the noise closer (a 2 %-noise rectangle's polygon, the truth, had 0.6 % more).
pub const MAX_RESIDUAL_RATIO: f64 = 1.1;

/// One pass: the points within [`CAP_SIGMAS`] noise widths of `poly`, binned by where their
/// nearest point on it lies, split into straight pieces ([`pieces::split_bins`]), and the
/// polygon of the pieces' lines (see [`vertices_of`]), with the split's residual.
fn refit_once(
    poly: &[Point],
    closed: bool,
    index: &PointIndex,
    sigma: f64,
    stride: usize,
    min_turn: f64,
    support_radius: f64,
) -> Option<(Vec<(Point, bool)>, f64)> {
    let cum = arc_lengths(poly, closed);
    let total = *cum.last()?;
    let band = CAP_SIGMAS * sigma;
    // Bins of half a band of arc, as `pieces::fit` takes them, at most `pieces::MAX_BINS`.
    let bin_len = (0.5 * band).max(total / pieces::MAX_BINS as f64);
    let count = ((total / bin_len).ceil() as usize).max(1);
    let edges: Vec<f64> = (0..=count)
        .map(|i| total * i as f64 / count as f64)
        .collect();
    let bins = edges.len() - 1;
    if bins < 4 {
        return None;
    }
    let origin = poly[0];
    let mut binned = vec![Moments::default(); bins];
    let band2 = band * band;
    for_each_near(&[poly], closed, index, band, stride, |q, near| {
        let (d2, s) = near[0];
        if d2 < band2 {
            let b = edges
                .partition_point(|&e| e <= s)
                .saturating_sub(1)
                .min(bins - 1);
            binned[b].add(q - origin);
        }
    });
    let lengths: Vec<f64> = edges.windows(2).map(|w| w[1] - w[0]).collect();
    let (mut runs, fit_sigma) = pieces::split_bins(&binned, &lengths, closed, sigma)?;
    let line_of = |members: &[usize]| -> Option<Line> {
        let m = pieces::sum(&binned, members);
        let (c, normal, _) = m.line()?;
        let (b0, b1) = (members[0], members[members.len() - 1]);
        let start = point_at_arc(poly, closed, &cum, edges[b0]);
        let end = point_at_arc(poly, closed, &cum, edges[b1 + 1]);
        let dir = normal.perp();
        let dir = if dir.dot(end - start) >= 0.0 {
            dir
        } else {
            -dir
        };
        Some(Line {
            centroid: origin + c,
            dir,
            start,
            end,
            count: m.count,
        })
    };
    let mut lines: Vec<Line> = runs.iter().map(|r| line_of(r)).collect::<Option<_>>()?;
    // Consecutive pieces turning by less than the corner angle are one side: the split
    // followed the noise (a short-sided octagon with 2 % noise got a ninth side turning by a
    // few degrees). Merged the least-turning pair first, until none is left.
    loop {
        let m = lines.len();
        let pairs = if closed && m >= 4 {
            m
        } else {
            m.saturating_sub(1)
        };
        let flattest = (0..pairs)
            .map(|i| (i, lines[i].dir.dot(lines[(i + 1) % m].dir)))
            .filter(|&(_, cos)| cos > min_turn.cos())
            .max_by(|a, b| a.1.total_cmp(&b.1));
        let Some((i, _)) = flattest else {
            break;
        };
        let j = (i + 1) % m;
        let mut merged = runs[i].clone();
        merged.extend_from_slice(&runs[j]);
        lines[i] = line_of(&merged)?;
        runs[i] = merged;
        lines.remove(j);
        runs.remove(j);
    }
    // A piece far smaller than both neighbours is where the curve cut a corner (see
    // `pieces::corners`): the corner lies between the neighbours.
    let m = lines.len();
    let cut: Vec<bool> = (0..m)
        .map(|i| {
            let (prev, next) = if closed && m >= 4 {
                ((i + m - 1) % m, (i + 1) % m)
            } else if i > 0 && i + 1 < m {
                (i - 1, i + 1)
            } else {
                return false;
            };
            let (a, b) = (&lines[prev], &lines[next]);
            let smaller = pieces::CUT_PIECE_RATIO * a.count.min(b.count) as f64;
            let turn = a.dir.dot(b.dir).clamp(-1.0, 1.0).acos();
            (lines[i].count as f64) < smaller && turn <= pieces::CUT_MAX_TURN_DEG.to_radians()
        })
        .collect();
    let mut kept = cut.iter().map(|c| !c);
    lines.retain(|_| kept.next().unwrap_or(true));
    // A side between two apexes shorter than a piece may be is a cut corner too (its piece
    // spans enough arc of the curve before, but its line meets its neighbours' close
    // together): the shortest goes first, until none is left. Only where its neighbours'
    // lines meet on the points, though: a short side whose neighbours meet in a spike outside
    // them (a gear tooth's tip, about 4 noise widths long at 1 % noise, between flanks
    // converging by 20°) is a side.
    let min_side = pieces::MIN_PIECE_SIGMAS * sigma;
    let support = |q: Point| index.moments_near(q, support_radius).count as f64;
    loop {
        let m = lines.len();
        if m < if closed { 4 } else { 3 } {
            break;
        }
        let inner = if closed { 0..m } else { 1..m - 1 };
        let shortest = inner
            .filter_map(|i| {
                let (prev, next) = (&lines[(i + m - 1) % m], &lines[(i + 1) % m]);
                let (a, b) = (prev.meet(&lines[i])?, lines[i].meet(next)?);
                let len = a.dist(b);
                if len >= min_side {
                    return None;
                }
                let apex = prev.meet(next)?;
                (support(apex) >= APEX_SUPPORT * support(a.mid(b))).then_some((i, len))
            })
            .min_by(|a, b| a.1.total_cmp(&b.1));
        let Some((i, _)) = shortest else {
            break;
        };
        lines.remove(i);
    }
    let verts = vertices_of(&lines, closed, poly[0], poly[poly.len() - 1], sigma)?;
    Some((verts, fit_sigma))
}

/// The polygon must fit the points better than its smooth rival by this many standard errors
/// of the difference, in capped squared distance and in the mixture's log-likelihood
/// (paired tests of the two fits per point, Vuong's test of non-nested models with as many
/// parameters each, at 5 % two-sided).
pub const RIVAL_Z: f64 = 1.96;

/// Vuong's statistic ([`vuong`], Stage 14's) of the polygon `poly` against its smooth `rival`
/// on `points` by Stage 13's mixture likelihood (points uniform along the curve, blurred by Gaussian noise, and a
/// uniform background over the points' bounding box; width and background fitted to their
/// maximum for each curve, from `sigma`): the sum of the points' log-likelihood differences
/// over its standard error. Squared distances alone lean outward at a crest of a radius of
/// a few noise widths (the points' mean distance from its centre exceeds the radius), so an
/// apex outside the crest wins on them; the mixture convolves the curve with the noise. `None`
/// where a fit fails.
fn mixture_z(
    points: &[Point],
    poly: &[Point],
    rival: &[Point],
    closed: bool,
    sigma: f64,
) -> Option<f64> {
    let b = BBox::of(points)?;
    let area = b.width() * b.height();
    let loglik = |v: &[Point]| {
        let line = [Polyline {
            closed,
            points: v.to_vec(),
        }];
        ring::mixture_loglik_pointwise(points, &line, sigma, area).map(|(_, values)| values)
    };
    vuong(&loglik(poly)?, &loglik(rival)?)
}

/// Spans of the smooth rival sampled this many times each for the distances to it.
const RIVAL_SAMPLES: usize = 8;

/// Fits of the smooth rival, each on the points' parameters found on the one before.
const RIVAL_PASSES: usize = 3;

/// The smooth curve a polygon of `poly.len()` vertices must fit the points better than: a
/// cubic B-spline of as many control points (as many parameters; at least the 4 a cubic
/// needs, 3 when closed), clamped at an open curve's ends, periodic on a closed one, its knots
/// uniform in arc length along `poly`, fitted by least squares to the points within `reach`
/// of `poly` (their parameters first where their nearest points lie on `poly`, then on the
/// spline, [`RIVAL_PASSES`] fits in all). A tiny bending penalty keeps spans without points
/// defined. Returned sampled [`RIVAL_SAMPLES`] times per span; `None` where there are fewer
/// points than control points (the polygon is then refused: too few points to show it). The
/// least squares are written here (the basis by the Cox–de Boor recursion); no crate in use
/// fits splines to points.
fn smooth_rival(
    poly: &[Point],
    closed: bool,
    index: &PointIndex,
    reach: f64,
    stride: usize,
) -> Option<Vec<Point>> {
    let m = if closed {
        poly.len().max(3)
    } else {
        poly.len().max(4)
    };
    let spline = Spline { m, closed };
    let total = *arc_lengths(poly, closed).last()?;
    if !(total > 0.0) {
        return None;
    }
    let mut params: Vec<(Point, f64)> = Vec::new();
    for_each_near(&[poly], closed, index, reach, stride, |q, near| {
        params.push((q, near[0].1 / total));
    });
    let mut samples = Vec::new();
    for pass in 0..RIVAL_PASSES {
        if pass > 0 {
            // The parameters re-found on the sampled spline: arc lengths along it mapped back
            // to the spline's parameter, linearly between samples.
            let cum = arc_lengths(&samples, false);
            let ts: Vec<f64> = (0..samples.len())
                .map(|j| j as f64 / (samples.len() - 1) as f64)
                .collect();
            params.clear();
            for_each_near(&[&samples], false, index, reach, stride, |q, near| {
                let s = near[0].1;
                let j = cum.partition_point(|&c| c <= s).clamp(1, cum.len() - 1);
                let (c0, c1) = (cum[j - 1], cum[j]);
                let f = if c1 > c0 { (s - c0) / (c1 - c0) } else { 0.0 };
                params.push((q, ts[j - 1] + f * (ts[j] - ts[j - 1])));
            });
        }
        let ctrl = spline.fit(&params)?;
        let count = RIVAL_SAMPLES * spline.spans();
        // Sampled as an open polyline (a closed one's last sample is its first).
        samples = (0..=count)
            .map(|j| spline.at(&ctrl, j as f64 / count as f64))
            .collect();
    }
    if closed {
        samples.pop();
    }
    Some(samples)
}

/// A uniform cubic B-spline of `m` control points over the parameter range [0, 1]: periodic
/// when `closed`, else clamped (its ends at the first and last control points).
struct Spline {
    m: usize,
    closed: bool,
}

impl Spline {
    /// Spans between knots.
    fn spans(&self) -> usize {
        if self.closed {
            self.m
        } else {
            self.m - 3
        }
    }

    /// The control points the curve at `t` depends on and their weights.
    fn basis(&self, t: f64) -> ([usize; 4], [f64; 4]) {
        let spans = self.spans();
        let x = t.clamp(0.0, 1.0) * spans as f64;
        let span = (x.floor() as usize).min(spans - 1);
        let u = x - span as f64;
        if self.closed {
            let v = 1.0 - u;
            let w = [
                v * v * v / 6.0,
                (3.0 * u * u * u - 6.0 * u * u + 4.0) / 6.0,
                (-3.0 * u * u * u + 3.0 * u * u + 3.0 * u + 1.0) / 6.0,
                u * u * u / 6.0,
            ];
            let i = |k: usize| (span + k) % self.m;
            return ([i(0), i(1), i(2), i(3)], w);
        }
        // Cox–de Boor on the clamped knots 0,0,0,0, 1, 2, …, spans−1, spans,spans,spans,spans
        // (in units of a span), for the span [span, span + 1).
        let knot = |j: isize| (j - 3).clamp(0, spans as isize) as f64;
        let k = span as isize + 3; // the knot index starting the span
        let mut n = [1.0, 0.0, 0.0, 0.0];
        let (mut left, mut right) = ([0.0; 4], [0.0; 4]);
        for j in 1..4 {
            left[j] = x - knot(k + 1 - j as isize);
            right[j] = knot(k + j as isize) - x;
            let mut saved = 0.0;
            for r in 0..j {
                let denom = right[r + 1] + left[j - r];
                let temp = if denom > 0.0 { n[r] / denom } else { 0.0 };
                n[r] = saved + right[r + 1] * temp;
                saved = left[j - r] * temp;
            }
            n[j] = saved;
        }
        ([span, span + 1, span + 2, span + 3], n)
    }

    /// The curve of control points `ctrl` at `t`.
    fn at(&self, ctrl: &[Point], t: f64) -> Point {
        let (idx, w) = self.basis(t);
        idx.iter()
            .zip(w)
            .fold(Point::new(0.0, 0.0), |acc, (&i, w)| acc + ctrl[i] * w)
    }

    /// The control points fitting the points at their parameters by least squares, with a
    /// bending penalty (control points' second differences) of a millionth of the points
    /// per control point.
    fn fit(&self, params: &[(Point, f64)]) -> Option<Vec<Point>> {
        let m = self.m;
        if params.len() < m {
            return None;
        }
        let mut a = vec![0.0; m * m];
        let mut b = vec![Point::new(0.0, 0.0); m];
        for &(q, t) in params {
            let (idx, w) = self.basis(t);
            for (&i, &wi) in idx.iter().zip(&w) {
                b[i] += q * wi;
                for (&j, &wj) in idx.iter().zip(&w) {
                    a[i * m + j] += wi * wj;
                }
            }
        }
        let lambda = 1e-6 * params.len() as f64 / m as f64;
        let triples = if self.closed { m } else { m - 2 };
        for k in 0..triples {
            let idx = [k, (k + 1) % m, (k + 2) % m];
            let w = [1.0, -2.0, 1.0];
            for (&i, &wi) in idx.iter().zip(&w) {
                for (&j, &wj) in idx.iter().zip(&w) {
                    a[i * m + j] += lambda * wi * wj;
                }
            }
        }
        for i in 0..m {
            a[i * m + i] += 1e-12 * params.len() as f64;
        }
        ring::cholesky_solve(&mut a, m, &mut b)?;
        Some(b)
    }
}

/// A straight piece: its total-least-squares line and where along the curve it starts and
/// ends.
struct Line {
    centroid: Point,
    dir: Point,
    start: Point,
    end: Point,
    count: usize,
}

impl Line {
    /// Where the lines of `self` and `b` meet, unless they are parallel to rounding.
    fn meet(&self, b: &Line) -> Option<Point> {
        line_intersection(self.centroid, self.dir, b.centroid, b.dir)
    }

    /// The foot of `q` on the line.
    fn foot(&self, q: Point) -> Point {
        self.centroid + self.dir * (q - self.centroid).dot(self.dir)
    }
}

/// The polygon of consecutive `lines`: their intersections, or both pieces' ends where two
/// lines meet farther than [`APEX_REACH_SIGMAS`] noise widths from where the pieces end. An
/// open curve starts and ends at the feet of its ends `first` and `last` on its end lines.
fn vertices_of(
    lines: &[Line],
    closed: bool,
    first: Point,
    last: Point,
    sigma: f64,
) -> Option<Vec<(Point, bool)>> {
    let m = lines.len();
    if m < if closed { 3 } else { 1 } {
        return None;
    }
    let reach = APEX_REACH_SIGMAS * sigma;
    let mut out = Vec::with_capacity(m + 2);
    if !closed {
        out.push((lines[0].foot(first), false));
    }
    let joints: Vec<(usize, usize)> = if closed {
        (0..m).map(|j| ((j + m - 1) % m, j)).collect()
    } else {
        (1..m).map(|j| (j - 1, j)).collect()
    };
    for (i, j) in joints {
        let (a, b) = (&lines[i], &lines[j]);
        match a.meet(b) {
            Some(x) if x.dist(a.end.mid(b.start)) <= reach => out.push((x, true)),
            _ => {
                out.push((a.foot(a.end), false));
                out.push((b.foot(b.start), false));
            }
        }
    }
    if !closed {
        out.push((lines[m - 1].foot(last), false));
    }
    out.dedup_by(|a, b| a.0.dist2(b.0) == 0.0);
    (out.len() >= if closed { 3 } else { 2 }).then_some(out)
}

/// The vertices of `curve` kept greedily at least `gap` apart (an open curve's last one
/// always).
fn decimate(curve: &[Point], closed: bool, gap: f64) -> Vec<Point> {
    let mut out: Vec<Point> = Vec::with_capacity(curve.len());
    for (k, &q) in curve.iter().enumerate() {
        let last = !closed && k + 1 == curve.len();
        match out.last() {
            Some(&p) if p.dist(q) < gap && !last => {}
            _ => out.push(q),
        }
    }
    if out.len() < if closed { 3 } else { 2 } {
        return curve.to_vec();
    }
    out
}

/// `poly` resampled at most `step` apart (its vertices kept), with each new vertex's arc
/// length along `poly`.
fn resample(poly: &[Point], closed: bool, step: f64) -> Vec<(Point, f64)> {
    let n = poly.len();
    let edges = if closed { n } else { n.saturating_sub(1) };
    let mut out = Vec::with_capacity(n);
    let mut s = 0.0;
    for k in 0..edges {
        let (a, b) = (poly[k], poly[(k + 1) % n]);
        let len = a.dist(b);
        let parts = (len / step).ceil().max(1.0) as usize;
        for i in 0..parts {
            let f = i as f64 / parts as f64;
            out.push((a + (b - a) * f, s + len * f));
        }
        s += len;
    }
    if !closed || n == 1 {
        out.push((poly[n - 1], s));
    }
    out
}

/// Calls `f(q, near)` once for every indexed point `q` (every `stride`-th of each cell) that
/// lies within `reach` of one of `lines` (all open or all closed), where `near[i]` is the
/// squared distance from `q` to `lines[i]` and the arc length of the nearest point on it
/// (`(∞, 0)` where `q` is farther than `reach` from that line; distances beyond `reach` may
/// be overestimates). Points are visited once each, cell by cell in the index's order.
fn for_each_near(
    lines: &[&[Point]],
    closed: bool,
    index: &PointIndex,
    reach: f64,
    stride: usize,
    mut f: impl FnMut(Point, &[(f64, f64)]),
) {
    // Each line resampled at `step` = reach/2 and cut into chunks of consecutive edges whose
    // first vertices span at most `step` of arc (so a chunk spans at most 2·step): a point
    // within `reach` of an edge lies within `reach + 2·step` of its chunk's first vertex,
    // whose disc visits the point's cell and lists the chunk's edges, the nearest among them.
    // (A disc per vertex cost 38 ms on the first pass over a 1M-point glyph's dense curves.)
    let step = 0.5 * reach;
    let dense: Vec<Vec<(Point, f64)>> = lines.iter().map(|l| resample(l, closed, step)).collect();
    // The cells met, keyed by where their points start in the index (so in its order), each
    // with the edges (by start vertex) of each line that can be nearest to its points.
    let mut cells: BTreeMap<usize, (&[Point], Vec<Vec<u32>>)> = BTreeMap::new();
    for (li, d) in dense.iter().enumerate() {
        let n = d.len();
        let edges = if closed { n } else { n.saturating_sub(1) };
        let mut k0 = 0;
        while k0 < edges {
            let mut k1 = k0;
            while k1 + 1 < edges && d[k1 + 1].1 - d[k0].1 <= step {
                k1 += 1;
            }
            index.for_each_cell_near(d[k0].0, reach + 2.0 * step, |cell| {
                let pts = cell.all_points();
                let entry = cells
                    .entry(pts.as_ptr() as usize)
                    .or_insert_with(|| (pts, vec![Vec::new(); lines.len()]));
                entry.1[li].extend(k0 as u32..=k1 as u32);
            });
            k0 = k1 + 1;
        }
    }
    let mut near = vec![(f64::INFINITY, 0.0); lines.len()];
    let reach2 = reach * reach;
    for (pts, lists) in cells.values_mut() {
        for l in lists.iter_mut() {
            l.sort_unstable();
            l.dedup();
        }
        for &q in pts.iter().step_by(stride) {
            for (li, d) in dense.iter().enumerate() {
                let n = d.len();
                near[li] = (f64::INFINITY, 0.0);
                for &e in &lists[li] {
                    let (a, sa) = d[e as usize];
                    let b = d[(e as usize + 1) % n].0;
                    let ab = b - a;
                    let len2 = ab.dot(ab);
                    let t = if len2 > 0.0 {
                        ((q - a).dot(ab) / len2).clamp(0.0, 1.0)
                    } else {
                        0.0
                    };
                    let d2 = q.dist2(a + ab * t);
                    if d2 < near[li].0 {
                        near[li] = (d2, sa + t * len2.sqrt());
                    }
                }
            }
            if near.iter().any(|n| n.0 < reach2) {
                f(q, &near);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_util::{gauss, indexed, noisy_arc, noisy_polygon, sorted_bits, Lcg};

    /// Stage 10e with default parameters (corners of 25°) on `set` over the points `pts`.
    fn refit_points(pts: &[Point], set: &CurveSet, sigma: f64) -> (CurveSet, usize) {
        let (g, c) = indexed(pts);
        let index = PointIndex::new(pts, &g, &c);
        refit(
            set,
            &index,
            g.h,
            Some(sigma),
            &PolygonParams::default(),
            25.0,
        )
    }

    /// One closed curve through `pos`.
    fn closed_set(pos: Vec<Point>) -> CurveSet {
        let n = pos.len() as u32;
        CurveSet {
            vertices: pos,
            curves: vec![CurveRef {
                segment: 0,
                verts: (0..n).collect(),
                closed: true,
            }],
        }
    }

    /// A superellipse |x|⁴ + |y|⁴ = 1 of half-size `r` about (0.5, 0.5) in `n` vertices:
    /// straight-ish sides, corners rounded as the earlier stages leave them.
    fn rounded_square(r: f64, n: usize) -> Vec<Point> {
        (0..n)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / n as f64;
                let (x, y) = (t.cos(), t.sin());
                let s = (x.abs().powi(4) + y.abs().powi(4)).powf(-0.25);
                Point::new(0.5 + r * s * x, 0.5 + r * s * y)
            })
            .collect()
    }

    /// A regular `m`-gon of circumradius `r` about (0.5, 0.5).
    fn regular(m: usize, r: f64) -> Vec<Point> {
        (0..m)
            .map(|k| {
                let t = std::f64::consts::TAU * (k as f64 + 0.5) / m as f64;
                Point::new(0.5 + r * t.cos(), 0.5 + r * t.sin())
            })
            .collect()
    }

    /// The circle of radius `r` about (0.5, 0.5) in `n` vertices.
    fn circle(r: f64, n: usize) -> Vec<Point> {
        regular(n, r)
    }

    /// `out` holds one curve, a polygon of as many vertices as `corners`, each within `tol`
    /// of one.
    fn assert_polygon(out: &CurveSet, corners: &[Point], tol: f64) {
        let poly: Vec<Point> = out.curves[0]
            .verts
            .iter()
            .map(|&v| out.vertices[v as usize])
            .collect();
        assert_eq!(poly.len(), corners.len(), "{poly:?}");
        for &q in &poly {
            let d = nearest(corners, q);
            assert!(d < tol, "vertex {q:?} is {d} from a corner");
        }
    }

    /// Distance from `q` to the nearest of `corners`.
    fn nearest(corners: &[Point], q: Point) -> f64 {
        corners
            .iter()
            .map(|&c| c.dist(q))
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn a_rounded_square_becomes_the_square_of_its_points() {
        let sigma = 0.01;
        let sq = regular(4, 0.2 * 2f64.sqrt());
        let pts = noisy_polygon(&sq, 4000, sigma, 7);
        let set = closed_set(rounded_square(0.2, 160));
        let (out, count) = refit_points(&pts, &set, sigma);
        out.validate("polygon").unwrap();
        assert_eq!(count, 1);
        assert_polygon(&out, &sq, 0.004);
        // The rounded curve missed the corners by about 0.03.
        let before = sq
            .iter()
            .map(|&c| {
                set.vertices
                    .iter()
                    .map(|&v| v.dist(c))
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(0.0, f64::max);
        assert!(before > 0.02, "{before}");
    }

    #[test]
    fn an_octagon_keeps_all_its_corners() {
        // Sides of 0.23, 23 noise widths, turning by 45°.
        let sigma = 0.01;
        let oct = regular(8, 0.3);
        let pts = noisy_polygon(&oct, 6000, sigma, 3);
        // The curve Stage 10b leaves: the circle through the sides' middles and corners' mean.
        let r = 0.5 * (0.3 + 0.3 * (std::f64::consts::PI / 8.0).cos());
        let (out, count) = refit_points(&pts, &closed_set(circle(r, 200)), sigma);
        assert_eq!(count, 1);
        assert_polygon(&out, &oct, 0.006);
    }

    #[test]
    fn a_noisy_circle_stays_a_curve() {
        for (sigma, seed) in [(0.005, 1), (0.01, 2), (0.02, 3)] {
            let centre = Point::new(0.5, 0.5);
            let pts = noisy_arc(centre, 0.3, std::f64::consts::TAU, 4000, sigma, seed);
            let set = closed_set(circle(0.3, 200));
            let (out, count) = refit_points(&pts, &set, sigma);
            assert_eq!(count, 0, "noise {sigma}");
            assert_eq!(out, set);
        }
    }

    /// `n` samples of the sine y = 0.5 + 0.12·sin(4πx), x in [0, 1] (two periods, crests of
    /// radius 0.053), evenly spaced in x, with isotropic noise `sigma`.
    fn noisy_sine(n: usize, sigma: f64, seed: u64) -> Vec<Point> {
        let mut lcg = Lcg(seed);
        (0..n)
            .map(|i| {
                let x = i as f64 / (n - 1) as f64;
                let y = 0.5 + 0.12 * (4.0 * std::f64::consts::PI * x).sin();
                Point::new(x + gauss(&mut lcg, sigma), y + gauss(&mut lcg, sigma))
            })
            .collect()
    }

    #[test]
    fn a_noisy_sine_stays_a_curve() {
        // At 2 % noise the crests' radius is 2.6 noise widths, and polygons of 8 sides pass
        // the corner and support tests and fit the points slightly better than the truth
        // (the shared 2 %-noise sine did: 0.0330); their smooth rival ties them.
        let sigma = 0.0206;
        let sine: Vec<Point> = (0..=200)
            .map(|k| {
                let x = k as f64 / 200.0;
                Point::new(x, 0.5 + 0.12 * (4.0 * std::f64::consts::PI * x).sin())
            })
            .collect();
        let set = CurveSet {
            vertices: sine,
            curves: vec![CurveRef {
                segment: 0,
                verts: (0..=200).collect(),
                closed: false,
            }],
        };
        for seed in 1..=12 {
            let pts = noisy_sine(2000, sigma, seed);
            let (out, count) = refit_points(&pts, &set, sigma);
            assert_eq!(count, 0, "seed {seed}");
            assert_eq!(out, set);
        }
    }

    #[test]
    fn the_smooth_rival_follows_a_smooth_curve() {
        // Nearly noise-free points of a sine and of a circle: the rival of an 8-sided polygon
        // around them lies on them. On the sine, 9 control points make 3 spans a period, and
        // a cubic's best fit over a third of a period misses a sine by about 5 % of its
        // amplitude (0.006 here, a third of the 2 %-noise sine's noise width).
        let sigma = 0.001;
        let pts = noisy_sine(4000, sigma, 1);
        let poly: Vec<Point> = (0..=8)
            .map(|k| {
                let x = k as f64 / 8.0;
                Point::new(x, 0.5 + 0.12 * (4.0 * std::f64::consts::PI * x).sin())
            })
            .collect();
        let (g, c) = indexed(&pts);
        let index = PointIndex::new(&pts, &g, &c);
        let rival = smooth_rival(&poly, false, &index, 0.1, 1).unwrap();
        let sine_at = |q: Point| 0.5 + 0.12 * (4.0 * std::f64::consts::PI * q.x).sin();
        let worst = rival
            .iter()
            .map(|&q| (q.y - sine_at(q)).abs())
            .fold(0.0, f64::max);
        assert!(worst < 0.008, "{worst}");
        assert!(rival[0].x < 0.01 && rival[rival.len() - 1].x > 0.99);
        let centre = Point::new(0.5, 0.5);
        let pts = noisy_arc(centre, 0.3, std::f64::consts::TAU, 4000, sigma, 2);
        let (g, c) = indexed(&pts);
        let index = PointIndex::new(&pts, &g, &c);
        let rival = smooth_rival(&regular(8, 0.3), true, &index, 0.1, 1).unwrap();
        let worst = rival
            .iter()
            .map(|&q| (q.dist(centre) - 0.3).abs())
            .fold(0.0, f64::max);
        assert!(worst < 0.003, "{worst}");
    }

    #[test]
    fn spline_weights_sum_to_one() {
        for (m, closed) in [(4, false), (9, false), (3, true), (8, true)] {
            let s = Spline { m, closed };
            for k in 0..=50 {
                let (idx, w) = s.basis(k as f64 / 50.0);
                assert!(
                    (w.iter().sum::<f64>() - 1.0).abs() < 1e-12,
                    "{m} {closed} {k}"
                );
                assert!(w.iter().all(|&w| w >= -1e-15) && idx.iter().all(|&i| i < m));
            }
            if !closed {
                let ctrl: Vec<Point> = (0..m).map(|i| Point::new(i as f64, 0.0)).collect();
                assert_eq!(s.at(&ctrl, 0.0), ctrl[0]);
                assert!(s.at(&ctrl, 1.0).dist(ctrl[m - 1]) < 1e-12);
            }
        }
    }

    #[test]
    fn curves_meeting_at_a_junction_and_switched_off_runs_are_left_alone() {
        let sigma = 0.01;
        let sq = regular(4, 0.2 * 2f64.sqrt());
        let pts = noisy_polygon(&sq, 4000, sigma, 7);
        let (g, c) = indexed(&pts);
        let index = PointIndex::new(&pts, &g, &c);
        let mut set = closed_set(rounded_square(0.2, 160));
        let p = PolygonParams::default();
        let off = PolygonParams {
            enabled: false,
            ..p.clone()
        };
        assert_eq!(
            refit(&set, &index, g.h, Some(sigma), &off, 25.0),
            (set.clone(), 0)
        );
        assert_eq!(refit(&set, &index, g.h, None, &p, 25.0), (set.clone(), 0));
        // A tail from vertex 0 makes it a junction.
        set.vertices.push(Point::new(0.9, 0.5));
        set.curves.push(CurveRef {
            segment: 0,
            verts: vec![0, 160],
            closed: false,
        });
        assert_eq!(
            refit(&set, &index, g.h, Some(sigma), &p, 25.0),
            (set.clone(), 0)
        );
    }

    #[test]
    fn every_point_near_the_lines_is_visited_once_with_its_nearest_distance() {
        let mut lcg = Lcg(5);
        let pts: Vec<Point> = (0..3000)
            .map(|_| Point::new(lcg.next_f64(), lcg.next_f64()))
            .collect();
        let (g, c) = indexed(&pts);
        let index = PointIndex::new(&pts, &g, &c);
        let a = rounded_square(0.25, 37);
        let b = regular(5, 0.3);
        let reach = 0.04;
        let brute = |poly: &[Point], q: Point| {
            (0..poly.len())
                .map(|k| q.dist2_to_segment(poly[k], poly[(k + 1) % poly.len()]))
                .fold(f64::INFINITY, f64::min)
        };
        let mut seen = Vec::new();
        for_each_near(&[&a, &b], true, &index, reach, 1, |q, near| {
            for (poly, n) in [(&a, near[0]), (&b, near[1])] {
                let d2 = brute(poly, q);
                if d2 < reach * reach {
                    assert!((n.0 - d2).abs() < 1e-12, "{} vs {d2}", n.0);
                } else {
                    assert!(n.0 >= d2 - 1e-12);
                }
            }
            seen.push(q);
        });
        let expected: Vec<Point> = pts
            .iter()
            .copied()
            .filter(|&q| brute(&a, q).min(brute(&b, q)) < reach * reach)
            .collect();
        assert_eq!(seen.len(), expected.len());
        assert_eq!(sorted_bits(&seen), sorted_bits(&expected));
    }

    #[test]
    fn arc_positions_and_resampling_agree() {
        let sq = regular(4, 0.2 * 2f64.sqrt());
        let cum = arc_lengths(&sq, true);
        assert_eq!(cum.len(), 5);
        assert!((cum[4] - 1.6).abs() < 1e-12);
        let half = point_at_arc(&sq, true, &cum, 0.2);
        assert!(half.dist(sq[0].mid(sq[1])) < 1e-12);
        assert!(point_at_arc(&sq, true, &cum, 1.6 + 0.2).dist(half) < 1e-12);
        let dense = resample(&sq, true, 0.03);
        assert!(dense
            .windows(2)
            .all(|w| w[0].0.dist(w[1].0) <= 0.03 + 1e-12));
        for &(q, s) in &dense {
            assert!(point_at_arc(&sq, true, &cum, s).dist(q) < 1e-12);
        }
    }
}

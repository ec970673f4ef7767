//! Stage 10c — through the samples when they are clean (not in the paper; issue 4).
//!
//! Every earlier stage assumes noise: the band, the medial axis, the projections and the
//! filters average points, and each average costs a little accuracy that noise-free samples
//! never needed (a fraction of a cell on the shared noise-free cases, where an interpolating
//! tool scores near zero). When the samples lie on the curve, the best curve runs through them.
//!
//! **Clean test.** The *bend* of a sample is its distance from the chord of its two
//! neighbours along the curve, as a fraction of the chord ([`estimate::bend`]): about
//! `0.6 σ/s` for samples `s` apart with noise `σ`, `s·κ/4` on a clean curve of curvature `κ`,
//! a large fraction in a noisy band. The samples are clean when their median bend (measured
//! with the other estimates, [`estimate::Estimates::bend`]) is below [`CLEAN_RATIO`]
//! (`σ ≲ s/6`).
//!
//! **Among outliers.** Points within a quarter cell of a curve are taken whatever their own
//! bend (below), so background points there are taken too, each a spike of up to a quarter
//! cell. Where more than [`MAX_BACKGROUND_SHARE`] of the kept points are expected to be such
//! background (`λ · h/2 · L` of them, `λ` the background density of Stage 3, `L` the curves'
//! length), the stage does not run and the curves are fitted as noisy ones: the noise-free
//! glyph g with 6.4 times as many outliers as samples zigzagged along every curve (29 % of
//! the points expected background at its d = 36; its curves 3.7 times the truth's length,
//! 3045 vertices) and now follows the glyph (266 vertices; the Hausdorff distance, set by
//! the parts missing, 0.1615 → 0.1616). On a fine grid the quarter cell is narrow: a
//! noise-free ellipse with 4 times as many outliers is still interpolated at its d = 225.
//!
//! **Interpolation.** Each kept point within [`TOLERANCE_CELLS`] of a curve, and either clean
//! itself (its own bend below [`POINT_RATIO`]) or within a quarter cell of the curve (outliers
//! and points where two strokes meet have mixed neighbourhoods), is assigned to its nearest
//! curve and given the arc-length parameter of its projection. In parameter order, samples
//! that stick out of the chord of their neighbours (more than [`SPIKE_CELLS`] cells and
//! [`POINT_RATIO`] of the chord: a locally noisy stretch, which the test over the whole input
//! does not see) are dropped, a few passes. Each curve is then the polyline of its samples in
//! parameter order, with its own vertices kept where no sample lies within a cell of them and
//! at the ends of an open curve that meet other curves (junctions); a free end is the last
//! sample. A curve with fewer than 3 samples is kept as it was.
//!
//! **Order and corners.** Parameters from projections onto a curve that rounds a corner
//! interleave the samples of its two arms, so short runs whose reversal shortens the
//! polyline are reversed (`untangle`); and a corner that falls between two samples, where
//! both arms are straight to rounding and turn by at least 25°, gets the arms' intersection
//! as a vertex (`sharpen`). Measured on the shared noise-free cases: rectangle 0.00087 → 0,
//! hexnut 0.00082 → 0.00001, a CJK glyph 0.00100 → 0 of the diagonal (they now beat every
//! other tool; nothing else changed, every other case's curves within the same Hausdorff).
//!
//! Cost: nothing when the samples are not clean; otherwise a k-d tree over the kept points,
//! one nearest-curve query per kept point (a k-d tree over the curves resampled at a quarter
//! cell) and a k-NN query for those more than a quarter cell from the curve.

use rayon::prelude::*;

use crate::geom::kdtree::KdTree;
use crate::geom::{two_opt_shortens, Point};
use crate::stages::components::Components;
use crate::stages::estimate;
use crate::stages::grid::OccupancyGrid;
use crate::stages::projection::{CurveRef, CurveSet};

/// Neighbours per point in the per-point test.
const K: usize = estimate::BEND_NEIGHBOURS;
/// The samples are clean when the median bend is below this.
pub const CLEAN_RATIO: f64 = 0.1;
/// A point is clean itself with a bend below this.
pub const POINT_RATIO: f64 = 0.2;
/// Points farther than this many cells from every curve are not assigned.
pub const TOLERANCE_CELLS: f64 = 1.0;

/// What Stage 10c measured and did.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct InterpolationReport {
    /// Median bend of the samples ([`estimate::Estimates::bend`]).
    pub median_ratio: Option<f64>,
    /// `true` when the samples were found clean and the curves run through them.
    pub applied: bool,
    /// Points assigned to curves.
    pub points_used: usize,
    /// `true` when the samples were too few for the grid and the curves are their NN-crust
    /// (see [`sparse_fallback`]).
    #[serde(default)]
    pub crust: bool,
    /// Background points expected among the samples the curves would run through, as a
    /// fraction of the kept points near the curves, when that was too many to interpolate
    /// (over [`MAX_BACKGROUND_SHARE`]; see [`interpolate`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub background_share: Option<f64>,
}

/// Stage 10c does not run the curves through the samples where more than this share of the
/// points it would take are expected to be background: the outliers within a quarter cell of
/// a curve are taken whatever their own bend, and each one is a spike of up to a quarter
/// cell. One sample in 20 is a visible spike; a noise-free glyph with 6.4 times as many
/// outliers as samples (an expected 75 % of the taken points background) zigzagged along
/// every curve.
pub const MAX_BACKGROUND_SHARE: f64 = 0.05;

/// A sample farther than this many cells from the chord of its neighbours in curve order
/// (and farther than [`POINT_RATIO`] of the chord) is a spike and is dropped.
pub const SPIKE_CELLS: f64 = 0.1;
/// Passes of [`despike`].
const DESPIKE_PASSES: usize = 4;

/// Drops the samples (in curve order) that stick out of the chord of their neighbours: locally
/// noisy stretches, which the clean test over the whole input does not see.
///
/// Only samples off the curve (the `bool`: more than a quarter cell away) can be dropped: a
/// corner sample sticks out of its neighbours' chord too, but the restored corner runs
/// through it.
fn despike(pts: &mut Vec<(f64, Point, bool)>, closed: bool, h: f64) {
    for _ in 0..DESPIKE_PASSES {
        let n = pts.len();
        if n < 3 {
            return;
        }
        let keep: Vec<bool> = (0..n)
            .map(|k| {
                if !pts[k].2 {
                    return true;
                }
                let (prev, next) = if closed {
                    ((k + n - 1) % n, (k + 1) % n)
                } else if k == 0 || k + 1 == n {
                    return true;
                } else {
                    (k - 1, k + 1)
                };
                let (a, b, p) = (pts[prev].1, pts[next].1, pts[k].1);
                let chord = b - a;
                let len = chord.norm();
                let w = p - a;
                let dev = if len > 0.0 {
                    chord.cross(w).abs() / len
                } else {
                    w.norm()
                };
                !(dev > SPIKE_CELLS * h && dev > POINT_RATIO * len)
            })
            .collect();
        if keep.iter().all(|&k| k) {
            return;
        }
        let mut it = keep.iter();
        pts.retain(|_| *it.next().unwrap_or(&true));
    }
}

/// Longest run of samples [`untangle`] reverses.
const UNTANGLE_RUN: usize = 6;
/// Passes of [`untangle`] (each pass fixes every zigzag it finds; more are rarely needed).
const UNTANGLE_PASSES: usize = 4;

/// Reverses short runs of `items` (samples in parameter order) where that shortens the
/// polyline: a 2-opt move limited to runs of up to [`UNTANGLE_RUN`] samples, made on any
/// gain (clean samples only; Stage 10d, [`super::untangle`], makes the same move on every
/// curve, but only where two edges cross or touch).
///
/// Near a corner the parameters come from projections onto a curve that rounds the corner,
/// so samples on the two arms interleave: the polyline zigzagged back and forth across the
/// corner (a noise-free rectangle's corner was missed by 0.09 % of the diagonal, its samples
/// visited in the order 2, 1, 3, …). Along clean samples the right order is the shortest one
/// locally, and a run whose reversal shortens the polyline is out of order. Open curves keep
/// their first and last items; a closed curve is also untangled across its seam (rotated by
/// half).
fn untangle(items: &mut [(f64, Point)], closed: bool) {
    let n = items.len();
    if n < 4 {
        return;
    }
    let pass = |v: &mut [(f64, Point)]| {
        let mut changed = false;
        for k in 0..v.len().saturating_sub(3) {
            for m in 2..=UNTANGLE_RUN.min(v.len() - k - 2) {
                // Reverse v[k + 1 ..= k + m] when that shortens the polyline.
                let (a, b) = (v[k].1, v[k + 1].1);
                let (c, e) = (v[k + m].1, v[k + m + 1].1);
                if two_opt_shortens(a, b, c, e, 1e-12) {
                    v[k + 1..=k + m].reverse();
                    changed = true;
                }
            }
        }
        changed
    };
    for _ in 0..UNTANGLE_PASSES {
        let mut changed = pass(items);
        if closed {
            items.rotate_left(n / 2);
            changed |= pass(items);
            items.rotate_right(n / 2);
        }
        if !changed {
            break;
        }
    }
}

/// Smallest turn between the arm lines, degrees, for [`sharpen`] to restore a corner (the
/// corner stage's [`CornerParams::DEFAULT_MIN_ANGLE_DEG`](super::corners::CornerParams)).
const SHARPEN_MIN_TURN_DEG: f64 = 25.0;
/// Largest turn within an arm, as a fraction of the turn at the corner, for [`sharpen`].
const SHARPEN_ARM_TURN: f64 = 0.1;
/// [`sharpen`] restores a corner at most this many chord lengths from the chord's ends.
const SHARPEN_REACH: f64 = 1.5;
/// [`sharpen`] inserts no corner closer to the chord than this fraction of it (the arms'
/// lines of a staircase of pixel samples meet on the chord).
const SHARPEN_MIN_OFFSET: f64 = 0.01;
/// Largest distance of an arm's third sample from the line of its first two, as a fraction
/// of the corner's distance from the chord, for [`sharpen`]: noise-free arms are straight to
/// rounding (the shared noise-free rectangle, nut and glyph: at most 0.001), while a
/// sparsely sampled rounded tip of a scanned slice had arms off by 0.13 and 0.44 of the
/// correction (it was restored as a corner and the error grew from 0.0027 to 0.0032).
const SHARPEN_ARM_SCATTER: f64 = 0.05;

/// Restores the corners that fall between two samples: where the samples on both sides of a
/// chord lie on two straight arms that turn by at least [`SHARPEN_MIN_TURN_DEG`] (each arm's
/// own turn, over its three samples, at most [`SHARPEN_ARM_TURN`] of that, and its third
/// sample within [`SHARPEN_ARM_SCATTER`] of the correction from the line of the first two),
/// the arms' lines meet beyond the chord, and the meeting point is inserted between the
/// chord's samples.
///
/// The polyline through clean samples cuts every corner that no sample hits, by up to half
/// the sampling spacing: on a noise-free rectangle 0.07 % of the diagonal, the largest error
/// left (the corner stage had put the apex there, but interpolation keeps only samples
/// where there are samples). On a smooth curve the arms turn as much as the chord does, so
/// nothing is inserted.
fn sharpen(items: &mut Vec<(f64, Point)>, closed: bool) {
    let n = items.len();
    if n < 6 {
        return;
    }
    let min_turn = SHARPEN_MIN_TURN_DEG.to_radians();
    let turn = |u: Point, w: Point| u.cross(w).atan2(u.dot(w)).abs();
    let at = |k: isize| -> Option<Point> {
        if closed {
            Some(items[k.rem_euclid(n as isize) as usize].1)
        } else {
            (0..n as isize).contains(&k).then(|| items[k as usize].1)
        }
    };
    let mut insert: Vec<(usize, (f64, Point))> = Vec::new();
    let gaps = if closed { n } else { n - 1 };
    for (g, &(param, _)) in items.iter().enumerate().take(gaps) {
        // The chord from sample k − 1 = g to sample k = g + 1.
        let k = g as isize + 1;
        let (Some(p3), Some(p2), Some(a), Some(b), Some(q1), Some(q2)) =
            (at(k - 3), at(k - 2), at(k - 1), at(k), at(k + 1), at(k + 2))
        else {
            continue;
        };
        let (u, w) = (a - p2, q1 - b);
        let corner = turn(u, w);
        if corner < min_turn
            || turn(p2 - p3, u) > SHARPEN_ARM_TURN * corner
            || turn(w, q2 - q1) > SHARPEN_ARM_TURN * corner
        {
            continue;
        }
        // a + s·u = b − t·w, with s, t > 0: the lines meet ahead of both chord ends.
        let den = u.cross(w);
        if den.abs() < f64::EPSILON * u.norm() * w.norm() {
            continue;
        }
        let s = (b - a).cross(w) / den;
        let t = u.cross(b - a) / den;
        let x = a + u * s;
        let chord = a.dist(b);
        if !(s > 0.0 && t > 0.0)
            || x.dist(a) > SHARPEN_REACH * chord
            || x.dist(b) > SHARPEN_REACH * chord
        {
            continue;
        }
        // The arms must fix the corner far better than the correction it makes: their
        // samples' scatter about the lines, well under the corner's offset from the chord.
        let off_line = |p: Point, o: Point, dir: Point| (p - o).cross(dir).abs() / dir.norm();
        let offset = off_line(x, a, b - a);
        if offset <= SHARPEN_MIN_OFFSET * chord
            || off_line(p3, a, u).max(off_line(q2, b, w)) > SHARPEN_ARM_SCATTER * offset
        {
            continue;
        }
        insert.push((g + 1, (param, x)));
    }
    for (offset, (at, item)) in insert.into_iter().enumerate() {
        items.insert(at + offset, item);
    }
}

/// Inputs of at most this many points are checked by [`sparse_fallback`].
pub const CRUST_MAX_POINTS: usize = 1000;
/// ... and of at least this many: three or four points fit a triangle, a polyline or a
/// quadrilateral equally well, and are left without a curve.
pub const CRUST_MIN_POINTS: usize = 5;
/// [`sparse_fallback`] takes the crust when the grid's curves pass within a cell of less than
/// this fraction of the points.
pub const CRUST_MIN_COVERED: f64 = 0.75;
/// ... and the data hold fewer expected outliers than this fraction of the points.
pub const CRUST_MAX_OUTLIERS: f64 = 0.05;

/// The grid's curves `set`, or the NN-crust of all `points` ([`super::crust`]) when the grid
/// cannot represent them. Returns whether the crust was taken. It is, for
/// [`CRUST_MIN_POINTS`] to [`CRUST_MAX_POINTS`] points with hardly any outliers expected
/// (`expected_outliers` under [`CRUST_MAX_OUTLIERS`] of them), when
/// - the samples are sparse (median spacing at least
///   [`SPARSE_SPACING_CELLS`](super::projection::SPARSE_SPACING_CELLS) of the cell `h`, the
///   refit's notion of sparse), or the grid's curves pass within a cell of fewer than
///   [`CRUST_MIN_COVERED`] of the points, and
/// - the crust passes through all of them as curves (no sample with more than two edges; on
///   noisy or cluttered points some sample gets three).
///
/// The crust's corners that fall between two samples are restored as in the interpolated
/// polylines (`sharpen`).
///
/// A dozen samples of a curve leave the grid 4–6 cells per side and the band in pieces: a
/// noise-free 8-point square came out as a tiny loop with 5 of its 8 points discarded as
/// outliers; noise-free 10- and 12-point ellipses at 0.28–0.51 of the diagonal and 16- to
/// 30-point rectangles at 0.08–0.17. Now the ellipses are at their polygons' chord error
/// (0.022–0.035) and the rectangles of 16 points or more exact. On the shared cases the three
/// sparse ellipses take the crust with the same scores; nothing else takes it. Sparse noisy
/// ellipses (20–100 points, 0.5–2 % noise): 20 points at 1 % and 2 % noise 0.042 → 0.022 and
/// 0.077 → 0.043, 50 points at 0.5 % 0.0119 → 0.0126, the others unchanged. Sparse stars
/// are not helped: at their tips the crust gives a sample three edges.
pub fn sparse_fallback(
    set: &mut CurveSet,
    points: &[Point],
    h: f64,
    expected_outliers: f64,
    spacing: f64,
) -> bool {
    let n = points.len();
    if !(CRUST_MIN_POINTS..=CRUST_MAX_POINTS).contains(&n)
        || expected_outliers >= CRUST_MAX_OUTLIERS * n as f64
    {
        return false;
    }
    let sparse = spacing >= super::projection::SPARSE_SPACING_CELLS * h;
    if !sparse {
        // O(points · edges), for at most CRUST_MAX_POINTS points.
        let edges: Vec<(Point, Point)> = set
            .curves
            .iter()
            .flat_map(CurveRef::edges)
            .map(|(a, b)| (set.vertices[a as usize], set.vertices[b as usize]))
            .collect();
        let covered = points
            .iter()
            .filter(|p| {
                edges
                    .iter()
                    .any(|&(a, b)| p.dist2_to_segment(a, b) <= h * h)
            })
            .count();
        if covered as f64 >= CRUST_MIN_COVERED * n as f64 {
            return false;
        }
    }
    let Some(crust) = super::crust::nn_crust(points) else {
        return false;
    };
    // The crust runs through the samples as the interpolated polylines do: the corners that
    // fall between two of them are restored the same way (`sharpen`).
    let mut vertices = Vec::with_capacity(crust.vertices.len());
    let mut curves = Vec::with_capacity(crust.curves.len());
    for c in &crust.curves {
        let mut items: Vec<(f64, Point)> = c
            .verts
            .iter()
            .map(|&v| (0.0, crust.vertices[v as usize]))
            .collect();
        sharpen(&mut items, c.closed);
        let first = vertices.len() as u32;
        vertices.extend(items.iter().map(|&(_, p)| p));
        curves.push(CurveRef {
            segment: c.segment,
            verts: (first..vertices.len() as u32).collect(),
            closed: c.closed,
        });
    }
    *set = CurveSet { vertices, curves };
    true
}

/// Stage 10c: the curves of `set` through the kept samples when they are clean (module doc);
/// `bend` is the median bend of the samples ([`Estimates::bend`](super::estimate::Estimates)).
pub fn interpolate(
    set: &CurveSet,
    points: &[Point],
    grid: &OccupancyGrid,
    comps: &Components,
    bend: f64,
    background_density: f64,
) -> (CurveSet, InterpolationReport) {
    let mut report = InterpolationReport {
        median_ratio: Some(bend),
        ..InterpolationReport::default()
    };
    if !(bend < CLEAN_RATIO) {
        return (set.clone(), report);
    }
    let kept: Vec<Point> = points
        .iter()
        .copied()
        .filter(|&p| {
            let (i, j) = grid.cell_of(p);
            comps.labels[grid.index(i, j)] != 0
        })
        .collect();
    if kept.len() <= K || set.curves.is_empty() {
        return (set.clone(), report);
    }
    // Background points within a quarter cell of the curves are taken whatever their bend
    // (see the module docs): expected `λ · 2 · h/4 · L` of them.
    if background_density > 0.0 {
        let length: f64 = set
            .curves
            .iter()
            .flat_map(|c| c.edges())
            .map(|(a, b)| set.vertices[a as usize].dist(set.vertices[b as usize]))
            .sum();
        let share = background_density * 0.5 * grid.h * length / kept.len() as f64;
        if share > MAX_BACKGROUND_SHARE {
            report.background_share = Some(share);
            return (set.clone(), report);
        }
    }
    let tree = KdTree::new(kept.iter().map(|p| (p.x, p.y)));
    let local = |p: Point| {
        let mut buf = [(0.0f64, 0usize); K + 1];
        let got = tree.nearest(p.x, p.y, &mut buf);
        estimate::bend(p, buf[..got].iter().map(|&(_, q)| kept[q]))
    };
    report.applied = true;

    // The curves resampled at a quarter cell: (curve, arc parameter) per sample.
    let h = grid.h;
    let mut samples: Vec<(Point, u32, f64)> = Vec::new();
    for (ci, c) in set.curves.iter().enumerate() {
        let n = c.verts.len();
        let mut t = 0.0;
        for (a, b) in c.edges() {
            let (a, b) = (set.vertices[a as usize], set.vertices[b as usize]);
            let len = a.dist(b);
            let m = (len / (0.25 * h)).ceil().max(1.0) as usize;
            for s in 0..m {
                let f = s as f64 / m as f64;
                samples.push((a + (b - a) * f, ci as u32, t + len * f));
            }
            t += len;
        }
        if !c.closed && n > 0 {
            samples.push((set.vertices[c.verts[n - 1] as usize], ci as u32, t));
        }
    }
    if samples.is_empty() {
        return (set.clone(), report);
    }
    let curve_tree = KdTree::new(samples.iter().map(|s| (s.0.x, s.0.y)));
    let tol2 = (TOLERANCE_CELLS * h).powi(2);
    let near2 = (0.25 * h).powi(2);
    let assigned: Vec<Option<(u32, f64, Point, bool)>> = kept
        .par_iter()
        .with_min_len(256)
        .map(|&p| {
            let mut buf = [(0.0f64, 0usize); 1];
            if curve_tree.nearest(p.x, p.y, &mut buf) == 0 {
                return None;
            }
            let (d2, s) = buf[0];
            if d2 > tol2 || (d2 > near2 && local(p) >= POINT_RATIO) {
                return None;
            }
            Some((samples[s].1, samples[s].2, p, d2 > near2))
        })
        .collect();
    let mut per_curve: Vec<Vec<(f64, Point, bool)>> = vec![Vec::new(); set.curves.len()];
    for (c, t, p, off) in assigned.into_iter().flatten() {
        per_curve[c as usize].push((t, p, off));
    }
    let incidence = set.incidence();
    let mut vertices: Vec<Point> = Vec::new();
    let mut curves = Vec::new();
    for (c, mut pts) in set.curves.iter().zip(per_curve) {
        let original: Vec<Point> = c.verts.iter().map(|&v| set.vertices[v as usize]).collect();
        let mut seq: Vec<Point> = Vec::new();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.x.total_cmp(&b.1.x)));
        despike(&mut pts, c.closed, h);
        if pts.len() >= 3 {
            // The curve's own vertices stay where no sample was kept within a cell of them
            // (a locally noisy stretch) and at the ends of an open curve that meet other
            // curves (junctions); a free end is the last sample.
            let mut t = 0.0;
            let mut items: Vec<(f64, Point)> = Vec::with_capacity(pts.len() + 2);
            for (k, &v) in original.iter().enumerate() {
                if k > 0 {
                    t += original[k - 1].dist(v);
                }
                let end = !c.closed
                    && (k == 0 || k + 1 == original.len())
                    && incidence[c.verts[k] as usize] >= 2;
                let from = pts.partition_point(|q| q.0 < t - h);
                let covered = pts.get(from).is_some_and(|q| q.0 <= t + h);
                if end || !covered {
                    items.push((t, v));
                }
            }
            items.extend(pts.iter().map(|&(t, p, _)| (t, p)));
            // Stable: an end vertex stays before (or after) the samples at its parameter.
            items.sort_by(|a, b| a.0.total_cmp(&b.0));
            untangle(&mut items, c.closed);
            sharpen(&mut items, c.closed);
            if !c.closed {
                // Junction ends first and last whatever the samples' parameters.
                let at_junction = |k: usize| incidence[c.verts[k] as usize] >= 2;
                let (first, last) = (original[0], original[original.len() - 1]);
                let (keep_first, keep_last) = (at_junction(0), at_junction(original.len() - 1));
                items.retain(|&(_, p)| !(keep_first && p == first || keep_last && p == last));
                if keep_first {
                    seq.push(first);
                }
                seq.extend(items.iter().map(|&(_, p)| p));
                if keep_last {
                    seq.push(last);
                }
            } else {
                seq.extend(items.iter().map(|&(_, p)| p));
            }
            seq.dedup();
            if c.closed && seq.len() > 1 && seq.first() == seq.last() {
                seq.pop();
            }
        }
        // A closed curve needs 3 distinct vertices (repeated samples can leave fewer).
        let distinct = || {
            let mut d = seq.clone();
            d.sort_by(|a, b| a.x.total_cmp(&b.x).then(a.y.total_cmp(&b.y)));
            d.dedup();
            d.len()
        };
        if seq.len() < if c.closed { 3 } else { 2 } || (c.closed && distinct() < 3) {
            seq = original;
        } else {
            report.points_used += pts.len();
        }
        let first = vertices.len() as u32;
        let verts = (first..first + seq.len() as u32).collect();
        vertices.extend(seq);
        curves.push(CurveRef {
            segment: c.segment,
            verts,
            closed: c.closed,
        });
    }
    (CurveSet { vertices, curves }, report)
}

#[cfg(test)]
mod tests {
    use crate::synth::{self, Shape, SynthParams};
    use crate::{Params, Pipeline, Point};

    fn run(noise: f64, n: usize) -> (crate::Reconstruction, Vec<Point>) {
        let case = synth::generate(&SynthParams {
            n,
            noise,
            ..SynthParams::new(Shape::Ellipse)
        })
        .unwrap();
        let rec = Pipeline::new(Params::default()).run(&case.points).unwrap();
        (rec, case.points)
    }

    #[test]
    fn clean_samples_become_the_vertices() {
        let (rec, pts) = run(0.0, 300);
        assert!(rec.interpolation.applied, "{:?}", rec.interpolation);
        assert_eq!(rec.curves.len(), 1);
        let c = &rec.curves[0];
        assert!(c.closed);
        // Every vertex is an input sample (up to the round trip through the unit box).
        let scale = rec.params.unit;
        for q in &c.points {
            let d = pts.iter().map(|p| p.dist(*q)).fold(f64::INFINITY, f64::min);
            assert!(d < 1e-9 * scale.max(1.0), "{q:?} is {d} from every sample");
        }
        assert_eq!(rec.interpolation.points_used, 300);
        assert!(c.points.len() >= 290, "{}", c.points.len());
    }

    #[test]
    fn clean_samples_among_many_outliers_are_fitted_not_interpolated() {
        // A noise-free ellipse with four times as many outliers as samples.
        let case = synth::generate(&SynthParams {
            n: 3000,
            noise: 0.0,
            outliers: synth::Outliers::Count(12_000),
            ..SynthParams::new(Shape::Ellipse)
        })
        .unwrap();
        // The automatic grid is fine (d = 225): the quarter cell around the curves holds few
        // outliers, and the curves run through the samples.
        let rec = Pipeline::new(Params::default()).run(&case.points).unwrap();
        assert!(rec.interpolation.applied, "{:?}", rec.interpolation);
        assert!(rec.interpolation.background_share.is_none());
        // On a coarse grid the points within a quarter cell of the curves are largely
        // background, and running the curves through them made them zigzag: they are fitted.
        let rec = Pipeline::new(Params::default().with_depth(30))
            .run(&case.points)
            .unwrap();
        let i = &rec.interpolation;
        assert!(!i.applied, "{i:?}");
        assert!(
            i.background_share.unwrap() > super::MAX_BACKGROUND_SHARE,
            "{i:?}"
        );
        // The fitted curves are about as long as the ellipse, not a zigzag several times it.
        let truth: f64 = case.truth.iter().map(|c| c.length()).sum();
        let got: f64 = rec.curves.iter().map(|c| c.length()).sum();
        assert!(
            got < 1.2 * truth,
            "length {got} against the truth's {truth}"
        );
    }

    #[test]
    fn repeated_clean_samples_keep_valid_curves() {
        // Every sample twice (exact duplicates): still valid output, still clean.
        let case = synth::generate(&SynthParams {
            n: 120,
            noise: 0.0,
            ..SynthParams::new(Shape::Ellipse)
        })
        .unwrap();
        let pts: Vec<Point> = case.points.iter().flat_map(|&p| [p; 2]).collect();
        let rec = Pipeline::new(Params::default()).run(&pts).unwrap();
        rec.validate().unwrap();
        rec.check_output(&pts).unwrap();
        assert_eq!(rec.curves.len(), 1);
        // Copies are not neighbours: the samples are still clean.
        assert!(rec.interpolation.applied, "{:?}", rec.interpolation);
    }

    /// Every corner is a vertex of the first curve, to rounding.
    fn assert_corners_are_vertices(rec: &crate::Reconstruction, corners: &[Point]) {
        let tol = 1e-9 * rec.params.unit.max(1.0);
        for &k in corners {
            let d = rec.curves[0]
                .points
                .iter()
                .map(|p| p.dist(k))
                .fold(f64::INFINITY, f64::min);
            assert!(d < tol, "corner {k:?} is {d} from every vertex");
        }
    }

    #[test]
    fn clean_corners_between_samples_come_back_and_round_curves_stay_round() {
        // Noise-free rectangles and stars: every corner is a vertex again (none of the
        // samples need lie on it), to rounding.
        for (shape, seed) in [
            (Shape::Rectangle, 3),
            (Shape::Rectangle, 4),
            (Shape::Star, 5),
        ] {
            let case = synth::generate(&SynthParams {
                n: 1200,
                noise: 0.0,
                seed,
                ..SynthParams::new(shape.clone())
            })
            .unwrap();
            let rec = Pipeline::new(Params::default()).run(&case.points).unwrap();
            assert!(rec.interpolation.applied);
            assert_corners_are_vertices(&rec, &case.corners);
        }
        // A clean ellipse: nothing but samples.
        let (rec, pts) = run(0.0, 300);
        assert_eq!(rec.curves[0].points.len(), pts.len());
    }

    #[test]
    fn samples_too_few_for_the_grid_are_joined_by_their_crust() {
        // 8 points of a square and 10 of an ellipse: before the fallback the square came
        // out as a tiny loop (5 points discarded) and the ellipse as two pieces (0.28).
        let square: Vec<Point> = [
            (0, 0),
            (1, 0),
            (2, 0),
            (2, 1),
            (2, 2),
            (1, 2),
            (0, 2),
            (0, 1),
        ]
        .iter()
        .map(|&(x, y)| Point::new(x as f64, y as f64))
        .collect();
        let ellipse = synth::generate(&SynthParams {
            n: 10,
            noise: 0.0,
            seed: 1,
            ..SynthParams::new(Shape::Ellipse)
        })
        .unwrap()
        .points;
        for pts in [square, ellipse] {
            let rec = Pipeline::new(Params::default()).run(&pts).unwrap();
            rec.validate().unwrap();
            assert!(rec.interpolation.crust, "{:?}", rec.interpolation);
            assert_eq!(rec.curves.len(), 1);
            let c = &rec.curves[0];
            assert!(c.closed);
            assert_eq!(c.points.len(), pts.len());
            let scale = rec.params.unit.max(1.0);
            for q in &c.points {
                let d = pts.iter().map(|p| p.dist(*q)).fold(f64::INFINITY, f64::min);
                assert!(d < 1e-9 * scale, "{q:?} is {d} from every sample");
            }
        }
        // A 20-point rectangle: its corners, which no sample hits, restored on the crust.
        let rect = synth::generate(&SynthParams {
            n: 20,
            noise: 0.0,
            seed: 1,
            ..SynthParams::new(Shape::Rectangle)
        })
        .unwrap();
        let rec = Pipeline::new(Params::default()).run(&rect.points).unwrap();
        assert!(rec.interpolation.crust, "{:?}", rec.interpolation);
        assert_corners_are_vertices(&rec, &rect.corners);
        // Noisy samples: the crust gives some sample three edges, the grid's curves stay.
        let (rec, _) = run(0.01, 800);
        assert!(!rec.interpolation.crust);
    }

    #[test]
    fn untangle_reverses_short_zigzags() {
        // Samples along a line, visited 0 2 1 3 4 6 5 7 8 9: the zigzags go.
        let order = [0, 2, 1, 3, 4, 6, 5, 7, 8, 9];
        let mut items: Vec<(f64, Point)> = order
            .iter()
            .map(|&k| (k as f64, Point::new(k as f64, 0.0)))
            .collect();
        super::untangle(&mut items, false);
        let xs: Vec<f64> = items.iter().map(|i| i.1.x).collect();
        assert_eq!(xs, (0..10).map(f64::from).collect::<Vec<_>>());
    }

    #[test]
    fn noisy_samples_are_left_to_the_fit() {
        let (rec, _) = run(0.01, 3000);
        assert!(!rec.interpolation.applied, "{:?}", rec.interpolation);
        assert!(rec.params.estimates.bend > super::CLEAN_RATIO);
        // The curves are the fit's, polished (Stage 10f), not rebuilt through the samples.
        assert!(rec.stats.polish.is_some());
        let lengths = |s: &crate::stages::projection::CurveSet| {
            s.curves.iter().map(|c| c.verts.len()).collect::<Vec<_>>()
        };
        assert_eq!(lengths(&rec.final_curves), lengths(&rec.refined_curves));
    }
}

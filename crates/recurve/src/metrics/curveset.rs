//! `score.py CurveSet`: polylines as segments plus dense arc-length samples and k-d trees over
//! the samples, with the segment-exact distance query.

use crate::geom::kdtree::KdTree;
use crate::geom::{Point, Polyline};

/// `score.py MAX_SAMPLES`: cap on the dense samples of one curve set.
pub(super) const MAX_SAMPLES: u64 = 3_000_000;
/// `score.py LEVEL_STEPS`: the coarse sample level used for far queries.
const COARSE_STEP: usize = 8;
/// Nearest samples whose segments (and their neighbours) are tested exactly.
const K_NEAREST: usize = 4;
/// Queries per thread below which the query runs on the calling thread only.
const PAR_MIN: usize = 20_000;

/// A k-d tree over sample positions; items are indices into the point slice it was built from.
struct SampleTree {
    tree: KdTree,
    len: usize,
}

impl SampleTree {
    fn new(pts: &[Point]) -> Self {
        SampleTree {
            tree: KdTree::new(pts.iter().map(|p| (p.x, p.y))),
            len: pts.len(),
        }
    }

    /// The `k ≤ len` nearest items, nearest first, with their Euclidean distances.
    fn nearest(&self, q: Point, k: usize, out: &mut [(f64, usize)]) {
        let k = k.min(self.len).min(out.len());
        let got = self.tree.nearest(q.x, q.y, &mut out[..k]);
        for o in &mut out[..got] {
            o.0 = o.0.sqrt();
        }
    }
}

/// Result of a segment-exact query: distance, segment index and parameter on it.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Hit {
    /// Distance to the set (absolute units).
    pub dist: f64,
    /// Index of the segment holding the nearest point.
    pub seg: usize,
    /// Parameter of the nearest point on that segment, in `[0, 1]`.
    pub t: f64,
}

/// Polylines as segments plus dense samples; see `score.py CurveSet`.
pub(crate) struct CurveSet {
    pub curves: Vec<Polyline>,
    a: Vec<Point>,
    ab: Vec<Point>,
    len: Vec<f64>,
    l2: Vec<f64>,
    pub seg_curve: Vec<usize>,
    seg_prev: Vec<usize>,
    seg_next: Vec<usize>,
    seg_cum: Vec<f64>,
    /// Length of every curve.
    pub lengths: Vec<f64>,
    cum: Vec<Vec<f64>>,
    /// Sample spacing actually used (grows beyond the requested one past [`MAX_SAMPLES`]).
    pub spacing: f64,
    /// Dense samples.
    pub samples: Vec<Point>,
    sample_seg: Vec<usize>,
    /// Arc-length weight of every sample (all ones when the set has zero length).
    pub w: Vec<f64>,
    fine: SampleTree,
    coarse: Option<(Vec<usize>, SampleTree)>,
}

impl CurveSet {
    /// Builds the set; `curves` must be non-empty, each with at least one point, all finite.
    pub fn new(curves: &[Polyline], spacing: f64) -> CurveSet {
        let curves: Vec<Polyline> = curves.to_vec();
        let mut a = Vec::new();
        let mut b = Vec::new();
        let mut seg_curve = Vec::new();
        let mut first = Vec::with_capacity(curves.len());
        let mut nseg = Vec::with_capacity(curves.len());
        for (ci, c) in curves.iter().enumerate() {
            let p = &c.points;
            let n = p.len();
            first.push(a.len());
            let count = if n == 1 {
                a.push(p[0]);
                b.push(p[0]);
                1
            } else if c.closed {
                for i in 0..n {
                    a.push(p[i]);
                    b.push(p[(i + 1) % n]);
                }
                n
            } else {
                for i in 0..n.saturating_sub(1) {
                    a.push(p[i]);
                    b.push(p[i + 1]);
                }
                n.saturating_sub(1)
            };
            nseg.push(count);
            seg_curve.extend(std::iter::repeat_n(ci, count));
        }
        let m = a.len();
        let ab: Vec<Point> = a.iter().zip(&b).map(|(&p, &q)| q - p).collect();
        let len: Vec<f64> = ab.iter().map(|v| v.x.hypot(v.y)).collect();
        let l2: Vec<f64> = len.iter().map(|l| l * l).collect();
        let mut seg_prev: Vec<usize> = (0..m).map(|i| i.wrapping_sub(1)).collect();
        let mut seg_next: Vec<usize> = (0..m).map(|i| i + 1).collect();
        let mut seg_cum = vec![0.0; m];
        let mut lengths = vec![0.0; curves.len()];
        let mut cum_all = Vec::with_capacity(curves.len());
        for (ci, c) in curves.iter().enumerate() {
            let (f, n) = (first[ci], nseg[ci]);
            if n == 0 {
                cum_all.push(vec![0.0]);
                continue;
            }
            let mut cum = Vec::with_capacity(n + 1);
            let mut acc = 0.0;
            cum.push(acc);
            for &l in &len[f..f + n] {
                acc += l;
                cum.push(acc);
            }
            seg_cum[f..f + n].copy_from_slice(&cum[..n]);
            lengths[ci] = cum[n];
            cum_all.push(cum);
            if c.closed && c.points.len() > 1 {
                seg_prev[f] = f + n - 1;
                seg_next[f + n - 1] = f;
            } else {
                seg_prev[f] = f;
                seg_next[f + n - 1] = f + n - 1;
            }
        }

        // dense samples: ceil(L/h) pieces per segment, plus the end vertex of open curves
        let mut h = spacing;
        let pieces = |h: f64| -> Vec<u64> {
            len.iter()
                .map(|&l| {
                    let k = (l / h).ceil();
                    if k >= 1.0 {
                        k as u64
                    } else {
                        1
                    }
                })
                .collect()
        };
        let mut nsub = pieces(h);
        let total: u64 = nsub.iter().fold(0u64, |s, &k| s.saturating_add(k));
        if total > MAX_SAMPLES {
            h *= total as f64 / MAX_SAMPLES as f64;
            nsub = pieces(h);
        }
        let total: usize = nsub.iter().map(|&k| k as usize).sum();
        let mut samples = Vec::with_capacity(total + curves.len());
        let mut sample_seg = Vec::with_capacity(total + curves.len());
        let mut w = Vec::with_capacity(total + curves.len());
        let mut sample_of_seg = Vec::with_capacity(m);
        for s in 0..m {
            let k = nsub[s];
            sample_of_seg.push(samples.len());
            let ws = len[s] / k as f64;
            for j in 0..k {
                let t = j as f64 / k as f64;
                samples.push(Point::new(a[s].x + t * ab[s].x, a[s].y + t * ab[s].y));
                sample_seg.push(s);
                w.push(ws);
            }
        }
        for (ci, c) in curves.iter().enumerate() {
            if !(c.closed && c.points.len() > 1) && nseg[ci] > 0 {
                let s = first[ci] + nseg[ci] - 1;
                samples.push(Point::new(a[s].x + ab[s].x, a[s].y + ab[s].y));
                sample_seg.push(s);
                w.push(0.0);
            }
        }
        if super::stats::pairwise_sum(&w) <= 0.0 {
            w.iter_mut().for_each(|x| *x = 1.0);
        }
        let fine = SampleTree::new(&samples);

        // coarse level: every 8th sample, first/last sample of each run of one curve, and the
        // first sample of every segment starting at a vertex turning by more than 10 degrees
        let n = samples.len();
        let mut coarse = None;
        if n >= 8 * COARSE_STEP {
            let mut keep = vec![false; n];
            for i in (0..n).step_by(COARSE_STEP) {
                keep[i] = true;
            }
            keep[0] = true;
            keep[n - 1] = true;
            for i in 1..n {
                if seg_curve[sample_seg[i]] != seg_curve[sample_seg[i - 1]] {
                    keep[i] = true;
                    keep[i - 1] = true;
                }
            }
            let cos10 = 10f64.to_radians().cos();
            for (ci, c) in curves.iter().enumerate() {
                let p = &c.points;
                let np = p.len();
                if np < 3 {
                    continue;
                }
                let verts: Box<dyn Iterator<Item = usize>> = if c.closed {
                    Box::new(0..np)
                } else {
                    Box::new(1..np - 1)
                };
                for v in verts {
                    let d1 = p[v] - p[(v + np - 1) % np];
                    let d2 = p[(v + 1) % np] - p[v];
                    let den = (d1.x.hypot(d1.y) * d2.x.hypot(d2.y)).max(1e-300);
                    let cs = (d1.x * d2.x + d1.y * d2.y) / den;
                    if cs < cos10 {
                        keep[sample_of_seg[first[ci] + v]] = true;
                    }
                }
            }
            let idx: Vec<usize> = (0..n).filter(|&i| keep[i]).collect();
            let pts: Vec<Point> = idx.iter().map(|&i| samples[i]).collect();
            let tree = SampleTree::new(&pts);
            coarse = Some((idx, tree));
        }

        CurveSet {
            curves,
            a,
            ab,
            len,
            l2,
            seg_curve,
            seg_prev,
            seg_next,
            seg_cum,
            lengths,
            cum: cum_all,
            spacing: h,
            samples,
            sample_seg,
            w,
            fine,
            coarse,
        }
    }

    /// Total length of all curves (summed like numpy does).
    pub fn total_length(&self) -> f64 {
        super::stats::pairwise_sum(&self.lengths)
    }

    /// Curve index of the segment of sample `i`.
    pub fn sample_curve(&self, i: usize) -> usize {
        self.seg_curve[self.sample_seg[i]]
    }

    /// `score.py _candidate_samples` for one query: the `kk` sample indices whose segments are
    /// tested, taken from the coarse level when the point is far enough, else from all samples.
    fn candidate_samples(&self, q: Point, kk: usize, out: &mut [usize; K_NEAREST]) {
        let mut nn = [(0.0f64, 0usize); K_NEAREST];
        if let Some((idx, tree)) = &self.coarse {
            let kq = kk.min(tree.len);
            tree.nearest(q, kq, &mut nn);
            let step = COARSE_STEP as f64;
            let d_lb = (nn[0].0 - 0.5 * step * self.spacing).max(0.0);
            if step * self.spacing <= 2.0 * (self.spacing * d_lb).sqrt() {
                for j in 0..kk {
                    // pad with the nearest one when the level has fewer than kk samples
                    out[j] = idx[nn[if j < kq { j } else { 0 }].1];
                }
                return;
            }
        }
        self.fine.nearest(q, kk, &mut nn);
        for j in 0..kk {
            out[j] = nn[j].1;
        }
    }

    fn query_one(&self, q: Point, kk: usize) -> Hit {
        let mut ii = [0usize; K_NEAREST];
        self.candidate_samples(q, kk, &mut ii);
        let mut best = Hit {
            dist: f64::INFINITY,
            seg: 0,
            t: 0.0,
        };
        let mut first = true;
        let sg = |j: usize| self.sample_seg[ii[j]];
        let cands = (0..kk)
            .map(sg)
            .chain((0..kk).map(|j| self.seg_prev[sg(j)]))
            .chain((0..kk).map(|j| self.seg_next[sg(j)]));
        for s in cands {
            let (a, ab, l2) = (self.a[s], self.ab[s], self.l2[s]);
            let dx = q.x - a.x;
            let dy = q.y - a.y;
            let t = if l2 > 0.0 {
                ((dx * ab.x + dy * ab.y) / l2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let rx = dx - t * ab.x;
            let ry = dy - t * ab.y;
            let d = rx.hypot(ry);
            if first || d < best.dist {
                best = Hit { dist: d, seg: s, t };
                first = false;
            }
        }
        best
    }

    /// Segment-exact nearest point of the set for every query point (`score.py query`).
    pub fn query(&self, qs: &[Point]) -> Vec<Hit> {
        let kk = K_NEAREST.min(self.samples.len());
        let threads = std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
            .min(8);
        if threads <= 1 || qs.len() < 2 * PAR_MIN {
            return qs.iter().map(|&q| self.query_one(q, kk)).collect();
        }
        let chunk = qs.len().div_ceil(threads);
        let mut out = Vec::with_capacity(qs.len());
        std::thread::scope(|scope| {
            let handles: Vec<_> = qs
                .chunks(chunk)
                .map(|c| scope.spawn(move || c.iter().map(|&q| self.query_one(q, kk)).collect()))
                .collect();
            for h in handles {
                let part: Vec<Hit> = match h.join() {
                    Ok(p) => p,
                    Err(e) => std::panic::resume_unwind(e),
                };
                out.extend(part);
            }
        });
        out
    }

    /// The end points of segment `seg`, in the curve's direction.
    pub fn segment(&self, seg: usize) -> (Point, Point) {
        (self.a[seg], self.a[seg] + self.ab[seg])
    }

    /// (curve index, arc length along that curve) of a point on a segment.
    pub fn arc_position(&self, seg: usize, t: f64) -> (usize, f64) {
        (self.seg_curve[seg], self.seg_cum[seg] + t * self.len[seg])
    }

    /// Point at arc length `s` of curve `ci` (wrapped if closed, else clamped).
    pub fn point_at(&self, ci: usize, s: f64) -> Point {
        let c = &self.curves[ci];
        let p = &c.points;
        let cum = &self.cum[ci];
        let ltot = cum[cum.len() - 1];
        if p.len() == 1 || ltot <= 0.0 {
            return p[0];
        }
        let vert = |i: usize| p[i % p.len()];
        let s = if c.closed {
            py_mod(s, ltot)
        } else {
            s.max(0.0).min(ltot)
        };
        interp(s, cum, vert)
    }

    /// Angle (radians, 0 = straight) between the chords `p(s−w)→p(s)` and `p(s)→p(s+w)` of
    /// curve `ci`; `None` when a chord is shorter than `w/4`.
    pub fn turning_angle(&self, ci: usize, s: f64, w: f64) -> Option<f64> {
        let p0 = self.point_at(ci, s - w);
        let p1 = self.point_at(ci, s);
        let p2 = self.point_at(ci, s + w);
        let a = p1 - p0;
        let b = p2 - p1;
        let na = a.x.hypot(a.y);
        let nb = b.x.hypot(b.y);
        if na < 0.25 * w || nb < 0.25 * w {
            return None;
        }
        let c = (a.x * b.x + a.y * b.y) / (na * nb);
        Some(c.clamp(-1.0, 1.0).acos())
    }
}

/// Python's float `%` for a positive divisor.
fn py_mod(a: f64, b: f64) -> f64 {
    let m = a % b;
    if m != 0.0 && (m < 0.0) != (b < 0.0) {
        m + b
    } else if m == 0.0 {
        0.0f64.copysign(b)
    } else {
        m
    }
}

/// `np.interp(x, xp, fp)` for both coordinates of the vertices `fp(i)` (`xp` non-decreasing).
fn interp(x: f64, xp: &[f64], fp: impl Fn(usize) -> Point) -> Point {
    let n = xp.len();
    if x.is_nan() {
        return Point::new(x, x);
    }
    if x >= xp[n - 1] {
        return fp(n - 1);
    }
    if x < xp[0] {
        return fp(0);
    }
    let j = xp.partition_point(|&v| v <= x) - 1;
    if xp[j] == x {
        return fp(j);
    }
    let (y0, y1) = (fp(j), fp(j + 1));
    let one = |a: f64, b: f64| {
        let slope = (b - a) / (xp[j + 1] - xp[j]);
        let r = slope * (x - xp[j]) + a;
        if r.is_nan() {
            let r2 = slope * (x - xp[j + 1]) + b;
            if r2.is_nan() && a == b {
                a
            } else {
                r2
            }
        } else {
            r
        }
    };
    Point::new(one(y0.x, y1.x), one(y0.y, y1.y))
}

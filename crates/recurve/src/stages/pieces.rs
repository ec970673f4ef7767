//! Stage 10b, corner candidates from a piecewise-linear fit of the points (not in the paper).
//!
//! Stage 10b's vertex-arm candidates ([`crate::stages::corners`]) look at a fixed window of
//! arc on each side of a vertex and test that the arms stay straight over twice that window.
//! Where corners follow each other closer than the window — gear teeth, the end of a narrow
//! bar, a glyph's short strokes — the window crosses the next corner, the test fails, and the
//! corner stays rounded (a 12-tooth gear with 1 % noise kept none of its 48 corners).
//!
//! Here the points decide the arms' extent instead. The curve's vertices are grouped into
//! bins of at least half a band of arc, and the input points within the band are binned by the
//! slab across the curve at each bin's middle vertex (a disc query per vertex enumerated ~600
//! cells each on a 1M-point input: 14 ms, against 3 ms per bin). The ordered bins are split
//! into straight pieces by dynamic programming:
//! minimize the sum, over pieces, of the points' squared distances to the piece's
//! total-least-squares line, plus a penalty `λ = 3·σ²·ln N` per piece (the Bayesian
//! information criterion of three parameters per piece — offset, direction, break — for `N`
//! points with Gaussian noise of variance `σ²`). A piece keeps at least
//! [`MIN_PIECE_POINTS`] points and [`MIN_PIECE_SIGMAS`] noise widths of arc. The O(B²)
//! recursion over `B` bins uses prefix sums of the bins' moments, so a piece's cost is O(1);
//! curves are binned into at most [`MAX_BINS`] bins. The first fit takes Stage 9b's noise
//! width for `σ`; its residual then gives `σ` for the second (on a 1 %-noise gear Stage 9b's
//! width was 0.0173 — its rounded curve misses the teeth — and the residual 0.0135, the true
//! noise 0.0133, in unit-box units). A closed curve's second fit starts from the middle of
//! the first fit's longest piece, where no break is.
//!
//! Consecutive pieces that turn by at least the corner angle give a candidate: the lines'
//! intersection, with the two pieces as its arms. Where the current curve cuts a corner, the
//! points of both arms there project onto the few vertices of the cut and get a short piece of
//! their own; a piece with under [`CUT_PIECE_RATIO`] of the points of both neighbours (which
//! turn by at most [`CUT_MAX_TURN_DEG`]: not the end of a bar) is skipped, and the corner is
//! between its neighbours. Stage 10b tests the candidates like its own (the two-line model
//! must fit the nearby points better than the curve, and the apex must lie on the points) and
//! also weighs the evidence for a corner against a smooth bend ([`corner_evidence`]: the
//! corner must fit the points better than a cubic, by enough per point to be seen at the
//! scale of the noise, and no circular fillet may fit them much better than the corner): the
//! other tests alone accepted the polygon a noisy ellipse also admits (a 2 %-noise ellipse:
//! Hausdorff 0.0059 → 0.0128).
//!
//! Written here because it is a small dynamic program over this crate's own moment sums; the
//! segmented-regression crates we looked for fit functions `y(x)`, not ordered 2D points.

use rayon::prelude::*;

use crate::geom::{line_intersection, Point};
use crate::stages::projection::{Moments, PointIndex};

/// At most this many bins per curve (consecutive vertices are grouped beyond it): the
/// recursion is quadratic in the bins.
pub const MAX_BINS: usize = 600;

/// A piece keeps at least this many points (as an arm in Stage 10b's refitted corners).
pub const MIN_PIECE_POINTS: usize = 8;

/// A piece spans at least this many noise widths of arc: the points of a shorter one spread
/// about as far across the curve (±2σ) as along it (a uniform spread of length `L` has a
/// standard deviation of `L/√12`), and its line's direction is noise.
pub const MIN_PIECE_SIGMAS: f64 = 4.0;

/// A piece with fewer points than this fraction of each neighbour's is a cut corner's (see
/// [`corners`]).
pub const CUT_PIECE_RATIO: f64 = 0.25;

/// The neighbours of a cut corner's piece turn by at most this (degrees): the end of a bar
/// turns by 180°, a star's tip by 144°.
pub const CUT_MAX_TURN_DEG: f64 = 150.0;

/// Relative slack of the dynamic program's pruning (see `split`): far above the rounding of a
/// piece's residual from prefix sums of moments, far below any cost difference that matters.
const PRUNE_SLACK: f64 = 1e-9;

/// BIC parameters per piece: the line's offset and direction, and its break.
const PARAMS_PER_PIECE: f64 = 3.0;

/// One straight piece of a curve's points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Piece {
    /// First vertex (position in the curve's vertex list) whose bin the piece holds.
    pub first: usize,
    /// Last vertex whose bin the piece holds (`last < first` when a closed curve's piece
    /// wraps).
    pub last: usize,
    /// Centroid of the piece's points.
    pub centroid: Point,
    /// Unit direction of the piece's line, oriented along the curve.
    pub dir: Point,
    /// Points in the piece.
    pub count: usize,
}

/// The pieces of one curve and the noise width they measure.
#[derive(Clone, Debug, PartialEq)]
pub struct Pieces {
    /// The pieces, in curve order.
    pub pieces: Vec<Piece>,
    /// RMS distance of the binned points from their pieces' lines (per degree of freedom) in
    /// the first fit, at least half the noise width the fit was given: the noise width, where
    /// the pieces fit the shape.
    pub sigma: f64,
}

/// A corner between two consecutive pieces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PieceCorner {
    /// The curve vertex (position in the vertex list) nearest to the apex, between the middles
    /// of the two pieces.
    pub vertex: usize,
    /// The intersection of the two pieces' lines.
    pub apex: Point,
    /// Centroid of the piece before the apex.
    pub arm_a: Point,
    /// Centroid of the piece after the apex.
    pub arm_b: Point,
    /// Turning angle between the pieces, radians.
    pub turn: f64,
    /// Unit direction of the piece before the apex, along the curve.
    pub dir_a: Point,
    /// Unit direction of the piece after the apex, along the curve.
    pub dir_b: Point,
    /// First vertex of the piece before the apex.
    pub from: usize,
    /// Last vertex of the piece after the apex.
    pub to: usize,
}

/// The straight pieces of the points along one curve (`verts` into `pos`), or `None` when the
/// curve holds too few points for two pieces. `band`: points farther than this from the curve
/// (across it) are not binned; `noise`: the noise width σ; `stride`: every `stride`-th point
/// of each grid cell is binned (dense data).
pub fn fit(
    pos: &[Point],
    verts: &[u32],
    closed: bool,
    index: &PointIndex,
    band: f64,
    noise: f64,
    stride: usize,
) -> Option<Pieces> {
    let n = verts.len();
    if n < 4 || !(band > 0.0) || !(noise > 0.0) {
        return None;
    }
    let p = |k: usize| pos[verts[k] as usize];
    // Bins of at least half a band of arc (each point then falls in the discs of about two
    // bins: with a disc per vertex, dense data spent 10 µs per vertex enumerating cells) and
    // at most MAX_BINS of them.
    let length: f64 = (0..n)
        .filter(|&k| closed || k + 1 < n)
        .map(|k| p(k).dist(p((k + 1) % n)))
        .sum();
    let per_bin = (0.5 * band / (length / n as f64)).floor().max(1.0) as usize;
    let group = n.div_ceil(MAX_BINS).max(per_bin.min(n / 4).max(1));
    let bins = n.div_ceil(group);
    if bins < 4 {
        return None;
    }
    let origin = p(0);
    // Each bin's slab, at its middle vertex: across within `band`, along from half-way to the
    // previous bin's middle vertex to half-way to the next's (an open curve's end bins reach
    // `band` beyond its ends).
    let mid = |b: usize| (b * group + group / 2).min(n - 1);
    let binned: Vec<Moments> = (0..bins)
        .into_par_iter()
        .map(|b| {
            let mut m = Moments::default();
            let v = p(mid(b));
            let prev = if b > 0 {
                Some(p(mid(b - 1)))
            } else if closed {
                Some(p(mid(bins - 1)))
            } else {
                None
            };
            let next = if b + 1 < bins {
                Some(p(mid(b + 1)))
            } else if closed {
                Some(p(mid(0)))
            } else {
                None
            };
            let Some(tan) = (next.unwrap_or(v) - prev.unwrap_or(v)).normalized() else {
                return m;
            };
            let normal = tan.perp();
            let back = prev.map_or(band + (v - p(0)).dot(tan).max(0.0), |q| {
                0.5 * (v - q).dot(tan).max(0.0)
            });
            let ahead = next.map_or(band + (p(n - 1) - v).dot(tan).max(0.0), |q| {
                0.5 * (q - v).dot(tan).max(0.0)
            });
            let reach = (band * band + back.max(ahead).powi(2)).sqrt();
            index.for_each_near_thinned(v, reach, stride, |q| {
                let d = q - v;
                let t = d.dot(tan);
                if d.dot(normal).abs() <= band && t >= -back && t < ahead {
                    m.add(q - origin);
                }
            });
            m
        })
        .collect();
    // Arc length of each bin: its vertices' edges forward.
    let lengths: Vec<f64> = (0..bins)
        .map(|b| {
            (b * group..((b + 1) * group).min(n))
                .filter(|&k| closed || k + 1 < n)
                .map(|k| p(k).dist(p((k + 1) % n)))
                .sum()
        })
        .collect();
    let (runs, sigma) = split_bins(&binned, &lengths, closed, noise)?;
    let mut pieces = Vec::with_capacity(runs.len());
    for members in &runs {
        let m = sum(&binned, members);
        let (c, normal, _) = m.line()?;
        let (b0, b1) = (members[0], members[members.len() - 1]);
        let (first, last) = (b0 * group, ((b1 + 1) * group).min(n) - 1);
        let along = p(last) - p(first);
        let dir = normal.perp();
        let dir = if dir.dot(along) >= 0.0 { dir } else { -dir };
        pieces.push(Piece {
            first,
            last,
            centroid: origin + c,
            dir,
            count: m.count,
        });
    }
    Some(Pieces { pieces, sigma })
}

/// The dynamic program of [`fit`] on binned points (`binned`: each bin's moments, `lengths`:
/// its arc), run twice: first with the noise width `noise`, then with the first fit's residual
/// (a closed curve's second fit starting from the middle of the first's longest piece). The
/// pieces' bins, in order, and the residual σ (see [`Pieces::sigma`]); `None` when the bins
/// hold too few points for two pieces.
pub(crate) fn split_bins(
    binned: &[Moments],
    lengths: &[f64],
    closed: bool,
    noise: f64,
) -> Option<(Vec<Vec<usize>>, f64)> {
    let bins = binned.len();
    let min_len = MIN_PIECE_SIGMAS * noise;
    let total: usize = binned.iter().map(|m| m.count).sum();
    if total < 2 * MIN_PIECE_POINTS {
        return None;
    }
    let lambda0 = PARAMS_PER_PIECE * noise * noise * (total as f64).ln();
    let order: Vec<usize> = (0..bins).collect();
    let first = split(binned, lengths, &order, lambda0, min_len)?;
    // The first fit's residual per degree of freedom, where it exceeds the noise width.
    let cost: f64 = first
        .iter()
        .map(|&(i, j)| piece_cost(binned, &order[i..j]))
        .sum();
    let dof = total as f64 - PARAMS_PER_PIECE * first.len() as f64;
    let sigma2 = (cost / dof.max(1.0)).max(0.25 * noise * noise);
    let lambda = PARAMS_PER_PIECE * sigma2 * (total as f64).ln();
    let (order, runs) = if closed {
        // Start again from the middle of the longest piece: no break lies there.
        let &(i, j) = first
            .iter()
            .max_by_key(|&&(i, j)| (j - i, usize::MAX - i))?;
        let start = (i + j) / 2;
        let order: Vec<usize> = (0..bins).map(|o| (start + o) % bins).collect();
        let mut runs = split(binned, lengths, &order, lambda, min_len)?;
        // The first and the last piece meet at the start: one piece.
        if runs.len() >= 2 {
            let last = runs.pop()?;
            runs[0].0 = last.0;
        }
        (order, runs)
    } else {
        let runs = split(binned, lengths, &order, lambda, min_len)?;
        (order, runs)
    };
    let bins_of = |(i, j): (usize, usize)| -> Vec<usize> {
        if i < j {
            order[i..j].to_vec()
        } else {
            order[i..].iter().chain(&order[..j]).copied().collect()
        }
    };
    Some((runs.into_iter().map(bins_of).collect(), sigma2.sqrt()))
}

/// The corners between consecutive `pieces` of a curve (`verts` into `pos`) that turn by at
/// least `min_turn` radians.
pub fn corners(
    pos: &[Point],
    verts: &[u32],
    closed: bool,
    pieces: &[Piece],
    min_turn: f64,
) -> Vec<PieceCorner> {
    let n = verts.len();
    // A piece far shorter than both its neighbours is where the current curve cuts a corner:
    // the points of both arms there project onto the few vertices of the cut, and the cheapest
    // split gives them a piece of their own. The corner is between the neighbours.
    let m0 = pieces.len();
    let cut = |i: usize| -> bool {
        let (prev, next) = if closed && m0 >= 3 {
            ((i + m0 - 1) % m0, (i + 1) % m0)
        } else if i > 0 && i + 1 < m0 {
            (i - 1, i + 1)
        } else {
            return false;
        };
        let shorter = CUT_PIECE_RATIO * pieces[prev].count.min(pieces[next].count) as f64;
        // The end of a narrow bar is a short piece between two nearly opposite ones: its two
        // corners are real.
        let turn = pieces[prev]
            .dir
            .dot(pieces[next].dir)
            .clamp(-1.0, 1.0)
            .acos();
        (pieces[i].count as f64) < shorter && turn <= CUT_MAX_TURN_DEG.to_radians()
    };
    let pieces: Vec<Piece> = (0..m0).filter(|&i| !cut(i)).map(|i| pieces[i]).collect();
    let m = pieces.len();
    let pairs = if closed && m >= 3 {
        m
    } else {
        m.saturating_sub(1)
    };
    let mut out = Vec::new();
    for i in 0..pairs {
        let (a, b) = (pieces[i], pieces[(i + 1) % m]);
        let turn = a.dir.dot(b.dir).clamp(-1.0, 1.0).acos();
        if turn < min_turn {
            continue;
        }
        let Some(apex) = line_intersection(a.centroid, a.dir, b.centroid, b.dir) else {
            continue;
        };
        // The nearest vertex between the middles of the two pieces (following the curve).
        let mid = |q: &Piece| {
            let len = (q.last + n - q.first) % n;
            (q.first + len / 2) % n
        };
        let (from, to) = (mid(&a), mid(&b));
        let span = (to + n - from) % n;
        let vertex = (0..=span)
            .map(|o| (from + o) % n)
            .min_by(|&x, &y| {
                let dx = pos[verts[x] as usize].dist2(apex);
                let dy = pos[verts[y] as usize].dist2(apex);
                dx.total_cmp(&dy)
            })
            .unwrap_or(b.first);
        out.push(PieceCorner {
            vertex,
            apex,
            arm_a: a.centroid,
            arm_b: b.centroid,
            turn,
            dir_a: a.dir,
            dir_b: b.dir,
            from: a.first,
            to: b.last,
        });
    }
    out
}

/// The evidence for a corner at `c` against a smooth bend, from the points within `reach` of
/// the apex and within `band` of either model (`None` with fewer than 2·[`MIN_PIECE_POINTS`]):
/// - *against a smooth curve*: the points fitted by the corner's two arms (rays from the apex:
///   four parameters) and by a cubic in the frame of the corner's bisector (any smooth curve
///   to third order, also four). About 0 or negative under a smooth bend (the arms' apex cuts
///   it), growing with the points at a corner. (A parabola, tried first, let a 1 %-noise sine's
///   crest through: over the arms' reach the crest runs into the inflections on both sides.)
/// - *for rounding*: the same arms joined by the best circular fillet. Large where the bend is
///   round at a radius the points resolve: a 2 %-noise sine's crest, whose straight flanks
///   beat any cubic over the arms' reach (evidence 82 against smooth), is a fillet.
///
/// Both are likelihood-ratio statistics in units of `noise²`. The second is measured only when
/// `rounding_if(against_smooth, points)` holds.
pub fn corner_evidence(
    index: &PointIndex,
    c: &PieceCorner,
    reach: f64,
    band: f64,
    noise: f64,
    stride: usize,
    rounding_if: impl Fn(f64, usize) -> bool,
) -> Option<Evidence> {
    let (ua, ub) = (-c.dir_a, c.dir_b);
    let m = (ua + ub).normalized()?;
    let e = (ub - ua).normalized()?;
    let ray = |d: Point, u: Point| {
        let t = d.dot(u);
        if t >= 0.0 {
            d.cross(u).abs()
        } else {
            d.norm()
        }
    };
    let mut pts: Vec<(f64, f64, f64)> = Vec::new();
    index.for_each_near_thinned(c.apex, reach, stride, |q| {
        let d = q - c.apex;
        let r = ray(d, ua).min(ray(d, ub));
        pts.push((d.dot(e), d.dot(m), r));
    });
    // Cubic y = a + b·x + c·x² + d·x³ by least squares (normal equations; x scaled by
    // `reach` to keep them well conditioned).
    let fit = |pts: &[(f64, f64, f64)]| -> Option<[f64; DEG + 1]> {
        let mut a = [[0.0f64; DEG + 1]; DEG + 1];
        let mut rhs = [0.0f64; DEG + 1];
        for &(x, y, _) in pts {
            let u = x / reach;
            let mut v = [1.0; DEG + 1];
            for i in 1..=DEG {
                v[i] = v[i - 1] * u;
            }
            for i in 0..=DEG {
                for j in 0..=DEG {
                    a[i][j] += v[i] * v[j];
                }
                rhs[i] += v[i] * y;
            }
        }
        solve(a, rhs)
    };
    // Perpendicular distance to the polynomial, to first order.
    let dist = |k: &[f64; DEG + 1], x: f64, y: f64| {
        let u = x / reach;
        let value = k.iter().rev().fold(0.0, |acc, &c| acc * u + c);
        let slope = (1..=DEG)
            .rev()
            .fold(0.0, |acc, i| acc * u + i as f64 * k[i])
            / reach;
        (y - value).abs() / (1.0 + slope * slope).sqrt()
    };
    // The points near the arms, then those near either model (two rounds).
    let mut used: Vec<(f64, f64, f64)> = pts.iter().copied().filter(|p| p.2 <= band).collect();
    for _ in 0..2 {
        let k = fit(&used)?;
        used = pts
            .iter()
            .copied()
            .filter(|&(x, y, r)| r <= band || dist(&k, x, y) <= band)
            .collect();
    }
    if used.len() < 2 * MIN_PIECE_POINTS {
        return None;
    }
    let k = fit(&used)?;
    let cap = band * band;
    let (mut smooth, mut corner) = (0.0, 0.0);
    for &(x, y, r) in &used {
        smooth += dist(&k, x, y).powi(2).min(cap);
        corner += (r * r).min(cap);
    }
    let n2 = noise * noise;
    let against_smooth = (smooth - corner) / n2;
    if !rounding_if(against_smooth, used.len()) {
        return Some(Evidence {
            against_smooth,
            for_rounding: None,
            points: used.len(),
        });
    }
    // Fillets: the same arms joined by a circular arc of radius ρ tangent to both (ρ = 0 is
    // the corner), ρ on a geometric grid up to where the tangent points reach `reach`.
    let sin_half = ub.dot(e).clamp(1e-6, 1.0); // sine of the half-angle between the arms
    let tan_half = sin_half / (1.0 - sin_half * sin_half).sqrt().max(1e-6);
    // A fillet of radius ρ on the arms moved out by `shift` along the bisector (straight lines
    // fitted to a round bend are pulled in by its curved part, so that a fillet on them lies
    // inside the points: the fillet's arms are tried further out).
    let fillet = |rho: f64, shift: f64| -> f64 {
        let t = rho / tan_half;
        let apex = -m * shift;
        let centre = apex + m * (rho / sin_half);
        let to_ray = |d: Point, u: Point| {
            let d = d - apex;
            let along = d.dot(u) - t;
            if along >= 0.0 {
                d.cross(u).abs()
            } else {
                d.dist(u * t)
            }
        };
        used.iter()
            .map(|&(x, y, _)| {
                let d = e * x + m * y;
                let v = d - centre;
                let len = v.norm();
                let on_arc = len > 0.0 && -v.dot(m) >= sin_half * len;
                let arc = if on_arc {
                    (len - rho).abs()
                } else {
                    f64::INFINITY
                };
                arc.min(to_ray(d, ua)).min(to_ray(d, ub)).powi(2).min(cap)
            })
            .sum()
    };
    let rho_max = reach * tan_half;
    // The arc's middle lies ρ·(1/sin − 1) inside the apex; the shift runs from 0 to that. (The
    // sharp corner is not moved: it is the pieces' apex. Moving it too, along the bisector,
    // let the crest of a 2 %-noise sine through as a corner: a shifted corner fitted it as
    // well as any fillet. So an apex a little off the true corner can look round, and the
    // test errs towards keeping a bend smooth.)
    let mut rounded = corner;
    for i in 0..FILLET_STEPS {
        let rho = rho_max * FILLET_RATIO.powi(i as i32);
        let depth = rho * (1.0 / sin_half - 1.0);
        for j in 0..=FILLET_SHIFTS {
            rounded = rounded.min(fillet(rho, depth * j as f64 / FILLET_SHIFTS as f64));
        }
    }
    Some(Evidence {
        against_smooth,
        for_rounding: Some((corner - rounded) / n2),
        points: used.len(),
    })
}

/// Radii of the fillets [`corner_evidence`] tries: `FILLET_STEPS` steps of `FILLET_RATIO`
/// down from the largest that fits the reach (to 0.5 % of it).
const FILLET_STEPS: usize = 16;
/// See [`FILLET_STEPS`].
const FILLET_RATIO: f64 = 0.7;
/// Shifts of a fillet's arms [`corner_evidence`] tries per radius (in equal steps, from none
/// to the arc's depth inside the apex).
const FILLET_SHIFTS: usize = 4;

/// What [`corner_evidence`] measured, in units of the noise variance (twice the
/// log-likelihood ratios of Gaussian noise).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Evidence {
    /// The smooth model's (a cubic's) squared distances minus the corner's: positive where
    /// the corner fits better.
    pub against_smooth: f64,
    /// The corner's squared distances minus the best fillet's (never negative): large where
    /// the bend is round at a radius the points resolve. `None` where the caller's
    /// `rounding_if` declined it (the fillets are the dear part).
    pub for_rounding: Option<f64>,
    /// Points compared.
    pub points: usize,
}

/// Solves the N×N system `a·x = b` by Gaussian elimination with partial pivoting; `None`
/// when it is singular. Written here for the 4×4 normal equations of [`corner_evidence`]: the
/// crate has no linear-algebra dependency, and one would be heavy for this.
pub(crate) fn solve<const N: usize>(mut a: [[f64; N]; N], mut b: [f64; N]) -> Option<[f64; N]> {
    let scale = a.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    for col in 0..N {
        let piv = (col..N).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if !(a[piv][col].abs() > 1e-12 * scale) {
            return None;
        }
        a.swap(col, piv);
        b.swap(col, piv);
        let (top, rest) = a.split_at_mut(col + 1);
        let pivot_row = &top[col];
        for (r, row) in rest.iter_mut().enumerate() {
            let f = row[col] / pivot_row[col];
            for (x, &p) in row[col..].iter_mut().zip(&pivot_row[col..]) {
                *x -= f * p;
            }
            b[col + 1 + r] -= f * b[col];
        }
    }
    let mut x = [0.0; N];
    for row in (0..N).rev() {
        let tail: f64 = (row + 1..N).map(|k| a[row][k] * x[k]).sum();
        x[row] = (b[row] - tail) / a[row][row];
    }
    Some(x)
}

/// Degree of the smooth model of [`corner_evidence`].
const DEG: usize = 3;

/// Moments of the bins `members` (all about the same origin).
pub(crate) fn sum(binned: &[Moments], members: &[usize]) -> Moments {
    members
        .iter()
        .fold(Moments::default(), |m, &b| m + binned[b])
}

/// Sum of squared distances of the points of `members` to their total-least-squares line.
fn piece_cost(binned: &[Moments], members: &[usize]) -> f64 {
    let m = sum(binned, members);
    m.line()
        .map_or(0.0, |(_, _, across)| across * m.count as f64)
}

/// The optimal split of the bins in `order` into pieces of at least [`MIN_PIECE_POINTS`]
/// points and `min_len` of arc (`lengths` per bin): ranges `(i, j)` of positions in `order`,
/// in order, covering it; `None` when no split exists.
fn split(
    binned: &[Moments],
    lengths: &[f64],
    order: &[usize],
    lambda: f64,
    min_len: f64,
) -> Option<Vec<(usize, usize)>> {
    let b = order.len();
    let mut arc = vec![0.0; b + 1];
    for (i, &o) in order.iter().enumerate() {
        arc[i + 1] = arc[i] + lengths[o];
    }
    // Prefix sums of the moments along `order`.
    let mut pre = vec![Moments::default(); b + 1];
    for (i, &o) in order.iter().enumerate() {
        pre[i + 1] = pre[i] + binned[o];
    }
    let cost = |i: usize, j: usize| -> Option<f64> {
        let m = pre[j] - pre[i];
        if m.count < MIN_PIECE_POINTS || arc[j] - arc[i] < min_len {
            return None;
        }
        m.line().map(|(_, _, across)| across * m.count as f64)
    };
    let mut best = vec![f64::INFINITY; b + 1];
    let mut from = vec![usize::MAX; b + 1];
    best[0] = 0.0;
    for j in 1..=b {
        // Pieces ending at j, shortest first; a piece with fewer than MIN_PIECE_POINTS points
        // or shorter than `min_len` is skipped. A piece's cost only grows as it grows (its
        // points' residual about their best line cannot fall when points are added), so once
        // the cost alone, with the penalty, reaches the best split so far, no longer piece can
        // beat it: the search stops there (a slack far above rounding keeps the comparison
        // safe). The result is the one of trying every piece, longest first, the first best
        // kept: ties go to the longer piece. Measured on the 1M-point glyph (one thread): Stage
        // 10e 0.088 s → 0.063 s, Stage 10b 0.046 s → 0.035 s, the same curves.
        for i in (0..j).rev() {
            let Some(c) = cost(i, j) else {
                continue;
            };
            if c + lambda - PRUNE_SLACK * (c + lambda) >= best[j] {
                break;
            }
            if !best[i].is_finite() {
                continue;
            }
            let f = best[i] + c + lambda;
            if f < best[j] || (f == best[j] && i < from[j]) {
                best[j] = f;
                from[j] = i;
            }
        }
    }
    // Trailing bins with too few points for a piece of their own join the last piece.
    let end = (0..=b).rev().find(|&j| best[j].is_finite() && j > 0)?;
    let mut runs = Vec::new();
    let mut j = end;
    while j > 0 {
        let i = from[j];
        runs.push((i, j));
        j = i;
    }
    runs.reverse();
    if let Some(last) = runs.last_mut() {
        last.1 = b;
    }
    Some(runs)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Params;
    use crate::stages::{components, grid};
    use crate::test_util::{gauss, indexed, noisy_arc, noisy_polygon, Lcg};

    /// The corners of the axis-aligned square of side `side` from `(lo, lo)`, counter-clockwise.
    fn square(lo: f64, side: f64) -> [Point; 4] {
        let hi = lo + side;
        [
            Point::new(lo, lo),
            Point::new(hi, lo),
            Point::new(hi, hi),
            Point::new(lo, hi),
        ]
    }

    #[test]
    fn the_pieces_of_a_noisy_square_give_its_corners_from_a_rounded_curve() {
        let sq = square(0.3, 0.4);
        let sigma = 0.01;
        let pts = noisy_polygon(&sq, 4000, sigma, 7);
        let (g, c) = indexed(&pts);
        let index = PointIndex::new(&pts, &g, &c);
        // The current curve: a circle through the sides' middles region (corners cut by
        // 0.05 of the 0.2 half-side), in 160 vertices.
        let pos: Vec<Point> = (0..160)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / 160.0;
                let (x, y) = (t.cos(), t.sin());
                // A superellipse |x|^4 + |y|^4 = 1: straight-ish sides, rounded corners.
                let r = (x.abs().powi(4) + y.abs().powi(4)).powf(-0.25);
                Point::new(0.5 + 0.2 * r * x, 0.5 + 0.2 * r * y)
            })
            .collect();
        let verts: Vec<u32> = (0..160).collect();
        let fit = fit(&pos, &verts, true, &index, 3.0 * sigma, sigma, 1).unwrap();
        // Four sides, and maybe a short piece where the curve cuts a corner.
        assert!((4..=8).contains(&fit.pieces.len()), "{:?}", fit.pieces);
        assert!(
            (fit.sigma - sigma).abs() < 0.2 * sigma,
            "noise {}",
            fit.sigma
        );
        let found = corners(&pos, &verts, true, &fit.pieces, 25f64.to_radians());
        assert_eq!(found.len(), 4);
        for c in &found {
            let err = sq
                .iter()
                .map(|&q| q.dist(c.apex))
                .fold(f64::INFINITY, f64::min);
            assert!(
                err < 0.005,
                "apex {:?} is {err} from the nearest corner",
                c.apex
            );
            assert!(
                (c.turn.to_degrees() - 90.0).abs() < 5.0,
                "turn {}",
                c.turn.to_degrees()
            );
            // The evidence for a corner is overwhelming here.
            let ev = corner_evidence(&index, c, 0.15, 3.0 * sigma, sigma, 1, |_, _| true).unwrap();
            assert!(ev.against_smooth > 100.0 && ev.points > 500, "{ev:?}");
        }
    }

    #[test]
    fn a_round_bend_gives_no_evidence_for_a_corner() {
        // A quarter circle of radius 0.2 turning 90°, with the polygon vertex two pieces
        // would give it: the intersection of its end tangents.
        let sigma = 0.01;
        let pts = noisy_arc(
            Point::new(0.3, 0.3),
            0.2,
            std::f64::consts::FRAC_PI_2,
            2000,
            sigma,
            11,
        );
        let (g, c) = indexed(&pts);
        let index = PointIndex::new(&pts, &g, &c);
        let bend = PieceCorner {
            vertex: 0,
            apex: Point::new(0.5, 0.5),
            arm_a: Point::new(0.5, 0.4),
            arm_b: Point::new(0.4, 0.5),
            turn: std::f64::consts::FRAC_PI_2,
            dir_a: Point::new(0.0, 1.0),
            dir_b: Point::new(-1.0, 0.0),
            from: 0,
            to: 0,
        };
        let ev = corner_evidence(&index, &bend, 0.15, 3.0 * sigma, sigma, 1, |_, _| true).unwrap();
        assert!(ev.against_smooth < 0.0 && ev.points > 200, "{ev:?}");
        assert!(ev.for_rounding.unwrap() > 10.0, "{ev:?}");
    }

    #[test]
    fn a_filleted_corner_is_told_from_a_sharp_one() {
        // Two straight arms meeting at 90°, joined by an arc of radius 0.05 (straight flanks
        // that a cubic cannot follow over the reach, like a sine's crest), and the same arms
        // without the fillet.
        let sigma = 0.005;
        let shape = |rho: f64| -> Vec<Point> {
            let mut lcg = Lcg(5);
            let corner = Point::new(0.5, 0.5);
            let mut out = Vec::new();
            for i in 0..3000 {
                let s = 0.6 * i as f64 / 3000.0 - 0.3;
                // Arm a runs down the y axis into the corner, arm b out along x; the fillet
                // replaces the last `rho` of each.
                let p = if s <= -rho {
                    corner + Point::new(0.0, -s)
                } else if s >= rho {
                    corner + Point::new(s, 0.0)
                } else {
                    let t = (s + rho) / (2.0 * rho) * std::f64::consts::FRAC_PI_2;
                    let centre = corner + Point::new(rho, rho);
                    centre + Point::new(-t.cos(), -t.sin()) * rho
                };
                out.push(p + Point::new(gauss(&mut lcg, sigma), gauss(&mut lcg, sigma)));
            }
            out
        };
        let at = PieceCorner {
            vertex: 0,
            apex: Point::new(0.5, 0.5),
            arm_a: Point::new(0.5, 0.65),
            arm_b: Point::new(0.65, 0.5),
            turn: std::f64::consts::FRAC_PI_2,
            dir_a: Point::new(0.0, -1.0),
            dir_b: Point::new(1.0, 0.0),
            from: 0,
            to: 0,
        };
        let evidence = |pts: &[Point]| {
            let g = grid::build(pts, Point::new(1.0, 1.0), 60, 1 << 20).unwrap();
            let c = components::segment_with(&g, &Params::default(), 0.0);
            let index = PointIndex::new(pts, &g, &c);
            corner_evidence(&index, &at, 0.25, 3.0 * sigma, sigma, 1, |_, _| true).unwrap()
        };
        let sharp = evidence(&shape(0.0));
        let round = evidence(&shape(0.05));
        assert!(
            sharp.for_rounding.unwrap() < 10.0 && sharp.against_smooth > 10.0,
            "{sharp:?}"
        );
        assert!(round.for_rounding.unwrap() > 10.0, "{round:?}");
    }

    /// Moments of points along the polyline `corners` (closed), `per_unit` per unit length,
    /// with an alternating offset `wobble` across it, one bin per point.
    fn bins_along(corners: &[Point], per_unit: f64, wobble: f64) -> Vec<Moments> {
        let mut out = Vec::new();
        for (k, &a) in corners.iter().enumerate() {
            let b = corners[(k + 1) % corners.len()];
            let len = a.dist(b);
            let steps = (len * per_unit).round() as usize;
            let nrm = (b - a).normalized().unwrap().perp();
            for s in 0..steps {
                let t = s as f64 / steps as f64;
                let w = if s % 2 == 0 { wobble } else { -wobble };
                let mut m = Moments::default();
                m.add(a + (b - a) * t + nrm * w);
                out.push(m);
            }
        }
        out
    }

    #[test]
    fn a_square_splits_into_its_four_sides() {
        let sq = square(0.0, 1.0);
        let binned = bins_along(&sq, 40.0, 0.01);
        // Start in the middle of the first side, as the closed fit does.
        let order: Vec<usize> = (0..binned.len()).map(|o| (20 + o) % binned.len()).collect();
        let lambda = PARAMS_PER_PIECE * 1e-4 * (binned.len() as f64).ln();
        let lengths = vec![1.0 / 40.0; binned.len()];
        let runs = split(&binned, &lengths, &order, lambda, 0.1).unwrap();
        // Four breaks at the corners, plus the start; the sides are 40 bins each.
        // (The bin at a corner may go to either side.)
        let lens: Vec<usize> = runs.iter().map(|&(i, j)| j - i).collect();
        assert_eq!(lens.len(), 5, "{runs:?}");
        assert!(
            lens[0] + lens[4] == 40 && lens[1..4].iter().all(|l| l.abs_diff(40) <= 1),
            "{runs:?}"
        );
    }

    #[test]
    fn a_straight_run_stays_one_piece() {
        let line = [Point::new(0.0, 0.0), Point::new(3.0, 0.0)];
        let mut binned = bins_along(&line, 40.0, 0.01);
        binned.truncate(120);
        let order: Vec<usize> = (0..binned.len()).collect();
        let lambda = PARAMS_PER_PIECE * 1e-4 * (binned.len() as f64).ln();
        let lengths = vec![1.0 / 40.0; binned.len()];
        assert_eq!(
            split(&binned, &lengths, &order, lambda, 0.1).unwrap(),
            vec![(0, 120)]
        );
    }
}

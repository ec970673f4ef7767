//! Stage 10g — open ends joined across long gaps where the input points run along the join
//! (not in the paper; on by default).
//!
//! Where a curve's sampling thins out to the density of the outliers around it (a curve whose
//! density varies 10× along it, among 50–130 % outliers), its sparse stretches hold fewer
//! points per cell than Stage 3's background threshold: those cells are empty, the band breaks,
//! and whole sides of the curve are missing (the shared non-uniform rectangle with 130 %
//! outliers lost two sides and half of a third: Hausdorff 0.20). Stage 2b links sampling gaps
//! only where the samples stand out of an empty neighbourhood, and Stage 10b joins ends only
//! across a few cells; neither sees a stretch whose points are mixed into the background.
//!
//! This stage looks for those stretches from the curves that survived, with **all** the grid's
//! points (outliers included) and Stage 3's Poisson model of the background (`λ` points per
//! unit area). Every pair of free ends of open curves (the two ends of one curve included) is
//! a candidate, closest first. Each end has a line: a total-least-squares fit to the last
//! `max(6h, 8w)` of its curve, past the hook the medial axis often leaves in the last cell,
//! which is cut off (the join starts a cell inside). A curve shorter than that reach gives
//! its ends no direction and has no candidate ends (it can still be a fragment, below): a
//! hook of a few cells beside a sparse side of a non-uniform rectangle with 130 % outliers
//! drew the side's join towards it and off the side (0.013 → 0.079, topology lost, once the
//! hook was no longer folded into a loop by Stage 10b). Two shapes are fitted to the points:
//!
//! - **a corner**, where the ends' lines meet ahead of both at an interior angle between
//!   [`crate::stages::corners::CornerParams::min_angle_deg`] and [`MAX_CORNER_DEG`]: the
//!   corner is then moved, within [`CORNER_SEARCH`] corridor half-widths of the lines'
//!   intersection, to where its two legs run through the most points (the ends' directions,
//!   measured on a few cells of noisy curve, are off by a degree or two, a noise width or
//!   more at the corner of a long gap);
//! - **a smooth join**, where the ends face each other (neither points away from the other by
//!   more than [`U_TURN_DEG`] past square, so the two sides of a U-turn qualify): the cubic
//!   Bézier leaving each end along its line, its two arms (0 to 1.2 chords each,
//!   [`BEZIER_ARMS`]) chosen for the most points.
//!
//! Each is scored by its points within `w/2` less the background's share of that strip (so a
//! longer path gains nothing from the background alone), the corner's score raised by
//! [`SMOOTH_MARGIN`] standard deviations: straight arms whose lines meet ahead continue as a
//! corner unless a smooth join is clearly better.
//!
//! A shape must run through empty space: it may not cross a curve, nor pass within `w` of a
//! curve's vertex other than near its own two ends (and the hooks it cuts off); a curve lying
//! wholly within `2w` of it is a fragment of the stretch it restores, and is replaced by it.
//! Its evidence is counted in a corridor of half-width `w = max(2σ̂, h/2)` along it, leaving
//! out `max(h, 2w)` of arc at each end (less where the join is too short to count `2w` past
//! that, down to `w/2`: joins of 4–6 corridor half-widths were never tested, though Stage
//! 10b's end linking reaches only 4 cells), and only from points nearer to it than to any other
//! curve (points a curve already explains are not evidence for another beside it);
//! `μ = λ·2w·L` are expected of the background. The join is made when
//!
//! - the count (each bin of the coverage test below counted at most [`CLUMP_CAP`] times the
//!   median bin: a dense clump where the join meets another curve's points, a horse's hoof,
//!   is not evidence for the stretch between) is significant: `P(N ≥ n | μ)` (Chernoff
//!   bound `e^(−μ)·(eμ/n)^n`, conservative) at most [`GapParams::max_p`] shared among the
//!   candidate pairs (Bonferroni). The bound overstates the tail (2 nats at `n = 32, μ = 15`),
//!   but the level is not corrected for the search over shapes either (81 Béziers and 162
//!   corner positions per pair, the best taken): the exact tail in its place (nineteenth
//!   session) closed a non-uniform rectangle's sparsest corner among 50 % outliers (0.087 →
//!   0.018) and a non-uniform ellipse's among 130 % (0.071 → 0.027), and joined a glyph g's
//!   outline to its counter across 6.4× outliers (0.035 → 0.067): not kept;
//! - it is a curve's and not a slight excess: `n ≥` [`GapParams::min_excess`]`·μ`;
//! - the points lie all along it, not in a clump where it meets something: of bins of
//!   `max(2w, 2h)` of arc, at least [`GapParams::min_coverage`] hold more than the
//!   background's share of `μ` and at least [`EVEN_SHARE`] of the mean bin count (a curve's
//!   density varies slowly along one join; under the background alone a bin exceeds its mean
//!   about half the time).
//!
//! Where both shapes pass, the better-scored is taken unless the other leaves at least
//! [`UNCOVERED_MARGIN`] fewer bins uncovered (a corner cut across a round bend leaves the bins
//! at its apex empty). Each end is joined at most once. The join's vertices are placed every ½
//! cell along the shape; a corner's apex is kept in place by Stage 10f, like Stage 10b's.
//!
//! On clean data (`μ = 0`) the tests ask for points in nearly every bin, evenly; there the
//! stage rarely has anything to do (Stage 2b and 10b's end linking close sampling gaps), and
//! ends whose gap holds no points are never joined.
//!
//! **Measured** (issue 4's harness: the 51 shared cases with a truth and their 141 fresh
//! draws; 67 more draws of 10 cases; 88 draws of 11 shapes with 50 and 130 % outliers, 1 %
//! noise, uniform and 10×-varying density): the shared non-uniform rectangle with 130 %
//! outliers 0.201 → 0.019 with the right topology (its fresh draws 0.209 → 0.013 and
//! 0.222 → 0.024; the third draw's sparsest corner stays below the excess test, 0.191 →
//! 0.192), the glyph g with 6.4× outliers 0.124–0.178 → 0.035–0.126 on its three fresh
//! draws, a clean non-uniform glyph B's draw 0.033 → 0.028, nothing else of the 192 runs; of
//! the 88 outlier draws 15 better (non-uniform ellipses 0.118 → 0.014 and 0.114 → 0.033,
//! rectangles 0.198 → 0.013 and 0.155 → 0.015, a star 0.074 → 0.026, a sine 0.085 → 0.047,
//! all but the last rectangle with the right topology now), none worse by more than 0.1 %;
//! nothing changed on the 67 draws.
//!
//! Short joins (fifteenth session): a non-uniform serif S at its Stage-14 grid (d = 78) kept
//! two gaps in its sparse middle, whose joins between the ends' anchors were 5 and 8 cells
//! long (0.064 and 0.102) against the `2·skip + 2w = 0.108` the corridor needed; with the shorter skip both are
//! joined (0.0328 → 0.0104, one closed curve, topology right). On the rest of the harness
//! (the 192, 67 and 88 runs above, 80 random draws) three more runs changed by over 10 %: two
//! random non-uniform draws better (a 2.6 %-noise `hello` 0.130 → 0.107, 1.8 %-noise
//! concentric circles 0.068 → 0.047) and a draw of the 2 %-noise `&` worse, 0.043 → 0.057
//! (its Stage-14 grid moved, 66 → 83; its topology wrong either way).
//!
//! Corners behind an end (nineteenth session): where one curve stops at a corner and the
//! other's sampling gap runs up to it, the ends' lines meet at that end give or take the
//! lines' noise, and the test "ahead of both ends" threw away every such pair where they met
//! behind it (the non-uniform Hershey A of the shared cases: its right leg's sparse top, 0.068
//! long, missing below the apex, where the left leg ends). Now the lines may meet up to the
//! corner search's reach behind one end; the corner is then that end, and it is not searched
//! (the search slid it down the other curve, whose points fill both legs there, and the join
//! ran along that curve). The other end must lie at least the arc each end's evidence leaves
//! out (`max(h, 2w)`) before that corner: two fragments' ends side by side, their lines
//! crossing between them, got a notch (the non-uniform serif S at d = 85, a tuned setting:
//! 0.0101 → 0.0203 without that guard). The A 0.0230 → 0.0152, its legs one curve now (the
//! truth has them as two strokes from the apex, so the scorer's curve count calls its
//! topology wrong); nothing else changed on the 427 runs of the harness above.
//!
//! **Cost**: the free ends are few (at most [`MAX_ENDS`], and at most [`MAX_SEARCHES`] pairs
//! searched, closest first). A search reads the grid cells within reach of its shapes, scores
//! 81 Béziers and 162 corner positions (a coarse lattice of steps of `w`, then quarter steps)
//! over at most [`SEARCH_POINTS`] of their points, and the evidence reads the cells along the
//! chosen shape: 0.09 s on a 22 000-point glyph with 6.4× outliers and 19 joins tested, 0.3 s
//! at 2.3 million points (a script with 130 % outliers), nothing where no curve has a free
//! end.

use crate::geom::{arc_lengths, line_intersection, Point};
use crate::stages::components::poisson_log_tail;
use crate::stages::corners::{dist2_polyline, end_tangent, fit_line};
use crate::stages::grid::OccupancyGrid;
use crate::stages::projection::{CurveSet, Joining};
use crate::stages::untangle::crosses;

/// Parameters of Stage 10g.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[non_exhaustive]
pub struct GapParams {
    /// Join open ends across long gaps on the input points' evidence. Default `true`.
    pub enabled: bool,
    /// Largest probability, shared among the candidate pairs (each is tested at
    /// `max_p / pairs`), that a corridor's count is the background's alone. Default `1e-3`.
    pub max_p: f64,
    /// Smallest ratio of the corridor's count to the background's expected count. Default
    /// 1.5: the curve adds at least half the background again.
    pub min_excess: f64,
    /// Smallest fraction of the corridor's bins holding more than their share of the
    /// background. Default 0.75 (about 0.5 under the background alone).
    pub min_coverage: f64,
}

impl Default for GapParams {
    fn default() -> Self {
        GapParams {
            enabled: true,
            max_p: 1e-3,
            min_excess: 1.5,
            min_coverage: 0.75,
        }
    }
}

/// What Stage 10g did.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GapReport {
    /// Candidate joins whose corridor was counted.
    pub tested: usize,
    /// Joins made.
    pub joined: usize,
    /// Of [`joined`](Self::joined), those round one corner.
    pub corners: usize,
    /// Curves lying wholly along a join, replaced by it.
    pub fragments: usize,
    /// Vertex ids of the joins' corners (kept in place by Stage 10f).
    #[serde(skip)]
    pub apexes: Vec<u32>,
}

/// Largest interior angle, degrees, of a corner join: a wider one is a smooth join's.
pub const MAX_CORNER_DEG: f64 = 150.0;

/// Ends looked at, at most (the closest pairs first): more free ends than this are a scatter
/// of pieces, not a few curves with gaps.
pub const MAX_ENDS: usize = 64;

/// Candidate pairs whose shapes are searched, at most (the closest first).
pub const MAX_SEARCHES: usize = 32;

/// A free end: its curve, the vertex, its outward tangent, and a point of the line the end's
/// stretch follows.
struct End {
    curve: usize,
    v: u32,
    t: Point,
    on: Point,
    /// The vertex the join starts from: the first at least a cell of arc inside (the
    /// medial axis's end hook is cut off), and how many vertices lie beyond it.
    anchor: u32,
    trim: usize,
}

/// The vertex at least `skip` of arc inside the end of `verts` (`first`: its first vertex),
/// stopping before a vertex shared with another curve and leaving two vertices, and how many
/// vertices lie beyond it.
fn anchor(pos: &[Point], inc: &[u32], verts: &[u32], first: bool, skip: f64) -> (u32, usize) {
    let n = verts.len();
    let at = |k: usize| verts[if first { k } else { n - 1 - k }];
    let mut acc = 0.0;
    let mut k = 0;
    while k + 2 < n && acc < skip && inc[at(k + 1) as usize] <= 2 {
        acc += pos[at(k) as usize].dist(pos[at(k + 1) as usize]);
        k += 1;
    }
    (at(k), k)
}

/// The vertices of an end's hook (beyond its anchor), end vertex included.
fn hook_of(verts: &[u32], e: &End) -> Vec<u32> {
    if verts.first() == Some(&e.v) {
        verts[..e.trim].to_vec()
    } else {
        verts[verts.len() - e.trim..].to_vec()
    }
}

/// The line an end's stretch follows: total least squares over the vertices from `skip` to
/// `reach` of arc from the end (past the hook the medial axis often leaves there), oriented
/// outwards; the end vertex's foot on it. Falls back to the chord tangent.
fn end_line(
    pos: &[Point],
    verts: &[u32],
    first: bool,
    skip: f64,
    reach: f64,
) -> Option<(Point, Point)> {
    let n = verts.len();
    let at = |k: usize| pos[verts[if first { k } else { n - 1 - k }] as usize];
    let e = at(0);
    let mut acc = 0.0;
    let mut pts = Vec::new();
    for k in 1..n {
        acc += at(k).dist(at(k - 1));
        if acc > reach {
            break;
        }
        if acc >= skip {
            pts.push(at(k));
        }
    }
    let chord = end_tangent(pos, verts, if first { 0 } else { n - 1 }, reach)?;
    let Some((c, dir)) = fit_line(&pts).filter(|_| pts.len() >= 4) else {
        return Some((chord, e));
    };
    let t = if dir.dot(chord) < 0.0 { -dir } else { dir };
    Some((t, c + t * (e - c).dot(t)))
}

/// Counts along a candidate.
#[derive(Debug)]
struct Evidence {
    n: usize,
    mu: f64,
    covered: usize,
    bins: usize,
}

/// A candidate join: the polyline from one end to the other, and the index of its corner
/// vertex if it has one.
#[derive(Clone, Debug)]
struct Join {
    poly: Vec<Point>,
    corner: Option<usize>,
    /// The corner is at one end's curve (see [`corner_join`]) and stays there: the search of
    /// [`place_corner`] would slide it along that curve, whose points fill both legs.
    pinned: bool,
}

/// Whether ends `ea`, `eb` (positions `pa`, `pb`) face each other: neither outward tangent
/// points away from the other end by more than [`U_TURN_DEG`] past square (two ends side by
/// side, pointing the same way, are the two sides of a U-turn).
fn facing(pa: Point, ea: &End, pb: Point, eb: &End) -> bool {
    let slack = -U_TURN_DEG.to_radians().sin();
    (pb - pa)
        .normalized()
        .is_some_and(|u| ea.t.dot(u) >= slack && eb.t.dot(-u) >= slack)
}

/// How far, degrees, past square to the line between them two ends may point for a smooth
/// join: the ends of a U-turn are square to it, give or take their lines' noise.
pub const U_TURN_DEG: f64 = 15.0;

/// The corner join: round the intersection of the ends' lines, where they meet ahead of both
/// ends at an interior angle of at least `min_angle_deg` (and not nearly straight). Where they
/// meet behind one end by at most `slack.0` (the corner search's reach), the corner starts at
/// that end: one curve stops at the corner and the other's sampling gap runs up to it (a
/// non-uniform Hershey A's sparse right leg below its apex), and the ends' lines, fitted on a
/// few cells of noisy curve, are off by a degree or two. The other end must then lie at least
/// `slack.1` (the arc each end's evidence leaves out) before the corner: two ends side by side,
/// their lines crossing between them, have no gap to bridge (a serif S's fragments at a fine
/// grid got a notch between them, 0.0101 → 0.0203).
fn corner_join(
    pa: Point,
    ea: &End,
    pb: Point,
    eb: &End,
    min_angle_deg: f64,
    slack: (f64, f64),
) -> Option<Join> {
    let (ta, tb) = (ea.t, eb.t);
    let c = line_intersection(ea.on, ta, eb.on, tb)?;
    let (sa, sb) = ((c - ea.on).dot(ta), (c - eb.on).dot(tb));
    let (behind, gap) = slack;
    // Ahead of both ends, or behind one of them within the slack.
    let (c, pinned) = match (sa > 0.0, sb > 0.0) {
        (true, true) => (c, false),
        (false, true) if sa >= -behind && sb >= gap => (ea.on, true),
        (true, false) if sb >= -behind && sa >= gap => (eb.on, true),
        _ => return None,
    };
    // Interior angle at the corner: between the legs back to the two ends.
    let angle = ta.dot(tb).clamp(-1.0, 1.0).acos().to_degrees();
    if angle < min_angle_deg || angle > MAX_CORNER_DEG {
        return None;
    }
    Some(Join {
        poly: vec![pa, c, pb],
        corner: Some(1),
        pinned,
    })
}

/// How far behind one end two ends' lines may meet for a corner at that end, and how far
/// before it the other end must then lie (see [`corner_join`]): the corner search's reach, and
/// the arc `max(h, 2w)` each end's evidence leaves out.
fn pin_slack(h: f64, w: f64) -> (f64, f64) {
    (CORNER_SEARCH * w, h.max(2.0 * w))
}

/// The cubic Bézier from `pa` leaving along `ta` to `pb` arriving along `−tb`, with arms of
/// `arm_a` and `arm_b` times the chord, as a polyline of [`BEZIER_SEGMENTS`] segments.
fn bezier(pa: Point, ta: Point, pb: Point, tb: Point, arm_a: f64, arm_b: f64) -> Vec<Point> {
    let c = pa.dist(pb);
    let (p1, p2) = (pa + ta * (arm_a * c), pb + tb * (arm_b * c));
    (0..=BEZIER_SEGMENTS)
        .map(|k| {
            let t = k as f64 / BEZIER_SEGMENTS as f64;
            let u = 1.0 - t;
            pa * (u * u * u) + p1 * (3.0 * u * u * t) + p2 * (3.0 * u * t * t) + pb * (t * t * t)
        })
        .collect()
}

/// A smooth join replaces a corner join only where its excess of points is larger by this
/// many standard deviations of the corner's count.
pub const SMOOTH_MARGIN: f64 = 2.0;

/// Segments of a smooth join's polyline.
const BEZIER_SEGMENTS: usize = 24;

/// Arm lengths, in chords, the smooth join's search tries (at each end): from a straight
/// join (0) to a half-turn (a semicircle's Bézier arms are ⅔ of its chord) and beyond.
pub const BEZIER_ARMS: [f64; 9] = [0.0, 0.15, 0.3, 0.45, 0.6, 0.75, 0.9, 1.05, 1.2];

/// The joins of ends `ea`, `eb`, the one through the most points first: the corner join with
/// its corner searched (see [`place_corner`]) and the smooth join with its two arms searched,
/// each scored by its points within `w/2` less the background's share of that strip (so a
/// longer path gains nothing from the background alone), the corner's raised by
/// [`SMOOTH_MARGIN`]; empty where neither shape fits.
#[allow(clippy::too_many_arguments)]
fn best_join(
    grid: &OccupancyGrid,
    points: &[Point],
    cells: &mut Cells,
    pa: Point,
    ea: &End,
    pb: Point,
    eb: &End,
    w: f64,
    background: f64,
    min_angle_deg: f64,
) -> Vec<Join> {
    let smooth = facing(pa, ea, pb, eb);
    let corner = corner_join(pa, ea, pb, eb, min_angle_deg, pin_slack(grid.h, w));
    if !smooth && corner.is_none() {
        return Vec::new();
    }
    let beziers: Vec<Vec<Point>> = if smooth {
        BEZIER_ARMS
            .iter()
            .flat_map(|&x| BEZIER_ARMS.iter().map(move |&y| (x, y)))
            .map(|(x, y)| bezier(pa, ea.t, pb, eb.t, x, y))
            .collect()
    } else {
        Vec::new()
    };
    // The points the searches can reach, thinned to at most SEARCH_POINTS.
    cells.clear();
    if let Some(j) = &corner {
        cells.add_near(grid, &j.poly, (CORNER_SEARCH + 1.0) * w);
    }
    for b in &beziers {
        cells.add_near(grid, b, w);
    }
    let mut near = Vec::new();
    for_points_in(grid, points, &cells.list, |q| near.push(q));
    cells.clear();
    let stride = near.len().div_ceil(SEARCH_POINTS).max(1);
    let near: Vec<Point> = near.into_iter().step_by(stride).collect();
    let count = |poly: &[Point]| {
        let len: f64 = poly.windows(2).map(|s| s[0].dist(s[1])).sum();
        let n = count_within(&near, poly, 0.5 * w) * stride;
        (n as f64, n as f64 - background.max(0.0) * w * len)
    };
    let excess = |poly: &[Point]| count(poly).1;
    // Each shape with its score; a corner's is raised by the margin.
    let mut shapes: Vec<(f64, Join)> = Vec::new();
    if let Some(mut j) = corner {
        if !j.pinned {
            place_corner(&near, &mut j.poly, w);
        }
        // Straight arms whose lines meet ahead continue as a corner unless a smooth join
        // beats it by more than the counts' Poisson spread.
        let (n, e) = count(&j.poly);
        shapes.push((e + SMOOTH_MARGIN * n.max(1.0).sqrt(), j));
    }
    if smooth {
        let mut best: Option<(f64, Vec<Point>)> = None;
        for poly in beziers {
            let e = excess(&poly);
            if best.as_ref().is_none_or(|b| e > b.0) {
                best = Some((e, poly));
            }
        }
        if let Some((e, poly)) = best {
            shapes.push((
                e,
                Join {
                    poly,
                    corner: None,
                    pinned: false,
                },
            ));
        }
    }
    shapes.sort_by(|x, y| y.0.total_cmp(&x.0));
    shapes.into_iter().map(|s| s.1).collect()
}

/// Arc position along `poly` and distance of `q` from it.
fn locate(poly: &[Point], cum: &[f64], q: Point) -> (f64, f64) {
    let mut best = (0.0, f64::INFINITY);
    for (k, w) in poly.windows(2).enumerate() {
        let t = q.segment_param(w[0], w[1]);
        let d = q.dist(w[0].lerp(w[1], t));
        if d < best.1 {
            best = (cum[k] + t * (cum[k + 1] - cum[k]), d);
        }
    }
    best
}

/// A set of grid cells, in the order they were added (a mark per cell of the grid, cleared
/// when the set is).
struct Cells {
    marked: Vec<bool>,
    list: Vec<usize>,
}

impl Cells {
    fn new(grid: &OccupancyGrid) -> Cells {
        Cells {
            marked: vec![false; grid.nx * grid.ny],
            list: Vec::new(),
        }
    }

    fn clear(&mut self) {
        for &c in &self.list {
            self.marked[c] = false;
        }
        self.list.clear();
    }

    /// Adds the cells within about `r` of the polyline `poly` (cells whose centre lies within
    /// `r` plus half a cell diagonal of a segment).
    fn add_near(&mut self, grid: &OccupancyGrid, poly: &[Point], r: f64) {
        let reach = r + 0.71 * grid.h;
        let segs: Vec<(Point, Point)> = if poly.len() == 1 {
            vec![(poly[0], poly[0])]
        } else {
            poly.windows(2).map(|s| (s[0], s[1])).collect()
        };
        for (a, b) in segs {
            let lo = Point::new(a.x.min(b.x), a.y.min(b.y)) - Point::new(r, r);
            let hi = Point::new(a.x.max(b.x), a.y.max(b.y)) + Point::new(r, r);
            let (i0, j0) = grid.cell_of(lo);
            let (i1, j1) = grid.cell_of(hi);
            for j in j0..=j1 {
                for i in i0..=i1 {
                    let c = grid.index(i, j);
                    if self.marked[c] {
                        continue;
                    }
                    let centre = grid.vertex_pos(i as f64 + 0.5, j as f64 + 0.5);
                    if centre.dist2_to_segment(a, b) <= reach * reach {
                        self.marked[c] = true;
                        self.list.push(c);
                    }
                }
            }
        }
    }
}

/// Calls `f` with every grid point in the cells of `cells`.
fn for_points_in(
    grid: &OccupancyGrid,
    points: &[Point],
    cells: &[usize],
    mut f: impl FnMut(Point),
) {
    for &c in cells {
        for &k in grid.points_in(c) {
            if let Some(&q) = points.get(k as usize) {
                f(q);
            }
        }
    }
}

/// How many of `pts` lie within `r` of the polyline `poly` (each segment's box, widened by
/// `r`, tested first: the searches score many shapes over the same points).
fn count_within(pts: &[Point], poly: &[Point], r: f64) -> usize {
    let r2 = r * r;
    let boxes: Vec<(Point, Point, Point, Point)> = poly
        .windows(2)
        .map(|s| {
            let lo = Point::new(s[0].x.min(s[1].x) - r, s[0].y.min(s[1].y) - r);
            let hi = Point::new(s[0].x.max(s[1].x) + r, s[0].y.max(s[1].y) + r);
            (lo, hi, s[0], s[1])
        })
        .collect();
    let Some((mut lo, mut hi)) = boxes.first().map(|b| (b.0, b.1)) else {
        return 0;
    };
    for b in &boxes {
        lo = Point::new(lo.x.min(b.0.x), lo.y.min(b.0.y));
        hi = Point::new(hi.x.max(b.1.x), hi.y.max(b.1.y));
    }
    pts.iter()
        .filter(|q| q.x >= lo.x && q.x <= hi.x && q.y >= lo.y && q.y <= hi.y)
        .filter(|q| {
            boxes.iter().any(|&(l, h, a, b)| {
                q.x >= l.x
                    && q.x <= h.x
                    && q.y >= l.y
                    && q.y <= h.y
                    && q.dist2_to_segment(a, b) <= r2
            })
        })
        .count()
}

/// The shape searches score at most this many points (every k-th of those near the shapes,
/// counts scaled by k): enough to place a join, and a bound on the search's cost at millions
/// of points.
pub const SEARCH_POINTS: usize = 3000;

/// Moves the corner of a one-corner join to where its legs run through the most of the points
/// `near`: the candidate corners lie on a lattice of steps of `w` within
/// [`CORNER_SEARCH`]`·w` of the tangent lines' intersection, then of quarter steps within `w`
/// of the best, each scored by the points within `w/2` of its two legs (the ends' tangents,
/// measured on a few cells of noisy curve, are off by a degree or two, which is a noise width
/// or more at the corner of a long gap).
fn place_corner(near: &[Point], poly: &mut [Point], w: f64) {
    if poly.len() != 3 {
        return;
    }
    let (pa, pb, c0) = (poly[0], poly[2], poly[1]);
    let score = |c: Point| count_within(near, &[pa, c, pb], 0.5 * w);
    // Coarse (steps of w over the whole reach), then fine (quarter steps round the best).
    let mut centre = c0;
    for (step, reach) in [(w, CORNER_SEARCH * w), (0.25 * w, w)] {
        let k = (reach / step).round() as i32;
        let mut best = (score(centre), 0i32, 0i32);
        for i in -k..=k {
            for j in -k..=k {
                let n = score(centre + Point::new(i as f64, j as f64) * step);
                // Ties go to the candidate nearest the centre.
                if n > best.0 || (n == best.0 && i * i + j * j < best.1 * best.1 + best.2 * best.2)
                {
                    best = (n, i, j);
                }
            }
        }
        centre += Point::new(best.1 as f64, best.2 as f64) * step;
    }
    poly[1] = centre;
}

/// A bin of a join's corridor counts as covered when it holds at least this fraction of the
/// mean bin count (and more than the background's share): a curve's density varies slowly
/// along a join, while points that clump at one end of it are another curve's.
pub const EVEN_SHARE: f64 = 0.25;

/// A bin of a join's corridor counts towards its evidence at most this many times the median
/// bin.
pub const CLUMP_CAP: f64 = 2.0;

/// A passing join of the worse score replaces the better-scored one when it leaves at least
/// this many fewer bins of its corridor uncovered.
pub const UNCOVERED_MARGIN: usize = 2;

/// Reach of the corner search of a one-corner join, in corridor half-widths.
pub const CORNER_SEARCH: f64 = 4.0;

/// Counts the points within `w` of `poly` off its first and last `skip` of arc that are
/// nearer to it than to every curve of `set` (but the `fragments` it would replace): points a
/// curve already explains are not evidence for another one beside it.
#[allow(clippy::too_many_arguments)]
fn evidence(
    grid: &OccupancyGrid,
    points: &[Point],
    cells: &mut Cells,
    set: &CurveSet,
    fragments: &[usize],
    poly: &[Point],
    w: f64,
    skip: f64,
    background: f64,
) -> Option<Evidence> {
    let cum = arc_lengths(poly, false);
    let len = *cum.last()?;
    // A join too short to leave out `skip` at both ends and still count `2w` leaves out less,
    // down to half the corridor's half-width.
    let skip = skip.min(0.5 * (len - 2.0 * w));
    if skip < 0.5 * w {
        return None;
    }
    let counted = len - 2.0 * skip;
    // The edges that can be nearer than the join to a point within w of it: within 2w.
    let near_poly = |a: Point, b: Point| {
        let d2 = poly
            .windows(2)
            .map(|s| {
                a.dist2_to_segment(s[0], s[1])
                    .min(b.dist2_to_segment(s[0], s[1]))
            })
            .fold(f64::INFINITY, f64::min);
        let d2 = poly
            .iter()
            .map(|&q| q.dist2_to_segment(a, b))
            .fold(d2, f64::min);
        d2 <= 4.0 * w * w
    };
    let edges: Vec<(Point, Point)> = set
        .curves
        .iter()
        .enumerate()
        .filter(|(ci, _)| !fragments.contains(ci))
        .flat_map(|(_, c)| c.edges())
        .map(|(x, y)| (set.vertices[x as usize], set.vertices[y as usize]))
        .filter(|&(a, b)| near_poly(a, b))
        .collect();
    let bin_len = (2.0 * w).max(2.0 * grid.h);
    let bins = ((counted / bin_len).floor() as usize).max(1);
    let mut per_bin = vec![0usize; bins];
    cells.clear();
    cells.add_near(grid, poly, w);
    for_points_in(grid, points, &cells.list, |q| {
        let (s, d) = locate(poly, &cum, q);
        if d <= w
            && s >= skip
            && s <= len - skip
            && edges.iter().all(|&(a, b)| q.dist_to_segment(a, b) >= d)
        {
            let b = (((s - skip) / counted) * bins as f64) as usize;
            per_bin[b.min(bins - 1)] += 1;
        }
    });
    let mu = background.max(0.0) * 2.0 * w * counted;
    // Each bin counts at most CLUMP_CAP times the median bin: a dense clump where the join
    // meets another curve's points is not evidence for the stretch between.
    let mut sorted = per_bin.clone();
    sorted.sort_unstable();
    let cap = (CLUMP_CAP * sorted[bins / 2] as f64).ceil() as usize;
    let n: usize = per_bin.iter().map(|&c| c.min(cap.max(1))).sum();
    let share = (mu / bins as f64).max(EVEN_SHARE * n as f64 / bins as f64);
    Some(Evidence {
        n,
        mu,
        covered: per_bin
            .iter()
            .filter(|&&c| c > 0 && c as f64 >= share)
            .count(),
        bins,
    })
}

/// Whether `poly` runs through empty space: it crosses no edge of `set`, and no vertex of
/// `set` lies within `w` of it except those within `skip` of its two ends and the ends'
/// hooks (`hooks`, cut off when the join is made). A curve that lies
/// wholly within `2w` of it, other than the ends' own (`own`), is a fragment of the stretch
/// the join restores rather than an obstacle: `Some` lists those, `None` is blocked.
fn clear_of_curves(
    set: &CurveSet,
    poly: &[Point],
    w: f64,
    skip: f64,
    own: [usize; 2],
    hooks: &[u32],
) -> Option<Vec<usize>> {
    let (pa, pb) = (poly[0], poly[poly.len() - 1]);
    let near_end = |q: Point| q.dist(pa) <= skip || q.dist(pb) <= skip;
    let hook = |v: u32| hooks.contains(&v);
    let dist2 = |q: Point| dist2_polyline(q, poly);
    let mut fragments = Vec::new();
    for (ci, c) in set.curves.iter().enumerate() {
        let crossing = c.edges().any(|(x, y)| {
            let (p, q) = (set.vertices[x as usize], set.vertices[y as usize]);
            !(hook(x) || hook(y) || near_end(p) || near_end(q))
                && poly.windows(2).any(|s| crosses(s[0], s[1], p, q))
        });
        let touching = crossing
            || c.verts.iter().any(|&v| {
                let q = set.vertices[v as usize];
                !hook(v) && !near_end(q) && dist2(q) <= w * w
            });
        if !touching {
            continue;
        }
        let inside = c
            .verts
            .iter()
            .all(|&v| dist2(set.vertices[v as usize]) <= 4.0 * w * w);
        if inside && !own.contains(&ci) {
            fragments.push(ci);
        } else {
            return None;
        }
    }
    Some(fragments)
}

/// The joined stretch: vertices every `step` along the join (its polyline's vertices kept).
/// Returns the interior vertices and the corner's index among them.
fn stretch(join: &Join, step: f64) -> (Vec<Point>, Option<usize>) {
    let poly = &join.poly;
    let mut out = Vec::new();
    let mut corner = None;
    for (k, seg) in poly.windows(2).enumerate() {
        if k > 0 {
            if join.corner == Some(k) {
                corner = Some(out.len());
            }
            out.push(seg[0]);
        }
        let len = seg[0].dist(seg[1]);
        let n = (len / step).ceil().max(1.0) as usize;
        for i in 1..n {
            out.push(seg[0].lerp(seg[1], i as f64 / n as f64));
        }
    }
    (out, corner)
}

/// Joins open ends of `set` across long gaps where the points of `grid` (unit-box `points`)
/// run along the join; `noise` is the noise width σ̂, `background` the outliers per unit area.
pub fn join_gaps(
    set: &CurveSet,
    grid: &OccupancyGrid,
    points: &[Point],
    noise: f64,
    background: f64,
    min_angle_deg: f64,
    p: &GapParams,
) -> (CurveSet, GapReport) {
    let mut report = GapReport::default();
    if !p.enabled {
        return (set.clone(), report);
    }
    let h = grid.h;
    let w = (2.0 * noise).max(0.5 * h);
    let skip = h.max(2.0 * w);
    let inc = set.incidence();
    let reach = (6.0 * h).max(8.0 * w);
    let mut ends = Vec::new();
    for (ci, first, v) in crate::stages::corners::free_ends(set, &inc) {
        let verts = &set.curves[ci].verts;
        // A curve shorter than an end line's reach gives its ends no direction (a hook of a
        // few cells beside a sparse stretch pointed its join away from the side it lies on);
        // it can still be a join's fragment.
        if set.length_of(verts) < reach {
            continue;
        }
        if let Some((t, on)) = end_line(&set.vertices, verts, first, h, reach) {
            let (anchor, trim) = anchor(&set.vertices, &inc, verts, first, h);
            ends.push(End {
                curve: ci,
                v,
                t,
                on,
                anchor,
                trim,
            });
        }
    }
    if ends.len() < 2 || ends.len() > MAX_ENDS {
        return (set.clone(), report);
    }
    let pos = |e: &End| set.vertices[e.anchor as usize];
    let mut candidates = Vec::new();
    for a in 0..ends.len() {
        for b in a + 1..ends.len() {
            let (ea, eb) = (&ends[a], &ends[b]);
            let (pa, pb) = (pos(ea), pos(eb));
            if facing(pa, ea, pb, eb)
                || corner_join(pa, ea, pb, eb, min_angle_deg, pin_slack(h, w)).is_some()
            {
                candidates.push((pa.dist(pb), a, b));
            }
        }
    }
    candidates.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)).then(x.2.cmp(&y.2)));

    let mut used = vec![false; ends.len()];
    // Curves a join has taken part in (as an end's or as an absorbed fragment).
    let mut touched = vec![false; set.curves.len()];
    let mut joins: Vec<(usize, usize, Join, Vec<usize>)> = Vec::new();
    // The level is shared among the candidate pairs (Bonferroni).
    let log_max = (p.max_p / candidates.len().max(1) as f64).ln();
    let mut cells = Cells::new(grid);
    let mut searches = 0;
    for (_, a, b) in candidates {
        if used[a] || used[b] {
            continue;
        }
        searches += 1;
        if searches > MAX_SEARCHES {
            break;
        }
        let (ea, eb) = (&ends[a], &ends[b]);
        let own = [ea.curve, eb.curve];
        let hooks: Vec<u32> = [ea, eb]
            .iter()
            .flat_map(|e| hook_of(&set.curves[e.curve].verts, e))
            .collect();
        let shapes = best_join(
            grid,
            points,
            &mut cells,
            pos(ea),
            ea,
            pos(eb),
            eb,
            w,
            background,
            min_angle_deg,
        );
        // Every shape that passes; the better-scored is taken unless another leaves at least
        // [`UNCOVERED_MARGIN`] fewer bins uncovered (a corner cut across a round bend leaves
        // the bins at its apex empty; one bin more or less is the sampling's noise).
        let mut chosen: Option<(usize, Join, Vec<usize>)> = None;
        for join in shapes {
            let poly = &join.poly;
            let Some(fragments) = clear_of_curves(set, poly, w, skip, own, &hooks)
                .filter(|f| f.iter().all(|&c| !touched[c]))
            else {
                continue;
            };
            let Some(ev) = evidence(
                grid, points, &mut cells, set, &fragments, poly, w, skip, background,
            ) else {
                continue;
            };
            report.tested += 1;
            let passes = poisson_log_tail(ev.n, ev.mu) <= log_max
                && ev.n as f64 >= p.min_excess * ev.mu
                && ev.covered as f64 >= p.min_coverage * ev.bins as f64;
            let uncovered = ev.bins - ev.covered;
            if passes
                && chosen
                    .as_ref()
                    .is_none_or(|c| uncovered + UNCOVERED_MARGIN <= c.0)
            {
                chosen = Some((uncovered, join, fragments));
            }
        }
        if let Some((_, join, fragments)) = chosen {
            used[a] = true;
            used[b] = true;
            for &c in own.iter().chain(&fragments) {
                touched[c] = true;
            }
            for (k, e) in ends.iter().enumerate() {
                if fragments.contains(&e.curve) {
                    used[k] = true;
                }
            }
            joins.push((a, b, join, fragments));
        }
    }
    if joins.is_empty() {
        return (set.clone(), report);
    }

    // Splice each join in: the stretch's vertices go to the pool; the curves are concatenated
    // (or closed) through them, following aliases as curves merge.
    let mut vertices = set.vertices.clone();
    let mut curves = Joining::new(set);
    for (a, b, join, fragments) in joins {
        for c in fragments {
            curves.remove(c);
            report.fragments += 1;
        }
        let (ea, eb) = (&ends[a], &ends[b]);
        let (inner, corner) = stretch(&join, 0.5 * h);
        let base = vertices.len() as u32;
        vertices.extend(inner.iter().copied());
        let ids: Vec<u32> = (0..inner.len() as u32).map(|k| base + k).collect();
        let (ca, cb) = (curves.find(ea.curve), curves.find(eb.curve));
        if ca == cb {
            let Some(c) = curves.get_mut(ca) else {
                continue;
            };
            // The ends of one curve: their hooks cut off, it is closed through the stretch.
            let (last, first) = if c.verts.last() == Some(&ea.v) {
                (ea, eb)
            } else {
                (eb, ea)
            };
            if c.verts.len() <= last.trim + first.trim + 2 {
                vertices.truncate(base as usize);
                continue;
            }
            c.verts.truncate(c.verts.len() - last.trim);
            c.verts.drain(..first.trim);
            // The stretch runs a → b; the curve now ends at `last`'s anchor.
            if last.v == ea.v {
                c.verts.extend(ids.iter().copied());
            } else {
                c.verts.extend(ids.iter().rev().copied());
            }
            c.closed = true;
        } else {
            let Some((mut x, mut y)) = curves.take_facing(ca, ea.v, cb, eb.v) else {
                vertices.truncate(base as usize);
                continue;
            };
            if x.verts.len() <= ea.trim + 1 || y.verts.len() <= eb.trim + 1 {
                curves.put_back(ca, x, cb, y);
                vertices.truncate(base as usize);
                continue;
            }
            x.verts.truncate(x.verts.len() - ea.trim);
            x.verts.extend(ids.iter().copied());
            x.verts.extend(y.verts.drain(eb.trim..));
            curves.merged(ca, cb, x);
        }
        report.joined += 1;
        if let Some(k) = corner {
            report.corners += 1;
            report.apexes.push(base + k as u32);
        }
    }
    (
        CurveSet {
            vertices,
            curves: curves.into_curves(),
        },
        report,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stages::grid;
    use crate::stages::projection::CurveRef;
    use crate::test_util::{gauss, uniform_points, Lcg};

    /// `n` noisy samples, evenly spaced by arc length, of the open polyline `path`.
    fn noisy_path(path: &[Point], n: usize, sigma: f64, seed: u64) -> Vec<Point> {
        let lens: Vec<f64> = path.windows(2).map(|s| s[0].dist(s[1])).collect();
        let total: f64 = lens.iter().sum();
        let mut lcg = Lcg(seed);
        (0..n)
            .map(|i| {
                let mut s = total * (i as f64 + 0.5) / n as f64;
                let mut k = 0;
                while s > lens[k] {
                    s -= lens[k];
                    k += 1;
                }
                let p = path[k].lerp(path[k + 1], s / lens[k]);
                p + Point::new(gauss(&mut lcg, sigma), gauss(&mut lcg, sigma))
            })
            .collect()
    }

    /// Open curves along the straight runs `runs` (each from its first to its second point),
    /// vertices a hundredth apart.
    fn curves(runs: &[(Point, Point)]) -> CurveSet {
        let mut set = CurveSet::default();
        for (k, &(a, b)) in runs.iter().enumerate() {
            let n = (a.dist(b) / 0.01).round() as usize;
            let base = set.vertices.len() as u32;
            set.vertices
                .extend((0..=n).map(|i| a.lerp(b, i as f64 / n as f64)));
            set.curves.push(CurveRef {
                segment: k as u32,
                verts: (base..=base + n as u32).collect(),
                closed: false,
            });
        }
        set
    }

    const SIGMA: f64 = 0.005;
    /// Outliers per unit area (the box is the unit square).
    const BACKGROUND: usize = 3000;

    fn run(set: &CurveSet, pts: &[Point]) -> (CurveSet, GapReport) {
        let g = grid::build(pts, Point::new(1.0, 1.0), 50, 1 << 20).unwrap();
        join_gaps(
            set,
            &g,
            pts,
            SIGMA,
            BACKGROUND as f64,
            25.0,
            &GapParams::default(),
        )
    }

    fn l_curves() -> CurveSet {
        curves(&[
            (Point::new(0.8, 0.2), Point::new(0.5, 0.2)),
            (Point::new(0.2, 0.8), Point::new(0.2, 0.5)),
        ])
    }

    #[test]
    fn a_sparse_corner_among_outliers_is_joined_round_its_corner() {
        // An L sampled at 100 points per unit length among 3000 outliers per unit area (60
        // per unit length in the corridor): the two curves stop short of the corner.
        let corner = Point::new(0.2, 0.2);
        let l = [Point::new(0.8, 0.2), corner, Point::new(0.2, 0.8)];
        let mut pts = noisy_path(&l, 120, SIGMA, 3);
        pts.extend(uniform_points(BACKGROUND, 1.0, 4));
        let (out, report) = run(&l_curves(), &pts);
        assert_eq!((report.joined, report.corners), (1, 1), "{report:?}");
        assert_eq!(out.curves.len(), 1);
        let apex = out.vertices[report.apexes[0] as usize];
        assert!(apex.dist(corner) < 3.0 * SIGMA, "{apex:?}");
        // The joined curve runs from one far end to the other.
        let c = &out.curves[0];
        let ends = [c.verts[0], c.verts[c.verts.len() - 1]].map(|v| out.vertices[v as usize]);
        assert!(
            ends.iter().any(|e| e.dist(l[0]) < 1e-9) && ends.iter().any(|e| e.dist(l[2]) < 1e-9)
        );
    }

    #[test]
    fn a_gap_up_to_another_curves_end_is_joined_at_that_end() {
        // An inverted V among outliers: the left leg's curve reaches the apex, the right
        // leg's stops halfway, and its line, fitted a little off the leg as on noisy points,
        // meets the left leg 0.02 below the apex, behind the left curve's end.
        let (apex, left, right) = (
            Point::new(0.5, 0.8),
            Point::new(0.2, 0.2),
            Point::new(0.8, 0.2),
        );
        let below = apex + (left - apex).normalized().unwrap() * 0.02;
        let stop = right.lerp(below, 0.5);
        let mut pts = noisy_path(&[left, apex, right], 134, SIGMA, 11);
        pts.extend(uniform_points(BACKGROUND, 1.0, 12));
        let set = curves(&[(left, apex), (right, stop)]);
        let (out, report) = run(&set, &pts);
        assert_eq!((report.joined, report.corners), (1, 1), "{report:?}");
        assert_eq!(out.curves.len(), 1);
        // The corner stays at the left curve's end: the search would have slid it down the
        // left leg, whose points fill both of its legs there.
        let corner = out.vertices[report.apexes[0] as usize];
        assert!(corner.dist(apex) < 1e-9, "{corner:?}");
        let c = &out.curves[0];
        let ends = [c.verts[0], c.verts[c.verts.len() - 1]].map(|v| out.vertices[v as usize]);
        assert!(
            ends.iter().any(|e| e.dist(left) < 1e-9) && ends.iter().any(|e| e.dist(right) < 1e-9)
        );
    }

    #[test]
    fn a_corner_at_an_end_needs_a_gap_before_the_other_end() {
        let end = |on: Point, t: Point| End {
            curve: 0,
            v: 0,
            t: t.normalized().unwrap(),
            on,
            anchor: 0,
            trim: 0,
        };
        let slack = (0.04, 0.02);
        // The lines cross 0.0016 behind the first end: 0.1 before the second, a corner
        // pinned at the first end; 0.012 before it (two ends side by side), none.
        let a = end(Point::new(0.5, 0.5), Point::new(1.0, 0.0));
        let dir = Point::new(-0.548, -0.836);
        let cross = Point::new(0.4984, 0.5);
        for (back, pinned) in [(0.1, true), (0.012, false)] {
            let b = end(cross - dir.normalized().unwrap() * back, dir);
            let (pa, pb) = (a.on, b.on);
            let join = corner_join(pa, &a, pb, &b, 25.0, slack);
            assert_eq!(join.is_some(), pinned, "{back}");
            if let Some(j) = join {
                assert!(j.pinned && j.poly[1] == a.on, "{j:?}");
            }
            // Without the gap bound both are pinned.
            assert!(corner_join(pa, &a, pb, &b, 25.0, (0.04, 0.0)).is_some_and(|j| j.pinned));
        }
        // Ahead of both ends: the lines' intersection, not pinned.
        let b = end(Point::new(0.75, 0.8), dir);
        let j = corner_join(Point::new(0.45, 0.5), &a, b.on, &b, 25.0, slack).unwrap();
        assert!(!j.pinned && j.poly[1].dist(a.on) > 0.04);
    }

    #[test]
    fn ends_are_not_joined_across_background_alone() {
        // The same curves and outliers, but no samples in the gap.
        let mut pts = noisy_path(&[Point::new(0.8, 0.2), Point::new(0.5, 0.2)], 30, SIGMA, 3);
        pts.extend(noisy_path(
            &[Point::new(0.2, 0.5), Point::new(0.2, 0.8)],
            30,
            SIGMA,
            5,
        ));
        pts.extend(uniform_points(BACKGROUND, 1.0, 4));
        let (out, report) = run(&l_curves(), &pts);
        assert_eq!(report.joined, 0, "{report:?}");
        assert_eq!(out, l_curves());
    }

    #[test]
    fn a_round_gap_is_joined_smoothly_along_its_points() {
        // Two parallel curves whose points turn round a half-circle of radius 0.2 to the right.
        let (centre, r) = (Point::new(0.6, 0.5), 0.2);
        let arc: Vec<Point> = (0..=32)
            .map(|k| {
                let t = -std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * k as f64 / 32.0;
                centre + Point::new(t.cos(), t.sin()) * r
            })
            .collect();
        let mut pts = noisy_path(&arc, 100, SIGMA, 7);
        pts.extend(uniform_points(BACKGROUND, 1.0, 8));
        let set = curves(&[
            (Point::new(0.2, 0.3), Point::new(0.6, 0.3)),
            (Point::new(0.2, 0.7), Point::new(0.6, 0.7)),
        ]);
        let (out, report) = run(&set, &pts);
        assert_eq!((report.joined, report.corners), (1, 0), "{report:?}");
        assert_eq!(out.curves.len(), 1);
        let worst = out.curves[0]
            .verts
            .iter()
            .map(|&v| out.vertices[v as usize])
            .filter(|p| p.x > 0.6)
            .map(|p| (p.dist(centre) - r).abs())
            .fold(0.0, f64::max);
        assert!(worst < 3.0 * SIGMA, "{worst}");
    }

    #[test]
    fn a_short_gap_along_its_points_is_joined() {
        // One straight run sampled all along, no outliers, its curve broken a cell short of
        // where end linking reaches: the join between the ends' anchors is too short to leave
        // out `skip = max(h, 2w)` at both ends and count `2w`; it leaves out less.
        let line = [Point::new(0.1, 0.5), Point::new(0.9, 0.5)];
        let pts = noisy_path(&line, 400, SIGMA, 11);
        let set = curves(&[
            (Point::new(0.1, 0.5), Point::new(0.48, 0.5)),
            (Point::new(0.485, 0.5), Point::new(0.9, 0.5)),
        ]);
        let g = grid::build(&pts, Point::new(1.0, 1.0), 50, 1 << 20).unwrap();
        let (out, report) = join_gaps(&set, &g, &pts, SIGMA, 0.0, 25.0, &GapParams::default());
        assert_eq!((report.tested, report.joined), (1, 1), "{report:?}");
        assert_eq!(out.curves.len(), 1);
        // Without the samples in the gap, nothing joins it.
        let holed: Vec<Point> = pts
            .iter()
            .copied()
            .filter(|p| !(0.46..0.52).contains(&p.x))
            .collect();
        let g = grid::build(&holed, Point::new(1.0, 1.0), 50, 1 << 20).unwrap();
        let (out, report) = join_gaps(&set, &g, &holed, SIGMA, 0.0, 25.0, &GapParams::default());
        assert_eq!(report.joined, 0, "{report:?}");
        assert_eq!(out, set);
    }

    #[test]
    fn switched_off_it_returns_the_curves_as_they_are() {
        let corner = Point::new(0.2, 0.2);
        let mut pts = noisy_path(
            &[Point::new(0.8, 0.2), corner, Point::new(0.2, 0.8)],
            120,
            SIGMA,
            3,
        );
        pts.extend(uniform_points(BACKGROUND, 1.0, 4));
        let g = grid::build(&pts, Point::new(1.0, 1.0), 50, 1 << 20).unwrap();
        let p = GapParams {
            enabled: false,
            ..GapParams::default()
        };
        let (out, report) = join_gaps(&l_curves(), &g, &pts, SIGMA, BACKGROUND as f64, 25.0, &p);
        assert_eq!(out, l_curves());
        assert_eq!(report, GapReport::default());
    }
}

use super::Point;

/// A polyline in the plane, open or closed.
///
/// A closed polyline does **not** repeat its first vertex at the end; the closing edge from the
/// last vertex back to the first is implied by [`closed`](Self::closed).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Polyline {
    /// `true` when the last vertex connects back to the first.
    pub closed: bool,
    /// The vertices in order.
    pub points: Vec<Point>,
}

/// Whether the 2-opt move on the edges `a–b` and `c–d` of a vertex sequence (the vertices from
/// `b` to `c` visited the other way round, so that the edges become `a–c` and `b–d`) shortens
/// it by more than `rel` of the two edges' length. Stage 10c orders clean samples with it,
/// Stage 10d undoes self-crossings; requiring a strict gain keeps a sequence of moves from
/// cycling.
pub(crate) fn two_opt_shortens(a: Point, b: Point, c: Point, d: Point, rel: f64) -> bool {
    let before = a.dist(b) + c.dist(d);
    a.dist(c) + b.dist(d) < before - rel * before
}

/// Where the line through `p` along `d` meets the line through `q` along `e` (directions
/// need not be unit), or `None` when they are parallel to within 1e-9 (the cross product of
/// the directions). Stage 10b's corners and Stage 10e's polygons place their apexes with it.
pub(crate) fn line_intersection(p: Point, d: Point, q: Point, e: Point) -> Option<Point> {
    let den = d.cross(e);
    if den.abs() < 1e-9 {
        return None;
    }
    Some(p + d * ((q - p).cross(e) / den))
}

/// Cumulative arc length at each vertex of `points` (and, `closed`, back at the first): one
/// entry more than there are edges.
pub(crate) fn arc_lengths(points: &[Point], closed: bool) -> Vec<f64> {
    let n = points.len();
    let edges = if closed { n } else { n.saturating_sub(1) };
    let mut cum = Vec::with_capacity(edges + 1);
    cum.push(0.0);
    for k in 0..edges {
        let d = points[k].dist(points[(k + 1) % n]);
        cum.push(cum[k] + d);
    }
    cum
}

/// The point at arc length `s` along `points` (`cum` from [`arc_lengths`], at least one edge):
/// a closed polyline wraps an `s` outside `[0, total]`, an open one clamps it.
pub(crate) fn point_at_arc(points: &[Point], closed: bool, cum: &[f64], s: f64) -> Point {
    let edges = cum.len() - 1;
    let total = cum[edges];
    let s = if closed && total > 0.0 && !(0.0..=total).contains(&s) {
        s.rem_euclid(total)
    } else {
        s.clamp(0.0, total)
    };
    let e = cum
        .partition_point(|&c| c <= s)
        .saturating_sub(1)
        .min(edges - 1);
    let (a, b) = (points[e], points[(e + 1) % points.len()]);
    let len = cum[e + 1] - cum[e];
    let t = if len > 0.0 {
        ((s - cum[e]) / len).clamp(0.0, 1.0)
    } else {
        0.0
    };
    a.lerp(b, t)
}

impl Polyline {
    /// Creates a polyline.
    pub fn new(points: Vec<Point>, closed: bool) -> Self {
        Polyline { closed, points }
    }

    /// Number of edges (`n` for a closed polyline of `n ≥ 2` vertices, `n − 1` for an open one).
    pub fn edge_count(&self) -> usize {
        let n = self.points.len();
        match (self.closed, n) {
            (_, 0) | (_, 1) => 0,
            (true, _) => n,
            (false, _) => n - 1,
        }
    }

    /// The edges as `(start, end)` pairs, including the closing edge of a closed polyline.
    pub fn edges(&self) -> impl Iterator<Item = (Point, Point)> + '_ {
        let n = self.points.len();
        (0..self.edge_count()).map(move |i| (self.points[i], self.points[(i + 1) % n]))
    }

    /// Total length of all edges.
    pub fn length(&self) -> f64 {
        self.edges().map(|(a, b)| a.dist(b)).sum()
    }

    /// Signed area (positive for counter-clockwise); `0` for open polylines.
    pub fn signed_area(&self) -> f64 {
        if !self.closed {
            return 0.0;
        }
        0.5 * self.edges().map(|(a, b)| a.cross(b)).sum::<f64>()
    }
}

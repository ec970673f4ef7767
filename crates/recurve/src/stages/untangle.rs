//! Stage 10d — small self-crossings of the output curves undone (not in the paper; on by
//! default).
//!
//! The projection and refit move every vertex along its own normal by its own noisy amount,
//! and the corner and end stages splice new vertices in; where neighbouring vertices move past
//! each other the polyline doubles back and crosses itself within a cell or two. Measured on
//! the output of the 70 shared cases before this stage: 43 of 136 curves of four or more
//! vertices were not simple (shapely's `is_simple`), with 281 proper self-crossings; 265 of
//! them closed loops of under four cells of arc, the rest (10 to 85 cells: script letters'
//! loops, a noisy ampersand) are shapes. A self-crossing ring is an invalid polygon for GIS and
//! breaks CAD offsetting, however small the loop.
//!
//! Each curve is walked once per pass: for each edge, the edges that start within
//! [`UntangleParams::max_loop_cells`] cells of arc after it are tested for a proper crossing
//! (strict orientation signs), or for a contact (an end of one edge on the other to rounding;
//! collinear overlaps are such contacts) that visiting the vertices between them the other way
//! round shortens (the samples of a straight run taken out of order, which noise-free
//! interpolated curves showed). A tangle of edges `i` and `j` is undone by a 2-opt move: the
//! vertices `i+1..=j` are visited in reverse order. No vertex moves and none is dropped, so
//! junctions and restored corners stay where they are, and every move shortens the curve (so
//! no sequence of moves can cycle). Stage 10c's own `untangle` makes the same 2-opt move
//! (`geom::two_opt_shortens`) on clean samples, on any gain; here it is made on every
//! curve, but only where two edges cross or touch. Cutting the loop off at the crossing point
//! instead was tried first: it also dropped the tip of a narrow wedge whose restored arms
//! cross just short of the apex (noise-free glyph R, Hausdorff 0.0012 → 0.0039). Passes repeat
//! until one undoes nothing (at most [`MAX_PASSES`]). Cost O(V·k), k the vertices within the
//! bound of arc (no spatial index: only crossings within a bounded arc are looked for); 0.3 ms
//! at 1M input points.
//!
//! Measured after it on the same cases: 2 curves are not simple, the script and ampersand
//! loops above; the noise-free glyph R went 0.0012 → 0.0009 (its restored wedge corner had
//! crossed its own arm), no other score changed. On the 300 synthetic slices of the Python
//! package's Dask test it undoes 311 crossings.

use crate::geom::{two_opt_shortens, Point};
use crate::stages::projection::CurveSet;

/// Parameters of Stage 10d.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[non_exhaustive]
pub struct UntangleParams {
    /// Undo small self-crossings. Default `true`.
    pub enabled: bool,
    /// Largest arc, in cells, from the end of one crossing edge to the start of the other for
    /// the crossing to be undone. Default 4: above the 265 of 281 crossings of the shared
    /// cases' curves that were artefacts (at most 3.5 cells), below the smallest loop of a
    /// shape there (9.6 cells, a script letter).
    pub max_loop_cells: f64,
}

impl Default for UntangleParams {
    fn default() -> Self {
        UntangleParams {
            enabled: true,
            max_loop_cells: 4.0,
        }
    }
}

/// Passes over each curve at most (each pass undoes every crossing it meets).
pub const MAX_PASSES: usize = 8;

/// Whether the segments `a–b` and `c–d` cross properly (each one's ends strictly on both
/// sides of the other's line).
pub(crate) fn crosses(a: Point, b: Point, c: Point, d: Point) -> bool {
    let orient = |p: Point, q: Point, r: Point| (q - p).cross(r - p);
    orient(a, b, c) * orient(a, b, d) < 0.0 && orient(c, d, a) * orient(c, d, b) < 0.0
}

/// Whether the edges `a–b` and `c–d` of one curve, `c–d` later, are tangled: they cross
/// properly, or they touch (an end of one on the other, to rounding: a collinear overlap is
/// such a contact), and visiting `b..=c` the other way round makes the curve shorter by more
/// than rounding. Samples of a straight run visited out of order overlap that way (noise-free
/// interpolated curves showed it); a curve that touches itself at a vertex is not simple
/// either, and the coordinates' transform back to the input's units can turn the touch into
/// a crossing.
///
/// The shortening is required of crossings too: two crossing edges always shorten in exact
/// arithmetic, but four nearly collinear points can pass the orientation test both ways
/// round, and without it a 2-opt move and its inverse alternated for ever (a synthetic star,
/// found by the Python package's Dask test). Every move shortening the curve by more than
/// [`SHORTER_EPS`] of the two edges' length, no sequence of moves can cycle.
fn tangled(a: Point, b: Point, c: Point, d: Point) -> bool {
    if !two_opt_shortens(a, b, c, d, SHORTER_EPS) {
        return false;
    }
    crosses(a, b, c, d)
        || on_segment(c, a, b)
        || on_segment(d, a, b)
        || on_segment(a, c, d)
        || on_segment(b, c, d)
}

/// Moves per vertex and pass at most (see `uncross_one_pass`).
const MOVES_PER_VERTEX: usize = 4;

/// Relative shortening a move of [`tangled`] must reach: far above rounding.
const SHORTER_EPS: f64 = 1e-9;

/// Whether `p` lies on the segment `a–b` to rounding ([`CONTACT_EPS`] of the lengths'
/// product off its line, within its extent).
fn on_segment(p: Point, a: Point, b: Point) -> bool {
    let (ab, ap) = (b - a, p - a);
    let l2 = ab.dot(ab);
    if !(l2 > 0.0) {
        return false;
    }
    let t = ap.dot(ab);
    ab.cross(ap).abs() <= CONTACT_EPS * l2.sqrt() * ap.norm() && t >= 0.0 && t <= l2
}

/// Relative tolerance of [`on_segment`] (cross product against the lengths' product):
/// rounding only.
const CONTACT_EPS: f64 = 1e-9;

/// Undoes the self-crossings of every curve of `set` whose edges are at most `max_arc`
/// (unit-box length) of arc apart; returns how many were undone. Only the order of each
/// curve's vertices changes.
pub fn untangle(set: &mut CurveSet, max_arc: f64) -> usize {
    if !(max_arc > 0.0) {
        return 0;
    }
    let mut undone = 0;
    for ci in 0..set.curves.len() {
        for _ in 0..MAX_PASSES {
            match uncross_one_pass(set, ci, max_arc) {
                0 => break,
                k => undone += k,
            }
        }
    }
    undone
}

/// One pass over curve `ci`; returns the crossings undone.
fn uncross_one_pass(set: &mut CurveSet, ci: usize, max_arc: f64) -> usize {
    let closed = set.curves[ci].closed;
    let mut verts = std::mem::take(&mut set.curves[ci].verts);
    let n = verts.len();
    let edges = if closed { n } else { n.saturating_sub(1) };
    let mut undone = 0;
    if n >= if closed { 4 } else { 3 } {
        let mut i = 0;
        // Every move shortens the curve (see `tangled`), so the moves end; the budget only
        // bounds the time on adversarial input.
        while i < edges && undone < MOVES_PER_VERTEX * n {
            let pos = |verts: &[u32], k: usize| set.vertices[verts[k % n] as usize];
            let (a, b) = (pos(&verts, i), pos(&verts, i + 1));
            // Edges j = i+2, i+3, … starting within max_arc of arc after edge i's end; a
            // closed curve's last candidate is the edge before i.
            let last = if closed { i + n - 1 } else { edges };
            let mut arc = 0.0;
            let mut found = None;
            let mut j = i + 2;
            while j < last {
                arc += pos(&verts, j - 1).dist(pos(&verts, j));
                if arc > max_arc {
                    break;
                }
                if tangled(a, b, pos(&verts, j), pos(&verts, j + 1)) {
                    found = Some(j);
                    break;
                }
                j += 1;
            }
            let Some(j) = found else {
                i += 1;
                continue;
            };
            // 2-opt: the vertices i+1..=j (mod n) in reverse order.
            if j < n {
                verts[i + 1..=j].reverse();
            } else {
                // Wraps past a closed curve's first vertex: start the curve at i+1 first.
                verts.rotate_left(i + 1);
                verts[..=j - i - 1].reverse();
                i = n - 1;
            }
            undone += 1;
            // Edge i has a new end; look at it again.
        }
    }
    set.curves[ci].verts = verts;
    undone
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stages::projection::CurveRef;

    fn set_of(points: &[(f64, f64)], closed: bool) -> CurveSet {
        CurveSet {
            vertices: points.iter().map(|&(x, y)| Point::new(x, y)).collect(),
            curves: vec![CurveRef {
                segment: 1,
                verts: (0..points.len() as u32).collect(),
                closed,
            }],
        }
    }

    fn is_simple(set: &CurveSet) -> bool {
        let c = &set.curves[0];
        let e: Vec<(Point, Point)> = c
            .edges()
            .map(|(a, b)| (set.vertices[a as usize], set.vertices[b as usize]))
            .collect();
        (0..e.len()).all(|i| (i + 1..e.len()).all(|j| !crosses(e[i].0, e[i].1, e[j].0, e[j].1)))
    }

    #[test]
    fn a_back_step_on_a_line_is_undone_and_keeps_its_vertices() {
        // A straight run whose second and third vertices moved past each other: the third
        // edge crosses the first.
        let mut s = set_of(
            &[(0.0, 0.0), (1.2, 0.0), (1.1, 0.1), (1.0, -0.1), (2.0, 0.0)],
            false,
        );
        assert!(!is_simple(&s));
        assert_eq!(untangle(&mut s, 1.0), 1);
        assert!(is_simple(&s));
        assert_eq!(s.curves[0].verts, vec![0, 2, 1, 3, 4]);
        assert_eq!(s.vertices.len(), 5);
    }

    #[test]
    fn crossings_further_apart_than_the_bound_stay() {
        // The crossing edges are ≈ 0.14 of arc apart.
        let mut s = set_of(
            &[(0.0, 0.0), (1.2, 0.0), (1.1, 0.1), (1.0, -0.1), (2.0, 0.0)],
            false,
        );
        assert_eq!(untangle(&mut s, 0.1), 0);
        assert_eq!(s.curves[0].verts, vec![0, 1, 2, 3, 4]);
    }

    #[test]
    fn a_crossing_across_a_closed_curves_start_is_undone() {
        // A unit square whose (0, 0) corner is a small loop: the edge from (0, 0.1) to
        // (0.2, −0.05) crosses the first edge, from (0.1, 0), at x = 0.133.
        let mut s = set_of(
            &[
                (0.1, 0.0),
                (1.0, 0.0),
                (1.0, 1.0),
                (0.0, 1.0),
                (0.0, 0.1),
                (0.2, -0.05),
            ],
            true,
        );
        assert!(!is_simple(&s));
        assert_eq!(untangle(&mut s, 0.2), 1);
        assert!(is_simple(&s));
        let c = &s.curves[0];
        assert!(c.closed);
        // Same vertices, the loop's two visited the other way round.
        assert_eq!(c.verts, vec![0, 5, 1, 2, 3, 4]);
    }

    #[test]
    fn samples_of_a_line_visited_out_of_order_are_put_in_order() {
        // x = 0, 3, 1, 2, 4 along y = 0: the run doubles back over itself.
        let mut s = set_of(
            &[(0.0, 0.0), (3.0, 0.0), (1.0, 0.0), (2.0, 0.0), (4.0, 0.0)],
            false,
        );
        assert!(untangle(&mut s, 10.0) >= 1);
        let xs: Vec<f64> = s.curves[0]
            .verts
            .iter()
            .map(|&v| s.vertices[v as usize].x)
            .collect();
        assert_eq!(xs, vec![0.0, 1.0, 2.0, 3.0, 4.0]);
        // A straight run in order and a sharp V are left alone.
        let mut s = set_of(&[(0.0, 0.0), (1.0, 0.0), (2.0, 0.0), (3.0, 0.0)], false);
        assert_eq!(untangle(&mut s, 10.0), 0);
        let mut s = set_of(&[(0.0, 0.0), (2.0, 0.1), (0.0, 0.2), (2.0, 0.3)], false);
        assert_eq!(untangle(&mut s, 10.0), 0);
    }

    #[test]
    fn a_curve_touching_itself_at_a_vertex_is_undone() {
        // The fourth vertex lies on the first edge.
        let mut s = set_of(
            &[(0.0, 0.0), (2.0, 0.0), (2.0, 0.5), (1.0, 0.0), (1.0, -1.0)],
            false,
        );
        assert!(on_segment(
            Point::new(1.0, 0.0),
            Point::new(0.0, 0.0),
            Point::new(2.0, 0.0)
        ));
        assert_eq!(untangle(&mut s, 10.0), 1);
        assert_eq!(s.curves[0].verts, vec![0, 2, 1, 3, 4]);
    }

    #[test]
    fn nearly_collinear_edges_do_not_flip_back_and_forth() {
        // Four points of one straight run, nearly collinear (a synthetic star's edge): a move
        // and its inverse are never both allowed.
        let a = Point::new(0.9317518464577241, 0.5882907560814472);
        let b = Point::new(0.9019192609269162, 0.5878629448955661);
        let c = Point::new(0.8919653935176807, 0.5877202024632666);
        let d = Point::new(0.905171975576945, 0.5879095901221532);
        assert!(!tangled(a, b, c, d) || !tangled(a, c, b, d));
        let mut s = set_of(
            &[
                (1.0, 0.6),
                (a.x, a.y),
                (b.x, b.y),
                (c.x, c.y),
                (d.x, d.y),
                (0.8, 0.6),
            ],
            false,
        );
        let length = |s: &CurveSet| -> f64 {
            let v = &s.curves[0].verts;
            v.windows(2)
                .map(|w| s.vertices[w[0] as usize].dist(s.vertices[w[1] as usize]))
                .sum()
        };
        let before = length(&s);
        untangle(&mut s, 1.0);
        assert!(length(&s) <= before);
        // Settled: a second run finds nothing.
        assert_eq!(untangle(&mut s, 1.0), 0);
    }

    #[test]
    fn simple_curves_are_unchanged() {
        let mut s = set_of(&[(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)], true);
        let before = s.clone();
        assert_eq!(untangle(&mut s, 10.0), 0);
        assert_eq!(s.curves, before.curves);
        assert_eq!(s.vertices, before.vertices);
    }
}

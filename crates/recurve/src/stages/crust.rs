//! Stage 10c's fallback for samples too few for the grid: the NN-crust (not in the paper).
//!
//! The grid stages need several cells across every feature and several samples per cell;
//! a curve of a dozen samples has neither (the automatic `d` falls to 4–6 cells per side),
//! and the band breaks into pieces that τ removes: a noise-free 8-point square came out as
//! a tiny loop with 5 of its 8 points discarded, 10- and 12-point ellipses at 0.28–0.51 of
//! the diagonal. Samples that sparse are best joined directly. The NN-crust (Dey & Kumar,
//! *A simple provable algorithm for curve reconstruction*, SODA 1999) joins every sample to
//! its nearest neighbour and to its nearest "half neighbour" (the nearest sample on the other
//! side of it, at more than 90° from the nearest neighbour's direction); for samples dense
//! enough relative to the local feature size (ε < 1/3) the edges are exactly the curves'
//! polygons, open or closed.
//!
//! [`nn_crust`] returns `None` when a sample gets more than two edges (no such sampling: the
//! samples are noisy or two curves come too close), and the pipeline then keeps the grid's
//! result. Cost O(n log n) (a k-d tree; k-nearest queries, k ≤ 16).

use crate::geom::kdtree::KdTree;
use crate::geom::Point;
use crate::stages::projection::{CurveRef, CurveSet};

/// Neighbours searched for the half neighbour.
const K: usize = 16;

/// The NN-crust of `points` as curves through all of them (module doc); `None` when some
/// sample gets more than two edges, or no curve has at least 3 samples.
pub fn nn_crust(points: &[Point]) -> Option<CurveSet> {
    let n = points.len();
    if n < 3 {
        return None;
    }
    let tree = KdTree::new(points.iter().map(|p| (p.x, p.y)));
    let mut edges: Vec<(u32, u32)> = Vec::with_capacity(2 * n);
    let mut buf = [(0.0f64, 0usize); K];
    for (i, &p) in points.iter().enumerate() {
        let got = tree.nearest(p.x, p.y, &mut buf[..K.min(n)]);
        // Neighbours in order of distance, without the point itself and its duplicates.
        let near: Vec<usize> = buf[..got]
            .iter()
            .filter(|&&(d2, j)| j != i && d2 > 0.0)
            .map(|&(_, j)| j)
            .collect();
        let Some(&q) = near.first() else {
            continue;
        };
        edges.push((i.min(q) as u32, i.max(q) as u32));
        let u = points[q] - p;
        if let Some(&r) = near.iter().find(|&&r| (points[r] - p).dot(u) < 0.0) {
            edges.push((i.min(r) as u32, i.max(r) as u32));
        }
    }
    edges.sort_unstable();
    edges.dedup();
    let mut adj: Vec<Vec<u32>> = vec![Vec::new(); n];
    for &(a, b) in &edges {
        adj[a as usize].push(b);
        adj[b as usize].push(a);
    }
    if adj.iter().any(|a| a.len() > 2) {
        return None;
    }
    // Trace the chains from their ends, then the loops that are left.
    let mut seen = vec![false; n];
    let mut curves = Vec::new();
    let trace = |start: usize, seen: &mut [bool]| -> Vec<u32> {
        let mut verts = vec![start as u32];
        seen[start] = true;
        let mut cur = start;
        while let Some(&next) = adj[cur].iter().find(|&&v| !seen[v as usize]) {
            seen[next as usize] = true;
            verts.push(next);
            cur = next as usize;
        }
        verts
    };
    for s in 0..n {
        if adj[s].len() == 1 && !seen[s] {
            let verts = trace(s, &mut seen);
            curves.push((verts, false));
        }
    }
    for s in 0..n {
        if adj[s].len() == 2 && !seen[s] {
            let verts = trace(s, &mut seen);
            curves.push((verts, true));
        }
    }
    let curves: Vec<CurveRef> = curves
        .into_iter()
        .filter(|(v, _)| v.len() >= 3)
        .map(|(verts, closed)| CurveRef {
            segment: 0,
            verts,
            closed,
        })
        .collect();
    if curves.is_empty() {
        return None;
    }
    Some(CurveSet {
        vertices: points.to_vec(),
        curves,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sparse_square_and_circle_become_their_polygons() {
        let square: Vec<Point> = [
            (0.0, 0.0),
            (0.5, 0.0),
            (1.0, 0.0),
            (1.0, 0.5),
            (1.0, 1.0),
            (0.5, 1.0),
            (0.0, 1.0),
            (0.0, 0.5),
        ]
        .iter()
        .map(|&(x, y)| Point::new(x, y))
        .collect();
        let c = nn_crust(&square).unwrap();
        assert_eq!(c.curves.len(), 1);
        assert!(c.curves[0].closed);
        assert_eq!(c.curves[0].verts.len(), 8);
        // Consecutive vertices are neighbours on the square (half a side apart).
        let v = &c.curves[0].verts;
        for k in 0..8 {
            let (a, b) = (square[v[k] as usize], square[v[(k + 1) % 8] as usize]);
            assert!((a.dist(b) - 0.5).abs() < 1e-12, "{a:?} {b:?}");
        }
        let circle: Vec<Point> = (0..12)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / 12.0;
                Point::new(t.cos(), 0.6 * t.sin())
            })
            .collect();
        let c = nn_crust(&circle).unwrap();
        assert_eq!(c.curves.len(), 1);
        assert!(c.curves[0].closed);
        assert_eq!(c.curves[0].verts.len(), 12);
    }

    #[test]
    fn an_open_polyline_stays_open_and_a_cluttered_one_is_refused() {
        let line: Vec<Point> = (0..10)
            .map(|k| Point::new(k as f64, 0.1 * (k as f64).sin()))
            .collect();
        let c = nn_crust(&line).unwrap();
        assert_eq!(c.curves.len(), 1);
        assert!(!c.curves[0].closed);
        assert_eq!(c.curves[0].verts.len(), 10);
        // Points scattered over a square: no curve, some point gets more than two edges.
        let mut lcg = crate::test_util::Lcg(99);
        let cloud: Vec<Point> = (0..200)
            .map(|_| Point::new(lcg.next_f64(), lcg.next_f64()))
            .collect();
        assert!(nn_crust(&cloud).is_none());
    }
}

//! Stage 6 — the skeleton: Voronoi diagram of the smoothed contour vertices restricted to the
//! segment (paper §4.1, Figs. 4–5).
//!
//! The paper uses Fortune's sweep. We compute the Delaunay triangulation with exact predicates
//! (`spade`) and take its dual: Voronoi vertex = circumcentre of a triangle, Voronoi edge = two
//! triangles sharing a Delaunay edge; hull (infinite) edges are dropped. An edge is kept iff
//! **both** endpoints lie inside the outer contour and outside every hole — one even-odd test
//! against all polygons of the segment ((ambiguity) the paper only speaks of deleting edges
//! "whose endpoints locate inside the inner boundaries"). Grid boundaries have many cocircular
//! quadruples whose circumcentres coincide: Voronoi vertices closer than `ε = 10⁻³·h` are
//! merged and zero-length or duplicate edges dropped. Each vertex's radius is its circumradius,
//! which by the empty-circle property is the distance to the nearest boundary vertex: the
//! "maximal inscribed circle" of Stage 9.
//!
//! The even-odd test buckets the polygon edges by grid row and counts crossings of a ray to +x
//! with the exact `orient2d` predicate, so it costs O(edges per row) instead of O(B).
//! Cost O(B log B) per segment.

use crate::error::InvariantError;
use crate::geom::{Graph, Point};
use crate::params::SkeletonParams;
use crate::stages::grid::OccupancyGrid;
use crate::stages::smooth::{SegmentPolygons, SmoothedBoundaries};
use spade::{DelaunayTriangulation, Point2, Triangulation};

/// The skeleton of one segment.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct SegmentSkeleton {
    /// Segment id.
    pub segment: u32,
    /// The restricted Voronoi graph with inscribed radii.
    pub graph: Graph,
}

/// Output of Stage 6 (and, pruned, of Stage 7).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Skeleton {
    /// One graph per segment, in segment order.
    pub segments: Vec<SegmentSkeleton>,
}

impl Skeleton {
    /// Total number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.segments.iter().map(|s| s.graph.len()).sum()
    }

    /// Checks every graph.
    pub fn validate(&self) -> Result<(), InvariantError> {
        for s in &self.segments {
            s.graph.validate().map_err(|m| {
                InvariantError::new("skeleton", format!("segment {}: {m}", s.segment))
            })?;
        }
        Ok(())
    }
}

/// Even-odd point-in-polygon test against a set of closed polygons, edges bucketed by row.
pub struct RowIndex {
    y0: f64,
    inv_h: f64,
    rows: Vec<Vec<(Point, Point)>>,
}

impl RowIndex {
    /// Buckets the edges of `polys` into rows of height `h` starting at `y0`.
    pub fn new<'a>(polys: impl Iterator<Item = &'a [Point]> + Clone, h: f64) -> RowIndex {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in polys.clone() {
            for v in p {
                lo = lo.min(v.y);
                hi = hi.max(v.y);
            }
        }
        if !lo.is_finite() {
            return RowIndex {
                y0: 0.0,
                inv_h: 1.0,
                rows: Vec::new(),
            };
        }
        let inv_h = 1.0 / h;
        let nrows = ((hi - lo) * inv_h).floor() as usize + 1;
        let mut rows = vec![Vec::new(); nrows];
        for p in polys {
            let n = p.len();
            for k in 0..n {
                let (a, b) = (p[k], p[(k + 1) % n]);
                let r0 = ((a.y.min(b.y) - lo) * inv_h).floor() as usize;
                let r1 = (((a.y.max(b.y) - lo) * inv_h).floor() as usize).min(nrows - 1);
                for row in &mut rows[r0..=r1] {
                    row.push((a, b));
                }
            }
        }
        RowIndex {
            y0: lo,
            inv_h,
            rows,
        }
    }

    /// `true` when `q` is inside an odd number of polygons.
    pub fn contains(&self, q: Point) -> bool {
        let r = (q.y - self.y0) * self.inv_h;
        if !(r >= 0.0) || r as usize >= self.rows.len() {
            return false;
        }
        let c = |p: Point| robust::Coord { x: p.x, y: p.y };
        let mut inside = false;
        for &(a, b) in &self.rows[r as usize] {
            // Half-open rule: an edge counts when q.y is in [min y, max y).
            let (lo, hi) = if a.y <= b.y { (a, b) } else { (b, a) };
            if q.y < lo.y || q.y >= hi.y {
                continue;
            }
            // The ray to +x crosses the edge iff q is strictly left of the upward edge lo→hi.
            if robust::orient2d(c(lo), c(hi), c(q)) > 0.0 {
                inside = !inside;
            }
        }
        inside
    }
}

fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        let p = parent[parent[x as usize] as usize];
        parent[x as usize] = p;
        x = p;
    }
    x
}

/// Computes the restricted Voronoi skeleton of one segment.
pub fn segment_skeleton(sp: &SegmentPolygons, h: f64, p: &SkeletonParams) -> Graph {
    let mut sites: Vec<Point2<f64>> = Vec::new();
    for poly in &sp.polygons {
        sites.extend(poly.verts.iter().map(|v| Point2::new(v.x, v.y)));
    }
    let Ok(tri) = DelaunayTriangulation::<Point2<f64>>::bulk_load(sites) else {
        return Graph::default();
    };
    let index = RowIndex::new(sp.polygons.iter().map(|p| p.verts.as_slice()), h);

    // One candidate Voronoi vertex per inner face.
    let nf = tri.num_inner_faces();
    let mut center = Vec::with_capacity(nf);
    let mut radius = Vec::with_capacity(nf);
    let mut inside = Vec::with_capacity(nf);
    let mut face_slot = vec![u32::MAX; tri.all_faces().len()];
    for face in tri.inner_faces() {
        let cc = face.circumcenter();
        let c = Point::new(cc.x, cc.y);
        let v0 = face.vertices()[0].position();
        face_slot[face.fix().index()] = center.len() as u32;
        radius.push(c.dist(Point::new(v0.x, v0.y)));
        inside.push(c.is_finite() && index.contains(c));
        center.push(c);
    }
    // Dual edges between two inner faces with both circumcentres inside.
    let eps = p.merge_eps_cells * h;
    let mut parent: Vec<u32> = (0..center.len() as u32).collect();
    let mut edges = Vec::new();
    for e in tri.undirected_edges() {
        let d = e.as_directed();
        let (Some(f1), Some(f2)) = (d.face().as_inner(), d.rev().face().as_inner()) else {
            continue;
        };
        let (a, b) = (face_slot[f1.fix().index()], face_slot[f2.fix().index()]);
        if !(inside[a as usize] && inside[b as usize]) {
            continue;
        }
        if center[a as usize].dist(center[b as usize]) < eps {
            let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
            if ra != rb {
                parent[ra.max(rb) as usize] = ra.min(rb);
            }
        } else {
            edges.push([a, b]);
        }
    }
    // Renumber the representatives that carry edges.
    let mut map = vec![u32::MAX; center.len()];
    let mut g = Graph::default();
    let mut out_edges = Vec::with_capacity(edges.len());
    for [a, b] in edges {
        let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
        if ra == rb {
            continue;
        }
        for r in [ra, rb] {
            if map[r as usize] == u32::MAX {
                map[r as usize] = g.pos.len() as u32;
                g.pos.push(center[r as usize]);
                g.radius.push(radius[r as usize]);
            }
        }
        let (x, y) = (map[ra as usize], map[rb as usize]);
        out_edges.push([x.min(y), x.max(y)]);
    }
    out_edges.sort_unstable();
    out_edges.dedup();
    g.edges = out_edges;
    g
}

/// Computes the skeleton of every segment.
pub fn extract(
    smoothed: &SmoothedBoundaries,
    grid: &OccupancyGrid,
    p: &SkeletonParams,
) -> Skeleton {
    Skeleton {
        segments: smoothed
            .segments
            .iter()
            .map(|sp| SegmentSkeleton {
                segment: sp.segment,
                graph: segment_skeleton(sp, grid.h, p),
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stages::smooth::Polygon;

    fn circle(r: f64, n: usize, ccw: bool) -> Vec<Point> {
        (0..n)
            .map(|k| {
                let t = k as f64 / n as f64 * std::f64::consts::TAU * if ccw { 1.0 } else { -1.0 };
                Point::new(0.5 + r * t.cos(), 0.5 + r * t.sin())
            })
            .collect()
    }

    #[test]
    fn annulus_skeleton_is_a_loop_near_mid_radius() {
        let sp = SegmentPolygons {
            segment: 1,
            polygons: vec![
                Polygon {
                    verts: circle(0.4, 200, true),
                    is_outer: true,
                },
                Polygon {
                    verts: circle(0.3, 150, false),
                    is_outer: false,
                },
            ],
        };
        let g = segment_skeleton(&sp, 0.01, &SkeletonParams::default());
        g.validate().unwrap();
        assert!(g.len() > 50);
        let c = Point::new(0.5, 0.5);
        for (p, r) in g.pos.iter().zip(&g.radius) {
            let d = p.dist(c);
            assert!(d > 0.29 && d < 0.41, "vertex at radius {d}");
            assert!(*r < 0.06);
        }
        // Mostly a loop: every vertex has degree >= 1, and the graph has a cycle.
        assert!(g.edges.len() >= g.len());
        // After pruning (ξ = 5 cells of 0.01) and partition: exactly one closed loop, all of it
        // near the mid-radius 0.35.
        let skel = Skeleton {
            segments: vec![SegmentSkeleton {
                segment: 1,
                graph: g,
            }],
        };
        let pruned = crate::stages::prune::prune(&skel, 5.0, 0.01, 0.0);
        let paths = crate::stages::partition::partition(
            &pruned,
            &crate::params::PartitionParams::default(),
        );
        let closed: Vec<_> = paths.segments[0]
            .paths
            .iter()
            .filter(|p| p.closed)
            .collect();
        assert_eq!(closed.len(), 1, "{:?}", paths.segments[0].paths.len());
        let pg = &pruned.segments[0].graph;
        for &v in &closed[0].verts {
            let d = pg.pos[v as usize].dist(c);
            assert!((d - 0.35).abs() < 0.03, "loop vertex at radius {d}");
        }
    }

    #[test]
    fn row_index_even_odd() {
        let outer = circle(0.4, 64, true);
        let hole = circle(0.2, 32, false);
        let idx = RowIndex::new([outer.as_slice(), hole.as_slice()].into_iter(), 0.05);
        assert!(idx.contains(Point::new(0.5 + 0.3, 0.5)));
        assert!(!idx.contains(Point::new(0.5, 0.5)));
        assert!(!idx.contains(Point::new(0.95, 0.5)));
        assert!(!idx.contains(Point::new(0.5, 2.0)));
    }
}

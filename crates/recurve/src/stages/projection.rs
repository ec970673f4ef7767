//! Stage 9 — circular neighbouring projection (paper §4.4, Eqs. 4–5, Figs. 9–10).
//!
//! Each skeleton vertex `v_i` with inscribed radius `r_i` gathers the input points inside its
//! maximal inscribed circle, `CirNgbr(v_i) = {p : ‖p − v_i‖ < r_i}` (Eq. 4), projects them on the
//! line through `v_i` along the normal `n_i` and moves to the centroid of the projections
//! (Eq. 5). The extracted Eq. 5 lacks the final factor `n_i`; since Eq. 5 is linear in `p` it is
//! `v'_i = v_i + ((p̄ − v_i)·n_i) n_i` with `p̄` the plain centroid (ALGORITHM.md Stage 9), so
//! only the count and coordinate sum of the neighbourhood are needed. `n_i` is the normal of the
//! bisector line, `perp(unit(u1 − u0))` with `u0`, `u1` the unit vectors to the neighbours,
//! which stays defined on straight runs; at an open end it is the perp of the single edge.
//!
//! **Branch roots (Fig. 10):** when pruned branches hang from `v_i`, the neighbourhood is the
//! union of the circles of `v_i` and of every attached vertex (each point counted once).
//!
//! (our choice) The points are the input after outlier-segment removal; vertices where three or
//! more paths meet are left for Stage 10; an empty neighbourhood keeps `v_i`; all vertices are
//! updated simultaneously from their original positions.
//!
//! **Deviation (ALGORITHM.md §5.9), default on:** before projecting, every path is resampled at
//! [`PartitionParams::resample_cells`](crate::params::PartitionParams::resample_cells) (½ cell)
//! with linearly interpolated radii: raw Voronoi vertices cluster, giving near-zero edges whose
//! normals are undefined in Stage 10. Path ends (possibly shared junctions) are kept exactly and
//! attached circles go to the resampled vertex nearest to their root.
//!
//! The grid is the spatial index: the points of the cells overlapping a circle's bounding box
//! are tested. Cost O(Σ |cells in the box| + |points tested|).

use rayon::prelude::*;

use crate::error::InvariantError;
use crate::geom::Point;
use crate::stages::components::Components;
use crate::stages::grid::OccupancyGrid;
use crate::stages::medial_axis::Skeleton;
use crate::stages::partition::Paths;
use crate::stages::prune::PrunedSkeleton;

/// Curves as index lists into one shared vertex pool, so that paths meeting at a junction
/// share that vertex (Stages 9–10).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CurveSet {
    /// Vertex positions (unit-box coordinates).
    pub vertices: Vec<Point>,
    /// The curves.
    pub curves: Vec<CurveRef>,
}

/// One curve of a [`CurveSet`].
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CurveRef {
    /// Segment the curve came from.
    pub segment: u32,
    /// Indices into [`CurveSet::vertices`]; a closed curve does not repeat its first vertex.
    pub verts: Vec<u32>,
    /// `true` for a closed curve.
    pub closed: bool,
}

impl CurveRef {
    /// The curve's edges as pairs of vertex indices, in order (a closed curve's last edge
    /// back to its first vertex included).
    pub fn edges(&self) -> impl Iterator<Item = (u32, u32)> + '_ {
        let n = self.verts.len();
        let m = if self.closed { n } else { n.saturating_sub(1) };
        (0..m).map(move |k| (self.verts[k], self.verts[(k + 1) % n]))
    }
}

impl CurveSet {
    /// Length of the open polyline through those of the vertices `verts` that are at least
    /// `gap` apart (greedily from the first; the last always): the length of the curve the
    /// vertices follow, without the wiggles of their noise within `gap`.
    pub fn coarse_length_of(&self, verts: &[u32], gap: f64) -> f64 {
        let Some((&last, rest)) = verts.split_last() else {
            return 0.0;
        };
        let mut kept = self.vertices[*verts.first().unwrap_or(&last) as usize];
        let mut total = 0.0;
        for &v in rest.iter().skip(1) {
            let q = self.vertices[v as usize];
            let d = q.dist(kept);
            if d >= gap {
                total += d;
                kept = q;
            }
        }
        total + kept.dist(self.vertices[last as usize])
    }

    /// Length of the open polyline through the vertices `verts` (indices into
    /// [`CurveSet::vertices`]).
    pub fn length_of(&self, verts: &[u32]) -> f64 {
        verts
            .windows(2)
            .map(|w| self.vertices[w[0] as usize].dist(self.vertices[w[1] as usize]))
            .sum()
    }

    /// Number of curve edges incident to each vertex.
    pub fn incidence(&self) -> Vec<u32> {
        let mut inc = vec![0u32; self.vertices.len()];
        for (a, b) in self.curves.iter().flat_map(CurveRef::edges) {
            inc[a as usize] += 1;
            inc[b as usize] += 1;
        }
        inc
    }

    /// Checks: indices in range, finite coordinates, ≥ 2 vertices per curve (≥ 3 if closed).
    pub fn validate(&self, stage: &'static str) -> Result<(), InvariantError> {
        if self.vertices.iter().any(|p| !p.is_finite()) {
            return Err(InvariantError::new(stage, "non-finite vertex"));
        }
        let n = self.vertices.len() as u32;
        for c in &self.curves {
            if c.verts.iter().any(|&v| v >= n) {
                return Err(InvariantError::new(stage, "vertex index out of range"));
            }
            if c.verts.len() < 2 || (c.closed && c.verts.len() < 3) {
                return Err(InvariantError::new(
                    stage,
                    format!("curve with {} vertices", c.verts.len()),
                ));
            }
        }
        Ok(())
    }
}

/// The curves of a [`CurveSet`] while their ends are joined (Stage 10b's end links, Stage
/// 10g's long gaps): a curve joined onto another moves into the survivor's slot, and its old
/// index follows it there.
pub(crate) struct Joining {
    curves: Vec<Option<CurveRef>>,
    alias: Vec<usize>,
}

impl Joining {
    pub(crate) fn new(set: &CurveSet) -> Joining {
        Joining {
            curves: set.curves.iter().cloned().map(Some).collect(),
            alias: (0..set.curves.len()).collect(),
        }
    }

    /// The slot that now holds what was curve `c`.
    pub(crate) fn find(&self, mut c: usize) -> usize {
        while self.alias[c] != c {
            c = self.alias[c];
        }
        c
    }

    /// The curve in slot `c`, unless it was removed.
    pub(crate) fn get_mut(&mut self, c: usize) -> Option<&mut CurveRef> {
        self.curves[c].as_mut()
    }

    /// Removes the curve in slot `c`.
    pub(crate) fn remove(&mut self, c: usize) {
        self.curves[c] = None;
    }

    /// Takes the curves of slots `ca` and `cb` (distinct), the first turned to end at `va` and
    /// the second to start at `vb`; `None`, both left in place, where they do not end there.
    pub(crate) fn take_facing(
        &mut self,
        ca: usize,
        va: u32,
        cb: usize,
        vb: u32,
    ) -> Option<(CurveRef, CurveRef)> {
        let (Some(mut x), Some(mut y)) = (self.curves[ca].take(), self.curves[cb].take()) else {
            return None;
        };
        if x.verts.first() == Some(&va) {
            x.verts.reverse();
        }
        if y.verts.last() == Some(&vb) {
            y.verts.reverse();
        }
        if x.verts.last() != Some(&va) || y.verts.first() != Some(&vb) {
            self.put_back(ca, x, cb, y);
            return None;
        }
        Some((x, y))
    }

    /// Puts back two curves [`take_facing`](Self::take_facing) took.
    pub(crate) fn put_back(&mut self, ca: usize, x: CurveRef, cb: usize, y: CurveRef) {
        self.curves[ca] = Some(x);
        self.curves[cb] = Some(y);
    }

    /// Stores `joined`, the curves of slots `ca` and `cb` made one, in slot `ca`.
    pub(crate) fn merged(&mut self, ca: usize, cb: usize, joined: CurveRef) {
        self.curves[ca] = Some(joined);
        self.alias[cb] = ca;
    }

    /// The curves left, in slot order.
    pub(crate) fn into_curves(self) -> Vec<CurveRef> {
        self.curves.into_iter().flatten().collect()
    }
}

/// Output of Stage 9: the initial curves, plus the skeleton curves they were projected from.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct InitialCurves {
    /// The (resampled) skeleton paths before projection.
    pub skeleton: CurveSet,
    /// Inscribed radius at each skeleton vertex.
    pub radius: Vec<f64>,
    /// The projected curves (same topology as `skeleton`).
    pub curves: CurveSet,
    /// Vertices with an empty neighbourhood (left in place).
    pub empty_neighbourhoods: usize,
}

/// A circle: centre and radius.
type Circle = (Point, f64);

/// A path sample before projection: position, radius and attached circles.
struct Sample {
    pos: Point,
    radius: f64,
    attached: Vec<(Point, f64)>,
}

/// Builds the resampled path polylines with their radii and attached circles.
fn build_samples(
    skel: &Skeleton,
    pruned: &PrunedSkeleton,
    paths: &Paths,
    spacing: f64,
) -> (CurveSet, Vec<f64>, Vec<Vec<Circle>>) {
    let mut set = CurveSet::default();
    let mut radius = Vec::new();
    let mut attached_out = Vec::new();
    for ((sp, ps), sk) in paths
        .segments
        .iter()
        .zip(&pruned.segments)
        .zip(&skel.segments)
    {
        let g = &ps.graph;
        let circles = |v: u32| -> Vec<(Point, f64)> {
            ps.attached[v as usize]
                .iter()
                .map(|&o| (sk.graph.pos[o as usize], sk.graph.radius[o as usize]))
                .collect()
        };
        // Shared pool ids for path ends (junctions can be shared).
        let mut end_id = std::collections::HashMap::new();
        let mut degree = vec![0u32; g.len()];
        for e in &g.edges {
            degree[e[0] as usize] += 1;
            degree[e[1] as usize] += 1;
        }
        for path in &sp.paths {
            let n = path.verts.len();
            let m = if path.closed { n } else { n - 1 };
            // Arc length along the raw path.
            let mut raw: Vec<u32> = path.verts.clone();
            if path.closed {
                raw.push(path.verts[0]);
            }
            let mut samples: Vec<Sample> = Vec::new();
            let mut ends: Vec<Option<u32>> = Vec::new(); // pool id for kept raw vertices
            for k in 0..m {
                let (a, b) = (raw[k], raw[k + 1]);
                let (pa, pb) = (g.pos[a as usize], g.pos[b as usize]);
                let (ra, rb) = (g.radius[a as usize], g.radius[b as usize]);
                if k == 0 {
                    samples.push(Sample {
                        pos: pa,
                        radius: ra,
                        attached: circles(a),
                    });
                    ends.push(Some(a));
                }
                let l = pa.dist(pb);
                let pieces = if spacing > 0.0 {
                    ((l / spacing).ceil() as usize).max(1)
                } else {
                    1
                };
                for s in 1..pieces {
                    let t = s as f64 / pieces as f64;
                    samples.push(Sample {
                        pos: pa.lerp(pb, t),
                        radius: ra + (rb - ra) * t,
                        attached: Vec::new(),
                    });
                    ends.push(None);
                }
                let last = k + 1 == m;
                if !(path.closed && last) {
                    // Attached circles of b go to b's own sample (the resampled vertex nearest to it).
                    samples.push(Sample {
                        pos: pb,
                        radius: rb,
                        attached: circles(b),
                    });
                    ends.push(Some(b));
                }
            }
            let mut verts = Vec::with_capacity(samples.len());
            for (k, s) in samples.into_iter().enumerate() {
                // Junctions and terminals (degree != 2) are shared by every path through them.
                let shared = ends[k].filter(|&v| degree[v as usize] != 2);
                let id = if let Some(raw_v) = shared {
                    *end_id.entry(raw_v).or_insert_with(|| {
                        set.vertices.push(s.pos);
                        radius.push(s.radius);
                        attached_out.push(Vec::new());
                        set.vertices.len() as u32 - 1
                    })
                } else {
                    set.vertices.push(s.pos);
                    radius.push(s.radius);
                    attached_out.push(Vec::new());
                    set.vertices.len() as u32 - 1
                };
                // Attached circles are recorded once per pool vertex.
                if attached_out[id as usize].is_empty() {
                    attached_out[id as usize] = s.attached;
                }
                verts.push(id);
            }
            set.curves.push(CurveRef {
                segment: sp.segment,
                verts,
                closed: path.closed,
            });
        }
    }
    (set, radius, attached_out)
}

/// Normal of the bisector line at vertex `k` of curve `c`.
pub(crate) fn vertex_normal(pos: &[Point], verts: &[u32], closed: bool, k: usize) -> Option<Point> {
    let n = verts.len();
    let p = |i: usize| pos[verts[i] as usize];
    let (prev, next) = if closed {
        (Some(p((k + n - 1) % n)), Some(p((k + 1) % n)))
    } else {
        (k.checked_sub(1).map(p), (k + 1 < n).then(|| p(k + 1)))
    };
    let v = p(k);
    match (prev, next) {
        (Some(a), Some(b)) => {
            let u0 = (a - v).normalized();
            let u1 = (b - v).normalized();
            match (u0, u1) {
                (Some(u0), Some(u1)) => (u1 - u0).normalized().map(Point::perp),
                (None, Some(u1)) => Some(u1.perp()),
                (Some(u0), None) => Some((-u0).perp()),
                _ => None,
            }
        }
        (None, Some(b)) => (b - v).normalized().map(Point::perp),
        (Some(a), None) => (v - a).normalized().map(Point::perp),
        _ => None,
    }
}

/// The input points (after outlier removal) with their grid index, for local queries.
///
/// Besides visiting the points of a disc one by one, it answers *moment* queries (count, first
/// and second moments of the points of a disc) from per-cell aggregates: a cell whose points'
/// bounding box lies inside the disc contributes its aggregate, one whose box lies outside
/// nothing, and only the cells the circle crosses are visited point by point. The result is
/// the same sum as the point-by-point one up to rounding, at a cost that grows with the disc's
/// perimeter rather than its area (written by hand: no spatial-index crate keeps such
/// aggregates).
///
/// The kept points are copied once, cell after cell (within a cell in input order, as
/// [`OccupancyGrid::points_in`] lists them), so every query streams contiguous memory instead
/// of following `order` to scattered input points. The visiting order, and so every sum, is
/// the same as through `order`. The indirection made nearly every point read a cache miss:
/// measured on the 4M-point glyph (one thread), refit 2.49 s → 1.00 s and projection 1.01 s →
/// 0.61 s; on 1M points refit 0.38 s → 0.21 s.
pub struct PointIndex<'a> {
    grid: &'a OccupancyGrid,
    /// Slot of each cell in `cells` (`u32::MAX`: void or empty).
    slot: Vec<u32>,
    /// Aggregates of the valid non-empty cells.
    cells: Vec<CellAggregate>,
    /// The kept points, grouped by cell in row-major cell order: cell aggregate `a` holds
    /// `points[a.start..a.end]`.
    points: Vec<Point>,
}

/// Count, bounding box and moments (about the box's lower-left corner) of one cell's points.
#[derive(Clone, Copy, Debug)]
struct CellAggregate {
    lo: Point,
    hi: Point,
    /// Range of the cell's points in [`PointIndex::points`].
    start: u32,
    end: u32,
    moments: Moments,
}

/// Count and first and second moments of a set of points about a reference point `q`:
/// `Σ 1`, `Σ (p − q)`, `Σ (p − q)(p − q)ᵀ`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Moments {
    /// Number of points.
    pub count: usize,
    /// `Σ (p − q)`.
    pub sum: Point,
    /// `Σ (p_x − q_x)²`.
    pub sxx: f64,
    /// `Σ (p_x − q_x)(p_y − q_y)`.
    pub sxy: f64,
    /// `Σ (p_y − q_y)²`.
    pub syy: f64,
}

/// Moments of the union of two disjoint point sets taken about the same reference.
impl std::ops::Add for Moments {
    type Output = Moments;
    fn add(self, o: Moments) -> Moments {
        Moments {
            count: self.count + o.count,
            sum: self.sum + o.sum,
            sxx: self.sxx + o.sxx,
            sxy: self.sxy + o.sxy,
            syy: self.syy + o.syy,
        }
    }
}

/// Moments of a set minus those of a subset of it, both about the same reference (prefix sums).
impl std::ops::Sub for Moments {
    type Output = Moments;
    fn sub(self, o: Moments) -> Moments {
        Moments {
            count: self.count - o.count,
            sum: self.sum - o.sum,
            sxx: self.sxx - o.sxx,
            sxy: self.sxy - o.sxy,
            syy: self.syy - o.syy,
        }
    }
}

impl Moments {
    /// Adds one point at offset `d = p − q`.
    #[inline]
    pub fn add(&mut self, d: Point) {
        self.count += 1;
        self.sum += d;
        self.sxx += d.x * d.x;
        self.sxy += d.x * d.y;
        self.syy += d.y * d.y;
    }

    /// Adds moments taken about a reference `o`, shifted to this set's reference `q`
    /// (`shift = o − q`).
    #[inline]
    fn add_shifted(&mut self, m: &Moments, shift: Point) {
        let c = m.count as f64;
        self.count += m.count;
        self.sum += m.sum + shift * c;
        self.sxx += m.sxx + 2.0 * shift.x * m.sum.x + c * shift.x * shift.x;
        self.sxy += m.sxy + shift.x * m.sum.y + shift.y * m.sum.x + c * shift.x * shift.y;
        self.syy += m.syy + 2.0 * shift.y * m.sum.y + c * shift.y * shift.y;
    }

    /// Total-least-squares line of the points: (centroid offset from `q`, unit normal, variance
    /// of the points across the line), or `None` for fewer than 3 points.
    pub fn line(&self) -> Option<(Point, Point, f64)> {
        if self.count < 3 {
            return None;
        }
        let n = self.count as f64;
        let m = self.sum / n;
        let cxx = self.sxx / n - m.x * m.x;
        let cxy = self.sxy / n - m.x * m.y;
        let cyy = self.syy / n - m.y * m.y;
        // The direction of largest spread is at angle θ; the normal is perpendicular to it.
        let theta = 0.5 * (2.0 * cxy).atan2(cxx - cyy);
        let normal = Point::new(-theta.sin(), theta.cos());
        let across = (cxx + cyy) * 0.5 - (((cxx - cyy) * 0.5).powi(2) + cxy * cxy).sqrt();
        Some((m, normal, across.max(0.0)))
    }

    /// Adds the points `p` of `pts` with `keep(p)`, at offsets `p − q`, in order.
    ///
    /// The callers pass the points of a cell that a query circle crosses, so whether a point
    /// is kept is a coin toss along them, and a branch on it was mispredicted about every
    /// other point (projection and refit spent most of their time there). Instead a first
    /// pass lists the kept points of a block without branching (the next slot is written
    /// whatever the test says and kept only when it passes), a second adds them, in order:
    /// the same terms in the same order, so the same sums. (Selecting the terms or weighting
    /// them by 0 and 1 did not help: the compiler turned the selection back into a branch.)
    /// Measured on the 4M-point glyph (one thread): refit 0.53–0.60 s → 0.34–0.38 s,
    /// projection 0.18–0.21 s → 0.13 s.
    #[inline]
    fn add_kept(&mut self, pts: &[Point], q: Point, keep: impl Fn(Point) -> bool) {
        const BLOCK: usize = 64;
        // A local copy keeps the count in a register (in place it went through memory).
        let mut m = *self;
        for block in pts.chunks(BLOCK) {
            let mut kept = [0u8; BLOCK];
            let mut n = 0;
            for (k, &p) in block.iter().enumerate() {
                kept[n] = k as u8;
                n += usize::from(keep(p));
            }
            for &k in &kept[..n] {
                m.add(block[k as usize] - q);
            }
        }
        *self = m;
    }

    /// `Σ ((p − q)·n)²` for a direction `n`.
    #[inline]
    pub fn along2(&self, n: Point) -> f64 {
        n.x * n.x * self.sxx + 2.0 * n.x * n.y * self.sxy + n.y * n.y * self.syy
    }
}

impl<'a> PointIndex<'a> {
    /// Indexes the points of the valid cells of `comps` (O(points)).
    pub fn new(points: &'a [Point], grid: &'a OccupancyGrid, comps: &'a Components) -> Self {
        Self::new_thinned(points, grid, comps, 1)
    }

    /// Like [`new`](Self::new), but indexes only every `stride`-th point of each cell (the
    /// first, the `stride + 1`-th, …, in input order): a sample for estimates on dense data.
    /// `stride` 1 indexes every point.
    pub fn new_thinned(
        points: &'a [Point],
        grid: &'a OccupancyGrid,
        comps: &'a Components,
        stride: usize,
    ) -> Self {
        let stride = stride.max(1);
        // Rows are gathered in parallel bands, each band's cells and points in row-major
        // order, straight into its own part of the point array (the parts in order: the same
        // arrays for any thread count). The parts' sizes come from the counts; gathering into
        // growing vectors and concatenating them cost a reallocation and a copy of every
        // point.
        let rows_per_band = INDEX_BAND_CELLS.div_ceil(grid.nx.max(1)).max(1);
        let band_cells = |j0: usize| j0 * grid.nx..(j0 + rows_per_band).min(grid.ny) * grid.nx;
        let kept = |c: usize| {
            if comps.labels[c] == 0 {
                0
            } else {
                (grid.counts[c] as usize).div_ceil(stride)
            }
        };
        let bands: Vec<(usize, usize)> = (0..grid.ny)
            .step_by(rows_per_band)
            .scan(0, |offset, j0| {
                let band = (j0, *offset);
                *offset += band_cells(j0).map(kept).sum::<usize>();
                Some(band)
            })
            .collect();
        let total = (0..grid.nx * grid.ny).map(kept).sum();
        let mut sorted = crate::geom::sort::par_filled(total, Point::ZERO);
        let mut parts = Vec::with_capacity(bands.len());
        let mut rest = sorted.as_mut_slice();
        for (k, &(_, offset)) in bands.iter().enumerate() {
            let end = bands.get(k + 1).map_or(total, |b| b.1);
            let (part, tail) = rest.split_at_mut(end - offset);
            parts.push(part);
            rest = tail;
        }
        let band_aggregates: Vec<Vec<(usize, CellAggregate)>> = bands
            .into_par_iter()
            .zip(parts)
            .map(|((j0, offset), part)| {
                let mut cells = Vec::new();
                let mut len = 0;
                for c in band_cells(j0) {
                    if kept(c) == 0 {
                        continue;
                    }
                    let members = grid.points_in(c);
                    let taken = kept(c);
                    let own = &mut part[len..len + taken];
                    for (slot, &pi) in own.iter_mut().zip(members.iter().step_by(stride)) {
                        *slot = points[pi as usize];
                    }
                    let (mut lo, mut hi) = (
                        Point::new(f64::MAX, f64::MAX),
                        Point::new(f64::MIN, f64::MIN),
                    );
                    for &p in own.iter() {
                        lo = Point::new(lo.x.min(p.x), lo.y.min(p.y));
                        hi = Point::new(hi.x.max(p.x), hi.y.max(p.y));
                    }
                    let mut moments = Moments::default();
                    for &p in own.iter() {
                        moments.add(p - lo);
                    }
                    let start = (offset + len) as u32;
                    len += taken;
                    cells.push((
                        c,
                        CellAggregate {
                            lo,
                            hi,
                            start,
                            end: (offset + len) as u32,
                            moments,
                        },
                    ));
                }
                cells
            })
            .collect();
        let mut slot = crate::geom::sort::par_filled(grid.nx * grid.ny, u32::MAX);
        let mut cells = Vec::with_capacity(band_aggregates.iter().map(Vec::len).sum());
        for (c, a) in band_aggregates.into_iter().flatten() {
            slot[c] = cells.len() as u32;
            cells.push(a);
        }
        PointIndex {
            grid,
            slot,
            cells,
            points: sorted,
        }
    }

    /// The range of cells overlapping the square of half-side `r` around `q`.
    fn cell_range(&self, q: Point, r: f64) -> CellRange {
        let g = self.grid;
        let lo = g.to_grid(Point::new(q.x - r, q.y - r));
        let hi = g.to_grid(Point::new(q.x + r, q.y + r));
        // `as usize` truncates and saturates below zero (and maps NaN to 0): the same as
        // `floor().max(0.0)`, without the libm call.
        let i0 = lo.x as usize;
        let j0 = lo.y as usize;
        let i1 = (hi.x as usize).min(g.nx - 1);
        let j1 = (hi.y as usize).min(g.ny - 1);
        (i0, i1, j0, j1)
    }

    /// Number of indexed points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// The kept points, grouped by cell in row-major cell order.
    pub fn kept_points(&self) -> &[Point] {
        &self.points
    }

    /// Whether unit-box point `p` lies in a cell whose points are indexed (a kept, non-empty
    /// cell); `false` outside the grid.
    pub fn covers(&self, p: Point) -> bool {
        let g = self.grid.to_grid(p);
        if !(g.x >= 0.0 && g.y >= 0.0) {
            return false;
        }
        let (i, j) = (g.x as usize, g.y as usize);
        i < self.grid.nx && j < self.grid.ny && self.slot[self.grid.index(i, j)] != u32::MAX
    }

    /// Whether no point is indexed.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Calls `f` for every kept point strictly within `r` of `q`.
    pub fn for_each_near(&self, q: Point, r: f64, mut f: impl FnMut(Point)) {
        self.for_each_cell_near(q, r, |cell| cell.points().for_each(&mut f));
    }

    /// Like [`for_each_near`](Self::for_each_near), but takes only every `stride`-th point of
    /// each cell (the first, the `stride + 1`-th, …, in the cell's order) before the disc
    /// test: a thinned sample for fits on dense data that need not visit every point.
    /// `stride` 1 visits the same points in the same order as `for_each_near`.
    pub fn for_each_near_thinned(&self, q: Point, r: f64, stride: usize, mut f: impl FnMut(Point)) {
        let stride = stride.max(1);
        self.for_each_cell_near(q, r, |cell| {
            let (q, r2) = (cell.q, cell.r2);
            cell.points
                .iter()
                .step_by(stride)
                .copied()
                .filter(|p| p.dist2(q) < r2)
                .for_each(&mut f)
        });
    }

    /// Calls `f` once for every cell holding kept points strictly within `r` of `q`, in the
    /// order in which [`for_each_near`](Self::for_each_near) visits them; the cell gives the
    /// bounding box of its points and iterates over those within the disc. A caller whose
    /// per-point work depends on what lies near the cell (the corner test's nearby curve
    /// edges) can narrow it once per cell.
    pub fn for_each_cell_near<'s>(&'s self, q: Point, r: f64, mut f: impl FnMut(NearCell<'s>)) {
        let r2 = r * r;
        self.for_each_cell_in(self.cell_range(q, r), |_, _, a| {
            // A cell whose points' box lies outside the disc has no point inside it (the
            // clamped distance is a lower bound of every point's distance, also in floating
            // point: rounding is monotonic), so skipping it visits the same points.
            let near = Point::new(q.x.clamp(a.lo.x, a.hi.x), q.y.clamp(a.lo.y, a.hi.y));
            if near.dist2(q) >= r2 {
                return;
            }
            f(NearCell {
                lo: a.lo,
                hi: a.hi,
                points: self.cell_points(a),
                q,
                r2,
            });
        });
    }

    /// Calls `f(i, j, aggregate)` for every cell of `range` holding kept points, in row-major
    /// order (the order every query sums in).
    #[inline]
    fn for_each_cell_in(&self, range: CellRange, mut f: impl FnMut(usize, usize, &CellAggregate)) {
        let (i0, i1, j0, j1) = range;
        for j in j0..=j1 {
            for i in i0..=i1 {
                let s = self.slot[self.grid.index(i, j)];
                if s != u32::MAX {
                    f(i, j, &self.cells[s as usize]);
                }
            }
        }
    }

    /// The kept points of a cell, in input order.
    #[inline]
    fn cell_points(&self, a: &CellAggregate) -> &[Point] {
        &self.points[a.start as usize..a.end as usize]
    }

    /// Count and moments about `q` of the kept points strictly within `r` of `q` (the same
    /// points as [`PointIndex::for_each_near`] visits).
    pub fn moments_near(&self, q: Point, r: f64) -> Moments {
        self.moments_in_union(q, &[(q, r)])
    }

    /// Count and moments about `q` of the kept points strictly inside at least one of the
    /// `circles` (centre, radius), each point counted once.
    pub fn moments_in_union(&self, q: Point, circles: &[(Point, f64)]) -> Moments {
        let mut out = Moments::default();
        let Some((&first, rest)) = circles.split_first() else {
            return out;
        };
        let inside = |p: Point| circles.iter().any(|&(c, r)| p.dist2(c) < r * r);
        self.for_each_cell_in(self.union_range(first, rest), |_, _, a| {
            // The cell's box is wholly inside one circle, or outside all of them, or the
            // cell is visited point by point.
            let mut meets = false;
            for &(c, r) in circles {
                match a.cover(c, r * r) {
                    Cover::Outside => {}
                    Cover::Crosses => meets = true,
                    Cover::Within => {
                        out.add_shifted(&a.moments, a.lo - q);
                        return;
                    }
                }
            }
            if !meets {
                return;
            }
            let pts = self.cell_points(a);
            if let [(c, r)] = *circles {
                let r2 = r * r;
                out.add_kept(pts, q, |p| p.dist2(c) < r2);
            } else {
                out.add_kept(pts, q, inside);
            }
        });
        out
    }

    /// [`moments_near`](Self::moments_near) for several discs `(q, r)` at once: entry `k` of
    /// the result equals `moments_near(q_k, r_k)` bit for bit.
    ///
    /// Neighbouring discs (the windows of consecutive curve vertices, half a cell apart) cover
    /// nearly the same cells: here each cell is read once for all of them while its points
    /// are in the cache, instead of once per disc. Every disc still visits exactly its own
    /// cells in row-major order and adds the same terms in the same order as on its own, so
    /// its sums round the same way. Discs whose cells lie far apart (the last vertex of one
    /// curve and the first of the next) are answered one by one.
    pub fn moments_near_many(&self, discs: &[(Point, f64)]) -> Vec<Moments> {
        let mut out = vec![Moments::default(); discs.len()];
        let ranges: Vec<CellRange> = discs
            .iter()
            .map(|&disc| self.union_range(disc, &[]))
            .collect();
        // Cells of a range (none when the disc lies off the grid: i1 < i0 or j1 < j0).
        let area = |&(i0, i1, j0, j1): &CellRange| {
            (i1 + 1).saturating_sub(i0) * (j1 + 1).saturating_sub(j0)
        };
        let Some(all) = ranges
            .iter()
            .copied()
            .reduce(|a, b| (a.0.min(b.0), a.1.max(b.1), a.2.min(b.2), a.3.max(b.3)))
        else {
            return out;
        };
        let largest = ranges.iter().map(area).max().unwrap_or(0);
        if area(&all) > SHARED_RANGE_GROWTH * largest {
            for (m, &(q, r)) in out.iter_mut().zip(discs) {
                *m = self.moments_near(q, r);
            }
            return out;
        }
        self.for_each_cell_in(all, |i, j, a| {
            for ((m, &(q, r)), &(a0, a1, b0, b1)) in out.iter_mut().zip(discs).zip(&ranges) {
                // Only the cells the disc visits on its own.
                if i < a0 || i > a1 || j < b0 || j > b1 {
                    continue;
                }
                match a.cover(q, r * r) {
                    Cover::Outside => {}
                    Cover::Within => m.add_shifted(&a.moments, a.lo - q),
                    Cover::Crosses => {
                        let r2 = r * r;
                        m.add_kept(self.cell_points(a), q, |p| p.dist2(q) < r2);
                    }
                }
            }
        });
        out
    }

    /// The range of cells a query of the union of the circles `first` and `rest` (centre,
    /// radius) visits: those overlapping the union's bounding box.
    fn union_range(&self, first: (Point, f64), rest: &[(Point, f64)]) -> CellRange {
        let (c0, r0) = first;
        let (mut lo, mut hi) = (c0 - Point::new(r0, r0), c0 + Point::new(r0, r0));
        for &(c, r) in rest {
            lo = Point::new(lo.x.min(c.x - r), lo.y.min(c.y - r));
            hi = Point::new(hi.x.max(c.x + r), hi.y.max(c.y + r));
        }
        let mid = lo.mid(hi);
        self.cell_range(mid, 0.5 * (hi.x - lo.x).max(hi.y - lo.y))
    }
}

/// Cells `(i0, i1, j0, j1)`: columns `i0..=i1` of rows `j0..=j1`.
type CellRange = (usize, usize, usize, usize);

/// [`PointIndex::moments_near_many`] answers its discs one by one when the cells of all of
/// them span more than this many times the largest disc's cells.
const SHARED_RANGE_GROWTH: usize = 2;

/// How a disc meets a cell's points' bounding box.
enum Cover {
    /// No point of the box is strictly inside.
    Outside,
    /// The whole box is strictly inside.
    Within,
    /// Neither: the points must be tested one by one.
    Crosses,
}

impl CellAggregate {
    /// How the disc of centre `c` and squared radius `r2` meets the box of the cell's points.
    #[inline]
    fn cover(&self, c: Point, r2: f64) -> Cover {
        // The nearest point of the box is a lower bound of every point's distance, the
        // farthest corner an upper bound, also in floating point (rounding is monotonic).
        let near = Point::new(
            c.x.clamp(self.lo.x, self.hi.x),
            c.y.clamp(self.lo.y, self.hi.y),
        );
        if near.dist2(c) >= r2 {
            return Cover::Outside;
        }
        let far = Point::new(
            if c.x - self.lo.x > self.hi.x - c.x {
                self.lo.x
            } else {
                self.hi.x
            },
            if c.y - self.lo.y > self.hi.y - c.y {
                self.lo.y
            } else {
                self.hi.y
            },
        );
        if far.dist2(c) < r2 {
            Cover::Within
        } else {
            Cover::Crosses
        }
    }
}

/// One grid cell met by a disc query ([`PointIndex::for_each_cell_near`]).
pub struct NearCell<'b> {
    /// Lower-left corner of the bounding box of the cell's kept points.
    pub lo: Point,
    /// Upper-right corner of that box.
    pub hi: Point,
    points: &'b [Point],
    q: Point,
    r2: f64,
}

impl<'b> NearCell<'b> {
    /// All the cell's kept points, in input order (within the query disc or not).
    #[inline]
    pub fn all_points(&self) -> &'b [Point] {
        self.points
    }

    /// The cell's kept points strictly within the query disc, in input order.
    #[inline]
    pub fn points(&self) -> impl Iterator<Item = Point> + '_ {
        let (q, r2) = (self.q, self.r2);
        self.points.iter().copied().filter(move |p| p.dist2(q) < r2)
    }
}

/// Cells per parallel band when [`PointIndex::new`] gathers the points.
const INDEX_BAND_CELLS: usize = 1 << 14;

/// Runs Stage 9. `resample` is the path resampling spacing (unit-box units, 0 = none).
#[allow(clippy::too_many_arguments)] // one argument per upstream stage output
pub fn project(
    index: &PointIndex,
    skel: &Skeleton,
    pruned: &PrunedSkeleton,
    paths: &Paths,
    resample: f64,
    use_attached: bool,
) -> InitialCurves {
    let (skeleton, radius, attached) = build_samples(skel, pruned, paths, resample);
    let inc = skeleton.incidence();
    // Each vertex once (a vertex shared by two curves meeting end to end goes with the first);
    // junctions are left for Stage 10.
    let mut done = vec![false; skeleton.vertices.len()];
    let mut tasks = Vec::new();
    for (ci, c) in skeleton.curves.iter().enumerate() {
        for (k, &v) in c.verts.iter().enumerate() {
            let v = v as usize;
            if !done[v] && inc[v] < 3 {
                done[v] = true;
                tasks.push((ci, k));
            }
        }
    }
    // Simultaneous updates from the original positions, in parallel (collected in order);
    // the single discs of consecutive vertices are queried together.
    let moved: Vec<(usize, Option<Point>)> = tasks
        .par_chunks(QUERY_BATCH)
        .with_min_len(PAR_MIN_LEN / QUERY_BATCH)
        .flat_map_iter(|chunk| {
            // (vertex, normal) of the chunk's vertices that have a normal.
            let probes: Vec<(usize, Point)> = chunk
                .iter()
                .filter_map(|&(ci, k)| {
                    let c = &skeleton.curves[ci];
                    let n = vertex_normal(&skeleton.vertices, &c.verts, c.closed, k)?;
                    Some((c.verts[k] as usize, n))
                })
                .collect();
            let union = |v: usize| use_attached && !attached[v].is_empty();
            let discs: Vec<(Point, f64)> = probes
                .iter()
                .filter(|&&(v, _)| !union(v))
                .map(|&(v, _)| (skeleton.vertices[v], radius[v]))
                .collect();
            let mut found = index.moments_near_many(&discs).into_iter();
            probes
                .into_iter()
                .map(|(v, n)| {
                    let centre = skeleton.vertices[v];
                    // Offset sum Σ(p − centre) and count over the union of the circles.
                    let m = if union(v) {
                        let mut circles = Vec::with_capacity(1 + attached[v].len());
                        circles.push((centre, radius[v]));
                        circles.extend_from_slice(&attached[v]);
                        index.moments_in_union(centre, &circles)
                    } else {
                        found.next().expect("one disc per vertex without a union")
                    };
                    let to = (m.count > 0).then(|| centre + n * (m.sum / m.count as f64).dot(n));
                    (v, to)
                })
                .collect::<Vec<_>>()
        })
        .collect();
    let mut out = skeleton.vertices.clone();
    let mut empty = 0;
    for (v, to) in moved {
        match to {
            Some(p) => out[v] = p,
            None => empty += 1,
        }
    }
    let curves = CurveSet {
        vertices: out,
        curves: skeleton.curves.clone(),
    };
    InitialCurves {
        skeleton,
        radius,
        curves,
        empty_neighbourhoods: empty,
    }
}

/// Every (curve, vertex position) of `set`, in curve order.
fn vertex_tasks(set: &CurveSet) -> Vec<(usize, usize)> {
    set.curves
        .iter()
        .enumerate()
        .flat_map(|(ci, c)| (0..c.verts.len()).map(move |k| (ci, k)))
        .collect()
}

/// The noise width `σ̂` of Stage 9b: the median, over every 4th vertex of `set`, of the RMS
/// normal offset of the points in the vertex's inscribed circle (at least a cell); `None`
/// when no circle holds 3 points (sparse samples).
pub fn noise_width(set: &CurveSet, radius: &[f64], index: &PointIndex, h: f64) -> Option<f64> {
    let pos = &set.vertices;
    let tasks = vertex_tasks(set);
    // Noise width: RMS normal offset per vertex (every 4th), median over vertices.
    let probed: Vec<(usize, usize)> = tasks.iter().copied().filter(|&(_, k)| k % 4 == 0).collect();
    let mut rms: Vec<f64> = probed
        .par_chunks(QUERY_BATCH)
        .with_min_len(PAR_MIN_LEN / QUERY_BATCH)
        .flat_map_iter(|chunk| {
            let probes: Vec<(Point, (Point, f64))> = chunk
                .iter()
                .filter_map(|&(ci, k)| {
                    let c = &set.curves[ci];
                    let v = c.verts[k] as usize;
                    let n = vertex_normal(pos, &c.verts, c.closed, k)?;
                    Some((n, (pos[v], radius[v].max(h))))
                })
                .collect();
            let discs: Vec<(Point, f64)> = probes.iter().map(|p| p.1).collect();
            let found = index.moments_near_many(&discs);
            probes
                .into_iter()
                .zip(found)
                .filter(|(_, mo)| mo.count >= 3)
                .map(|((n, _), mo)| (mo.along2(n) / mo.count as f64).sqrt())
                .collect::<Vec<f64>>()
        })
        .collect();
    // Sparse samples (fewer than 3 points in any circle) give no noise figure: the window
    // then starts at its floor and grows as below.
    rms.sort_by(f64::total_cmp);
    let noise = rms.get(rms.len() / 2).copied();
    noise
}

/// Stage 9b — local refit (not in the paper; on by default, see
/// [`ProjectionParams::refit_iterations`](crate::params::ProjectionParams)).
///
/// The circular projection averages the points of the whole inscribed circle, so wherever the
/// band is wide — noise, or details (gear teeth, serifs) smaller than the band — the initial
/// curve follows the band's middle rather than the points. The refit takes the noise width
/// `σ̂` of [`noise_width`] (the median, over vertices, of the RMS normal offset of the points in
/// the vertex's inscribed circle) and, `iterations` times, moves every vertex along its normal to the
/// mean normal offset of the points within `ρ = clamp(2.5·σ̂, 1.5h, r_i)` of it (a window that
/// resolves features larger than the noise, never wider than the inscribed circle).
/// Junction vertices are left to Stage 10. Updates are simultaneous. With `sparse` samples
/// (the pipeline sets it when the median sample spacing is at least [`SPARSE_SPACING_CELLS`]
/// cells), a window with fewer than 3 points grows by half its radius up to 3 times (issue 4:
/// the sparse ellipses' curves otherwise stayed on the cell centres, inside the samples; on
/// dense noisy data the few windows that short are at open ends, where growing them bent the
/// ends: a 2 %-noise sine went from 0.026 to 0.040).
/// `noise` is `σ̂` (`None` when no vertex had 3 points in its inscribed circle: the window
/// then starts at its floor).
///
/// Measured on the shared cases: median Hausdorff of the low-noise group 0.0095 → 0.0079,
/// corner recall 0.479 → 0.496; it costs up to 0.002 of the diagonal on some noise-free cases
/// (the window's chord bias) and was kept on for all data: skipping it below half a cell of
/// noise lost more on the other clean cases than it saved.
pub fn refit(
    set: &CurveSet,
    radius: &[f64],
    index: &PointIndex,
    h: f64,
    iterations: usize,
    sparse: bool,
    noise: Option<f64>,
) -> CurveSet {
    let mut pos = set.vertices.clone();
    if set.curves.is_empty() {
        return set.clone();
    }
    let inc = set.incidence();
    let tasks = vertex_tasks(set);
    let sigma = noise.unwrap_or(0.0);
    for _ in 0..iterations {
        // Simultaneous updates, in parallel, the windows of consecutive vertices queried
        // together; applied in task order (a vertex shared by two curves takes the later
        // curve's update, as a sequential sweep would).
        let moved: Vec<(usize, Point)> = tasks
            .par_chunks(QUERY_BATCH)
            .with_min_len(PAR_MIN_LEN / QUERY_BATCH)
            .flat_map_iter(|chunk| {
                // (vertex, normal, window) of the chunk's vertices that move.
                let windows: Vec<(usize, Point, f64)> = chunk
                    .iter()
                    .filter_map(|&(ci, k)| {
                        let c = &set.curves[ci];
                        let v = c.verts[k] as usize;
                        if inc[v] >= 3 {
                            return None;
                        }
                        let n = vertex_normal(&pos, &c.verts, c.closed, k)?;
                        let rho = (REFIT_SIGMAS * sigma)
                            .max(1.5 * h)
                            .min(radius[v].max(1.5 * h));
                        Some((v, n, rho))
                    })
                    .collect();
                let discs: Vec<(Point, f64)> =
                    windows.iter().map(|&(v, _, rho)| (pos[v], rho)).collect();
                let found = index.moments_near_many(&discs);
                let pos = &pos;
                windows
                    .into_iter()
                    .zip(found)
                    .filter_map(move |((v, n, mut rho), mut mo)| {
                        // Sparse samples: widen the window until it holds 3.
                        for _ in 0..if sparse { REFIT_GROWTHS } else { 0 } {
                            if mo.count >= 3 {
                                break;
                            }
                            rho *= REFIT_GROWTH;
                            mo = index.moments_near(pos[v], rho);
                        }
                        (mo.count >= 3).then(|| (v, pos[v] + n * (mo.sum.dot(n) / mo.count as f64)))
                    })
                    .collect::<Vec<_>>()
            })
            .collect();
        let mut next = pos.clone();
        for (v, p) in moved {
            next[v] = p;
        }
        pos = next;
    }
    CurveSet {
        vertices: pos,
        curves: set.curves.clone(),
    }
}

/// Samples at least this many cells apart (median nearest-neighbour distance) are sparse for
/// [`refit`].
pub const SPARSE_SPACING_CELLS: f64 = 0.5;

/// Window radius of the refit, in estimated noise widths.
const REFIT_SIGMAS: f64 = 2.5;
/// A window with fewer than 3 points grows by [`REFIT_GROWTH`] up to this many times (to
/// 3.4 times its radius): sparse samples, a cell or more apart.
const REFIT_GROWTHS: usize = 3;
/// See [`REFIT_GROWTHS`].
const REFIT_GROWTH: f64 = 1.5;

/// Consecutive vertices whose windows are queried together
/// ([`PointIndex::moments_near_many`]).
const QUERY_BATCH: usize = 8;

/// Smallest number of vertices a parallel task takes (a moment query costs about a
/// microsecond; smaller tasks would cost more to schedule than to run).
const PAR_MIN_LEN: usize = 64;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Params;
    use crate::stages::{components, grid, medial_axis, partition, prune};
    use crate::test_util::indexed;

    #[test]
    fn coarse_length_skips_the_wiggles_within_the_gap() {
        // A straight run of length 1 whose vertices zigzag by ±0.02 every 0.01.
        let vertices: Vec<Point> = (0..=100)
            .map(|i| Point::new(i as f64 * 0.01, if i % 2 == 0 { 0.0 } else { 0.02 }))
            .collect();
        let set = CurveSet {
            vertices,
            curves: Vec::new(),
        };
        let verts: Vec<u32> = (0..=100).collect();
        assert!(set.length_of(&verts) > 2.0);
        let coarse = set.coarse_length_of(&verts, 0.1);
        // Kept vertices 0.1 apart still alternate by 0.02: about 2 % over.
        assert!((1.0..1.03).contains(&coarse), "{coarse}");
        // No gap: the polyline's own length; one or no vertex: nothing.
        assert_eq!(set.coarse_length_of(&verts, 0.0), set.length_of(&verts));
        assert_eq!(set.coarse_length_of(&verts[..1], 0.1), 0.0);
        assert_eq!(set.coarse_length_of(&[], 0.1), 0.0);
    }

    #[test]
    fn disc_and_union_moments_equal_point_by_point_sums() {
        // Pseudo-random points in a band; discs of many radii and centres, some covering whole
        // cells, some crossing cells, some off the data.
        let mut pts = Vec::new();
        let mut lcg = crate::test_util::Lcg(12345);
        let mut rnd = || lcg.next_f64();
        for _ in 0..20_000 {
            let x = 0.05 + 0.9 * rnd();
            pts.push(Point::new(x, 0.4 + 0.2 * rnd() + 0.1 * (6.0 * x).sin()));
        }
        let (g, c) = indexed(&pts);
        let index = PointIndex::new(&pts, &g, &c);
        for k in 0..300 {
            let q = Point::new(rnd(), 0.3 + 0.4 * rnd());
            let r = 0.002 + 0.15 * (k as f64 / 300.0);
            // One disc, or a union of up to three overlapping ones (each point once).
            let mut circles = vec![(q, r)];
            for _ in 0..k % 3 {
                let c = q + Point::new(rnd() - 0.5, rnd() - 0.5) * (2.0 * r);
                circles.push((c, r * (0.3 + rnd())));
            }
            let mut want = Moments::default();
            for &p in &pts {
                let kept = c.labels[{
                    let (i, j) = g.cell_of(p);
                    g.index(i, j)
                }] != 0;
                if kept && circles.iter().any(|&(cc, rr)| p.dist2(cc) < rr * rr) {
                    want.add(p - q);
                }
            }
            let got = if circles.len() == 1 {
                index.moments_near(q, r)
            } else {
                index.moments_in_union(q, &circles)
            };
            if circles.len() == 1 {
                // Queried together with the next discs (overlapping, far off, off the grid),
                // the same bits as alone.
                let discs = [
                    (q, r),
                    (q + Point::new(0.3 * r, -0.2 * r), r),
                    (q + Point::new(0.01, 0.02), 0.5 * r),
                    (Point::new(1.0 - q.x, 1.0 - q.y), r),
                    (Point::new(3.0, -2.0), r),
                ];
                let n = 2 + k % 4;
                let many = index.moments_near_many(&discs[..n]);
                for (m, &(dq, dr)) in many.iter().zip(&discs) {
                    assert_eq!(*m, index.moments_near(dq, dr), "disc {k}");
                }
                let mut visited = Moments::default();
                index.for_each_near(q, r, |p| visited.add(p - q));
                assert_eq!(visited.count, want.count, "disc {k}");
            }
            assert_eq!(got.count, want.count, "disc {k}");
            let tol = 1e-9 * (1.0 + want.count as f64);
            for (a, b) in [
                (got.sum.x, want.sum.x),
                (got.sum.y, want.sum.y),
                (got.sxx, want.sxx),
                (got.sxy, want.sxy),
                (got.syy, want.syy),
            ] {
                assert!((a - b).abs() <= tol, "disc {k}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn points_symmetric_about_a_skeleton_edge_leave_its_vertices_in_place() {
        // Two parallel rows of points at y = 0.5 ± 0.03 around a horizontal band: every skeleton
        // vertex's disc holds points symmetric about the line y = 0.5 (away from the ends), so
        // the projection leaves the interior vertices on it.
        let mut pts = Vec::new();
        for k in 0..400 {
            let x = 0.05 + 0.9 * k as f64 / 399.0;
            for dy in [-0.03, -0.01, 0.01, 0.03] {
                pts.push(Point::new(x, 0.5 + dy));
            }
        }
        let ext = Point::new(1.0, 1.0);
        let g = grid::build(&pts, ext, 50, 1 << 20).unwrap();
        let c = components::segment_with(&g, &Params::default(), 0.0);
        let b = crate::stages::boundary::trace(&c);
        let sm = crate::stages::smooth::smooth(&b, &g, &Default::default());
        let sk = medial_axis::extract(&sm, &g, &Default::default());
        let pr = prune::prune(&sk, 5.0, g.h, 0.0);
        let pa = partition::partition(&pr, &Default::default());
        let index = PointIndex::new(&pts, &g, &c);
        let init = project(&index, &sk, &pr, &pa, 0.5 * g.h, true);
        init.curves.validate("projection").unwrap();
        let mut checked = 0;
        for (v, (&before, &after)) in init
            .skeleton
            .vertices
            .iter()
            .zip(&init.curves.vertices)
            .enumerate()
        {
            // Interior of the band only (the ends see one-sided neighbourhoods).
            if before.x < 0.2 || before.x > 0.8 {
                continue;
            }
            assert!(
                (before.y - 0.5).abs() < 0.02,
                "skeleton vertex {v} at {before:?}"
            );
            assert!(
                (after.y - 0.5).abs() < 1e-9 + (before.y - 0.5).abs(),
                "vertex {v} moved away from the symmetry line: {before:?} -> {after:?}"
            );
            assert!((after.y - 0.5).abs() < 2e-3, "vertex {v} at {after:?}");
            checked += 1;
        }
        assert!(checked > 10, "{checked}");
    }
}

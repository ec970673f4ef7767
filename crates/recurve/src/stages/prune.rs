//! Stage 7 — short-branch pruning (paper §4.2, Fig. 6).
//!
//! At every *dubious node* `J` (degree > 2) each incident edge `e = (J, u)` starts a branch.
//! Its *reach* is `ℓ(e)` plus the longest path from `u` that does not pass through `J`, in
//! cells (ALGORITHM.md Stage 7, precise version). A branch is *long* when its reach is at
//! least `ξ`, or when it leads into a cycle (a branch that is part of a loop is never a spur).
//! The DFS that measures a branch stops once it has gone `ξ`, so the cost per node is bounded.
//!
//! With `n_long` long branches at `J`:
//! - `n_long ≥ 2`: delete every short branch (Fig. 6a, 6b);
//! - `n_long = 1`: keep the short branch of largest reach, delete the others (Fig. 6c) — an
//!   open curve's end keeps one spur and reaches further towards the end;
//! - `n_long = 0`: keep the two branches of largest reach [our choice; the paper is silent].
//!
//! We count **branches**, not root-to-leaf paths: with path counting a single long trunk that
//! forks far away counts twice and forces case (b), so the result would depend on distant
//! topology. All decisions are taken on the unpruned graph and the union of the marked edges is
//! deleted in one pass. Every deleted piece hangs from exactly one kept vertex, its root;
//! `attached[root]` records the piece's vertices for the projection of Stage 9 (Fig. 10).
//!
//! **Deviation, default on** ([`PruneParams::radius_factor`](crate::params::PruneParams)):
//! the threshold at a junction `J` is `max(ξ, c·r(J))`, `r(J)` the inscribed radius there and
//! `c = 1.5`: the classical "scale axis" remedy. A band many cells wide (dense data on a fine
//! grid) has a ragged boundary whose every bump sends a spur longer than ξ = 5 cells into the
//! skeleton; a spur shorter than 1.5 inscribed radii lies within the band's own width. On bands
//! of a few cells (most shared cases) the paper's `ξ` still decides.
//!
//! Cost O(V·ξ/s), s the skeleton edge length.

use crate::error::InvariantError;
use crate::geom::Graph;
use crate::stages::medial_axis::Skeleton;

/// The pruned skeleton of one segment.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct PrunedSegment {
    /// Segment id.
    pub segment: u32,
    /// The kept graph (vertices renumbered).
    pub graph: Graph,
    /// For every kept vertex, the Stage-6 vertex indices of the pruned vertices hanging from it.
    pub attached: Vec<Vec<u32>>,
    /// For every kept vertex, its index in the Stage-6 graph.
    pub original: Vec<u32>,
    /// Number of edges deleted.
    pub pruned_edges: usize,
}

/// Output of Stage 7.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct PrunedSkeleton {
    /// One entry per segment, in segment order.
    pub segments: Vec<PrunedSegment>,
}

impl PrunedSkeleton {
    /// Total number of kept vertices.
    pub fn vertex_count(&self) -> usize {
        self.segments.iter().map(|s| s.graph.len()).sum()
    }

    /// Checks graphs and attachment tables.
    pub fn validate(&self, before: &Skeleton) -> Result<(), InvariantError> {
        for (s, b) in self.segments.iter().zip(&before.segments) {
            let e = |m: String| InvariantError::new("prune", format!("segment {}: {m}", s.segment));
            s.graph.validate().map_err(e)?;
            if s.attached.len() != s.graph.len() || s.original.len() != s.graph.len() {
                return Err(e("attached/original sizes differ from the graph".into()));
            }
            let n = b.graph.len() as u32;
            if s.attached
                .iter()
                .flatten()
                .chain(&s.original)
                .any(|&v| v >= n)
            {
                return Err(e("index out of range of the unpruned graph".into()));
            }
        }
        Ok(())
    }
}

/// Result of measuring one branch.
struct Reach {
    length: f64,
    long: bool,
}

/// Measures the branch from `j` through edge `e0` to `u`, stopping at length `cap`.
#[allow(clippy::too_many_arguments)] // scratch buffers are passed in to avoid reallocating
fn measure(
    g: &Graph,
    adj: &[Vec<(u32, u32)>],
    j: u32,
    e0: u32,
    u: u32,
    cap: f64,
    mark: &mut [u32],
    stamp: u32,
    stack: &mut Vec<(u32, u32, f64)>,
) -> Reach {
    let l0 = g.edge_length(e0 as usize);
    if l0 >= cap {
        return Reach {
            length: l0,
            long: true,
        };
    }
    stack.clear();
    stack.push((u, e0, l0));
    mark[u as usize] = stamp;
    let mut best = l0;
    while let Some((v, via, dist)) = stack.pop() {
        best = best.max(dist);
        for &(w, e) in &adj[v as usize] {
            if e == via {
                continue;
            }
            if w == j || mark[w as usize] == stamp {
                // Back to J by another edge, or a second path to a vertex: a cycle.
                return Reach {
                    length: best,
                    long: true,
                };
            }
            let d = dist + g.edge_length(e as usize);
            if d >= cap {
                return Reach {
                    length: d,
                    long: true,
                };
            }
            mark[w as usize] = stamp;
            stack.push((w, e, d));
        }
    }
    Reach {
        length: best,
        long: false,
    }
}

/// Marks every edge of the (tree) branch from `j` through `e0` to `u` for deletion.
fn mark_branch(adj: &[Vec<(u32, u32)>], j: u32, e0: u32, u: u32, del: &mut [bool]) {
    del[e0 as usize] = true;
    let mut stack = vec![(u, e0)];
    while let Some((v, via)) = stack.pop() {
        for &(w, e) in &adj[v as usize] {
            if e == via || w == j || del[e as usize] {
                continue;
            }
            del[e as usize] = true;
            stack.push((w, e));
        }
    }
}

/// Prunes one segment's graph with branch length `xi` (unit-box units).
pub fn prune_graph(
    g: &Graph,
    xi: f64,
    radius_factor: f64,
) -> (Graph, Vec<Vec<u32>>, Vec<u32>, usize) {
    let adj = g.adjacency();
    let mut del = vec![false; g.edges.len()];
    let mut mark = vec![0u32; g.len()];
    let mut stamp = 0u32;
    let mut stack = Vec::new();
    for j in 0..g.len() as u32 {
        if adj[j as usize].len() <= 2 {
            continue;
        }
        let mut branches: Vec<(u32, u32, Reach)> = adj[j as usize]
            .iter()
            .map(|&(u, e)| {
                stamp += 1;
                (
                    u,
                    e,
                    measure(
                        g,
                        &adj,
                        j,
                        e,
                        u,
                        xi.max(radius_factor * g.radius[j as usize]),
                        &mut mark,
                        stamp,
                        &mut stack,
                    ),
                )
            })
            .collect();
        let n_long = branches.iter().filter(|b| b.2.long).count();
        // Short branches sorted by decreasing reach; keep 0, 1 or 2 of them.
        let keep_short = match n_long {
            0 => 2,
            1 => 1,
            _ => 0,
        };
        branches.retain(|b| !b.2.long);
        branches.sort_by(|a, b| b.2.length.total_cmp(&a.2.length).then(a.1.cmp(&b.1)));
        for (u, e, _) in branches.into_iter().skip(keep_short) {
            mark_branch(&adj, j, e, u, &mut del);
        }
    }
    let keep: Vec<bool> = del.iter().map(|d| !d).collect();
    let (pruned, map) = g.retain_edges(&keep);
    // Attach every pruned vertex to the kept vertex its deleted piece hangs from.
    let mut attached = vec![Vec::new(); pruned.len()];
    let mut owner = vec![u32::MAX; g.len()];
    for root in 0..g.len() as u32 {
        if map[root as usize] == u32::MAX {
            continue;
        }
        let mut st = vec![root];
        while let Some(v) = st.pop() {
            for &(w, e) in &adj[v as usize] {
                if !del[e as usize] || map[w as usize] != u32::MAX || owner[w as usize] != u32::MAX
                {
                    continue;
                }
                owner[w as usize] = root;
                attached[map[root as usize] as usize].push(w);
                st.push(w);
            }
        }
    }
    let mut original = vec![0u32; pruned.len()];
    for (old, &new) in map.iter().enumerate() {
        if new != u32::MAX {
            original[new as usize] = old as u32;
        }
    }
    let n_del = del.iter().filter(|&&d| d).count();
    (pruned, attached, original, n_del)
}

/// Prunes every segment's skeleton; `xi_cells` is `ξ` in cells, `h` the cell side, and the
/// threshold at a junction is `max(ξ·h, radius_factor·r(J))`.
pub fn prune(skel: &Skeleton, xi_cells: f64, h: f64, radius_factor: f64) -> PrunedSkeleton {
    PrunedSkeleton {
        segments: skel
            .segments
            .iter()
            .map(|s| {
                let (graph, attached, original, pruned_edges) =
                    prune_graph(&s.graph, xi_cells * h, radius_factor);
                PrunedSegment {
                    segment: s.segment,
                    graph,
                    attached,
                    original,
                    pruned_edges,
                }
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Point;

    /// A graph from polylines of points; shared points (exactly equal) are merged.
    pub(crate) fn graph_of(chains: &[Vec<(f64, f64)>]) -> Graph {
        let mut g = Graph::default();
        let id = |g: &mut Graph, p: (f64, f64)| -> u32 {
            let q = Point::new(p.0, p.1);
            if let Some(k) = g.pos.iter().position(|&r| r == q) {
                return k as u32;
            }
            g.pos.push(q);
            g.radius.push(0.1);
            g.pos.len() as u32 - 1
        };
        for c in chains {
            for w in c.windows(2) {
                let (a, b) = (id(&mut g, w[0]), id(&mut g, w[1]));
                g.edges.push([a.min(b), a.max(b)]);
            }
        }
        g
    }

    fn line(from: (f64, f64), to: (f64, f64), steps: usize) -> Vec<(f64, f64)> {
        (0..=steps)
            .map(|k| {
                let t = k as f64 / steps as f64;
                (from.0 + t * (to.0 - from.0), from.1 + t * (to.1 - from.1))
            })
            .collect()
    }

    #[test]
    fn case_a_all_long_prunes_nothing() {
        let g = graph_of(&[
            line((0.0, 0.0), (10.0, 0.0), 10),
            line((0.0, 0.0), (-10.0, 0.0), 10),
            line((0.0, 0.0), (0.0, 10.0), 10),
        ]);
        let (p, _, _, n) = prune_graph(&g, 5.0, 0.0);
        assert_eq!(n, 0);
        assert_eq!(p.edges.len(), 30);
    }

    #[test]
    fn case_b_one_short_branch_between_two_trunks() {
        let g = graph_of(&[
            line((0.0, 0.0), (10.0, 0.0), 10),
            line((0.0, 0.0), (-10.0, 0.0), 10),
            line((0.0, 0.0), (0.0, 2.0), 2),
        ]);
        let (p, attached, original, n) = prune_graph(&g, 5.0, 0.0);
        assert_eq!(n, 2);
        assert_eq!(p.edges.len(), 20);
        // The spur's two vertices hang from the junction.
        let j = original
            .iter()
            .position(|&o| g.pos[o as usize] == Point::ZERO)
            .unwrap();
        assert_eq!(attached[j].len(), 2);
    }

    #[test]
    fn case_c_two_short_branches_and_one_trunk_keeps_the_longer_spur() {
        let g = graph_of(&[
            line((0.0, 0.0), (10.0, 0.0), 10),
            line((0.0, 0.0), (-1.0, 1.0), 1),
            line((0.0, 0.0), (-3.0, -0.0001), 3),
        ]);
        let (p, _, _, n) = prune_graph(&g, 5.0, 0.0);
        assert_eq!(n, 1, "only the shorter spur goes");
        assert_eq!(p.edges.len(), 13);
        assert!(p.pos.iter().any(|q| q.x <= -2.9));
    }

    #[test]
    fn branch_into_a_cycle_is_long() {
        // A small square loop with a tail: the loop edges are never pruned.
        let g = graph_of(&[
            vec![(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0), (0.0, 0.0)],
            line((0.0, 0.0), (-1.0, 0.0), 1),
        ]);
        let (p, _, _, _) = prune_graph(&g, 5.0, 0.0);
        assert!(p.edges.len() >= 4);
    }
}

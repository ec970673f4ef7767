//! Stage 8 — partition of the pruned skeleton into simple paths (paper §4.3, Fig. 8).
//!
//! The paper repeatedly takes the longest path between two terminals (degree-1 vertices),
//! removes its edges (junction vertices stay and may be shared by several paths) and goes on
//! until no edge is left; a closed skeleton without terminals has one edge removed first and
//! added back, which gives a closed path. Precise version (ALGORITHM.md Stage 8), per connected
//! component of the remaining edges:
//! - **pure cycle** (all degrees 2): walk it from its lowest vertex → one closed path;
//! - **tree**: the longest terminal-to-terminal path is the tree's diameter, found exactly by
//!   two farthest-point sweeps;
//! - **cycles and ≥ 2 terminals**: contract degree-2 chains into a chain graph; if it has at
//!   most [`PartitionParams::exhaustive_junctions`] junctions, search simple paths exhaustively
//!   (with a step budget), otherwise sweep a maximum-length spanning tree;
//! - **cycles and < 2 terminals**: remove cycle edges at junctions until there are two
//!   terminals (or a pure cycle), extract, then append each removed edge to the path when it
//!   joins one of its ends. A path that ends on its own interior vertex (a "6") is split into
//!   the closed loop and the open tail, sharing the junction [our choice: ALGORITHM.md keeps
//!   it as one open polyline, but then a closed curve with a surviving spur comes out open].
//!
//! Paths are open unless they come from a pure cycle. Cost O(V) per extracted path on trees.

use crate::error::InvariantError;
use crate::geom::Graph;
use crate::params::PartitionParams;
use crate::stages::prune::PrunedSkeleton;

/// A simple path through a pruned skeleton graph.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Path {
    /// Vertex indices into the segment's pruned graph, in order (a closed path does not repeat
    /// its first vertex).
    pub verts: Vec<u32>,
    /// `true` when the path is a cycle.
    pub closed: bool,
}

/// The paths of one segment.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct SegmentPaths {
    /// Segment id.
    pub segment: u32,
    /// Paths in extraction order (longest first).
    pub paths: Vec<Path>,
}

/// Output of Stage 8.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Paths {
    /// One entry per segment, in segment order.
    pub segments: Vec<SegmentPaths>,
}

impl Paths {
    /// Total number of paths.
    pub fn count(&self) -> usize {
        self.segments.iter().map(|s| s.paths.len()).sum()
    }

    /// Checks: indices in range, consecutive vertices adjacent, every edge used exactly once.
    pub fn validate(&self, pruned: &PrunedSkeleton) -> Result<(), InvariantError> {
        for (s, p) in self.segments.iter().zip(&pruned.segments) {
            let e =
                |m: String| InvariantError::new("partition", format!("segment {}: {m}", s.segment));
            let g = &p.graph;
            let mut edge_id = std::collections::HashMap::new();
            for (k, ed) in g.edges.iter().enumerate() {
                edge_id.insert((ed[0], ed[1]), k);
            }
            let mut used = vec![0u32; g.edges.len()];
            for path in &s.paths {
                let n = path.verts.len();
                if n < 2 || (path.closed && n < 3) {
                    return Err(e(format!("path with {n} vertices")));
                }
                let m = if path.closed { n } else { n - 1 };
                for k in 0..m {
                    let (a, b) = (path.verts[k], path.verts[(k + 1) % n]);
                    match edge_id.get(&(a.min(b), a.max(b))) {
                        Some(&id) => used[id] += 1,
                        None => return Err(e(format!("{a}-{b} is not an edge"))),
                    }
                }
            }
            if let Some(k) = used.iter().position(|&u| u != 1) {
                return Err(e(format!("edge {k} used {} times", used[k])));
            }
        }
        Ok(())
    }
}

/// A chain of degree-2 vertices between two nodes of the chain graph: (first node, last node,
/// length, vertices, edges).
type Chain = (u32, u32, f64, Vec<u32>, Vec<u32>);

struct Work<'a> {
    g: &'a Graph,
    adj: Vec<Vec<(u32, u32)>>,
    alive: Vec<bool>,
    len: Vec<f64>,
    params: &'a PartitionParams,
}

impl Work<'_> {
    fn degree(&self, v: u32) -> usize {
        self.adj[v as usize]
            .iter()
            .filter(|&&(_, e)| self.alive[e as usize])
            .count()
    }

    /// Vertices and alive edges of the component of `start`.
    fn component(&self, start: u32) -> (Vec<u32>, Vec<u32>) {
        let mut seen = std::collections::BTreeSet::new();
        let mut edges = std::collections::BTreeSet::new();
        let mut st = vec![start];
        seen.insert(start);
        while let Some(v) = st.pop() {
            for &(w, e) in &self.adj[v as usize] {
                if !self.alive[e as usize] {
                    continue;
                }
                edges.insert(e);
                if seen.insert(w) {
                    st.push(w);
                }
            }
        }
        (seen.into_iter().collect(), edges.into_iter().collect())
    }

    /// Farthest vertex from `src` over alive edges restricted to `allowed` edges (a tree), with
    /// parent pointers.
    fn sweep(
        &self,
        src: u32,
        allowed: &[bool],
    ) -> (u32, std::collections::HashMap<u32, (u32, u32)>) {
        let mut dist = std::collections::HashMap::new();
        let mut parent = std::collections::HashMap::new();
        dist.insert(src, 0.0f64);
        let mut st = vec![src];
        let (mut best, mut best_d) = (src, 0.0);
        while let Some(v) = st.pop() {
            let dv = dist[&v];
            if dv > best_d || (dv == best_d && v < best) {
                best = v;
                best_d = dv;
            }
            for &(w, e) in &self.adj[v as usize] {
                if !allowed[e as usize] || dist.contains_key(&w) {
                    continue;
                }
                dist.insert(w, dv + self.len[e as usize]);
                parent.insert(w, (v, e));
                st.push(w);
            }
        }
        (best, parent)
    }

    /// Longest path in the tree formed by `allowed` edges containing `start`: (vertices, edges).
    fn tree_diameter(&self, start: u32, allowed: &[bool]) -> (Vec<u32>, Vec<u32>) {
        let (a, _) = self.sweep(start, allowed);
        let (b, parent) = self.sweep(a, allowed);
        let mut verts = vec![b];
        let mut edges = Vec::new();
        let mut v = b;
        while v != a {
            let (p, e) = parent[&v];
            verts.push(p);
            edges.push(e);
            v = p;
        }
        verts.reverse();
        edges.reverse();
        (verts, edges)
    }

    /// Longest terminal-to-terminal path in a component with cycles (chain-graph search).
    fn longest_terminal_path(&self, verts: &[u32], edges: &[u32]) -> (Vec<u32>, Vec<u32>) {
        // Chain graph: nodes = vertices of degree != 2.
        let nodes: Vec<u32> = verts
            .iter()
            .copied()
            .filter(|&v| self.degree(v) != 2)
            .collect();
        let junctions = nodes.iter().filter(|&&v| self.degree(v) > 2).count();
        let mut chains: Vec<Chain> = Vec::new();
        let mut edge_done = std::collections::HashSet::new();
        for &a in &nodes {
            for &(w, e) in &self.adj[a as usize] {
                if !self.alive[e as usize] || edge_done.contains(&e) {
                    continue;
                }
                let (mut cur, mut ce) = (w, e);
                let mut cv = vec![a];
                let mut cedges = Vec::new();
                let mut l = 0.0;
                loop {
                    edge_done.insert(ce);
                    cedges.push(ce);
                    cv.push(cur);
                    l += self.len[ce as usize];
                    if self.degree(cur) != 2 {
                        break;
                    }
                    let next = self.adj[cur as usize]
                        .iter()
                        .find(|&&(_, e2)| self.alive[e2 as usize] && e2 != ce);
                    match next {
                        Some(&(x, e2)) => {
                            cur = x;
                            ce = e2;
                        }
                        None => break,
                    }
                }
                chains.push((a, cur, l, cv, cedges));
            }
        }
        let node_ix: std::collections::HashMap<u32, usize> =
            nodes.iter().enumerate().map(|(k, &v)| (v, k)).collect();
        let mut cadj: Vec<Vec<(usize, usize)>> = vec![Vec::new(); nodes.len()];
        for (k, c) in chains.iter().enumerate() {
            let (ia, ib) = (node_ix[&c.0], node_ix[&c.1]);
            if ia == ib {
                continue; // a loop chain can never be part of a simple path between nodes
            }
            cadj[ia].push((ib, k));
            cadj[ib].push((ia, k));
        }
        let terminals: Vec<usize> = (0..nodes.len())
            .filter(|&k| self.degree(nodes[k]) == 1)
            .collect();

        let mut best: Option<(f64, usize, Vec<usize>)> = None;
        if junctions <= self.params.exhaustive_junctions {
            let mut budget: usize = 2_000_000;
            let mut on = vec![false; nodes.len()];
            let mut route = Vec::new();
            for &t in &terminals {
                on[t] = true;
                dfs(
                    t,
                    0.0,
                    &cadj,
                    &chains,
                    &terminals,
                    &mut on,
                    &mut route,
                    &mut best,
                    &mut budget,
                    t,
                );
                on[t] = false;
                if budget == 0 {
                    best = None;
                    break;
                }
            }
        }
        if let Some((_, start, route)) = best {
            let mut pv = Vec::new();
            let mut pe = Vec::new();
            let mut at = nodes[start];
            pv.push(at);
            for &k in &route {
                let c = &chains[k];
                if c.0 == at {
                    pv.extend_from_slice(&c.3[1..]);
                    pe.extend_from_slice(&c.4);
                    at = c.1;
                } else {
                    let rv: Vec<u32> = c.3.iter().rev().copied().collect();
                    pv.extend_from_slice(&rv[1..]);
                    pe.extend(c.4.iter().rev());
                    at = c.0;
                }
            }
            return (pv, pe);
        }
        // Fallback: maximum-length spanning tree (Kruskal), then its diameter.
        let mut order: Vec<u32> = edges.to_vec();
        order.sort_by(|&a, &b| {
            self.len[b as usize]
                .total_cmp(&self.len[a as usize])
                .then(a.cmp(&b))
        });
        let mut parent: std::collections::HashMap<u32, u32> =
            verts.iter().map(|&v| (v, v)).collect();
        fn root(p: &mut std::collections::HashMap<u32, u32>, mut x: u32) -> u32 {
            while p[&x] != x {
                let up = p[&p[&x]];
                p.insert(x, up);
                x = up;
            }
            x
        }
        let mut allowed = vec![false; self.g.edges.len()];
        for e in order {
            let [a, b] = self.g.edges[e as usize];
            let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
            if ra != rb {
                parent.insert(ra, rb);
                allowed[e as usize] = true;
            }
        }
        self.tree_diameter(verts[0], &allowed)
    }
}

#[allow(clippy::too_many_arguments)]
fn dfs(
    node: usize,
    len: f64,
    cadj: &[Vec<(usize, usize)>],
    chains: &[Chain],
    terminals: &[usize],
    on: &mut [bool],
    route: &mut Vec<usize>,
    best: &mut Option<(f64, usize, Vec<usize>)>,
    budget: &mut usize,
    start: usize,
) {
    if *budget == 0 {
        return;
    }
    *budget -= 1;
    if node != start && terminals.contains(&node) {
        if best.as_ref().is_none_or(|b| len > b.0) {
            *best = Some((len, start, route.clone()));
        }
        return;
    }
    for &(w, k) in &cadj[node] {
        if on[w] {
            continue;
        }
        on[w] = true;
        route.push(k);
        dfs(
            w,
            len + chains[k].2,
            cadj,
            chains,
            terminals,
            on,
            route,
            best,
            budget,
            start,
        );
        route.pop();
        on[w] = false;
    }
}

/// Partitions one pruned graph into paths.
pub fn partition_graph(g: &Graph, params: &PartitionParams) -> Vec<Path> {
    let mut w = Work {
        g,
        adj: g.adjacency(),
        alive: vec![true; g.edges.len()],
        len: (0..g.edges.len()).map(|k| g.edge_length(k)).collect(),
        params,
    };
    let mut paths = Vec::new();
    let mut cursor = 0u32;
    while (cursor as usize) < g.len() {
        if w.degree(cursor) == 0 {
            cursor += 1;
            continue;
        }
        let (verts, edges) = w.component(cursor);
        let is_tree = edges.len() + 1 == verts.len();
        let pure_cycle = verts.iter().all(|&v| w.degree(v) == 2);
        if pure_cycle {
            // Walk the cycle from its lowest vertex.
            let start = verts[0];
            let mut path = vec![start];
            let (mut prev_e, mut cur) = (u32::MAX, start);
            while let Some(&(nx, e)) = w.adj[cur as usize]
                .iter()
                .find(|&&(_, e)| w.alive[e as usize] && e != prev_e)
            {
                w.alive[e as usize] = false;
                if nx == start {
                    break;
                }
                path.push(nx);
                prev_e = e;
                cur = nx;
            }
            for e in edges {
                w.alive[e as usize] = false;
            }
            paths.push(Path {
                closed: path.len() >= 3,
                verts: path,
            });
            continue;
        }
        let terminals = verts.iter().filter(|&&v| w.degree(v) == 1).count();
        let (pv, pe, removed) = if is_tree {
            let allowed = w.alive.clone();
            let (pv, pe) = w.tree_diameter(verts[0], &allowed);
            (pv, pe, Vec::new())
        } else if terminals >= 2 {
            let (pv, pe) = w.longest_terminal_path(&verts, &edges);
            (pv, pe, Vec::new())
        } else {
            // Remove cycle edges at junctions until two terminals exist or a pure cycle is left.
            let mut removed = Vec::new();
            loop {
                let (cv, ce) = w.component(cursor_of(&verts, &w));
                let t = cv.iter().filter(|&&v| w.degree(v) == 1).count();
                let pure = cv.iter().all(|&v| w.degree(v) == 2);
                if t >= 2 || pure || ce.is_empty() {
                    break;
                }
                let Some(e) = cycle_edge_at_junction(&w, &cv, &ce) else {
                    break;
                };
                w.alive[e as usize] = false;
                removed.push(e);
            }
            let start = cursor_of(&verts, &w);
            let (cv, ce) = w.component(start);
            let (pv, pe) = if cv.iter().all(|&v| w.degree(v) == 2) {
                // Pure cycle left: open it at a removed edge's endpoint.
                let allowed: Vec<bool> = w.alive.clone();
                let mut a2 = allowed.clone();
                if let Some(&e) = ce.first() {
                    a2[e as usize] = false;
                }
                w.tree_diameter(cv[0], &a2)
            } else if ce.len() + 1 == cv.len() {
                let allowed = w.alive.clone();
                w.tree_diameter(cv[0], &allowed)
            } else {
                w.longest_terminal_path(&cv, &ce)
            };
            (pv, pe, removed)
        };
        let mut pv = pv;
        for &e in &pe {
            w.alive[e as usize] = false;
        }
        // Re-append removed edges that join a path end.
        for e in removed {
            let [a, b] = g.edges[e as usize];
            let (first, last) = (pv[0], pv[pv.len() - 1]);
            if last == a || last == b {
                pv.push(if last == a { b } else { a });
            } else if first == a || first == b {
                pv.insert(0, if first == a { b } else { a });
            } else {
                w.alive[e as usize] = true; // extracted later as its own path
            }
        }
        if pe.is_empty() {
            // Should not happen; avoid an endless loop.
            for e in edges {
                w.alive[e as usize] = false;
            }
            continue;
        }
        // A path that returns to its first vertex is a cycle (a loop opened at a junction);
        // one that ends on its own interior vertex (a "6") is a loop with a tail: output the
        // loop closed and the tail open.
        let last = pv[pv.len() - 1];
        match pv[..pv.len() - 1].iter().position(|&v| v == last) {
            Some(0) if pv.len() >= 4 => {
                pv.pop();
                paths.push(Path {
                    verts: pv,
                    closed: true,
                });
            }
            Some(i) if pv.len() - i >= 4 => {
                let mut lp = pv.split_off(i);
                lp.pop();
                pv.push(lp[0]);
                paths.push(Path {
                    verts: lp,
                    closed: true,
                });
                paths.push(Path {
                    verts: pv,
                    closed: false,
                });
            }
            _ => paths.push(Path {
                verts: pv,
                closed: false,
            }),
        }
        // The mirrored case: the path starts on its own interior vertex.
        if let Some(p) = paths.last_mut() {
            if !p.closed {
                let first = p.verts[0];
                if let Some(i) = p.verts[1..].iter().position(|&v| v == first).map(|i| i + 1) {
                    if i >= 3 && i + 1 < p.verts.len() {
                        let tail = p.verts.split_off(i);
                        let lp = std::mem::replace(&mut p.verts, tail);
                        p.closed = false;
                        paths.push(Path {
                            verts: lp,
                            closed: true,
                        });
                    }
                }
            }
        }
    }
    paths
}

fn cursor_of(verts: &[u32], w: &Work) -> u32 {
    verts
        .iter()
        .copied()
        .find(|&v| w.degree(v) > 0)
        .unwrap_or(verts[0])
}

/// An alive edge incident to a junction whose removal keeps the component connected.
fn cycle_edge_at_junction(w: &Work, verts: &[u32], edges: &[u32]) -> Option<u32> {
    for &v in verts {
        if w.degree(v) < 3 {
            continue;
        }
        for &(_, e) in &w.adj[v as usize] {
            if !w.alive[e as usize] {
                continue;
            }
            // Bridge test: is the other endpoint still reachable from v without e?
            let [a, b] = w.g.edges[e as usize];
            let mut seen = std::collections::HashSet::new();
            let mut st = vec![a];
            seen.insert(a);
            let mut reached = false;
            while let Some(x) = st.pop() {
                if x == b {
                    reached = true;
                    break;
                }
                for &(y, f) in &w.adj[x as usize] {
                    if f != e && w.alive[f as usize] && seen.insert(y) {
                        st.push(y);
                    }
                }
            }
            if reached {
                return Some(e);
            }
        }
    }
    let _ = edges;
    None
}

/// Partitions every segment's pruned skeleton.
pub fn partition(pruned: &PrunedSkeleton, params: &PartitionParams) -> Paths {
    Paths {
        segments: pruned
            .segments
            .iter()
            .map(|s| SegmentPaths {
                segment: s.segment,
                paths: partition_graph(&s.graph, params),
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::Point;

    fn graph(points: &[(f64, f64)], edges: &[(u32, u32)]) -> Graph {
        Graph {
            pos: points.iter().map(|&(x, y)| Point::new(x, y)).collect(),
            radius: vec![0.1; points.len()],
            edges: edges.iter().map(|&(a, b)| [a.min(b), a.max(b)]).collect(),
        }
    }

    fn check(g: &Graph, paths: &[Path]) {
        let ps = PrunedSkeleton {
            segments: vec![crate::stages::prune::PrunedSegment {
                segment: 1,
                graph: g.clone(),
                attached: vec![Vec::new(); g.len()],
                original: (0..g.len() as u32).collect(),
                pruned_edges: 0,
            }],
        };
        Paths {
            segments: vec![SegmentPaths {
                segment: 1,
                paths: paths.to_vec(),
            }],
        }
        .validate(&ps)
        .unwrap();
    }

    #[test]
    fn square_cycle_is_one_closed_path() {
        let g = graph(
            &[(0., 0.), (1., 0.), (1., 1.), (0., 1.)],
            &[(0, 1), (1, 2), (2, 3), (3, 0)],
        );
        let p = partition_graph(&g, &PartitionParams::default());
        check(&g, &p);
        assert_eq!(p.len(), 1);
        assert!(p[0].closed);
        assert_eq!(p[0].verts.len(), 4);
    }

    #[test]
    fn t_shape_gives_longest_path_then_the_stem() {
        // bar from (-3,0) to (3,0) through (0,0); stem (0,0)-(0,-2).
        let g = graph(
            &[(-3., 0.), (0., 0.), (3., 0.), (0., -1.), (0., -2.)],
            &[(0, 1), (1, 2), (1, 3), (3, 4)],
        );
        let p = partition_graph(&g, &PartitionParams::default());
        check(&g, &p);
        assert_eq!(p.len(), 2);
        assert_eq!(p[0].verts.len(), 3);
        assert!(!p[0].closed && !p[1].closed);
        assert_eq!(p[1].verts.len(), 3);
    }

    #[test]
    fn six_shape_is_a_closed_loop_and_an_open_tail() {
        // Loop 1-2-3-4-1 with tail 0-1.
        let g = graph(
            &[(0., -3.), (0., 0.), (1., 1.), (0., 2.), (-1., 1.)],
            &[(0, 1), (1, 2), (2, 3), (3, 4), (4, 1)],
        );
        let p = partition_graph(&g, &PartitionParams::default());
        check(&g, &p);
        // The loop comes out closed, the tail open, sharing the junction vertex 1.
        assert_eq!(p.len(), 2, "{p:?}");
        let lp = p.iter().find(|q| q.closed).unwrap();
        let tail = p.iter().find(|q| !q.closed).unwrap();
        assert_eq!(lp.verts.len(), 4);
        assert!(lp.verts.contains(&1));
        assert_eq!(tail.verts.len(), 2);
        assert!(tail.verts.contains(&0) && tail.verts.contains(&1));
    }

    #[test]
    fn loop_with_two_tails_and_theta() {
        // Loop with two tails: terminals 0 and 5.
        let g = graph(
            &[
                (-3., 0.),
                (-1., 0.),
                (0., 1.),
                (1., 0.),
                (0., -1.),
                (3., 0.),
            ],
            &[(0, 1), (1, 2), (2, 3), (3, 4), (4, 1), (3, 5)],
        );
        let p = partition_graph(&g, &PartitionParams::default());
        check(&g, &p);
        assert_eq!(p.len(), 2);
        // Theta: two junctions joined by three chains.
        let g = graph(
            &[(0., 0.), (1., 1.), (2., 0.), (1., 0.), (1., -1.)],
            &[(0, 1), (1, 2), (0, 3), (3, 2), (0, 4), (4, 2)],
        );
        let p = partition_graph(&g, &PartitionParams::default());
        check(&g, &p);
        assert!(!p.is_empty());
    }
}

use super::Point;

/// An undirected geometric graph: the skeleton of one segment.
///
/// Topology (`edges`) is kept apart from coordinates (`pos`, `radius`).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Graph {
    /// Vertex positions (unit-box coordinates).
    pub pos: Vec<Point>,
    /// Radius of the maximal inscribed circle at each vertex (unit-box units).
    pub radius: Vec<f64>,
    /// Undirected edges as vertex index pairs, each stored once with `a < b`.
    pub edges: Vec<[u32; 2]>,
}

impl Graph {
    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// `true` when the graph has no vertices.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Adjacency lists: for each vertex, `(neighbour, edge index)` pairs.
    pub fn adjacency(&self) -> Vec<Vec<(u32, u32)>> {
        let mut adj = vec![Vec::new(); self.pos.len()];
        for (k, e) in self.edges.iter().enumerate() {
            adj[e[0] as usize].push((e[1], k as u32));
            adj[e[1] as usize].push((e[0], k as u32));
        }
        adj
    }

    /// Euclidean length of edge `k`.
    pub fn edge_length(&self, k: usize) -> f64 {
        let [a, b] = self.edges[k];
        self.pos[a as usize].dist(self.pos[b as usize])
    }

    /// Keeps the edges where `keep` is true, drops vertices left without edges, and renumbers.
    /// Returns the new graph and, for every old vertex, its new index (`u32::MAX` if dropped).
    pub fn retain_edges(&self, keep: &[bool]) -> (Graph, Vec<u32>) {
        let mut used = vec![false; self.pos.len()];
        for (k, e) in self.edges.iter().enumerate() {
            if keep[k] {
                used[e[0] as usize] = true;
                used[e[1] as usize] = true;
            }
        }
        let mut map = vec![u32::MAX; self.pos.len()];
        let mut g = Graph::default();
        for (v, &u) in used.iter().enumerate() {
            if u {
                map[v] = g.pos.len() as u32;
                g.pos.push(self.pos[v]);
                g.radius.push(self.radius[v]);
            }
        }
        for (k, e) in self.edges.iter().enumerate() {
            if keep[k] {
                g.edges.push([map[e[0] as usize], map[e[1] as usize]]);
            }
        }
        (g, map)
    }

    /// Checks: indices in range, no self loops, finite coordinates and radii, sizes agree.
    pub fn validate(&self) -> Result<(), String> {
        if self.radius.len() != self.pos.len() {
            return Err("radius and pos lengths differ".into());
        }
        let n = self.pos.len() as u32;
        for e in &self.edges {
            if e[0] >= n || e[1] >= n {
                return Err(format!("edge {e:?} out of range ({n} vertices)"));
            }
            if e[0] == e[1] {
                return Err(format!("self loop at {}", e[0]));
            }
        }
        if self.pos.iter().any(|p| !p.is_finite()) || self.radius.iter().any(|r| !r.is_finite()) {
            return Err("non-finite vertex".into());
        }
        Ok(())
    }
}

//! A static 2-D k-d tree for k-nearest-neighbour queries over the dense samples.
//!
//! Why not `kiddo`: its trees split on the axes in turn, which degenerates on the samples of
//! axis-aligned straight runs (all on one x or one y, as on rectangles, glyph stems and
//! Hershey strokes): scoring a 1M-vertex axis-aligned rectangle took 18 s with
//! `kiddo::ImmutableKdTree` against 5 s for `score.py`.  This tree splits every node at the
//! median of its wider bounding-box side (as scipy's cKDTree splits on its widest side) and
//! prunes by the distance to each node's bounding box, so straight runs cost nothing extra.

/// Points per leaf.
const LEAF: usize = 12;
/// Largest `k` a query may ask for.
pub(crate) const K_MAX: usize = 16;

#[derive(Clone, Copy)]
struct Node {
    /// Bounding box `[xmin, ymin, xmax, ymax]` of the node's points.
    bbox: [f64; 4],
    /// Range of the node's points in the permuted arrays.
    lo: u32,
    hi: u32,
    /// Index of the first child (the second is `left + 1`); 0 for a leaf.
    left: u32,
}

/// A static k-d tree over 2-D points; items are the indices of the points it was built from.
pub(crate) struct KdTree {
    xs: Vec<f64>,
    ys: Vec<f64>,
    ids: Vec<u32>,
    nodes: Vec<Node>,
}

fn bbox_of(xs: &[f64], ys: &[f64], ids: &[u32]) -> [f64; 4] {
    let mut b = [
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    ];
    for &i in ids {
        let (x, y) = (xs[i as usize], ys[i as usize]);
        b[0] = b[0].min(x);
        b[1] = b[1].min(y);
        b[2] = b[2].max(x);
        b[3] = b[3].max(y);
    }
    b
}

#[inline]
fn box_dist2(b: &[f64; 4], x: f64, y: f64) -> f64 {
    let dx = (b[0] - x).max(x - b[2]).max(0.0);
    let dy = (b[1] - y).max(y - b[3]).max(0.0);
    dx * dx + dy * dy
}

impl KdTree {
    /// Builds the tree over `pts` (at most `u32::MAX` finite points).
    pub fn new(pts: impl Iterator<Item = (f64, f64)>) -> KdTree {
        let (xs, ys): (Vec<f64>, Vec<f64>) = pts.unzip();
        let n = xs.len();
        let mut ids: Vec<u32> = (0..n as u32).collect();
        let mut nodes = vec![Node {
            bbox: bbox_of(&xs, &ys, &ids),
            lo: 0,
            hi: n as u32,
            left: 0,
        }];
        let mut todo = vec![0usize];
        while let Some(k) = todo.pop() {
            let Node { bbox, lo, hi, .. } = nodes[k];
            let (lo, hi) = (lo as usize, hi as usize);
            if hi - lo <= LEAF {
                continue;
            }
            let mid = lo + (hi - lo) / 2;
            let coord: &[f64] = if bbox[2] - bbox[0] >= bbox[3] - bbox[1] {
                &xs
            } else {
                &ys
            };
            ids[lo..hi].select_nth_unstable_by(mid - lo, |&a, &b| {
                coord[a as usize].total_cmp(&coord[b as usize])
            });
            let left = nodes.len();
            for (a, b) in [(lo, mid), (mid, hi)] {
                nodes.push(Node {
                    bbox: bbox_of(&xs, &ys, &ids[a..b]),
                    lo: a as u32,
                    hi: b as u32,
                    left: 0,
                });
            }
            nodes[k].left = left as u32;
            todo.push(left);
            todo.push(left + 1);
        }
        let px = ids.iter().map(|&i| xs[i as usize]).collect();
        let py = ids.iter().map(|&i| ys[i as usize]).collect();
        KdTree {
            xs: px,
            ys: py,
            ids,
            nodes,
        }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.ids.len()
    }

    /// The `out.len()` (`≤ min(len, K_MAX)`) nearest points to `(x, y)`, nearest first, as
    /// `(squared distance, item)`.  Returns how many were filled.
    pub fn nearest(&self, x: f64, y: f64, out: &mut [(f64, usize)]) -> usize {
        let k = out.len().min(self.len()).min(K_MAX);
        if k == 0 {
            return 0;
        }
        let mut best = [(f64::INFINITY, 0usize); K_MAX];
        let mut count = 0usize;
        // depth ≤ 33 for u32 point counts, and the stack holds at most one node per level plus
        // the two children of the current one
        let mut stack = [(0u32, 0.0f64); 128];
        stack[0] = (0, box_dist2(&self.nodes[0].bbox, x, y));
        let mut top = 1usize;
        while top > 0 {
            top -= 1;
            let (ni, bd2) = stack[top];
            // `>=`, not `>`: a node no nearer than the k-th best cannot improve it (the leaf
            // scan only takes strictly nearer points), and with `>` a query among many
            // coincident points visited every node (found by the degenerate-input tests: 10⁶
            // points on one spot took minutes in the density scan).
            if count == k && bd2 >= best[k - 1].0 {
                continue;
            }
            let node = self.nodes[ni as usize];
            if node.left == 0 {
                for j in node.lo as usize..node.hi as usize {
                    let dx = self.xs[j] - x;
                    let dy = self.ys[j] - y;
                    let d2 = dx * dx + dy * dy;
                    if count < k || d2 < best[k - 1].0 {
                        // insertion keeping ascending order, after equal distances
                        let mut p = count.min(k - 1);
                        while p > 0 && best[p - 1].0 > d2 {
                            best[p] = best[p - 1];
                            p -= 1;
                        }
                        best[p] = (d2, self.ids[j] as usize);
                        count = (count + 1).min(k);
                    }
                }
            } else {
                let (l, r) = (node.left, node.left + 1);
                let dl = box_dist2(&self.nodes[l as usize].bbox, x, y);
                let dr = box_dist2(&self.nodes[r as usize].bbox, x, y);
                // push the farther child first so that the nearer one is searched first
                let (first, second) = if dl <= dr {
                    ((r, dr), (l, dl))
                } else {
                    ((l, dl), (r, dr))
                };
                stack[top] = first;
                stack[top + 1] = second;
                top += 2;
            }
        }
        out[..k].copy_from_slice(&best[..k]);
        k
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_brute_force() {
        // a deterministic scatter plus collinear runs on both axes
        let mut pts: Vec<(f64, f64)> = (0..500)
            .map(|i| {
                let t = i as f64 * 0.618_033_988_75;
                ((t * 7.3).sin() * 3.0, (t * 3.1).cos() * 2.0)
            })
            .collect();
        pts.extend((0..300).map(|i| (i as f64 * 0.01, 1.0)));
        pts.extend((0..300).map(|i| (-1.0, i as f64 * 0.01)));
        let tree = KdTree::new(pts.iter().copied());
        let mut out = [(0.0, 0usize); 5];
        for q in 0..200 {
            let (x, y) = ((q as f64 * 0.37).sin() * 4.0, (q as f64 * 0.91).cos() * 3.0);
            let mut d: Vec<f64> = pts
                .iter()
                .map(|&(px, py)| (px - x) * (px - x) + (py - y) * (py - y))
                .collect();
            d.sort_by(f64::total_cmp);
            assert_eq!(tree.nearest(x, y, &mut out), 5);
            for j in 0..5 {
                assert_eq!(out[j].0, d[j]);
                let (px, py) = pts[out[j].1];
                assert_eq!((px - x) * (px - x) + (py - y) * (py - y), d[j]);
            }
        }
        let one = KdTree::new([(1.0, 2.0)].into_iter());
        assert_eq!(one.nearest(0.0, 0.0, &mut out), 1);
        assert_eq!(out[0], (5.0, 0));
    }

    /// Regression (degenerate-input tests of issue 7): a query among many coincident points
    /// visited every node, so the k-NN pass of the density scan was quadratic and 10⁶
    /// points on one spot ran for minutes. The pruning must stop at equal distances.
    #[test]
    fn coincident_points_do_not_visit_every_node() {
        let n = 200_000;
        let tree = KdTree::new(std::iter::repeat_n((0.5, 0.5), n));
        let mut out = [(0.0, 0usize); 7];
        // Quadratic behaviour would be 4·10¹⁰ distance evaluations here: minutes, not
        // milliseconds. Every answer is at distance 0.
        for _ in 0..n {
            assert_eq!(tree.nearest(0.5, 0.5, &mut out), 7);
            assert!(out.iter().all(|&(d, _)| d == 0.0));
        }
    }
}

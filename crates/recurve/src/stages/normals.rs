//! Stage 10 — feature-preserving smoothing (paper §5, Eqs. 7–13): bilateral filtering of the
//! edge normals, then a vertex update that fits the curve to the filtered normals. It smooths
//! jagged runs and restores sharp corners.
//!
//! **Normal filter (Eqs. 7–8).** For edge `e_i` with unit normal `n_i` and midpoint `c_i`:
//! `n̄_i = normalize(Σ_j W_c(‖c_i − c_j‖) W_s(δ_ij) n_j)`, `δ_ij = 1 − n_i·n_j`,
//! `W_s = (δ − μ_i)²` for `δ < μ_i`, else 0, `W_c = G_{σ_c}`. Readings (ALGORITHM.md Stage 10):
//! the lost "≠" of the neighbourhood is restored; Eq. 7 is normalized; if every weight is 0,
//! `n̄_i = n_i`. The extracted `μ_i = mean δ²` nearly disables the filter, so the default is
//! [`MuMode::Fixed`]`(0.5)` (normals more than 60° apart are never averaged), with a window of
//! `k = 2` edges each side and `σ_c = k·ℓ̄` (ℓ̄ the curve's mean edge length); the literal and
//! prose readings are available as [`MuMode::MeanSquared`] and [`MuMode::Mean`].
//!
//! **Vertex update (Eq. 13).** `v' = v + λ Σ_j ℓ_j ((c_j − v)·n̄_j) n̄_j / Σ_j ℓ_j` over the
//! edges incident to `v` — for a vertex shared by several curves (a junction), over **all**
//! their incident edges, so it converges to the least-squares intersection of the arm lines.
//! `n` filter passes run first, each filtering the previous pass's normals with fixed
//! midpoints; then `m` vertex passes with the final normals (the standard two-stage scheme),
//! stopping early once no vertex moves more than `tolerance_cells`.
//!
//! Cost O((n·k + m)·V).

use crate::geom::Point;
use crate::params::{FeatureParams, MuMode};
use crate::stages::projection::CurveSet;

/// Unit normals `perp(t_i)` of the edges of one curve; a zero-length edge borrows the nearest
/// defined normal (or `None` if the whole curve is degenerate).
fn edge_normals(pos: &[Point], verts: &[u32], closed: bool) -> Vec<Option<Point>> {
    let n = verts.len();
    let m = if closed { n } else { n.saturating_sub(1) };
    (0..m)
        .map(|i| {
            let a = pos[verts[i] as usize];
            let b = pos[verts[(i + 1) % n] as usize];
            (b - a).normalized().map(Point::perp)
        })
        .collect()
}

/// Runs `iterations` bilateral filter passes on the normals of one curve.
pub fn filter_normals(
    normals: &[Point],
    mids: &[Point],
    closed: bool,
    mean_edge: f64,
    p: &FeatureParams,
) -> Vec<Point> {
    let m = normals.len();
    let k = p.window as isize;
    let sigma_c = (p.sigma_c_edges * mean_edge).max(f64::MIN_POSITIVE);
    let inv = -1.0 / (2.0 * sigma_c * sigma_c);
    let mut cur = normals.to_vec();
    let mut next = cur.clone();
    for _ in 0..p.normal_iterations {
        for i in 0..m {
            let ni = cur[i];
            let nbrs = (-k..=k).filter_map(|o| {
                let j = i as isize + o;
                if closed {
                    Some(j.rem_euclid(m as isize) as usize)
                } else if j >= 0 && (j as usize) < m {
                    Some(j as usize)
                } else {
                    None
                }
            });
            let nbrs: Vec<usize> = if closed && m < (2 * k + 1) as usize {
                let mut v: Vec<usize> = nbrs.collect();
                v.sort_unstable();
                v.dedup();
                v
            } else {
                nbrs.collect()
            };
            let delta = |j: usize| 1.0 - ni.dot(cur[j]);
            let mu = match p.mu {
                MuMode::Fixed(mu) => mu,
                MuMode::Mean => nbrs.iter().map(|&j| delta(j)).sum::<f64>() / nbrs.len() as f64,
                MuMode::MeanSquared => {
                    nbrs.iter().map(|&j| delta(j).powi(2)).sum::<f64>() / nbrs.len() as f64
                }
            };
            let mut acc = Point::ZERO;
            for &j in &nbrs {
                let d = delta(j);
                if d >= mu {
                    continue;
                }
                let ws = (d - mu) * (d - mu);
                let wc = (mids[i].dist2(mids[j]) * inv).exp();
                acc += cur[j] * (wc * ws);
            }
            next[i] = acc.normalized().unwrap_or(ni);
        }
        std::mem::swap(&mut cur, &mut next);
    }
    cur
}

/// Runs Stage 10 on `set`; `h` is the cell side (for the stopping tolerance).
pub fn smooth_features(set: &CurveSet, h: f64, p: &FeatureParams) -> CurveSet {
    let mut pos = set.vertices.clone();
    // Filtered normals per curve edge.
    let mut filtered: Vec<Vec<Option<Point>>> = Vec::with_capacity(set.curves.len());
    for c in &set.curves {
        let raw = edge_normals(&pos, &c.verts, c.closed);
        let n = c.verts.len();
        let defined: Vec<usize> = (0..raw.len()).filter(|&i| raw[i].is_some()).collect();
        if defined.is_empty() {
            filtered.push(raw);
            continue;
        }
        let normals: Vec<Point> = defined
            .iter()
            .map(|&i| raw[i].unwrap_or(Point::ZERO))
            .collect();
        let mids: Vec<Point> = defined
            .iter()
            .map(|&i| pos[c.verts[i] as usize].mid(pos[c.verts[(i + 1) % n] as usize]))
            .collect();
        let total: f64 = defined
            .iter()
            .map(|&i| pos[c.verts[i] as usize].dist(pos[c.verts[(i + 1) % n] as usize]))
            .sum();
        let mean_edge = total / defined.len() as f64;
        let f = filter_normals(&normals, &mids, c.closed, mean_edge, p);
        let mut out = vec![None; raw.len()];
        for (k, &i) in defined.iter().enumerate() {
            out[i] = Some(f[k]);
        }
        filtered.push(out);
    }
    // Vertex passes (Eq. 13) over all incident edges of all curves.
    let tol = p.tolerance_cells * h;
    let mut num = vec![Point::ZERO; pos.len()];
    let mut den = vec![0.0f64; pos.len()];
    for _ in 0..p.vertex_passes {
        num.iter_mut().for_each(|v| *v = Point::ZERO);
        den.iter_mut().for_each(|v| *v = 0.0);
        for (c, normals) in set.curves.iter().zip(&filtered) {
            let n = c.verts.len();
            for (i, nb) in normals.iter().enumerate() {
                let Some(nb) = *nb else { continue };
                let (a, b) = (c.verts[i] as usize, c.verts[(i + 1) % n] as usize);
                let (pa, pb) = (pos[a], pos[b]);
                let l = pa.dist(pb);
                let mid = pa.mid(pb);
                for v in [a, b] {
                    num[v] += nb * (l * (mid - pos[v]).dot(nb));
                    den[v] += l;
                }
            }
        }
        let mut moved: f64 = 0.0;
        for v in 0..pos.len() {
            if den[v] > 0.0 {
                let d = num[v] * (p.lambda / den[v]);
                moved = moved.max(d.norm());
                pos[v] += d;
            }
        }
        if moved < tol {
            break;
        }
    }
    CurveSet {
        vertices: pos,
        curves: set.curves.clone(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stages::projection::CurveRef;

    /// Deterministic pseudo-random noise in [-1, 1].
    fn noise(k: usize) -> f64 {
        let x = (k as u64)
            .wrapping_mul(0x9E3779B97F4A7C15)
            .rotate_left(17)
            .wrapping_mul(0xBF58476D1CE4E5B9);
        (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }

    fn turning_angle_deg(a: Point, b: Point, c: Point) -> f64 {
        let (u, v) = (b - a, c - b);
        (u.cross(v).atan2(u.dot(v))).abs().to_degrees()
    }

    #[test]
    fn noisy_square_corners_come_back_sharp() {
        // Square of side 1, 25 vertices per side, noisy, each corner vertex cut inward by 30 %
        // of the vertex spacing (a blunted corner).
        let mut v = Vec::new();
        let per = 25;
        let corners = [
            Point::new(0., 0.),
            Point::new(1., 0.),
            Point::new(1., 1.),
            Point::new(0., 1.),
        ];
        for s in 0..4 {
            let (a, b) = (corners[s], corners[(s + 1) % 4]);
            for k in 0..per {
                let t = k as f64 / per as f64;
                let mut p = a.lerp(b, t);
                if k == 0 {
                    let c = Point::new(0.5, 0.5);
                    p = p + (c - p).normalized().unwrap() * (0.3 / per as f64);
                }
                let nrm = (b - a).perp().normalized().unwrap();
                p += nrm * (0.004 * noise(v.len()));
                v.push(p);
            }
        }
        let set = CurveSet {
            vertices: v.clone(),
            curves: vec![CurveRef {
                segment: 1,
                verts: (0..v.len() as u32).collect(),
                closed: true,
            }],
        };
        let p = FeatureParams::default();
        let out = smooth_features(&set, 0.04, &p);
        let pos = &out.vertices;
        let n = pos.len();
        for (s, corner) in corners.iter().enumerate() {
            let k = s * per;
            // Turning angle over a +-3 vertex chord at each corner.
            let ang = turning_angle_deg(pos[(k + n - 3) % n], pos[k], pos[(k + 3) % n]);
            assert!((ang - 90.0).abs() < 10.0, "corner {s}: turning angle {ang}");
            assert!(pos[k].dist(*corner) < 0.03, "corner {s} at {:?}", pos[k]);
        }
    }
}

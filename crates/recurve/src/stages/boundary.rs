//! Stage 4 — boundary tracing (paper §3.1.3, Eq. 2, Fig. 2).
//!
//! Every segment's boundary is a set of closed *crack* polygons on the grid lines: one outer
//! contour, counter-clockwise, and one clockwise contour per hole.
//!
//! **Reading (ALGORITHM.md Stage 4).** The extracted Eq. 2 prints "=" where the figure caption
//! says "in different segments"; we read "≠". Directed boundary edges keep the segment on their
//! **left**. Arriving at grid vertex `q` with heading `h`, with `R`/`L` the right/left turns,
//! look at the cell `AR` in the quadrant `h + R` and `AL` in `h + L`: if `AR` is in the segment
//! turn right, else if `AL` is in it go straight, else turn left. In the frame of Eq. 2 this is
//! exactly Eq. 2 with "≠"; it traces 8-connected foreground against 4-connected background, so
//! an 8-connected segment has exactly one outer contour (the paper: "only one outer boundary")
//! and a diagonal pinch vertex is visited twice. Tracing stops when the start **edge** comes
//! back (vertices can repeat). Every boundary crack starts a trace unless already used, so all
//! contours are found. Outer vs hole is the sign of the exact integer shoelace area.
//!
//! Cost O(B) in the number of boundary cracks, integer arithmetic only.

use crate::error::InvariantError;
use crate::stages::components::Components;

/// A closed crack polygon on grid vertices (cell `(i, j)` spans `[i, i+1] × [j, j+1]`).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Contour {
    /// Grid vertices, one per unit step; the closing edge back to the first is implied.
    pub verts: Vec<[i32; 2]>,
    /// Twice the signed area (shoelace): positive for the outer contour, negative for holes.
    pub area2: i64,
}

impl Contour {
    /// `true` for a counter-clockwise (outer) contour.
    pub fn is_outer(&self) -> bool {
        self.area2 > 0
    }
}

/// The contours of one segment.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct SegmentBoundary {
    /// Segment id (as in [`Components`]).
    pub segment: u32,
    /// The outer contour (counter-clockwise).
    pub outer: Contour,
    /// The holes (clockwise).
    pub holes: Vec<Contour>,
}

/// Output of Stage 4.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Boundaries {
    /// One entry per kept segment, in segment order.
    pub segments: Vec<SegmentBoundary>,
}

impl Boundaries {
    /// Checks: unit steps, closed, outer positive, holes negative.
    pub fn validate(&self) -> Result<(), InvariantError> {
        for s in &self.segments {
            if !s.outer.is_outer() {
                return Err(InvariantError::new(
                    "boundary",
                    format!(
                        "segment {}: outer contour is not counter-clockwise",
                        s.segment
                    ),
                ));
            }
            for c in std::iter::once(&s.outer).chain(&s.holes) {
                let n = c.verts.len();
                if n < 4 {
                    return Err(InvariantError::new("boundary", "contour with < 4 vertices"));
                }
                for k in 0..n {
                    let (a, b) = (c.verts[k], c.verts[(k + 1) % n]);
                    if (a[0] - b[0]).abs() + (a[1] - b[1]).abs() != 1 {
                        return Err(InvariantError::new(
                            "boundary",
                            format!("segment {}: non-unit step {a:?} -> {b:?}", s.segment),
                        ));
                    }
                }
            }
            if s.holes.iter().any(|h| h.is_outer()) {
                return Err(InvariantError::new("boundary", "hole with positive area"));
            }
        }
        Ok(())
    }
}

/// Headings: east, north, west, south. The boundary edge leaving vertex `v` with heading `k`
/// has its segment cell on the left: E → cell (vx, vy), N → (vx−1, vy), W → (vx−1, vy−1),
/// S → (vx, vy−1); that cell's side is bottom, right, top, left respectively.
const DIRS: [[i32; 2]; 4] = [[1, 0], [0, 1], [-1, 0], [0, -1]];

#[inline]
fn left_cell(v: [i32; 2], k: usize) -> [i32; 2] {
    match k {
        0 => [v[0], v[1]],
        1 => [v[0] - 1, v[1]],
        2 => [v[0] - 1, v[1] - 1],
        _ => [v[0], v[1] - 1],
    }
}

/// Traces the contours of every kept segment of `comps`.
pub fn trace(comps: &Components) -> Boundaries {
    let nx = comps.nx;
    // used[cell] bit k: the boundary edge on side k of that cell (E-heading edge = bottom side)
    // has been traced.
    let mut used = vec![0u8; comps.labels.len()];
    let mut per_segment: Vec<Vec<Contour>> = vec![Vec::new(); comps.segments.len()];
    let lab = |c: [i32; 2]| comps.label(c[0] as i64, c[1] as i64);
    for seg in &comps.segments {
        let s = seg.id;
        for &cell in &seg.cells {
            let (ci, cj) = ((cell as usize % nx) as i32, (cell as usize / nx) as i32);
            // Side k of cell (ci, cj) is a boundary edge when the neighbour across it is not s.
            // Start vertex of that edge (segment on the left): bottom (ci, cj) heading E,
            // right (ci+1, cj) heading N, top (ci+1, cj+1) heading W, left (ci, cj+1) heading S.
            let across = [[ci, cj - 1], [ci + 1, cj], [ci, cj + 1], [ci - 1, cj]];
            let starts = [[ci, cj], [ci + 1, cj], [ci + 1, cj + 1], [ci, cj + 1]];
            for k in 0..4 {
                if lab(across[k]) == s || used[cell as usize] & (1 << k) != 0 {
                    continue;
                }
                let c = trace_one(starts[k], k, s, &lab, &mut used, nx);
                per_segment[s as usize - 1].push(c);
            }
        }
    }
    let segments = per_segment
        .into_iter()
        .enumerate()
        .map(|(k, contours)| {
            let mut outer = None;
            let mut holes = Vec::new();
            for c in contours {
                if c.is_outer() && outer.is_none() {
                    outer = Some(c);
                } else {
                    holes.push(c);
                }
            }
            SegmentBoundary {
                segment: k as u32 + 1,
                // Every non-empty 8-connected segment has exactly one positive contour.
                outer: outer.unwrap_or(Contour {
                    verts: Vec::new(),
                    area2: 0,
                }),
                holes,
            }
        })
        .collect();
    Boundaries { segments }
}

fn trace_one(
    start: [i32; 2],
    start_dir: usize,
    s: u32,
    lab: &impl Fn([i32; 2]) -> u32,
    used: &mut [u8],
    nx: usize,
) -> Contour {
    let mut verts = Vec::new();
    let mut v = start;
    let mut k = start_dir;
    let mut area2: i64 = 0;
    loop {
        let cell = left_cell(v, k);
        used[cell[1] as usize * nx + cell[0] as usize] |= 1 << k;
        verts.push(v);
        let d = DIRS[k];
        let q = [v[0] + d[0], v[1] + d[1]];
        area2 += v[0] as i64 * q[1] as i64 - q[0] as i64 * v[1] as i64;
        // Right turn is k+3 (mod 4), left turn k+1.
        let (kr, kl) = ((k + 3) % 4, (k + 1) % 4);
        let (r, l) = (DIRS[kr], DIRS[kl]);
        // Quadrant (a, b) at q is the cell (q.x + (a−1)/2, q.y + (b−1)/2).
        let quad = |a: i32, b: i32| [q[0] + (a - 1) / 2, q[1] + (b - 1) / 2];
        let ar = quad(d[0] + r[0], d[1] + r[1]);
        let al = quad(d[0] + l[0], d[1] + l[1]);
        k = if lab(ar) == s {
            kr
        } else if lab(al) == s {
            k
        } else {
            kl
        };
        v = q;
        if v == start && k == start_dir {
            break;
        }
    }
    Contour { verts, area2 }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::stages::components;

    fn comps_from(rows: &[&str]) -> Components {
        components::segment(&crate::test_util::grid_from(rows), 1.0, 0.0, 1)
    }

    #[test]
    fn filled_rectangle_has_one_contour_of_its_perimeter() {
        let c = comps_from(&["....", ".###", ".###"]);
        let b = trace(&c);
        b.validate().unwrap();
        assert_eq!(b.segments.len(), 1);
        assert_eq!(b.segments[0].outer.verts.len(), 10);
        assert_eq!(b.segments[0].outer.area2, 12);
        assert!(b.segments[0].holes.is_empty());
    }

    #[test]
    fn ring_has_outer_and_one_hole() {
        let c = comps_from(&["#####", "#...#", "#...#", "#####"]);
        let b = trace(&c);
        b.validate().unwrap();
        let s = &b.segments[0];
        assert_eq!(s.outer.area2, 2 * 20);
        assert_eq!(s.holes.len(), 1);
        assert_eq!(s.holes[0].area2, -2 * 6);
        assert_eq!(s.holes[0].verts.len(), 10);
    }

    #[test]
    fn diagonal_pinch_gives_one_outer_contour_through_the_vertex_twice() {
        let c = comps_from(&["#.", ".#"]);
        let b = trace(&c);
        b.validate().unwrap();
        assert_eq!(b.segments.len(), 1);
        let o = &b.segments[0].outer;
        assert_eq!(o.verts.len(), 8);
        assert_eq!(o.area2, 4);
        let pinch = o.verts.iter().filter(|v| **v == [2, 2]).count();
        assert_eq!(pinch, 2);
    }

    #[test]
    fn every_crack_used_once_on_random_grids() {
        // Deterministic pseudo-random grids: holes = enclosed 4-connected void components.
        let mut seed = 12345u64;
        for _ in 0..100 {
            let rows: Vec<String> = (0..8)
                .map(|_| {
                    (0..8)
                        .map(|_| {
                            seed = seed
                                .wrapping_mul(6364136223846793005)
                                .wrapping_add(1442695040888963407);
                            if (seed >> 33) % 100 < 55 {
                                '#'
                            } else {
                                '.'
                            }
                        })
                        .collect()
                })
                .collect();
            let r: Vec<&str> = rows.iter().map(|s| s.as_str()).collect();
            let c = comps_from(&r);
            let b = trace(&c);
            b.validate().unwrap();
            let cracks: usize = b
                .segments
                .iter()
                .map(|s| s.outer.verts.len() + s.holes.iter().map(|h| h.verts.len()).sum::<usize>())
                .sum();
            let mut expect = 0;
            for j in 0..c.ny as i64 {
                for i in 0..c.nx as i64 {
                    let l = c.label(i, j);
                    if l == 0 {
                        continue;
                    }
                    for (di, dj) in [(0, -1), (1, 0), (0, 1), (-1, 0)] {
                        if c.label(i + di, j + dj) != l {
                            expect += 1;
                        }
                    }
                }
            }
            assert_eq!(cracks, expect);
        }
    }
}

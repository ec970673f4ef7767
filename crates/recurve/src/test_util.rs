//! Fixtures shared by the unit tests of several stages.

use crate::geom::Point;
use crate::stages::grid::{self, OccupancyGrid};

/// A grid drawn as text: `rows[0]` is the top row, `'#'` puts one point in the centre of that
/// cell; one cell per character, `d` = the longer side.
pub(crate) fn grid_from(rows: &[&str]) -> OccupancyGrid {
    let d = rows[0].len().max(rows.len());
    let h = 1.0 / d as f64;
    let mut pts = Vec::new();
    for (r, row) in rows.iter().enumerate() {
        let j = rows.len() - 1 - r;
        for (i, ch) in row.chars().enumerate() {
            if ch == '#' {
                pts.push(Point::new((i as f64 + 0.5) * h, (j as f64 + 0.5) * h));
            }
        }
    }
    let ext = Point::new(rows[0].len() as f64 * h, rows.len() as f64 * h);
    grid::build(&pts, ext, d, 1 << 20).expect("a small test grid")
}

/// Overwrites `count` pseudo-random bytes of `bytes` (a seeded LCG, deterministic) and calls
/// `read` on the result after every `every` overwrites: the readers' "corrupted input never
/// panics" tests.
#[cfg(any(feature = "ply", feature = "las", feature = "image"))]
pub(crate) fn corrupt_and_read(
    mut bytes: Vec<u8>,
    seed: u64,
    count: usize,
    every: usize,
    mut read: impl FnMut(&[u8]),
) {
    let mut state = seed;
    for k in 0..count {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let i = (state >> 33) as usize % bytes.len().max(1);
        if let Some(b) = bytes.get_mut(i) {
            *b = (state >> 20) as u8;
        }
        if k % every == 0 {
            read(&bytes);
        }
    }
}

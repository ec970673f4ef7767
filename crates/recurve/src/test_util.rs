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

//! Fixtures shared by the unit tests of several stages.

use crate::geom::Point;
use crate::params::Params;
use crate::stages::components::{self, Components};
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

/// A tiny deterministic generator of uniform numbers in `[0, 1)` for test fixtures (a 64-bit
/// LCG; statistical quality is irrelevant here, reproducibility is what matters).
pub(crate) struct Lcg(pub u64);

impl Lcg {
    /// The next state.
    pub(crate) fn next_u64(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0
    }

    /// The next uniform number in `[0, 1)`.
    pub(crate) fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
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
    let mut rng = Lcg(seed);
    for k in 0..count {
        let state = rng.next_u64();
        let i = (state >> 33) as usize % bytes.len().max(1);
        if let Some(b) = bytes.get_mut(i) {
            *b = (state >> 20) as u8;
        }
        if k % every == 0 {
            read(&bytes);
        }
    }
}

/// `f` run on a pool of `threads` threads (for tests that the result does not depend on the
/// thread count).
pub(crate) fn on_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("a thread pool")
        .install(f)
}

/// `n` points uniform in `[0, 1] × [0, height]`, from the generator seeded with `seed`.
pub(crate) fn uniform_points(n: usize, height: f64, seed: u64) -> Vec<Point> {
    let mut lcg = Lcg(seed);
    (0..n)
        .map(|_| Point::new(lcg.next_f64(), height * lcg.next_f64()))
        .collect()
}

/// About Gaussian noise of standard deviation `sigma` (a sum of four uniforms).
pub(crate) fn gauss(lcg: &mut Lcg, sigma: f64) -> f64 {
    let s: f64 = (0..4).map(|_| lcg.next_f64()).sum();
    (s - 2.0) * sigma * 3f64.sqrt()
}

/// `n` noisy samples of the closed polyline `corners`, evenly spaced by arc length.
pub(crate) fn noisy_polygon(corners: &[Point], n: usize, sigma: f64, seed: u64) -> Vec<Point> {
    let lens: Vec<f64> = (0..corners.len())
        .map(|k| corners[k].dist(corners[(k + 1) % corners.len()]))
        .collect();
    let total: f64 = lens.iter().sum();
    let mut lcg = Lcg(seed);
    (0..n)
        .map(|i| {
            let mut s = total * i as f64 / n as f64;
            let mut k = 0;
            while s > lens[k] {
                s -= lens[k];
                k += 1;
            }
            let (a, b) = (corners[k], corners[(k + 1) % corners.len()]);
            let p = a + (b - a) * (s / lens[k]);
            p + Point::new(gauss(&mut lcg, sigma), gauss(&mut lcg, sigma))
        })
        .collect()
}

/// `n` noisy samples of the arc of radius `radius` about `centre` from angle 0 to `angle`
/// (radians), evenly spaced by angle (the last one short of `angle`), with Gaussian noise of
/// `sigma` across it.
pub(crate) fn noisy_arc(
    centre: Point,
    radius: f64,
    angle: f64,
    n: usize,
    sigma: f64,
    seed: u64,
) -> Vec<Point> {
    let mut lcg = Lcg(seed);
    (0..n)
        .map(|i| {
            let t = angle * i as f64 / n as f64;
            let r = radius + gauss(&mut lcg, sigma);
            Point::new(centre.x + r * t.cos(), centre.y + r * t.sin())
        })
        .collect()
}

/// The points' exact coordinates (bit patterns), sorted: two point sets are the same
/// multiset when these are equal.
pub(crate) fn sorted_bits(pts: &[Point]) -> Vec<(u64, u64)> {
    let mut bits: Vec<_> = pts.iter().map(|p| (p.x.to_bits(), p.y.to_bits())).collect();
    bits.sort_unstable();
    bits
}

/// The grid (40 cells per side of the unit box) and segments that index `pts` for
/// `PointIndex::new(pts, &grid, &components)`.
pub(crate) fn indexed(pts: &[Point]) -> (OccupancyGrid, Components) {
    let g = grid::build(pts, Point::new(1.0, 1.0), 40, 1 << 20).expect("a small test grid");
    let c = components::segment_with(&g, &Params::default(), 0.0);
    (g, c)
}

//! Resource bounds: the limits on points and grid cells, and the time and memory estimate
//! [`Pipeline::run`](crate::Pipeline::run) makes before the expensive stages.
//!
//! The limits are [`GridParams::max_points`] and [`GridParams::max_cells`] (CLI
//! `--max-points`, `--max-cells`). Both are checked before anything of that size is allocated:
//! the points at the start of the run (and by the readers while reading), the cells from the
//! grid dimensions, before the grid is built, for the chosen `d` and for every scale of the
//! automatic scan. With the defaults a run is estimated to stay below 10 GiB (see
//! [`GridParams::DEFAULT_MAX_POINTS`]).
//!
//! The estimate is a model fitted to measurements, not a bound: the constants below cite the
//! measurement they come from. It is recorded in [`Stats::estimate`](crate::Stats::estimate)
//! and printed by `recurve reconstruct -v`.

use crate::params::GridParams;

/// Peak bytes per input point, text parsing included: the largest value of the `bench speed`
/// table in BENCHMARKS.md (226 bytes/point at 10⁶ points; 107 at 4·10⁶, where fixed costs
/// weigh less), rounded up.
pub const BYTES_PER_POINT: f64 = 240.0;
/// Peak bytes per grid cell: the grid's `u32` counts and prefix sums, the components' `u32`
/// labels and the void/fill bookkeeping. Measured as the peak RSS of `recurve reconstruct` on
/// 5 points with `--depth 5000` (2.5·10⁷ cells: 420 MB) and `--depth 8000` (6.4·10⁷ cells:
/// 1067 MB), 16.7 bytes per cell, rounded up.
pub const BYTES_PER_CELL: f64 = 20.0;
/// Seconds for 10⁶ points with automatic `d` (the `bench speed` table: 6.98 s).
pub const SECONDS_PER_MEGAPOINT: f64 = 7.0;
/// Seconds per grid cell binned and segmented: 420 points in 60 tight clusters drive the
/// automatic `d` to 4096, and the density scan's grids (4.5·10⁷ cells in all) took 2.75 s of
/// CPU time (`tests/degenerate.rs`, `tight_clusters_…`): 61 ns per cell.
pub const SECONDS_PER_CELL: f64 = 6e-8;
/// Growth exponent of the run time with the point count (the `bench speed` table's fit from
/// 10⁴ points up: 1.32).
pub const TIME_EXPONENT: f64 = 1.32;

/// What a run is expected to cost, computed before the expensive stages.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ResourceEstimate {
    /// Input points.
    pub points: usize,
    /// Cells of the largest grid binned (padding included): the chosen `d`'s or, with an
    /// automatic `d`, possibly a finer one of the density scan.
    pub cells: usize,
    /// Grid cells binned in all: the density scan's grids (when `d` is automatic) and the
    /// chosen one.
    pub scanned_cells: usize,
    /// Estimated peak memory in bytes.
    pub bytes: f64,
    /// Estimated wall time in seconds (single thread, automatic `d`; a model of the
    /// glyph-like benchmark, so off by a factor of a few on other shapes).
    pub seconds: f64,
}

/// The estimate for `points` input points whose largest grid has `cells` cells, with
/// `scanned_cells` cells binned in all (at least `cells`).
pub fn estimate(points: usize, cells: usize, scanned_cells: usize) -> ResourceEstimate {
    let n = points as f64;
    let scanned_cells = scanned_cells.max(cells);
    ResourceEstimate {
        points,
        cells,
        scanned_cells,
        bytes: n * BYTES_PER_POINT + cells as f64 * BYTES_PER_CELL,
        seconds: SECONDS_PER_MEGAPOINT * (n / 1e6).powf(TIME_EXPONENT)
            + SECONDS_PER_CELL * scanned_cells as f64,
    }
}

/// [`Error::TooManyPoints`](crate::Error::TooManyPoints) when `points` exceeds the limit of
/// `grid`.
pub fn check_points(points: usize, grid: &GridParams) -> crate::Result<()> {
    if points > grid.max_points {
        return Err(crate::Error::TooManyPoints {
            found: points,
            limit: grid.max_points,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn estimate_grows_with_points_and_cells() {
        let a = estimate(1_000_000, 0, 0);
        assert!((a.seconds - SECONDS_PER_MEGAPOINT).abs() < 1e-9);
        assert_eq!(a.bytes, 1e6 * BYTES_PER_POINT);
        let b = estimate(1_000_000, 1 << 20, 0);
        assert!(b.bytes > a.bytes && b.seconds > a.seconds);
        assert_eq!(b.scanned_cells, 1 << 20);
        assert!(estimate(4_000_000, 0, 0).seconds > 4.0 * a.seconds);
    }

    #[test]
    fn the_default_limits_fit_the_documented_budget() {
        let g = GridParams::default();
        let e = estimate(g.max_points, g.max_cells, g.max_cells);
        assert!(e.bytes < 10.0 * (1u64 << 30) as f64, "{}", e.bytes);
        assert!(check_points(g.max_points, &g).is_ok());
        assert!(matches!(
            check_points(50_000_000, &g),
            Err(crate::Error::TooManyPoints {
                found: 50_000_000,
                ..
            })
        ));
    }
}

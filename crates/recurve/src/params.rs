//! Parameters of every stage, with documented defaults.
//!
//! The paper's four parameters ⟨d, τ, ξ, n⟩ (its Table 1) are [`GridParams::depth`],
//! [`SegmentParams::min_cells`], [`PruneParams::branch_length`] and
//! [`FeatureParams::normal_iterations`]. Every constant the paper leaves unstated has a field
//! here too, with the reading of `ALGORITHM.md` it comes from. Lengths are in grid cells (`h`,
//! the cell side) unless the name says otherwise, so the parameters are scale-free.

/// How the threshold `μ_i` of the range weight `W_s` (paper Eq. 8) is chosen.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "mode", content = "value", rename_all = "snake_case")]
pub enum MuMode {
    /// The extracted text: `μ_i = mean_j δ_ij²`. Nearly disables the filter (ALGORITHM.md §1,
    /// Stage 10, measured RMS 0.00100 → 0.00099 on a noisy square).
    MeanSquared,
    /// The prose ("average normal vector difference"): `μ_i = mean_j δ_ij`.
    Mean,
    /// A fixed threshold `μ_0` for every edge: normals with `1 − n_i·n_j ≥ μ_0` are never
    /// averaged.
    Fixed(f64),
}

/// Stage 2 — the uniform grid ("uniform quadtree").
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[non_exhaustive]
pub struct GridParams {
    /// `d`: cells per side of the unit box (ALGORITHM.md reading B of the paper's "depth").
    /// `None` (default) derives it from the point density, see [`crate::stages::density`].
    pub depth: Option<usize>,
    /// Upper limit on the number of grid cells (padding included); larger requests are refused
    /// with [`Error::GridTooLarge`](crate::Error::GridTooLarge). Default
    /// [`GridParams::DEFAULT_MAX_CELLS`]: 2²⁶ cells (256 MiB of counts), far above any useful
    /// grid for 2D curves (d = 8192 on a square box).
    pub max_cells: usize,
    /// Upper limit on the number of input points; more are refused with
    /// [`Error::TooManyPoints`](crate::Error::TooManyPoints) before any stage runs (and by the
    /// readers before the rest is stored). Default [`GridParams::DEFAULT_MAX_POINTS`]; at most
    /// [`GridParams::MAX_POINTS_CEILING`], since the grid indexes points with `u32`.
    #[serde(default = "GridParams::default_max_points")]
    pub max_points: usize,
}

impl GridParams {
    /// Default of [`GridParams::max_cells`].
    pub const DEFAULT_MAX_CELLS: usize = 1 << 26;
    /// Default of [`GridParams::max_points`]: 2²⁵ ≈ 33.5 M points. Sized for a 24 GiB machine
    /// shared with other work: at the measured peak of at most ~230 bytes per point (the
    /// `bench speed` table of BENCHMARKS.md, text parsing included) plus a full grid of
    /// [`GridParams::DEFAULT_MAX_CELLS`] cells (see [`crate::limits`]) a run is estimated to
    /// stay below 10 GiB. A 50 M-point input is therefore refused up front unless the limit is raised.
    pub const DEFAULT_MAX_POINTS: usize = 1 << 25;
    /// Largest accepted [`GridParams::max_points`]: the grid's point buckets are `u32`.
    pub const MAX_POINTS_CEILING: usize = u32::MAX as usize;

    fn default_max_points() -> usize {
        Self::DEFAULT_MAX_POINTS
    }
}

impl Default for GridParams {
    fn default() -> Self {
        GridParams {
            depth: None,
            max_cells: Self::DEFAULT_MAX_CELLS,
            max_points: Self::DEFAULT_MAX_POINTS,
        }
    }
}

/// Stage 3 — segmentation and outlier-segment removal.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[non_exhaustive]
pub struct SegmentParams {
    /// `τ`: segments with fewer than `τ` cells are outlier segments (paper §3.1.2, test
    /// `cells < τ`). `None` (default): `max(3, round(0.07·d))`, the ratio τ/d of the paper's
    /// Table 1 (0.067–0.083 for d ≤ 150).
    pub min_cells: Option<f64>,
    /// Fill enclosed void components with fewer than this many cells (ALGORITHM.md §5.4): tiny
    /// holes inside a thick band become skeleton loops that pruning cannot remove. `None`
    /// (default): use `τ`. `Some(0.0)` disables filling (the paper's behaviour).
    pub fill_holes_below: Option<f64>,
    /// Also fill the larger enclosed voids that the sampling density around them explains
    /// (see [`crate::stages::components`], "sampling gaps"; only without background).
    /// Default `true`.
    #[serde(default = "default_true")]
    pub fill_sampling_gaps: bool,
    /// A cell is valid when it holds at least this many points. `None` (default): derived from
    /// the background (outlier) density, see [`crate::stages::components::segment_with`]; 1 is
    /// the paper's rule ("a node containing at least one point").
    pub min_points: Option<u32>,
    /// Largest tolerated probability that a cell of pure background reaches
    /// [`SegmentParams::min_points`] (ALGORITHM.md §5.3). Isolated background cells are removed by
    /// `τ` anyway, so the tail can be lenient. Default 0.05.
    pub background_tail: f64,
}

impl SegmentParams {
    /// Ratio τ/d used when [`SegmentParams::min_cells`] is `None`.
    pub const DEFAULT_TAU_RATIO: f64 = 0.07;
    /// Lower bound of the derived τ.
    pub const MIN_TAU: f64 = 3.0;
    /// Default of [`SegmentParams::background_tail`].
    pub const DEFAULT_BACKGROUND_TAIL: f64 = 0.05;
}

impl Default for SegmentParams {
    fn default() -> Self {
        SegmentParams {
            min_cells: None,
            fill_holes_below: None,
            fill_sampling_gaps: true,
            min_points: None,
            background_tail: Self::DEFAULT_BACKGROUND_TAIL,
        }
    }
}

/// Stage 5 — weighted Laplacian smoothing of the traced contours (paper Eq. 3).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[non_exhaustive]
pub struct SmoothParams {
    /// σ of the Gaussian weight `W`, in cells. Default 1 (ALGORITHM.md: weights 1, 0.61, 0.14
    /// for offsets 0, ±1, ±2 on a straight run).
    pub sigma_cells: f64,
    /// Number of Jacobi passes. Default 3 (not given by the paper).
    pub passes: usize,
}

impl SmoothParams {
    /// Default of [`SmoothParams::sigma_cells`].
    pub const DEFAULT_SIGMA_CELLS: f64 = 1.0;
    /// Default of [`SmoothParams::passes`].
    pub const DEFAULT_PASSES: usize = 3;
}

impl Default for SmoothParams {
    fn default() -> Self {
        SmoothParams {
            sigma_cells: Self::DEFAULT_SIGMA_CELLS,
            passes: Self::DEFAULT_PASSES,
        }
    }
}

/// Stage 6 — Voronoi skeleton.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[non_exhaustive]
pub struct SkeletonParams {
    /// Voronoi vertices closer than this (in cells) are merged: grid boundaries have many
    /// cocircular quadruples whose circumcentres coincide. Default 10⁻³ (ALGORITHM.md Stage 6).
    pub merge_eps_cells: f64,
}

impl SkeletonParams {
    /// Default of [`SkeletonParams::merge_eps_cells`].
    pub const DEFAULT_MERGE_EPS_CELLS: f64 = 1e-3;
}

impl Default for SkeletonParams {
    fn default() -> Self {
        SkeletonParams {
            merge_eps_cells: Self::DEFAULT_MERGE_EPS_CELLS,
        }
    }
}

/// Stage 7 — short-branch pruning (paper §4.2, Fig. 6).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[non_exhaustive]
pub struct PruneParams {
    /// `ξ`: a branch whose reach (Euclidean length, in cells) is below `ξ` is short. Default 5,
    /// the value of every row but one of the paper's Table 1.
    pub branch_length: f64,
    /// A branch at junction `J` is short when its reach is below `max(ξ, c·r(J))`, `c` this
    /// factor and `r(J)` the inscribed radius (in cells). Default 1.5 ("scale axis"): where the
    /// band is wider than a few cells — dense data on a fine grid — its ragged boundary grows
    /// spurs longer than 5 cells; measured on a 1M-point glyph with 0.5 % noise: 364 curves →
    /// 3, Hausdorff 0.0186 → 0.0135, while the shared cases (bands of a few cells) barely
    /// change (one notch tip lost on the 30k R glyph, 0.0070 → 0.0133). 0 is the paper's rule.
    /// (Adding `c·r` to `ξ` instead of taking the maximum pruned real branches of thick noisy
    /// bands: outlier-case median 0.042 → 0.071.)
    pub radius_factor: f64,
}

impl PruneParams {
    /// Default of [`PruneParams::branch_length`].
    pub const DEFAULT_BRANCH_LENGTH: f64 = 5.0;
    /// Default of [`PruneParams::radius_factor`].
    pub const DEFAULT_RADIUS_FACTOR: f64 = 1.5;
}

impl Default for PruneParams {
    fn default() -> Self {
        PruneParams {
            branch_length: Self::DEFAULT_BRANCH_LENGTH,
            radius_factor: Self::DEFAULT_RADIUS_FACTOR,
        }
    }
}

/// Stage 8 — partition of the pruned skeleton into paths.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[non_exhaustive]
pub struct PartitionParams {
    /// Up to this many junctions in a connected component with cycles, the longest
    /// terminal-to-terminal path is found by exhaustive search over the contracted chain graph;
    /// above it, by a double sweep over a maximum spanning tree. Default 12 (ALGORITHM.md Stage 8).
    pub exhaustive_junctions: usize,
    /// Resample every path at this spacing (in cells) before projection; `0` keeps the raw
    /// Voronoi vertices. Default 0.5 (ALGORITHM.md §5.9: Voronoi vertices cluster, which gives
    /// near-zero edges and undefined normals in Stage 10).
    pub resample_cells: f64,
}

impl PartitionParams {
    /// Default of [`PartitionParams::exhaustive_junctions`].
    pub const DEFAULT_EXHAUSTIVE_JUNCTIONS: usize = 12;
    /// Default of [`PartitionParams::resample_cells`].
    pub const DEFAULT_RESAMPLE_CELLS: f64 = 0.5;
}

impl Default for PartitionParams {
    fn default() -> Self {
        PartitionParams {
            exhaustive_junctions: Self::DEFAULT_EXHAUSTIVE_JUNCTIONS,
            resample_cells: Self::DEFAULT_RESAMPLE_CELLS,
        }
    }
}

/// Stage 9 — circular neighbouring projection (paper Eqs. 4–5).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[non_exhaustive]
pub struct ProjectionParams {
    /// Include the circles of the pruned vertices attached to a vertex (paper Fig. 10).
    /// Default `true`.
    pub use_attached: bool,
    /// Passes of the local refit after the projection (Stage 9b, not in the paper; see
    /// [`crate::stages::projection::refit`]). Default 3; 0 disables it.
    pub refit_iterations: usize,
}

impl ProjectionParams {
    /// Default of [`ProjectionParams::refit_iterations`].
    pub const DEFAULT_REFIT_ITERATIONS: usize = 3;
}

impl Default for ProjectionParams {
    fn default() -> Self {
        ProjectionParams {
            use_attached: true,
            refit_iterations: Self::DEFAULT_REFIT_ITERATIONS,
        }
    }
}

/// Stage 10 — feature-preserving smoothing: bilateral normal filter (Eqs. 7–8) and vertex
/// update (Eq. 13).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[non_exhaustive]
pub struct FeatureParams {
    /// `n`: normal-filter passes. Default 10 (paper range 5–15).
    pub normal_iterations: usize,
    /// Threshold mode of the range weight `W_s`. Default `Fixed(0.5)`: normals more than 60°
    /// apart are never averaged (ALGORITHM.md Stage 10, measured best on a noisy square).
    pub mu: MuMode,
    /// Half-width `k` of the edge window `N_k(i) = {j : |j − i| ≤ k}`. Default 2.
    pub window: usize,
    /// `σ_c` of the spatial weight `W_c` as a multiple of the polyline's mean edge length.
    /// Default 2 (= `k`).
    pub sigma_c_edges: f64,
    /// `m`: vertex-update passes of Eq. 13. Default 20.
    pub vertex_passes: usize,
    /// `λ` of Eq. 13. Default ½ (the literal reading).
    pub lambda: f64,
    /// Stop the vertex passes once no vertex moves more than this (in cells). Default 10⁻³.
    pub tolerance_cells: f64,
}

impl FeatureParams {
    /// Default of [`FeatureParams::normal_iterations`].
    pub const DEFAULT_NORMAL_ITERATIONS: usize = 10;
    /// Default of [`FeatureParams::mu`].
    pub const DEFAULT_MU: MuMode = MuMode::Fixed(0.5);
    /// Default of [`FeatureParams::window`].
    pub const DEFAULT_WINDOW: usize = 2;
    /// Default of [`FeatureParams::sigma_c_edges`].
    pub const DEFAULT_SIGMA_C_EDGES: f64 = 2.0;
    /// Default of [`FeatureParams::vertex_passes`].
    pub const DEFAULT_VERTEX_PASSES: usize = 20;
    /// Default of [`FeatureParams::lambda`].
    pub const DEFAULT_LAMBDA: f64 = 0.5;
    /// Default of [`FeatureParams::tolerance_cells`].
    pub const DEFAULT_TOLERANCE_CELLS: f64 = 1e-3;
}

impl Default for FeatureParams {
    fn default() -> Self {
        FeatureParams {
            normal_iterations: Self::DEFAULT_NORMAL_ITERATIONS,
            mu: Self::DEFAULT_MU,
            window: Self::DEFAULT_WINDOW,
            sigma_c_edges: Self::DEFAULT_SIGMA_C_EDGES,
            vertex_passes: Self::DEFAULT_VERTEX_PASSES,
            lambda: Self::DEFAULT_LAMBDA,
            tolerance_cells: Self::DEFAULT_TOLERANCE_CELLS,
        }
    }
}

/// All parameters of the pipeline, one sub-struct per stage.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[non_exhaustive]
pub struct Params {
    /// Stage 2.
    pub grid: GridParams,
    /// Stage 2b (linking sampling gaps; not in the paper).
    #[serde(default)]
    pub bridge: crate::stages::bridge::BridgeParams,
    /// Stage 2c (ridge split of thick bands, second pass; not in the paper).
    #[serde(default)]
    pub ridge: crate::stages::ridge::RidgeParams,
    /// Stage 3.
    pub segment: SegmentParams,
    /// Stage 5.
    pub smooth: SmoothParams,
    /// Stage 6.
    pub skeleton: SkeletonParams,
    /// Stage 7.
    pub prune: PruneParams,
    /// Stage 8.
    pub partition: PartitionParams,
    /// Stage 9.
    pub projection: ProjectionParams,
    /// Stage 10.
    pub feature: FeatureParams,
    /// Stage 10b (corner restoration and end extension; not in the paper).
    pub corners: crate::stages::corners::CornerParams,
    /// Stage 10g: open ends joined across long gaps where the input points run along the join
    /// (not in the paper; see [`crate::stages::gaps`]).
    #[serde(default)]
    pub gaps: crate::stages::gaps::GapParams,
    /// Stage 10e: straight-sided curves refitted as polygons (not in the paper; see
    /// [`crate::stages::polygon`]).
    #[serde(default)]
    pub polygon: crate::stages::polygon::PolygonParams,
    /// Stage 10c: run the curves through the samples when they are clean (not in the paper;
    /// see [`crate::stages::interpolate`]). Default `true`.
    #[serde(default = "default_true")]
    pub interpolate_clean: bool,
    /// Stage 10f: each vertex moved to a local quadratic fit of the points over the widest
    /// window they allow (not in the paper; see [`crate::stages::polish`]).
    #[serde(default)]
    pub polish: crate::stages::polish::PolishParams,
    /// Stage 10d: small self-crossings of the output curves undone (not in the paper).
    #[serde(default)]
    pub untangle: crate::stages::untangle::UntangleParams,
    /// Stage 13b: output curves whose points the background explains dropped (not in the
    /// paper; see [`crate::stages::stray`]).
    #[serde(default)]
    pub stray: crate::stages::stray::StrayParams,
    /// Stage 14: finer grids tried where the curves leave points unexplained (not in the
    /// paper; see [`crate::stages::resolution`]).
    #[serde(default)]
    pub resolution: crate::stages::resolution::ResolutionParams,
    /// Stage 14b: finer grids tried where, among outliers, curves meet at an end (not in the
    /// paper; see [`crate::stages::junction`]).
    #[serde(default)]
    pub junction: crate::stages::junction::JunctionParams,
    /// Stage 12: closed curves whose points form two bands split into two curves (not in the
    /// paper; see [`crate::stages::doubled`]).
    #[serde(default)]
    pub doubled: crate::stages::doubled::DoubledParams,
    /// Stage 13: one closed curve fitted as a model, kept where it explains the points better
    /// than the pipeline's curves (not in the paper; see [`crate::stages::ring`]).
    #[serde(default)]
    pub ring: crate::stages::ring::RingParams,
}

/// `true`, for `#[serde(default = …)]` on switches that default to on.
pub(crate) fn default_true() -> bool {
    true
}

impl Default for Params {
    fn default() -> Self {
        Params {
            grid: Default::default(),
            bridge: Default::default(),
            ridge: Default::default(),
            segment: Default::default(),
            smooth: Default::default(),
            skeleton: Default::default(),
            prune: Default::default(),
            partition: Default::default(),
            projection: Default::default(),
            feature: Default::default(),
            corners: Default::default(),
            gaps: Default::default(),
            polygon: Default::default(),
            interpolate_clean: true,
            polish: Default::default(),
            untangle: Default::default(),
            stray: Default::default(),
            resolution: Default::default(),
            junction: Default::default(),
            doubled: Default::default(),
            ring: Default::default(),
        }
    }
}

impl Params {
    /// Sets `d` (cells per unit-box side).
    pub fn with_depth(mut self, d: usize) -> Self {
        self.grid.depth = Some(d);
        self
    }
    /// Sets `τ` (minimum cells per segment).
    pub fn with_tau(mut self, tau: f64) -> Self {
        self.segment.min_cells = Some(tau);
        self
    }
    /// Sets `ξ` (branch length in cells).
    pub fn with_xi(mut self, xi: f64) -> Self {
        self.prune.branch_length = xi;
        self
    }
    /// Sets the limit on grid cells ([`GridParams::max_cells`]).
    pub fn with_max_cells(mut self, cells: usize) -> Self {
        self.grid.max_cells = cells;
        self
    }
    /// Sets the limit on input points ([`GridParams::max_points`]).
    pub fn with_max_points(mut self, points: usize) -> Self {
        self.grid.max_points = points;
        self
    }
    /// Sets `n` (normal-filter passes).
    pub fn with_iterations(mut self, n: usize) -> Self {
        self.feature.normal_iterations = n;
        self
    }

    /// The τ used for grid resolution `d`: the explicit value or `max(3, round(0.07·d))`.
    pub fn tau_for(&self, d: usize) -> f64 {
        self.segment.min_cells.unwrap_or_else(|| {
            (SegmentParams::DEFAULT_TAU_RATIO * d as f64)
                .round()
                .max(SegmentParams::MIN_TAU)
        })
    }

    /// Checks every field's range; returns the first violation.
    pub fn validate(&self) -> crate::Result<()> {
        use crate::Error::InvalidParam;
        let bad = |name: &'static str, message: &str| {
            Err(InvalidParam {
                name,
                message: message.to_string(),
            })
        };
        if let Some(d) = self.grid.depth {
            if d == 0 {
                return bad("depth", "must be at least 1");
            }
        }
        if self.grid.max_points > GridParams::MAX_POINTS_CEILING {
            return bad("max_points", "must be at most 2^32 - 1");
        }
        if let Some(t) = self.segment.min_cells {
            if !(t.is_finite() && t >= 0.0) {
                return bad("tau", "must be a finite number >= 0");
            }
        }
        let tail = self.segment.background_tail;
        if !(tail > 0.0 && tail < 1.0) {
            return bad("segment.background_tail", "must be in (0, 1)");
        }
        let rg = &self.ridge;
        if !(rg.threshold.is_finite() && (0.0..1.0).contains(&rg.threshold)) {
            return bad("ridge.threshold", "must be in [0, 1)");
        }
        if !(rg.min_noise_cells.is_finite() && rg.min_noise_cells > 0.0) {
            return bad("ridge.min_noise_cells", "must be > 0");
        }
        let xi = self.prune.branch_length;
        if !(xi.is_finite() && xi >= 0.0) {
            return bad("xi", "must be a finite number >= 0");
        }
        if !(self.smooth.sigma_cells.is_finite() && self.smooth.sigma_cells > 0.0) {
            return bad("smooth.sigma_cells", "must be > 0");
        }
        let f = &self.feature;
        if !(f.lambda > 0.0 && f.lambda <= 1.0) {
            return bad("feature.lambda", "must be in (0, 1]");
        }
        if !(f.sigma_c_edges.is_finite() && f.sigma_c_edges > 0.0) {
            return bad("feature.sigma_c_edges", "must be > 0");
        }
        if let MuMode::Fixed(m) = f.mu {
            if !(m.is_finite() && m > 0.0) {
                return bad("feature.mu", "fixed threshold must be > 0");
            }
        }
        if !(self.partition.resample_cells.is_finite() && self.partition.resample_cells >= 0.0) {
            return bad("partition.resample_cells", "must be >= 0");
        }
        Ok(())
    }
}

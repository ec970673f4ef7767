//! Speed of the whole pipeline and of each stage on synthetic inputs (the glyph "R" truth of
//! `examples/`, 2 % noise, 10 % outliers). `cargo bench -p recurve`. The table with 1M and 4M
//! points, peak memory and the growth exponent is `recurve bench speed` (see BENCHMARKS.md).

use divan::Bencher;
use recurve::stages::{
    boundary, components, density, grid, medial_axis, normalize, partition, prune, smooth,
};
use recurve::synth::{self, Outliers, Sampling, Shape, SynthParams};
use recurve::{Params, Pipeline, Point};

fn main() {
    divan::main();
}

const SIZES: &[usize] = &[1_000, 10_000, 100_000];

fn input(n: usize) -> Vec<Point> {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/glyph-R/truth.json"
    );
    let text = std::fs::read_to_string(path).expect("the bundled example truth");
    let (curves, corners) = synth::truth_from_json(&text).expect("a valid truth file");
    let curve_n = (n as f64 / 1.1).round() as usize;
    synth::generate(&SynthParams {
        shape: Shape::Curves { curves, corners },
        n: curve_n,
        noise: 0.02,
        outliers: Outliers::Count(n - curve_n),
        sampling: Sampling::Uniform,
        seed: 7,
    })
    .expect("valid parameters")
    .points
}

#[divan::bench(args = SIZES, sample_count = 5)]
fn whole_pipeline(b: Bencher, n: usize) {
    let pts = input(n);
    b.bench(|| {
        Pipeline::new(Params::default())
            .run(&pts)
            .expect("reconstructs")
    });
}

#[divan::bench(args = SIZES, sample_count = 5)]
fn density_scan(b: Bencher, n: usize) {
    let pts = input(n);
    let norm = normalize::normalize(&pts).expect("normalizes");
    let p = Params::default();
    b.bench(|| density::choose_depth(&norm.points, norm.extent, &p));
}

/// Stages 2–8 at the automatically chosen depth.
#[divan::bench(args = SIZES, sample_count = 5)]
fn grid_to_partition(b: Bencher, n: usize) {
    let pts = input(n);
    let norm = normalize::normalize(&pts).expect("normalizes");
    let p = Params::default();
    let d = density::choose_depth(&norm.points, norm.extent, &p).depth;
    let bg = components::background_density(&norm.points, norm.extent);
    b.bench(|| {
        let g = grid::build(&norm.points, norm.extent, d, p.grid.max_cells).expect("grid");
        let c = components::segment_with(&g, &p, bg);
        let bd = boundary::trace(&c);
        let sm = smooth::smooth(&bd, &g, &p.smooth);
        let sk = medial_axis::extract(&sm, &g, &p.skeleton);
        let pr = prune::prune(&sk, p.prune.branch_length, g.h, p.prune.radius_factor);
        partition::partition(&pr, &p.partition)
    });
}

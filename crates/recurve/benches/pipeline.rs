//! Speed of the whole pipeline and of each stage on synthetic inputs (the glyph "R" truth of
//! `examples/`, 2 % noise, 10 % outliers). `cargo bench -p recurve`. The table with 1M and 4M
//! points, peak memory and the growth exponent is `recurve bench speed` (see BENCHMARKS.md).

use divan::Bencher;
use recurve::geom::bucket_grid::BucketGrid;
use recurve::stages::{
    boundary, components, density, estimate, grid, medial_axis, normalize, partition, prune, smooth,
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

#[divan::bench(args = [10_000, 100_000, 1_000_000], sample_count = 5)]
fn density_scan(b: Bencher, n: usize) {
    let pts = input(n);
    let norm = normalize::normalize(&pts).expect("normalizes");
    let p = Params::default();
    b.bench(|| {
        let buckets = BucketGrid::new(&norm.points);
        let est = estimate::estimate_in(&buckets, &norm.points, norm.extent);
        density::choose_depth(&buckets, norm.extent, &p, &est)
    });
}

/// Stages 2–8 at the automatically chosen depth.
#[divan::bench(args = SIZES, sample_count = 5)]
fn grid_to_partition(b: Bencher, n: usize) {
    let pts = input(n);
    let norm = normalize::normalize(&pts).expect("normalizes");
    let p = Params::default();
    let buckets = BucketGrid::new(&norm.points);
    let est = estimate::estimate_in(&buckets, &norm.points, norm.extent);
    let d = density::choose_depth(&buckets, norm.extent, &p, &est).depth;
    let bg = est.background_density;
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

/// A synthetic skeleton of about `n` vertices: a long wavy spine with a short spur (pruned)
/// every 10 vertices and a long branch (kept, a junction) every 500, and a cycle closing every
/// 2 000 vertices, so pruning, the junction graph and the cycle handling all see work in
/// proportion to `n`. Issue 5 asks that neither stage hide a quadratic loop; compare the
/// times at 10k and 100k vertices.
fn comb_skeleton(n: usize) -> medial_axis::Skeleton {
    let h = 1e-4;
    let mut g = recurve::Graph {
        pos: Vec::new(),
        radius: Vec::new(),
        edges: Vec::new(),
    };
    let add = |g: &mut recurve::Graph, p: Point| {
        g.pos.push(p);
        g.radius.push(h);
        g.pos.len() as u32 - 1
    };
    let spine_n = n * 10 / 14;
    let mut spine = Vec::with_capacity(spine_n);
    for k in 0..spine_n {
        let x = k as f64 * h;
        let v = add(&mut g, Point::new(x, 0.5 + 0.01 * (x * 50.0).sin()));
        if let Some(&u) = spine.last() {
            g.edges.push([u, v]);
        }
        spine.push(v);
    }
    for (k, &root) in spine.iter().enumerate() {
        let base = g.pos[root as usize];
        let len = match k {
            0 => continue,
            _ if k % 500 == 250 => 60,
            _ if k % 10 == 0 => 3,
            _ => continue,
        };
        let mut u = root;
        for s in 1..=len {
            let v = add(&mut g, base + Point::new(0.0, s as f64 * h));
            g.edges.push([u.min(v), u.max(v)]);
            u = v;
        }
    }
    for k in (2_000..spine.len()).step_by(2_000) {
        // A chord back to 40 vertices earlier makes a cycle.
        let (a, b) = (spine[k - 40], spine[k]);
        g.edges.push([a.min(b), a.max(b)]);
    }
    medial_axis::Skeleton {
        segments: vec![medial_axis::SegmentSkeleton {
            segment: 1,
            graph: g,
        }],
    }
}

#[divan::bench(args = [10_000, 100_000], sample_count = 5)]
fn prune_and_partition_large_skeleton(b: Bencher, n: usize) {
    let sk = comb_skeleton(n);
    let p = Params::default();
    b.bench(|| {
        let pr = prune::prune(&sk, p.prune.branch_length, 1e-4, p.prune.radius_factor);
        partition::partition(&pr, &p.partition)
    });
}

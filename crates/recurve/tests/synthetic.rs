//! Property-style tests on synthetic cases from `recurve::synth`: several seeds per shape, a
//! regression bound on the Hausdorff distance (measured values when written: ellipse
//! 0.005–0.006, rectangle 0.009–0.013, sine 0.009–0.010, spiral 0.006–0.018 at 1 % noise and
//! 2 000 points), the topology, and determinism.

use recurve::metrics::{self, CaseInfo, Truth};
use recurve::stages::ring::ModelChoice;
use recurve::synth::{self, Outliers, Sampling, Shape, SynthParams};
use recurve::{Params, Pipeline};

fn case(shape: Shape, seed: u64) -> synth::SynthCase {
    noisy_case(shape, 0.01, seed)
}

fn noisy_case(shape: Shape, noise: f64, seed: u64) -> synth::SynthCase {
    synth::generate(&SynthParams {
        shape,
        n: 2000,
        noise,
        outliers: Outliers::Count(0),
        sampling: Sampling::Uniform,
        seed,
    })
    .unwrap()
}

fn score(c: &synth::SynthCase) -> metrics::Report {
    score_run(c).0
}

fn score_run(c: &synth::SynthCase) -> (metrics::Report, recurve::Reconstruction) {
    score_run_with(c, Params::default())
}

fn score_run_with(
    c: &synth::SynthCase,
    params: Params,
) -> (metrics::Report, recurve::Reconstruction) {
    let rec = Pipeline::new(params).run(&c.points).unwrap();
    rec.validate().unwrap();
    let truth = Truth {
        curves: c.truth.clone(),
        corners: c.corners.clone(),
    };
    let report =
        metrics::evaluate(&rec.curves, Some(&truth), &c.points, &CaseInfo::default()).unwrap();
    (report, rec)
}

/// Stage 13 (`stages::ring`): where the noise fills the ellipse, the ring replaces the
/// pipeline's curves (measured when written: 0.026–0.036 over these seeds at 10 % noise;
/// Hausdorff is over the truth's diagonal); where the curve is open (a sine), a ring traced
/// along it and back is refused however well it fits (its opening measured 1.4–1.9 widths).
#[test]
fn the_ring_model_takes_very_noisy_closed_curves_and_leaves_open_ones() {
    for seed in 1..=3 {
        let (r, rec) = score_run(&noisy_case(Shape::Ellipse, 0.10, seed));
        let fit = rec.stats.ring.as_ref().expect("the stage ran");
        assert_eq!(
            fit.choice,
            ModelChoice::Ring,
            "ellipse seed {seed}: {fit:?}"
        );
        let h = r.hausdorff.unwrap();
        assert!(h <= 0.05, "ellipse seed {seed}: Hausdorff {h:.4}");
        assert_eq!(r.topology_ok, Some(true), "ellipse seed {seed}");

        let (_, rec) = score_run(&noisy_case(Shape::Sine, 0.05, seed));
        if let Some(fit) = &rec.stats.ring {
            assert_ne!(fit.choice, ModelChoice::Ring, "sine seed {seed}: {fit:?}");
        }
        assert!(rec.curves.iter().all(|c| !c.closed), "sine seed {seed}");
    }
}

#[test]
fn shapes_over_seeds_stay_within_their_bounds() {
    for (shape, bound) in [
        (Shape::Ellipse, 0.012),
        (Shape::Rectangle, 0.025),
        (Shape::Sine, 0.02),
        (Shape::Spiral, 0.03),
    ] {
        for seed in 1..=4 {
            let name = format!("{shape:?} seed {seed}");
            let r = score(&case(shape.clone(), seed));
            let h = r.hausdorff.unwrap();
            assert!(h <= bound, "{name}: Hausdorff {h:.4} > {bound}");
            assert_eq!(r.topology_ok, Some(true), "{name}: topology");
        }
    }
}

#[test]
fn same_input_gives_identical_curves() {
    let c = case(Shape::Star, 5);
    let a = Pipeline::new(Params::default()).run(&c.points).unwrap();
    let b = Pipeline::new(Params::default()).run(&c.points).unwrap();
    assert_eq!(
        serde_json::to_string(&a.curves).unwrap(),
        serde_json::to_string(&b.curves).unwrap()
    );
}

#[test]
fn outliers_are_discarded_and_counted() {
    let c = synth::generate(&SynthParams {
        shape: Shape::Ellipse,
        n: 3000,
        noise: 0.005,
        outliers: Outliers::Fraction(0.5),
        sampling: Sampling::Uniform,
        seed: 3,
    })
    .unwrap();
    let rec = Pipeline::new(Params::default()).run(&c.points).unwrap();
    assert!(
        rec.stats.outlier_points > 500,
        "{}",
        rec.stats.outlier_points
    );
    let truth = Truth {
        curves: c.truth.clone(),
        corners: Vec::new(),
    };
    let r = metrics::evaluate(&rec.curves, Some(&truth), &c.points, &CaseInfo::default()).unwrap();
    assert!(r.hausdorff.unwrap() < 0.03, "{:?}", r.hausdorff);
}

/// Dense data on a fine automatic grid: the band is many cells wide and its ragged boundary
/// grows long spurs. Before scale-aware pruning this gave hundreds of curves (364 at 1M points);
/// measured when written: 3 curves, Hausdorff 0.011 at 200k points.
#[test]
fn dense_glyph_does_not_fragment() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/glyph-R/truth.json"
    );
    let (curves, corners) =
        synth::truth_from_json(&std::fs::read_to_string(path).unwrap()).unwrap();
    let c = synth::generate(&SynthParams {
        shape: Shape::Curves { curves, corners },
        n: 200_000,
        noise: 0.005,
        outliers: Outliers::Count(0),
        sampling: Sampling::Uniform,
        seed: 2,
    })
    .unwrap();
    let r = score(&c);
    assert!(r.n_curves_rec <= 4, "{} curves", r.n_curves_rec);
    assert!(r.hausdorff.unwrap() < 0.02, "{:?}", r.hausdorff);
}

/// Sum over the open curves' ends of the distance to the nearest end of `c`'s truth, as a
/// fraction of the truth's diagonal, and the number of ends: how far the run with `params`
/// puts the free ends from where the curves end.
fn end_errors(c: &synth::SynthCase, params: Params) -> (f64, usize) {
    let truth_ends: Vec<_> = c
        .truth
        .iter()
        .filter(|t| !t.closed)
        .flat_map(|t| [t.points[0], t.points[t.points.len() - 1]])
        .collect();
    let all = c.truth.iter().flat_map(|t| t.points.iter());
    let (lo, hi) = all.fold(
        (
            recurve::Point::new(f64::MAX, f64::MAX),
            recurve::Point::new(f64::MIN, f64::MIN),
        ),
        |(lo, hi), p| {
            (
                recurve::Point::new(lo.x.min(p.x), lo.y.min(p.y)),
                recurve::Point::new(hi.x.max(p.x), hi.y.max(p.y)),
            )
        },
    );
    let diag = lo.dist(hi);
    let rec = Pipeline::new(params).run(&c.points).unwrap();
    rec.validate().unwrap();
    let ends: Vec<_> = rec
        .curves
        .iter()
        .filter(|c| !c.closed)
        .flat_map(|c| [c.points[0], c.points[c.points.len() - 1]])
        .collect();
    let sum = ends
        .iter()
        .map(|e| {
            truth_ends
                .iter()
                .map(|t| t.dist(*e))
                .fold(f64::INFINITY, f64::min)
        })
        .sum::<f64>();
    (sum / diag, ends.len())
}

#[test]
fn noisy_open_ends_are_trimmed_to_where_the_samples_end() {
    // A 2 %-noise sine: the march of Stage 10b stops in the noise tail beyond each end; the
    // count balance moves the ends back. Over several seeds the reconstructed ends must come
    // closer to the true ends (measured when written: mean 0.0198 → 0.0106 of the diagonal).
    let (mut with, mut without, mut ends) = (0.0, 0.0, 0);
    for seed in 1..=6 {
        let c = synth::generate(&SynthParams {
            shape: Shape::Sine,
            n: 2000,
            noise: 0.02,
            outliers: Outliers::Count(0),
            sampling: Sampling::Uniform,
            seed,
        })
        .unwrap();
        let mut off = Params::default();
        off.corners.trim_noisy_ends = false;
        with += end_errors(&c, Params::default()).0;
        without += end_errors(&c, off).0;
        ends += 2;
    }
    let (with, without) = (with / ends as f64, without / ends as f64);
    assert!(
        with < 0.75 * without,
        "mean end error {with:.4} with trimming, {without:.4} without"
    );
}

#[test]
fn sparse_open_ends_reach_their_last_samples() {
    // A 1 %-noise spiral sampled with 10× varying density: the march of Stage 10b stops with
    // a sample or two left ahead, which on a sparse end is a cell or more short, and the
    // count balance cuts sparse ends back; the samples' likelihood places the end. Over
    // several seeds the reconstructed ends must come
    // closer to the true ends (measured when written: mean 0.0194 → 0.0120 of the diagonal).
    let (mut with, mut without, mut ends, mut ends_off) = (0.0, 0.0, 0, 0);
    for seed in 1..=6 {
        let c = synth::generate(&SynthParams {
            shape: Shape::Spiral,
            n: 4000,
            noise: 0.01,
            outliers: Outliers::Count(0),
            sampling: Sampling::NonUniform,
            seed,
        })
        .unwrap();
        let mut off = Params::default();
        off.corners.likely_ends = false;
        let (e, n) = end_errors(&c, Params::default());
        let (e_off, n_off) = end_errors(&c, off);
        (with, without, ends, ends_off) = (with + e, without + e_off, ends + n, ends_off + n_off);
    }
    let (with, without) = (with / ends as f64, without / ends_off as f64);
    assert!(
        with < 0.75 * without,
        "mean end error {with:.4} reaching the last samples, {without:.4} without"
    );
}

/// What [`synthetic_run`] measured.
struct RunResult {
    hausdorff: f64,
    corner_err: f64,
    corners: usize,
    curves: usize,
    recall: f64,
    polygons: usize,
}

/// A 3000-point synthetic `shape` with Gaussian `noise` and no outliers, reconstructed with
/// default parameters changed by `configure`, scored against its truth.
fn synthetic_run(
    shape: Shape,
    noise: f64,
    seed: u64,
    configure: impl Fn(&mut Params),
) -> RunResult {
    let c = synth::generate(&SynthParams {
        shape,
        n: 3000,
        noise,
        outliers: Outliers::Count(0),
        sampling: Sampling::Uniform,
        seed,
    })
    .unwrap();
    let mut p = Params::default();
    configure(&mut p);
    let rec = Pipeline::new(p).run(&c.points).unwrap();
    rec.validate().unwrap();
    let truth = Truth {
        curves: c.truth.clone(),
        corners: c.corners.clone(),
    };
    let r = metrics::evaluate(&rec.curves, Some(&truth), &c.points, &CaseInfo::default()).unwrap();
    RunResult {
        hausdorff: r.hausdorff.unwrap(),
        corner_err: r.corner_err_mean.unwrap_or(0.0),
        corners: rec.stats.corners_restored,
        curves: rec.curves.len(),
        recall: r.corner_recall.unwrap_or(0.0),
        polygons: rec.stats.polygons,
    }
}

/// [`synthetic_run`] with Stage 10b's refitted arms on or off, the ridge split of Stage 2c on
/// or off, and Stage 14a on or off: Hausdorff distance, mean corner error and corners
/// restored. The corners between pieces (`stages::pieces`) and the polygons of Stage 10e
/// (both added later) are off in both runs: they take the corners the vertex arms leave, and
/// would blur what these tests measure.
fn refit_run(
    shape: Shape,
    noise: f64,
    seed: u64,
    refit: bool,
    ridge: bool,
    finer_solid: bool,
) -> (f64, f64, usize) {
    let r = synthetic_run(shape, noise, seed, |p| {
        p.corners.refit_arms = refit;
        p.corners.piece_corners = false;
        p.polygon.enabled = false;
        p.ridge.enabled = ridge;
        p.resolution.finer_solid = finer_solid;
    });
    (r.hausdorff, r.corner_err, r.corners)
}

#[test]
fn corners_between_pieces_come_back_on_gears_and_smooth_curves_get_none() {
    // Stage 10b's corners between straight pieces of the points (`stages::pieces`): on a
    // 1 %-noise 12-tooth gear, whose corners are closer together than the vertex arms'
    // window, corners must be restored and come closer (mean corner error), the Hausdorff
    // distance must not grow; on noisy ellipses and sines no corner may appear. Measured
    // when written (sums over 3 seeds): corners 0 → 16, corner error 0.0265 → 0.0246,
    // Hausdorff 0.0402 → 0.0402. The polish (Stage 10f, added later) is off: it moves the
    // vertices between the corners and smooths the teeth that got no corner along with the
    // noise, which blurs what this test measures (with it on: 0.0427 with pieces, 0.0390
    // without).
    let run = |shape: Shape, noise: f64, seed: u64, on: bool| {
        synthetic_run(shape, noise, seed, |p| {
            p.corners.piece_corners = on;
            p.polish.enabled = false;
        })
    };
    let (mut h_on, mut h_off, mut e_on, mut e_off, mut c_on, mut c_off) =
        (0.0, 0.0, 0.0, 0.0, 0, 0);
    for seed in 1..=3 {
        let on = run(Shape::Gear, 0.01, seed, true);
        let off = run(Shape::Gear, 0.01, seed, false);
        h_on += on.hausdorff;
        h_off += off.hausdorff;
        e_on += on.corner_err;
        e_off += off.corner_err;
        c_on += on.corners;
        c_off += off.corners;
    }
    assert!(
        c_on >= c_off + 10,
        "gear corners {c_on} with pieces, {c_off} without"
    );
    assert!(
        e_on < e_off,
        "gear corner error {e_on:.4} with pieces, {e_off:.4} without"
    );
    assert!(
        h_on <= h_off * 1.02,
        "gear Hausdorff {h_on:.4} with pieces, {h_off:.4} without"
    );
    for shape in [Shape::Ellipse, Shape::Sine] {
        for noise in [0.01, 0.02] {
            for seed in 1..=3 {
                let on = run(shape.clone(), noise, seed, true);
                let off = run(shape.clone(), noise, seed, false);
                assert_eq!(
                    on.corners, off.corners,
                    "{shape:?} noise {noise} seed {seed}: corners {} vs {}",
                    on.corners, off.corners
                );
            }
        }
    }
}

#[test]
fn straight_sided_shapes_become_polygons_and_smooth_ones_do_not() {
    // Stage 10e (`stages::polygon`): on 0.5 % and 1 %-noise rectangles, stars and gears (4
    // seeds each), the polygons must bring the summed Hausdorff distance below 0.8 of the runs
    // without the stage and raise the mean corner recall; on 1 % and 2 %-noise ellipses and
    // sines no curve may become a polygon. Measured when written (sums over the 24 runs): Hausdorff
    // 0.2857 → 0.2145 (0.75), mean recall 0.660 → 0.759, 14 of 24 curves polygons.
    let run = |shape: Shape, noise: f64, seed: u64, on: bool| {
        synthetic_run(shape, noise, seed, |p| p.polygon.enabled = on)
    };
    let (mut h_on, mut h_off, mut r_on, mut r_off, mut polygons) = (0.0, 0.0, 0.0, 0.0, 0);
    for shape in [Shape::Rectangle, Shape::Star, Shape::Gear] {
        for noise in [0.005, 0.01] {
            for seed in 1..=4 {
                let on = run(shape.clone(), noise, seed, true);
                let off = run(shape.clone(), noise, seed, false);
                assert_eq!(off.polygons, 0);
                h_on += on.hausdorff;
                h_off += off.hausdorff;
                r_on += on.recall;
                r_off += off.recall;
                polygons += on.polygons;
            }
        }
    }
    assert!(polygons > 0);
    assert!(
        h_on <= 0.8 * h_off,
        "summed Hausdorff {h_on:.4} with polygons, {h_off:.4} without"
    );
    assert!(
        r_on > r_off,
        "corner recall {r_on:.3} with polygons, {r_off:.3} without"
    );
    for shape in [Shape::Ellipse, Shape::Sine] {
        for noise in [0.01, 0.02] {
            for seed in 1..=3 {
                let on = run(shape.clone(), noise, seed, true);
                assert_eq!(on.polygons, 0, "{shape:?} noise {noise} seed {seed}");
            }
        }
    }
}

#[test]
fn corners_refitted_to_the_points_come_closer_and_bends_stay_smooth() {
    // Corner candidates rejected with arms fitted to the curve's vertices are tried again
    // with arms refitted to the points (Stage 10b). Over seeds, on noisy stars and glyph-like
    // rectangles, the mean Hausdorff distance must not grow and the corners must not move
    // away; on a 2 %-noise sine (crests that look like corners at the window's scale) no
    // corner may appear. Measured when written (sums over the 8 runs): Hausdorff 0.0889 →
    // 0.0858, corner error 0.0285 → 0.0219.
    // Stage 10b alone: the ridge split's second pass (Stage 2c) would change the grid of the
    // noisier runs, and so would Stage 14a's finer candidate (on the 2 %-noise sine's seed 4
    // it sits on its bound, Vuong z −2.001 at the first fit of the likelihood and −1.997 at
    // its maximum; kept, its d = 70 grid gave the crests 2 corners).
    let run = |shape: Shape, noise: f64, seed: u64, refit: bool| {
        refit_run(shape, noise, seed, refit, false, false)
    };
    let (mut h_on, mut h_off, mut e_on, mut e_off) = (0.0, 0.0, 0.0, 0.0);
    for shape in [Shape::Star, Shape::Rectangle] {
        for seed in 1..=4 {
            let on = run(shape.clone(), 0.005, seed, true);
            let off = run(shape.clone(), 0.005, seed, false);
            h_on += on.0;
            h_off += off.0;
            e_on += on.1;
            e_off += off.1;
        }
    }
    assert!(
        h_on <= h_off * 1.02,
        "mean Hausdorff {h_on:.4} with refitted arms, {h_off:.4} without"
    );
    assert!(
        e_on <= e_off * 0.9,
        "corner error {e_on:.4} with refitted arms, {e_off:.4} without"
    );
    for seed in 1..=4 {
        let on = run(Shape::Sine, 0.02, seed, true);
        let off = run(Shape::Sine, 0.02, seed, false);
        assert_eq!(
            on.2, off.2,
            "sine seed {seed}: corners {} vs {}",
            on.2, off.2
        );
    }
}

#[test]
fn sparse_noisy_rectangles_keep_the_refitted_apex() {
    // Stage 10b's apex test reads its disc counts as Poisson counts (`apex_on_points`): a
    // corner accepted anyway takes the refitted apex unless the counts refute it, and discs
    // holding few points are widened. On rectangles of 3000 points with 0.5 % and 2 % noise
    // (6 seeds each), the refitted arms must bring the summed Hausdorff distance below 0.8 of
    // the run without them. Measured when written: 0.0815 against 0.1068 (0.76); 0.0886
    // (0.83) with the strict bound and unwidened discs of the build before.
    let run = |noise: f64, seed: u64, refit: bool| {
        refit_run(Shape::Rectangle, noise, seed, refit, true, true).0
    };
    let (mut on, mut off) = (0.0, 0.0);
    for noise in [0.005, 0.02] {
        for seed in 1..=6 {
            on += run(noise, seed, true);
            off += run(noise, seed, false);
        }
    }
    assert!(
        on <= 0.8 * off,
        "summed Hausdorff {on:.4} with refitted arms, {off:.4} without"
    );
}

#[test]
fn crossing_curves_come_out_as_two_through_curves() {
    // Stage 10b joins the curves at an X (`stages::crossing`): over seeds and noise levels,
    // two synthetic crossing curves come out as two curves, and the summed Hausdorff distance
    // falls below 0.85 of the run without the join (the junctions lie off both strokes).
    // Measured when written (8 runs): 0.0712 with the join, 0.1077 without (0.66); without
    // it every run gave 3 curves.
    let run = |noise: f64, seed: u64, join: bool| {
        let r = synthetic_run(Shape::Crossing, noise, seed, |p| {
            p.corners.join_crossings = join
        });
        (r.hausdorff, r.curves)
    };
    let (mut on, mut off) = (0.0, 0.0);
    for noise in [0.005, 0.02] {
        for seed in 1..=4 {
            let (h_on, curves) = run(noise, seed, true);
            let (h_off, _) = run(noise, seed, false);
            assert_eq!(curves, 2, "noise {noise}, seed {seed}");
            on += h_on;
            off += h_off;
        }
    }
    assert!(
        on <= 0.85 * off,
        "summed Hausdorff {on:.4} with the join, {off:.4} without"
    );
}

#[test]
fn the_refining_pass_brings_restored_corners_closer() {
    // Stage 10b looks once more at every corner it restored (`CornerParams::refine_pass`):
    // with the arms straightened into the corner, the vertex arms no longer run into its
    // rounding. Over seeds, on noisy stars and rectangles, the mean corner error must fall
    // and the Hausdorff distance must not grow. Measured when written (sums over the runs):
    // corner error 0.0346 → 0.0335, Hausdorff 0.1505 → 0.1499.
    let run = |shape: Shape, noise: f64, seed: u64, on: bool| {
        synthetic_run(shape, noise, seed, |p| p.corners.refine_pass = on)
    };
    let (mut h_on, mut h_off, mut e_on, mut e_off) = (0.0, 0.0, 0.0, 0.0);
    for shape in [Shape::Star, Shape::Rectangle] {
        for noise in [0.005, 0.01] {
            for seed in 1..=3 {
                let on = run(shape.clone(), noise, seed, true);
                let off = run(shape.clone(), noise, seed, false);
                h_on += on.hausdorff;
                h_off += off.hausdorff;
                e_on += on.corner_err;
                e_off += off.corner_err;
            }
        }
    }
    assert!(
        e_on < e_off,
        "corner error {e_on:.4} with the refining pass, {e_off:.4} without"
    );
    assert!(
        h_on <= h_off * 1.02,
        "Hausdorff {h_on:.4} with the refining pass, {h_off:.4} without"
    );
}

/// Stage 13b: a gear with 10 % sparse outliers (Stage 1's block estimate finds no background:
/// most blocks are empty). At d = 29, the grid that follows its teeth, two clumps of outliers
/// inside it survive τ as short curves; their bands hold about as many points as the
/// background the curves leave unexplained puts there, and they are dropped. Measured when
/// written: 1 curve, Hausdorff 0.032 (0.238 with the two stray curves).
#[test]
fn curves_the_background_explains_are_dropped() {
    let c = synth::generate(&SynthParams {
        shape: Shape::Gear,
        n: 2602,
        noise: 0.0165,
        outliers: Outliers::Fraction(0.1),
        sampling: Sampling::Uniform,
        seed: 424,
    })
    .unwrap();
    let (report, rec) = score_run_with(&c, Params::default().with_depth(29));
    assert_eq!(rec.params.estimates.background_density, 0.0);
    assert!(rec.stats.stray.dropped >= 1, "{:?}", rec.stats.stray);
    assert_eq!(rec.curves.len(), 1);
    assert_eq!(report.topology_ok, Some(true));
    assert!(report.hausdorff.unwrap() < 0.05, "{:?}", report.hausdorff);
    for t in rec.stats.stray.tests.iter().filter(|t| t.dropped) {
        assert!((t.points as f64) < 1.5 * t.expected, "{t:?}");
    }
    let mut off = Params::default().with_depth(29);
    off.stray.enabled = false;
    let (_, rec) = score_run_with(&c, off);
    assert!(
        rec.curves.len() > 1,
        "the clumps' curves are there without the stage"
    );
}

/// A fresh draw from the truth of a bundled case (`tests/data/cases/<case>/truth.json`).
fn bundled_draw(
    case: &str,
    n: usize,
    noise: f64,
    outliers: usize,
    sampling: Sampling,
    seed: u64,
) -> synth::SynthCase {
    let truth = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/cases")
        .join(case)
        .join("truth.json");
    let (curves, corners) =
        synth::truth_from_json(&std::fs::read_to_string(truth).unwrap()).unwrap();
    synth::generate(&SynthParams {
        shape: Shape::Curves { curves, corners },
        n,
        noise,
        outliers: Outliers::Count(outliers),
        sampling,
        seed,
    })
    .unwrap()
}

/// Stage 14 goes on past its four steps while the finest is the best: a draw (seed 102) of
/// the non-uniform serif S of the bundled cases, whose density scan takes d = 16; its fourth
/// step (d = 39) was the best, 0.061 off, and the finer grids beyond it reach 0.030
/// (measured when written).
#[test]
fn finer_grids_go_on_while_the_likelihood_rises() {
    use recurve::stages::resolution::FINER_STEPS;
    let c = bundled_draw(
        "glyph-dejavuserif-S_n1_o0_nu",
        4000,
        0.01,
        0,
        Sampling::NonUniform,
        102,
    );
    // Stage 14a off: its candidate (d = 39, its curves explaining the points far better)
    // would hand Stage 14 the fourth step as its first pass; the result is the same (d = 76).
    let mut params = Params::default();
    params.resolution.finer_solid = false;
    let (r, rec) = score_run_with(&c, params);
    let check = rec.stats.resolution.as_ref().expect("scored");
    let steps = FINER_STEPS as usize;
    assert!(check.candidates.len() > steps, "{check:?}");
    let fourth = check.candidates[steps - 1].depth;
    assert!(check.chosen > fourth, "{check:?}");
    let (r_fourth, _) = score_run_with(&c, Params::default().with_depth(fourth));
    let (h, h_fourth) = (r.hausdorff.unwrap(), r_fourth.hausdorff.unwrap());
    assert!(
        h < 0.7 * h_fourth,
        "kept {h:.4}, at the fourth step {h_fourth:.4}"
    );
}

/// Stage 2c's check (`stages::ridge`, "The split checked against the points"): two concentric
/// circles whose noise bands touch, at 1–1.5 % noise (1.1–1.6 cells at the automatic `d`).
/// The ridge split's valley test reads a few points per cell there and cuts the band into
/// pieces; the run without it gives Stage 12 one band to split into the two circles, and its
/// curves explain the points better. Measured when written: with the check 0.0016–0.0044 on
/// these seeds, topology right; the split alone 0.034–0.054, topology wrong.
#[test]
fn a_ridge_split_the_points_do_not_bear_out_is_dropped() {
    for (noise, seed) in [(0.01, 1), (0.015, 1), (0.015, 2), (0.015, 3)] {
        let c = synth::generate(&SynthParams {
            shape: Shape::Concentric,
            n: 3000,
            noise,
            outliers: Outliers::Count(0),
            sampling: Sampling::Uniform,
            seed,
        })
        .unwrap();
        let (on, rec) = score_run(&c);
        let mut unchecked = Params::default();
        unchecked.ridge.check = false;
        let (off, rec_off) = score_run_with(&c, unchecked);
        let check = rec
            .stats
            .ridge_check
            .as_ref()
            .expect("the split was checked");
        assert!(
            !check.kept_split && rec.stats.ridge.is_none() && rec_off.stats.ridge.is_some(),
            "noise {noise}, seed {seed}: {check:?}"
        );
        let (h, h_off) = (on.hausdorff.unwrap(), off.hausdorff.unwrap());
        assert_eq!(on.topology_ok, Some(true), "noise {noise}, seed {seed}");
        assert!(
            h < 0.01 && h_off > 3.0 * h,
            "noise {noise}, seed {seed}: checked {h:.4}, split alone {h_off:.4}"
        );
    }
}

/// Stage 1's background (`stages::components::background_density`): a glyph R that fills
/// its box, blurred by 2 % noise, puts its noise tails into over 70 % of the 32 × 32 blocks.
/// Read from every block, they were 12 % of the points as background, cells then needed 8
/// points and the glyph came out in pieces (0.106–0.338, topology wrong on these 3 seeds).
/// Asked of the blocks far from the densest ones first: no background, 0.032–0.044 (measured
/// when written). With 50 % uniform outliers the estimate still finds them (8601 and 7627
/// for 5000: it counts the noise tails too).
#[test]
fn noise_tails_of_a_glyph_filling_its_box_are_not_background() {
    for (outliers, seed) in [(0, 1), (0, 2), (0, 3), (5000, 1), (5000, 2)] {
        let c = bundled_draw(
            "glyph-dejavusans-R_n1_o0",
            10_000,
            0.02,
            outliers,
            Sampling::Uniform,
            seed,
        );
        let (r, rec) = score_run(&c);
        let expected = rec.params.estimates.expected_outliers;
        if outliers == 0 {
            assert_eq!(expected, 0.0, "seed {seed}");
            let h = r.hausdorff.unwrap();
            assert!(h < 0.05, "seed {seed}: {h:.4}");
        } else {
            let rel = expected / outliers as f64;
            assert!(
                (0.75..2.0).contains(&rel),
                "seed {seed}: {expected:.0} of {outliers}"
            );
        }
    }
}

/// Stage 14b (`stages::junction`): fresh draws of the bundled DejaVu 8 among 50 % outliers.
/// On these seeds the density scan's grid merges the waist, where the outline's notches come
/// within two cells of the counters: the result has ends of open curves lying on other
/// curves and the wrong topology. A finer grid parts them. Measured when written: with the
/// stage 0.0351, 0.0476, 0.0349, 0.0306 (d 32 → 50, 26 → 41, 40 → 63, 33 → 51), topology
/// right; without it 0.0552, 0.0567, 0.0406, 0.0353, topology wrong. Seed 12 keeps 6
/// junctions at the first finer grid and 2 at the second, and parts at a third
/// (`junction::MORE_STEPS`): 0.0542 → 0.0381, topology right.
#[test]
fn curves_merged_by_a_coarse_grid_among_outliers_part_at_a_finer_one() {
    for seed in [1, 3, 6, 7, 12] {
        let c = bundled_draw(
            "glyph-dejavusans-8_n1_o50",
            4000,
            0.01,
            2000,
            Sampling::Uniform,
            seed,
        );
        let (on, rec) = score_run(&c);
        let mut unchecked = Params::default();
        unchecked.junction.enabled = false;
        let (off, rec_off) = score_run_with(&c, unchecked);
        let check = rec.stats.junction.as_ref().expect("junctions were found");
        assert!(
            check.first.attached > 0 && check.chosen > check.first_depth,
            "seed {seed}: {check:?}"
        );
        assert_eq!(recurve::stages::junction::ends(&rec.curves).attached, 0);
        assert!(recurve::stages::junction::ends(&rec_off.curves).attached > 0);
        assert_eq!(on.topology_ok, Some(true), "seed {seed}");
        assert_eq!(off.topology_ok, Some(false), "seed {seed}");
        let (h, h_off) = (on.hausdorff.unwrap(), off.hausdorff.unwrap());
        assert!(
            h < 0.05 && h < h_off,
            "seed {seed}: parted {h:.4}, merged {h_off:.4}"
        );
    }
}

/// Stage 14a (`stages::density`, "Pin-holes within sampling error"): fresh draws of the
/// bundled Hershey T with 1 % noise. The density scan takes d = 66–68; one step finer the
/// band's pin-holes are over 1 % of its cells but within the bound's sampling error, and the
/// run there has the same two open curves. Measured when written: seed 3 0.0099 → 0.0028,
/// seed 6 0.0071 → 0.0056 (kept); seed 7's candidate has the same curves but explains the
/// points significantly worse (z = −2.8), and is not kept. Since the tees are straightened
/// (Stage 10b, twenty-seventh session) seed 6's first run is 0.0042 and its finer one 0.0047:
/// the finer grid's gain there was the junction's, which the tee now removes; it is still
/// kept, and asserted not worse beyond the draws' noise (15 %). Seed 7's candidate now
/// explains the points as well as the first run (z = −0.70) and is kept too; of seeds 1–24
/// none is left whose candidate has the same curves and is not kept, so that case is not
/// tested here (the z rule itself: `stages::density`, its unit test
/// `a_candidate_is_kept_with_the_same_curves_or_a_clearly_better_fit`).
#[test]
fn a_finer_grid_solid_within_sampling_error_is_kept_where_its_curves_are_the_same() {
    let max_loss = recurve::stages::density::MAX_LOSS_Z;
    for (seed, kept, gain) in [(3, true, true), (6, true, false)] {
        let c = bundled_draw(
            "hershey-futural-T_n1_o0",
            2000,
            0.01,
            0,
            Sampling::Uniform,
            seed,
        );
        let (on, rec) = score_run(&c);
        let mut strict = Params::default();
        strict.resolution.finer_solid = false;
        let (off, rec_off) = score_run_with(&c, strict);
        let check = rec.stats.finer_solid.as_ref().expect("a finer candidate");
        assert!(check.depth > check.first_depth, "seed {seed}: {check:?}");
        assert_eq!(check.first_depth, rec_off.params.depth, "seed {seed}");
        assert_eq!(
            check.curves,
            Some(check.first_curves),
            "seed {seed}: {check:?}"
        );
        assert_eq!(check.kept, kept, "seed {seed}: {check:?}");
        let (h, h_off) = (on.hausdorff.unwrap(), off.hausdorff.unwrap());
        if kept {
            assert!(
                check.z.is_none_or(|z| z >= -max_loss),
                "seed {seed}: {check:?}"
            );
            assert_eq!(rec.params.depth, check.depth, "seed {seed}");
            let bound = if gain { 0.85 } else { 1.15 };
            assert!(
                h < bound * h_off,
                "seed {seed}: finer {h:.4}, first {h_off:.4}"
            );
        } else {
            assert!(
                check.z.is_some_and(|z| z < -max_loss),
                "seed {seed}: {check:?}"
            );
            assert_eq!(rec.params.depth, check.first_depth, "seed {seed}");
            assert_eq!(h, h_off, "seed {seed}");
        }
        assert_eq!(on.topology_ok, Some(true), "seed {seed}");
    }
}

/// Stage 14a keeps the first pass where the finer candidate changes the curves: fresh draws
/// of a hex nut with 1 % noise, whose hexagon and inner circle lie 1.5–3 noise widths
/// apart. The scan's grid fills one closed band, which Stage 12 splits in two; at the
/// candidate (pin-holes within sampling error) the band parts in places into 7–8 curves
/// (measured when written, with z = −20 to −24 as well). The result is the first pass's.
#[test]
fn a_finer_grid_that_parts_two_close_curves_is_not_kept() {
    for seed in [1, 2, 4] {
        let c = bundled_draw("hexnut_n1_o0", 5000, 0.01, 0, Sampling::Uniform, seed);
        let (on, rec) = score_run(&c);
        let check = rec.stats.finer_solid.as_ref().expect("a finer candidate");
        assert_eq!(check.first_curves, (2, 2), "seed {seed}: {check:?}");
        assert!(
            check.curves.is_some_and(|c| c != check.first_curves),
            "seed {seed}: {check:?}"
        );
        assert!(
            !check.kept && rec.params.depth == check.first_depth,
            "seed {seed}"
        );
        assert_eq!(on.topology_ok, Some(true), "seed {seed}");
        assert!(
            on.hausdorff.unwrap() < 0.006,
            "seed {seed}: {:?}",
            on.hausdorff
        );
    }
}

/// Stage 10b's acute corners: the wedge between a glyph R's leg and bowl (arms 46° apart)
/// is merged by the grid near its tip, and the vertex arms met short of it. On twelve fresh
/// draws of the bundled 1 %-noise R (measured when written) the two-ray fit to the points
/// moved the wedge's apex on four (seeds 101, 102, 104, 111: the tip 1.42–2.08 noise widths
/// off the curve without it, 0.24–0.52 with it) and left the other eight as they were (on
/// six of them 1.1–2.5 widths off: the tip comes out flat or round, with no corner there
/// to re-place). The fit must never put the tip further off, and must bring it within 0.6
/// widths on at least four draws that were over 1.4 off.
#[test]
fn an_acute_wedge_keeps_its_tip() {
    let wedge = recurve::geom::Point::new(0.4742, 0.4689);
    let mut fixed = 0;
    for seed in 101..=112 {
        let c = bundled_draw(
            "glyph-dejavusans-R_n1_o0",
            4000,
            0.01,
            0,
            Sampling::Uniform,
            seed,
        );
        let tip = *c
            .corners
            .iter()
            .min_by(|a, b| a.dist(wedge).total_cmp(&b.dist(wedge)))
            .unwrap();
        let all: Vec<_> = c.truth.iter().flat_map(|t| t.points.clone()).collect();
        let sigma = 0.01 * recurve::geom::BBox::of(&all).unwrap().diagonal();
        // Distance from the tip to the reconstruction, in noise widths.
        let off = |params: Params| {
            let rec = Pipeline::new(params).run(&c.points).unwrap();
            rec.curves
                .iter()
                .flat_map(|cv| cv.edges())
                .map(|(a, b)| tip.dist_to_segment(a, b))
                .fold(f64::INFINITY, f64::min)
                / sigma
        };
        let with = off(Params::default());
        let mut p = Params::default();
        p.corners.ray_apex = false;
        let without = off(p);
        assert!(
            with <= without + 0.05,
            "seed {seed}: {with} against {without}"
        );
        if without > 1.4 && with < 0.6 {
            fixed += 1;
        }
    }
    assert!(fixed >= 4, "{fixed}");
}

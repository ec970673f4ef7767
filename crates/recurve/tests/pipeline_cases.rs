//! The whole pipeline on benchmark cases copied from `shared/data`, scored by the project's own
//! metrics (which reproduce the reference scorer), and every stage output validated.
//!
//! Bounds are regression bounds: the Hausdorff distance measured when the test was written
//! (default parameters, noted per case) with head-room of 1.5× plus 0.002 of the diagonal, so
//! a change that makes a case clearly worse fails here.

mod common;

use recurve::{metrics, Params, Pipeline};

/// (case, measured two-sided Hausdorff / diagonal, topology_ok measured)
const CASES: &[(&str, f64, bool)] = &[
    // Stage 10f's polish: 0.0054 without it, above this case's bound.
    ("ellipse_n1_o0", 0.0017, true),
    ("rectangle_n0_o0", 0.0009, true),
    ("hershey-futural-T_n1_o0", 0.0067, true),
    ("glyph-dejavusans-R_n1_o0", 0.0082, true),
    ("sine_n0.5_o50", 0.0036, true),
    ("ellipse-sparse-114", 0.0020, true),
    ("star5_n0.5_o0", 0.0220, true),
    ("glyph-notosanscjk-zhong_n0_o0", 0.0013, true),
    // 50 % outliers: Stage 14b parts the waist (0.0342 before it, the counters' tails running
    // into the outline cut in two; topology wrong).
    ("glyph-dejavusans-8_n1_o50", 0.0357, true),
    // 15 % noise: Stage 13's ring (0.304 before it, an open line across the blob).
    ("ellipse_n15_o0", 0.0226, true),
];

#[test]
fn bundled_cases_reach_their_measured_quality() {
    let dir = common::bundled_dir();
    for &(name, measured, topo) in CASES {
        let case = common::load(&dir.join(name));
        let rec = Pipeline::new(Params::default()).run(&case.points).unwrap();
        rec.validate().unwrap_or_else(|e| panic!("{name}: {e}"));
        let report =
            metrics::evaluate(&rec.curves, case.truth.as_ref(), &case.points, &case.info).unwrap();
        let h = report.hausdorff.unwrap();
        let bound = 1.5 * measured + 0.002;
        assert!(h <= bound, "{name}: Hausdorff {h:.4} > bound {bound:.4}");
        if topo {
            assert_eq!(report.topology_ok, Some(true), "{name}: topology");
        }
    }
}

#[test]
fn rectangle_corners_are_recalled() {
    let case = common::load(&common::bundled_dir().join("rectangle_n0_o0"));
    let rec = Pipeline::new(Params::default()).run(&case.points).unwrap();
    let report =
        metrics::evaluate(&rec.curves, case.truth.as_ref(), &case.points, &case.info).unwrap();
    assert_eq!(report.corner_recall, Some(1.0));
}

/// Stage 14: a serif S whose sampling density varies 10× along its outline. The density scan
/// takes d = 40 from its sparse parts, where the terminals and serifs, under two cells wide,
/// fill in and one fifth of the points lie off the curves; a finer pass explains them.
#[test]
fn a_finer_grid_is_tried_where_the_curves_leave_points_unexplained() {
    let case = common::load(&common::bundled_dir().join("glyph-dejavuserif-S_n1_o0_nu"));
    let hausdorff = |p: Params| {
        let rec = Pipeline::new(p).run(&case.points).unwrap();
        rec.validate().unwrap();
        let report =
            metrics::evaluate(&rec.curves, case.truth.as_ref(), &case.points, &case.info).unwrap();
        (report.hausdorff.unwrap(), rec)
    };
    let (h, rec) = hausdorff(Params::default());
    let check = rec.stats.resolution.as_ref().expect("scored");
    assert!(check.fired(), "{check:?}");
    assert!(check.chosen > check.first_depth, "{check:?}");
    assert_eq!(rec.params.depth, check.chosen);
    let mut off = Params::default();
    off.resolution.enabled = false;
    let (h_off, rec_off) = hausdorff(off);
    assert_eq!(rec_off.params.depth, check.first_depth);
    // Measured: 0.0104 against 0.0590 (0.0328 before Stage 10g tested short joins).
    assert!(h < 0.7 * h_off, "with Stage 14 {h:.4}, without {h_off:.4}");
    // A given d is never changed.
    let given = Params::default().with_depth(40);
    let rec = Pipeline::new(given).run(&case.points).unwrap();
    assert_eq!(rec.params.depth, 40);
    assert!(rec.stats.resolution.is_none());
}

#[test]
fn every_shared_case_runs_and_validates() {
    let Some(dir) = common::shared_dir() else {
        eprintln!("shared/data not found next to the repository: skipped");
        return;
    };
    for d in common::case_dirs(&dir) {
        let case = common::load(&d);
        let rec = Pipeline::new(Params::default())
            .run(&case.points)
            .unwrap_or_else(|e| panic!("{}: {e}", case.name));
        rec.validate()
            .unwrap_or_else(|e| panic!("{}: {e}", case.name));
        assert!(!rec.curves.is_empty(), "{}: no curves", case.name);
    }
}

#[test]
fn explicit_paper_parameters_are_used() {
    let case = common::load(&common::bundled_dir().join("ellipse_n1_o0"));
    let p = Params::default()
        .with_depth(75)
        .with_tau(6.0)
        .with_xi(5.0)
        .with_iterations(5);
    let rec = Pipeline::new(p).run(&case.points).unwrap();
    assert_eq!(rec.params.depth, 75);
    assert_eq!(rec.params.tau, 6.0);
    assert_eq!(rec.grid.depth, 75);
    assert!(!rec.params.depth_auto);
    rec.validate().unwrap();
}

/// Proper self-crossings of a polyline (edges whose ends lie strictly on both sides of each
/// other), counted by brute force.
fn self_crossings(c: &recurve::Polyline) -> usize {
    let p = &c.points;
    let n = p.len();
    let m = if c.closed { n } else { n.saturating_sub(1) };
    let orient = |a: recurve::Point, b: recurve::Point, q: recurve::Point| (b - a).cross(q - a);
    let mut count = 0;
    for i in 0..m {
        let (a, b) = (p[i], p[(i + 1) % n]);
        for j in i + 2..m {
            if c.closed && i == 0 && j == m - 1 {
                continue;
            }
            let (q, r) = (p[j], p[(j + 1) % n]);
            if orient(a, b, q) * orient(a, b, r) < 0.0 && orient(q, r, a) * orient(q, r, b) < 0.0 {
                count += 1;
            }
        }
    }
    count
}

#[test]
fn output_curves_do_not_cross_themselves() {
    // None of the bundled cases' truth curves crosses itself. Without Stage 10d the default run
    // leaves proper self-crossings in three of them (the ellipse: 1, the sine with outliers: 2,
    // the star: 1), loops of a cell or less where vertices moved past each other. The polish
    // (Stage 10f, added later) smooths those loops away on these cases by itself, so the
    // runs without Stage 10d skip it too.
    let dir = common::bundled_dir();
    let mut without = 0;
    for &(name, _, _) in CASES {
        let case = common::load(&dir.join(name));
        let rec = Pipeline::new(Params::default()).run(&case.points).unwrap();
        for c in &rec.curves {
            assert_eq!(self_crossings(c), 0, "{name}: a curve crosses itself");
        }
        let mut p = Params::default();
        p.untangle.enabled = false;
        p.polish.enabled = false;
        let rec = Pipeline::new(p).run(&case.points).unwrap();
        without += rec.curves.iter().map(self_crossings).sum::<usize>();
    }
    // The test can fail: without the stage the same runs do cross themselves.
    assert!(without > 0);
}

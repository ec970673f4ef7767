//! Unit tests of the metrics on small hand-computed cases.

use super::*;

fn p(x: f64, y: f64) -> Point {
    Point::new(x, y)
}

fn seg(a: Point, b: Point) -> Polyline {
    Polyline::new(vec![a, b], false)
}

fn square(x0: f64, y0: f64, s: f64) -> Polyline {
    Polyline::new(
        vec![p(x0, y0), p(x0 + s, y0), p(x0 + s, y0 + s), p(x0, y0 + s)],
        true,
    )
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn parallel_segments_hausdorff() {
    let a = [seg(p(0.0, 0.0), p(1.0, 0.0))];
    let b = [seg(p(0.0, 0.1), p(1.0, 0.1))];
    assert!(close(hausdorff(&a, &b), 0.1, 1e-12));
    assert!(close(hausdorff(&b, &a), 0.1, 1e-12));
    assert_eq!(hausdorff(&a, &a), 0.0);
    assert_eq!(hausdorff(&a, &[]), f64::INFINITY);
}

#[test]
fn hausdorff_is_segment_exact_and_one_sided_parts_differ() {
    // a short segment above the middle of a long one: one side 0.2, the other
    // sqrt(0.45^2 + 0.2^2) at the long segment's ends
    let a = [seg(p(0.0, 0.0), p(1.0, 0.0))];
    let b = [seg(p(0.45, 0.2), p(0.55, 0.2))];
    let want = (0.45f64 * 0.45 + 0.04).sqrt();
    assert!(close(hausdorff(&a, &b), want, 1e-12));
}

#[test]
fn shifted_square() {
    let a = [square(0.0, 0.0, 1.0)];
    let b = [square(0.05, 0.0, 1.0)];
    assert!(close(hausdorff(&a, &b), 0.05, 1e-12));
}

fn unit_square_truth() -> Truth {
    Truth {
        curves: vec![square(0.0, 0.0, 1.0)],
        corners: vec![p(0.0, 0.0), p(1.0, 0.0), p(1.0, 1.0), p(0.0, 1.0)],
    }
}

#[test]
fn perfect_reconstruction() {
    let truth = unit_square_truth();
    let pts: Vec<Point> = (0..40).map(|i| p(i as f64 / 40.0, 0.0)).collect();
    let r = evaluate(&truth.curves, Some(&truth), &pts, &CaseInfo::default()).expect("scores");
    let d = 2f64.sqrt();
    assert!(close(r.diag, d, 1e-15));
    assert_eq!(r.norm, "truth_bbox");
    assert!(close(r.hausdorff.expect("h"), 0.0, 1e-12));
    assert!(close(r.mean_dist.expect("m"), 0.0, 1e-12));
    assert_eq!(r.coverage, Some(1.0));
    assert_eq!(r.topology_ok, Some(true));
    assert_eq!(r.n_matched, Some(1));
    assert_eq!(r.corner_recall, Some(1.0));
    assert_eq!(r.corner_err_mean, Some(0.0));
    assert_eq!(r.fid_median, Some(0.0));
    assert_eq!(r.n_inliers_est, Some(40));
    assert!(close(r.rec_length, 4.0 / d, 1e-12));
    assert_eq!(r.n_vertices_rec, 4);
    let c = &r.details.corners.as_ref().expect("corners")[0];
    assert!(close(c.angle_true_deg.expect("angle"), 90.0, 1e-9));
    assert!(close(c.angle_rec_deg, 90.0, 1e-9));
}

#[test]
fn shifted_square_metrics() {
    let truth = unit_square_truth();
    let rec = [square(0.01, 0.0, 1.0)];
    let r = evaluate(&rec, Some(&truth), &[], &CaseInfo::default()).expect("scores");
    let d = 2f64.sqrt();
    assert!(close(r.hausdorff.expect("h"), 0.01 / d, 1e-12));
    assert!(close(r.h_truth_to_rec.expect("h"), 0.01 / d, 1e-12));
    // integral of d over each curve = 0.02 (left edge 0.01, right edge 0.0099, the two 0.01
    // long overhangs 5e-5 each), of d^2 = 2e-4 - 2e-6 + 4e-6/3; lengths 4
    assert!(close(r.mean_dist.expect("m"), 0.005 / d, 2e-6));
    let ms: f64 = (2e-4 - 2e-6 + 4e-6 / 3.0) / 4.0;
    assert!(close(r.rms.expect("rms"), ms.sqrt() / d, 2e-6));
    assert_eq!(r.coverage, Some(1.0));
    // corners (0,0) and (0,1) are 0.01 = 0.71% D away; (1,0) and (1,1) lie on R, whose
    // corner 0.01 further gives a 49.9 degree turning angle at the best shift (>= 45)
    assert_eq!(r.corner_recall, Some(0.5));
    assert!(close(r.corner_err_mean.expect("e"), 0.5 * 0.01 / d, 1e-12));
    assert_eq!(r.topology_ok, Some(true));
    assert_eq!(r.fid_median, None);
    assert_eq!(r.n_inliers_est, None);
}

#[test]
fn topology_open_flag_split_and_tiny() {
    let truth = unit_square_truth();
    let sq = &truth.curves[0].points;
    // an open copy of the square (closed flag mismatch), plus a tiny curve
    let open = Polyline::new(sq.clone(), false);
    let tiny = seg(p(3.0, 3.0), p(3.001, 3.0));
    let r = evaluate(&[open, tiny], Some(&truth), &[], &CaseInfo::default()).expect("scores");
    assert_eq!(r.n_curves_rec, 2);
    assert_eq!(r.n_sig_rec, 1);
    assert_eq!(r.n_tiny_rec, 1);
    assert_eq!(r.n_matched, Some(1));
    assert_eq!(r.n_closed_mismatch, Some(1));
    assert_eq!(r.closed_flags_match, Some(false));
    assert_eq!(r.topology_ok, Some(false));
    // the left edge is missing from the open copy: the truth's left edge has distance up to 0.5
    assert!(close(r.h_truth_to_rec.expect("h"), 0.5 / 2f64.sqrt(), 1e-9));
    // two open halves: 2 significant curves for 1 truth curve
    let h1 = Polyline::new(sq[..3].to_vec(), false);
    let h2 = Polyline::new(vec![sq[2], sq[3], sq[0]], false);
    let r = evaluate(&[h1, h2], Some(&truth), &[], &CaseInfo::default()).expect("scores");
    assert_eq!(r.n_sig_rec, 2);
    assert_eq!(r.n_matched, Some(1));
    assert_eq!(r.topology_ok, Some(false));
    assert!(close(r.hausdorff.expect("h"), 0.0, 1e-12));
}

#[test]
fn no_truth_uses_input_bbox_and_inlier_coverage() {
    // 20 points on the x axis plus one far outlier; the reconstruction is the axis
    let mut pts: Vec<Point> = (0..20).map(|i| p(i as f64 * 0.05, 0.0)).collect();
    pts.push(p(0.5, 2.0));
    let rec = [seg(p(0.0, 0.0), p(0.95, 0.0))];
    let info = CaseInfo {
        noise_sigma_frac_diag: None,
        n_outliers: Some(1),
    };
    let r = evaluate(&rec, None, &pts, &info).expect("scores");
    assert_eq!(r.norm, "input_bbox");
    assert!(close(r.diag, (0.95f64 * 0.95 + 4.0).sqrt(), 1e-12));
    assert_eq!(r.n_inliers_est, Some(20));
    assert_eq!(r.coverage_inliers, Some(1.0));
    assert_eq!(r.coverage, Some(1.0));
    assert_eq!(r.hausdorff, None);
    assert_eq!(r.topology_ok, None);
    assert!(close(r.fid_inlier_p95.expect("p95"), 0.0, 1e-12));
    assert!(close(r.fid_median.expect("median"), 0.0, 1e-12));
    // without n_outliers: the 3x median rule also drops the outlier
    let r = evaluate(&rec, None, &pts, &CaseInfo::default()).expect("scores");
    assert_eq!(r.n_inliers_est, Some(20));
}

#[test]
fn empty_reconstruction_is_an_error() {
    assert_eq!(
        evaluate(&[], None, &[p(0.0, 0.0)], &CaseInfo::default()),
        Err(MetricsError::EmptyRecon)
    );
    let empty = Polyline::new(Vec::new(), true);
    assert_eq!(
        evaluate(&[empty], None, &[], &CaseInfo::default()),
        Err(MetricsError::EmptyRecon)
    );
    let bad = seg(p(0.0, f64::NAN), p(1.0, 0.0));
    assert_eq!(
        evaluate(&[bad], None, &[], &CaseInfo::default()),
        Err(MetricsError::NonFinite { curve: 0 })
    );
}

#[test]
fn parse_recon_json_and_text() {
    let c = parse_recon(
        r#"{"curves": [{"closed": true, "points": [[0,0],[1,0],[1,0],[1,1],[0,0]]},
                      {"points": [[5,5,9],[6,5,9]]}, {"closed": 1, "points": []}], "extra": 3}"#,
    )
    .expect("parses");
    assert_eq!(c.len(), 2);
    assert!(c[0].closed);
    assert_eq!(c[0].points, vec![p(0.0, 0.0), p(1.0, 0.0), p(1.0, 1.0)]);
    assert!(!c[1].closed);
    assert_eq!(c[1].points, vec![p(5.0, 5.0), p(6.0, 5.0)]);
    // bare lists: closed iff last == first
    let c = parse_recon("[[[0,0],[1,0],[1,1],[0,0]], [[0,0],[2,0]]]").expect("parses");
    assert!(c[0].closed && c[0].points.len() == 3);
    assert!(!c[1].closed);
    // text blocks
    let c = parse_recon("# comment\n0 0\n1,0\n1 1\n0 0\n\n\n5 5\n6 6 extra\n").expect("parses");
    assert_eq!(c.len(), 2);
    assert!(c[0].closed && c[0].points.len() == 3);
    assert!(!c[1].closed && c[1].points.len() == 2);
    assert_eq!(parse_recon("  \n"), Err(MetricsError::EmptyRecon));
    assert_eq!(
        parse_recon("{\"curves\": []}"),
        Err(MetricsError::EmptyRecon)
    );
    assert!(matches!(
        parse_recon("0 0\nfoo\n"),
        Err(MetricsError::Text { line: 2, .. })
    ));
    assert!(matches!(
        parse_recon("{\"curves\": "),
        Err(MetricsError::Json { .. })
    ));
    assert!(matches!(
        parse_recon("{\"x\": 1}"),
        Err(MetricsError::Format { .. })
    ));
    assert!(matches!(
        parse_recon("{\"curves\": [{\"closed\": 1.0, \"points\": [[0,0]]}]}"),
        Err(MetricsError::Format { .. })
    ));
    assert!(matches!(
        parse_recon("{\"curves\": [{\"points\": [[0,0],[1]]}]}"),
        Err(MetricsError::Format { .. })
    ));
    assert!(matches!(
        parse_recon("{\"curves\": [{\"points\": [[0,null],[1,2]]}]}"),
        Err(MetricsError::NonFinite { curve: 0 })
    ));
    assert!(matches!(
        parse_recon("0 0\ninf 1\n"),
        Err(MetricsError::NonFinite { curve: 0 })
    ));
}

#[test]
fn truth_meta_and_points_parsing() {
    let t = load_truth_json(
        r#"{"curves": [{"closed": true, "points": [[0,0],[1,0],[1,1],[0,0]]}, {"points": []}],
            "corners": [[1,0],[1,1]]}"#,
    )
    .expect("parses");
    assert_eq!(t.curves.len(), 1);
    assert_eq!(t.curves[0].points.len(), 3);
    assert_eq!(t.corners, vec![p(1.0, 0.0), p(1.0, 1.0)]);
    let info = CaseInfo::from_meta_json(r#"{"noise_sigma_frac_diag": 0.01, "n_outliers": 30}"#);
    assert_eq!(info.noise_sigma_frac_diag, Some(0.01));
    assert_eq!(info.n_outliers, Some(30));
    assert_eq!(CaseInfo::from_meta_json("not json"), CaseInfo::default());
    assert!(!meta_has_truth(r#"{"has_truth": false}"#));
    assert!(meta_has_truth(r#"{"name": "x"}"#));
    let pts = parse_points_xy("# c\n1 2\n\n3,4\nbad line\n5 nan\n6 7 8\n");
    assert_eq!(pts, vec![p(1.0, 2.0), p(3.0, 4.0), p(6.0, 7.0)]);
}

//! Defined behaviour for every degenerate input of issue 7: each gives a sensible result (that
//! passes `Reconstruction::check_output`) or a documented error naming what is wrong — never a
//! panic, never a run longer than `LIMIT`.

use recurve::io::xy;
use recurve::{Error, GridParams, Params, Pipeline, Point, Reconstruction};
use std::sync::mpsc;
use std::time::Duration;

/// Every run must finish within this much CPU time (issue 7: "each run bounded at 10 s").
/// CPU time, not wall time, so that a loaded machine does not fail the test; the pipeline is
/// single-threaded (when issue 5 adds threads, this must count theirs too).
const LIMIT: Duration = Duration::from_secs(10);
/// Wall-clock watchdog: a run still going after this is a hang.
const WATCHDOG: Duration = Duration::from_secs(120);

/// Runs the pipeline on a thread; fails the test on a panic, when the run uses more than
/// `LIMIT` of CPU time, or when it is still running after `WATCHDOG`.
fn run(points: Vec<Point>, params: Params) -> Result<Reconstruction, Error> {
    let (tx, rx) = mpsc::channel();
    let handle = std::thread::spawn(move || {
        let cpu = cpu_time::ThreadTime::now();
        let r = Pipeline::new(params).run(&points);
        let used = cpu.elapsed();
        assert!(used < LIMIT, "the run used {used:?} of CPU time");
        if let Ok(rec) = &r {
            rec.validate().expect("stage invariants");
            rec.check_output(&points).expect("output invariants");
        }
        let _ = tx.send(r);
    });
    match rx.recv_timeout(WATCHDOG) {
        Ok(r) => r,
        Err(mpsc::RecvTimeoutError::Timeout) => panic!("run still going after {WATCHDOG:?}"),
        Err(mpsc::RecvTimeoutError::Disconnected) => {
            let e = handle
                .join()
                .expect_err("the thread ended without a result");
            std::panic::resume_unwind(e)
        }
    }
}

fn auto(points: Vec<Point>) -> Result<Reconstruction, Error> {
    run(points, Params::default())
}

fn circle(n: usize, r: f64, c: Point) -> Vec<Point> {
    (0..n)
        .map(|k| {
            let t = k as f64 * std::f64::consts::TAU / n as f64;
            Point::new(c.x + r * t.cos(), c.y + r * t.sin())
        })
        .collect()
}

/// One closed curve whose vertices lie within `tol` (relative to `r`) of the circle.
fn assert_one_circle(rec: &Reconstruction, r: f64, c: Point, tol: f64) {
    assert_eq!(rec.curves.len(), 1, "{:?}", rec.stats);
    assert!(rec.curves[0].closed);
    for q in &rec.curves[0].points {
        let dev = ((q.x - c.x).hypot(q.y - c.y) - r).abs() / r;
        assert!(dev < tol, "vertex {q:?} is {dev} radii off the circle");
    }
}

#[test]
fn zero_one_and_two_points_are_too_few() {
    for n in 0..3 {
        let pts: Vec<Point> = (0..n).map(|k| Point::new(k as f64, 0.0)).collect();
        match auto(pts) {
            Err(Error::TooFewPoints { found, needed: 3 }) => assert_eq!(found, n),
            other => panic!("{n} points: {other:?}"),
        }
    }
}

#[test]
fn three_points_give_no_curve_and_count_them_as_outliers() {
    let pts = vec![
        Point::new(0.0, 0.0),
        Point::new(1.0, 0.0),
        Point::new(0.0, 1.0),
    ];
    let rec = auto(pts).unwrap();
    assert!(rec.curves.is_empty());
    assert_eq!(rec.stats.outlier_points, 3);
}

#[test]
fn identical_points_are_too_few() {
    let r = auto(vec![Point::new(3.0, -7.0); 1000]);
    assert!(
        matches!(r, Err(Error::TooFewPoints { found: 1, .. })),
        "{r:?}"
    );
}

#[test]
fn collinear_points_give_one_open_curve_on_the_line() {
    for (dx, dy) in [(1.0, 0.0), (0.0, 1.0), (1.0, 2.0)] {
        let pts: Vec<Point> = (0..500)
            .map(|k| Point::new(k as f64 * dx, k as f64 * dy))
            .collect();
        let rec = auto(pts).unwrap();
        assert_eq!(rec.curves.len(), 1, "direction ({dx}, {dy})");
        let c = &rec.curves[0];
        assert!(!c.closed);
        // On the line up to a cell; the segment is 500·|(dx, dy)| long.
        let len = 499.0 * f64::hypot(dx, dy);
        for q in &c.points {
            let off = (q.x * dy - q.y * dx).abs() / f64::hypot(dx, dy);
            assert!(off <= rec.params.cell_size, "{q:?} off the line by {off}");
        }
        assert!(c.length() > 0.9 * len, "covers {} of {len}", c.length());
    }
}

#[test]
fn tiny_and_huge_spans_give_the_same_circle() {
    for r in [1e-300, 1e-150, 1.0, 1e150, 1e300] {
        let rec = auto(circle(400, r, Point::ZERO)).unwrap();
        assert_one_circle(&rec, r, Point::ZERO, 0.01);
    }
}

#[test]
fn spans_outside_the_f64_range_are_refused_by_name() {
    for r in [1e-310, 1e305] {
        match auto(circle(400, r, Point::ZERO)) {
            Err(Error::SpanOutOfRange { span, .. }) => {
                assert!(span > 1.9 * r || span.is_infinite())
            }
            other => panic!("radius {r}: {other:?}"),
        }
    }
    let wide = vec![
        Point::new(-1.5e308, 0.0),
        Point::new(1.5e308, 0.0),
        Point::ZERO,
    ];
    assert!(matches!(auto(wide), Err(Error::SpanOutOfRange { .. })));
}

#[test]
fn detail_far_from_the_origin_is_kept() {
    // A circle of radius 10⁻³ at 10⁹: 10⁻¹² relative detail, 4·10⁶ ulps of the coordinate.
    let c = Point::new(1e9, -1e9);
    let rec = auto(circle(400, 1e-3, c)).unwrap();
    assert_one_circle(&rec, 1e-3, c, 0.01);
}

#[test]
fn nan_and_infinities_are_refused_with_their_index() {
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut pts = circle(50, 1.0, Point::ZERO);
        pts[17] = Point::new(0.5, bad);
        assert!(matches!(auto(pts), Err(Error::NonFinite { index: 17 })));
    }
}

#[test]
fn malformed_numbers_and_binary_files_are_parse_errors_naming_the_line() {
    for (text, line) in [
        (&b"1 2\n3 4\n1.2.3 4\n"[..], 3),
        (b"1 2\n0x10 4\n", 2),
        (b"1e400 2\n", 1),
        (b"1 2\n3 --4\n", 2),
        (b"1 2\n3 inf\n", 2),
        (b"1,,\n", 1),
        (b"1 2\n\x00\x01\x02\x89PNG\r\n", 2),
        (b"\xff\xd8\xff\xe0 JFIF", 1),
    ] {
        for r in [
            xy::parse_points_bytes(text),
            xy::read_points(text, usize::MAX),
        ] {
            match r {
                Err(Error::Parse { line: l, message }) => {
                    assert_eq!(l, line, "{text:?}: {message}")
                }
                other => panic!("{text:?}: {other:?}"),
            }
        }
    }
    assert!(xy::parse_points_bytes(b"").unwrap().is_empty());
}

#[test]
fn a_million_points_on_one_cell_are_counted_as_outliers() {
    // Regression: the k-d tree visited every node among coincident points, so this ran for
    // minutes (found by this test; fixed in geom/kdtree.rs).
    let mut pts = vec![Point::new(0.5, 0.5); 1_000_000];
    pts.extend([
        Point::new(0.0, 0.0),
        Point::new(1.0, 0.0),
        Point::new(0.0, 1.0),
    ]);
    let rec = auto(pts).unwrap();
    assert!(rec.curves.is_empty());
    assert_eq!(rec.stats.outlier_points, 1_000_003);
}

#[test]
fn dense_cell_next_to_a_curve_does_not_change_it() {
    let mut pts = circle(2000, 1.0, Point::ZERO);
    pts.extend(std::iter::repeat_n(Point::new(0.0, 0.0), 200_000));
    let rec = auto(pts).unwrap();
    // The spot at the centre is one segment of one cell: an outlier segment.
    assert_one_circle(&rec, 1.0, Point::ZERO, 0.05);
    assert!(rec.stats.outlier_points >= 200_000);
}

#[test]
fn absurd_grid_parameters_are_refused_or_give_a_coarse_result() {
    let pts = || circle(400, 1.0, Point::ZERO);
    let r = run(pts(), Params::default().with_depth(0));
    assert!(
        matches!(r, Err(Error::InvalidParam { name: "depth", .. })),
        "{r:?}"
    );
    for d in [usize::MAX, 1 << 40, 1_000_000] {
        let r = run(pts(), Params::default().with_depth(d));
        assert!(
            matches!(r, Err(Error::GridTooLarge { .. })),
            "d = {d}: {r:?}"
        );
    }
    // A few cells: whatever comes out passes check_output (run checks it).
    for d in [1, 2, 3] {
        run(pts(), Params::default().with_depth(d)).unwrap();
    }
    let r = run(pts(), Params::default().with_depth(64).with_max_cells(100));
    assert!(
        matches!(r, Err(Error::GridTooLarge { limit: 100, .. })),
        "{r:?}"
    );
    let r = run(pts(), Params::default().with_max_cells(0));
    assert!(r.is_err(), "no grid fits in 0 cells: {r:?}");
}

#[test]
fn more_points_than_the_limit_are_refused_before_any_stage() {
    let r = run(
        circle(400, 1.0, Point::ZERO),
        Params::default().with_max_points(399),
    );
    assert!(
        matches!(
            r,
            Err(Error::TooManyPoints {
                found: 400,
                limit: 399
            })
        ),
        "{r:?}"
    );
    let r = run(
        circle(400, 1.0, Point::ZERO),
        Params::default().with_max_points(400),
    );
    assert!(r.is_ok());
    let r = run(
        circle(400, 1.0, Point::ZERO),
        Params::default().with_max_points(usize::MAX),
    );
    assert!(
        matches!(
            r,
            Err(Error::InvalidParam {
                name: "max_points",
                ..
            })
        ),
        "{r:?}"
    );
}

/// A reader producing `lines` lines of points without holding them: a 50 M-point file without
/// the file.
struct Generated {
    lines: usize,
    done: usize,
}

impl std::io::Read for Generated {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        const LINE: &[u8] = b"0.5 0.25\n";
        let mut n = 0;
        while self.done < self.lines && n + LINE.len() <= buf.len() {
            buf[n..n + LINE.len()].copy_from_slice(LINE);
            n += LINE.len();
            self.done += 1;
        }
        Ok(n)
    }
}

#[test]
fn fifty_million_points_are_refused_by_the_reader_at_the_default_limit() {
    // The reader streams: it holds the points read so far (at most the limit, 2²⁵ points =
    // 512 MiB) and stops at the first point over the limit, never storing 50 M points.
    let src = std::io::BufReader::with_capacity(
        1 << 16,
        Generated {
            lines: 50_000_000,
            done: 0,
        },
    );
    let limit = GridParams::DEFAULT_MAX_POINTS;
    assert!(limit < 50_000_000);
    match xy::read_points(src, limit) {
        Err(Error::TooManyPoints { found, limit: l }) => {
            assert_eq!((found, l), (limit + 1, limit))
        }
        other => panic!("{:?}", other.map(|p| p.len())),
    }
}

/// Found by the `pipeline` fuzz target on 2026-12-15 (artifact
/// `timeout-4bb1496061b032d24a655e6b79edd149c6a2fda9`, libFuzzer timeout after 15 s): 52
/// points 10¹⁰ from the origin, 27 of them on one spot and 7 on another, automatic `d`. The
/// coincident points make the 6-NN spacing 0, so the density scan starts from d0 = 1024 and
/// bins 13 grids of up to 2500 cells a side. Natively this takes about 0.5 s of CPU; the
/// timeout came from coverage instrumentation, two runs per input and a loaded machine. Kept
/// as a regression test of the 10 s bound.
#[test]
fn fuzz_timeout_coincident_points_far_from_the_origin() {
    #[rustfmt::skip]
    let raw: [(i16, i16); 52] = [
        (10240, 124), (4096, 39), (-19968, 10043), (209, -7896), (9991, -1), (-1, -1), (-1, -1),
        (-1, 104), (-1, -1), (-1, -1), (-1, -1), (-1, -23809), (0, -9600), (200, 31784),
        (203, 10000), (0, 3506), (-11993, -9728), (-3085, -3085), (-3085, -3085),
        (-3085, -3085), (-3085, -3085), (-3085, -3085), (-3085, -3085), (-3085, -3085),
        (-3085, -3085), (-3085, -3085), (-3085, -3085), (-3085, -3085), (-3085, -3085),
        (-3085, -3085), (-3085, -3085), (-3085, -3085), (-3085, -3085), (-3085, -3085),
        (-3085, -3085), (-3085, -3085), (-3085, -3085), (-3085, -3085), (-3085, -3085),
        (-3085, -3085), (-3085, -3085), (-3085, -3085), (-3085, -3085), (-3085, -3085),
        (2017, 39), (-7718, 10013), (-94, -1), (-1, -1), (2303, -1), (-1, -1), (3327, -1),
        (-1, 255),
    ];
    let offset = 1e10 - 1.0;
    let pts: Vec<Point> = raw
        .iter()
        .map(|&(x, y)| Point::new(offset + x as f64, offset + y as f64))
        .collect();
    let rec = auto(pts).unwrap();
    assert_eq!(rec.stats.input_points, 52);
    assert_eq!(
        rec.stats.outlier_points
            + rec
                .components
                .segments
                .iter()
                .map(|s| s.points)
                .sum::<usize>(),
        52
    );
}

#[test]
fn tight_clusters_push_the_automatic_depth_to_its_maximum_within_the_bound() {
    // 7-point clusters 10⁻⁷ wide in a unit box: the 6-NN spacing is 10⁻⁷, so d0 is clamped to
    // the largest automatic d (4096) and the scan bins its largest grids.
    let pts: Vec<Point> = (0..60)
        .flat_map(|c| {
            let (x, y) = ((c * 37 % 60) as f64 / 60.0, (c * 11 % 60) as f64 / 60.0);
            (0..7).map(move |k| Point::new(x + k as f64 * 1e-8, y + (k % 2) as f64 * 1e-8))
        })
        .collect();
    let rec = auto(pts).unwrap();
    let choice = rec.depth_choice.as_ref().unwrap();
    assert_eq!(choice.d0, recurve::stages::density::DEPTH_RANGE.1);
    assert_eq!(rec.stats.input_points, 420);
}

/// Found by the `pipeline` fuzz target on 2026-12-15 (artifact
/// `timeout-fcb16f52d569dcd1cd12c4fdb4b41801ef8d33c1`, libFuzzer timeout after 27 s): the same
/// family as `fuzz_timeout_coincident_points_far_from_the_origin`, 45 points (22 distinct)
/// 10¹⁰ from the origin; the scan bins grids up to 4096 cells a side. Natively 2.3 s of CPU.
#[test]
fn fuzz_timeout_near_duplicates_drive_the_scan_to_its_finest_grids() {
    #[rustfmt::skip]
    let raw: [(i16, i16); 45] = [
        (10240, 124), (4096, 39), (-19968, 10043), (209, -7896), (9991, -1), (-1, -1), (-1, -1),
        (-4, -1), (-1, -1), (-1, -513), (-1, 24575), (24415, 24415), (24415, 24415), (24415,
        24415), (24415, 24415), (24415, 24415), (24415, 24415), (24415, 24415), (24415, 24415),
        (24415, 24415), (24415, 24415), (24415, 24415), (24415, 24415), (24415, 24415), (24415,
        24415), (24415, 24415), (24415, 24415), (24415, 24415), (24415, 24415), (24415, 24415),
        (24415, -161), (-1, -23809), (0, -9600), (200, 31784), (203, 10000), (0, 3506), (-11993,
        -9728), (2017, 39), (-7718, 9991), (-94, -1), (-1, -1), (2303, -256), (-1, -1), (-1,
        -1), (-1, 255),
    ];
    let offset = 1e10 - 1.0;
    let pts: Vec<Point> = raw
        .iter()
        .map(|&(x, y)| Point::new(offset + x as f64, offset + y as f64))
        .collect();
    let rec = auto(pts).unwrap();
    assert_eq!(rec.stats.input_points, 45);
}

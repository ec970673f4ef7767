//! Reconstruction metrics: a faithful port of the reference scorer `eval/score.py`.
//!
//! [`evaluate`] reproduces `score.py evaluate` number for number: every length is a fraction of
//! the normalising diagonal `D` (the diagonal of the truth's bounding box, or without truth of the
//! input points' bounding box, or `1.0` when that is zero); curves are resampled with spacing
//! `h = 1e-4·D` (at most 3·10⁶ samples per curve set, the spacing grows beyond that); the
//! distance of a point to a curve set is segment-exact (the segments of the 4 nearest samples
//! and their neighbouring segments are tested exactly, with `score.py`'s coarse sample level for
//! far queries); one-sided suprema and arc-length means run over the dense samples.
//!
//! The metrics (fields of [`Report`]):
//! * `hausdorff`, `h_truth_to_rec`, `h_rec_to_truth`: two-sided / one-sided Hausdorff distance;
//! * `mean_dist`, `rms`: symmetric arc-length mean (Chamfer) and root mean square distance;
//! * topology: curves longer than 1% D are significant; significant truth and reconstructed
//!   curves are matched one to one (Hungarian, maximum overlap, where the overlap of a pair is
//!   the arc length of each curve within 2% D of the other when that one is its nearest curve);
//!   `topology_ok` = equal significant counts, every significant truth curve matched, and equal
//!   closed flags on all matched pairs;
//! * corners: `corner_err` = distance of a truth corner to the reconstruction; a corner is
//!   recalled when that is at most 0.5% D and the reconstruction's turning angle (chord angle
//!   over ±1% D of arc, best of 11 foot-point shifts within ±0.25% D) is at least half the
//!   truth's;
//! * fidelity: median / 95th percentile of the distance of the input points (all, and the
//!   estimated inliers) to the reconstruction, coverage of the truth (or, without truth, of the
//!   inliers) within 1% D.
//!
//! Parsing helpers read the benchmark's files as `score.py` does: [`parse_recon`],
//! [`load_truth_json`], [`parse_points_xy`], [`CaseInfo::from_meta_json`], [`meta_has_truth`].

pub(crate) mod curveset;
mod parse;
mod stats;

use curveset::{CurveSet, Hit};
pub use parse::{load_truth_json, meta_has_truth, parse_points_xy, parse_recon};

use crate::geom::{BBox, Point, Polyline};

/// Resampling spacing as a fraction of `D` (`score.py SAMPLE_FRAC`).
pub const SAMPLE_FRAC: f64 = 1e-4;
/// Curves longer than this fraction of `D` are significant (`SIG_FRAC`).
pub const SIG_FRAC: f64 = 0.01;
/// Coverage tolerance, fraction of `D` (`COVER_FRAC`).
pub const COVER_FRAC: f64 = 0.01;
/// Overlap tolerance used to match curves, fraction of `D` (`MATCH_FRAC`).
pub const MATCH_FRAC: f64 = 0.02;
/// A recalled corner lies within this fraction of `D` of the reconstruction
/// (`CORNER_DIST_FRAC`).
pub const CORNER_DIST_FRAC: f64 = 0.005;
/// Half window (arc length, fraction of `D`) of the turning angle (`CORNER_WIN_FRAC`).
pub const CORNER_WIN_FRAC: f64 = 0.01;
/// `k` of the k-nearest-neighbour inlier estimate without truth (`KNN_INLIER`).
pub const KNN_INLIER: usize = 8;

/// Errors of the metrics module (unusable reconstruction or truth).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MetricsError {
    /// The reconstruction is empty or holds no curve with a point (`score.py`: "empty output
    /// file" / "no curves in output").
    #[error("no curves in the reconstruction")]
    EmptyRecon,
    /// The text looks like JSON but does not parse.
    #[error("invalid JSON: {message}")]
    Json {
        /// The JSON parser's message.
        message: String,
    },
    /// The JSON parses but does not have the expected structure.
    #[error("{message}")]
    Format {
        /// What is wrong.
        message: String,
    },
    /// A line of a plain-text reconstruction is not a point.
    #[error("text line {line}: {message}")]
    Text {
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A reconstructed curve has a non-finite coordinate.
    #[error("curve {curve}: non-finite coordinates")]
    NonFinite {
        /// Index of the curve (in the input order).
        curve: usize,
    },
    /// A truth curve has a non-finite coordinate.
    #[error("truth curve {curve}: non-finite coordinates")]
    NonFiniteTruth {
        /// Index of the truth curve.
        curve: usize,
    },
    /// A truth corner has a non-finite coordinate.
    #[error("truth corner {corner}: non-finite coordinates")]
    NonFiniteCorner {
        /// Index of the corner.
        corner: usize,
    },
}

/// Ground truth of a case (`truth.json`).
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct Truth {
    /// The true curves.
    pub curves: Vec<Polyline>,
    /// The true sharp corners.
    pub corners: Vec<Point>,
}

/// What the scorer reads from a case's `meta.json` (both optional).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct CaseInfo {
    /// Noise standard deviation as a fraction of the truth diagonal; sets the inlier tolerance
    /// with truth (`max(3σ, 0.5%)·D`).
    pub noise_sigma_frac_diag: Option<f64>,
    /// Number of outliers in the input; without truth the points with the largest 8-NN distance
    /// are dropped (else those beyond 3× the median 8-NN distance).
    pub n_outliers: Option<usize>,
}

/// One matched pair of significant curves (`details.matches` of `score.py`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CurveMatch {
    /// Index of the truth curve.
    pub truth: usize,
    /// Index of the reconstructed curve.
    pub rec: usize,
    /// Their overlap, fraction of `D`.
    pub overlap: f64,
    /// Closed flag of the truth curve.
    pub truth_closed: bool,
    /// Closed flag of the reconstructed curve.
    pub rec_closed: bool,
}

/// Per-corner result (`details.corners` of `score.py`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CornerDetail {
    /// The truth corner.
    pub corner: Point,
    /// Its distance to the reconstruction, fraction of `D`.
    pub err: f64,
    /// Turning angle of the truth at the corner (degrees), `None` near a curve end.
    pub angle_true_deg: Option<f64>,
    /// Best turning angle of the reconstruction near the corner's foot point (degrees).
    pub angle_rec_deg: f64,
    /// Whether the corner counts as recalled.
    pub recalled: bool,
}

/// Secondary results (`details` of `score.py`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Details {
    /// Sample spacing used for the reconstruction, fraction of `D`.
    pub rec_spacing: f64,
    /// Sample spacing used for the truth, fraction of `D` (with truth only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub truth_spacing: Option<f64>,
    /// Matched significant curve pairs (with truth only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub matches: Option<Vec<CurveMatch>>,
    /// Per-corner results (with truth corners only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub corners: Option<Vec<CornerDetail>>,
}

/// All metrics of one reconstruction; the fields are the keys of `score.py METRIC_KEYS`, lengths
/// as fractions of [`diag`](Self::diag).  `None` where `score.py` gives `null`: metrics needing a
/// truth when there is none, fidelity without input points, corner means without corners.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Report {
    /// Two-sided Hausdorff distance.
    pub hausdorff: Option<f64>,
    /// Largest distance of a truth point to the reconstruction.
    pub h_truth_to_rec: Option<f64>,
    /// Largest distance of a reconstructed point to the truth.
    pub h_rec_to_truth: Option<f64>,
    /// Symmetric arc-length mean distance (Chamfer).
    pub mean_dist: Option<f64>,
    /// Symmetric arc-length root mean square distance.
    pub rms: Option<f64>,
    /// Equal significant counts, all significant truth curves matched, closed flags agree.
    pub topology_ok: Option<bool>,
    /// Number of truth curves.
    pub n_curves_truth: Option<usize>,
    /// Number of reconstructed curves.
    pub n_curves_rec: usize,
    /// Number of truth curves longer than 1% D.
    pub n_sig_truth: Option<usize>,
    /// Number of reconstructed curves longer than 1% D.
    pub n_sig_rec: usize,
    /// Number of reconstructed curves of at most 1% D.
    pub n_tiny_rec: usize,
    /// Number of matched significant pairs (positive overlap).
    pub n_matched: Option<usize>,
    /// Matched pairs whose closed flags differ.
    pub n_closed_mismatch: Option<usize>,
    /// `n_closed_mismatch == 0`.
    pub closed_flags_match: Option<bool>,
    /// Number of truth corners.
    pub n_corners: Option<usize>,
    /// Mean distance of the truth corners to the reconstruction.
    pub corner_err_mean: Option<f64>,
    /// Fraction of recalled corners.
    pub corner_recall: Option<f64>,
    /// Median distance of the input points to the reconstruction.
    pub fid_median: Option<f64>,
    /// 95th percentile of the distance of the input points to the reconstruction.
    pub fid_p95: Option<f64>,
    /// Median distance of the estimated inliers to the reconstruction.
    pub fid_inlier_median: Option<f64>,
    /// 95th percentile of the distance of the estimated inliers to the reconstruction.
    pub fid_inlier_p95: Option<f64>,
    /// Fraction of the truth arc length within 1% D of the reconstruction (without truth:
    /// [`coverage_inliers`](Self::coverage_inliers)).
    pub coverage: Option<f64>,
    /// Fraction of the estimated inliers within 1% D of the reconstruction.
    pub coverage_inliers: Option<f64>,
    /// Number of input points estimated to be inliers.
    pub n_inliers_est: Option<usize>,
    /// Total length of the reconstruction.
    pub rec_length: f64,
    /// Total number of reconstructed vertices.
    pub n_vertices_rec: usize,
    /// Whether a (non-empty) truth was used.
    pub has_truth: bool,
    /// The normalising diagonal `D` in absolute units.
    pub diag: f64,
    /// Which box `D` comes from: `"truth_bbox"` or `"input_bbox"`.
    pub norm: &'static str,
    /// Secondary results.
    pub details: Details,
}

fn bbox_diag<'a>(pts: impl Iterator<Item = &'a Point>) -> f64 {
    let mut it = pts;
    let Some(&first) = it.next() else {
        return 0.0;
    };
    let mut b = BBox {
        min: first,
        max: first,
    };
    for &p in it {
        b.include(p);
    }
    b.diagonal()
}

/// `score.py estimate_inliers`: a mask of the input points taken as inliers.
fn estimate_inliers(
    points: &[Point],
    truth_set: Option<&CurveSet>,
    info: &CaseInfo,
    diag: f64,
) -> Vec<bool> {
    let n = points.len();
    if n == 0 {
        return Vec::new();
    }
    if let Some(ts) = truth_set {
        let sigma = info.noise_sigma_frac_diag.unwrap_or(0.0);
        // Python max(3σ, 0.005): the first argument unless the second is larger
        let s3 = 3.0 * sigma;
        let tol = if 0.005 > s3 { 0.005 } else { s3 } * diag;
        return ts.query(points).iter().map(|h| h.dist <= tol).collect();
    }
    if n <= KNN_INLIER {
        return vec![true; n];
    }
    let r = knn_radius(points, KNN_INLIER + 1);
    if let Some(n_out) = info.n_outliers.filter(|&k| k < n) {
        let mut mask = vec![true; n];
        if n_out > 0 {
            let mut order: Vec<usize> = (0..n).collect();
            order.sort_by(|&i, &j| r[i].total_cmp(&r[j]));
            for &i in &order[n - n_out..] {
                mask[i] = false;
            }
        }
        return mask;
    }
    let med = stats::median(&r);
    r.iter().map(|&x| x <= 3.0 * med).collect()
}

/// Distance of every point to its `k`-th nearest point of the set (itself counted first), as
/// scipy's `cKDTree(P).query(P, k)[0][:, -1]`.
fn knn_radius(points: &[Point], k: usize) -> Vec<f64> {
    let tree = crate::geom::kdtree::KdTree::new(points.iter().map(|p| (p.x, p.y)));
    let k = k.clamp(1, crate::geom::kdtree::K_MAX);
    let mut buf = [(0.0f64, 0usize); crate::geom::kdtree::K_MAX];
    points
        .iter()
        .map(|q| {
            let got = tree.nearest(q.x, q.y, &mut buf[..k]);
            buf[..got].last().map_or(f64::INFINITY, |nb| nb.0.sqrt())
        })
        .collect()
}

/// Scores a reconstruction exactly as `score.py evaluate` does.
///
/// `recon` is cleaned like `score.py parse_recon` cleans a file (consecutive duplicate points
/// removed, a closed curve's repeated first point dropped, empty curves discarded), so the
/// result equals `score.py` run on `recon` written to a file.  `truth` (cleaned the same way) is
/// ignored when it has no non-empty curve; its corners are used only with curves.  Input
/// `points` with a non-finite coordinate are skipped, as `score.py load_points` skips them.
///
/// # Errors
/// [`MetricsError::EmptyRecon`] when `recon` has no non-empty curve (`score.py` reports a failed
/// result then), [`MetricsError::NonFinite`] / [`MetricsError::NonFiniteTruth`] /
/// [`MetricsError::NonFiniteCorner`] for non-finite coordinates.
pub fn evaluate(
    recon: &[Polyline],
    truth: Option<&Truth>,
    points: &[Point],
    info: &CaseInfo,
) -> Result<Report, MetricsError> {
    let rec_curves = parse::clean_polylines(recon)?;
    if rec_curves.is_empty() {
        return Err(MetricsError::EmptyRecon);
    }
    let (truth_curves, corners) = match truth {
        Some(t) => {
            let curves = parse::clean_polylines(&t.curves).map_err(|e| match e {
                MetricsError::NonFinite { curve } => MetricsError::NonFiniteTruth { curve },
                other => other,
            })?;
            if curves.is_empty() {
                (None, Vec::new())
            } else {
                if let Some(k) = t.corners.iter().position(|c| !c.is_finite()) {
                    return Err(MetricsError::NonFiniteCorner { corner: k });
                }
                (Some(curves), t.corners.clone())
            }
        }
        None => (None, Vec::new()),
    };
    let pts: Vec<Point> = points.iter().copied().filter(|p| p.is_finite()).collect();

    // --- normalising diagonal (score.py Case.__init__) ---------------------
    let (mut diag, mut norm) = match &truth_curves {
        Some(c) => (
            bbox_diag(c.iter().flat_map(|p| p.points.iter())),
            "truth_bbox",
        ),
        None => (bbox_diag(pts.iter()), "input_bbox"),
    };
    if diag <= 0.0 && !pts.is_empty() {
        diag = bbox_diag(pts.iter());
        norm = "input_bbox";
    }
    let d = if diag > 0.0 { diag } else { 1.0 };
    let h = SAMPLE_FRAC * d;

    let rec = CurveSet::new(&rec_curves, h);
    let sig_r: Vec<bool> = rec.lengths.iter().map(|&l| l > SIG_FRAC * d).collect();
    let n_sig_rec = sig_r.iter().filter(|&&s| s).count();
    let mut out = Report {
        hausdorff: None,
        h_truth_to_rec: None,
        h_rec_to_truth: None,
        mean_dist: None,
        rms: None,
        topology_ok: None,
        n_curves_truth: None,
        n_curves_rec: rec.curves.len(),
        n_sig_truth: None,
        n_sig_rec,
        n_tiny_rec: rec.curves.len() - n_sig_rec,
        n_matched: None,
        n_closed_mismatch: None,
        closed_flags_match: None,
        n_corners: None,
        corner_err_mean: None,
        corner_recall: None,
        fid_median: None,
        fid_p95: None,
        fid_inlier_median: None,
        fid_inlier_p95: None,
        coverage: None,
        coverage_inliers: None,
        n_inliers_est: None,
        rec_length: rec.total_length() / d,
        n_vertices_rec: rec.curves.iter().map(|c| c.points.len()).sum(),
        has_truth: truth_curves.is_some(),
        diag: d,
        norm,
        details: Details {
            rec_spacing: rec.spacing / d,
            truth_spacing: None,
            matches: None,
            corners: None,
        },
    };

    // --- fidelity to the input points ---------------------------------------
    let truth_set = truth_curves.as_ref().map(|c| CurveSet::new(c, h));
    if !pts.is_empty() {
        let d_in: Vec<f64> = rec.query(&pts).iter().map(|hit| hit.dist / d).collect();
        out.fid_median = Some(stats::median(&d_in));
        out.fid_p95 = Some(stats::percentile(&d_in, 95.0));
        let inl = estimate_inliers(&pts, truth_set.as_ref(), info, d);
        let d_inl: Vec<f64> = d_in
            .iter()
            .zip(&inl)
            .filter(|(_, &k)| k)
            .map(|(&x, _)| x)
            .collect();
        out.n_inliers_est = Some(d_inl.len());
        if !d_inl.is_empty() {
            out.fid_inlier_median = Some(stats::median(&d_inl));
            out.fid_inlier_p95 = Some(stats::percentile(&d_inl, 95.0));
            let covered: Vec<f64> = d_inl
                .iter()
                .map(|&x| if x <= COVER_FRAC { 1.0 } else { 0.0 })
                .collect();
            out.coverage_inliers = Some(stats::mean(&covered));
        }
    }
    let Some(truth) = truth_set else {
        out.coverage = out.coverage_inliers;
        return Ok(out);
    };

    // --- distances truth <-> reconstruction -----------------------------------
    let hit_t: Vec<Hit> = rec.query(&truth.samples);
    let hit_r: Vec<Hit> = truth.query(&rec.samples);
    let dt: Vec<f64> = hit_t.iter().map(|x| x.dist / d).collect();
    let dr: Vec<f64> = hit_r.iter().map(|x| x.dist / d).collect();
    let h_t = dt.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let h_r = dr.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    out.h_truth_to_rec = Some(h_t);
    out.h_rec_to_truth = Some(h_r);
    out.hausdorff = Some(if h_r > h_t { h_r } else { h_t });
    out.mean_dist = Some(
        0.5 * (stats::wmean(dt.iter().copied(), &truth.w)
            + stats::wmean(dr.iter().copied(), &rec.w)),
    );
    out.rms = Some(
        (0.5 * (stats::wmean(dt.iter().map(|x| x * x), &truth.w)
            + stats::wmean(dr.iter().map(|x| x * x), &rec.w)))
        .sqrt(),
    );
    out.coverage = Some(stats::wmean(
        dt.iter().map(|&x| if x <= COVER_FRAC { 1.0 } else { 0.0 }),
        &truth.w,
    ));
    out.details.truth_spacing = Some(truth.spacing / d);

    // --- topology: overlap matching --------------------------------------------
    let nt = truth.curves.len();
    let nr = rec.curves.len();
    let mut ov_t = vec![0.0f64; nt * nr];
    for (i, (&x, hit)) in dt.iter().zip(&hit_t).enumerate() {
        if x <= MATCH_FRAC {
            ov_t[truth.sample_curve(i) * nr + rec.seg_curve[hit.seg]] += truth.w[i];
        }
    }
    let mut ov_r = vec![0.0f64; nr * nt];
    for (i, (&x, hit)) in dr.iter().zip(&hit_r).enumerate() {
        if x <= MATCH_FRAC {
            ov_r[rec.sample_curve(i) * nt + truth.seg_curve[hit.seg]] += rec.w[i];
        }
    }
    let sig_t: Vec<bool> = truth.lengths.iter().map(|&l| l > SIG_FRAC * d).collect();
    let ti: Vec<usize> = (0..nt).filter(|&i| sig_t[i]).collect();
    let ri: Vec<usize> = (0..nr).filter(|&j| sig_r[j]).collect();
    let mut matches = Vec::new();
    if !ti.is_empty() && !ri.is_empty() {
        let sub: Vec<f64> = ti
            .iter()
            .flat_map(|&i| {
                let (ov_t, ov_r) = (&ov_t, &ov_r);
                ri.iter()
                    .map(move |&j| 0.5 * (ov_t[i * nr + j] + ov_r[j * nt + i]) / d)
            })
            .collect();
        for (a, b) in stats::max_weight_assignment(&sub, ti.len(), ri.len()) {
            let v = sub[a * ri.len() + b];
            if v > 0.0 {
                let (i, j) = (ti[a], ri[b]);
                matches.push(CurveMatch {
                    truth: i,
                    rec: j,
                    overlap: v,
                    truth_closed: truth.curves[i].closed,
                    rec_closed: rec.curves[j].closed,
                });
            }
        }
    }
    let n_mis = matches
        .iter()
        .filter(|m| m.truth_closed != m.rec_closed)
        .count();
    let n_sig_truth = ti.len();
    out.n_curves_truth = Some(nt);
    out.n_sig_truth = Some(n_sig_truth);
    out.n_matched = Some(matches.len());
    out.n_closed_mismatch = Some(n_mis);
    out.closed_flags_match = Some(n_mis == 0);
    out.topology_ok = Some(n_sig_truth == n_sig_rec && matches.len() == n_sig_truth && n_mis == 0);
    out.details.matches = Some(matches);

    // --- corners --------------------------------------------------------------------
    out.n_corners = Some(corners.len());
    if !corners.is_empty() {
        let w = CORNER_WIN_FRAC * d;
        let hc = rec.query(&corners);
        let thc = truth.query(&corners);
        // np.linspace(-0.25 w, 0.25 w, 11)
        let (start, stop) = (-0.25 * w, 0.25 * w);
        let step = (stop - start) / 10.0;
        let offsets: Vec<f64> = (0..11)
            .map(|i| {
                if i == 10 {
                    stop
                } else {
                    i as f64 * step + start
                }
            })
            .collect();
        let mut per = Vec::with_capacity(corners.len());
        for (k, &c) in corners.iter().enumerate() {
            let (ci, s) = rec.arc_position(hc[k].seg, hc[k].t);
            let a_rec = offsets
                .iter()
                .filter_map(|&o| rec.turning_angle(ci, s + o, w))
                .fold(None, |m: Option<f64>, a| match m {
                    Some(m) if m >= a => Some(m),
                    _ => Some(a),
                })
                .unwrap_or(0.0);
            let (tci, ts) = truth.arc_position(thc[k].seg, thc[k].t);
            let a_true = truth.turning_angle(tci, ts, w);
            let err = hc[k].dist / d;
            let hit = err <= CORNER_DIST_FRAC && a_true.is_none_or(|at| a_rec >= 0.5 * at);
            per.push(CornerDetail {
                corner: c,
                err,
                angle_true_deg: a_true.map(f64::to_degrees),
                angle_rec_deg: a_rec.to_degrees(),
                recalled: hit,
            });
        }
        let errs: Vec<f64> = per.iter().map(|p| p.err).collect();
        let rec_flags: Vec<f64> = per
            .iter()
            .map(|p| if p.recalled { 1.0 } else { 0.0 })
            .collect();
        out.corner_err_mean = Some(stats::mean(&errs));
        out.corner_recall = Some(stats::mean(&rec_flags));
        out.details.corners = Some(per);
    }
    Ok(out)
}

/// Two-sided Hausdorff distance between two curve sets, in absolute units, by the same method
/// as [`evaluate`]: dense samples of each set (spacing `1e-4` of the diagonal of the bounding
/// box of both sets) queried segment-exactly against the other set.
///
/// The polylines are cleaned as in [`evaluate`]. Returns `0` when both sets are empty,
/// `f64::INFINITY` when exactly one is, and `NaN` when a coordinate is not finite.
pub fn hausdorff(a: &[Polyline], b: &[Polyline]) -> f64 {
    let (Ok(a), Ok(b)) = (parse::clean_polylines(a), parse::clean_polylines(b)) else {
        return f64::NAN;
    };
    match (a.is_empty(), b.is_empty()) {
        (true, true) => return 0.0,
        (true, false) | (false, true) => return f64::INFINITY,
        _ => {}
    }
    let diag = bbox_diag(a.iter().chain(&b).flat_map(|c| c.points.iter()));
    let d = if diag > 0.0 { diag } else { 1.0 };
    let sa = CurveSet::new(&a, SAMPLE_FRAC * d);
    let sb = CurveSet::new(&b, SAMPLE_FRAC * d);
    let ab = sb
        .query(&sa.samples)
        .iter()
        .fold(0.0f64, |m, h| m.max(h.dist));
    let ba = sa
        .query(&sb.samples)
        .iter()
        .fold(0.0f64, |m, h| m.max(h.dist));
    ab.max(ba)
}

#[cfg(test)]
mod tests;

//! Parsing of reconstruction, truth, meta and point files, exactly as `score.py` does it
//! (`parse_recon`, `_curves_from_json`, `_curves_from_text`, `_clean_curve`, `load_points`).

use serde_json::Value;

use super::{CaseInfo, MetricsError, Truth};
use crate::geom::{Point, Polyline};

/// `score.py _same_point`: equal within `1e-12 · (1 + max |a|)` in the max norm.
pub(super) fn same_point(a: Point, b: Point) -> bool {
    let d = (a.x - b.x).abs().max((a.y - b.y).abs());
    d <= 1e-12 * (1.0 + a.x.abs().max(a.y.abs()))
}

/// `score.py _clean_curve` on already numeric points: rejects non-finite coordinates, removes
/// consecutive exact duplicates and drops a repeated first point of a closed curve.
pub(super) fn clean_points(
    points: &[Point],
    closed: bool,
    curve: usize,
) -> Result<Polyline, MetricsError> {
    if points.iter().any(|p| !p.is_finite()) {
        return Err(MetricsError::NonFinite { curve });
    }
    let mut out: Vec<Point> = Vec::with_capacity(points.len());
    for &p in points {
        match out.last() {
            Some(&q) if q.x == p.x && q.y == p.y => {}
            _ => out.push(p),
        }
    }
    if closed && out.len() > 2 && same_point(out[0], out[out.len() - 1]) {
        out.pop();
    }
    Ok(Polyline::new(out, closed))
}

/// Cleans every polyline (see [`clean_points`]) and drops the empty ones.
pub(super) fn clean_polylines(curves: &[Polyline]) -> Result<Vec<Polyline>, MetricsError> {
    let mut out = Vec::with_capacity(curves.len());
    for (k, c) in curves.iter().enumerate() {
        let p = clean_points(&c.points, c.closed, k)?;
        if !p.points.is_empty() {
            out.push(p);
        }
    }
    Ok(out)
}

fn is_py_space(c: char) -> bool {
    c.is_whitespace() || ('\x1c'..='\x1f').contains(&c)
}

fn py_strip(s: &str) -> &str {
    s.trim_matches(is_py_space)
}

/// Python `str.splitlines()` (without keeping the line ends).
fn py_splitlines(text: &str) -> Vec<&str> {
    let mut lines = Vec::new();
    let mut start = 0;
    let mut it = text.char_indices().peekable();
    while let Some((i, c)) = it.next() {
        let is_break = matches!(
            c,
            '\n' | '\r'
                | '\x0b'
                | '\x0c'
                | '\x1c'
                | '\x1d'
                | '\x1e'
                | '\u{85}'
                | '\u{2028}'
                | '\u{2029}'
        );
        if !is_break {
            continue;
        }
        lines.push(&text[start..i]);
        let mut end = i + c.len_utf8();
        if c == '\r' {
            if let Some(&(j, '\n')) = it.peek() {
                it.next();
                end = j + 1;
            }
        }
        start = end;
    }
    if start < text.len() {
        lines.push(&text[start..]);
    }
    lines
}

/// Python `float(str)` for a token without surrounding whitespace (underscores between digits
/// accepted, `inf` / `nan` / `infinity` in any case).
pub(super) fn py_float(s: &str) -> Option<f64> {
    let s = py_strip(s);
    if s.contains('_') {
        let b = s.as_bytes();
        for (i, &c) in b.iter().enumerate() {
            if c == b'_'
                && !(i > 0
                    && i + 1 < b.len()
                    && b[i - 1].is_ascii_digit()
                    && b[i + 1].is_ascii_digit())
            {
                return None;
            }
        }
        return s.replace('_', "").parse::<f64>().ok();
    }
    s.parse::<f64>().ok()
}

/// The first two numbers of a point line (`score.py`: commas count as spaces).
fn parse_xy_line(s: &str) -> Option<Point> {
    let s = s.replace(',', " ");
    let mut parts = s.split(is_py_space).filter(|t| !t.is_empty());
    let x = py_float(parts.next()?)?;
    let y = py_float(parts.next()?)?;
    Some(Point::new(x, y))
}

/// Reads an `x y` point file exactly as `score.py load_points`: blank lines and `#` comments are
/// skipped, commas count as spaces, unparseable lines are skipped and points with a non-finite
/// coordinate are dropped.
pub fn parse_points_xy(text: &str) -> Vec<Point> {
    let mut out = Vec::new();
    for line in py_splitlines(text) {
        let s = py_strip(line);
        if s.is_empty() || s.starts_with('#') {
            continue;
        }
        if let Some(p) = parse_xy_line(s) {
            if p.is_finite() {
                out.push(p);
            }
        }
    }
    out
}

fn format_err(message: impl Into<String>) -> MetricsError {
    MetricsError::Format {
        message: message.into(),
    }
}

/// One JSON scalar as numpy's `np.asarray(..., dtype=float)` converts it.
fn json_scalar(v: &Value) -> Option<f64> {
    match v {
        Value::Number(n) => n.as_f64(),
        Value::Bool(b) => Some(if *b { 1.0 } else { 0.0 }),
        Value::Null => Some(f64::NAN),
        Value::String(s) => py_float(s),
        _ => None,
    }
}

/// `score.py _clean_curve` on a JSON point list: `np.asarray(points, float)`, shape checks,
/// `P[:, :2]`, finiteness, duplicate removal.
fn json_points(v: &Value, closed: bool, curve: usize) -> Result<Polyline, MetricsError> {
    let what = format!("curve {curve}");
    let not_numeric = || format_err(format!("{what}: points are not numeric"));
    let not_pairs = || format_err(format!("{what}: points must be a list of [x, y] pairs"));
    let rows = match v {
        Value::Array(rows) => rows,
        Value::Object(_) => return Err(not_numeric()),
        other => {
            return match json_scalar(other) {
                Some(_) => Err(not_pairs()),
                None => Err(not_numeric()),
            }
        }
    };
    if rows.is_empty() {
        return Ok(Polyline::new(Vec::new(), closed));
    }
    let mut width = None;
    let mut pts = Vec::with_capacity(rows.len());
    let mut scalar_rows = 0usize;
    for r in rows {
        match r {
            Value::Array(cols) => {
                if *width.get_or_insert(cols.len()) != cols.len() {
                    return Err(not_numeric());
                }
                let mut vals = Vec::with_capacity(cols.len());
                for c in cols {
                    if matches!(c, Value::Array(_)) {
                        return Err(not_pairs());
                    }
                    vals.push(json_scalar(c).ok_or_else(not_numeric)?);
                }
                if vals.len() >= 2 {
                    pts.push(Point::new(vals[0], vals[1]));
                }
            }
            other => {
                json_scalar(other).ok_or_else(not_numeric)?;
                scalar_rows += 1;
            }
        }
    }
    if scalar_rows > 0 {
        // all scalars: a 1-D array (ndim != 2); mixed: inhomogeneous
        return Err(if scalar_rows == rows.len() {
            not_pairs()
        } else {
            not_numeric()
        });
    }
    match width {
        Some(0) => Ok(Polyline::new(Vec::new(), closed)),
        Some(w) if w >= 2 => clean_points(&pts, closed, curve),
        _ => Err(not_pairs()),
    }
}

/// `score.py _curves_from_json`.
fn curves_from_json(data: &Value) -> Result<Vec<Polyline>, MetricsError> {
    let items = match data {
        Value::Object(map) => map
            .get("curves")
            .ok_or_else(|| format_err("JSON object has no 'curves' key"))?,
        Value::Array(_) => data,
        _ => return Err(format_err("JSON top level is neither an object nor a list")),
    };
    let Value::Array(items) = items else {
        return Err(format_err("'curves' is not a list"));
    };
    let mut curves = Vec::with_capacity(items.len());
    for (k, c) in items.iter().enumerate() {
        match c {
            Value::Object(map) => {
                let pts = map
                    .get("points")
                    .ok_or_else(|| format_err(format!("curve {k}: no 'points'")))?;
                let closed = match map.get("closed") {
                    None => false,
                    Some(Value::Bool(b)) => *b,
                    Some(Value::Number(n)) if n.is_i64() || n.is_u64() => n.as_i64() != Some(0),
                    Some(_) => {
                        return Err(format_err(format!("curve {k}: 'closed' is not a boolean")))
                    }
                };
                curves.push(json_points(pts, closed, k)?);
            }
            Value::Array(_) => {
                let mut p = json_points(c, false, k)?;
                let n = p.points.len();
                if n > 2 && same_point(p.points[0], p.points[n - 1]) {
                    p.points.pop();
                    p.closed = true;
                }
                curves.push(p);
            }
            _ => {
                return Err(format_err(format!(
                    "curve {k}: neither an object nor a point list"
                )))
            }
        }
    }
    Ok(curves)
}

/// `score.py _curves_from_text`.
fn curves_from_text(text: &str) -> Result<Vec<Polyline>, MetricsError> {
    let mut blocks: Vec<Vec<Point>> = Vec::new();
    let mut cur: Vec<Point> = Vec::new();
    for (ln, line) in py_splitlines(text).into_iter().enumerate() {
        let s = py_strip(line);
        if s.starts_with('#') {
            continue;
        }
        if s.is_empty() {
            if !cur.is_empty() {
                blocks.push(std::mem::take(&mut cur));
            }
            continue;
        }
        let p = parse_xy_line(s).ok_or_else(|| MetricsError::Text {
            line: ln + 1,
            message: format!("cannot parse {:?}", s.chars().take(40).collect::<String>()),
        })?;
        cur.push(p);
    }
    if !cur.is_empty() {
        blocks.push(cur);
    }
    let mut curves = Vec::with_capacity(blocks.len());
    for (k, b) in blocks.iter().enumerate() {
        let closed = b.len() > 2 && same_point(b[0], b[b.len() - 1]);
        curves.push(clean_points(b, closed, k)?);
    }
    Ok(curves)
}

fn parse_json(text: &str) -> Result<Value, MetricsError> {
    serde_json::from_str(text).map_err(|e| MetricsError::Json {
        message: e.to_string(),
    })
}

/// Parses a reconstruction exactly as `score.py parse_recon`: JSON (`{"curves": [{"closed",
/// "points"}]}`, a bare list of curves, or curves given as bare point lists, closed iff the last
/// point equals the first) when the text starts with `{` or `[`, otherwise plain-text blocks of
/// `x y` lines separated by blank lines (`#` comment lines; a block whose last point equals its
/// first is closed).  Consecutive duplicate points are removed, a closed curve's repeated first
/// point is dropped and empty curves are discarded.
///
/// # Errors
/// [`MetricsError::EmptyRecon`] when no non-empty curve remains, [`MetricsError::Json`],
/// [`MetricsError::Format`], [`MetricsError::Text`] or [`MetricsError::NonFinite`] for input
/// that `score.py` also rejects.
pub fn parse_recon(text: &str) -> Result<Vec<Polyline>, MetricsError> {
    let s = py_strip(text);
    if s.is_empty() {
        return Err(MetricsError::EmptyRecon);
    }
    let curves = if s.starts_with('{') || s.starts_with('[') {
        curves_from_json(&parse_json(s)?)?
    } else {
        curves_from_text(s)?
    };
    let curves: Vec<Polyline> = curves
        .into_iter()
        .filter(|c| !c.points.is_empty())
        .collect();
    if curves.is_empty() {
        return Err(MetricsError::EmptyRecon);
    }
    Ok(curves)
}

/// Parses a `truth.json` as `score.py load_case` does: the curves through `_curves_from_json`
/// (consecutive duplicates removed, repeated first point of a closed curve dropped, a bare point
/// list closed iff its last point equals its first, empty curves discarded) and the optional
/// `"corners"` list of `[x, y]` pairs (a flat list of coordinates is accepted too, as numpy's
/// `reshape(-1, 2)` does).
///
/// # Errors
/// [`MetricsError::Json`] for invalid JSON, [`MetricsError::Format`] for a malformed structure,
/// [`MetricsError::NonFinite`] for a non-finite coordinate.
pub fn load_truth_json(text: &str) -> Result<Truth, MetricsError> {
    let data = parse_json(text)?;
    if !data.is_object() {
        return Err(format_err("truth.json top level is not an object"));
    }
    let curves = curves_from_json(&data)?
        .into_iter()
        .filter(|c| !c.points.is_empty())
        .collect();
    let mut corners = Vec::new();
    if let Some(v) = data.get("corners") {
        let mut flat = Vec::new();
        let bad = || format_err("'corners' is not a list of [x, y] pairs");
        match v {
            Value::Array(items) => {
                for it in items {
                    match it {
                        Value::Array(xy) => {
                            for c in xy {
                                flat.push(json_scalar(c).ok_or_else(bad)?);
                            }
                        }
                        other => flat.push(json_scalar(other).ok_or_else(bad)?),
                    }
                }
            }
            Value::Null | Value::Bool(false) => {}
            _ => return Err(bad()),
        }
        if flat.len() % 2 != 0 {
            return Err(bad());
        }
        for (k, xy) in flat.chunks_exact(2).enumerate() {
            let p = Point::new(xy[0], xy[1]);
            if !p.is_finite() {
                return Err(MetricsError::NonFiniteCorner { corner: k });
            }
            corners.push(p);
        }
    }
    Ok(Truth { curves, corners })
}

fn meta_number(v: Option<&Value>) -> Option<f64> {
    match v? {
        Value::Number(n) => n.as_f64(),
        Value::Bool(b) => Some(if *b { 1.0 } else { 0.0 }),
        Value::String(s) => py_float(s),
        _ => None,
    }
}

impl CaseInfo {
    /// Reads the fields used by the scorer from a `meta.json` text, leniently as `score.py
    /// load_case` does (an unreadable or non-object file gives the default, i.e. no field).
    ///
    /// `noise_sigma_frac_diag` is taken when it is a number (or a numeric string, as Python's
    /// `float()` converts it); `n_outliers` when it is a non-negative number (a fractional count
    /// is truncated, as `int()` does).
    pub fn from_meta_json(text: &str) -> CaseInfo {
        let Ok(Value::Object(map)) = serde_json::from_str::<Value>(text) else {
            return CaseInfo::default();
        };
        let noise_sigma_frac_diag = meta_number(map.get("noise_sigma_frac_diag"));
        let n_outliers = match map.get("n_outliers") {
            Some(Value::Number(n)) => n
                .as_f64()
                .filter(|v| *v >= 0.0 && v.is_finite())
                .map(|v| v as usize),
            _ => None,
        };
        CaseInfo {
            noise_sigma_frac_diag,
            n_outliers,
        }
    }
}

/// `false` when a `meta.json` text says `"has_truth": false`, in which case `score.py load_case`
/// ignores `truth.json`; `true` otherwise (also for an unreadable file).
pub fn meta_has_truth(text: &str) -> bool {
    match serde_json::from_str::<Value>(text) {
        Ok(Value::Object(map)) => !matches!(map.get("has_truth"), Some(Value::Bool(false))),
        _ => true,
    }
}

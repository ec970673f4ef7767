//! `recurve._recurve`: the native half of the `recurve` Python package (pyo3 + numpy).
//!
//! This module is the thin layer between numpy arrays and the Rust API; the Python half
//! (`python/recurve/__init__.py`) checks dtypes and shapes, wraps the results in `Curve` and
//! `Curves` objects and holds the documentation users see. Every function here releases the
//! GIL while the Rust code runs ([`Python::detach`]), so reconstructions called from several
//! Python threads run in parallel. Errors of the library arrive as `recurve.RecurveError` (a
//! `ValueError`) carrying the Rust error's message; a missing or unreadable file arrives as
//! `OSError`.

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::exceptions::{PyOSError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use recurve::metrics::{self, CaseInfo};
use recurve::{Params, Pipeline, Point, Polyline};

pyo3::create_exception!(
    _recurve,
    RecurveError,
    PyValueError,
    "An error of the recurve library (bad input or parameters); the message is the Rust error's."
);

/// Points of an `(N, 2)` float64 or float32 array, in any memory order (read through its
/// strides, so no intermediate numpy copy is made).
fn points_of(array: &Bound<'_, PyAny>) -> PyResult<Vec<Point>> {
    fn collect<T: Copy + Into<f64> + numpy::Element>(a: PyReadonlyArray2<'_, T>) -> Vec<Point> {
        a.as_array()
            .rows()
            .into_iter()
            .map(|r| Point::new(r[0].into(), r[1].into()))
            .collect()
    }
    let check = |shape: &[usize]| -> PyResult<()> {
        if shape[1] != 2 {
            return Err(PyValueError::new_err(format!(
                "points must have shape (N, 2), got {shape:?}"
            )));
        }
        Ok(())
    };
    if let Ok(a) = array.extract::<PyReadonlyArray2<'_, f64>>() {
        check(a.shape())?;
        Ok(collect(a))
    } else if let Ok(a) = array.extract::<PyReadonlyArray2<'_, f32>>() {
        check(a.shape())?;
        Ok(collect(a))
    } else {
        Err(PyTypeError::new_err(
            "points must be a 2-dimensional float64 or float32 numpy array",
        ))
    }
}

/// An `(M, 2)` float64 array of the points.
fn array_of<'py>(py: Python<'py>, points: &[Point]) -> Bound<'py, PyArray2<f64>> {
    let flat: Vec<f64> = points.iter().flat_map(|p| [p.x, p.y]).collect();
    Array2::from_shape_vec((points.len(), 2), flat)
        .expect("a vector of 2·M values has shape (M, 2)")
        .into_pyarray(py)
}

/// `(points, closed)` pairs as polylines.
fn polylines_of(curves: &Bound<'_, PyAny>) -> PyResult<Vec<Polyline>> {
    let mut out = Vec::new();
    for item in curves.try_iter()? {
        let (points, closed): (Bound<'_, PyAny>, bool) = item?.extract()?;
        out.push(Polyline::new(points_of(&points)?, closed));
    }
    Ok(out)
}

fn library_error(e: impl std::fmt::Display) -> PyErr {
    RecurveError::new_err(e.to_string())
}

/// One reconstruction's curves as `(points, closed)` pairs, with the used parameters and the
/// statistics as JSON texts (the `params` and `stats` of `recurve reconstruct`'s output) and
/// the estimates and choices in words (`--explain`).
type Reconstructed<'py> = (
    Vec<(Bound<'py, PyArray2<f64>>, bool)>,
    String,
    String,
    String,
);

/// Reconstructs curves from an `(N, 2)` float array; the parameters are the CLI's (`None`
/// = derived from the data). The GIL is released while the pipeline runs.
#[pyfunction]
#[pyo3(signature = (points, depth, tau, xi, iterations, corners, end_extension, ring, polish, finer, ridge_split, junction_check, finer_solid))]
// One argument per CLI flag: the Python wrapper passes them by name.
#[allow(clippy::too_many_arguments)]
fn reconstruct<'py>(
    py: Python<'py>,
    points: &Bound<'py, PyAny>,
    depth: Option<usize>,
    tau: Option<f64>,
    xi: f64,
    iterations: usize,
    corners: bool,
    end_extension: bool,
    ring: bool,
    polish: bool,
    finer: bool,
    ridge_split: bool,
    junction_check: bool,
    finer_solid: bool,
) -> PyResult<Reconstructed<'py>> {
    let pts = points_of(points)?;
    let mut params = Params::default().with_xi(xi).with_iterations(iterations);
    if let Some(d) = depth {
        params = params.with_depth(d);
    }
    if let Some(t) = tau {
        params = params.with_tau(t);
    }
    params.corners.restore_corners = corners;
    params.corners.extend_ends = end_extension;
    params.ring.enabled = ring;
    params.polish.enabled = polish;
    params.resolution.enabled = finer;
    params.ridge.enabled = ridge_split;
    params.junction.enabled = junction_check;
    params.resolution.finer_solid = finer_solid;
    let (curves, used, stats, explanation) = py
        .detach(move || -> recurve::Result<_> {
            let rec = Pipeline::new(params).run(&pts)?;
            let used = serde_json::to_string(&rec.params);
            let stats = serde_json::to_string(&rec.stats);
            let explanation = rec.explain();
            Ok((rec.curves, used, stats, explanation))
        })
        .map_err(library_error)?;
    let curves = pairs_of(py, &curves);
    // Plain structs of numbers and strings always serialize.
    Ok((
        curves,
        used.map_err(library_error)?,
        stats.map_err(library_error)?,
        explanation,
    ))
}

/// Reads a point text file with the library's reader (the CLI's format); errors name the
/// file and the line.
#[pyfunction]
fn read_points<'py>(
    py: Python<'py>,
    path: std::path::PathBuf,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let shown = path.display().to_string();
    let pts = py.detach(|| -> PyResult<Vec<Point>> {
        let bytes = std::fs::read(&path).map_err(|e| {
            let errno = e.raw_os_error().unwrap_or(0);
            PyOSError::new_err((errno, e.to_string(), shown.clone()))
        })?;
        recurve::io::xy::parse_points_bytes(&bytes)
            .map_err(|e| RecurveError::new_err(format!("{shown}: {e}")))
    })?;
    Ok(array_of(py, &pts))
}

/// Scores curves (`(points, closed)` pairs) against a truth given as the text of a
/// `truth.json`, with the optional input points and `meta.json` text; returns the report as
/// JSON text (the keys of `recurve eval --json`).
#[pyfunction]
#[pyo3(signature = (curves, truth_json, points, meta_json))]
fn evaluate(
    py: Python<'_>,
    curves: &Bound<'_, PyAny>,
    truth_json: Option<String>,
    points: Option<&Bound<'_, PyAny>>,
    meta_json: Option<String>,
) -> PyResult<String> {
    let recon = polylines_of(curves)?;
    let pts = match points {
        Some(p) => points_of(p)?,
        None => Vec::new(),
    };
    py.detach(move || -> Result<String, String> {
        let truth = match &truth_json {
            Some(t) => Some(metrics::load_truth_json(t).map_err(|e| format!("truth: {e}"))?),
            None => None,
        };
        let info = meta_json
            .as_deref()
            .map_or_else(CaseInfo::default, CaseInfo::from_meta_json);
        let report =
            metrics::evaluate(&recon, truth.as_ref(), &pts, &info).map_err(|e| e.to_string())?;
        serde_json::to_string(&report).map_err(|e| e.to_string())
    })
    .map_err(RecurveError::new_err)
}

/// A synthetic case of the library's generator (`recurve synth`): the noisy points with the
/// outliers, the truth curves as `(points, closed)` pairs and the truth's corners.
type SynthCase<'py> = (
    Bound<'py, PyArray2<f64>>,
    Vec<(Bound<'py, PyArray2<f64>>, bool)>,
    Bound<'py, PyArray2<f64>>,
);

/// Generates a synthetic case of a built-in shape (`recurve::synth::generate`).
#[pyfunction]
#[pyo3(signature = (shape, n, noise, outliers, nonuniform, seed))]
fn synth<'py>(
    py: Python<'py>,
    shape: &str,
    n: usize,
    noise: f64,
    outliers: usize,
    nonuniform: bool,
    seed: u64,
) -> PyResult<SynthCase<'py>> {
    use recurve::synth::{generate, Outliers, Sampling, Shape, SynthParams};
    let shape: Shape = shape.parse().map_err(library_error)?;
    let params = SynthParams {
        shape,
        n,
        noise,
        outliers: Outliers::Count(outliers),
        sampling: if nonuniform {
            Sampling::NonUniform
        } else {
            Sampling::Uniform
        },
        seed,
    };
    let case = py
        .detach(move || generate(&params))
        .map_err(library_error)?;
    Ok((
        array_of(py, &case.points),
        pairs_of(py, &case.truth),
        array_of(py, &case.corners),
    ))
}

/// Polylines as `(points, closed)` pairs.
fn pairs_of<'py>(py: Python<'py>, curves: &[Polyline]) -> Vec<(Bound<'py, PyArray2<f64>>, bool)> {
    curves
        .iter()
        .map(|c| (array_of(py, &c.points), c.closed))
        .collect()
}

/// The native module `recurve._recurve`.
#[pymodule]
#[pyo3(name = "_recurve")]
fn recurve_py(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("RecurveError", m.py().get_type::<RecurveError>())?;
    m.add("DEFAULT_XI", recurve::PruneParams::DEFAULT_BRANCH_LENGTH)?;
    m.add(
        "DEFAULT_ITERATIONS",
        recurve::FeatureParams::DEFAULT_NORMAL_ITERATIONS,
    )?;
    m.add_function(wrap_pyfunction!(reconstruct, m)?)?;
    m.add_function(wrap_pyfunction!(read_points, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(synth, m)?)?;
    Ok(())
}

//! What `recurve` writes, read back by third-party readers: DXF by `ezdxf`, GeoJSON and WKT
//! by `shapely` (Python, through `tests/py/check_outputs.py` run with `$RECURVE_PYTHON`,
//! default `python3`), SVG by `usvg` (and its path-data parser `svgtypes` for the exact
//! coordinates: `usvg` keeps paths in `f32`). Every curve, its closed flag and its coordinates
//! must round-trip within 1e-9 relative.
//!
//! Without ezdxf/shapely the Python checks print a skip message, unless
//! `RECURVE_REQUIRE_THIRD_PARTY=1` (set by `scripts/test`, with `RECURVE_PYTHON` the venv's
//! Python), which makes them fail.

mod common;

use common::{bin, layered_cloud, tmp_dir, write_csv};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::process::Command;

/// Relative tolerance of every coordinate check (issue 6).
const REL_TOL: f64 = 1e-9;
/// Relative tolerance for `usvg`'s own `f32` path data (its float precision, 2^-23, with
/// headroom for the transform it applies).
const USVG_REL_TOL: f64 = 1e-6;

/// One expected curve: closed flag and coordinates (2 or 3 per vertex).
type Curve = (bool, Vec<Vec<f64>>);

fn example() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/glyph-R/points.xy")
}

/// The curves of a `reconstruct` or `slice` JSON document, lifted to 3D for a slice
/// (`axis`, per-curve `z`) as the 3D writers do.
fn expected_curves(json_path: &Path) -> Vec<Curve> {
    let v: Value = serde_json::from_str(&std::fs::read_to_string(json_path).unwrap()).unwrap();
    let axis = v.get("axis").and_then(Value::as_str);
    v["curves"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| !c["points"].as_array().unwrap().is_empty())
        .map(|c| {
            let pts = c["points"].as_array().unwrap().iter().map(|p| {
                let (u, w) = (p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
                match (axis, c.get("z").and_then(Value::as_f64)) {
                    (Some("x"), Some(h)) => vec![h, u, w],
                    (Some("y"), Some(h)) => vec![w, h, u],
                    (Some(_), Some(h)) => vec![u, w, h],
                    _ => vec![u, w],
                }
            });
            (c["closed"].as_bool().unwrap(), pts.collect())
        })
        .collect()
}

fn write_expected(curves: &[Curve], path: &Path) {
    let doc = json!({"curves": curves.iter().map(|(c, p)| json!({"closed": c, "coords": p})).collect::<Vec<_>>()});
    std::fs::write(path, doc.to_string()).unwrap();
}

fn scale(curves: &[Curve]) -> f64 {
    curves
        .iter()
        .flat_map(|(_, p)| p.iter().flatten())
        .fold(f64::MIN_POSITIVE, |m, v| m.max(v.abs()))
}

/// Reads an SVG with `usvg` (it must parse; paths, closed flags and coordinates to `f32`
/// precision) and its path data with `svgtypes` (coordinates to 1e-9). Planar coordinates only.
fn check_svg(svg: &Path, want: &[Curve]) {
    let text = std::fs::read_to_string(svg).unwrap();
    let tree = usvg::Tree::from_str(&text, &usvg::Options::default())
        .unwrap_or_else(|e| panic!("usvg cannot read {}: {e}", svg.display()));
    let mut paths = Vec::new();
    collect_paths(tree.root(), &mut paths);
    assert_eq!(
        paths.len(),
        want.len(),
        "{}: usvg path count",
        svg.display()
    );
    let tol = scale(want);
    for (k, (path, (closed, pts))) in paths.iter().zip(want).enumerate() {
        use usvg::tiny_skia_path::PathSegment;
        let segs: Vec<PathSegment> = path.data().segments().collect();
        let has_close = segs.iter().any(|s| matches!(s, PathSegment::Close));
        assert_eq!(
            has_close,
            *closed,
            "{}: curve {k} closed flag",
            svg.display()
        );
        let verts: Vec<(f32, f32)> = segs
            .iter()
            .filter_map(|s| match s {
                PathSegment::MoveTo(p) | PathSegment::LineTo(p) => Some((p.x, p.y)),
                _ => None,
            })
            .collect();
        assert_eq!(
            verts.len(),
            pts.len(),
            "{}: curve {k} vertices",
            svg.display()
        );
        for ((x, y), w) in verts.iter().zip(pts) {
            assert!(
                (f64::from(*x) - w[0]).abs() <= USVG_REL_TOL * tol
                    && (f64::from(*y) - w[1]).abs() <= USVG_REL_TOL * tol,
                "{}: curve {k}: usvg ({x}, {y}) vs {w:?}",
                svg.display()
            );
        }
    }
    // Exact coordinates from the path data, parsed by svgtypes (f64).
    let doc = roxmltree::Document::parse(&text).unwrap();
    let ds: Vec<&str> = doc
        .descendants()
        .filter(|n| n.has_tag_name("path"))
        .filter_map(|n| n.attribute("d"))
        .collect();
    assert_eq!(ds.len(), want.len());
    for (k, (d, (closed, pts))) in ds.iter().zip(want).enumerate() {
        let mut verts = Vec::new();
        let mut close = false;
        for seg in svgtypes::PathParser::from(*d) {
            match seg.unwrap() {
                svgtypes::PathSegment::MoveTo { x, y, abs: true }
                | svgtypes::PathSegment::LineTo { x, y, abs: true } => verts.push([x, y]),
                svgtypes::PathSegment::ClosePath { .. } => close = true,
                other => panic!("unexpected segment {other:?}"),
            }
        }
        assert_eq!(close, *closed);
        assert_eq!(verts.len(), pts.len());
        for (a, w) in verts.iter().zip(pts) {
            assert!(
                (a[0] - w[0]).abs() <= REL_TOL * tol && (a[1] - w[1]).abs() <= REL_TOL * tol,
                "{}: curve {k}: {a:?} vs {w:?}",
                svg.display()
            );
        }
    }
}

fn collect_paths(g: &usvg::Group, out: &mut Vec<usvg::Path>) {
    for node in g.children() {
        match node {
            usvg::Node::Group(g) => collect_paths(g, out),
            usvg::Node::Path(p) => out.push((**p).clone()),
            _ => {}
        }
    }
}

/// Runs the Python checker over `(kind, file, expected)` entries. Returns false (after
/// printing why) when ezdxf/shapely are missing and not required.
fn check_with_python(entries: &[(&str, PathBuf, PathBuf)], dir: &Path) -> bool {
    let manifest = dir.join("manifest.json");
    let items: Vec<Value> = entries
        .iter()
        .map(|(k, f, e)| json!({"kind": k, "file": f, "expected": e}))
        .collect();
    std::fs::write(&manifest, Value::from(items).to_string()).unwrap();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/py/check_outputs.py");
    let python = std::env::var("RECURVE_PYTHON").unwrap_or_else(|_| "python3".into());
    let required = std::env::var("RECURVE_REQUIRE_THIRD_PARTY").is_ok_and(|v| v == "1");
    let out = Command::new(&python).arg(&script).arg(&manifest).output();
    let skip = |why: String| {
        assert!(
            !required,
            "RECURVE_REQUIRE_THIRD_PARTY=1 but the third-party readers are unavailable: {why}"
        );
        eprintln!("SKIPPED third-party DXF/GeoJSON/WKT checks: {why} (pip install ezdxf shapely)");
        false
    };
    match out {
        Err(e) => skip(format!("cannot run {python}: {e}")),
        Ok(o) if o.status.code() == Some(3) => {
            skip(String::from_utf8_lossy(&o.stderr).trim().into())
        }
        Ok(o) => {
            let stdout = String::from_utf8_lossy(&o.stdout);
            assert!(
                o.status.success(),
                "third-party check failed:\n{stdout}{}",
                String::from_utf8_lossy(&o.stderr)
            );
            eprintln!("{}", stdout.trim());
            true
        }
    }
}

/// Writes every format for one input with one `reconstruct` run; returns the check entries.
fn reconstruct_all(
    input: &Path,
    dir: &Path,
    stem: &str,
) -> Option<Vec<(&'static str, PathBuf, PathBuf)>> {
    let f = |ext: &str| dir.join(format!("{stem}.{ext}"));
    let st = bin()
        .arg("reconstruct")
        .arg(input)
        .args(["-q", "-o"])
        .arg(f("json"))
        .args(["-o"])
        .arg(f("svg"))
        .args(["-o"])
        .arg(f("geojson"))
        .args(["-o"])
        .arg(f("dxf"))
        .args(["-o"])
        .arg(f("wkt"))
        .args(["-o"])
        .arg(f("txt"))
        .status()
        .unwrap();
    if !st.success() {
        return None;
    }
    let want = expected_curves(&f("json"));
    write_expected(&want, &f("expected.json"));
    check_svg(&f("svg"), &want);
    let txt = recurve::metrics::parse_recon(&std::fs::read_to_string(f("txt")).unwrap()).unwrap();
    assert_eq!(txt.len(), want.len(), "{stem}: text polylines");
    Some(
        ["dxf", "geojson", "wkt"]
            .into_iter()
            .map(|k| (k, f(k), f("expected.json")))
            .collect(),
    )
}

#[test]
fn example_outputs_open_in_third_party_readers() {
    let dir = tmp_dir("third-party-example");
    let entries = reconstruct_all(&example(), &dir, "R").expect("the example reconstructs");
    check_with_python(&entries, &dir);
}

#[test]
fn slice_outputs_keep_heights_in_third_party_readers() {
    let dir = tmp_dir("third-party-slice");
    let cloud = dir.join("cloud.csv");
    write_csv(&layered_cloud(), &cloud);
    let slice = |out: &Path| {
        let st = bin()
            .args(["slice", "-q", "--at", "0,2,4", "--thickness", "0.5"])
            .arg(&cloud)
            .arg("-o")
            .arg(out)
            .status()
            .unwrap();
        assert!(st.success(), "slice to {}", out.display());
    };
    let f = |ext: &str| dir.join(format!("layers.{ext}"));
    for ext in ["json", "geojson", "dxf", "wkt", "svg"] {
        slice(&f(ext));
    }
    let v: Value = serde_json::from_str(&std::fs::read_to_string(f("json")).unwrap()).unwrap();
    let zs: Vec<f64> = v["curves"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["z"].as_f64().unwrap())
        .collect();
    assert_eq!(zs, vec![0.0, 2.0, 4.0], "one closed curve per layer");
    let want = expected_curves(&f("json"));
    assert!(want.iter().all(|(c, p)| *c && p[0].len() == 3));
    write_expected(&want, &f("expected.json"));
    // One SVG per layer, in plane coordinates.
    for (i, (z, (closed, pts))) in zs.iter().zip(&want).enumerate() {
        let svg = dir.join(format!("layers-{i:03}-z{z}.svg"));
        let planar: Vec<Vec<f64>> = pts.iter().map(|p| p[..2].to_vec()).collect();
        check_svg(&svg, &[(*closed, planar)]);
    }
    let entries: Vec<_> = ["dxf", "geojson", "wkt"]
        .into_iter()
        .map(|k| (k, f(k), f("expected.json")))
        .collect();
    check_with_python(&entries, &dir);
}

#[test]
fn every_shared_case_opens_in_third_party_readers() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data");
    let Ok(entries) = std::fs::read_dir(&root) else {
        eprintln!("SKIPPED: {} is absent", root.display());
        return;
    };
    let mut cases: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join("points.xy").is_file())
        .collect();
    cases.sort();
    let dir = tmp_dir("third-party-cases");
    let mut checks = Vec::new();
    let mut failed = Vec::new();
    for case in &cases {
        let name = case.file_name().unwrap().to_string_lossy().into_owned();
        match reconstruct_all(&case.join("points.xy"), &dir, &name) {
            Some(e) => checks.extend(e),
            None => failed.push(name),
        }
    }
    eprintln!(
        "{} cases: {} written in every format and read back, {} did not reconstruct: {failed:?}",
        cases.len(),
        cases.len() - failed.len(),
        failed.len()
    );
    assert!(
        failed.is_empty(),
        "cases that did not reconstruct: {failed:?}"
    );
    check_with_python(&checks, &dir);
}

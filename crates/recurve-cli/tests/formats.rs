//! Input formats end to end: binary PLY (both byte orders), LAS 1.2 / 1.4 and LAZ, raw f64 and
//! npy, 8- and 16-bit images, CSV with a header and selected columns; broken files of every
//! format fail with an error naming the file, never a panic.

mod common;

use common::{bin, layered_cloud, tmp_dir, write_csv};
use serde_json::Value;
use std::io::Cursor;
use std::path::{Path, PathBuf};

/// Runs `recurve ARGS`, expects success, returns the JSON written to `out`.
fn run_json(args: &[&str], input: &Path, out: &Path) -> Value {
    let o = bin()
        .args(args)
        .arg(input)
        .arg("-o")
        .arg(out)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{args:?} {}: {}",
        input.display(),
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_str(&std::fs::read_to_string(out).unwrap()).unwrap()
}

/// The curves of a slice JSON: (z, closed, vertex count).
fn layer_summary(v: &Value) -> Vec<(f64, bool, usize)> {
    v["curves"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            (
                c["z"].as_f64().unwrap(),
                c["closed"].as_bool().unwrap(),
                c["points"].as_array().unwrap().len(),
            )
        })
        .collect()
}

fn write_ply(points: &[[f64; 3]], encoding: ply_rs_bw::ply::Encoding, path: &Path) {
    use ply_rs_bw::ply::{
        Addable, DefaultElement, ElementDef, Ply, Property, PropertyDef, PropertyType, ScalarType,
    };
    let mut ply = Ply::<DefaultElement>::new();
    ply.header.encoding = encoding;
    let mut vertex = ElementDef::new("vertex".into());
    for axis in ["x", "y", "z"] {
        vertex.properties.add(PropertyDef::new(
            axis.into(),
            PropertyType::Scalar(ScalarType::Double),
        ));
    }
    ply.header.elements.add(vertex);
    let verts = points
        .iter()
        .map(|p| {
            let mut e = DefaultElement::new();
            for (k, axis) in ["x", "y", "z"].into_iter().enumerate() {
                e.insert(axis.into(), Property::Double(p[k]));
            }
            e
        })
        .collect();
    ply.payload.insert("vertex".into(), verts);
    let mut buf = Vec::new();
    ply_rs_bw::writer::Writer::new()
        .write_ply(&mut buf, &mut ply)
        .unwrap();
    std::fs::write(path, buf).unwrap();
}

/// LAS coordinate resolution: a power of two, so coordinates on its grid survive exactly.
const LAS_SCALE: f64 = 1.0 / 1_048_576.0;

/// The test cloud on the LAS grid, so every format holds exactly the same points.
fn cloud_on_las_grid() -> Vec<[f64; 3]> {
    layered_cloud()
        .into_iter()
        .map(|p| p.map(|v| (v / LAS_SCALE).round() * LAS_SCALE))
        .collect()
}

fn write_las(points: &[[f64; 3]], version: (u8, u8), format: u8, laz: bool, path: &Path) {
    let mut b = las::Builder::from(version);
    let f = las::point::Format::new(format).unwrap();
    b.point_format = f;
    b.point_format.is_compressed = laz;
    let t = las::Transform {
        scale: LAS_SCALE,
        offset: 0.0,
    };
    b.transforms = las::Vector { x: t, y: t, z: t };
    let mut w = las::Writer::new(Cursor::new(Vec::new()), b.into_header().unwrap()).unwrap();
    for p in points {
        w.write_point(las::Point {
            x: p[0],
            y: p[1],
            z: p[2],
            gps_time: f.has_gps_time.then_some(0.0),
            ..las::Point::default()
        })
        .unwrap();
    }
    std::fs::write(path, w.into_inner().unwrap().into_inner()).unwrap();
}

#[test]
fn slice_reads_binary_ply_las_and_laz_like_text() {
    let dir = tmp_dir("formats-slice");
    let cloud = cloud_on_las_grid();
    let csv = dir.join("cloud.csv");
    write_csv(&cloud, &csv);
    let args = ["slice", "-q", "--at", "0,2,4", "--thickness", "0.5"];
    let want = layer_summary(&run_json(&args, &csv, &dir.join("csv.json")));
    assert_eq!(want.len(), 3, "{want:?}");
    let mut inputs: Vec<PathBuf> = Vec::new();
    for (name, enc) in [
        ("le.ply", ply_rs_bw::ply::Encoding::BinaryLittleEndian),
        ("be.ply", ply_rs_bw::ply::Encoding::BinaryBigEndian),
    ] {
        write_ply(&cloud, enc, &dir.join(name));
        inputs.push(dir.join(name));
    }
    for (name, version, format, laz) in [
        ("v12.las", (1, 2), 0, false),
        ("v14.las", (1, 4), 6, false),
        ("v14.laz", (1, 4), 6, true),
    ] {
        write_las(&cloud, version, format, laz, &dir.join(name));
        inputs.push(dir.join(name));
    }
    for input in &inputs {
        let got = layer_summary(&run_json(&args, input, &dir.join("out.json")));
        assert_eq!(got, want, "{}", input.display());
    }
}

#[test]
fn binary_and_text_inputs_give_the_same_curves() {
    let dir = tmp_dir("formats-binary");
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../recurve/tests/data/cases/ellipse_n1_o0/points.xy"),
    )
    .unwrap();
    let pts = recurve::io::xy::parse_points(&text).unwrap();
    let xy = dir.join("p.xy");
    std::fs::write(&xy, &text).unwrap();
    // CSV with a header, an id column and the coordinates in columns 2 and 1, semicolons.
    let csv = dir.join("p.csv");
    let mut s = String::from("id;y;x\n");
    for (k, p) in pts.iter().enumerate() {
        s += &format!("{k};{};{}\n", p.y, p.x);
    }
    std::fs::write(&csv, s).unwrap();
    let f64s = dir.join("p.f64");
    let pairs: Vec<[f64; 2]> = pts.iter().map(|p| [p.x, p.y]).collect();
    std::fs::write(&f64s, recurve::io::binary::write_f64_pairs(&pairs)).unwrap();
    let npy = dir.join("p.npy");
    let mut header = format!(
        "{{'descr': '<f8', 'fortran_order': False, 'shape': ({}, 2), }}",
        pts.len()
    );
    while (11 + header.len()) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut b = b"\x93NUMPY\x01\x00".to_vec();
    b.extend_from_slice(&(header.len() as u16).to_le_bytes());
    b.extend_from_slice(header.as_bytes());
    for p in &pairs {
        b.extend_from_slice(&p[0].to_le_bytes());
        b.extend_from_slice(&p[1].to_le_bytes());
    }
    std::fs::write(&npy, b).unwrap();
    let curves = |v: Value| v["curves"].clone();
    let want = curves(run_json(&["reconstruct"], &xy, &dir.join("xy.json")));
    assert_eq!(want.as_array().unwrap().len(), 1);
    for (input, extra) in [
        (&f64s, vec![]),
        (&npy, vec![]),
        (&csv, vec!["--columns", "2,1"]),
    ] {
        let mut args = vec!["reconstruct"];
        args.extend(extra);
        let got = curves(run_json(&args, input, &dir.join("out.json")));
        assert_eq!(got, want, "{}", input.display());
    }
}

/// A picture of a dark ring (radius 40 px, 5 px wide) on a light ground.
fn ring_image<P: image::Pixel + image::PixelWithColorType>(
    dark: P,
    light: P,
) -> image::ImageBuffer<P, Vec<P::Subpixel>> {
    image::ImageBuffer::from_fn(120, 100, |x, y| {
        let r = ((x as f64 - 60.0).powi(2) + (y as f64 - 50.0).powi(2)).sqrt();
        if (38.0..43.0).contains(&r) {
            dark
        } else {
            light
        }
    })
}

#[test]
fn images_8_and_16_bit_become_a_closed_ring() {
    let dir = tmp_dir("formats-image");
    let png8 = dir.join("ring8.png");
    ring_image(image::Luma([10u8]), image::Luma([240u8]))
        .save(&png8)
        .unwrap();
    let png16 = dir.join("ring16.png");
    ring_image(image::Luma([3000u16]), image::Luma([62000u16]))
        .save(&png16)
        .unwrap();
    for input in [&png8, &png16] {
        let v = run_json(&["reconstruct"], input, &dir.join("ring.json"));
        let curves = v["curves"].as_array().unwrap();
        assert_eq!(curves.len(), 1, "{}: {v}", input.display());
        assert_eq!(curves[0]["closed"], true);
        for p in curves[0]["points"].as_array().unwrap() {
            let (x, y) = (p[0].as_f64().unwrap(), p[1].as_f64().unwrap());
            let r = ((x - 60.0).powi(2) + (y - 50.0).powi(2)).sqrt();
            assert!((r - 40.5).abs() < 2.0, "{}: radius {r}", input.display());
        }
    }
    // Inverted: the light ground becomes the points; a full frame is not a ring any more.
    let o = bin()
        .args(["reconstruct", "--invert", "--threshold", "0.5"])
        .arg(&png8)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn broken_files_fail_naming_the_file() {
    let dir = tmp_dir("formats-broken");
    let cloud = cloud_on_las_grid();
    let ply = dir.join("full.ply");
    write_ply(&cloud, ply_rs_bw::ply::Encoding::BinaryLittleEndian, &ply);
    let laz = dir.join("full.laz");
    write_las(&cloud, (1, 4), 6, true, &laz);
    let png = dir.join("full.png");
    ring_image(image::Luma([10u8]), image::Luma([240u8]))
        .save(&png)
        .unwrap();
    let mut cases: Vec<(PathBuf, Vec<u8>)> = Vec::new();
    for full in [&ply, &laz, &png] {
        let b = std::fs::read(full).unwrap();
        let ext = full.extension().unwrap().to_str().unwrap();
        cases.push((dir.join(format!("cut.{ext}")), b[..b.len() / 2].to_vec()));
        cases.push((
            dir.join(format!("garbage.{ext}")),
            b"\x00\x01garbage\xff".repeat(20),
        ));
    }
    cases.push((
        dir.join("cut.npy"),
        b"\x93NUMPY\x01\x00\x10\x00{'descr'".to_vec(),
    ));
    cases.push((dir.join("odd.f64"), vec![0u8; 20]));
    cases.push((dir.join("bad.geojson"), b"{\"type\": \"Point\"".to_vec()));
    cases.push((dir.join("bad.csv"), b"x,y\n1,2\n3,four\n".to_vec()));
    for (path, bytes) in &cases {
        std::fs::write(path, bytes).unwrap();
        let cmd = if path.extension().is_some_and(|e| e == "ply" || e == "laz") {
            "slice"
        } else {
            "reconstruct"
        };
        let o = bin()
            .arg(cmd)
            .arg(path)
            .args(["-o"])
            .arg(dir.join("out.json"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{}: {err}", path.display());
        assert!(err.contains(&*path.display().to_string()), "{err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}

/// The README's workflows on the bundled examples: a sketch image to SVG-ready curves (the
/// letter R: outline and counter), and the binary PLY vase sliced into closed layers.
#[test]
fn bundled_examples_of_the_readme_workflows() {
    let dir = tmp_dir("formats-examples");
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let v = run_json(
        &["reconstruct"],
        &examples.join("sketch-R.png"),
        &dir.join("sketch.json"),
    );
    let closed: Vec<bool> = v["curves"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["closed"].as_bool().unwrap())
        .collect();
    assert_eq!(closed, vec![true, true], "the R's outline and counter");
    let v = run_json(
        &["slice", "-q", "--step", "1"],
        &examples.join("vase.ply"),
        &dir.join("vase.json"),
    );
    let layers = layer_summary(&v);
    let heights: Vec<f64> = layers.iter().map(|l| l.0).collect();
    assert_eq!(
        heights,
        (1..=9).map(f64::from).collect::<Vec<_>>(),
        "one contour per layer"
    );
    assert!(layers.iter().all(|l| l.1 && l.2 > 20), "{layers:?}");
}

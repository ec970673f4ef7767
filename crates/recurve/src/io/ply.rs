//! PLY point clouds (with `ply-rs-bw`): ASCII, binary little- and big-endian. The `vertex`
//! element's `x`, `y` and `z` properties (any scalar type) are read; other properties and
//! the elements after `vertex` (faces, ...) are ignored.

use crate::error::{Error, Result};
use ply_rs_bw::parser::Parser;
use ply_rs_bw::ply::{Property, PropertyAccess, PropertyType};
use std::io::BufReader;

/// One vertex as the parser fills it (only the coordinates are kept).
#[derive(Default)]
struct Vertex([f64; 3], u8);

impl PropertyAccess for Vertex {
    fn new() -> Self {
        Vertex::default()
    }

    fn set_property(&mut self, key: &str, property: Property) {
        let k = match key {
            "x" => 0,
            "y" => 1,
            "z" => 2,
            _ => return,
        };
        let v = match property {
            Property::Char(v) => f64::from(v),
            Property::UChar(v) => f64::from(v),
            Property::Short(v) => f64::from(v),
            Property::UShort(v) => f64::from(v),
            Property::Int(v) => f64::from(v),
            Property::UInt(v) => f64::from(v),
            Property::Float(v) => f64::from(v),
            Property::Double(v) => v,
            _ => return,
        };
        self.0[k] = v;
        self.1 |= 1 << k;
    }
}

/// Reads the vertices of a PLY file (z = 0 when the file has no `z`).
pub fn read_ply(bytes: &[u8], name: &str) -> Result<Vec<[f64; 3]>> {
    let inner = || -> Result<Vec<[f64; 3]>> {
        let bad = |m: String| Error::format("PLY", m);
        let mut reader = BufReader::new(bytes);
        let parser = Parser::<Vertex>::new();
        let header = parser
            .read_header(&mut reader)
            .map_err(|e| bad(format!("bad header: {e}")))?;
        let Some(def) = header.elements.get("vertex") else {
            return Err(bad("no `vertex` element".into()));
        };
        for axis in ["x", "y"] {
            match def.properties.get(axis).map(|p| &p.data_type) {
                Some(PropertyType::Scalar(_)) => {}
                _ => return Err(bad(format!("the vertex element has no scalar `{axis}`"))),
            }
        }
        // Elements are stored in header order; read (and drop) the ones before `vertex`.
        for (key, element) in &header.elements {
            let got = parser
                .read_payload_for_element(&mut reader, element, &header)
                .map_err(|e| bad(format!("element `{key}`: {e}")))?;
            if key == "vertex" {
                return got
                    .into_iter()
                    .enumerate()
                    .map(|(k, v)| {
                        if v.0.iter().all(|c| c.is_finite()) {
                            Ok(v.0)
                        } else {
                            Err(bad(format!("vertex {k} has a non-finite coordinate")))
                        }
                    })
                    .collect();
            }
        }
        Err(bad("no `vertex` element".into()))
    };
    inner().map_err(|e| e.in_file(name))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use ply_rs_bw::ply::{
        Addable, DefaultElement, ElementDef, Encoding, Ply, PropertyDef, ScalarType,
    };
    use ply_rs_bw::writer::Writer;

    /// A PLY file of `points` (double x, y, z; one face element after the vertices).
    pub(crate) fn make_ply(points: &[[f64; 3]], encoding: Encoding) -> Vec<u8> {
        let mut ply = Ply::<DefaultElement>::new();
        ply.header.encoding = encoding;
        let mut vertex = ElementDef::new("vertex".into());
        for axis in ["x", "y", "z"] {
            vertex.properties.add(PropertyDef::new(
                axis.into(),
                PropertyType::Scalar(ScalarType::Double),
            ));
        }
        vertex.properties.add(PropertyDef::new(
            "red".into(),
            PropertyType::Scalar(ScalarType::UChar),
        ));
        ply.header.elements.add(vertex);
        let mut face = ElementDef::new("face".into());
        face.properties.add(PropertyDef::new(
            "vertex_indices".into(),
            PropertyType::List(ScalarType::UChar, ScalarType::Int),
        ));
        ply.header.elements.add(face);
        let verts = points
            .iter()
            .map(|p| {
                let mut e = DefaultElement::new();
                e.insert("x".into(), Property::Double(p[0]));
                e.insert("y".into(), Property::Double(p[1]));
                e.insert("z".into(), Property::Double(p[2]));
                e.insert("red".into(), Property::UChar(7));
                e
            })
            .collect();
        ply.payload.insert("vertex".into(), verts);
        let mut f = DefaultElement::new();
        f.insert("vertex_indices".into(), Property::ListInt(vec![0, 1, 2]));
        ply.payload.insert("face".into(), vec![f]);
        let mut buf = Vec::new();
        Writer::new().write_ply(&mut buf, &mut ply).unwrap();
        buf
    }

    fn sample() -> Vec<[f64; 3]> {
        (0..50)
            .map(|k| {
                let t = k as f64 * 0.1;
                [t.cos() * 1e3 + 0.1, t.sin(), -t / 3.0]
            })
            .collect()
    }

    #[test]
    fn reads_ascii_little_and_big_endian() {
        for enc in [
            Encoding::Ascii,
            Encoding::BinaryLittleEndian,
            Encoding::BinaryBigEndian,
        ] {
            let got = read_ply(&make_ply(&sample(), enc), "c.ply").unwrap();
            assert_eq!(got.len(), 50);
            for (a, b) in got.iter().zip(sample()) {
                for k in 0..3 {
                    assert!(
                        (a[k] - b[k]).abs() <= 1e-12 * b[k].abs().max(1.0),
                        "{enc:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn truncated_and_garbage_files_are_errors_naming_the_file() {
        for enc in [
            Encoding::Ascii,
            Encoding::BinaryLittleEndian,
            Encoding::BinaryBigEndian,
        ] {
            let full = make_ply(&sample(), enc);
            for cut in [0, 3, 20, full.len() / 2, full.len() - 30] {
                let e = read_ply(&full[..cut], "c.ply").unwrap_err().to_string();
                assert!(e.starts_with("c.ply: PLY: "), "{e}");
            }
        }
        let e = read_ply(
            b"ply\nformat ascii 1.0\nelement face 1\nproperty uchar a\nend_header\n1\n",
            "f.ply",
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("no `vertex` element"), "{e}");
        let b = make_ply(&sample(), Encoding::BinaryLittleEndian);
        crate::test_util::corrupt_and_read(b, 99, 200, 10, |b| {
            let _ = read_ply(b, "g.ply");
        });
    }
}

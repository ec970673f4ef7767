//! LAS and LAZ point clouds (with `las` and its `laz` feature): LAS 1.0–1.4, every point
//! format; coordinates are read with the header's scale and offset applied.

use crate::error::{Error, Result};
use las::Reader;
use std::io::Cursor;

/// Points read per chunk: bounds the memory a header claiming a huge count can make us
/// allocate before the data runs out.
const CHUNK_POINTS: u64 = 1 << 16;

/// Most LAZ points a byte of the file may hold (an upper bound for the header check).
const LAZ_POINTS_PER_BYTE: u64 = 64;

/// Reads the points of a LAS or LAZ file.
pub fn read_las(bytes: &[u8], name: &str) -> Result<Vec<[f64; 3]>> {
    let inner = || -> Result<Vec<[f64; 3]>> {
        let bad = |m: String| Error::format("LAS", m);
        let mut reader = Reader::new(Cursor::new(bytes.to_vec()))
            .map_err(|e| bad(format!("bad header: {e}")))?;
        let total = reader.header().number_of_points();
        // Every point takes at least a byte of the file (a record of `len` bytes uncompressed;
        // LAZ compresses, so allow a generous factor): a header claiming more, or records of
        // zero bytes, would otherwise make the reader produce points without consuming any
        // (found by the `readers` fuzz target: 386 bytes grew to 4 GB of points).
        let format = reader.header().point_format();
        let record = u64::from(format.len());
        if record == 0 {
            return Err(bad("point records of zero bytes".into()));
        }
        let most = if format.is_compressed {
            (bytes.len() as u64).saturating_mul(LAZ_POINTS_PER_BYTE)
        } else {
            bytes.len() as u64 / record
        };
        if total > most {
            return Err(bad(format!(
                "the header claims {total} points but a file of {} bytes holds at most {most}",
                bytes.len()
            )));
        }
        let mut out = Vec::new();
        let mut chunk = reader
            .read_points(0)
            .map_err(|e| bad(format!("reading points: {e}")))?;
        loop {
            let n = reader
                .fill_points(CHUNK_POINTS, &mut chunk)
                .map_err(|e| bad(format!("reading point {} of {total}: {e}", out.len() + 1)))?;
            if n == 0 {
                break;
            }
            if out.len() as u64 + n > most {
                return Err(bad(format!(
                    "more than {most} points in a file of {} bytes",
                    bytes.len()
                )));
            }
            for p in chunk.points() {
                let p = p.map_err(|e| bad(format!("point {}: {e}", out.len())))?;
                if !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()) {
                    return Err(bad(format!("point {} is not finite", out.len())));
                }
                out.push([p.x, p.y, p.z]);
            }
        }
        Ok(out)
    };
    inner().map_err(|e| e.in_file(name))
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use las::point::Format;
    use las::{Builder, Point, Transform, Vector, Writer};

    /// A LAS file (version `major.minor`, point format `format`, compressed as LAZ when
    /// `laz`) holding `points` at 0.001 resolution.
    pub(crate) fn make_las(
        points: &[[f64; 3]],
        version: (u8, u8),
        format: u8,
        laz: bool,
    ) -> Vec<u8> {
        let mut b = Builder::from(version);
        let f = Format::new(format).unwrap();
        b.point_format = f;
        b.point_format.is_compressed = laz;
        let t = Transform {
            scale: 0.001,
            offset: 0.0,
        };
        b.transforms = Vector { x: t, y: t, z: t };
        let mut w = Writer::new(Cursor::new(Vec::new()), b.into_header().unwrap()).unwrap();
        for p in points {
            w.write_point(Point {
                x: p[0],
                y: p[1],
                z: p[2],
                gps_time: f.has_gps_time.then_some(0.0),
                color: f.has_color.then(las::Color::default),
                ..Point::default()
            })
            .unwrap();
        }
        w.into_inner().unwrap().into_inner()
    }

    fn sample() -> Vec<[f64; 3]> {
        (0..300)
            .map(|k| {
                let t = k as f64 * 0.05;
                [
                    (t.cos() * 1000.0).round() / 1000.0,
                    (t.sin() * 500.0).round() / 1000.0,
                    (k / 10) as f64,
                ]
            })
            .collect()
    }

    #[test]
    fn reads_las_12_14_and_laz() {
        for (version, format, laz) in [
            ((1, 2), 0, false),
            ((1, 4), 6, false),
            ((1, 2), 3, true),
            ((1, 4), 6, true),
        ] {
            let got = read_las(&make_las(&sample(), version, format, laz), "c.las").unwrap();
            assert_eq!(got.len(), 300);
            for (a, b) in got.iter().zip(sample()) {
                for k in 0..3 {
                    assert!((a[k] - b[k]).abs() < 1e-9, "{version:?} {format} {laz}");
                }
            }
        }
    }

    #[test]
    fn a_header_claiming_more_points_than_the_file_holds_is_refused() {
        // Regression, found by the `readers` fuzz target on 2026-12-15 (artifact oom-d6a313…,
        // kept in tests/data/fuzz): 386 bytes made the reader produce 4 GB of points.
        let data = include_bytes!("../../tests/data/fuzz/las-huge-count.bin");
        let e = read_las(&data[1..], "huge.las").unwrap_err();
        assert!(e.to_string().contains("huge.las"), "{e}");
    }

    #[test]
    fn truncated_and_garbage_files_are_errors_naming_the_file() {
        for laz in [false, true] {
            let full = make_las(&sample(), (1, 2), 0, laz);
            for cut in [0, 10, 200, full.len() / 2, full.len() - 5] {
                let e = read_las(&full[..cut], "c.laz").unwrap_err().to_string();
                assert!(e.starts_with("c.laz: LAS: "), "cut {cut}: {e}");
            }
        }
        assert!(read_las(b"LASF garbage garbage", "g.las").is_err());
    }

    #[test]
    fn corrupted_bytes_never_panic() {
        for laz in [false, true] {
            let b = make_las(&sample(), (1, 4), 6, laz);
            crate::test_util::corrupt_and_read(b, 7, 400, 8, |b| {
                let _ = read_las(b, "m.laz");
            });
        }
    }
}

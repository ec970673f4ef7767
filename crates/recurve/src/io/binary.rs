//! Binary point arrays: raw little-endian `f64` pairs (`.bin`, `.f64`) and NumPy `.npy`
//! arrays of shape `(N, 2)` or `(N, 3)`, `float32` or `float64`, either byte order, C order
//! (read with `npyz`).

use crate::error::{Error, Result};

/// Size of one raw record: two little-endian `f64`.
const PAIR_BYTES: usize = 16;

fn finite(v: [f64; 3], index: usize, format: &'static str) -> Result<[f64; 3]> {
    if v.iter().all(|c| c.is_finite()) {
        Ok(v)
    } else {
        Err(Error::format(
            format,
            format!("point {index} has a non-finite coordinate"),
        ))
    }
}

/// Reads raw little-endian `f64` pairs `x0 y0 x1 y1 ...`. A length that is not a multiple of
/// 16 bytes, or a NaN/infinite value, is an error naming the file and the byte offset.
pub fn read_f64_pairs(bytes: &[u8], name: &str) -> Result<Vec<[f64; 3]>> {
    let inner = || -> Result<Vec<[f64; 3]>> {
        if bytes.len() % PAIR_BYTES != 0 {
            return Err(Error::format(
                "f64 pairs",
                format!(
                    "{} bytes is not a whole number of 16-byte (x, y) records; the last record \
                     starts at byte offset {}",
                    bytes.len(),
                    bytes.len() / PAIR_BYTES * PAIR_BYTES
                ),
            ));
        }
        bytes
            .chunks_exact(PAIR_BYTES)
            .enumerate()
            .map(|(k, r)| {
                let x = f64::from_le_bytes(r[..8].try_into().expect("8-byte half of a record"));
                let y = f64::from_le_bytes(r[8..].try_into().expect("8-byte half of a record"));
                finite([x, y, 0.0], k, "f64 pairs").map_err(|_| {
                    Error::format(
                        "f64 pairs",
                        format!("record {k} (byte offset {}) is not finite", k * PAIR_BYTES),
                    )
                })
            })
            .collect()
    };
    inner().map_err(|e| e.in_file(name))
}

/// Writes points as raw little-endian `f64` pairs (the inverse of [`read_f64_pairs`]).
pub fn write_f64_pairs(points: &[[f64; 2]]) -> Vec<u8> {
    points
        .iter()
        .flat_map(|p| p[0].to_le_bytes().into_iter().chain(p[1].to_le_bytes()))
        .collect()
}

/// Rejects `.npy` headers that are not the flat dict numpy writes (`{'descr': '<f8',
/// 'fortran_order': False, 'shape': (N, 2), }`): at most one `{…}` and one `(…)`, no other
/// brackets. Found by the `readers` fuzz target (2026-12-15): npyz's literal parser
/// backtracks exponentially on nested brackets, and a 329-byte header with a run of `{` took
/// over 10 s.
fn check_npy_header(bytes: &[u8]) -> std::result::Result<(), String> {
    // Magic (6), version (2), header length: 2 bytes in version 1, 4 in versions 2 and 3.
    let (len, start) = match bytes.get(6) {
        Some(1) if bytes.len() >= 10 => {
            (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10usize)
        }
        Some(2 | 3) if bytes.len() >= 12 => (
            u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
            12,
        ),
        _ => return Ok(()), // not a header npyz accepts anyway; it reports the error
    };
    let header = &bytes[start..bytes.len().min(start.saturating_add(len))];
    let count = |c: u8| header.iter().filter(|&&b| b == c).count();
    if count(b'{') > 1 || count(b'(') > 1 || count(b'[') > 0 || header.len() > 4096 {
        return Err("bad header: not the dict numpy writes (nested or oversized)".into());
    }
    Ok(())
}

/// Reads a NumPy `.npy` array of shape `(N, 2)` or `(N, 3)` (x, y[, z]), `float32` or
/// `float64`, C order.
pub fn read_npy(bytes: &[u8], name: &str) -> Result<Vec<[f64; 3]>> {
    let inner = || -> Result<Vec<[f64; 3]>> {
        let bad = |m: String| Error::format("npy", m);
        check_npy_header(bytes).map_err(bad)?;
        let file = npyz::NpyFile::new(bytes).map_err(|e| bad(format!("bad header: {e}")))?;
        let shape = file.shape().to_vec();
        let (n, width) = match shape[..] {
            [n, w @ (2 | 3)] => (n, w as usize),
            _ => {
                return Err(bad(format!(
                    "shape {shape:?} is not (N, 2) or (N, 3) (x, y[, z] per row)"
                )))
            }
        };
        if file.order() != npyz::Order::C {
            return Err(bad("Fortran-order arrays are not supported; save with \
                 numpy.ascontiguousarray"
                .into()));
        }
        let item = match file.dtype() {
            npyz::DType::Plain(t) if t.type_char() == npyz::TypeChar::Float => t.size_field(),
            d => {
                return Err(bad(format!(
                    "dtype {} is not float32 or float64",
                    d.descr()
                )))
            }
        };
        // Refuse a header that promises more data than the file holds before allocating.
        let needed = n
            .checked_mul(width as u64)
            .and_then(|v| v.checked_mul(item));
        if needed.is_none_or(|v| v > bytes.len() as u64) {
            return Err(bad(format!(
                "header promises {n} x {width} values of {item} bytes but the file has {} bytes",
                bytes.len()
            )));
        }
        let values: Vec<f64> = match item {
            4 => file
                .into_vec::<f32>()
                .map_err(|e| bad(format!("truncated data: {e}")))?
                .into_iter()
                .map(f64::from)
                .collect(),
            8 => file
                .into_vec::<f64>()
                .map_err(|e| bad(format!("truncated data: {e}")))?,
            s => return Err(bad(format!("{s}-byte floats are not supported"))),
        };
        values
            .chunks_exact(width)
            .enumerate()
            .map(|(k, r)| finite([r[0], r[1], r.get(2).copied().unwrap_or(0.0)], k, "npy"))
            .collect()
    };
    inner().map_err(|e| e.in_file(name))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nested_npy_header_is_refused_quickly() {
        // Regression, found by the `readers` fuzz target on 2026-12-15 (artifact
        // timeout-da1cb608…, kept in tests/data/fuzz): a 329-byte header whose shape is a run
        // of `{` made npyz's literal parser backtrack for over 10 s.
        let data = include_bytes!("../../tests/data/fuzz/npy-nested-header.bin");
        // The first byte selected the format in the fuzz target; the rest is the file.
        let e = read_npy(&data[1..], "nested.npy").unwrap_err();
        assert!(e.to_string().contains("nested.npy"), "{e}");
        assert!(e.to_string().contains("header"), "{e}");
    }

    fn npy(descr: &str, shape: &str, data: &[u8]) -> Vec<u8> {
        let mut header =
            format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}");
        while (10 + header.len() + 1) % 64 != 0 {
            header.push(' ');
        }
        header.push('\n');
        let mut out = b"\x93NUMPY\x01\x00".to_vec();
        out.extend_from_slice(&(header.len() as u16).to_le_bytes());
        out.extend_from_slice(header.as_bytes());
        out.extend_from_slice(data);
        out
    }

    #[test]
    fn f64_pairs_round_trip_and_errors() {
        let b = write_f64_pairs(&[[1.5, -2.0], [3.0, 1e300]]);
        let p = read_f64_pairs(&b, "a.bin").unwrap();
        assert_eq!(p, vec![[1.5, -2.0, 0.0], [3.0, 1e300, 0.0]]);
        let e = read_f64_pairs(&b[..20], "a.bin").unwrap_err().to_string();
        assert!(e.starts_with("a.bin: ") && e.contains("offset 16"), "{e}");
        let nan = write_f64_pairs(&[[0.0, 0.0], [f64::NAN, 1.0]]);
        let e = read_f64_pairs(&nan, "a.bin").unwrap_err().to_string();
        assert!(e.contains("record 1 (byte offset 16)"), "{e}");
    }

    #[test]
    fn npy_float32_float64_both_byte_orders() {
        let le: Vec<u8> = [1.0f64, 2.0, 3.0, 4.0]
            .iter()
            .flat_map(|v| v.to_le_bytes())
            .collect();
        let p = read_npy(&npy("<f8", "(2, 2)", &le), "a.npy").unwrap();
        assert_eq!(p, vec![[1.0, 2.0, 0.0], [3.0, 4.0, 0.0]]);
        let be: Vec<u8> = [1.0f32, 2.0, 3.0]
            .iter()
            .flat_map(|v| v.to_be_bytes())
            .collect();
        let p = read_npy(&npy(">f4", "(1, 3)", &be), "a.npy").unwrap();
        assert_eq!(p, vec![[1.0, 2.0, 3.0]]);
    }

    #[test]
    fn npy_rejects_bad_shape_dtype_and_truncation() {
        let d = [0u8; 32];
        for (descr, shape, data, want) in [
            ("<f8", "(4,)", &d[..], "shape"),
            ("<i4", "(2, 2)", &d[..16], "dtype"),
            ("<f8", "(1000000000, 2)", &d[..], "promises"),
            ("<f8", "(3, 2)", &d[..], "truncated"),
        ] {
            let e = read_npy(&npy(descr, shape, data), "x.npy")
                .unwrap_err()
                .to_string();
            assert!(e.starts_with("x.npy: npy: ") && e.contains(want), "{e}");
        }
        for cut in [0, 5, 12, 40] {
            let full = npy("<f8", "(2, 2)", &d);
            assert!(read_npy(&full[..cut.min(full.len())], "x.npy").is_err());
        }
    }
}

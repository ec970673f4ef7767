//! The plain-text point format: one point per line, `x` and `y` separated by spaces, tabs or
//! one comma; further columns are ignored; blank lines and lines starting with `#` are skipped.

use crate::error::{Error, Result};
use crate::geom::Point;

/// Parses point text. A malformed line is an [`Error::Parse`] naming its 1-based line number;
/// a NaN or infinite coordinate is an error too (it names the line).
pub fn parse_points(text: &str) -> Result<Vec<Point>> {
    let mut pts = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let s = line.trim();
        if s.is_empty() || s.starts_with('#') {
            continue;
        }
        let err = |message: String| Error::Parse {
            line: k + 1,
            message,
        };
        let mut fields = s
            .split(|c: char| c == ',' || c == ';' || c.is_whitespace())
            .filter(|f| !f.is_empty());
        let mut coord = |name: &str| -> Result<f64> {
            let f = fields
                .next()
                .ok_or_else(|| err(format!("missing {name} coordinate in {:?}", clip(s))))?;
            let v: f64 = f
                .parse()
                .map_err(|_| err(format!("cannot parse {name} = {:?} as a number", clip(f))))?;
            if !v.is_finite() {
                return Err(err(format!("{name} = {f} is not finite")));
            }
            Ok(v)
        };
        let x = coord("x")?;
        let y = coord("y")?;
        pts.push(Point::new(x, y));
    }
    Ok(pts)
}

fn clip(s: &str) -> String {
    s.chars().take(40).collect()
}

/// Parses point bytes: like [`parse_points`], but a non-UTF-8 input is an error naming the
/// first line that is not valid UTF-8.
pub fn parse_points_bytes(bytes: &[u8]) -> Result<Vec<Point>> {
    match std::str::from_utf8(bytes) {
        Ok(s) => parse_points(s),
        Err(e) => {
            let line = bytes[..e.valid_up_to()]
                .iter()
                .filter(|&&b| b == b'\n')
                .count()
                + 1;
            Err(Error::Parse {
                line,
                message: "not UTF-8 text (is this a binary file?)".into(),
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accepts_separators_comments_and_extra_columns() {
        let p = parse_points("# header\n1 2\n\n3\t4 9\n5,6\n 7 , 8 \n").unwrap();
        assert_eq!(p.len(), 4);
        assert_eq!(p[3], Point::new(7.0, 8.0));
    }

    #[test]
    fn names_the_bad_line() {
        let e = parse_points("1 2\n3 x\n").unwrap_err();
        assert!(matches!(e, Error::Parse { line: 2, .. }), "{e}");
        let e = parse_points("1 2\n3\n").unwrap_err();
        assert!(matches!(e, Error::Parse { line: 2, .. }));
        let e = parse_points("nan 2\n").unwrap_err();
        assert!(matches!(e, Error::Parse { line: 1, .. }));
        let e = parse_points_bytes(b"1 2\n\xff\xfe\n").unwrap_err();
        assert!(matches!(e, Error::Parse { line: 2, .. }));
    }
}

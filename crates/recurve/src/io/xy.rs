//! The plain-text point format: one point per line, `x` and `y` separated by spaces, tabs or
//! one comma; further columns are ignored; blank lines and lines starting with `#` are skipped.

use crate::error::{Error, Result};
use crate::geom::Point;

/// Parses point text. A malformed line is an [`Error::Parse`] naming its 1-based line number;
/// a NaN or infinite coordinate is an error too (it names the line). No limit on the count:
/// see [`parse_points_limited`].
pub fn parse_points(text: &str) -> Result<Vec<Point>> {
    parse_lines(text.lines().map(Ok), usize::MAX)
}

/// Like [`parse_points`], but more than `max_points` points are refused with
/// [`Error::TooManyPoints`] as soon as the count passes the limit.
pub fn parse_points_limited(text: &str, max_points: usize) -> Result<Vec<Point>> {
    parse_lines(text.lines().map(Ok), max_points)
}

/// Reads point text from `reader` line by line, so that memory holds the points and one line,
/// never the whole file. Errors as [`parse_points`]; a line that is not UTF-8 is an
/// [`Error::Parse`] naming it; more than `max_points` points are refused with
/// [`Error::TooManyPoints`] when the count passes the limit, before the rest is read. A read
/// failure is an [`Error::Parse`] naming the line it happened on.
pub fn read_points(reader: impl std::io::BufRead, max_points: usize) -> Result<Vec<Point>> {
    let mut reader = reader;
    let mut buf = Vec::new();
    let mut line = 0usize;
    let lines = std::iter::from_fn(move || {
        buf.clear();
        line += 1;
        match reader.read_until(b'\n', &mut buf) {
            Ok(0) => None,
            Ok(_) => Some(match std::str::from_utf8(&buf) {
                Ok(s) => Ok(s.trim_end_matches(['\n', '\r']).to_owned()),
                Err(_) => Err(not_utf8(line)),
            }),
            Err(e) => Some(Err(Error::Parse {
                line,
                message: format!("read failed: {e}"),
            })),
        }
    });
    parse_lines(lines, max_points)
}

/// The line loop shared by the readers: `lines` yields each line (or the error reading it).
fn parse_lines<S: AsRef<str>>(
    lines: impl Iterator<Item = Result<S>>,
    max_points: usize,
) -> Result<Vec<Point>> {
    let mut pts = Vec::new();
    for (k, line) in lines.enumerate() {
        let line = line?;
        let Some(p) = parse_line(line.as_ref(), k + 1)? else {
            continue;
        };
        if pts.len() == max_points {
            return Err(Error::TooManyPoints {
                found: max_points.saturating_add(1),
                limit: max_points,
            });
        }
        pts.push(p);
    }
    Ok(pts)
}

/// One line: `None` for a blank or comment line.
fn parse_line(line: &str, number: usize) -> Result<Option<Point>> {
    let s = line.trim();
    if s.is_empty() || s.starts_with('#') {
        return Ok(None);
    }
    let err = |message: String| Error::Parse {
        line: number,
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
            return Err(err(format!("{name} = {} is not finite", clip(f))));
        }
        Ok(v)
    };
    let x = coord("x")?;
    let y = coord("y")?;
    Ok(Some(Point::new(x, y)))
}

fn clip(s: &str) -> String {
    s.chars().take(40).collect()
}

fn not_utf8(line: usize) -> Error {
    Error::Parse {
        line,
        message: "not UTF-8 text (is this a binary file?)".into(),
    }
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
            Err(not_utf8(line))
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
        let e = read_points(&b"1 2\n\n\xff\xfe\n"[..], usize::MAX).unwrap_err();
        assert!(matches!(e, Error::Parse { line: 3, .. }), "{e}");
        let e = read_points(&b"1 2\r\n3 4 # x\r\n5 y\r\n"[..], usize::MAX).unwrap_err();
        assert!(matches!(e, Error::Parse { line: 3, .. }), "{e}");
    }

    #[test]
    fn the_streaming_reader_agrees_with_the_text_parser() {
        let text = "# h\r\n1 2\r\n\n3,4\n5\t6 7\n-1e300 1e-300";
        let a = parse_points(text).unwrap();
        assert_eq!(a.len(), 4);
        assert_eq!(read_points(text.as_bytes(), usize::MAX).unwrap(), a);
    }

    #[test]
    fn refuses_more_points_than_the_limit() {
        let text = "0 0\n# c\n1 1\n2 2\n";
        assert_eq!(parse_points_limited(text, 3).unwrap().len(), 3);
        let e = parse_points_limited(text, 2).unwrap_err();
        assert!(
            matches!(e, Error::TooManyPoints { found: 3, limit: 2 }),
            "{e}"
        );
        let e = read_points(text.as_bytes(), 2).unwrap_err();
        assert!(
            matches!(e, Error::TooManyPoints { found: 3, limit: 2 }),
            "{e}"
        );
    }
}

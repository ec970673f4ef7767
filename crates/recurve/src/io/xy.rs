//! Delimited text: XY, XYZ, CSV. One point per line, fields separated by any mix of spaces,
//! tabs, commas and semicolons (runs of separators count as one); blank lines and lines
//! starting with `#` are skipped and counted; a first line whose selected fields are not
//! numbers (`x,y,z`, `X Y`) is a header, skipped and reported; further columns are ignored
//! unless selected with [`TextOptions::columns`].
//!
//! The parser works on bytes without allocating per line: `memchr` finds line ends and
//! `fast-float2` parses each number in place (issue 5 asks for at least 20 million numbers per
//! second; `recurve bench parse` measures it).

use crate::error::{Error, Result};
use crate::geom::Point;

/// Which columns of a text file hold the coordinates.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub struct TextOptions {
    /// Zero-based column indices of x, y (and z, for 3D readers), in that order.
    /// Default: `[0, 1]` (`[0, 1, 2]` when a third coordinate is wanted).
    pub columns: Vec<usize>,
    /// More rows than this are refused with [`Error::TooManyPoints`] as soon as the count
    /// passes it (default: no limit).
    pub max_rows: usize,
}

impl TextOptions {
    /// The first two columns are x and y.
    pub const DEFAULT_COLUMNS_2D: [usize; 2] = [0, 1];
    /// The first three columns are x, y and z.
    pub const DEFAULT_COLUMNS_3D: [usize; 3] = [0, 1, 2];

    /// Options selecting the given columns.
    pub fn with_columns(columns: &[usize]) -> Self {
        TextOptions {
            columns: columns.to_vec(),
            max_rows: usize::MAX,
        }
    }
}

impl Default for TextOptions {
    fn default() -> Self {
        TextOptions::with_columns(&Self::DEFAULT_COLUMNS_2D)
    }
}

/// Numbers read from a text file: `rows` records of `width` values each, row-major.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Table {
    /// The selected columns' values, `width` per row.
    pub values: Vec<f64>,
    /// Values per row (the number of selected columns).
    pub width: usize,
    /// Blank and comment lines skipped.
    pub skipped_lines: usize,
    /// The header line, when the first line was one (it is skipped).
    pub header: Option<String>,
}

impl Table {
    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.values.len().checked_div(self.width).unwrap_or(0)
    }

    /// The rows as planar points (the first two selected columns), converted in parallel
    /// on large tables (the same points in the same order).
    pub fn points(&self) -> Vec<Point> {
        use rayon::prelude::*;
        if self.width < 2 {
            return Vec::new();
        }
        self.values
            .par_chunks_exact(self.width)
            .with_min_len(PAR_CONVERT_MIN_ROWS)
            .map(|r| Point::new(r[0], r[1]))
            .collect()
    }

    /// The rows as 3D points (`z = 0` when only two columns were selected).
    pub fn points3(&self) -> Vec<[f64; 3]> {
        self.values
            .chunks_exact(self.width.max(1))
            .filter(|r| r.len() >= 2)
            .map(|r| [r[0], r[1], r.get(2).copied().unwrap_or(0.0)])
            .collect()
    }
}

fn is_separator(b: u8) -> bool {
    matches!(b, b' ' | b'\t' | b',' | b';' | b'\r')
}

/// End of the field starting at `pos`.
fn field_end(line: &[u8], pos: usize) -> usize {
    line[pos..]
        .iter()
        .position(|&b| is_separator(b))
        .map_or(line.len(), |k| pos + k)
}

fn clip(s: &[u8]) -> String {
    String::from_utf8_lossy(s).chars().take(40).collect()
}

/// One line's outcome.
enum Line {
    Skipped,
    Row,
    /// No selected field is a number: a header if it is the first line.
    NotNumeric(String),
}

/// Parses delimited text into the selected columns. Errors are [`Error::Parse`] with the
/// 1-based line number: a missing column, a field that is not a number, a NaN or infinity.
pub fn parse_table(bytes: &[u8], opts: &TextOptions) -> Result<Table> {
    if bytes.len() >= PAR_PARSE_MIN_BYTES && rayon::current_num_threads() > 1 {
        if let Some(t) = parse_table_parallel(bytes, opts)? {
            return Ok(t);
        }
    }
    let mut parser = TableParser::new(opts, opts.max_rows, bytes.len() / 16)?;
    parser.feed(bytes)?;
    Ok(parser.table)
}

/// Inputs from this size on are parsed in parallel chunks by [`parse_table`].
const PAR_PARSE_MIN_BYTES: usize = 1 << 20;

/// [`parse_table`] on chunks of whole lines in parallel, the rows concatenated in order: each
/// line is parsed by the same code, so the table is the same. Only the plain case is handled
/// here: `None` (and then the caller parses sequentially, which gives the exact result or
/// error, with its line number) when a chunk fails (the first one) or holds a non-numeric line
/// (a later one: it might be the header), or when there are more rows than allowed.
fn parse_table_parallel(bytes: &[u8], opts: &TextOptions) -> Result<Option<Table>> {
    use rayon::prelude::*;
    let parts = 4 * rayon::current_num_threads();
    let target = bytes.len().div_ceil(parts).max(1);
    let mut chunks = Vec::with_capacity(parts);
    let mut start = 0;
    while start < bytes.len() {
        let want = (start + target).min(bytes.len());
        let end = memchr::memchr(b'\n', &bytes[want..]).map_or(bytes.len(), |k| want + k + 1);
        chunks.push(&bytes[start..end]);
        start = end;
    }
    let parsed: Vec<Option<Table>> = chunks
        .par_iter()
        .enumerate()
        .map(|(k, chunk)| -> Result<Option<Table>> {
            let mut parser = TableParser::new(opts, usize::MAX, chunk.len() / 16)?;
            // After the first chunk a non-numeric line is an error here, never a header.
            parser.seen_data = k > 0;
            Ok(parser.feed(chunk).ok().map(|()| parser.table))
        })
        .collect::<Result<_>>()?;
    let mut tables = Vec::with_capacity(parsed.len());
    for t in parsed {
        match t {
            Some(t) => tables.push(t),
            None => return Ok(None),
        }
    }
    let Some(first) = tables.first_mut() else {
        return Ok(None);
    };
    let (width, header) = (first.width, first.header.take());
    let values: usize = tables.iter().map(|t| t.values.len()).sum();
    if values / width.max(1) > opts.max_rows {
        return Ok(None);
    }
    let mut out = Table {
        // Zeroed pages from the allocator: they are touched first by the parallel copy.
        values: vec![0.0; values],
        width,
        skipped_lines: tables.iter().map(|t| t.skipped_lines).sum(),
        header,
    };
    // The parts are copied in parallel, each into its own slice of the output.
    let mut rest = out.values.as_mut_slice();
    let mut targets = Vec::with_capacity(tables.len());
    for t in &tables {
        let (head, tail) = rest.split_at_mut(t.values.len());
        targets.push((head, &t.values));
        rest = tail;
    }
    targets
        .into_par_iter()
        .for_each(|(dst, src)| dst.copy_from_slice(src));
    Ok(Some(out))
}

/// [`Table::points`] converts at least this many rows per task.
const PAR_CONVERT_MIN_ROWS: usize = 1 << 16;

/// The incremental parser behind [`parse_table`] and [`read_points`]: fed whole lines, in
/// order, any number at a time.
struct TableParser {
    table: Table,
    /// `slot[c]` = position of column `c` in the output row.
    slot: Vec<usize>,
    max_col: usize,
    row: Vec<f64>,
    line_no: usize,
    seen_data: bool,
    max_rows: usize,
}

impl TableParser {
    fn new(opts: &TextOptions, max_rows: usize, capacity: usize) -> Result<Self> {
        let width = opts.columns.len();
        if width == 0 {
            return Err(Error::InvalidParam {
                name: "columns",
                message: "select at least one column".into(),
            });
        }
        let max_col = opts.columns.iter().copied().max().unwrap_or(0);
        let mut slot = vec![usize::MAX; max_col + 1];
        for (k, &c) in opts.columns.iter().enumerate() {
            if slot[c] != usize::MAX {
                return Err(Error::InvalidParam {
                    name: "columns",
                    message: format!("column {c} selected twice"),
                });
            }
            slot[c] = k;
        }
        Ok(TableParser {
            table: Table {
                values: Vec::with_capacity(capacity),
                width,
                ..Table::default()
            },
            slot,
            max_col,
            row: vec![0.0; width],
            line_no: 0,
            seen_data: false,
            max_rows,
        })
    }

    /// Parses `bytes`, whole lines (the last one may lack its newline only at the end of the
    /// input).
    fn feed(&mut self, bytes: &[u8]) -> Result<()> {
        let mut start = 0;
        while start < bytes.len() {
            let end = memchr::memchr(b'\n', &bytes[start..]).map_or(bytes.len(), |k| start + k);
            let line = &bytes[start..end];
            start = end + 1;
            self.line_no += 1;
            match parse_line(line, self.line_no, &self.slot, self.max_col, &mut self.row)? {
                Line::Skipped => self.table.skipped_lines += 1,
                Line::Row => {
                    if self.table.rows() == self.max_rows {
                        return Err(Error::TooManyPoints {
                            found: self.max_rows.saturating_add(1),
                            limit: self.max_rows,
                        });
                    }
                    self.seen_data = true;
                    self.table.values.extend_from_slice(&self.row);
                }
                Line::NotNumeric(text)
                    if !self.seen_data && self.table.header.is_none() && is_text(line) =>
                {
                    self.seen_data = true;
                    self.table.header = Some(text);
                }
                Line::NotNumeric(_) => {
                    // Re-parse to produce the precise error for this line.
                    return Err(not_a_number(line, self.line_no, &self.slot, self.max_col));
                }
            }
        }
        Ok(())
    }
}

/// A header must be text: UTF-8 without control characters (a binary file's first bytes are
/// not a header).
fn is_text(line: &[u8]) -> bool {
    std::str::from_utf8(line).is_ok() && !line.iter().any(|&b| b < 0x20 && b != b'\t' && b != b'\r')
}

/// Reads point text (x and y in the first two columns, as [`parse_points`]) from `reader` in
/// blocks, so that memory holds the points and one block, never the whole input; more than
/// `max_points` points are refused with [`Error::TooManyPoints`] as soon as the count passes
/// the limit, before the rest is read. A read failure is an [`Error::Parse`] naming the line
/// it happened on.
pub fn read_points(mut reader: impl std::io::Read, max_points: usize) -> Result<Vec<Point>> {
    const BLOCK: usize = 1 << 20;
    let mut parser = TableParser::new(&TextOptions::default(), max_points, 0)?;
    let mut buf: Vec<u8> = Vec::with_capacity(BLOCK);
    let mut chunk = vec![0u8; BLOCK];
    loop {
        let n = reader.read(&mut chunk).map_err(|e| Error::Parse {
            line: parser.line_no + 1,
            message: format!("read failed: {e}"),
        })?;
        if n == 0 {
            parser.feed(&buf)?;
            break;
        }
        buf.extend_from_slice(&chunk[..n]);
        // Feed the complete lines; keep the partial last one for the next block.
        // (Including the last newline: without it, an empty line just before it would be lost
        // and later line numbers shifted; found by the `xy_reader` fuzz target.)
        if let Some(last) = memchr::memrchr(b'\n', &buf) {
            parser.feed(&buf[..=last])?;
            buf.drain(..=last);
        }
    }
    Ok(parser.table.points())
}

fn coord_name(k: usize) -> String {
    match k {
        0 => "x".into(),
        1 => "y".into(),
        2 => "z".into(),
        _ => format!("value {}", k + 1),
    }
}

fn parse_line(
    line: &[u8],
    line_no: usize,
    slot: &[usize],
    max_col: usize,
    row: &mut [f64],
) -> Result<Line> {
    let err = |message: String| Error::Parse {
        line: line_no,
        message,
    };
    let mut pos = 0;
    while pos < line.len() && is_separator(line[pos]) {
        pos += 1;
    }
    if pos == line.len() || line[pos] == b'#' {
        return Ok(Line::Skipped);
    }
    let mut col = 0;
    let mut found = 0;
    let mut bad: Option<(usize, usize, usize)> = None; // (slot, field start, field end)
    while pos < line.len() && col <= max_col {
        let s = slot[col];
        let field_end = if s == usize::MAX {
            field_end(line, pos)
        } else {
            // Parse in place, then require the number to fill the field.
            match fast_float2::parse_partial::<f64, _>(&line[pos..]) {
                Ok((v, n)) if line.get(pos + n).is_none_or(|&b| is_separator(b)) => {
                    if !v.is_finite() {
                        let f = clip(&line[pos..pos + n]);
                        return Err(err(format!("{} = {f} is not finite", coord_name(s))));
                    }
                    row[s] = v;
                    found += 1;
                    pos + n
                }
                _ => {
                    let end = field_end(line, pos);
                    bad.get_or_insert((s, pos, end));
                    end
                }
            }
        };
        col += 1;
        pos = field_end;
        while pos < line.len() && is_separator(line[pos]) {
            pos += 1;
        }
    }
    match bad {
        None if found == row.len() => Ok(Line::Row),
        None => {
            let missing = (0..row.len())
                .find(|&k| slot.iter().position(|&s| s == k).is_some_and(|c| c >= col))
                .unwrap_or(found);
            Err(err(format!(
                "missing {} coordinate (column {}) in {:?}",
                coord_name(missing),
                slot.iter().position(|&s| s == missing).unwrap_or(0),
                clip(line)
            )))
        }
        Some(_) if found == 0 => Ok(Line::NotNumeric(
            String::from_utf8_lossy(line).trim().to_string(),
        )),
        Some((s, a, b)) => Err(field_error(line_no, s, &line[a..b])),
    }
}

fn field_error(line_no: usize, s: usize, field: &[u8]) -> Error {
    let message = if field.iter().any(|b| !b.is_ascii()) {
        "not text (is this a binary file?)".to_string()
    } else {
        format!(
            "cannot parse {} = {:?} as a number",
            coord_name(s),
            clip(field)
        )
    };
    Error::Parse {
        line: line_no,
        message,
    }
}

/// The error for a non-numeric line that is not the header: names its first selected field.
fn not_a_number(line: &[u8], line_no: usize, slot: &[usize], max_col: usize) -> Error {
    let fields = line
        .split(|&b| is_separator(b))
        .filter(|f| !f.is_empty())
        .take(max_col + 1);
    for (col, f) in fields.enumerate() {
        if slot[col] != usize::MAX {
            return field_error(line_no, slot[col], f);
        }
    }
    Error::Parse {
        line: line_no,
        message: format!("no numbers in {:?}", clip(line)),
    }
}

/// Parses point text (x and y in the first two columns). A malformed line is an
/// [`Error::Parse`] naming its 1-based line number; a NaN or infinite coordinate is an error
/// too (it names the line). A non-numeric first line is a header and is skipped.
pub fn parse_points(text: &str) -> Result<Vec<Point>> {
    parse_points_bytes(text.as_bytes())
}

/// Parses point bytes: like [`parse_points`]; a line holding non-text bytes is an error naming
/// that line.
pub fn parse_points_bytes(bytes: &[u8]) -> Result<Vec<Point>> {
    Ok(parse_table(bytes, &TextOptions::default())?.points())
}

/// Reads delimited text named `name` (errors are [`Error::InFile`] naming it).
pub fn read_text(bytes: &[u8], name: &str, opts: &TextOptions) -> Result<Table> {
    parse_table(bytes, opts).map_err(|e| e.in_file(name))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streaming_reader_counts_an_empty_line_before_a_block_end() {
        // Regression, found by the `xy_reader` fuzz target on 2026-12-15 (artifact
        // crash-d921c605…): the streaming reader dropped the empty line 3 and named line 3
        // for the error on line 4.
        let data = b"# c\r\n2 5\n\n-1e300\t1e\0\0 S 1z";
        let whole = parse_points_bytes(data);
        let streamed = read_points(&data[..], usize::MAX);
        assert!(
            matches!(whole, Err(Error::Parse { line: 4, .. })),
            "{whole:?}"
        );
        assert!(
            matches!(streamed, Err(Error::Parse { line: 4, .. })),
            "{streamed:?}"
        );
        // Across block boundaries too: the same text split at every position by a reader
        // that returns one byte at a time.
        struct Trickle<'a>(&'a [u8]);
        impl std::io::Read for Trickle<'_> {
            fn read(&mut self, out: &mut [u8]) -> std::io::Result<usize> {
                match (self.0.split_first(), out.first_mut()) {
                    (Some((&b, rest)), Some(o)) => {
                        *o = b;
                        self.0 = rest;
                        Ok(1)
                    }
                    _ => Ok(0),
                }
            }
        }
        let text = b"1 2\n\n# x\n3 4\n\n\n5 6";
        assert_eq!(
            read_points(Trickle(text), usize::MAX).unwrap(),
            parse_points_bytes(text).unwrap()
        );
        assert!(matches!(
            read_points(Trickle(b"1 2\n\n\nx y\n"), usize::MAX),
            Err(Error::Parse { line: 4, .. })
        ));
    }

    #[test]
    fn parallel_parse_equals_the_sequential_one() {
        // Over 1 MB (the parallel path), with comments, blank lines, CRLF and a header.
        let mut text = String::from("# made by a test\n\nx,y\n");
        for k in 0..120_000 {
            text.push_str(&format!("{}.5 -{}.25\n", k, k % 977));
            if k % 1000 == 7 {
                text.push_str("\n# note\r\n");
            }
        }
        let sequential = |bytes: &[u8], opts: &TextOptions| -> Result<Table> {
            let mut parser = TableParser::new(opts, opts.max_rows, 0)?;
            parser.feed(bytes)?;
            Ok(parser.table)
        };
        let opts = TextOptions::default();
        crate::test_util::on_threads(3, || {
            let t = parse_table(text.as_bytes(), &opts).unwrap();
            assert_eq!(t, sequential(text.as_bytes(), &opts).unwrap());
            assert_eq!(t.rows(), 120_000);
            assert_eq!(t.header.as_deref(), Some("x,y"));
            // A bad number, a second header-like line, too many rows: the sequential errors,
            // with their line numbers.
            let limited = TextOptions {
                max_rows: 100_000,
                ..TextOptions::default()
            };
            for (bytes, opts) in [
                (text.replacen("90000.5", "90000.5x", 1), &opts),
                (text.replacen("100000.5 ", "u v\n1 ", 1), &opts),
                (text.clone(), &limited),
            ] {
                let got = parse_table(bytes.as_bytes(), opts).unwrap_err().to_string();
                let want = sequential(bytes.as_bytes(), opts).unwrap_err().to_string();
                assert_eq!(got, want);
            }
        });
    }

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
        assert!(e.to_string().contains("binary"), "{e}");
        let e = parse_points("x y\n1 2\nu v\n").unwrap_err();
        assert!(matches!(e, Error::Parse { line: 3, .. }), "{e}");
    }

    #[test]
    fn header_semicolons_crlf_and_counts() {
        let t = parse_table(
            b"X;Y;Z\r\n1;2;3\r\n# note\r\n\r\n4;5;6\r\n",
            &TextOptions::with_columns(&[0, 1, 2]),
        )
        .unwrap();
        assert_eq!(t.header.as_deref(), Some("X;Y;Z"));
        assert_eq!(t.skipped_lines, 2);
        assert_eq!(t.points3(), vec![[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]);
    }

    #[test]
    fn selects_columns_in_any_order() {
        let t = parse_table(
            b"id,x,y\n7,1.5,-2e3\n8,0.25,4\n",
            &TextOptions::with_columns(&[2, 1]),
        )
        .unwrap();
        assert_eq!(
            t.points(),
            vec![Point::new(-2e3, 1.5), Point::new(4.0, 0.25)]
        );
        let e = parse_table(b"1 2\n", &TextOptions::with_columns(&[0, 3])).unwrap_err();
        assert!(
            e.to_string().contains("missing y coordinate (column 3)"),
            "{e}"
        );
    }

    #[test]
    fn errors_name_the_file() {
        let e = read_text(b"1 2\n3 4 5\n1 q\n", "pts.csv", &TextOptions::default()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "pts.csv: line 3: cannot parse y = \"q\" as a number"
        );
    }

    #[test]
    fn garbage_never_panics() {
        let mut state = 12345u64;
        for len in 0..200 {
            let bytes: Vec<u8> = (0..len)
                .map(|_| {
                    state = state.wrapping_mul(6364136223846793005).wrapping_add(1);
                    b" \t,;\n\r#0123456789.e-+xnaif\xff"[(state >> 33) as usize % 27]
                })
                .collect();
            let _ = parse_table(&bytes, &TextOptions::with_columns(&[0, 1, 2]));
        }
    }
}

//! The text reader (`recurve::io::xy`) on arbitrary bytes.
//!
//! Invariants beyond "no panic": every point read is finite; there are no more points than
//! non-empty lines; an error names a line that exists; the in-memory and the streaming reader
//! agree; a limit is honoured exactly.

#![no_main]

use libfuzzer_sys::fuzz_target;
use recurve::io::xy;
use recurve::Error;

fuzz_target!(|data: &[u8]| {
    let lines = data.split(|&b| b == b'\n').count();
    let whole = xy::parse_points_bytes(data);
    match &whole {
        Ok(pts) => {
            assert!(pts.iter().all(|p| p.is_finite()), "non-finite point read");
            assert!(pts.len() <= lines, "{} points from {lines} lines", pts.len());
        }
        Err(Error::Parse { line, .. }) => {
            assert!(*line >= 1 && *line <= lines, "line {line} of {lines}")
        }
        Err(e) => panic!("unexpected error kind: {e}"),
    }
    // The streaming reader runs the same parser over 1 MiB blocks: it must agree exactly,
    // UTF-8 or not.
    let streamed = xy::read_points(data, usize::MAX);
    match (&whole, &streamed) {
        (Ok(a), Ok(b)) => assert_eq!(a, b, "readers disagree"),
        (Err(Error::Parse { line: a, .. }), Err(Error::Parse { line: b, .. })) => {
            assert_eq!(a, b, "readers name different lines")
        }
        (a, b) => panic!("readers disagree: {a:?} vs {b:?}"),
    }
    // A limit below the count refuses; at or above it changes nothing.
    if let Ok(pts) = &streamed {
        let limit = data.first().map_or(0, |&b| b as usize % 8);
        match xy::read_points(data, limit) {
            Ok(p) => assert!(p.len() <= limit && p == *pts),
            Err(Error::TooManyPoints { found, limit: l }) => {
                assert!(pts.len() > limit && l == limit && found == limit + 1)
            }
            Err(e) => panic!("limit {limit}: unexpected error {e}"),
        }
    }
});

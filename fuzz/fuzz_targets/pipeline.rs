//! `Pipeline::run` on arbitrary point sets.
//!
//! The input bytes are decoded into parameters and points (see `decode`), so that the fuzzer
//! spends its time on geometry rather than on NaN bit patterns (the readers' target covers
//! those). Invariants beyond "no panic": every stage output validates; the result passes
//! `Reconstruction::check_output` (finite, inside the padded input box, closed curves with 3
//! distinct vertices, no zero-length edges, stats add up); an error is one of the documented
//! input errors, never `Error::Internal`; a second run gives the same JSON.

#![no_main]

use libfuzzer_sys::fuzz_target;
use recurve::{Error, Params, Pipeline, Point};

/// Points per input at most: keeps one run well below a second.
const MAX_POINTS: usize = 3000;

/// Byte 0: depth (0 = automatic, else 1..=255 cells); byte 1: scale exponent (10^(b-128),
/// clamped to ±310 so that spans outside the usable range occur too); byte 2: offset
/// exponent (10^(b/20)); byte 3: flags (bit 0: no corners, bit 1: no end extension); then
/// 4 bytes per point, two `i16` in units of `scale`.
fn decode(data: &[u8]) -> Option<(Params, Vec<Point>)> {
    let (head, rest) = data.split_at_checked(4)?;
    let mut params = Params::default();
    // Automatic d costs a density scan over up to 13 grids; keep it to a quarter of inputs.
    if head[0] != 0 || head[3] & 4 != 0 {
        params = params.with_depth(head[0].max(1) as usize);
    }
    params.corners.restore_corners = head[3] & 1 == 0;
    params.corners.extend_ends = head[3] & 2 == 0;
    let scale = 10f64.powi((head[1] as i32 - 128).clamp(-310, 310));
    let offset = 10f64.powi(head[2] as i32 / 20) - 1.0;
    let pts = rest
        .chunks_exact(4)
        .take(MAX_POINTS)
        .map(|c| {
            let x = i16::from_le_bytes([c[0], c[1]]) as f64;
            let y = i16::from_le_bytes([c[2], c[3]]) as f64;
            Point::new(offset + x * scale, offset + y * scale)
        })
        .collect();
    Some((params, pts))
}

fuzz_target!(|data: &[u8]| {
    let Some((params, pts)) = decode(data) else {
        return;
    };
    let pipeline = Pipeline::new(params);
    match pipeline.run(&pts) {
        Ok(rec) => {
            if let Err(e) = rec.validate() {
                panic!("stage invariant: {e}");
            }
            if let Err(e) = rec.check_output(&pts) {
                panic!("output invariant: {e}");
            }
            let again = pipeline.run(&pts).expect("the second run of an accepted input");
            // The default document leaves out the wall times, the only part that varies.
            let json = |r: &recurve::Reconstruction| recurve::io::json::to_json(r, false);
            assert_eq!(json(&rec), json(&again), "not deterministic");
        }
        Err(Error::Internal(m)) => panic!("internal error: {m}"),
        Err(
            Error::TooFewPoints { .. }
            | Error::SpanOutOfRange { .. }
            | Error::GridTooLarge { .. }
            | Error::NonFinite { .. },
        ) => {}
        Err(e) => panic!("unexpected error kind: {e}"),
    }
});

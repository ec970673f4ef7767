//! Every binary (and structured) reader of `recurve::io` on arbitrary bytes: raw f64 pairs,
//! `.npy`, PLY, LAS/LAZ, GeoJSON and images. The first byte picks the format, the rest is the
//! file.
//!
//! Invariants beyond "no panic": every point read is finite; an error names the file; a
//! successful read is reproducible (the same bytes give the same points).

#![no_main]

use libfuzzer_sys::fuzz_target;
use recurve::io::{read_cloud, InputFormat, ReadOptions};
use recurve::Error;

const FORMATS: [InputFormat; 6] = [
    InputFormat::F64Pairs,
    InputFormat::Npy,
    InputFormat::Ply,
    InputFormat::Las,
    InputFormat::GeoJson,
    InputFormat::Image,
];

fuzz_target!(|data: &[u8]| {
    let Some((&pick, bytes)) = data.split_first() else {
        return;
    };
    let format = FORMATS[pick as usize % FORMATS.len()];
    let mut opts = ReadOptions::default();
    opts.max_points = Some(1 << 20);
    match read_cloud(bytes, "fuzz.in", format, &opts, pick & 0x80 != 0) {
        Ok(cloud) => {
            assert!(
                cloud.points.iter().flatten().all(|v| v.is_finite()),
                "{format:?}: non-finite point read"
            );
            let again = read_cloud(bytes, "fuzz.in", format, &opts, pick & 0x80 != 0).unwrap();
            assert_eq!(cloud, again, "{format:?}: not reproducible");
        }
        Err(Error::InFile { file, .. }) => assert_eq!(file, "fuzz.in"),
        Err(e) => panic!("{format:?}: error without the file name: {e}"),
    }
});

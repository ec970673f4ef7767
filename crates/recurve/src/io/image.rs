//! Images (PNG, JPEG, TIFF; 8- and 16-bit, grey or colour, with the `image` crate) turned
//! into points by thresholding, as the paper's Fig. 27 does with characters, sketches and
//! noisy images: every foreground pixel becomes a point at its centre, `x` to the right and
//! `y` up (row 0 is the top of the picture), one unit per pixel.
//!
//! The threshold is Otsu's (the grey level that maximises the between-class variance of the
//! histogram; written here because `image` has none and `imageproc`'s works on 8-bit only)
//! unless given. Dark pixels are the foreground (ink on paper) unless
//! [`ImageOptions::invert`] is set.

use crate::error::{Error, Result};
use crate::geom::Point;

/// Grey levels of the 16-bit luminance every image is converted to.
const LEVELS: usize = 1 << 16;

/// How an image is thresholded.
#[derive(Clone, Debug, Default, PartialEq)]
#[non_exhaustive]
pub struct ImageOptions {
    /// Threshold as a fraction of full brightness in `[0, 1]`; `None` (the default): Otsu's.
    pub threshold: Option<f64>,
    /// Light pixels are the foreground (light drawing on a dark ground). Default `false`.
    pub invert: bool,
}

/// Otsu's threshold of a histogram: the level `t` maximising the between-class variance of
/// `{< t}` and `{>= t}`.
pub fn otsu_level(hist: &[u64]) -> usize {
    let total: u64 = hist.iter().sum();
    let sum_all: f64 = hist
        .iter()
        .enumerate()
        .map(|(i, &c)| i as f64 * c as f64)
        .sum();
    let (mut w0, mut sum0) = (0u64, 0.0f64);
    let (mut best, mut best_t) = (-1.0f64, 0);
    for (t, &c) in hist.iter().enumerate() {
        // Class 0 is levels < t.
        if w0 > 0 && w0 < total {
            let (a, b) = (w0 as f64, (total - w0) as f64);
            let m0 = sum0 / a;
            let m1 = (sum_all - sum0) / b;
            let between = a * b * (m0 - m1) * (m0 - m1);
            if between > best {
                best = between;
                best_t = t;
            }
        }
        w0 += c;
        sum0 += t as f64 * c as f64;
    }
    best_t
}

/// Reads an image and returns its foreground pixels as points.
pub fn read_image(bytes: &[u8], name: &str, opts: &ImageOptions) -> Result<Vec<Point>> {
    let inner = || -> Result<Vec<Point>> {
        let img = image::load_from_memory(bytes)
            .map_err(|e| Error::format("image", e.to_string()))?
            .to_luma16();
        let level = match opts.threshold {
            Some(t) if (0.0..=1.0).contains(&t) => (t * (LEVELS - 1) as f64).round() as usize,
            Some(t) => {
                return Err(Error::InvalidParam {
                    name: "threshold",
                    message: format!("{t} is not a fraction in [0, 1]"),
                })
            }
            None => {
                let mut hist = vec![0u64; LEVELS];
                for p in img.pixels() {
                    hist[usize::from(p.0[0])] += 1;
                }
                otsu_level(&hist)
            }
        };
        let h = img.height() as f64;
        Ok(img
            .enumerate_pixels()
            .filter(|(_, _, p)| (usize::from(p.0[0]) >= level) == opts.invert)
            .map(|(x, y, _)| Point::new(x as f64 + 0.5, h - y as f64 - 0.5))
            .collect())
    };
    inner().map_err(|e| e.in_file(name))
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::{ImageBuffer, ImageFormat, Luma};
    use std::io::Cursor;

    /// A 40 x 30 picture: a dark ring (plus noise-free background) at the given bit depth.
    fn ring<P: image::Pixel<Subpixel = T> + image::PixelWithColorType, T: image::Primitive>(
        dark: P,
        light: P,
        format: ImageFormat,
    ) -> (Vec<u8>, usize)
    where
        [T]: image::EncodableLayout,
    {
        let mut count = 0;
        let img = ImageBuffer::from_fn(40, 30, |x, y| {
            let r = ((x as f64 - 20.0).powi(2) + (y as f64 - 15.0).powi(2)).sqrt();
            if (8.0..11.0).contains(&r) {
                count += 1;
                dark
            } else {
                light
            }
        });
        let mut buf = Cursor::new(Vec::new());
        img.write_to(&mut buf, format).unwrap();
        (buf.into_inner(), count)
    }

    #[test]
    fn png_and_tiff_8_and_16_bit() {
        for format in [ImageFormat::Png, ImageFormat::Tiff] {
            let (b8, n) = ring(Luma([20u8]), Luma([230u8]), format);
            let (b16, n16) = ring(Luma([5000u16]), Luma([60000u16]), format);
            assert_eq!(n, n16);
            for bytes in [b8, b16] {
                let p = read_image(&bytes, "r.png", &ImageOptions::default()).unwrap();
                assert_eq!(p.len(), n, "{format:?}");
                // Pixel centres, y up: the ring is centred at (20.5, 30 - 15 - 0.5).
                let cx = p.iter().map(|q| q.x).sum::<f64>() / n as f64;
                let cy = p.iter().map(|q| q.y).sum::<f64>() / n as f64;
                assert!(
                    (cx - 20.5).abs() < 0.2 && (cy - 14.5).abs() < 0.2,
                    "{cx} {cy}"
                );
                let inv = ImageOptions {
                    invert: true,
                    ..ImageOptions::default()
                };
                assert_eq!(
                    read_image(&bytes, "r.png", &inv).unwrap().len(),
                    40 * 30 - n
                );
            }
        }
    }

    #[test]
    fn jpeg_is_thresholded_despite_compression_artefacts() {
        let (b, n) = ring(Luma([20u8]), Luma([230u8]), ImageFormat::Jpeg);
        let p = read_image(&b, "r.jpg", &ImageOptions::default()).unwrap();
        // Lossy compression blurs the ring's edges by a pixel or so.
        assert!(p.len().abs_diff(n) * 5 < n, "{} vs {n}", p.len());
    }

    #[test]
    fn explicit_threshold_and_broken_files() {
        let (b, _) = ring(Luma([20u8]), Luma([230u8]), ImageFormat::Png);
        let all = ImageOptions {
            threshold: Some(1.0),
            ..ImageOptions::default()
        };
        assert_eq!(read_image(&b, "r.png", &all).unwrap().len(), 40 * 30);
        let bad = ImageOptions {
            threshold: Some(2.0),
            ..ImageOptions::default()
        };
        assert!(read_image(&b, "r.png", &bad).is_err());
        for cut in [0, 8, 30, b.len() / 2] {
            let e = read_image(&b[..cut], "r.png", &ImageOptions::default())
                .unwrap_err()
                .to_string();
            assert!(e.starts_with("r.png: image: "), "{e}");
        }
    }

    #[test]
    fn corrupted_bytes_never_panic() {
        for format in [ImageFormat::Png, ImageFormat::Tiff, ImageFormat::Jpeg] {
            let (b, _) = ring(Luma([20u8]), Luma([230u8]), format);
            crate::test_util::corrupt_and_read(b, 3, 300, 6, |b| {
                let _ = read_image(b, "m.png", &ImageOptions::default());
            });
        }
    }

    #[test]
    fn otsu_splits_two_peaks() {
        let mut h = vec![0u64; 256];
        h[40] = 100;
        h[200] = 50;
        let t = otsu_level(&h);
        assert!(t > 40 && t <= 200, "{t}");
    }
}

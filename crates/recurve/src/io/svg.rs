//! SVG output: one `<path>` per curve (`Z` closes a closed curve), in the data's own
//! coordinates inside a group that flips y (SVG's y axis points down), so a reader recovers
//! the coordinates exactly from the path data. Numbers are written in Rust's shortest
//! round-trip form.

use super::Layer;
use crate::geom::BBox;
use std::fmt::Write;

/// Stroke width as a fraction of the drawing's diagonal.
const STROKE_FRACTION: f64 = 0.002;
/// Width of the picture in pixels (the height follows the curves' aspect ratio).
const WIDTH_PX: f64 = 800.0;
/// Margin around the curves as a fraction of the drawing's diagonal.
const MARGIN_FRACTION: f64 = 0.02;

/// Writes the curves of all layers (planar coordinates; heights are not drawn) as one SVG
/// document.
pub fn write(layers: &[Layer]) -> String {
    let pts: Vec<_> = layers
        .iter()
        .flat_map(|l| l.curves.iter().flat_map(|c| c.points.iter().copied()))
        .collect();
    let (x0, y0, x1, y1) = match BBox::of(&pts) {
        Some(b) => (b.min.x, b.min.y, b.max.x, b.max.y),
        None => (0.0, 0.0, 1.0, 1.0),
    };
    let diag = ((x1 - x0).hypot(y1 - y0)).max(f64::MIN_POSITIVE);
    let m = MARGIN_FRACTION * diag;
    let (w, h) = (x1 - x0 + 2.0 * m, y1 - y0 + 2.0 * m);
    let mut s = String::new();
    // Writing to a String cannot fail.
    let _ = writeln!(
        s,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"{} {} {w} {h}\" width=\"{WIDTH_PX}\" \
         height=\"{}\">",
        x0 - m,
        -(y1 + m),
        (WIDTH_PX * h / w).round().max(1.0)
    );
    let _ = writeln!(
        s,
        "<g transform=\"scale(1,-1)\" fill=\"none\" stroke=\"black\" stroke-width=\"{}\" \
         stroke-linejoin=\"round\">",
        STROKE_FRACTION * diag
    );
    for layer in layers {
        for c in layer.curves.iter().filter(|c| !c.points.is_empty()) {
            s.push_str("<path d=\"");
            for (k, p) in c.points.iter().enumerate() {
                let _ = write!(s, "{}{},{}", if k == 0 { "M" } else { " L" }, p.x, p.y);
            }
            if c.closed {
                s.push_str(" Z");
            }
            s.push_str("\"/>\n");
        }
    }
    s.push_str("</g>\n</svg>\n");
    s
}

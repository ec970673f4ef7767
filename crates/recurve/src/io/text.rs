//! Plain-text polylines: one vertex per line (`x y`, or `x y z` for slice layers), a blank
//! line between curves; a closed curve repeats its first vertex at the end (the form
//! `recurve eval` and the reference scorer read back as closed).

use super::Layer;
use std::fmt::Write;

/// Writes the curves of all layers as text.
pub fn write(layers: &[Layer]) -> String {
    let mut s = String::new();
    let mut first = true;
    for layer in layers {
        for c in layer.curves.iter().filter(|c| !c.points.is_empty()) {
            if !first {
                s.push('\n');
            }
            first = false;
            let coords = layer.coords(c);
            let closing = c.closed.then(|| &coords[0]);
            for v in coords.iter().chain(closing) {
                let line: Vec<String> = v.iter().map(|x| x.to_string()).collect();
                // Writing to a String cannot fail.
                let _ = writeln!(s, "{}", line.join(" "));
            }
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geom::{Point, Polyline};

    #[test]
    fn closed_repeats_first_and_reads_back_with_eval() {
        let curves = vec![
            Polyline::new(
                vec![
                    Point::new(0.0, 0.0),
                    Point::new(1.0, 0.0),
                    Point::new(0.0, 1.0),
                ],
                true,
            ),
            Polyline::new(vec![Point::new(0.1, 0.2), Point::new(0.3, 0.4)], false),
        ];
        let s = write(&[Layer::planar(&curves)]);
        assert_eq!(s, "0 0\n1 0\n0 1\n0 0\n\n0.1 0.2\n0.3 0.4\n");
        let back = crate::metrics::parse_recon(&s).unwrap();
        assert_eq!(back, curves);
    }
}

//! WKT output (with the `wkt` crate): a `GEOMETRYCOLLECTION` holding a `POLYGON` per closed
//! curve (its ring repeats the first vertex, as WKT requires) and a `LINESTRING` per open
//! one; `Z` coordinates for slice layers.

use super::Layer;
use wkt::types::{Coord, Dimension, GeometryCollection, LineString, Polygon};
use wkt::Wkt;

/// Writes the curves of all layers as one WKT geometry collection (and a newline).
pub fn write(layers: &[Layer]) -> String {
    let dim = if layers.iter().any(|l| l.height.is_some()) {
        Dimension::XYZ
    } else {
        Dimension::XY
    };
    let mut geoms = Vec::new();
    for layer in layers {
        for c in layer.curves.iter().filter(|c| !c.points.is_empty()) {
            let mut coords: Vec<Coord> = layer
                .coords(c)
                .iter()
                .map(|v| Coord {
                    x: v[0],
                    y: v[1],
                    z: v.get(2).copied().or((dim == Dimension::XYZ).then_some(0.0)),
                    m: None,
                })
                .collect();
            if c.closed {
                coords.push(coords[0]);
                geoms.push(Wkt::Polygon(Polygon::new(
                    vec![LineString::new(coords, dim)],
                    dim,
                )));
            } else {
                geoms.push(Wkt::LineString(LineString::new(coords, dim)));
            }
        }
    }
    format!(
        "{}\n",
        Wkt::GeometryCollection(GeometryCollection::new(geoms, dim))
    )
}

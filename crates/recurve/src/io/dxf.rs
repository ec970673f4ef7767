//! DXF output (with the `dxf` crate, AutoCAD 2000 text DXF): an `LWPOLYLINE` per planar
//! curve, with the closed flag (group 70, bit 1); for slice layers a 3D `POLYLINE` per curve
//! with its vertices at their elevation (the crate's `LWPOLYLINE` has no elevation field).
//! Coordinates are written with 12 decimals (the crate's fixed format), which keeps them to
//! 1e-12 absolute.

use super::Layer;
use crate::error::{Error, Result};
use dxf::entities::{Entity, EntityType, LwPolyline, Polyline, Vertex};
use dxf::enums::AcadVersion;
use dxf::LwPolylineVertex;
use dxf::{Drawing, Point as DxfPoint};

/// Writes the curves of all layers as a DXF drawing.
pub fn write(layers: &[Layer]) -> Result<Vec<u8>> {
    let mut drawing = Drawing::new();
    drawing.header.version = AcadVersion::R2000;
    for layer in layers {
        for c in layer.curves.iter().filter(|c| !c.points.is_empty()) {
            match layer.height {
                None => {
                    let mut pl = LwPolyline::default();
                    pl.set_is_closed(c.closed);
                    pl.vertices = c
                        .points
                        .iter()
                        .map(|p| LwPolylineVertex {
                            x: p.x,
                            y: p.y,
                            ..LwPolylineVertex::default()
                        })
                        .collect();
                    drawing.add_entity(Entity::new(EntityType::LwPolyline(pl)));
                }
                Some(h) => {
                    let mut pl = Polyline::default();
                    pl.set_is_3d_polyline(true);
                    pl.set_is_closed(c.closed);
                    for &p in &c.points {
                        let [x, y, z] = layer.axis.lift(p, h);
                        let mut v = Vertex::new(DxfPoint::new(x, y, z));
                        v.set_is_3d_polyline_vertex(true);
                        pl.add_vertex(&mut drawing, v);
                    }
                    drawing.add_entity(Entity::new(EntityType::Polyline(pl)));
                }
            }
        }
    }
    let mut out = Vec::new();
    drawing
        .save(&mut out)
        .map_err(|e| Error::Internal(format!("writing DXF: {e}")))?;
    Ok(out)
}

//! GeoJSON (with the `geojson` crate). Reading takes every `Point` and `MultiPoint` of a
//! geometry, feature or feature collection (nested geometry collections too) and counts the
//! other geometries it skips. Writing gives a `FeatureCollection` with one feature per curve:
//! a `Polygon` for a closed curve (its ring repeats the first vertex, as GeoJSON requires), a
//! `LineString` for an open one, `properties.closed` holding the flag and, for slice layers,
//! 3D coordinates and `properties.z` the layer height.

use super::{Cloud, Layer};
use crate::error::{Error, Result};
use geojson::{Feature, FeatureCollection, GeoJson, Geometry, GeometryValue, JsonObject};

/// Reads the points of a GeoJSON document.
pub fn read_points(bytes: &[u8], name: &str) -> Result<Cloud> {
    let inner = || -> Result<Cloud> {
        let text = std::str::from_utf8(bytes).map_err(|e| {
            Error::format(
                "GeoJSON",
                format!("not UTF-8 text at byte {}", e.valid_up_to()),
            )
        })?;
        let doc: GeoJson = text
            .parse()
            .map_err(|e: geojson::Error| Error::format("GeoJSON", e.to_string()))?;
        let mut cloud = Cloud::default();
        let geometries: Vec<&Geometry> = match &doc {
            GeoJson::Geometry(g) => vec![g],
            GeoJson::Feature(f) => f.geometry.iter().collect(),
            GeoJson::FeatureCollection(fc) => fc
                .features
                .iter()
                .filter_map(|f| f.geometry.as_ref())
                .collect(),
        };
        for g in geometries {
            collect(&g.value, &mut cloud)?;
        }
        Ok(cloud)
    };
    inner().map_err(|e| e.in_file(name))
}

fn push(p: &[f64], cloud: &mut Cloud) -> Result<()> {
    let index = cloud.points.len();
    if p.len() < 2 || p.iter().any(|c| !c.is_finite()) {
        return Err(Error::format(
            "GeoJSON",
            format!("point {index} has fewer than two finite coordinates: {p:?}"),
        ));
    }
    cloud.has_z |= p.len() >= 3;
    cloud
        .points
        .push([p[0], p[1], p.get(2).copied().unwrap_or(0.0)]);
    Ok(())
}

fn collect(g: &GeometryValue, cloud: &mut Cloud) -> Result<()> {
    match g {
        GeometryValue::Point { coordinates } => push(coordinates.as_slice(), cloud),
        GeometryValue::MultiPoint { coordinates } => coordinates
            .iter()
            .try_for_each(|p| push(p.as_slice(), cloud)),
        GeometryValue::GeometryCollection { geometries } => {
            geometries.iter().try_for_each(|g| collect(&g.value, cloud))
        }
        _ => {
            cloud.skipped += 1;
            Ok(())
        }
    }
}

/// Writes the curves of all layers as a GeoJSON feature collection (and a newline).
pub fn write(layers: &[Layer]) -> String {
    let mut features = Vec::new();
    for layer in layers {
        for c in layer.curves.iter().filter(|c| !c.points.is_empty()) {
            let mut coords = layer.coords(c);
            let value = if c.closed {
                coords.push(coords[0].clone());
                GeometryValue::new_polygon([coords])
            } else {
                GeometryValue::new_line_string(coords)
            };
            let mut props = JsonObject::new();
            props.insert("closed".into(), c.closed.into());
            if let Some(h) = layer.height {
                props.insert("z".into(), h.into());
                props.insert("axis".into(), layer.axis.name().into());
            }
            features.push(Feature {
                geometry: Some(Geometry::new(value)),
                properties: Some(props),
                ..Feature::default()
            });
        }
    }
    let fc = FeatureCollection {
        features,
        bbox: None,
        foreign_members: None,
    };
    format!("{}\n", GeoJson::FeatureCollection(fc))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_points_and_counts_the_rest() {
        let doc = br#"{"type":"FeatureCollection","features":[
            {"type":"Feature","properties":{},"geometry":{"type":"Point","coordinates":[1,2]}},
            {"type":"Feature","properties":{},"geometry":{"type":"MultiPoint","coordinates":[[3,4,5],[6,7]]}},
            {"type":"Feature","properties":{},"geometry":{"type":"LineString","coordinates":[[0,0],[1,1]]}}]}"#;
        let c = read_points(doc, "p.geojson").unwrap();
        assert_eq!(
            c.points,
            vec![[1.0, 2.0, 0.0], [3.0, 4.0, 5.0], [6.0, 7.0, 0.0]]
        );
        assert_eq!(c.skipped, 1);
        assert!(c.has_z);
    }

    #[test]
    fn broken_documents_name_the_file() {
        for doc in [
            &b"{"[..],
            b"[1,2]",
            b"{\"type\":\"Point\",\"coordinates\":[1]}",
            b"\xff",
        ] {
            let e = read_points(doc, "p.geojson").unwrap_err().to_string();
            assert!(e.starts_with("p.geojson: GeoJSON: "), "{e}");
        }
    }
}

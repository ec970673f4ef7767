//! File formats, one module per format. Stages never depend on this module.
//!
//! Every reader takes the file's bytes and its name (`read_xxx(bytes, name, ...)`), so it can
//! be fuzzed and never needs the file system; its errors are [`Error::InFile`](crate::Error::InFile) naming the file.
//! [`read_cloud`] picks the reader from an [`InputFormat`] (see [`InputFormat::from_path`]).
//! Writers turn [`Layer`]s of curves into bytes; [`write_curves`] picks one from an
//! [`OutputFormat`].
//!
//! Heavy formats are behind cargo features: `ply` (module `ply`), `las` (module `las`, LAS and LAZ),
//! `image` (module `image`), `dxf` (module `dxf`); the CLI enables all of them.

use crate::error::Result;
use crate::geom::{Point, Polyline};
use std::path::Path;

pub mod binary;
#[cfg(feature = "dxf")]
pub mod dxf;
pub mod geojson;
#[cfg(feature = "image")]
pub mod image;
pub mod json;
#[cfg(feature = "las")]
pub mod las;
#[cfg(feature = "ply")]
pub mod ply;
pub mod svg;
pub mod text;
pub mod wkt;
pub mod xy;

/// An input point format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum InputFormat {
    /// Delimited text: `.xy`, `.xyz`, `.txt`, `.csv`, `.pts` and anything unrecognised.
    Text,
    /// Raw little-endian `f64` pairs: `.bin`, `.f64`.
    F64Pairs,
    /// NumPy array: `.npy`.
    Npy,
    /// PLY, ASCII or binary: `.ply`.
    Ply,
    /// LAS or LAZ: `.las`, `.laz`.
    Las,
    /// GeoJSON points: `.geojson`.
    GeoJson,
    /// An image thresholded into points: `.png`, `.jpg`, `.jpeg`, `.tif`, `.tiff`.
    Image,
}

impl InputFormat {
    /// Every format with its name as accepted by [`InputFormat::from_name`].
    pub const NAMES: [(&'static str, InputFormat); 7] = [
        ("text", InputFormat::Text),
        ("f64", InputFormat::F64Pairs),
        ("npy", InputFormat::Npy),
        ("ply", InputFormat::Ply),
        ("las", InputFormat::Las),
        ("geojson", InputFormat::GeoJson),
        ("image", InputFormat::Image),
    ];

    /// The format a file name's extension implies (text when unrecognised).
    pub fn from_path(path: &Path) -> InputFormat {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        match ext.as_str() {
            "bin" | "f64" => InputFormat::F64Pairs,
            "npy" => InputFormat::Npy,
            "ply" => InputFormat::Ply,
            "las" | "laz" => InputFormat::Las,
            "geojson" => InputFormat::GeoJson,
            "png" | "jpg" | "jpeg" | "tif" | "tiff" => InputFormat::Image,
            _ => InputFormat::Text,
        }
    }

    /// The format named `name` (one of [`InputFormat::NAMES`]).
    pub fn from_name(name: &str) -> Option<InputFormat> {
        by_name(&Self::NAMES, name)
    }
}

/// The entry of `names` called `name`, ignoring case.
fn by_name<F: Copy>(names: &[(&str, F)], name: &str) -> Option<F> {
    let name = name.to_ascii_lowercase();
    names.iter().find(|(n, _)| *n == name).map(|&(_, f)| f)
}

/// Options of the readers that have any.
#[derive(Clone, Debug, Default)]
#[non_exhaustive]
pub struct ReadOptions {
    /// Text column selection (`None`: x, y[, z] in the first columns).
    pub columns: Option<Vec<usize>>,
    /// More points than this are refused with [`Error::TooManyPoints`](crate::Error) (text:
    /// as soon as the count passes it, before the rest is parsed). `None`: no limit.
    pub max_points: Option<usize>,
    /// Image thresholding.
    #[cfg(feature = "image")]
    pub image: image::ImageOptions,
}

/// Points read from a file, with what was skipped.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Cloud {
    /// The points; `z` is 0 for planar formats.
    pub points: Vec<[f64; 3]>,
    /// Whether the format carried a third coordinate.
    pub has_z: bool,
    /// Lines, records or features skipped (comments, blank lines, non-point geometries).
    pub skipped: usize,
    /// A header line skipped by the text reader.
    pub header: Option<String>,
}

impl Cloud {
    /// The points projected to the plane (x, y).
    pub fn planar(&self) -> Vec<Point> {
        self.points.iter().map(|p| Point::new(p[0], p[1])).collect()
    }

    fn from_xyz(points: Vec<[f64; 3]>, has_z: bool) -> Cloud {
        Cloud {
            points,
            has_z,
            ..Cloud::default()
        }
    }
}

/// Reads the points of a file in `format`; `want_z` selects three text columns instead of two.
/// More than [`ReadOptions::max_points`] points are an [`Error::TooManyPoints`](crate::Error)
/// naming the file.
pub fn read_cloud(
    bytes: &[u8],
    name: &str,
    format: InputFormat,
    opts: &ReadOptions,
    want_z: bool,
) -> Result<Cloud> {
    let cloud = read_any(bytes, name, format, opts, want_z)?;
    match opts.max_points {
        Some(limit) if cloud.points.len() > limit => Err(crate::Error::TooManyPoints {
            found: cloud.points.len(),
            limit,
        }
        .in_file(name)),
        _ => Ok(cloud),
    }
}

/// Planar points read from a file, with what was skipped ([`read_planar`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PlanarCloud {
    /// The points (a 3D cloud projected onto x, y).
    pub points: Vec<Point>,
    /// Lines, records or features skipped (comments, blank lines, non-point geometries).
    pub skipped: usize,
    /// A header line skipped by the text reader.
    pub header: Option<String>,
}

/// [`read_cloud`] projected onto the plane: the same points, skipped counts and errors as
/// `read_cloud(bytes, name, format, opts, false)` followed by [`Cloud::planar`]. Text goes
/// from the parsed table straight to planar points (a 4M-point file: no 96 MB array of 3D
/// points made and copied again).
pub fn read_planar(
    bytes: &[u8],
    name: &str,
    format: InputFormat,
    opts: &ReadOptions,
) -> Result<PlanarCloud> {
    if format == InputFormat::Text {
        // The text reader refuses more than `max_points` rows itself (read_cloud's check
        // after it never fires on text).
        let t = read_table(bytes, name, opts, false)?;
        return Ok(PlanarCloud {
            points: t.points(),
            skipped: t.skipped_lines,
            header: t.header,
        });
    }
    let c = read_cloud(bytes, name, format, opts, false)?;
    Ok(PlanarCloud {
        points: c.planar(),
        skipped: c.skipped,
        header: c.header,
    })
}

/// The selected columns of delimited text (x, y and with `want_z` z by default), at most
/// `opts.max_points` rows.
fn read_table(bytes: &[u8], name: &str, opts: &ReadOptions, want_z: bool) -> Result<xy::Table> {
    let columns = match &opts.columns {
        Some(c) => c.clone(),
        None if want_z => xy::TextOptions::DEFAULT_COLUMNS_3D.to_vec(),
        None => xy::TextOptions::DEFAULT_COLUMNS_2D.to_vec(),
    };
    let mut text_opts = xy::TextOptions::with_columns(&columns);
    text_opts.max_rows = opts.max_points.unwrap_or(usize::MAX);
    xy::read_text(bytes, name, &text_opts)
}

fn read_any(
    bytes: &[u8],
    name: &str,
    format: InputFormat,
    opts: &ReadOptions,
    want_z: bool,
) -> Result<Cloud> {
    match format {
        InputFormat::Text => {
            let t = read_table(bytes, name, opts, want_z)?;
            Ok(Cloud {
                points: t.points3(),
                has_z: t.width >= 3,
                skipped: t.skipped_lines,
                header: t.header,
            })
        }
        InputFormat::F64Pairs => Ok(Cloud::from_xyz(binary::read_f64_pairs(bytes, name)?, false)),
        InputFormat::Npy => {
            let p = binary::read_npy(bytes, name)?;
            Ok(Cloud::from_xyz(p, true))
        }
        InputFormat::GeoJson => geojson::read_points(bytes, name),
        #[cfg(feature = "ply")]
        InputFormat::Ply => Ok(Cloud::from_xyz(ply::read_ply(bytes, name)?, true)),
        #[cfg(feature = "las")]
        InputFormat::Las => Ok(Cloud::from_xyz(las::read_las(bytes, name)?, true)),
        #[cfg(feature = "image")]
        InputFormat::Image => {
            let p = image::read_image(bytes, name, &opts.image)?;
            Ok(Cloud::from_xyz(
                p.into_iter().map(|p| [p.x, p.y, 0.0]).collect(),
                false,
            ))
        }
        #[cfg(not(feature = "ply"))]
        InputFormat::Ply => Err(missing_feature(name, "ply")),
        #[cfg(not(feature = "las"))]
        InputFormat::Las => Err(missing_feature(name, "las")),
        #[cfg(not(feature = "image"))]
        InputFormat::Image => Err(missing_feature(name, "image")),
    }
}

#[cfg(not(all(feature = "ply", feature = "las", feature = "image")))]
fn missing_feature(name: &str, feature: &str) -> crate::Error {
    crate::Error::InvalidParam {
        name: "input-format",
        message: format!("recurve was built without the `{feature}` feature"),
    }
    .in_file(name)
}

/// The axis a 3D cloud is sliced along; the other two span the slice plane.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Axis {
    /// Slices across x; plane coordinates (y, z).
    X,
    /// Slices across y; plane coordinates (z, x).
    Y,
    /// Slices across z (horizontal layers); plane coordinates (x, y).
    #[default]
    Z,
}

impl Axis {
    /// Index of the axis coordinate in `[x, y, z]`.
    pub fn index(self) -> usize {
        match self {
            Axis::X => 0,
            Axis::Y => 1,
            Axis::Z => 2,
        }
    }

    /// The plane coordinates of a 3D point (a right-handed pair around the axis).
    pub fn project(self, p: [f64; 3]) -> Point {
        match self {
            Axis::X => Point::new(p[1], p[2]),
            Axis::Y => Point::new(p[2], p[0]),
            Axis::Z => Point::new(p[0], p[1]),
        }
    }

    /// The 3D point at plane coordinates `p` and height `h` along the axis.
    pub fn lift(self, p: Point, h: f64) -> [f64; 3] {
        match self {
            Axis::X => [h, p.x, p.y],
            Axis::Y => [p.y, h, p.x],
            Axis::Z => [p.x, p.y, h],
        }
    }

    /// The axis's name (`x`, `y`, `z`).
    pub fn name(self) -> &'static str {
        ["x", "y", "z"][self.index()]
    }
}

/// Curves in one plane: a planar reconstruction (`height: None`) or one slice layer.
#[derive(Clone, Copy, Debug)]
pub struct Layer<'a> {
    /// The layer's height along [`Layer::axis`]; `None` for planar curves.
    pub height: Option<f64>,
    /// The slicing axis (ignored for planar curves).
    pub axis: Axis,
    /// The curves in plane coordinates.
    pub curves: &'a [Polyline],
}

impl<'a> Layer<'a> {
    /// Planar curves.
    pub fn planar(curves: &'a [Polyline]) -> Self {
        Layer {
            height: None,
            axis: Axis::Z,
            curves,
        }
    }

    /// A curve's vertices, in 3D when the layer has a height (2 or 3 coordinates each).
    pub fn coords(&self, c: &Polyline) -> Vec<Vec<f64>> {
        c.points
            .iter()
            .map(|&p| match self.height {
                Some(h) => self.axis.lift(p, h).to_vec(),
                None => vec![p.x, p.y],
            })
            .collect()
    }
}

/// An output curve format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum OutputFormat {
    /// The result JSON (`{"curves": [...], "params": ..., "stats": ...}`): `.json`.
    Json,
    /// SVG paths: `.svg`.
    Svg,
    /// GeoJSON `LineString`/`Polygon` features: `.geojson`.
    GeoJson,
    /// DXF `LWPOLYLINE` (3D `POLYLINE` for slices): `.dxf`.
    Dxf,
    /// WKT `GEOMETRYCOLLECTION`: `.wkt`.
    Wkt,
    /// Plain text polylines, `x y` per line, a blank line between curves: `.txt`, `.xy`.
    Text,
}

impl OutputFormat {
    /// Every format with its name as accepted by [`OutputFormat::from_name`].
    pub const NAMES: [(&'static str, OutputFormat); 6] = [
        ("json", OutputFormat::Json),
        ("svg", OutputFormat::Svg),
        ("geojson", OutputFormat::GeoJson),
        ("dxf", OutputFormat::Dxf),
        ("wkt", OutputFormat::Wkt),
        ("text", OutputFormat::Text),
    ];

    /// The format a file name's extension implies, if it is one of ours.
    pub fn from_path(path: &Path) -> Option<OutputFormat> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        Some(match ext.as_str() {
            "json" => OutputFormat::Json,
            "svg" => OutputFormat::Svg,
            "geojson" => OutputFormat::GeoJson,
            "dxf" => OutputFormat::Dxf,
            "wkt" => OutputFormat::Wkt,
            "txt" | "xy" | "xyz" => OutputFormat::Text,
            _ => return None,
        })
    }

    /// The format named `name` (one of [`OutputFormat::NAMES`]).
    pub fn from_name(name: &str) -> Option<OutputFormat> {
        by_name(&Self::NAMES, name)
    }
}

/// Writes layers of curves in `format`. JSON here is the curves-only form
/// (`{"curves": [{"closed", "points"[, "z"]}]}`); the full result document of a
/// reconstruction is [`json::to_json`].
pub fn write_curves(layers: &[Layer], format: OutputFormat) -> Result<Vec<u8>> {
    Ok(match format {
        OutputFormat::Json => json::layers_to_json(layers).into_bytes(),
        OutputFormat::Svg => svg::write(layers).into_bytes(),
        OutputFormat::GeoJson => geojson::write(layers).into_bytes(),
        OutputFormat::Wkt => wkt::write(layers).into_bytes(),
        OutputFormat::Text => text::write(layers).into_bytes(),
        #[cfg(feature = "dxf")]
        OutputFormat::Dxf => dxf::write(layers)?,
        #[cfg(not(feature = "dxf"))]
        OutputFormat::Dxf => {
            return Err(crate::Error::InvalidParam {
                name: "format",
                message: "recurve was built without the `dxf` feature".into(),
            })
        }
    })
}

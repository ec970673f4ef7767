//! Drawing of layered 2D scenes to SVG and PNG.
//!
//! A [`Figure`] is a grid of [`Panel`]s, each a stack of [`Layer`]s (a
//! [`Shape`] in world coordinates plus a [`Style`]). All panels share one
//! world→pixel transform (uniform scale, world y axis pointing up), computed
//! from the union bounding box of every layer of every panel, so the stages of
//! the pipeline line up side by side.
//!
//! SVG is written by hand; PNG is rasterised with `tiny-skia` (anti-aliased
//! strokes and fills), with point clouds splatted directly into the pixel
//! buffer so that a million points render in a fraction of a second, and panel
//! titles drawn with a small built-in bitmap font.
//!
//! This module deliberately takes plain data and does not depend on the
//! `recurve` library.

use std::fmt;
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::Path;

use tiny_skia::{
    Color, FillRule, LineCap, LineJoin, Paint, PathBuilder, Pixmap, Rect, Stroke, StrokeDash,
    Transform,
};

/// A point (or vector) in world coordinates: `[x, y]`, y pointing up.
pub type Xy = [f64; 2];

/// An RGBA colour, 8 bits per channel, not premultiplied.
pub type Rgba = [u8; 4];

/// Largest accepted image side, in pixels (PNG only).
pub const MAX_SIDE_PX: u32 = 16384;

/// Default stroke width of curves, in pixels.
pub const DEFAULT_LINE_WIDTH_PX: f32 = 1.5;

/// Default radius of the discs drawn for points, in pixels.
pub const DEFAULT_POINT_RADIUS_PX: f32 = 1.2;

/// Above this many points, SVG point layers are written as one `<path>` of
/// zero-length round-capped subpaths instead of one `<circle>` per point.
pub const SVG_POINT_PATH_THRESHOLD: usize = 200_000;

/// Smallest panel width in pixels; smaller requests are raised to this.
const MIN_PANEL_PX: u32 = 16;
/// Space around and between panels, in pixels.
const GAP_PX: f64 = 8.0;
/// Margin added around the union bounding box, as a fraction of its larger side.
const MARGIN_FRAC: f64 = 0.03;
/// The world box is widened so that neither side is more than this many times
/// the other (keeps degenerate extents such as a horizontal line drawable).
const MAX_ASPECT: f64 = 8.0;

/// Colours used by the CLI's figures.
pub mod palette {
    use super::Rgba;

    /// Input point clouds: grey, translucent so dense clouds stay readable.
    pub const POINTS: Rgba = [80, 80, 80, 140];
    /// Reconstructed curves: red.
    pub const CURVE: Rgba = [214, 39, 40, 255];
    /// Ground truth curves: green.
    pub const TRUTH: Rgba = [44, 160, 44, 255];
    /// Occupancy grid cells: translucent blue.
    pub const CELLS: Rgba = [31, 119, 180, 90];
    /// Skeleton graph edges: orange.
    pub const SKELETON: Rgba = [255, 127, 14, 255];
    /// Circle outlines (e.g. neighbourhood radii): purple.
    pub const CIRCLES: Rgba = [148, 103, 189, 200];
    /// Panel frames: light grey.
    pub const FRAME: Rgba = [205, 205, 205, 255];
    /// Panel titles: near black.
    pub const TEXT: Rgba = [40, 40, 40, 255];
    /// Figure background: white.
    pub const BACKGROUND: Rgba = [255, 255, 255, 255];

    /// Ten well-separated opaque colours (the "tab10" qualitative palette).
    const CYCLE: [Rgba; 10] = [
        [31, 119, 180, 255],
        [255, 127, 14, 255],
        [44, 160, 44, 255],
        [214, 39, 40, 255],
        [148, 103, 189, 255],
        [140, 86, 75, 255],
        [227, 119, 194, 255],
        [127, 127, 127, 255],
        [188, 189, 34, 255],
        [23, 190, 207, 255],
    ];

    /// A distinct opaque colour for the `i`-th of several curves.
    ///
    /// The first ten come from a qualitative palette; later ones step the hue
    /// by the golden angle so that neighbours stay distinguishable.
    pub fn curve_color(i: usize) -> Rgba {
        if i < CYCLE.len() {
            return CYCLE[i];
        }
        let hue = ((i as f64) * 137.507_764).rem_euclid(360.0);
        hsv(hue, 0.75, 0.8)
    }

    /// `c` with its alpha replaced by `alpha`.
    pub fn with_alpha(c: Rgba, alpha: u8) -> Rgba {
        [c[0], c[1], c[2], alpha]
    }

    /// Opaque colour from hue (degrees), saturation and value in `[0, 1]`.
    fn hsv(h: f64, s: f64, v: f64) -> Rgba {
        let c = v * s;
        let hp = h / 60.0;
        let x = c * (1.0 - (hp.rem_euclid(2.0) - 1.0).abs());
        let (r, g, b) = match hp as u32 {
            0 => (c, x, 0.0),
            1 => (x, c, 0.0),
            2 => (0.0, c, x),
            3 => (0.0, x, c),
            4 => (x, 0.0, c),
            _ => (c, 0.0, x),
        };
        let m = v - c;
        let to8 = |t: f64| ((t + m) * 255.0).round().clamp(0.0, 255.0) as u8;
        [to8(r), to8(g), to8(b), 255]
    }
}

/// How a layer is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Style {
    /// Stroke colour; also the colour of point discs and vertex markers.
    pub stroke: Rgba,
    /// Fill colour of closed polylines, circles and cells (cells fall back to
    /// `stroke` when this is `None`).
    pub fill: Option<Rgba>,
    /// Stroke width in pixels; `0` draws no stroke.
    pub width_px: f32,
    /// Radius of point discs and of polyline vertex markers, in pixels
    /// (`0` draws no markers on polylines).
    pub point_radius_px: f32,
    /// Dashed strokes.
    pub dash: bool,
}

impl Style {
    /// Discs of `radius_px` in colour `rgba`, for [`Shape::Points`].
    pub fn points(rgba: Rgba, radius_px: f32) -> Self {
        Style {
            stroke: rgba,
            fill: None,
            width_px: 0.0,
            point_radius_px: radius_px,
            dash: false,
        }
    }

    /// Solid strokes of `width_px` in colour `rgba`, without fill or markers.
    pub fn line(rgba: Rgba, width_px: f32) -> Self {
        Style {
            stroke: rgba,
            fill: None,
            width_px,
            point_radius_px: 0.0,
            dash: false,
        }
    }

    /// Filled areas in colour `rgba` without outline, for [`Shape::Cells`].
    pub fn cells(rgba: Rgba) -> Self {
        Style {
            stroke: rgba,
            fill: Some(rgba),
            width_px: 0.0,
            point_radius_px: 0.0,
            dash: false,
        }
    }

    /// This style with dashed strokes.
    pub fn dashed(mut self) -> Self {
        self.dash = true;
        self
    }

    /// This style with fill colour `rgba`.
    pub fn with_fill(mut self, rgba: Rgba) -> Self {
        self.fill = Some(rgba);
        self
    }

    /// This style with vertex markers (or point discs) of `radius_px`.
    pub fn with_markers(mut self, radius_px: f32) -> Self {
        self.point_radius_px = radius_px;
        self
    }
}

impl Default for Style {
    /// A black line of the default width.
    fn default() -> Self {
        Style::line([0, 0, 0, 255], DEFAULT_LINE_WIDTH_PX)
    }
}

/// Geometry of one layer, in world coordinates.
///
/// Non-finite coordinates are skipped everywhere (a non-finite polyline vertex
/// breaks the polyline there).
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// Points, drawn as small discs of `point_radius_px`.
    Points(Vec<Xy>),
    /// A stroked polyline; a closed one is joined back to its start (and
    /// filled if the style has a fill). Vertex markers are drawn when
    /// `point_radius_px > 0`.
    Polyline {
        /// The vertices in order.
        points: Vec<Xy>,
        /// Whether the last vertex connects back to the first.
        closed: bool,
    },
    /// Filled axis-aligned squares `[origin + i*cell, origin + (i+1)*cell]`
    /// (occupancy grids). Filled with `fill` (or `stroke` if no fill), and
    /// outlined with `stroke` when a fill is set and `width_px > 0`.
    Cells {
        /// World position of the corner of cell `[0, 0]`.
        origin: Xy,
        /// Side of a cell in world units.
        cell: f64,
        /// Integer indices `[i, j]` of the occupied cells.
        cells: Vec<[i64; 2]>,
    },
    /// Independent line segments (e.g. skeleton graph edges).
    Segments(Vec<[Xy; 2]>),
    /// Circle outlines `(centre, radius)`, radius in world units (filled if
    /// the style has a fill).
    Circles(Vec<(Xy, f64)>),
}

/// A shape with its style.
#[derive(Clone, Debug, PartialEq)]
pub struct Layer {
    /// What to draw.
    pub shape: Shape,
    /// How to draw it.
    pub style: Style,
}

impl Layer {
    /// A layer drawing `shape` with `style`.
    pub fn new(shape: Shape, style: Style) -> Self {
        Layer { shape, style }
    }
}

/// One titled panel: layers drawn bottom to top.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Panel {
    /// Title drawn at the top-left of the panel.
    pub title: String,
    /// Layers, first drawn first (bottom).
    pub layers: Vec<Layer>,
}

impl Panel {
    /// An empty panel with `title`.
    pub fn new(title: impl Into<String>) -> Self {
        Panel {
            title: title.into(),
            layers: Vec::new(),
        }
    }

    /// This panel with one more layer on top.
    pub fn layer(mut self, shape: Shape, style: Style) -> Self {
        self.push(shape, style);
        self
    }

    /// Adds a layer on top.
    pub fn push(&mut self, shape: Shape, style: Style) {
        self.layers.push(Layer::new(shape, style));
    }
}

/// A grid of panels sharing one world→pixel transform.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    /// Panels, laid out row by row.
    pub panels: Vec<Panel>,
    /// Number of panel columns; `0` puts all panels in one row.
    pub columns: usize,
    /// Width of one panel in pixels (at least 16); the height follows the
    /// common aspect ratio of the data plus a title band.
    pub panel_px: u32,
}

impl Default for Figure {
    /// No panels, one row, 480 px panels.
    fn default() -> Self {
        Figure {
            panels: Vec::new(),
            columns: 0,
            panel_px: 480,
        }
    }
}

/// Why a figure could not be written.
#[derive(Debug)]
pub enum RenderError {
    /// Creating or writing the output file failed.
    Io(io::Error),
    /// PNG encoding failed.
    Encode(String),
    /// The output path's extension is neither `.svg` nor `.png`.
    UnknownExtension(String),
    /// The image would exceed [`MAX_SIDE_PX`] on a side.
    TooLarge {
        /// Requested width in pixels.
        width: u64,
        /// Requested height in pixels.
        height: u64,
    },
}

impl fmt::Display for RenderError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RenderError::Io(e) => write!(f, "cannot write figure: {e}"),
            RenderError::Encode(e) => write!(f, "cannot encode PNG: {e}"),
            RenderError::UnknownExtension(ext) => write!(
                f,
                "unknown figure extension {ext:?} (expected .svg or .png)"
            ),
            RenderError::TooLarge { width, height } => write!(
                f,
                "figure of {width}x{height} px exceeds the limit of {MAX_SIDE_PX} px per side"
            ),
        }
    }
}

impl std::error::Error for RenderError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            RenderError::Io(e) => Some(e),
            _ => None,
        }
    }
}

impl From<io::Error> for RenderError {
    fn from(e: io::Error) -> Self {
        RenderError::Io(e)
    }
}

/// Writes `fig` to `path` as SVG or PNG, chosen by the (case-insensitive)
/// extension `.svg` / `.png`.
pub fn write(fig: &Figure, path: &Path) -> Result<(), RenderError> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    match ext.as_str() {
        "svg" => Ok(write_svg(fig, path)?),
        "png" => write_png(fig, path),
        _ => Err(RenderError::UnknownExtension(ext)),
    }
}

/// Writes `fig` to `path` as a PNG image.
pub fn write_png(fig: &Figure, path: &Path) -> Result<(), RenderError> {
    let pixmap = render_pixmap(fig)?;
    let bytes = pixmap
        .encode_png()
        .map_err(|e| RenderError::Encode(e.to_string()))?;
    std::fs::write(path, bytes)?;
    Ok(())
}

/// Writes `fig` to `path` as an SVG document.
pub fn write_svg(fig: &Figure, path: &Path) -> io::Result<()> {
    let mut w = BufWriter::new(File::create(path)?);
    write_svg_to(fig, &mut w)?;
    w.flush()
}

// ---------------------------------------------------------------------------
// Layout: the shared world→pixel transform and the panel grid.
// ---------------------------------------------------------------------------

/// Axis-aligned bounds accumulated from finite coordinates only.
#[derive(Clone, Copy, Debug)]
struct Bounds {
    min: Xy,
    max: Xy,
}

impl Bounds {
    fn empty() -> Self {
        Bounds {
            min: [f64::INFINITY; 2],
            max: [f64::NEG_INFINITY; 2],
        }
    }

    fn is_empty(&self) -> bool {
        !(self.min[0] <= self.max[0] && self.min[1] <= self.max[1])
    }

    fn add(&mut self, p: Xy) {
        if finite(p) {
            self.min = [self.min[0].min(p[0]), self.min[1].min(p[1])];
            self.max = [self.max[0].max(p[0]), self.max[1].max(p[1])];
        }
    }

    fn of_shape(&mut self, shape: &Shape) {
        match shape {
            Shape::Points(pts) | Shape::Polyline { points: pts, .. } => {
                pts.iter().for_each(|&p| self.add(p));
            }
            Shape::Cells {
                origin,
                cell,
                cells,
            } => {
                if !cells_valid(*origin, *cell) {
                    return;
                }
                let (mut lo, mut hi) = ([i64::MAX; 2], [i64::MIN; 2]);
                for c in cells {
                    for k in 0..2 {
                        lo[k] = lo[k].min(c[k]);
                        hi[k] = hi[k].max(c[k]);
                    }
                }
                if !cells.is_empty() {
                    self.add(cell_corner(*origin, *cell, lo, 0));
                    self.add(cell_corner(*origin, *cell, hi, 1));
                }
            }
            Shape::Segments(segs) => {
                for &[a, b] in segs {
                    if finite(a) && finite(b) {
                        self.add(a);
                        self.add(b);
                    }
                }
            }
            Shape::Circles(circles) => {
                for &(c, r) in circles {
                    if circle_valid(c, r) {
                        self.add([c[0] - r, c[1] - r]);
                        self.add([c[0] + r, c[1] + r]);
                    }
                }
            }
        }
    }

    /// The box to display: degenerate extents widened, margin added, never
    /// empty or non-finite.
    fn display_box(mut self) -> Bounds {
        if self.is_empty() {
            return Bounds {
                min: [0.0, 0.0],
                max: [1.0, 1.0],
            };
        }
        let mut size = [self.max[0] - self.min[0], self.max[1] - self.min[1]];
        if !(size[0].is_finite() && size[1].is_finite()) {
            return Bounds {
                min: [0.0, 0.0],
                max: [1.0, 1.0],
            };
        }
        let centre = [
            0.5 * (self.min[0] + self.max[0]),
            0.5 * (self.min[1] + self.max[1]),
        ];
        let big = size[0].max(size[1]);
        // Zero extent: a unit box, or relatively tiny for far-away coordinates
        // so that the widening survives rounding.
        let floor = 0.5f64.max(centre[0].abs().max(centre[1].abs()) * 1e-9);
        for k in 0..2 {
            let want = if big > 0.0 { big / MAX_ASPECT } else { floor };
            if size[k] < want {
                self.min[k] = centre[k] - 0.5 * want;
                self.max[k] = centre[k] + 0.5 * want;
                size[k] = self.max[k] - self.min[k];
            }
        }
        let m = MARGIN_FRAC * size[0].max(size[1]);
        for k in 0..2 {
            self.min[k] -= m;
            self.max[k] += m;
        }
        self
    }
}

fn finite(p: Xy) -> bool {
    p[0].is_finite() && p[1].is_finite()
}

fn cells_valid(origin: Xy, cell: f64) -> bool {
    finite(origin) && cell.is_finite() && cell > 0.0
}

fn circle_valid(c: Xy, r: f64) -> bool {
    finite(c) && r.is_finite() && r >= 0.0
}

/// World corner `origin + (idx + d) * cell`.
fn cell_corner(origin: Xy, cell: f64, idx: [i64; 2], d: i64) -> Xy {
    [
        origin[0] + (idx[0] as f64 + d as f64) * cell,
        origin[1] + (idx[1] as f64 + d as f64) * cell,
    ]
}

/// Pixel geometry of a figure; all sizes in pixels.
#[derive(Clone, Copy, Debug)]
struct Layout {
    /// Whole image width and height (may exceed [`MAX_SIDE_PX`]; checked by
    /// the PNG writer).
    width: u64,
    height: u64,
    cols: usize,
    panel_w: f64,
    panel_h: f64,
    /// Height of the title band at the top of each panel.
    band: f64,
    /// Integer magnification of the bitmap font.
    font_scale: u32,
    /// World x at the left edge and world y at the top edge of a plot area.
    x0: f64,
    y1: f64,
    /// Pixels per world unit.
    scale: f64,
}

/// Top-left corner of an area, in image pixels.
#[derive(Clone, Copy, Debug)]
struct Origin {
    x: f64,
    y: f64,
}

impl Layout {
    fn new(fig: &Figure) -> Self {
        let mut b = Bounds::empty();
        for panel in &fig.panels {
            for layer in &panel.layers {
                b.of_shape(&layer.shape);
            }
        }
        let b = b.display_box();
        let n = fig.panels.len();
        let cols = if fig.columns == 0 {
            n.max(1)
        } else {
            fig.columns.min(n.max(1))
        };
        let rows = n.div_ceil(cols).max(1);
        let panel_w = f64::from(fig.panel_px.max(MIN_PANEL_PX));
        let font_scale = if panel_w >= 360.0 { 2 } else { 1 };
        let band = f64::from(GLYPH_H + 5) * f64::from(font_scale);
        let world_w = b.max[0] - b.min[0];
        let world_h = b.max[1] - b.min[1];
        let scale = panel_w / world_w;
        let plot_h = (world_h * scale).round().max(1.0);
        let panel_h = band + plot_h;
        let width = (cols as f64 * (panel_w + GAP_PX) + GAP_PX).ceil();
        let height = (rows as f64 * (panel_h + GAP_PX) + GAP_PX).ceil();
        Layout {
            width: width as u64,
            height: height as u64,
            cols,
            panel_w,
            panel_h,
            band,
            font_scale,
            x0: b.min[0],
            // Centre the world box vertically in the rounded plot height.
            y1: b.max[1] + 0.5 * (plot_h / scale - world_h),
            scale,
        }
    }

    /// Top-left corner of panel `i` (its frame).
    fn panel_origin(&self, i: usize) -> Origin {
        let (row, col) = (i / self.cols, i % self.cols);
        Origin {
            x: GAP_PX + col as f64 * (self.panel_w + GAP_PX),
            y: GAP_PX + row as f64 * (self.panel_h + GAP_PX),
        }
    }

    /// Top-left corner of panel `i`'s plot area (below its title band).
    fn plot_origin(&self, i: usize) -> Origin {
        let o = self.panel_origin(i);
        Origin {
            x: o.x,
            y: o.y + self.band,
        }
    }

    fn plot_h(&self) -> f64 {
        self.panel_h - self.band
    }

    /// World point → pixel position relative to image, given the plot origin.
    #[inline]
    fn project(&self, o: Origin, p: Xy) -> (f64, f64) {
        (
            o.x + (p[0] - self.x0) * self.scale,
            o.y + (self.y1 - p[1]) * self.scale,
        )
    }
}

// ---------------------------------------------------------------------------
// PNG
// ---------------------------------------------------------------------------

/// Rasterises `fig` into a white, opaque pixmap.
pub fn render_pixmap(fig: &Figure) -> Result<Pixmap, RenderError> {
    let lay = Layout::new(fig);
    let too_large = RenderError::TooLarge {
        width: lay.width,
        height: lay.height,
    };
    if lay.width > u64::from(MAX_SIDE_PX) || lay.height > u64::from(MAX_SIDE_PX) {
        return Err(too_large);
    }
    let mut pm = Pixmap::new(lay.width as u32, lay.height as u32).ok_or(too_large)?;
    pm.fill(Color::WHITE);
    for (i, panel) in fig.panels.iter().enumerate() {
        let po = lay.panel_origin(i);
        draw_frame(&mut pm, po, lay.panel_w, lay.panel_h);
        let o = lay.plot_origin(i);
        let clip = PxRect::new(&pm, o.x, o.y, o.x + lay.panel_w, o.y + lay.plot_h());
        for layer in &panel.layers {
            draw_layer(&mut pm, &lay, o, clip, layer);
        }
        let s = f64::from(lay.font_scale);
        let title_clip = PxRect::new(
            &pm,
            po.x + 1.0,
            po.y + 1.0,
            po.x + lay.panel_w - 1.0,
            po.y + lay.band,
        );
        draw_text(
            &mut pm,
            title_clip,
            (po.x + 4.0 * s) as i64,
            (po.y + 3.0 * s) as i64,
            lay.font_scale,
            &panel.title,
            palette::TEXT,
        );
    }
    Ok(pm)
}

fn paint_of(c: Rgba) -> Paint<'static> {
    let mut paint = Paint::default();
    paint.set_color_rgba8(c[0], c[1], c[2], c[3]);
    paint.anti_alias = true;
    paint
}

fn stroke_of(style: &Style) -> Stroke {
    let mut stroke = Stroke {
        width: style.width_px,
        line_cap: LineCap::Round,
        line_join: LineJoin::Round,
        ..Stroke::default()
    };
    if style.dash {
        let (on, off) = dash_pattern(style.width_px);
        stroke.dash = StrokeDash::new(vec![on, off], 0.0);
    }
    stroke
}

/// Dash and gap lengths in pixels for a stroke of `width`.
fn dash_pattern(width: f32) -> (f32, f32) {
    let w = width.max(1.0);
    (4.0 * w, 3.0 * w)
}

fn draw_frame(pm: &mut Pixmap, o: Origin, w: f64, h: f64) {
    let mut paint = paint_of(palette::FRAME);
    paint.anti_alias = false;
    let (x, y, w, h) = (o.x as f32, o.y as f32, w as f32, h as f32);
    for r in [
        Rect::from_xywh(x, y, w, 1.0),
        Rect::from_xywh(x, y + h - 1.0, w, 1.0),
        Rect::from_xywh(x, y, 1.0, h),
        Rect::from_xywh(x + w - 1.0, y, 1.0, h),
    ]
    .into_iter()
    .flatten()
    {
        pm.fill_rect(r, &paint, Transform::identity(), None);
    }
}

fn draw_layer(pm: &mut Pixmap, lay: &Layout, o: Origin, clip: PxRect, layer: &Layer) {
    let style = &layer.style;
    let px = |p: Xy| {
        let (x, y) = lay.project(o, p);
        (x as f32, y as f32)
    };
    match &layer.shape {
        Shape::Points(pts) => {
            splat_all(pm, lay, o, clip, pts, style.point_radius_px, style.stroke);
        }
        Shape::Polyline { points, closed } => {
            let mut pb = PathBuilder::new();
            let mut pen_down = false;
            let mut started = false;
            let mut broken = false;
            for &p in points {
                if !finite(p) {
                    broken |= pen_down;
                    pen_down = false;
                    continue;
                }
                let (x, y) = px(p);
                if pen_down {
                    pb.line_to(x, y);
                } else {
                    broken |= started;
                    pb.move_to(x, y);
                    pen_down = true;
                    started = true;
                }
            }
            let closed = *closed && !broken;
            if closed {
                pb.close();
            }
            if let Some(path) = pb.finish() {
                let fill = if closed { style.fill } else { None };
                fill_and_stroke(pm, &path, fill, FillRule::EvenOdd, style);
            }
            if style.point_radius_px > 0.0 {
                splat_all(
                    pm,
                    lay,
                    o,
                    clip,
                    points,
                    style.point_radius_px,
                    style.stroke,
                );
            }
        }
        Shape::Cells {
            origin,
            cell,
            cells,
        } => {
            if !cells_valid(*origin, *cell) {
                return;
            }
            let mut pb = PathBuilder::new();
            for &c in cells {
                let (xa, ya) = px(cell_corner(*origin, *cell, c, 0));
                let (xb, yb) = px(cell_corner(*origin, *cell, c, 1));
                let r = Rect::from_ltrb(xa.min(xb), ya.min(yb), xa.max(xb), ya.max(yb));
                if let Some(r) = r {
                    pb.push_rect(r);
                }
            }
            if let Some(path) = pb.finish() {
                // Cells without a fill colour are filled with the stroke colour, unoutlined.
                let outline = if style.fill.is_some() {
                    *style
                } else {
                    Style {
                        width_px: 0.0,
                        ..*style
                    }
                };
                let fill = style.fill.unwrap_or(style.stroke);
                fill_and_stroke(pm, &path, Some(fill), FillRule::Winding, &outline);
            }
        }
        Shape::Segments(segs) => {
            if style.width_px <= 0.0 {
                return;
            }
            let mut pb = PathBuilder::new();
            for &[a, b] in segs {
                if finite(a) && finite(b) {
                    let (xa, ya) = px(a);
                    let (xb, yb) = px(b);
                    pb.move_to(xa, ya);
                    pb.line_to(xb, yb);
                }
            }
            if let Some(path) = pb.finish() {
                fill_and_stroke(pm, &path, None, FillRule::Winding, style);
            }
        }
        Shape::Circles(circles) => {
            let mut pb = PathBuilder::new();
            for &(c, r) in circles {
                if circle_valid(c, r) {
                    let (x, y) = px(c);
                    let r = (r * lay.scale) as f32;
                    if r > 0.0 {
                        pb.push_circle(x, y, r);
                    }
                }
            }
            if let Some(path) = pb.finish() {
                fill_and_stroke(pm, &path, style.fill, FillRule::Winding, style);
            }
        }
    }
}

/// Fills `path` with `fill` (if any) and strokes it with the style's pen (if it has width).
fn fill_and_stroke(
    pm: &mut Pixmap,
    path: &tiny_skia::Path,
    fill: Option<Rgba>,
    rule: FillRule,
    style: &Style,
) {
    if let Some(fill) = fill {
        pm.fill_path(path, &paint_of(fill), rule, Transform::identity(), None);
    }
    if style.width_px > 0.0 {
        pm.stroke_path(
            path,
            &paint_of(style.stroke),
            &stroke_of(style),
            Transform::identity(),
            None,
        );
    }
}

/// Integer pixel rectangle `[x0, x1) × [y0, y1)`, inside the pixmap.
#[derive(Clone, Copy, Debug)]
struct PxRect {
    x0: i64,
    y0: i64,
    x1: i64,
    y1: i64,
}

impl PxRect {
    fn new(pm: &Pixmap, x0: f64, y0: f64, x1: f64, y1: f64) -> Self {
        let (w, h) = (i64::from(pm.width()), i64::from(pm.height()));
        PxRect {
            x0: (x0.floor() as i64).clamp(0, w),
            y0: (y0.floor() as i64).clamp(0, h),
            x1: (x1.ceil() as i64).clamp(0, w),
            y1: (y1.ceil() as i64).clamp(0, h),
        }
    }
}

/// Draws discs at all finite `pts`, straight into the pixel buffer.
///
/// Much faster than building a tiny-skia path per point (no allocation, a
/// handful of pixels each), and overlapping translucent discs accumulate, so
/// dense regions of a cloud appear darker.
fn splat_all(
    pm: &mut Pixmap,
    lay: &Layout,
    o: Origin,
    clip: PxRect,
    pts: &[Xy],
    radius_px: f32,
    c: Rgba,
) {
    if radius_px <= 0.0 || c[3] == 0 {
        return;
    }
    let stride = pm.width() as usize;
    let data = pm.data_mut();
    let r = radius_px.max(0.5);
    for &p in pts {
        if finite(p) {
            let (x, y) = lay.project(o, p);
            splat_disc(data, stride, clip, x as f32, y as f32, r, c);
        }
    }
}

/// One anti-aliased disc: coverage of a pixel is approximated by how far its
/// centre lies inside the disc's boundary, clamped to `[0, 1]`.
fn splat_disc(data: &mut [u8], stride: usize, clip: PxRect, cx: f32, cy: f32, r: f32, c: Rgba) {
    let reach = r + 0.5;
    let xa = ((cx - reach).floor() as i64).max(clip.x0);
    let xb = ((cx + reach).ceil() as i64).min(clip.x1);
    let ya = ((cy - reach).floor() as i64).max(clip.y0);
    let yb = ((cy + reach).ceil() as i64).min(clip.y1);
    let alpha = f32::from(c[3]) / 255.0;
    for py in ya..yb {
        let dy = py as f32 + 0.5 - cy;
        let row = py as usize * stride;
        for px in xa..xb {
            let dx = px as f32 + 0.5 - cx;
            let cov = (reach - (dx * dx + dy * dy).sqrt()).clamp(0.0, 1.0);
            if cov > 0.0 {
                blend(data, (row + px as usize) * 4, c, alpha * cov);
            }
        }
    }
}

/// Source-over blend of straight colour `c` with opacity `a` onto the
/// premultiplied RGBA pixel at byte offset `i`.
#[inline]
fn blend(data: &mut [u8], i: usize, c: Rgba, a: f32) {
    let inv = 1.0 - a;
    let px = &mut data[i..i + 4];
    for k in 0..3 {
        px[k] = (f32::from(c[k]) * a + f32::from(px[k]) * inv + 0.5) as u8;
    }
    px[3] = (255.0 * a + f32::from(px[3]) * inv + 0.5) as u8;
}

// ---------------------------------------------------------------------------
// Bitmap font for PNG titles.
// ---------------------------------------------------------------------------

/// Glyph cell width in font pixels (5 columns of ink plus 1 of spacing).
const GLYPH_ADVANCE: u32 = 6;
/// Glyph height in font pixels: 7 rows above the baseline plus 1 descender row.
const GLYPH_H: u32 = 8;

/// A 5x7 bitmap font (plus one descender row) for printable ASCII
/// `' '..='~'`, one byte per row from top to bottom, bit 4 = leftmost column.
///
/// tiny-skia has no text rendering, and no small crate does this better: the
/// font crates (fontdue, ab_glyph, …) need a TTF file to be shipped or found
/// on the system, which is far more machinery than panel titles need.
#[rustfmt::skip]
const FONT: [[u8; 8]; 95] = [
    [0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00], // ' '
    [0x04, 0x04, 0x04, 0x04, 0x04, 0x00, 0x04, 0x00], // '!'
    [0x0A, 0x0A, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00], // '"'
    [0x0A, 0x0A, 0x1F, 0x0A, 0x1F, 0x0A, 0x0A, 0x00], // '#'
    [0x04, 0x0F, 0x14, 0x0E, 0x05, 0x1E, 0x04, 0x00], // '$'
    [0x18, 0x19, 0x02, 0x04, 0x08, 0x13, 0x03, 0x00], // '%'
    [0x0C, 0x12, 0x14, 0x08, 0x15, 0x12, 0x0D, 0x00], // '&'
    [0x04, 0x04, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00], // '\''
    [0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02, 0x00], // '('
    [0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08, 0x00], // ')'
    [0x00, 0x04, 0x15, 0x0E, 0x15, 0x04, 0x00, 0x00], // '*'
    [0x00, 0x04, 0x04, 0x1F, 0x04, 0x04, 0x00, 0x00], // '+'
    [0x00, 0x00, 0x00, 0x00, 0x00, 0x06, 0x04, 0x08], // ','
    [0x00, 0x00, 0x00, 0x1F, 0x00, 0x00, 0x00, 0x00], // '-'
    [0x00, 0x00, 0x00, 0x00, 0x00, 0x0C, 0x0C, 0x00], // '.'
    [0x00, 0x01, 0x02, 0x04, 0x08, 0x10, 0x00, 0x00], // '/'
    [0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E, 0x00], // '0'
    [0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E, 0x00], // '1'
    [0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F, 0x00], // '2'
    [0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E, 0x00], // '3'
    [0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02, 0x00], // '4'
    [0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E, 0x00], // '5'
    [0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E, 0x00], // '6'
    [0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08, 0x00], // '7'
    [0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E, 0x00], // '8'
    [0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C, 0x00], // '9'
    [0x00, 0x0C, 0x0C, 0x00, 0x0C, 0x0C, 0x00, 0x00], // ':'
    [0x00, 0x0C, 0x0C, 0x00, 0x00, 0x0C, 0x04, 0x08], // ';'
    [0x02, 0x04, 0x08, 0x10, 0x08, 0x04, 0x02, 0x00], // '<'
    [0x00, 0x00, 0x1F, 0x00, 0x1F, 0x00, 0x00, 0x00], // '='
    [0x08, 0x04, 0x02, 0x01, 0x02, 0x04, 0x08, 0x00], // '>'
    [0x0E, 0x11, 0x01, 0x02, 0x04, 0x00, 0x04, 0x00], // '?'
    [0x0E, 0x11, 0x01, 0x0D, 0x15, 0x15, 0x0E, 0x00], // '@'
    [0x0E, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11, 0x00], // 'A'
    [0x1E, 0x11, 0x11, 0x1E, 0x11, 0x11, 0x1E, 0x00], // 'B'
    [0x0E, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0E, 0x00], // 'C'
    [0x1C, 0x12, 0x11, 0x11, 0x11, 0x12, 0x1C, 0x00], // 'D'
    [0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x1F, 0x00], // 'E'
    [0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x10, 0x00], // 'F'
    [0x0E, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0F, 0x00], // 'G'
    [0x11, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11, 0x00], // 'H'
    [0x0E, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E, 0x00], // 'I'
    [0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0C, 0x00], // 'J'
    [0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11, 0x00], // 'K'
    [0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1F, 0x00], // 'L'
    [0x11, 0x1B, 0x15, 0x15, 0x11, 0x11, 0x11, 0x00], // 'M'
    [0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11, 0x00], // 'N'
    [0x0E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E, 0x00], // 'O'
    [0x1E, 0x11, 0x11, 0x1E, 0x10, 0x10, 0x10, 0x00], // 'P'
    [0x0E, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0D, 0x00], // 'Q'
    [0x1E, 0x11, 0x11, 0x1E, 0x14, 0x12, 0x11, 0x00], // 'R'
    [0x0F, 0x10, 0x10, 0x0E, 0x01, 0x01, 0x1E, 0x00], // 'S'
    [0x1F, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04, 0x00], // 'T'
    [0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E, 0x00], // 'U'
    [0x11, 0x11, 0x11, 0x11, 0x11, 0x0A, 0x04, 0x00], // 'V'
    [0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0A, 0x00], // 'W'
    [0x11, 0x11, 0x0A, 0x04, 0x0A, 0x11, 0x11, 0x00], // 'X'
    [0x11, 0x11, 0x11, 0x0A, 0x04, 0x04, 0x04, 0x00], // 'Y'
    [0x1F, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1F, 0x00], // 'Z'
    [0x0E, 0x08, 0x08, 0x08, 0x08, 0x08, 0x0E, 0x00], // '['
    [0x00, 0x10, 0x08, 0x04, 0x02, 0x01, 0x00, 0x00], // '\\'
    [0x0E, 0x02, 0x02, 0x02, 0x02, 0x02, 0x0E, 0x00], // ']'
    [0x04, 0x0A, 0x11, 0x00, 0x00, 0x00, 0x00, 0x00], // '^'
    [0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x1F, 0x00], // '_'
    [0x08, 0x04, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00], // '`'
    [0x00, 0x00, 0x0E, 0x01, 0x0F, 0x11, 0x0F, 0x00], // 'a'
    [0x10, 0x10, 0x16, 0x19, 0x11, 0x11, 0x1E, 0x00], // 'b'
    [0x00, 0x00, 0x0E, 0x10, 0x10, 0x11, 0x0E, 0x00], // 'c'
    [0x01, 0x01, 0x0D, 0x13, 0x11, 0x11, 0x0F, 0x00], // 'd'
    [0x00, 0x00, 0x0E, 0x11, 0x1F, 0x10, 0x0E, 0x00], // 'e'
    [0x06, 0x09, 0x08, 0x1C, 0x08, 0x08, 0x08, 0x00], // 'f'
    [0x00, 0x00, 0x0F, 0x11, 0x11, 0x0F, 0x01, 0x0E], // 'g'
    [0x10, 0x10, 0x16, 0x19, 0x11, 0x11, 0x11, 0x00], // 'h'
    [0x04, 0x00, 0x0C, 0x04, 0x04, 0x04, 0x0E, 0x00], // 'i'
    [0x02, 0x00, 0x06, 0x02, 0x02, 0x02, 0x12, 0x0C], // 'j'
    [0x10, 0x10, 0x12, 0x14, 0x18, 0x14, 0x12, 0x00], // 'k'
    [0x0C, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E, 0x00], // 'l'
    [0x00, 0x00, 0x1A, 0x15, 0x15, 0x15, 0x15, 0x00], // 'm'
    [0x00, 0x00, 0x16, 0x19, 0x11, 0x11, 0x11, 0x00], // 'n'
    [0x00, 0x00, 0x0E, 0x11, 0x11, 0x11, 0x0E, 0x00], // 'o'
    [0x00, 0x00, 0x1E, 0x11, 0x11, 0x1E, 0x10, 0x10], // 'p'
    [0x00, 0x00, 0x0F, 0x11, 0x11, 0x0F, 0x01, 0x01], // 'q'
    [0x00, 0x00, 0x16, 0x19, 0x10, 0x10, 0x10, 0x00], // 'r'
    [0x00, 0x00, 0x0F, 0x10, 0x0E, 0x01, 0x1E, 0x00], // 's'
    [0x08, 0x08, 0x1C, 0x08, 0x08, 0x09, 0x06, 0x00], // 't'
    [0x00, 0x00, 0x11, 0x11, 0x11, 0x13, 0x0D, 0x00], // 'u'
    [0x00, 0x00, 0x11, 0x11, 0x11, 0x0A, 0x04, 0x00], // 'v'
    [0x00, 0x00, 0x11, 0x11, 0x15, 0x15, 0x0A, 0x00], // 'w'
    [0x00, 0x00, 0x11, 0x0A, 0x04, 0x0A, 0x11, 0x00], // 'x'
    [0x00, 0x00, 0x11, 0x11, 0x11, 0x0F, 0x01, 0x0E], // 'y'
    [0x00, 0x00, 0x1F, 0x02, 0x04, 0x08, 0x1F, 0x00], // 'z'
    [0x02, 0x04, 0x04, 0x08, 0x04, 0x04, 0x02, 0x00], // '{'
    [0x04, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04, 0x00], // '|'
    [0x08, 0x04, 0x04, 0x02, 0x04, 0x04, 0x08, 0x00], // '}'
    [0x00, 0x00, 0x08, 0x15, 0x02, 0x00, 0x00, 0x00], // '~'
];

/// Drawn for characters outside printable ASCII: a hollow box.
const MISSING_GLYPH: [u8; 8] = [0x1F, 0x11, 0x11, 0x11, 0x11, 0x11, 0x1F, 0x00];

fn glyph(ch: char) -> &'static [u8; 8] {
    match ch {
        ' '..='~' => &FONT[ch as usize - ' ' as usize],
        _ => &MISSING_GLYPH,
    }
}

/// Draws `text` with its top-left corner at pixel `(x, y)`, each font pixel a
/// `scale`×`scale` block, clipped to `clip`.
fn draw_text(pm: &mut Pixmap, clip: PxRect, x: i64, y: i64, scale: u32, text: &str, c: Rgba) {
    let stride = pm.width() as usize;
    let data = pm.data_mut();
    let s = i64::from(scale);
    let alpha = f32::from(c[3]) / 255.0;
    let mut gx = x;
    for ch in text.chars() {
        // Only whole glyphs: a title too long for its panel is cut cleanly.
        if gx + 5 * s > clip.x1 {
            break;
        }
        for (row, bits) in glyph(ch).iter().enumerate() {
            for col in 0..5 {
                if bits & (0x10 >> col) == 0 {
                    continue;
                }
                let bx = gx + col * s;
                let by = y + row as i64 * s;
                for py in by.max(clip.y0)..(by + s).min(clip.y1) {
                    for px in bx.max(clip.x0)..(bx + s).min(clip.x1) {
                        blend(data, (py as usize * stride + px as usize) * 4, c, alpha);
                    }
                }
            }
        }
        gx += i64::from(GLYPH_ADVANCE) * s;
    }
}

// ---------------------------------------------------------------------------
// SVG
// ---------------------------------------------------------------------------

/// Writes `fig` as an SVG document to `w`.
///
/// Each panel is a nested `<svg>` viewport (so its content is clipped to it);
/// coordinates are in pixels with at most two decimals.
pub fn write_svg_to<W: Write>(fig: &Figure, w: &mut W) -> io::Result<()> {
    let lay = Layout::new(fig);
    let (width, height) = (lay.width, lay.height);
    writeln!(
        w,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" viewBox="0 0 {width} {height}">"#
    )?;
    writeln!(w, r#"<rect width="100%" height="100%" fill="white"/>"#)?;
    let s = f64::from(lay.font_scale);
    for (i, panel) in fig.panels.iter().enumerate() {
        let po = lay.panel_origin(i);
        w.write_all(b"<svg x=\"")?;
        num(w, po.x)?;
        w.write_all(b"\" y=\"")?;
        num(w, po.y)?;
        w.write_all(b"\" width=\"")?;
        num(w, lay.panel_w)?;
        w.write_all(b"\" height=\"")?;
        num(w, lay.panel_h)?;
        w.write_all(b"\">\n<rect x=\"0.5\" y=\"0.5\" width=\"")?;
        num(w, lay.panel_w - 1.0)?;
        w.write_all(b"\" height=\"")?;
        num(w, lay.panel_h - 1.0)?;
        w.write_all(b"\" fill=\"none\"")?;
        color_attr(w, "stroke", palette::FRAME)?;
        w.write_all(b"/>\n<svg y=\"")?;
        num(w, lay.band)?;
        w.write_all(b"\" width=\"")?;
        num(w, lay.panel_w)?;
        w.write_all(b"\" height=\"")?;
        num(w, lay.plot_h())?;
        w.write_all(b"\">\n")?;
        let o = Origin { x: 0.0, y: 0.0 };
        for layer in &panel.layers {
            svg_layer(w, &lay, o, layer)?;
        }
        w.write_all(b"</svg>\n<text x=\"")?;
        num(w, 4.0 * s)?;
        w.write_all(b"\" y=\"")?;
        num(w, 3.0 * s + 7.0 * s)?;
        w.write_all(b"\" font-family=\"Helvetica, Arial, sans-serif\" font-size=\"")?;
        num(w, 10.0 * s)?;
        w.write_all(b"\"")?;
        color_attr(w, "fill", palette::TEXT)?;
        w.write_all(b">")?;
        xml_escape(w, &panel.title)?;
        w.write_all(b"</text>\n</svg>\n")?;
    }
    w.write_all(b"</svg>\n")
}

fn svg_layer<W: Write>(w: &mut W, lay: &Layout, o: Origin, layer: &Layer) -> io::Result<()> {
    let style = &layer.style;
    match &layer.shape {
        Shape::Points(pts) => svg_points(w, lay, o, pts, style.point_radius_px, style.stroke),
        Shape::Polyline { points, closed } => {
            let mut d = PathData::new(w, lay, o);
            d.start()?;
            let mut broken = false;
            let mut pen_down = false;
            let mut started = false;
            for &p in points {
                if !finite(p) {
                    broken |= pen_down;
                    pen_down = false;
                    continue;
                }
                if pen_down {
                    d.line_to(p)?;
                } else {
                    broken |= started;
                    d.move_to(p)?;
                    pen_down = true;
                    started = true;
                }
            }
            let closed = *closed && !broken && started;
            if closed {
                d.w.write_all(b"Z")?;
            }
            d.w.write_all(b"\"")?;
            match style.fill {
                Some(fill) if closed => {
                    color_attr(d.w, "fill", fill)?;
                    d.w.write_all(b" fill-rule=\"evenodd\"")?;
                }
                _ => d.w.write_all(b" fill=\"none\"")?,
            }
            if style.width_px > 0.0 {
                stroke_attrs(d.w, style)?;
            }
            d.w.write_all(b"/>\n")?;
            if style.point_radius_px > 0.0 {
                svg_points(w, lay, o, points, style.point_radius_px, style.stroke)?;
            }
            Ok(())
        }
        Shape::Cells {
            origin,
            cell,
            cells,
        } => {
            if !cells_valid(*origin, *cell) || cells.is_empty() {
                return Ok(());
            }
            let side = *cell * lay.scale;
            let mut d = PathData::new(w, lay, o);
            d.start()?;
            for &c in cells {
                // Top-left corner in pixels: low x, high y in world.
                let corner = [
                    origin[0] + c[0] as f64 * cell,
                    origin[1] + (c[1] as f64 + 1.0) * cell,
                ];
                d.move_to(corner)?;
                d.w.write_all(b"h")?;
                num(d.w, side)?;
                d.w.write_all(b"v")?;
                num(d.w, side)?;
                d.w.write_all(b"h")?;
                num(d.w, -side)?;
                d.w.write_all(b"z")?;
            }
            d.w.write_all(b"\"")?;
            color_attr(d.w, "fill", style.fill.unwrap_or(style.stroke))?;
            if style.fill.is_some() && style.width_px > 0.0 {
                stroke_attrs(d.w, style)?;
            }
            d.w.write_all(b"/>\n")
        }
        Shape::Segments(segs) => {
            if style.width_px <= 0.0 {
                return Ok(());
            }
            let mut d = PathData::new(w, lay, o);
            d.start()?;
            for &[a, b] in segs {
                if finite(a) && finite(b) {
                    d.move_to(a)?;
                    d.line_to(b)?;
                }
            }
            d.w.write_all(b"\" fill=\"none\"")?;
            stroke_attrs(d.w, style)?;
            d.w.write_all(b"/>\n")
        }
        Shape::Circles(circles) => {
            w.write_all(b"<g")?;
            match style.fill {
                Some(fill) => color_attr(w, "fill", fill)?,
                None => w.write_all(b" fill=\"none\"")?,
            }
            if style.width_px > 0.0 {
                stroke_attrs(w, style)?;
            }
            w.write_all(b">\n")?;
            for &(c, r) in circles {
                if circle_valid(c, r) {
                    let (x, y) = lay.project(o, c);
                    w.write_all(b"<circle cx=\"")?;
                    num(w, x)?;
                    w.write_all(b"\" cy=\"")?;
                    num(w, y)?;
                    w.write_all(b"\" r=\"")?;
                    num(w, r * lay.scale)?;
                    w.write_all(b"\"/>\n")?;
                }
            }
            w.write_all(b"</g>\n")
        }
    }
}

/// Points as `<circle>`s, or above [`SVG_POINT_PATH_THRESHOLD`] as one path
/// of zero-length round-capped subpaths (`M x y h0`), which is much smaller.
fn svg_points<W: Write>(
    w: &mut W,
    lay: &Layout,
    o: Origin,
    pts: &[Xy],
    radius_px: f32,
    c: Rgba,
) -> io::Result<()> {
    if radius_px <= 0.0 || pts.is_empty() {
        return Ok(());
    }
    let r = f64::from(radius_px);
    if pts.len() > SVG_POINT_PATH_THRESHOLD {
        let mut d = PathData::new(w, lay, o);
        d.start()?;
        for &p in pts {
            if finite(p) {
                d.move_to(p)?;
                d.w.write_all(b"h0")?;
            }
        }
        d.w.write_all(b"\" fill=\"none\"")?;
        color_attr(d.w, "stroke", c)?;
        d.w.write_all(b" stroke-width=\"")?;
        num(d.w, 2.0 * r)?;
        d.w.write_all(b"\" stroke-linecap=\"round\"/>\n")
    } else {
        w.write_all(b"<g")?;
        color_attr(w, "fill", c)?;
        w.write_all(b">\n")?;
        for &p in pts {
            if finite(p) {
                let (x, y) = lay.project(o, p);
                w.write_all(b"<circle cx=\"")?;
                num(w, x)?;
                w.write_all(b"\" cy=\"")?;
                num(w, y)?;
                w.write_all(b"\" r=\"")?;
                num(w, r)?;
                w.write_all(b"\"/>\n")?;
            }
        }
        w.write_all(b"</g>\n")
    }
}

/// Writer of the `d` attribute of a `<path>`, in pixel coordinates.
struct PathData<'a, W: Write> {
    w: &'a mut W,
    lay: &'a Layout,
    o: Origin,
    /// Whether the last command was a line-to (so another can omit the `L`).
    in_line: bool,
}

impl<'a, W: Write> PathData<'a, W> {
    fn new(w: &'a mut W, lay: &'a Layout, o: Origin) -> Self {
        PathData {
            w,
            lay,
            o,
            in_line: false,
        }
    }

    fn start(&mut self) -> io::Result<()> {
        self.w.write_all(b"<path d=\"")
    }

    fn xy(&mut self, p: Xy) -> io::Result<()> {
        let (x, y) = self.lay.project(self.o, p);
        num(self.w, x)?;
        self.w.write_all(b" ")?;
        num(self.w, y)
    }

    fn move_to(&mut self, p: Xy) -> io::Result<()> {
        self.in_line = false;
        self.w.write_all(b"M")?;
        self.xy(p)
    }

    fn line_to(&mut self, p: Xy) -> io::Result<()> {
        self.w.write_all(if self.in_line { b" " } else { b"L" })?;
        self.in_line = true;
        self.xy(p)
    }
}

fn stroke_attrs<W: Write>(w: &mut W, style: &Style) -> io::Result<()> {
    color_attr(w, "stroke", style.stroke)?;
    w.write_all(b" stroke-width=\"")?;
    num(w, f64::from(style.width_px))?;
    w.write_all(b"\" stroke-linecap=\"round\" stroke-linejoin=\"round\"")?;
    if style.dash {
        let (on, off) = dash_pattern(style.width_px);
        w.write_all(b" stroke-dasharray=\"")?;
        num(w, f64::from(on))?;
        w.write_all(b" ")?;
        num(w, f64::from(off))?;
        w.write_all(b"\"")?;
    }
    Ok(())
}

/// ` name="#rrggbb"` plus ` name-opacity="…"` when not opaque.
fn color_attr<W: Write>(w: &mut W, name: &str, c: Rgba) -> io::Result<()> {
    write!(w, " {name}=\"#{:02x}{:02x}{:02x}\"", c[0], c[1], c[2])?;
    if c[3] < 255 {
        write!(w, " {name}-opacity=\"")?;
        num(w, f64::from(c[3]) / 255.0)?;
        w.write_all(b"\"")?;
    }
    Ok(())
}

/// Writes `v` rounded to two decimals, without trailing zeros.
fn num<W: Write>(w: &mut W, v: f64) -> io::Result<()> {
    let c = (v * 100.0).round();
    if !c.is_finite() || c.abs() >= 9.0e15 || c == 0.0 {
        return w.write_all(b"0");
    }
    let c = c as i64;
    if c < 0 {
        w.write_all(b"-")?;
    }
    let a = c.unsigned_abs();
    let (int, frac) = (a / 100, a % 100);
    if frac == 0 {
        write!(w, "{int}")
    } else if frac % 10 == 0 {
        write!(w, "{int}.{}", frac / 10)
    } else {
        write!(w, "{int}.{frac:02}")
    }
}

fn xml_escape<W: Write>(w: &mut W, s: &str) -> io::Result<()> {
    for ch in s.chars() {
        match ch {
            '&' => w.write_all(b"&amp;")?,
            '<' => w.write_all(b"&lt;")?,
            '>' => w.write_all(b"&gt;")?,
            '"' => w.write_all(b"&quot;")?,
            '\'' => w.write_all(b"&apos;")?,
            // Control characters are not allowed in XML 1.0.
            c if (c as u32) < 0x20 && !matches!(c, '\t' | '\n' | '\r') => {}
            c => {
                let mut buf = [0u8; 4];
                w.write_all(c.encode_utf8(&mut buf).as_bytes())?;
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    /// A fresh, empty scratch directory for one test.
    fn scratch_dir(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("recurve-render-test-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    /// Deterministic standard normal samples (xorshift + Box–Muller).
    struct Gauss(u64);

    impl Gauss {
        fn uniform(&mut self) -> f64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        }

        fn next(&mut self) -> f64 {
            let (u, v) = (self.uniform(), self.uniform());
            (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
        }
    }

    fn ellipse(n: usize, a: f64, b: f64) -> Vec<Xy> {
        (0..n)
            .map(|i| {
                let t = std::f64::consts::TAU * i as f64 / n as f64;
                [a * t.cos(), b * t.sin()]
            })
            .collect()
    }

    fn noisy_ellipse(n: usize, a: f64, b: f64, sigma: f64, seed: u64) -> Vec<Xy> {
        let mut g = Gauss(seed);
        (0..n)
            .map(|_| {
                let t = std::f64::consts::TAU * g.uniform();
                [
                    a * t.cos() + sigma * g.next(),
                    b * t.sin() + sigma * g.next(),
                ]
            })
            .collect()
    }

    /// Two panels: points + closed red circle of radius 1; cells, segments
    /// and circles.
    fn two_panel_figure() -> Figure {
        let points = Panel::new("input & curve")
            .layer(
                Shape::Points(noisy_ellipse(2000, 1.0, 1.0, 0.02, 7)),
                Style::points(palette::POINTS, DEFAULT_POINT_RADIUS_PX),
            )
            .layer(
                Shape::Polyline {
                    points: ellipse(200, 1.0, 1.0),
                    closed: true,
                },
                Style::line(palette::CURVE, 3.0),
            );
        let cells: Vec<[i64; 2]> = (-5..5).flat_map(|i| [[i, -5], [i, 4]]).collect();
        let grid = Panel::new("grid <cells>")
            .layer(
                Shape::Cells {
                    origin: [0.0, 0.0],
                    cell: 0.2,
                    cells,
                },
                Style::cells(palette::CELLS),
            )
            .layer(
                Shape::Segments(vec![[[-1.0, 0.0], [1.0, 0.0]], [[0.0, -1.0], [0.0, 1.0]]]),
                Style::line(palette::SKELETON, 2.0),
            )
            .layer(
                Shape::Circles(vec![([0.0, 0.0], 0.5)]),
                Style::line(palette::CIRCLES, 1.0).dashed(),
            );
        Figure {
            panels: vec![points, grid],
            columns: 2,
            panel_px: 300,
        }
    }

    /// Straight (un-premultiplied) RGBA of a pixmap pixel.
    fn rgba(pm: &Pixmap, x: u32, y: u32) -> [u8; 4] {
        let c = pm.pixel(x, y).unwrap().demultiply();
        [c.red(), c.green(), c.blue(), c.alpha()]
    }

    fn px_of(lay: &Layout, panel: usize, p: Xy) -> (u32, u32) {
        let (x, y) = lay.project(lay.plot_origin(panel), p);
        (x as u32, y as u32)
    }

    #[test]
    fn png_two_panels() {
        let fig = two_panel_figure();
        let dir = scratch_dir("png");
        let path = dir.join("fig.png");
        write(&fig, &path).unwrap();
        let pm = Pixmap::load_png(&path).unwrap();
        let lay = Layout::new(&fig);
        assert_eq!(
            (u64::from(pm.width()), u64::from(pm.height())),
            (lay.width, lay.height)
        );
        assert_eq!(pm.width(), 2 * 300 + 3 * 8);

        // The red curve passes through (1, 0), (0, 1), (-1, 0), (0, -1).
        for p in [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]] {
            let (x, y) = px_of(&lay, 0, p);
            let [r, g, b, _] = rgba(&pm, x, y);
            assert!(
                r > 180 && g < 110 && b < 110,
                "not red at {p:?}: {r} {g} {b}"
            );
        }
        // Centre of the circle and a margin corner are white.
        for (x, y) in [px_of(&lay, 0, [0.0, 0.0]), px_of(&lay, 0, [-0.9, 0.9])] {
            assert_eq!(rgba(&pm, x, y), [255, 255, 255, 255], "at {x},{y}");
        }
        // y up: cells at row 4 (world y in [0.8, 1.0]) are near the top of
        // panel 1, which is the second column.
        let (x, y) = px_of(&lay, 1, [0.5, 0.9]);
        assert!(x > 300);
        let [r, g, b, _] = rgba(&pm, x, y);
        assert!(b > r && b > g, "cell not blue: {r} {g} {b}");
        let (xt, yt) = px_of(&lay, 1, [0.5, 0.7]);
        assert_eq!(rgba(&pm, xt, yt), [255, 255, 255, 255]);
        assert!(y < yt);
        // Skeleton segment along y = 0 is orange.
        let (x, y) = px_of(&lay, 1, [0.75, 0.0]);
        let [r, g, b, _] = rgba(&pm, x, y);
        assert!(
            r > 200 && g > 80 && b < 80,
            "segment not orange: {r} {g} {b}"
        );
        // The title band holds dark text pixels.
        let po = lay.panel_origin(0);
        let dark = (po.y as u32..(po.y + lay.band) as u32)
            .flat_map(|y| (po.x as u32..(po.x + 100.0) as u32).map(move |x| (x, y)))
            .filter(|&(x, y)| rgba(&pm, x, y)[0] < 100)
            .count();
        assert!(dark > 20, "no title pixels ({dark})");
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn svg_two_panels() {
        let fig = two_panel_figure();
        let dir = scratch_dir("svg");
        let path = dir.join("fig.SVG");
        write(&fig, &path).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        assert!(svg.starts_with("<svg"));
        assert!(svg.trim_end().ends_with("</svg>"));
        assert!(svg.contains(">input &amp; curve</text>"));
        assert!(svg.contains(">grid &lt;cells&gt;</text>"));
        assert_eq!(svg.matches("<svg").count(), svg.matches("</svg>").count());
        assert_eq!(svg.matches("<g").count(), svg.matches("</g>").count());
        assert!(svg.contains("stroke=\"#d62728\""));
        assert!(svg.contains("stroke-dasharray"));
        assert!(!svg.contains("NaN") && !svg.contains("inf"));
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn svg_many_points_use_one_path() {
        let fig = Figure {
            panels: vec![Panel::new("many").layer(
                Shape::Points(noisy_ellipse(
                    SVG_POINT_PATH_THRESHOLD + 1,
                    2.0,
                    1.0,
                    0.1,
                    3,
                )),
                Style::points(palette::POINTS, 1.2),
            )],
            ..Figure::default()
        };
        let mut out = Vec::new();
        write_svg_to(&fig, &mut out).unwrap();
        let svg = String::from_utf8(out).unwrap();
        assert!(!svg.contains("<circle"));
        assert_eq!(svg.matches("h0").count(), SVG_POINT_PATH_THRESHOLD + 1);
        assert!(svg.contains("stroke-linecap=\"round\""));
    }

    #[test]
    fn degenerate_inputs_do_not_panic() {
        let nan = f64::NAN;
        let inf = f64::INFINITY;
        let figures = [
            Figure::default(),
            Figure {
                panels: vec![Panel::new("")],
                columns: 5,
                panel_px: 0,
            },
            Figure {
                panels: vec![Panel::new("single").layer(
                    Shape::Points(vec![[3.0, 4.0]]),
                    Style::points(palette::POINTS, 2.0),
                )],
                ..Figure::default()
            },
            Figure {
                panels: vec![Panel::new("far").layer(
                    Shape::Points(vec![[1e300, -1e300], [-1e300, 1e300]]),
                    Style::points(palette::POINTS, 2.0),
                )],
                ..Figure::default()
            },
            Figure {
                panels: vec![Panel::new("vertical").layer(
                    Shape::Polyline {
                        points: vec![[1.0, 0.0], [1.0, 5.0]],
                        closed: false,
                    },
                    Style::line(palette::CURVE, 1.5),
                )],
                ..Figure::default()
            },
            Figure {
                panels: vec![
                    Panel::new("nan \u{3c3}\u{2013}\t\u{7}")
                        .layer(
                            Shape::Points(vec![[nan, 1.0], [inf, 0.0], [0.0, 0.0], [1.0, 1.0]]),
                            Style::points(palette::POINTS, 1.2),
                        )
                        .layer(
                            Shape::Polyline {
                                points: vec![[0.0, 0.0], [nan, nan], [1.0, 1.0], [1.0, 0.0]],
                                closed: true,
                            },
                            Style::line(palette::CURVE, 1.5)
                                .with_fill(palette::CELLS)
                                .with_markers(2.0),
                        )
                        .layer(
                            Shape::Cells {
                                origin: [nan, 0.0],
                                cell: 1.0,
                                cells: vec![[0, 0]],
                            },
                            Style::cells(palette::CELLS),
                        )
                        .layer(
                            Shape::Cells {
                                origin: [0.0, 0.0],
                                cell: 0.0,
                                cells: vec![[0, 0]],
                            },
                            Style::cells(palette::CELLS),
                        ),
                    Panel::new("more").layer(
                        Shape::Segments(vec![[[0.0, 0.0], [nan, 1.0]]]),
                        Style::line(palette::SKELETON, 1.5),
                    ),
                    Panel::new("circles").layer(
                        Shape::Circles(vec![
                            ([0.0, 0.0], nan),
                            ([inf, 0.0], 1.0),
                            ([0.0, 0.0], 0.0),
                        ]),
                        Style::line(palette::CIRCLES, 1.0).with_fill(palette::CELLS),
                    ),
                    Panel::new("only nan").layer(
                        Shape::Points(vec![[nan, nan]]),
                        Style::points(palette::POINTS, 1.2),
                    ),
                ],
                columns: 2,
                panel_px: 200,
            },
        ];
        let dir = scratch_dir("degenerate");
        for (i, fig) in figures.iter().enumerate() {
            let png = dir.join(format!("{i}.png"));
            write(fig, &png).unwrap();
            let pm = Pixmap::load_png(&png).unwrap();
            assert!(pm.width() > 0 && pm.height() > 0);
            write(fig, &dir.join(format!("{i}.svg"))).unwrap();
            let svg = std::fs::read_to_string(dir.join(format!("{i}.svg"))).unwrap();
            assert!(!svg.contains("NaN") && !svg.contains("inf"), "figure {i}");
            assert!(svg.trim_end().ends_with("</svg>"));
        }
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn errors() {
        let fig = Figure {
            panels: vec![Panel::new("huge")],
            columns: 1,
            panel_px: 20_000,
        };
        let err = render_pixmap(&fig).unwrap_err();
        assert!(matches!(err, RenderError::TooLarge { .. }), "{err}");
        assert!(err.to_string().contains("16384"));
        // A very elongated world box makes a tall panel.
        let tall = Figure {
            panels: vec![Panel::new("tall").layer(
                Shape::Points(vec![[0.0, 0.0], [0.0, 1.0e6]]),
                Style::points(palette::POINTS, 1.0),
            )],
            columns: 1,
            panel_px: 4000,
        };
        assert!(matches!(
            render_pixmap(&tall),
            Err(RenderError::TooLarge { .. })
        ));

        let dir = scratch_dir("errors");
        let err = write(&Figure::default(), &dir.join("fig.jpg")).unwrap_err();
        assert!(matches!(&err, RenderError::UnknownExtension(e) if e == "jpg"));
        let err = write(&Figure::default(), &dir.join("fig")).unwrap_err();
        assert!(matches!(err, RenderError::UnknownExtension(_)));
        let err = write(&Figure::default(), &dir.join("missing/fig.png")).unwrap_err();
        assert!(matches!(err, RenderError::Io(_)));
        assert!(std::error::Error::source(&err).is_some());
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn shared_transform_and_layout() {
        // Panel 0 holds x in [0, 1], panel 1 x in [9, 10]: one transform, so
        // the same world point lands at the same place within each panel.
        let fig = Figure {
            panels: vec![
                Panel::new("a").layer(
                    Shape::Points(vec![[0.0, 0.0], [1.0, 1.0]]),
                    Style::points(palette::POINTS, 1.0),
                ),
                Panel::new("b").layer(
                    Shape::Points(vec![[9.0, 0.0], [10.0, 1.0]]),
                    Style::points(palette::POINTS, 1.0),
                ),
                Panel::new("c"),
            ],
            columns: 2,
            panel_px: 400,
        };
        let lay = Layout::new(&fig);
        let (ax, ay) = lay.project(lay.plot_origin(0), [5.0, 0.5]);
        let (bx, by) = lay.project(lay.plot_origin(1), [5.0, 0.5]);
        assert!((bx - ax - (400.0 + GAP_PX)).abs() < 1e-9 && (ay - by).abs() < 1e-9);
        // Uniform scale, margin of 3% of the larger side (10): x0 = -0.3.
        assert!((lay.x0 + 0.3).abs() < 1e-9);
        assert!((lay.scale - 400.0 / 10.6).abs() < 1e-9);
        // World box 10.6 x 1.6 with the 1:8 aspect clamp.
        let plot_h = lay.plot_h();
        assert!((plot_h - ((10.0 / 8.0 + 0.6) * lay.scale).round()).abs() < 1e-9);
        // y up.
        let (_, y_low) = lay.project(lay.plot_origin(0), [0.0, 0.0]);
        let (_, y_high) = lay.project(lay.plot_origin(0), [0.0, 1.0]);
        assert!(y_high < y_low);
        // Two rows for three panels in two columns.
        assert_eq!(
            lay.height,
            (2.0 * (lay.panel_h + GAP_PX) + GAP_PX).ceil() as u64
        );
    }

    #[test]
    fn number_format() {
        let mut out = Vec::new();
        for v in [
            0.0,
            -0.0,
            1.0,
            -1.5,
            2.25,
            3.005,
            12.3456,
            -0.001,
            100.10,
            f64::NAN,
        ] {
            num(&mut out, v).unwrap();
            out.push(b' ');
        }
        assert_eq!(
            String::from_utf8(out).unwrap(),
            "0 0 1 -1.5 2.25 3.01 12.35 0 100.1 0 "
        );
    }

    #[test]
    fn curve_colors_are_distinct() {
        let colors: Vec<Rgba> = (0..40).map(palette::curve_color).collect();
        for (i, a) in colors.iter().enumerate() {
            assert_eq!(a[3], 255);
            for b in &colors[..i] {
                assert_ne!(a, b);
            }
        }
    }

    /// `cargo test --release -- --ignored million_points --nocapture`
    #[test]
    #[ignore = "timing; run in release"]
    fn million_points_png() {
        let fig = Figure {
            panels: vec![Panel::new("1M points").layer(
                Shape::Points(noisy_ellipse(1_000_000, 2.0, 1.0, 0.05, 11)),
                Style::points(palette::POINTS, DEFAULT_POINT_RADIUS_PX),
            )],
            columns: 1,
            panel_px: 1200,
        };
        let dir = scratch_dir("million");
        let t = std::time::Instant::now();
        write_png(&fig, &dir.join("m.png")).unwrap();
        let png = t.elapsed();
        let t = std::time::Instant::now();
        write_svg(&fig, &dir.join("m.svg")).unwrap();
        let svg = t.elapsed();
        let size = std::fs::metadata(dir.join("m.svg")).unwrap().len();
        println!(
            "1M points: PNG {png:?}, SVG {svg:?} ({} MB)",
            size / 1_000_000
        );
        assert!(png.as_secs_f64() < 2.0);
        std::fs::remove_dir_all(dir).unwrap();
    }

    /// Writes the demo figure to `$TMPDIR/render-demo.png` (and `.svg`).
    #[test]
    #[ignore = "writes a demo image for eyeballing"]
    fn demo() {
        let truth = ellipse(400, 2.0, 1.0);
        let cloud = noisy_ellipse(20_000, 2.0, 1.0, 0.06, 5);
        let cell = 0.1;
        let mut cells: Vec<[i64; 2]> = cloud
            .iter()
            .map(|p| [(p[0] / cell).floor() as i64, (p[1] / cell).floor() as i64])
            .collect();
        cells.sort_unstable();
        cells.dedup();
        let skeleton: Vec<[Xy; 2]> = truth.windows(2).step_by(8).map(|w| [w[0], w[1]]).collect();
        let fig = Figure {
            panels: vec![
                Panel::new("1. Input: 20000 noisy points (sigma=0.06)").layer(
                    Shape::Points(cloud.clone()),
                    Style::points(palette::POINTS, DEFAULT_POINT_RADIUS_PX),
                ),
                Panel::new("2. Occupancy grid, cell 0.1")
                    .layer(
                        Shape::Cells {
                            origin: [0.0, 0.0],
                            cell,
                            cells,
                        },
                        Style::cells(palette::CELLS),
                    )
                    .layer(
                        Shape::Circles(vec![([2.0, 0.0], 0.3)]),
                        Style::line(palette::CIRCLES, 1.0).dashed(),
                    )
                    .layer(
                        Shape::Segments(skeleton),
                        Style::line(palette::SKELETON, 1.5).with_markers(2.0),
                    ),
                Panel::new("3. Curve (red) vs truth (green, dashed)")
                    .layer(
                        Shape::Points(cloud),
                        Style::points(palette::with_alpha(palette::POINTS, 60), 1.0),
                    )
                    .layer(
                        Shape::Polyline {
                            points: ellipse(60, 2.02, 0.98),
                            closed: true,
                        },
                        Style::line(palette::CURVE, DEFAULT_LINE_WIDTH_PX).with_markers(2.0),
                    )
                    .layer(
                        Shape::Polyline {
                            points: truth,
                            closed: true,
                        },
                        Style::line(palette::TRUTH, 1.0).dashed(),
                    ),
                Panel::new("4. Orientation: arrow to +y, green dot at (+x, -y)")
                    .layer(
                        Shape::Polyline {
                            points: vec![
                                [0.0, -0.8],
                                [0.0, 0.8],
                                [-0.2, 0.5],
                                [0.2, 0.5],
                                [0.0, 0.8],
                            ],
                            closed: false,
                        },
                        Style::line(palette::curve_color(0), 2.0).with_markers(2.5),
                    )
                    .layer(
                        Shape::Points(vec![[1.5, -0.8]]),
                        Style::points(palette::TRUTH, 6.0),
                    ),
            ],
            columns: 2,
            panel_px: 480,
        };
        let path = std::env::temp_dir().join("render-demo.png");
        write(&fig, &path).unwrap();
        write(&fig, &path.with_extension("svg")).unwrap();
        println!("wrote {}", path.display());
    }
}

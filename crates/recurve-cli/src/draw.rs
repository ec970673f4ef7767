//! The figures of `recurve render`: input and result, and optionally every stage side by side
//! like the paper's Fig. 1.

use crate::render::{palette, Figure, Panel, Shape, Style, Xy};
use crate::stages_io::{get, FILES};
use anyhow::Result;
use recurve::stages::boundary::Boundaries;
use recurve::stages::bridge::Bridges;
use recurve::stages::components::Components;
use recurve::stages::medial_axis::Skeleton;
use recurve::stages::normalize::Transform;
use recurve::stages::projection::{CurveSet, InitialCurves};
use recurve::stages::prune::PrunedSkeleton;
use recurve::stages::smooth::SmoothedBoundaries;
use recurve::{Graph, Point, Polyline};
use std::path::Path;

fn xy(p: Point) -> Xy {
    [p.x, p.y]
}

fn points_layer(pts: &[Point]) -> (Shape, Style) {
    let r = if pts.len() > 20_000 { 0.8 } else { 1.4 };
    (
        Shape::Points(pts.iter().map(|&p| xy(p)).collect()),
        Style::points(palette::POINTS, r),
    )
}

fn curve_layers(panel: &mut Panel, curves: &[Polyline], width: f32) {
    for (i, c) in curves.iter().enumerate() {
        let color = if curves.len() == 1 {
            palette::CURVE
        } else {
            palette::curve_color(i)
        };
        panel.push(
            Shape::Polyline {
                points: c.points.iter().map(|&p| xy(p)).collect(),
                closed: c.closed,
            },
            Style::line(color, width),
        );
    }
}

fn truth_layers(panel: &mut Panel, truth: &[Polyline]) {
    for c in truth {
        panel.push(
            Shape::Polyline {
                points: c.points.iter().map(|&p| xy(p)).collect(),
                closed: c.closed,
            },
            Style::line(palette::with_alpha(palette::TRUTH, 200), 3.0),
        );
    }
}

fn graph_segments(g: &Graph, t: &Transform) -> Vec<[Xy; 2]> {
    g.edges
        .iter()
        .map(|e| {
            [
                xy(t.inverse(g.pos[e[0] as usize])),
                xy(t.inverse(g.pos[e[1] as usize])),
            ]
        })
        .collect()
}

fn set_polylines(set: &CurveSet, t: &Transform) -> Vec<Polyline> {
    set.curves
        .iter()
        .map(|c| {
            Polyline::new(
                c.verts
                    .iter()
                    .map(|&v| t.inverse(set.vertices[v as usize]))
                    .collect(),
                c.closed,
            )
        })
        .collect()
}

/// Builds the figure: one panel (points + curves), or with `stages`, one panel per stage.
pub fn figure(
    pts: &[Point],
    curves: &[Polyline],
    truth: &[Polyline],
    stages: Option<&Path>,
    width: u32,
) -> Result<Figure> {
    let mut panels = Vec::new();
    let (s, st) = points_layer(pts);
    if let Some(dir) = stages {
        let norm: serde_json::Value = get(dir, FILES[0])?;
        let t: Transform = serde_json::from_value(norm["transform"].clone())?;
        let grid: recurve::stages::grid::OccupancyGrid = get(dir, FILES[1])?;
        let comps: Components = get(dir, FILES[2])?;
        let bounds: Boundaries = get(dir, FILES[3])?;
        let smooth: SmoothedBoundaries = get(dir, FILES[4])?;
        let skel: Skeleton = get(dir, FILES[5])?;
        let pruned: PrunedSkeleton = get(dir, FILES[6])?;
        let initial: InitialCurves = get(dir, FILES[8])?;
        let fin: CurveSet = get(dir, FILES[9])?;
        let refit: CurveSet = get(dir, FILES[11])?;
        // Older stage directories have no bridges file.
        let bridges: Bridges = get(dir, FILES[12]).unwrap_or_default();
        let cell = t.inverse_len(grid.h);
        let origin = xy(t.inverse(grid.vertex_pos(0.0, 0.0)));

        panels.push(Panel::new(format!("input: {} points", pts.len())).layer(s.clone(), st));

        let mut p = Panel::new(format!(
            "grid d={} + segments ({} kept, {} removed), {} links",
            grid.depth,
            comps.segments.len(),
            comps.removed_segments,
            bridges.links.len()
        ));
        let occupied: Vec<[i64; 2]> = (0..grid.counts.len())
            .filter(|&c| grid.counts[c] > 0 && comps.labels[c] == 0)
            .map(|c| [(c % grid.nx) as i64, (c / grid.nx) as i64])
            .collect();
        p.push(
            Shape::Cells {
                origin,
                cell,
                cells: occupied,
            },
            Style::cells([150, 150, 150, 120]),
        );
        for seg in &comps.segments {
            let cells = seg
                .cells
                .iter()
                .map(|&c| [(c as usize % grid.nx) as i64, (c as usize / grid.nx) as i64])
                .collect();
            p.push(
                Shape::Cells {
                    origin,
                    cell,
                    cells,
                },
                Style::cells(palette::with_alpha(
                    palette::curve_color(seg.id as usize - 1),
                    150,
                )),
            );
        }
        for &(a, b) in &bridges.links {
            p.push(
                Shape::Polyline {
                    points: vec![xy(t.inverse(a)), xy(t.inverse(b))],
                    closed: false,
                },
                Style::line([160, 0, 0, 255], 1.5),
            );
        }
        panels.push(p);

        let mut p = Panel::new("contours: traced (grey), smoothed (red)");
        for sb in &bounds.segments {
            for c in std::iter::once(&sb.outer).chain(&sb.holes) {
                let pts = c
                    .verts
                    .iter()
                    .map(|v| xy(t.inverse(grid.vertex_pos(v[0] as f64, v[1] as f64))))
                    .collect();
                p.push(
                    Shape::Polyline {
                        points: pts,
                        closed: true,
                    },
                    Style::line([120, 120, 120, 255], 1.0),
                );
            }
        }
        for sp in &smooth.segments {
            for poly in &sp.polygons {
                let pts = poly.verts.iter().map(|&v| xy(t.inverse(v))).collect();
                let color = if poly.is_outer {
                    palette::CURVE
                } else {
                    [40, 90, 220, 255]
                };
                p.push(
                    Shape::Polyline {
                        points: pts,
                        closed: true,
                    },
                    Style::line(color, 1.2),
                );
            }
        }
        panels.push(p);

        let mut p = Panel::new(format!(
            "Voronoi skeleton: {} vertices",
            skel.vertex_count()
        ));
        for sk in &skel.segments {
            p.push(
                Shape::Segments(graph_segments(&sk.graph, &t)),
                Style::line(palette::SKELETON, 1.0),
            );
        }
        panels.push(p);

        let mut p = Panel::new(format!("pruned: {} vertices; paths", pruned.vertex_count()));
        for sk in &skel.segments {
            p.push(
                Shape::Segments(graph_segments(&sk.graph, &t)),
                Style::line([200, 200, 200, 255], 1.0),
            );
        }
        curve_layers(&mut p, &set_polylines(&initial.skeleton, &t), 1.6);
        panels.push(p);

        let mut p = Panel::new("circular projection: initial curves").layer(s.clone(), st);
        curve_layers(&mut p, &set_polylines(&initial.curves, &t), 1.4);
        panels.push(p);

        let mut p = Panel::new("local refit (9b)").layer(s.clone(), st);
        curve_layers(&mut p, &set_polylines(&refit, &t), 1.4);
        panels.push(p);

        let mut p = Panel::new(format!(
            "bilateral, corners, polish: {} curves (truth green)",
            fin.curves.len()
        ))
        .layer(s, st);
        truth_layers(&mut p, truth);
        curve_layers(&mut p, curves, 1.6);
        panels.push(p);
        return Ok(Figure {
            panels,
            columns: 4,
            panel_px: width.min(600),
        });
    }
    let mut p = Panel::new(format!("{} points, {} curves", pts.len(), curves.len())).layer(s, st);
    truth_layers(&mut p, truth);
    curve_layers(&mut p, curves, 1.8);
    panels.push(p);
    Ok(Figure {
        panels,
        columns: 1,
        panel_px: width,
    })
}

//! `recurve slice`: cut a 3D cloud into slabs along an axis, project each slab's points onto
//! the slice plane and reconstruct its contours (the reverse-engineering workflow of the
//! paper's Section 1), layers in parallel.

use crate::formats::{self, InputArgs};
use crate::PipelineArgs;
use anyhow::{bail, Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use recurve::io::{Axis, Layer, OutputFormat};
use recurve::{Pipeline, Point, Polyline};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

/// Layers cut when neither `--step` nor `--at` is given.
pub const DEFAULT_LAYERS: usize = 10;
/// Default slab thickness as a fraction of the layer spacing: half, so neighbouring slabs
/// never share points.
pub const DEFAULT_THICKNESS_FRACTION: f64 = 0.5;

fn parse_axis(s: &str) -> Result<Axis, String> {
    match s.to_ascii_lowercase().as_str() {
        "x" => Ok(Axis::X),
        "y" => Ok(Axis::Y),
        "z" => Ok(Axis::Z),
        _ => Err(format!("axis {s:?} is not x, y or z")),
    }
}

/// Arguments of `recurve slice`.
#[derive(clap::Args)]
pub struct SliceArgs {
    /// The 3D cloud: .ply, .las/.laz, .npy (N, 3), or text with x y z columns.
    cloud: PathBuf,
    #[command(flatten)]
    read: InputArgs,
    /// Output: .json (curves with their height "z"), .geojson (3D coordinates), .dxf (3D
    /// polylines at their elevation), .wkt (Z), .txt (x y z), or .svg (one file per layer,
    /// named OUT-NNN-zH.svg).
    #[arg(short, long)]
    output: PathBuf,
    /// Output format, when not the output file's extension.
    #[arg(long, value_parser = formats::parse_output_format)]
    format: Option<OutputFormat>,
    /// The axis to slice along.
    #[arg(long, default_value = "z", value_parser = parse_axis)]
    axis: Axis,
    /// Distance between layers; layers sit at the multiples of STEP inside the cloud
    /// (default: 10 layers evenly inside the cloud's extent).
    #[arg(long, conflicts_with = "at")]
    step: Option<f64>,
    /// Explicit layer heights, comma-separated.
    #[arg(long, value_delimiter = ',')]
    at: Option<Vec<f64>>,
    /// Slab thickness: points within THICKNESS/2 of a layer's height belong to it (default:
    /// half the layer spacing).
    #[arg(long)]
    thickness: Option<f64>,
    #[command(flatten)]
    pipeline: PipelineArgs,
    /// Worker threads (default: one per core, or RAYON_NUM_THREADS); layers run in parallel.
    /// The output does not depend on it.
    #[arg(long)]
    threads: Option<usize>,
}

/// One reconstructed layer.
pub struct SliceLayer {
    /// Height along the axis.
    pub height: f64,
    /// Points in the slab.
    pub points: usize,
    /// The curves (plane coordinates); empty when the layer could not be reconstructed.
    pub curves: Vec<Polyline>,
    /// Why the layer has no curves, if it failed.
    pub error: Option<String>,
    /// The layer's stage times (`None` where it failed).
    pub seconds: Option<recurve::pipeline::StageTimes>,
}

/// Layer heights and slab thickness for a cloud spanning `[lo, hi]` along the axis.
pub fn plan(
    lo: f64,
    hi: f64,
    step: Option<f64>,
    at: Option<&[f64]>,
    thickness: Option<f64>,
) -> Result<(Vec<f64>, f64)> {
    let (heights, spacing) = match (step, at) {
        (_, Some(at)) => {
            if at.is_empty() || at.iter().any(|h| !h.is_finite()) {
                bail!("--at needs finite heights");
            }
            let mut h = at.to_vec();
            h.sort_by(f64::total_cmp);
            let gap = h
                .windows(2)
                .map(|w| w[1] - w[0])
                .filter(|&g| g > 0.0)
                .fold(f64::INFINITY, f64::min);
            let gap = if gap.is_finite() {
                gap
            } else {
                (hi - lo) / DEFAULT_LAYERS as f64
            };
            (h, gap)
        }
        (Some(s), None) => {
            if !(s > 0.0) || !s.is_finite() {
                bail!("--step must be a positive number, got {s}");
            }
            let first = (lo / s).ceil();
            let last = (hi / s).floor();
            if last - first > 1e6 {
                bail!("--step {s} gives more than a million layers");
            }
            let h: Vec<f64> = (0..=((last - first).max(-1.0) + 1.0) as usize)
                .map(|k| (first + k as f64) * s)
                .filter(|&h| h <= hi)
                .collect();
            (h, s)
        }
        (None, None) => {
            let s = (hi - lo) / DEFAULT_LAYERS as f64;
            let h = (0..DEFAULT_LAYERS)
                .map(|k| lo + (k as f64 + 0.5) * s)
                .collect();
            (h, s)
        }
    };
    let t = thickness.unwrap_or(DEFAULT_THICKNESS_FRACTION * spacing);
    if !(t > 0.0) || !t.is_finite() {
        bail!("slab thickness must be positive (cloud extent {lo}..{hi}; give --thickness)");
    }
    Ok((heights, t))
}

/// Slices `cloud` and reconstructs every layer in parallel, ticking `bar` per layer.
pub fn slice_cloud(
    cloud: &[[f64; 3]],
    axis: Axis,
    heights: &[f64],
    thickness: f64,
    pipeline: &Pipeline,
    bar: &ProgressBar,
) -> Vec<SliceLayer> {
    // Sort once by height so each slab is a contiguous range found by binary search.
    let mut sorted: Vec<(f64, Point)> = cloud
        .iter()
        .map(|&p| (p[axis.index()], axis.project(p)))
        .collect();
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
    heights
        .par_iter()
        .map(|&h| {
            let a = sorted.partition_point(|p| p.0 < h - thickness / 2.0);
            let b = sorted.partition_point(|p| p.0 <= h + thickness / 2.0);
            let pts: Vec<Point> = sorted[a..b].iter().map(|p| p.1).collect();
            let (curves, error, seconds) = match pipeline.run(&pts) {
                Ok(rec) => (rec.curves, None, Some(rec.stats.seconds)),
                Err(e) => (Vec::new(), Some(e.to_string()), None),
            };
            bar.inc(1);
            SliceLayer {
                height: h,
                points: pts.len(),
                curves,
                error,
                seconds,
            }
        })
        .collect()
}

/// Runs `recurve slice`.
pub fn run(a: SliceArgs, quiet: bool) -> Result<()> {
    crate::init_threads(a.threads)?;
    let mut read = a.read.clone();
    read.max_points = Some(a.pipeline.max_points);
    let cloud = formats::read_cloud(&a.cloud, &read, true)?;
    if !cloud.has_z {
        tracing::warn!(
            "{}: the format has no third coordinate; every point is at height 0",
            a.cloud.display()
        );
    }
    let k = a.axis.index();
    let (lo, hi) = cloud
        .points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p[k]), hi.max(p[k]))
        });
    let (heights, thickness) = plan(lo, hi, a.step, a.at.as_deref(), a.thickness)?;
    tracing::info!(
        "{} layers along {} from {lo} to {hi}, slab thickness {thickness}",
        heights.len(),
        a.axis.name()
    );
    let format = formats::output_format(a.format, Some(&a.output))?;
    let bar = if quiet || !std::io::stderr().is_terminal() {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(heights.len() as u64).with_style(
            ProgressStyle::with_template("{bar:40} {pos}/{len} layers {elapsed_precise}")
                .context("progress bar template")?,
        )
    };
    let pipeline = Pipeline::new(a.pipeline.params());
    let layers = slice_cloud(&cloud.points, a.axis, &heights, thickness, &pipeline, &bar);
    bar.finish_and_clear();
    let in_slabs: usize = layers.iter().map(|l| l.points).sum();
    tracing::info!(
        "the slabs hold {in_slabs} of the {} points (points between slabs are not used)",
        cloud.points.len()
    );
    let mut failed = 0;
    for l in &layers {
        match &l.error {
            Some(e) => {
                failed += 1;
                tracing::warn!(
                    "layer {}={}: {} points, no curves: {e}",
                    a.axis.name(),
                    l.height,
                    l.points
                );
            }
            None => tracing::info!(
                "layer {}={}: {} points, {} curves",
                a.axis.name(),
                l.height,
                l.points,
                l.curves.len()
            ),
        }
    }
    if failed > 0 {
        tracing::warn!(
            "{failed} of {} layers gave no curves (too few points in the slab?)",
            layers.len()
        );
    }
    let out: Vec<Layer> = layers
        .iter()
        .map(|l| Layer {
            height: Some(l.height),
            axis: a.axis,
            curves: &l.curves,
        })
        .collect();
    if format == OutputFormat::Svg {
        if formats::is_stdout(&a.output) {
            bail!("SVG output is one file per layer: -o - (standard output) cannot hold it");
        }
        for (i, l) in out.iter().enumerate() {
            let path = layer_path(&a.output, i, a.axis, heights[i]);
            formats::write_layers(std::slice::from_ref(l), format, &path)?;
        }
        return Ok(());
    }
    formats::write_layers(&out, format, &a.output)
}

/// `OUT-NNN-zH.svg`: the file of layer `i` at height `h` when each layer has its own file.
pub fn layer_path(out: &Path, i: usize, axis: Axis, h: f64) -> PathBuf {
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "layer".into());
    let ext = out
        .extension()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "svg".into());
    out.with_file_name(format!("{stem}-{i:03}-{}{h}.{ext}", axis.name()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plans_steps_heights_and_thickness() {
        let (h, t) = plan(0.2, 3.1, Some(1.0), None, None).unwrap();
        assert_eq!(h, vec![1.0, 2.0, 3.0]);
        assert_eq!(t, 0.5);
        let (h, t) = plan(0.0, 10.0, None, Some(&[5.0, 1.0]), Some(0.1)).unwrap();
        assert_eq!(h, vec![1.0, 5.0]);
        assert_eq!(t, 0.1);
        let (h, _) = plan(0.0, 10.0, None, None, None).unwrap();
        assert_eq!(h.len(), DEFAULT_LAYERS);
        assert!(plan(0.0, 1.0, Some(-1.0), None, None).is_err());
        assert!(plan(0.0, 0.0, None, None, None).is_err());
    }

    #[test]
    fn slabs_hold_their_points_and_reconstruct_rings() {
        // Two rings of radius 1 and 2 at heights 0 and 5, 400 points each.
        let mut cloud = Vec::new();
        for (z, r) in [(0.0, 1.0), (5.0, 2.0)] {
            for k in 0..400 {
                let t = k as f64 * std::f64::consts::TAU / 400.0;
                let j = 0.01 * ((k * 7919) % 13) as f64 / 13.0;
                cloud.push([(r + j) * t.cos(), (r + j) * t.sin(), z + j]);
            }
        }
        let layers = slice_cloud(
            &cloud,
            Axis::Z,
            &[0.0, 5.0, 9.0],
            1.0,
            &Pipeline::new(recurve::Params::default()),
            &ProgressBar::hidden(),
        );
        assert_eq!(layers[0].points, 400);
        assert_eq!(layers[1].points, 400);
        assert_eq!(layers[2].points, 0);
        assert!(layers[2].error.is_some());
        for (l, r) in layers[..2].iter().zip([1.0, 2.0]) {
            assert_eq!(l.curves.len(), 1);
            assert!(l.curves[0].closed);
            for p in &l.curves[0].points {
                assert!((p.norm() - r).abs() < 0.05, "{}", p.norm());
            }
        }
    }
}

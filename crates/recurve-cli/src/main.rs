//! `recurve`: reconstruct curves from scattered 2D points, and look at the result.

mod bench;
mod draw;
mod synth_cmd;
// A small drawing toolkit; the current figures do not use every style and shape it offers.
#[allow(dead_code)]
mod render;
mod stages_io;

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use recurve::{Params, Pipeline, Point};
use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(Parser)]
#[command(
    name = "recurve",
    version,
    about = "Robust reconstruction of 2D curves from scattered noisy points"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Reconstruct curves from a point file (Wang et al. 2014).
    Reconstruct(ReconstructArgs),
    /// Draw the input points and the curves (and optionally every stage) to SVG or PNG.
    Render(RenderArgs),
    /// Score a reconstruction: Hausdorff and friends against a truth, fidelity to the points.
    Eval(EvalArgs),
    /// Generate a synthetic benchmark case (points.xy, truth.json, meta.json).
    Synth(synth_cmd::SynthArgs),
    /// Print the quality or speed benchmark table.
    Bench(bench::BenchArgs),
}

#[derive(clap::Args)]
struct EvalArgs {
    /// The reconstruction (JSON of `reconstruct`, or plain-text polylines).
    recon: PathBuf,
    /// Ground-truth curves (`truth.json`: `{"curves": [...], "corners": [...]}`).
    #[arg(long)]
    truth: Option<PathBuf>,
    /// The input points, for fidelity and coverage figures.
    #[arg(long)]
    points: Option<PathBuf>,
    /// The case's `meta.json` (noise level and outlier count, used to estimate inliers).
    #[arg(long)]
    meta: Option<PathBuf>,
    /// Print every metric as JSON instead of a table.
    #[arg(long)]
    json: bool,
}

#[derive(clap::Args)]
struct ReconstructArgs {
    /// Input points: text, one "x y" per line (spaces, tabs or one comma; '#' comments);
    /// '-' reads standard input.
    input: PathBuf,
    /// Output JSON file (standard output when omitted).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// d: grid cells per side of the unit box (derived from the point density when omitted).
    #[arg(long)]
    depth: Option<usize>,
    /// τ: segments with fewer cells are outliers (default max(3, round(0.07·d))).
    #[arg(long)]
    tau: Option<f64>,
    /// ξ: skeleton branches shorter than this many cells are pruned.
    #[arg(long, default_value_t = recurve::PruneParams::DEFAULT_BRANCH_LENGTH)]
    xi: f64,
    /// n: bilateral normal-filter passes.
    #[arg(long, default_value_t = recurve::FeatureParams::DEFAULT_NORMAL_ITERATIONS)]
    iterations: usize,
    /// Skip corner restoration (Stage 10b; not in the paper).
    #[arg(long)]
    no_corners: bool,
    /// Skip open-end extension (Stage 10b; not in the paper).
    #[arg(long)]
    no_end_extension: bool,
    /// Write every stage's output as its own JSON file into this directory.
    #[arg(long)]
    stages: Option<PathBuf>,
    /// Refuse inputs with more points than this (checked while reading).
    #[arg(long, default_value_t = recurve::GridParams::DEFAULT_MAX_POINTS)]
    max_points: usize,
    /// Refuse grids with more cells than this (checked before the grid is allocated).
    #[arg(long, default_value_t = recurve::GridParams::DEFAULT_MAX_CELLS)]
    max_cells: usize,
    /// Print the time and memory estimate and the point counts to standard error.
    #[arg(short, long)]
    verbose: bool,
}

#[derive(clap::Args)]
struct RenderArgs {
    /// The input points (as given to `reconstruct`).
    input: PathBuf,
    /// The result JSON of `reconstruct`.
    recon: PathBuf,
    /// Output picture: .svg or .png.
    #[arg(short, long)]
    output: PathBuf,
    /// Also draw every stage, from a directory written by `reconstruct --stages`.
    #[arg(long)]
    stages: Option<PathBuf>,
    /// Ground truth curves (JSON with a "curves" list) drawn in green under the result.
    #[arg(long)]
    truth: Option<PathBuf>,
    /// Width of one panel in pixels.
    #[arg(long, default_value_t = 600)]
    width: u32,
}

fn main() {
    let cli = Cli::parse();
    let r = match cli.command {
        Command::Reconstruct(a) => reconstruct(a),
        Command::Render(a) => render_cmd(a),
        Command::Eval(a) => eval_cmd(a),
        Command::Synth(a) => synth_cmd::run(a),
        Command::Bench(a) => bench::run(a),
    };
    if let Err(e) = r {
        eprintln!("recurve: error: {e:#}");
        std::process::exit(1);
    }
}

/// Reads a point file ('-' = standard input); errors name the file and line.
pub(crate) fn read_points(path: &Path) -> Result<Vec<Point>> {
    read_points_limited(path, recurve::GridParams::DEFAULT_MAX_POINTS)
}

/// [`read_points`] refusing more than `max_points` points while reading (the file is streamed,
/// so memory holds the points read so far, never the whole file).
pub(crate) fn read_points_limited(path: &Path, max_points: usize) -> Result<Vec<Point>> {
    use recurve::io::xy;
    let r = if path.as_os_str() == "-" {
        xy::read_points(std::io::stdin().lock(), max_points)
    } else {
        let f =
            std::fs::File::open(path).with_context(|| format!("cannot read {}", path.display()))?;
        xy::read_points(std::io::BufReader::new(f), max_points)
    };
    r.with_context(|| format!("{}", path.display()))
}

fn reconstruct(a: ReconstructArgs) -> Result<()> {
    let pts = read_points_limited(&a.input, a.max_points)?;
    if pts.is_empty() {
        bail!(
            "{}: no points (the file is empty or has only comments)",
            a.input.display()
        );
    }
    let mut params = Params::default()
        .with_xi(a.xi)
        .with_iterations(a.iterations)
        .with_max_points(a.max_points)
        .with_max_cells(a.max_cells);
    if let Some(d) = a.depth {
        params = params.with_depth(d);
    }
    if let Some(t) = a.tau {
        params = params.with_tau(t);
    }
    params.corners.restore_corners = !a.no_corners;
    params.corners.extend_ends = !a.no_end_extension;
    if a.verbose {
        // Before the run only the point count is known; the grid term follows with the result.
        let e = recurve::limits::estimate(pts.len(), 0, 0);
        eprintln!(
            "recurve: {}: {} points read; estimated {:.0} MiB and {:.1} s before the grid",
            a.input.display(),
            pts.len(),
            e.bytes / (1u64 << 20) as f64,
            e.seconds
        );
    }
    let rec = Pipeline::new(params)
        .run(&pts)
        .with_context(|| format!("reconstructing {}", a.input.display()))?;
    if a.verbose {
        let (e, s) = (&rec.stats.estimate, &rec.stats);
        eprintln!(
            "recurve: {}: {} points, grid {} x {}: estimated {:.0} MiB, {:.1} s; \
             {} outlier points dropped; {} curves in {:.2} s",
            a.input.display(),
            e.points,
            s.grid_nx,
            s.grid_ny,
            e.bytes / (1u64 << 20) as f64,
            e.seconds,
            s.outlier_points,
            s.curves,
            s.seconds.total
        );
    }
    if let Some(dir) = &a.stages {
        stages_io::write_stages(&rec, dir)?;
    }
    let json = recurve::io::json::to_json(&rec);
    match &a.output {
        Some(p) => {
            create_parent(p)?;
            std::fs::write(p, json + "\n")
                .with_context(|| format!("cannot write {}", p.display()))?
        }
        None => {
            let mut out = std::io::stdout().lock();
            writeln!(out, "{json}").context("writing standard output")?;
        }
    }
    Ok(())
}

fn render_cmd(a: RenderArgs) -> Result<()> {
    let pts = read_points(&a.input)?;
    let text = std::fs::read_to_string(&a.recon)
        .with_context(|| format!("cannot read {}", a.recon.display()))?;
    let curves = stages_io::read_curves(&text).with_context(|| format!("{}", a.recon.display()))?;
    let truth = match &a.truth {
        Some(p) => {
            let t = std::fs::read_to_string(p)
                .with_context(|| format!("cannot read {}", p.display()))?;
            stages_io::read_curves(&t).with_context(|| format!("{}", p.display()))?
        }
        None => Vec::new(),
    };
    let fig = draw::figure(&pts, &curves, &truth, a.stages.as_deref(), a.width)?;
    create_parent(&a.output)?;
    render::write(&fig, &a.output)
        .with_context(|| format!("cannot write {}", a.output.display()))?;
    Ok(())
}

/// Creates the directory an output file goes into, if needed.
fn create_parent(path: &Path) -> Result<()> {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => std::fs::create_dir_all(d)
            .with_context(|| format!("cannot create directory {}", d.display())),
        _ => Ok(()),
    }
}

fn read_text(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))
}

fn eval_cmd(a: EvalArgs) -> Result<()> {
    use recurve::metrics;
    let recon = metrics::parse_recon(&read_text(&a.recon)?)
        .with_context(|| format!("{}", a.recon.display()))?;
    let truth = match &a.truth {
        Some(p) => Some(
            metrics::load_truth_json(&read_text(p)?).with_context(|| format!("{}", p.display()))?,
        ),
        None => None,
    };
    let points = match &a.points {
        Some(p) => read_points(p)?,
        None => Vec::new(),
    };
    let info = match &a.meta {
        Some(p) => metrics::CaseInfo::from_meta_json(&read_text(p)?),
        None => metrics::CaseInfo::default(),
    };
    let report = metrics::evaluate(&recon, truth.as_ref(), &points, &info)
        .with_context(|| format!("scoring {}", a.recon.display()))?;
    let value = serde_json::to_value(&report).context("serializing the report")?;
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&value).context("serializing the report")?
        );
        return Ok(());
    }
    if let serde_json::Value::Object(map) = &value {
        for (k, v) in map {
            if k == "details" {
                continue;
            }
            match v {
                serde_json::Value::Number(n) if n.is_f64() => {
                    println!("{k:>20}: {:.6}", n.as_f64().unwrap_or(f64::NAN))
                }
                other => println!("{k:>20}: {other}"),
            }
        }
    }
    Ok(())
}

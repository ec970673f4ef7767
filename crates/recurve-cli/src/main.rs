//! `recurve`: reconstruct curves from scattered 2D points, and look at the result.

mod bench;
mod draw;
mod formats;
mod slice;
mod synth_cmd;
mod tune_cmd;
// A small drawing toolkit; the current figures do not use every style and shape it offers.
#[allow(dead_code)]
mod render;
mod stages_io;

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand};
use recurve::{Params, Pipeline, Point};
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
    /// More log output on standard error (-v info, -vv debug, -vvv trace).
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    verbose: u8,
    /// Errors only: no warnings, no progress bar.
    #[arg(short, long, global = true)]
    quiet: bool,
}

#[derive(Subcommand)]
enum Command {
    /// Reconstruct curves from a point file (Wang et al. 2014).
    Reconstruct(ReconstructArgs),
    /// Slice a 3D cloud into layers and reconstruct each layer's contours.
    Slice(slice::SliceArgs),
    /// Draw the input points and the curves (and optionally every stage) to SVG or PNG.
    Render(RenderArgs),
    /// Score a reconstruction: Hausdorff and friends against a truth, fidelity to the points.
    Eval(EvalArgs),
    /// Search d, τ, ξ, n for the values minimizing Hausdorff against a truth; compare with the
    /// default run.
    Tune(tune_cmd::TuneArgs),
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
    /// Input points: text (x y per line; spaces, tabs, commas or semicolons; '#' comments; a
    /// header line is skipped), .bin/.f64, .npy, .ply, .las/.laz, .geojson, .png/.jpg/.tif;
    /// '-' reads text from standard input.
    input: PathBuf,
    #[command(flatten)]
    read: formats::InputArgs,
    /// Output file: .json (the default; standard output when omitted), .svg, .geojson, .dxf,
    /// .wkt, .txt, or '-' for standard output (JSON, or the format of --format); repeat `-o`
    /// to write several formats from one run.
    #[arg(short, long)]
    output: Vec<PathBuf>,
    /// Output format, when not the (single) output file's extension: json, svg, geojson, dxf,
    /// wkt, text.
    #[arg(long, value_parser = formats::parse_output_format)]
    format: Option<recurve::io::OutputFormat>,
    #[command(flatten)]
    pipeline: PipelineArgs,
    /// Write every stage's output as its own JSON file into this directory.
    #[arg(long)]
    stages: Option<PathBuf>,
    /// Worker threads (default: one per core, or RAYON_NUM_THREADS). The output does not
    /// depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// Include the stage timings (`stats.seconds`) in the output; without it, the same input
    /// always gives byte-identical output.
    #[arg(long)]
    timings: bool,
    /// Print the estimates made from the data (spacing, gaps, background, noise width) and the
    /// parameters chosen from them, in words, to standard error; the same values are in the
    /// output's `params`.
    #[arg(long)]
    explain: bool,
}

/// The pipeline's parameters, as flags (shared by `reconstruct` and `slice`).
#[derive(clap::Args, Clone)]
pub(crate) struct PipelineArgs {
    /// d: grid cells per side of the unit box (derived from the point density when omitted).
    #[arg(long)]
    pub depth: Option<usize>,
    /// τ: segments with fewer cells are outliers (default max(3, round(0.07·d))).
    #[arg(long)]
    pub tau: Option<f64>,
    /// ξ: skeleton branches shorter than this many cells are pruned.
    #[arg(long, default_value_t = recurve::PruneParams::DEFAULT_BRANCH_LENGTH)]
    pub xi: f64,
    /// n: bilateral normal-filter passes.
    #[arg(long, default_value_t = recurve::FeatureParams::DEFAULT_NORMAL_ITERATIONS)]
    pub iterations: usize,
    /// Skip corner restoration (Stage 10b; not in the paper).
    #[arg(long)]
    pub no_corners: bool,
    /// Skip open-end extension (Stage 10b; not in the paper).
    #[arg(long)]
    pub no_end_extension: bool,
    /// Skip the ring model (Stage 13; not in the paper): keep the grid pipeline's curves even
    /// where one closed curve fitted to the points explains them better.
    #[arg(long)]
    pub no_ring: bool,
    /// Skip the finer-grid check (Stage 14; not in the paper): keep the density scan's `d`
    /// even where its curves leave points unexplained and a finer grid's explain them better.
    #[arg(long)]
    pub no_finer: bool,
    /// Skip the finer candidate's run (Stage 14a; not in the paper): keep the density scan's
    /// `d` even where a finer scale's pin-holes are within sampling error of the 1 % bound
    /// and its run's curves are the same and fit no worse, or differ and fit clearly better.
    #[arg(long)]
    pub no_finer_solid: bool,
    /// Skip the polish (Stage 10f; not in the paper): keep the vertices where the refit and
    /// the feature filter put them instead of moving them to local quadratic fits of the
    /// points.
    #[arg(long)]
    pub no_polish: bool,
    /// Skip the ridge split (Stage 2c; not in the paper): where the noise spans a cell or
    /// more, keep the first pass's band instead of emptying the cells between two bands'
    /// ridges and running again.
    #[arg(long)]
    pub no_ridge_split: bool,
    /// Skip the junction check (Stage 14b; not in the paper): among outliers, keep the
    /// density scan's `d` even where ends of open curves lie on other curves and a finer
    /// grid parts them.
    #[arg(long)]
    pub no_junction_check: bool,
    /// Refuse inputs with more points than this (checked while reading).
    #[arg(long, default_value_t = recurve::GridParams::DEFAULT_MAX_POINTS)]
    pub max_points: usize,
    /// Refuse grids with more cells than this (checked before the grid is allocated).
    #[arg(long, default_value_t = recurve::GridParams::DEFAULT_MAX_CELLS)]
    pub max_cells: usize,
}

impl PipelineArgs {
    /// The pipeline parameters these flags describe.
    pub(crate) fn params(&self) -> Params {
        let mut params = Params::default()
            .with_xi(self.xi)
            .with_iterations(self.iterations)
            .with_max_points(self.max_points)
            .with_max_cells(self.max_cells);
        if let Some(d) = self.depth {
            params = params.with_depth(d);
        }
        if let Some(t) = self.tau {
            params = params.with_tau(t);
        }
        params.corners.restore_corners = !self.no_corners;
        params.corners.extend_ends = !self.no_end_extension;
        params.ring.enabled = !self.no_ring;
        params.resolution.enabled = !self.no_finer;
        params.resolution.finer_solid = !self.no_finer_solid;
        params.polish.enabled = !self.no_polish;
        params.ridge.enabled = !self.no_ridge_split;
        params.junction.enabled = !self.no_junction_check;
        params
    }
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
    quiet_on_broken_pipe();
    let cli = Cli::parse();
    init_logging(cli.verbose, cli.quiet);
    let r = match cli.command {
        Command::Reconstruct(a) => reconstruct(a),
        Command::Slice(a) => slice::run(a, cli.quiet),
        Command::Render(a) => render_cmd(a),
        Command::Eval(a) => eval_cmd(a),
        Command::Tune(a) => tune_cmd::run(a),
        Command::Synth(a) => synth_cmd::run(a),
        Command::Bench(a) => bench::run(a),
    };
    if let Err(e) = r {
        if is_broken_pipe(&e) {
            std::process::exit(BROKEN_PIPE_EXIT);
        }
        eprintln!("recurve: error: {e:#}");
        std::process::exit(1);
    }
}

/// Exit status when the reader of standard output went away: 128 + SIGPIPE, what a shell
/// reports for a Unix tool killed by that signal.
const BROKEN_PIPE_EXIT: i32 = 141;

/// Whether `e` comes from writing to a pipe whose reader has gone.
fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

/// `recurve eval … | head -1` closes standard output early. Rust ignores SIGPIPE, so the next
/// `println!` panics ("failed printing to stdout: Broken pipe") with a backtrace. Unix tools
/// stop quietly there; so do we, with [`BROKEN_PIPE_EXIT`]. (Restoring the signal's default
/// action would need `unsafe`, which the workspace forbids.)
fn quiet_on_broken_pipe() {
    let default = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let payload = info.payload();
        let msg = payload
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| payload.downcast_ref::<&str>().copied())
            .unwrap_or("");
        if msg.starts_with("failed printing to stdout") && msg.contains("Broken pipe") {
            std::process::exit(BROKEN_PIPE_EXIT);
        }
        default(info);
    }));
}

/// Log lines on standard error: warnings by default, more with `-v`, errors only with `-q`.
fn init_logging(verbose: u8, quiet: bool) {
    let level = match (quiet, verbose) {
        (true, _) => tracing::Level::ERROR,
        (false, 0) => tracing::Level::WARN,
        (false, 1) => tracing::Level::INFO,
        (false, 2) => tracing::Level::DEBUG,
        _ => tracing::Level::TRACE,
    };
    tracing_subscriber::fmt()
        .with_max_level(level)
        .with_writer(std::io::stderr)
        .with_target(false)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .without_time()
        .init();
}

/// Reads a point file in the format its extension implies ('-' = text on standard input);
/// errors name the file and line.
pub(crate) fn read_points(path: &Path) -> Result<Vec<Point>> {
    formats::read_points(path, &formats::InputArgs::default())
}

/// Sets up the global thread pool with `n` threads (rayon's default when `None`).
pub(crate) fn init_threads(n: Option<usize>) -> Result<()> {
    if let Some(n) = n {
        if n == 0 {
            bail!("--threads must be at least 1");
        }
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .context("setting up the thread pool")?;
    }
    Ok(())
}

fn reconstruct(a: ReconstructArgs) -> Result<()> {
    init_threads(a.threads)?;
    use recurve::io::{Layer, OutputFormat};
    let mut read = a.read.clone();
    read.max_points = Some(a.pipeline.max_points);
    let pts = formats::read_points(&a.input, &read)?;
    // Before the run only the point count is known; the grid term follows with the result.
    let e = recurve::limits::estimate(pts.len(), 0, 0);
    tracing::info!(
        "{}: {} points read; estimated {:.0} MiB and {:.1} s before the grid",
        a.input.display(),
        pts.len(),
        e.bytes / (1u64 << 20) as f64,
        e.seconds
    );
    if a.format.is_some() && a.output.len() > 1 {
        bail!(
            "--format applies to a single output file; name each output's format by its extension"
        );
    }
    let outputs: Vec<(OutputFormat, &Path)> = a
        .output
        .iter()
        .map(|p| Ok((formats::output_format(a.format, Some(p))?, p.as_path())))
        .collect::<Result<_>>()?;
    if outputs.is_empty() && a.format.is_some_and(|f| f != OutputFormat::Json) {
        bail!("--format other than json needs an output (-o FILE, or -o - for standard output)");
    }
    if a.output.iter().filter(|p| formats::is_stdout(p)).count() > 1 {
        bail!("-o - (standard output) can be given once");
    }
    let rec = Pipeline::new(a.pipeline.params())
        .run(&pts)
        .with_context(|| format!("reconstructing {}", a.input.display()))?;
    {
        let (e, s) = (&rec.stats.estimate, &rec.stats);
        tracing::info!(
            "{}: {} points, grid {} x {}: estimated {:.0} MiB, {:.1} s; \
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
    if a.explain {
        eprint!("{}: {}", a.input.display(), rec.explain());
    }
    if let Some(dir) = &a.stages {
        stages_io::write_stages(&rec, dir)?;
    }
    let json = || recurve::io::json::to_json(&rec, a.timings) + "\n";
    if outputs.is_empty() {
        formats::write_bytes(json().as_bytes(), Path::new("-"))?;
    }
    for (format, p) in outputs {
        if format == OutputFormat::Json {
            formats::write_bytes(json().as_bytes(), p)?;
        } else {
            formats::write_layers(&[Layer::planar(&rec.curves)], format, p)?;
        }
    }
    // The process ends after this command: the kernel takes the memory back at exit, faster
    // than freeing the stage outputs and the points array by array (0.02–0.03 s of serial
    // tail at 4M points).
    std::mem::forget(rec);
    std::mem::forget(pts);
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

/// Reads a `truth.json`; errors name the file.
pub(crate) fn read_truth(path: &Path) -> Result<recurve::metrics::Truth> {
    recurve::metrics::load_truth_json(&read_text(path)?)
        .with_context(|| format!("{}", path.display()))
}

fn eval_cmd(a: EvalArgs) -> Result<()> {
    use recurve::metrics;
    let recon = metrics::parse_recon(&read_text(&a.recon)?)
        .with_context(|| format!("{}", a.recon.display()))?;
    let truth = a.truth.as_deref().map(read_truth).transpose()?;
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

//! `recurve tune`: search ⟨d, τ, ξ, n⟩ for the values that minimize Hausdorff against a truth,
//! and say how far the default run is from them; see [`recurve::tune`].

use anyhow::{Context, Result};
use recurve::tune::{self, Evaluation, TuneOptions, TuneReport};
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `recurve tune`.
#[derive(clap::Args)]
pub struct TuneArgs {
    /// Input points (any format `reconstruct` reads).
    input: PathBuf,
    #[command(flatten)]
    read: crate::formats::InputArgs,
    /// Ground-truth curves (`truth.json`: `{"curves": [...], "corners": [...]}`).
    #[arg(long)]
    truth: PathBuf,
    /// The default run, and every other candidate's remaining parameters (the searched ones
    /// are the starting point).
    #[command(flatten)]
    pipeline: crate::PipelineArgs,
    /// Rounds of coordinate descent at most (the search stops earlier after a round without
    /// improvement).
    #[arg(long, default_value_t = TuneOptions::DEFAULT_MAX_ROUNDS)]
    rounds: usize,
    /// Print the whole report (every run of the search) as JSON instead of a summary.
    #[arg(long)]
    json: bool,
    /// Worker threads (default: one per core, or RAYON_NUM_THREADS). The result does not
    /// depend on it.
    #[arg(long)]
    threads: Option<usize>,
}

/// Runs `recurve tune`.
pub fn run(a: TuneArgs) -> Result<()> {
    crate::init_threads(a.threads)?;
    let mut read = a.read.clone();
    read.max_points = Some(a.pipeline.max_points);
    let points = crate::formats::read_points(&a.input, &read)?;
    let truth = crate::read_truth(&a.truth)?;
    let options = TuneOptions::default().with_max_rounds(a.rounds);
    let t0 = Instant::now();
    let report = tune::tune(&points, &truth, &a.pipeline.params(), &options)
        .with_context(|| format!("tuning {} against {}", a.input.display(), a.truth.display()))?;
    if a.json {
        let text = serde_json::to_string_pretty(&report).context("serializing the report")?;
        println!("{text}");
        return Ok(());
    }
    println!("{}: {} points", a.input.display(), points.len());
    println!("default: {}", describe(&report.default));
    println!("best:    {}", describe(&report.best));
    println!("ratio:   {}", ratio_words(&report));
    println!(
        "runs:    {} in {} rounds{} ({} failed), {:.1} s",
        report.evaluations,
        report.rounds,
        if report.converged {
            ""
        } else {
            ", stopped at the bound (--rounds)"
        },
        report.failures,
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}

/// `d = 48 (automatic), τ = 3 (automatic), ξ = 5, n = 10: Hausdorff 0.005412, topology ok`.
pub fn describe(e: &Evaluation) -> String {
    let auto = |set: bool| if set { "" } else { " (automatic)" };
    let c = &e.candidate;
    let params = match &e.used {
        Some(u) => format!(
            "d = {}{}, τ = {}{}, ξ = {}, n = {}",
            u.depth,
            auto(c.depth.is_some()),
            u.tau,
            auto(c.tau.is_some()),
            u.xi,
            u.iterations
        ),
        None => format!(
            "d = {}, τ = {}, ξ = {}, n = {}",
            c.depth.map_or("automatic".into(), |d| d.to_string()),
            c.tau.map_or("automatic".into(), |t| t.to_string()),
            c.xi,
            c.iterations
        ),
    };
    let params = if c.polish {
        params
    } else {
        format!("{params}, polish off")
    };
    match (e.hausdorff, &e.error) {
        (Some(h), _) => format!(
            "{params}: Hausdorff {h:.6}, topology {}",
            match e.topology_ok {
                Some(true) => "ok",
                Some(false) => "wrong",
                None => "unknown",
            }
        ),
        (None, err) => format!(
            "{params}: failed ({})",
            err.as_deref().unwrap_or("no result")
        ),
    }
}

/// The default/best ratio in words.
fn ratio_words(r: &TuneReport) -> String {
    match r.ratio {
        Some(x) if r.best.index == r.default.index => {
            format!("{x:.3} (no candidate beat the default)")
        }
        Some(x) => format!("{x:.3} (default Hausdorff / best Hausdorff)"),
        None if r.default.hausdorff.is_none() => "- (the default run failed)".into(),
        None => "- (the best Hausdorff is 0)".into(),
    }
}

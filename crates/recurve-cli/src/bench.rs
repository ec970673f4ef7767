//! `recurve bench`: the benchmark tables of `BENCHMARKS.md`.
//!
//! - `recurve bench quality [--cases DIR] [--anchors FILE]` runs the default pipeline on every
//!   case folder of DIR (default: the shared benchmark next to the repository), scores it with
//!   `recurve::metrics` (the reference scorer's definitions) and prints a markdown table per case
//!   plus the aggregate lines of the reference suite runner (`shared/eval/suite.py`).
//! - `recurve bench speed [--sizes N,N,...]` generates a glyph-like shape (the bundled glyph
//!   "R" truth) with 2 % noise and 10 % outliers at each size, writes it as a text file, and
//!   times the whole command in a child process (read + parse + every stage + JSON write),
//!   printing time per stage, points per second, peak memory (the child's `VmHWM`) and the
//!   growth exponent fitted over the series.
//! - `recurve bench tune [--cases DIR]` runs `recurve tune` (see [`recurve::tune`]) on every
//!   case folder with a truth and prints, per case, the default and the tuned Hausdorff, their
//!   ratio and both parameter sets, then the share of cases within 1.25× of the optimum and the
//!   median ratio (the targets of issue 4).

use anyhow::{bail, Context, Result};
use recurve::metrics::{self, CaseInfo};
use recurve::{Params, Pipeline};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `recurve bench`.
#[derive(clap::Args)]
pub struct BenchArgs {
    #[command(subcommand)]
    what: What,
}

#[derive(clap::Subcommand)]
enum What {
    /// Quality table over benchmark case folders.
    Quality {
        /// Folder of case folders (each with points.xy, optional truth.json and meta.json).
        #[arg(long)]
        cases: Option<PathBuf>,
        /// `anchors.md` with other tools' Hausdorff per case, for a "best other" column.
        #[arg(long)]
        anchors: Option<PathBuf>,
    },
    /// Default vs tuned parameters over the benchmark case folders with a truth.
    Tune {
        /// Folder of case folders (each with points.xy and truth.json; the others are skipped).
        #[arg(long)]
        cases: Option<PathBuf>,
        /// Rounds of coordinate descent at most, per case.
        #[arg(long, default_value_t = recurve::tune::TuneOptions::DEFAULT_MAX_ROUNDS)]
        rounds: usize,
    },
    /// Speed table over synthetic inputs of growing size.
    Speed {
        /// Point counts (curve samples plus 10 % outliers).
        #[arg(long, value_delimiter = ',', default_values_t = [1_000usize, 10_000, 100_000, 1_000_000, 4_000_000])]
        sizes: Vec<usize>,
        /// Shape truth (JSON); default: the bundled glyph "R".
        #[arg(long)]
        shape: Option<PathBuf>,
        /// Timed runs per size and thread count; the fastest is reported (the machine is
        /// noisy).
        #[arg(long, default_value_t = 3)]
        repeat: usize,
        /// Thread counts to time (runs alternate between them, so their ratio is measured
        /// in one session); default: the child's default (RAYON_NUM_THREADS or one per
        /// core).
        #[arg(long, value_delimiter = ',')]
        threads: Vec<usize>,
    },
    /// Parse throughput (numbers per second) of the text and binary readers on a generated
    /// file of N points.
    Parse {
        /// Points in the generated file.
        #[arg(long, default_value_t = 1_000_000)]
        n: usize,
    },
    /// Slicing a cloud of N points into L layers vs reconstructing the same N points in one
    /// layer (issue 6: the first must take no longer than the second, plus reading).
    Slice {
        /// Points in the cloud.
        #[arg(long, default_value_t = 1_000_000)]
        n: usize,
        /// Layers.
        #[arg(long, default_value_t = 100)]
        layers: usize,
    },
    /// (internal) one timed run, printed as JSON: used by `speed` in a child process.
    #[command(hide = true)]
    SpeedOne {
        /// Input text file.
        input: PathBuf,
    },
}

/// Runs `recurve bench`.
pub fn run(a: BenchArgs) -> Result<()> {
    match a.what {
        What::Quality { cases, anchors } => quality(cases, anchors),
        What::Tune { cases, rounds } => tune_bench(cases, rounds),
        What::Speed {
            sizes,
            shape,
            repeat,
            threads,
        } => speed(&sizes, shape, repeat.max(1), &threads),
        What::SpeedOne { input } => speed_one(&input),
        What::Parse { n } => parse_bench(n),
        What::Slice { n, layers } => slice_bench(n, layers),
    }
}

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn default_cases() -> PathBuf {
    repo_root().join("../shared/data")
}

struct Row {
    case: String,
    points: usize,
    has_truth: bool,
    failed: bool,
    hausdorff: Option<f64>,
    topology_ok: Option<bool>,
    n_corners: usize,
    corner_recall: Option<f64>,
    coverage: Option<f64>,
    fid_median: Option<f64>,
    seconds: f64,
}

fn median(v: &mut [f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    })
}

fn mean(v: &[f64]) -> Option<f64> {
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

fn fmt(v: Option<f64>) -> String {
    v.map_or("-".into(), |x| format!("{x:.4}"))
}

fn read_anchors(path: &Path) -> Result<std::collections::HashMap<String, f64>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let mut out = std::collections::HashMap::new();
    for line in text.lines() {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        // | case | ... | best |  → first and last non-empty cells.
        if cells.len() > 3 {
            let (name, best) = (cells[1], cells[cells.len() - 2]);
            if let Ok(b) = best.parse::<f64>() {
                out.insert(name.to_string(), b);
            }
        }
    }
    Ok(out)
}

/// One benchmark case folder, read.
struct Case {
    name: String,
    points: Vec<recurve::Point>,
    info: CaseInfo,
    /// `None` without `truth.json`, or when `meta.json` says `"has_truth": false`.
    truth: Option<metrics::Truth>,
}

/// The case folders (those with a `points.xy`) of `dir`, sorted by name.
fn case_dirs(dir: &Path) -> Result<Vec<PathBuf>> {
    if !dir.is_dir() {
        bail!("{}: no such folder of cases", dir.display());
    }
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("cannot list {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join("points.xy").is_file())
        .collect();
    dirs.sort();
    Ok(dirs)
}

/// Reads a case folder as `shared/eval/score.py load_case` does.
fn load_case(d: &Path) -> Result<Case> {
    let name = d
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let points = crate::read_points(&d.join("points.xy"))?;
    let meta = std::fs::read_to_string(d.join("meta.json")).unwrap_or_default();
    let truth_path = d.join("truth.json");
    let truth = if metrics::meta_has_truth(&meta) && truth_path.is_file() {
        Some(crate::read_truth(&truth_path)?)
    } else {
        None
    };
    Ok(Case {
        name,
        points,
        info: CaseInfo::from_meta_json(&meta),
        truth,
    })
}

fn quality(cases: Option<PathBuf>, anchors: Option<PathBuf>) -> Result<()> {
    let dir = cases.unwrap_or_else(default_cases);
    let dirs = case_dirs(&dir)?;
    let anchors = match anchors {
        Some(p) => read_anchors(&p)?,
        None => {
            let p = dir.join("../anchors.md");
            if p.is_file() {
                read_anchors(&p)?
            } else {
                Default::default()
            }
        }
    };
    let mut rows = Vec::new();
    for d in &dirs {
        let Case {
            name,
            points: pts,
            info,
            truth,
        } = load_case(d)?;
        let t0 = Instant::now();
        let rec = Pipeline::new(Params::default()).run(&pts);
        let seconds = t0.elapsed().as_secs_f64();
        let mut row = Row {
            case: name,
            points: pts.len(),
            has_truth: truth.is_some(),
            failed: true,
            hausdorff: None,
            topology_ok: None,
            n_corners: truth.as_ref().map_or(0, |t| t.corners.len()),
            corner_recall: None,
            coverage: None,
            fid_median: None,
            seconds,
        };
        if let Ok(rec) = rec {
            if let Ok(r) = metrics::evaluate(&rec.curves, truth.as_ref(), &pts, &info) {
                row.failed = false;
                row.hausdorff = r.hausdorff;
                row.topology_ok = r.topology_ok;
                row.corner_recall = r.corner_recall;
                row.coverage = r.coverage;
                row.fid_median = r.fid_median;
            }
        }
        rows.push(row);
    }
    println!("| case | points | Hausdorff | topology | corner recall | time (s) | best other tool | beats it |");
    println!("|---|---|---|---|---|---|---|---|");
    for r in &rows {
        let best = anchors.get(&r.case).copied();
        let beats = match (r.hausdorff, best) {
            (Some(h), Some(b)) => {
                if h <= b {
                    "yes"
                } else {
                    "no"
                }
            }
            _ => "-",
        };
        println!(
            "| {} | {} | {} | {} | {} | {:.3} | {} | {} |",
            r.case,
            r.points,
            if r.failed {
                "FAIL".into()
            } else {
                fmt(r.hausdorff)
            },
            match r.topology_ok {
                Some(true) => "yes",
                Some(false) => "no",
                None => "-",
            },
            fmt(r.corner_recall),
            r.seconds,
            fmt(best),
            beats
        );
    }
    // The aggregate lines of suite.py.
    let truth_rows: Vec<&Row> = rows.iter().filter(|r| r.has_truth).collect();
    let mut hs: Vec<f64> = truth_rows.iter().filter_map(|r| r.hausdorff).collect();
    let h1: Vec<f64> = truth_rows
        .iter()
        .map(|r| {
            if r.failed {
                1.0
            } else {
                r.hausdorff.unwrap_or(1.0)
            }
        })
        .collect();
    let topo: Vec<f64> = truth_rows
        .iter()
        .map(|r| {
            if r.topology_ok == Some(true) {
                1.0
            } else {
                0.0
            }
        })
        .collect();
    let corner_rows: Vec<&&Row> = truth_rows
        .iter()
        .filter(|r| r.failed || r.n_corners > 0)
        .collect();
    let cr: Vec<f64> = corner_rows
        .iter()
        .map(|r| r.corner_recall.unwrap_or(0.0))
        .collect();
    let cov: Vec<f64> = rows.iter().filter_map(|r| r.coverage).collect();
    let mut fm: Vec<f64> = rows.iter().filter_map(|r| r.fid_median).collect();
    let mut times: Vec<f64> = rows.iter().map(|r| r.seconds).collect();
    let nb = rows
        .iter()
        .filter(|r| matches!((r.hausdorff, anchors.get(&r.case)), (Some(h), Some(b)) if h <= *b))
        .count();
    let na = rows
        .iter()
        .filter(|r| r.hausdorff.is_some() && anchors.contains_key(&r.case))
        .count();
    println!();
    println!("| metric | value |");
    println!("|---|---|");
    println!("| n_cases | {} |", rows.len());
    println!("| n_with_truth | {} |", truth_rows.len());
    println!(
        "| failures | {} |",
        rows.iter().filter(|r| r.failed).count()
    );
    println!("| median_hausdorff | {} |", fmt(median(&mut hs)));
    println!("| mean_hausdorff | {} |", fmt(mean(&hs)));
    println!("| mean_hausdorff_fail1 | {} |", fmt(mean(&h1)));
    println!("| topology_ok_rate | {} |", fmt(mean(&topo)));
    println!("| n_with_corners | {} |", corner_rows.len());
    println!("| corner_recall_mean | {} |", fmt(mean(&cr)));
    println!("| coverage_mean | {} |", fmt(mean(&cov)));
    println!("| fid_median_median | {} |", fmt(median(&mut fm)));
    println!("| total_time_s | {:.4} |", times.iter().sum::<f64>());
    println!("| median_time_s | {} |", fmt(median(&mut times)));
    println!("| beats the best other tool | {nb} of {na} |");
    Ok(())
}

/// `⟨d, τ, ξ, n⟩` a run used (and "no polish" when Stage 10f was off), `-` for a failed run.
fn paper_params(e: &recurve::tune::Evaluation) -> String {
    e.used.map_or("-".into(), |u| {
        let polish = if e.candidate.polish {
            ""
        } else {
            ", no polish"
        };
        format!("{}, {}, {}, {}{polish}", u.depth, u.tau, u.xi, u.iterations)
    })
}

fn show_ratio(r: Option<f64>) -> String {
    r.filter(|x| x.is_finite())
        .map_or("-".into(), |x| format!("{x:.3}"))
}

/// Within this ratio of the optimum a default counts as good (issue 4: on at least 90 % of the
/// cases).
const GOOD_RATIO: f64 = 1.25;

fn tune_bench(cases: Option<PathBuf>, rounds: usize) -> Result<()> {
    use recurve::tune::{tune, TuneOptions};
    let dir = cases.unwrap_or_else(default_cases);
    let options = TuneOptions::default().with_max_rounds(rounds);
    println!(
        "| case | points | default H | tuned H | ratio | ratio, d alone | \
         topology default / tuned | default ⟨d, τ, ξ, n⟩ | tuned ⟨d, τ, ξ, n⟩ | runs | rounds | \
         time (s) |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    let mut depth_ratios = Vec::new();
    let (mut ratios, mut runs, mut failures, mut skipped, mut bound) = (Vec::new(), 0, 0, 0, 0);
    let t_all = Instant::now();
    for d in case_dirs(&dir)? {
        let case = load_case(&d)?;
        let Some(truth) = &case.truth else {
            skipped += 1;
            continue;
        };
        let t0 = Instant::now();
        let r = tune(&case.points, truth, &Params::default(), &options)
            .with_context(|| format!("tuning {}", d.display()))?;
        let seconds = t0.elapsed().as_secs_f64();
        tracing::info!("{}: {} runs in {seconds:.1} s", case.name, r.evaluations);
        let depth_ratio = recurve::tune::ratio(&r.default, r.depth_only());
        let topo = |e: &recurve::tune::Evaluation| match e.topology_ok {
            Some(true) => "yes",
            Some(false) => "no",
            None => "-",
        };
        println!(
            "| {} | {} | {} | {} | {} | {} | {} / {} | {} | {} | {} | {}{} | {seconds:.1} |",
            case.name,
            case.points.len(),
            fmt(r.default.hausdorff),
            fmt(r.best.hausdorff),
            show_ratio(r.ratio),
            show_ratio(depth_ratio),
            topo(&r.default),
            topo(&r.best),
            paper_params(&r.default),
            paper_params(&r.best),
            if r.failures > 0 {
                format!("{} ({} failed)", r.evaluations, r.failures)
            } else {
                r.evaluations.to_string()
            },
            r.rounds,
            if r.converged { "" } else { " (bound)" },
        );
        ratios.push(r.ratio.unwrap_or(f64::INFINITY));
        depth_ratios.push(depth_ratio.unwrap_or(f64::INFINITY));
        runs += r.evaluations;
        failures += r.failures;
        bound += usize::from(!r.converged);
    }
    let good = ratios.iter().filter(|&&x| x <= GOOD_RATIO).count();
    let n = ratios.len();
    println!();
    println!("| metric | value |");
    println!("|---|---|");
    println!("| cases tuned | {n} ({skipped} without truth skipped) |");
    println!(
        "| ratio ≤ {GOOD_RATIO} | {good} of {n} ({:.0} %; target ≥ 90 %) |",
        100.0 * good as f64 / n.max(1) as f64
    );
    println!(
        "| median ratio | {} (target ≤ 1.1) |",
        show_ratio(median(&mut ratios))
    );
    println!(
        "| ratio ≤ {GOOD_RATIO}, d alone | {} of {n} |",
        depth_ratios.iter().filter(|&&x| x <= GOOD_RATIO).count()
    );
    println!(
        "| median ratio, d alone | {} |",
        show_ratio(median(&mut depth_ratios))
    );
    println!("| pipeline runs | {runs} ({failures} failed) |");
    println!("| searches stopped by the round bound | {bound} of {n} |");
    println!(
        "| total time (s) | {:.0} on {} threads |",
        t_all.elapsed().as_secs_f64(),
        rayon::current_num_threads()
    );
    Ok(())
}

/// Peak resident memory of this process in bytes (`VmHWM`), when the OS reports it.
fn peak_rss_bytes() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

fn speed_one(input: &Path) -> Result<()> {
    let t0 = Instant::now();
    let pts = crate::read_points(input)?;
    let parse = t0.elapsed().as_secs_f64();
    let rec = Pipeline::new(Params::default())
        .run(&pts)
        .with_context(|| format!("reconstructing {}", input.display()))?;
    let t1 = Instant::now();
    let json = recurve::io::json::to_json(&rec, true);
    let out = std::env::temp_dir().join(format!("recurve-bench-{}.json", std::process::id()));
    std::fs::write(&out, json).with_context(|| format!("cannot write {}", out.display()))?;
    let write = t1.elapsed().as_secs_f64();
    let _ = std::fs::remove_file(&out);
    let total = t0.elapsed().as_secs_f64();
    let v = serde_json::json!({
        "points": pts.len(),
        "parse": parse,
        "write": write,
        "total": total,
        "stages": rec.stats.seconds,
        "depth": rec.params.depth,
        "curves": rec.curves.len(),
        "peak_rss": peak_rss_bytes(),
    });
    println!("{v}");
    Ok(())
}

fn speed(sizes: &[usize], shape: Option<PathBuf>, repeat: usize, threads: &[usize]) -> Result<()> {
    use recurve::synth::{self, Outliers, Sampling, Shape, SynthParams};
    let shape_path = shape.unwrap_or_else(|| repo_root().join("examples/glyph-R/truth.json"));
    let text = std::fs::read_to_string(&shape_path)
        .with_context(|| format!("cannot read {}", shape_path.display()))?;
    let (curves, corners) =
        synth::truth_from_json(&text).with_context(|| format!("{}", shape_path.display()))?;
    let exe = std::env::current_exe().context("locating the recurve binary")?;
    let dir = std::env::temp_dir().join(format!("recurve-speed-{}", std::process::id()));
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    // `first_pass`: the whole first pass when Stage 2c ran a second one (the other stage
    // columns are then the second pass's); `resolution`: Stage 14's score and finer passes
    // (where one was kept, the stage columns are its own); `ridge_check` Stage 2c's unsplit
    // run; `junction` Stage 14b's finer passes (the same holds where one was kept);
    // `finer_solid` Stage 14a's run at the scan's finer candidate (likewise).
    let stage_names = [
        "first_pass",
        "normalize",
        "density",
        "grid",
        "bridge",
        "components",
        "boundary",
        "smooth",
        "skeleton",
        "prune",
        "partition",
        "projection",
        "refit",
        "feature",
        "corners",
        "gaps",
        "polygon",
        "interpolate",
        "polish",
        "untangle",
        "output",
        "finer_solid",
        "resolution",
        "doubled",
        "ring",
        "stray",
        "ridge_check",
        "junction",
    ];
    println!(
        "| points | threads | total (s) | parse | {} | write | Mpoints/s | peak MiB | bytes/point | d |",
        stage_names.join(" | ")
    );
    println!("|{}", "---|".repeat(9 + stage_names.len()));
    // `None`: the child's default thread count.
    let thread_counts: Vec<Option<usize>> = if threads.is_empty() {
        vec![None]
    } else {
        threads.iter().map(|&t| Some(t.max(1))).collect()
    };
    let mut series: Vec<Vec<(f64, f64)>> = vec![Vec::new(); thread_counts.len()];
    let mut ratios = Vec::new();
    for &n in sizes {
        let curve_n = ((n as f64) / 1.1).round() as usize;
        let case = synth::generate(&SynthParams {
            shape: Shape::Curves {
                curves: curves.clone(),
                corners: corners.clone(),
            },
            n: curve_n,
            noise: 0.02,
            outliers: Outliers::Count(n.saturating_sub(curve_n)),
            sampling: Sampling::Uniform,
            seed: 7,
        })
        .context("generating the benchmark input")?;
        let input = dir.join(format!("points-{n}.xy"));
        let mut text = String::with_capacity(case.points.len() * 40);
        for p in &case.points {
            text.push_str(&format!("{} {}\n", p.x, p.y));
        }
        std::fs::write(&input, text)
            .with_context(|| format!("cannot write {}", input.display()))?;
        // The fastest of `repeat` runs per thread count, the counts alternating run by run.
        let mut best: Vec<Option<serde_json::Value>> = vec![None; thread_counts.len()];
        for _ in 0..repeat {
            for (slot, t) in best.iter_mut().zip(&thread_counts) {
                let mut cmd = std::process::Command::new(&exe);
                cmd.args(["bench", "speed-one"]).arg(&input);
                if let Some(t) = t {
                    cmd.env("RAYON_NUM_THREADS", t.to_string());
                }
                let out = cmd.output().context("running the timed child")?;
                if !out.status.success() {
                    bail!("{}", String::from_utf8_lossy(&out.stderr));
                }
                let v: serde_json::Value =
                    serde_json::from_slice(&out.stdout).context("reading the child's report")?;
                let total = |v: &serde_json::Value| v["total"].as_f64().unwrap_or(f64::INFINITY);
                if slot.as_ref().is_none_or(|b| total(&v) < total(b)) {
                    *slot = Some(v);
                }
            }
        }
        let mut totals = Vec::new();
        for ((v, t), series) in best.iter().zip(&thread_counts).zip(&mut series) {
            let Some(v) = v else { continue };
            let total = v["total"].as_f64().unwrap_or(f64::NAN);
            let peak = v["peak_rss"].as_f64().unwrap_or(f64::NAN);
            let stages: Vec<String> = stage_names
                .iter()
                .map(|s| format!("{:.3}", v["stages"][s].as_f64().unwrap_or(f64::NAN)))
                .collect();
            let pts = v["points"].as_f64().unwrap_or(n as f64);
            println!(
                "| {} | {} | {:.3} | {:.3} | {} | {:.3} | {:.2} | {:.0} | {:.0} | {} |",
                v["points"],
                t.map_or("default".to_string(), |t| t.to_string()),
                total,
                v["parse"].as_f64().unwrap_or(f64::NAN),
                stages.join(" | "),
                v["write"].as_f64().unwrap_or(f64::NAN),
                pts / total / 1e6,
                peak / (1024.0 * 1024.0),
                peak / pts,
                v["depth"],
            );
            series.push((pts, total));
            totals.push(total);
        }
        if totals.len() >= 2 {
            ratios.push((n, totals[0] / totals[totals.len() - 1]));
        }
        let _ = std::fs::remove_file(&input);
    }
    let _ = std::fs::remove_dir(&dir);
    println!();
    println!("fastest of {repeat} runs per size and thread count");
    for (series, t) in series.iter().zip(&thread_counts) {
        if let Some(k) = growth_exponent(series) {
            println!(
                "growth exponent (time ∝ points^k, fitted from 10k points up), threads {}: k = {k:.2}",
                t.map_or("default".to_string(), |t| t.to_string()),
            );
        }
    }
    if let (Some(Some(a)), Some(Some(b))) = (thread_counts.first(), thread_counts.last()) {
        for (n, r) in ratios {
            println!("{n} points: {a}-thread time / {b}-thread time = {r:.2}x");
        }
    }
    Ok(())
}

/// Least-squares slope of log(time) against log(points) over `(points, seconds)`, from 10k
/// points on.
fn growth_exponent(series: &[(f64, f64)]) -> Option<f64> {
    let fit: Vec<(f64, f64)> = series
        .iter()
        .filter(|(n, _)| *n >= 9_000.0)
        .map(|&(n, t)| (n.ln(), t.ln()))
        .collect();
    if fit.len() < 2 {
        return None;
    }
    let k = fit.len() as f64;
    let mx = fit.iter().map(|p| p.0).sum::<f64>() / k;
    let my = fit.iter().map(|p| p.1).sum::<f64>() / k;
    let sxy: f64 = fit.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = fit.iter().map(|p| (p.0 - mx).powi(2)).sum();
    Some(sxy / sxx)
}

/// Repetitions of each timed parse (the best is reported).
const PARSE_REPEATS: usize = 5;

/// The bundled glyph "R" with 2 % noise and 10 % outliers, `n` points in all.
fn glyph_points(n: usize) -> Result<Vec<recurve::Point>> {
    use recurve::synth::{self, Outliers, Sampling, Shape, SynthParams};
    let path = repo_root().join("examples/glyph-R/truth.json");
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("cannot read {}", path.display()))?;
    let (curves, corners) =
        synth::truth_from_json(&text).with_context(|| format!("{}", path.display()))?;
    let curve_n = ((n as f64) / 1.1).round() as usize;
    Ok(synth::generate(&SynthParams {
        shape: Shape::Curves { curves, corners },
        n: curve_n,
        noise: 0.02,
        outliers: Outliers::Count(n.saturating_sub(curve_n)),
        sampling: Sampling::Uniform,
        seed: 7,
    })
    .context("generating the benchmark input")?
    .points)
}

fn best_of<T>(mut f: impl FnMut() -> Result<T>) -> Result<(f64, T)> {
    let mut best = f64::INFINITY;
    let mut out = None;
    for _ in 0..PARSE_REPEATS {
        let t = Instant::now();
        let v = f()?;
        best = best.min(t.elapsed().as_secs_f64());
        out = Some(v);
    }
    Ok((best, out.expect("at least one repetition")))
}

fn parse_bench(n: usize) -> Result<()> {
    use recurve::io::{binary, xy};
    let pts = glyph_points(n)?;
    let dir = std::env::temp_dir().join(format!("recurve-parse-{}", std::process::id()));
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let text_path = dir.join("points.xy");
    let mut text = String::with_capacity(pts.len() * 40);
    for p in &pts {
        text.push_str(&format!("{} {}\n", p.x, p.y));
    }
    std::fs::write(&text_path, &text).context("writing the text file")?;
    let bin_path = dir.join("points.f64");
    let pairs: Vec<[f64; 2]> = pts.iter().map(|p| [p.x, p.y]).collect();
    std::fs::write(&bin_path, binary::write_f64_pairs(&pairs)).context("writing the f64 file")?;
    let numbers = 2 * pts.len();
    println!("| reader ({} points, {numbers} numbers) | bytes | best of {PARSE_REPEATS} (s) | Mnumbers/s | MB/s |", pts.len());
    println!("|---|---|---|---|---|");
    let row = |name: &str, bytes: usize, secs: f64| {
        println!(
            "| {name} | {bytes} | {secs:.4} | {:.1} | {:.0} |",
            numbers as f64 / secs / 1e6,
            bytes as f64 / secs / 1e6
        )
    };
    let opts = xy::TextOptions::default();
    let (secs, t) = best_of(|| Ok(xy::parse_table(text.as_bytes(), &opts)?))?;
    if t.rows() != pts.len() {
        bail!("text parse read {} rows, wrote {}", t.rows(), pts.len());
    }
    row("text, parse only", text.len(), secs);
    // Baselines on the same text: the number parsers alone over whitespace-split tokens.
    let sum_with = |parse: &dyn Fn(&str) -> Option<f64>| -> Result<f64> {
        text.split_ascii_whitespace()
            .map(|t| parse(t).context("token is not a number"))
            .sum()
    };
    let (secs, _) = best_of(|| sum_with(&|t| t.parse::<f64>().ok()))?;
    row("baseline: std str::parse alone", text.len(), secs);
    let (secs, _) = best_of(|| sum_with(&|t| fast_float2::parse::<f64, _>(t).ok()))?;
    row("baseline: fast-float2 alone", text.len(), secs);
    let (secs, _) = best_of(|| {
        let b = std::fs::read(&text_path)?;
        Ok(xy::read_text(&b, "points.xy", &opts)?)
    })?;
    row("text, read file + parse", text.len(), secs);
    let (secs, p) = best_of(|| {
        let b = std::fs::read(&bin_path)?;
        Ok(binary::read_f64_pairs(&b, "points.f64")?)
    })?;
    if p.len() != pts.len() {
        bail!("f64 read {} points, wrote {}", p.len(), pts.len());
    }
    row("f64 pairs, read file + decode", 16 * pts.len(), secs);
    std::fs::remove_dir_all(&dir).ok();
    Ok(())
}

/// Stages listed in `bench slice`'s breakdown of the layers' time (the slowest first).
const SLICE_STAGES_SHOWN: usize = 8;

fn slice_bench(n: usize, layers: usize) -> Result<()> {
    use recurve::io::{Axis, InputFormat, ReadOptions};
    if layers == 0 {
        bail!("--layers must be at least 1");
    }
    let pts = glyph_points(n)?;
    // The cloud: the glyph stacked `layers` times, point k in layer k mod layers.
    let dir = std::env::temp_dir().join(format!("recurve-slice-{}", std::process::id()));
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let path = dir.join("cloud.xyz");
    let mut text = String::with_capacity(pts.len() * 50);
    for (k, p) in pts.iter().enumerate() {
        text.push_str(&format!("{} {} {}\n", p.x, p.y, (k % layers) as f64));
    }
    std::fs::write(&path, &text).context("writing the cloud")?;
    let t = Instant::now();
    let bytes = std::fs::read(&path).context("reading the cloud")?;
    let cloud = recurve::io::read_cloud(
        &bytes,
        "cloud.xyz",
        InputFormat::Text,
        &ReadOptions::default(),
        true,
    )?;
    let read_s = t.elapsed().as_secs_f64();
    let pipeline = Pipeline::new(Params::default());
    let t = Instant::now();
    let one = pipeline
        .run(&cloud.planar())
        .context("reconstructing one layer")?;
    let one_s = t.elapsed().as_secs_f64();
    let heights: Vec<f64> = (0..layers).map(|k| k as f64).collect();
    let t = Instant::now();
    let sliced = crate::slice::slice_cloud(
        &cloud.points,
        Axis::Z,
        &heights,
        0.5,
        &pipeline,
        &indicatif::ProgressBar::hidden(),
    );
    let slice_s = t.elapsed().as_secs_f64();
    let curves: usize = sliced.iter().map(|l| l.curves.len()).sum();
    let failed = sliced.iter().filter(|l| l.error.is_some()).count();
    println!(
        "| {} points, {layers} layers, {} threads | seconds | curves |",
        pts.len(),
        rayon::current_num_threads()
    );
    println!("|---|---|---|");
    println!("| read + parse the cloud | {read_s:.3} | |");
    println!(
        "| reconstruct all points in one layer | {one_s:.3} | {} |",
        one.curves.len()
    );
    println!("| slice into {layers} layers and reconstruct each | {slice_s:.3} | {curves} ({failed} layers failed) |");
    println!(
        "slice / one layer = {:.2}; target: slice <= one layer + read ({:.3} s) -> {}",
        slice_s / one_s,
        one_s + read_s,
        if slice_s <= one_s + read_s {
            "met"
        } else {
            "NOT met"
        }
    );
    // Where the layers' time went: each stage's wall time summed over the layers (the layers
    // run in parallel, so the sums add up to about the CPU time, not the wall time above).
    let mut sums: Vec<(String, f64)> = Vec::new();
    for times in sliced.iter().filter_map(|l| l.seconds.as_ref()) {
        let serde_json::Value::Object(map) = serde_json::to_value(times)? else {
            continue;
        };
        for (stage, v) in map {
            let v = v.as_f64().unwrap_or(0.0);
            match sums.iter_mut().find(|(s, _)| *s == stage) {
                Some(e) => e.1 += v,
                None => sums.push((stage, v)),
            }
        }
    }
    let total = sums.iter().find(|(s, _)| s == "total").map_or(0.0, |e| e.1);
    sums.retain(|(s, _)| s != "total");
    sums.sort_by(|a, b| b.1.total_cmp(&a.1));
    println!();
    println!("| stage (summed over the layers) | seconds | share of the layers' total |");
    println!("|---|---|---|");
    for (stage, v) in sums.iter().take(SLICE_STAGES_SHOWN) {
        println!(
            "| {stage} | {v:.3} | {:.0} % |",
            100.0 * v / total.max(f64::MIN_POSITIVE)
        );
    }
    println!("| all stages (`total`) | {total:.3} | |");
    std::fs::remove_dir_all(&dir).ok();
    Ok(())
}

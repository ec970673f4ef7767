//! `recurve synth`: write a synthetic benchmark case (`points.xy`, `truth.json`, `meta.json`)
//! in the format of the shared cases; see [`recurve::synth`].

use anyhow::{bail, Context, Result};
use recurve::synth::{self, Outliers, Sampling, Shape, SynthParams};
use std::path::{Path, PathBuf};

/// Arguments of `recurve synth`.
#[derive(clap::Args, Debug)]
pub struct SynthArgs {
    /// The truth: a built-in shape (ellipse, rectangle, star, gear, spiral, sine, concentric,
    /// crossing; case-insensitive), or the path of a truth.json (or of a case folder holding
    /// one) whose curves and corners are sampled.
    #[arg(value_name = "SHAPE")]
    pub shape: String,
    /// Output case folder (created; its points.xy, truth.json and meta.json are replaced).
    #[arg(short, long, value_name = "DIR")]
    pub output: PathBuf,
    /// Number of curve samples (outliers come on top).
    #[arg(short = 'n', long = "n", value_name = "N", default_value_t = SynthParams::DEFAULT_N)]
    pub n: usize,
    /// Gaussian noise σ per coordinate, as a fraction of the truth's bounding-box diagonal
    /// ("0.01") or as a percentage ("1%").
    #[arg(
        long,
        value_name = "F",
        default_value = "0.01",
        value_parser = parse_noise,
        allow_negative_numbers = true
    )]
    pub noise: f64,
    /// Outliers, uniform in the bounding box of the clean samples: a count ("500") or a
    /// percentage of N ("10%").
    #[arg(
        long,
        value_name = "K|P%",
        default_value = "0",
        value_parser = parse_outliers,
        allow_negative_numbers = true
    )]
    pub outliers: Outliers,
    /// Spacing of the curve samples along the curves: even, or with a density varying 10x.
    #[arg(long, value_enum, default_value_t = SamplingArg::Uniform)]
    pub sampling: SamplingArg,
    /// Seed of the random generator (the same arguments give the same case).
    #[arg(long, value_name = "S", default_value_t = SynthParams::DEFAULT_SEED)]
    pub seed: u64,
    /// Case name written to meta.json (default: {shape}_n{noise %}_o{outlier %}, "_nu"
    /// appended for non-uniform sampling; for a truth.json the shape is its folder's name).
    #[arg(long)]
    pub name: Option<String>,
}

/// `--sampling` values.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum SamplingArg {
    /// Evenly spaced by arc length.
    Uniform,
    /// Density varying smoothly 10x along each curve.
    #[value(alias = "non-uniform", alias = "nu")]
    Nonuniform,
}

impl From<SamplingArg> for Sampling {
    fn from(s: SamplingArg) -> Self {
        match s {
            SamplingArg::Uniform => Sampling::Uniform,
            SamplingArg::Nonuniform => Sampling::NonUniform,
        }
    }
}

fn parse_noise(s: &str) -> Result<f64, String> {
    let t = s.trim();
    let (num, scale) = match t.strip_suffix('%') {
        Some(p) => (p.trim(), 0.01),
        None => (t, 1.0),
    };
    let v: f64 = num
        .parse()
        .map_err(|_| "expected a fraction of the bbox diagonal (0.01) or a percentage (1%)")?;
    if !(v >= 0.0) || !v.is_finite() {
        return Err("the noise must be finite and non-negative".into());
    }
    Ok(v * scale)
}

fn parse_outliers(s: &str) -> Result<Outliers, String> {
    s.parse().map_err(|e: synth::SynthError| e.to_string())
}

/// Runs `recurve synth`.
pub fn run(a: SynthArgs) -> Result<()> {
    let (shape, truth_path) = resolve_shape(&a.shape)?;
    let params = SynthParams {
        shape,
        n: a.n,
        noise: a.noise,
        outliers: a.outliers,
        sampling: a.sampling.into(),
        seed: a.seed,
    };
    let mut case = synth::generate(&params).context("cannot generate the case")?;
    if let Some(path) = &truth_path {
        let base = base_name(path);
        case.meta.name = synth::case_name(
            &base,
            params.noise,
            case.meta.n_outliers,
            params.n,
            params.sampling,
        );
        case.meta.source = match sibling_source(path) {
            Some(src) => format!("recurve synth from the truth of {}: {src}", path.display()),
            None => format!("recurve synth from the truth of {}", path.display()),
        };
        case.meta.notes = case.meta.notes.replacen(
            "user-supplied truth curves",
            &format!("truth curves of {base}"),
            1,
        );
    }
    if let Some(name) = a.name {
        case.meta.name = name;
    }
    synth::write_case(&case, &a.output)
        .with_context(|| format!("cannot write the case to {}", a.output.display()))?;
    let closed = case.truth.iter().filter(|c| c.closed).count();
    println!(
        "{}: {} points ({} curve samples + {} outliers); truth: {} curve(s), {} closed, {} \
         open, {} corner(s) -> {}",
        case.meta.name,
        case.points.len(),
        params.n,
        case.meta.n_outliers,
        case.truth.len(),
        closed,
        case.truth.len() - closed,
        case.corners.len(),
        a.output.display()
    );
    Ok(())
}

/// A shape name, or a truth.json file (or a folder holding one) when the argument names one.
fn resolve_shape(arg: &str) -> Result<(Shape, Option<PathBuf>)> {
    let path = Path::new(arg);
    let file = if path.is_file() {
        Some(path.to_path_buf())
    } else if path.is_dir() && path.join("truth.json").is_file() {
        Some(path.join("truth.json"))
    } else {
        None
    };
    if let Some(file) = file {
        let text = std::fs::read_to_string(&file)
            .with_context(|| format!("cannot read {}", file.display()))?;
        let (curves, corners) =
            synth::truth_from_json(&text).with_context(|| format!("{}", file.display()))?;
        return Ok((Shape::Curves { curves, corners }, Some(file)));
    }
    match arg.parse::<Shape>() {
        Ok(shape) => Ok((shape, None)),
        Err(_) if path.is_dir() => {
            bail!("{arg}: this folder has no truth.json (SHAPE is a shape name or a truth.json)")
        }
        Err(_) if arg.contains(['/', '\\']) || arg.ends_with(".json") => {
            bail!("{arg}: no such file (SHAPE is a shape name or the path of a truth.json)")
        }
        Err(e) => Err(e).context("SHAPE is neither a shape name nor an existing truth.json"),
    }
}

/// The case name's stem for a truth file: its folder's name for `.../NAME/truth.json` (with a
/// shared case's `_n…_o…` suffix removed), the file stem otherwise.
fn base_name(path: &Path) -> String {
    let from_dir = path
        .file_name()
        .is_some_and(|f| f == "truth.json")
        .then(|| {
            path.canonicalize()
                .ok()
                .and_then(|p| p.parent().and_then(|d| d.file_name()).map(|d| d.to_owned()))
        })
        .flatten();
    let raw = match from_dir {
        Some(d) => d.to_string_lossy().into_owned(),
        None => path
            .file_stem()
            .map_or_else(|| "curves".into(), |s| s.to_string_lossy().into_owned()),
    };
    strip_case_suffix(&raw).to_string()
}

/// `glyph-R_n1_o50_nu` → `glyph-R`: drops everything from the first `_n<digit>`.
fn strip_case_suffix(name: &str) -> &str {
    let b = name.as_bytes();
    (0..b.len().saturating_sub(2))
        .find(|&i| b[i] == b'_' && b[i + 1] == b'n' && b[i + 2].is_ascii_digit())
        .filter(|&i| i > 0)
        .map_or(name, |i| &name[..i])
}

/// The `source` of the `meta.json` next to a truth file, if there is one.
fn sibling_source(truth: &Path) -> Option<String> {
    let meta = truth.parent()?.join("meta.json");
    let text = std::fs::read_to_string(meta).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    v.get("source")?.as_str().map(str::to_string)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_noise_and_outliers() {
        assert_eq!(parse_noise("0.02"), Ok(0.02));
        assert_eq!(parse_noise("2%"), Ok(0.02));
        assert!(parse_noise("-1").is_err());
        assert!(parse_noise("abc").is_err());
        assert_eq!(parse_outliers("500"), Ok(Outliers::Count(500)));
        assert_eq!(parse_outliers("10%"), Ok(Outliers::Fraction(0.1)));
        assert!(parse_outliers("0.1").unwrap_err().contains("10%"));
    }

    #[test]
    fn strips_shared_case_suffixes() {
        assert_eq!(
            strip_case_suffix("glyph-dejavusans-R_n1_o0"),
            "glyph-dejavusans-R"
        );
        assert_eq!(strip_case_suffix("rectangle_n1_o130_nu"), "rectangle");
        assert_eq!(strip_case_suffix("glyph-R"), "glyph-R");
        assert_eq!(
            strip_case_suffix("ellipse-sparse-114"),
            "ellipse-sparse-114"
        );
        assert_eq!(strip_case_suffix("_n1"), "_n1");
    }
}

//! Input and output format flags shared by `reconstruct`, `slice` and the other commands.

use anyhow::{bail, Context, Result};
use recurve::io::{self, Cloud, InputFormat, Layer, OutputFormat, ReadOptions};
use std::io::Read;
use std::path::Path;

fn parse_input_format(s: &str) -> Result<InputFormat, String> {
    InputFormat::from_name(s).ok_or_else(|| {
        let names: Vec<&str> = InputFormat::NAMES.iter().map(|(n, _)| *n).collect();
        format!("unknown input format {s:?} (one of {})", names.join(", "))
    })
}

pub(crate) fn parse_output_format(s: &str) -> Result<OutputFormat, String> {
    OutputFormat::from_name(s).ok_or_else(|| {
        let names: Vec<&str> = OutputFormat::NAMES.iter().map(|(n, _)| *n).collect();
        format!("unknown output format {s:?} (one of {})", names.join(", "))
    })
}

/// How to read the input file.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct InputArgs {
    /// Input format (default: from the extension; text when unknown): text, f64 (raw
    /// little-endian f64 pairs), npy, ply, las (LAS and LAZ), geojson, image (PNG/JPEG/TIFF).
    #[arg(long, value_parser = parse_input_format)]
    pub input_format: Option<InputFormat>,
    /// Text input: zero-based columns of x,y (and z for `slice`), e.g. `--columns 1,2`.
    #[arg(long, value_delimiter = ',')]
    pub columns: Option<Vec<usize>>,
    /// Image input: foreground threshold as a fraction of full brightness in [0, 1]
    /// (default: Otsu's threshold).
    #[arg(long)]
    pub threshold: Option<f64>,
    /// Image input: light pixels are the foreground (default: dark pixels, ink on paper).
    #[arg(long)]
    pub invert: bool,
    /// Refuse more points than this (set from `--max-points`, not a flag of its own).
    #[arg(skip)]
    pub max_points: Option<usize>,
}

/// Reads a point file ('-' = standard input, text unless `--input-format` says otherwise);
/// errors name the file (and line or offset). Skipped lines and records are logged.
pub fn read_cloud(path: &Path, a: &InputArgs, want_z: bool) -> Result<Cloud> {
    let input = load(path, a)?;
    let cloud = io::read_cloud(&input.bytes, &input.name, input.format, &input.opts, want_z)?;
    report(
        &input,
        cloud.header.as_deref(),
        cloud.skipped,
        cloud.points.len(),
    )?;
    Ok(cloud)
}

/// Reads planar points (a 3D cloud is projected onto x, y), as [`read_cloud`] does.
pub fn read_points(path: &Path, a: &InputArgs) -> Result<Vec<recurve::Point>> {
    let input = load(path, a)?;
    let c = io::read_planar(&input.bytes, &input.name, input.format, &input.opts)?;
    report(&input, c.header.as_deref(), c.skipped, c.points.len()).map(|()| c.points)
}

/// A point file's bytes, with its name for messages, its format and the read options.
struct Input {
    bytes: Vec<u8>,
    name: String,
    format: InputFormat,
    opts: ReadOptions,
}

fn load(path: &Path, a: &InputArgs) -> Result<Input> {
    let stdin = path.as_os_str() == "-";
    let bytes = if stdin {
        let mut b = Vec::new();
        std::io::stdin()
            .read_to_end(&mut b)
            .context("reading standard input")?;
        b
    } else {
        read_file(path).with_context(|| format!("cannot read {}", path.display()))?
    };
    let name = if stdin {
        "standard input".to_string()
    } else {
        path.display().to_string()
    };
    let format = a.input_format.unwrap_or(if stdin {
        InputFormat::Text
    } else {
        InputFormat::from_path(path)
    });
    let mut opts = ReadOptions::default();
    opts.columns = a.columns.clone();
    opts.max_points = a.max_points;
    opts.image.threshold = a.threshold;
    opts.image.invert = a.invert;
    Ok(Input {
        bytes,
        name,
        format,
        opts,
    })
}

/// The bytes of the file at `path`. A large regular file is read in parallel chunks (one
/// positioned read per chunk): one thread's copy of a 150 MB file out of the page cache took
/// 0.08 s, before the parser (parallel) could start. A file whose length changed meanwhile
/// is read again in one piece.
fn read_file(path: &Path) -> std::io::Result<Vec<u8>> {
    #[cfg(unix)]
    {
        use rayon::prelude::*;
        use std::os::unix::fs::FileExt;
        let file = std::fs::File::open(path)?;
        let meta = file.metadata()?;
        let threads = rayon::current_num_threads();
        if meta.is_file() && meta.len() >= PAR_READ_MIN_BYTES && threads > 1 {
            let len = usize::try_from(meta.len()).map_err(std::io::Error::other)?;
            let mut bytes = vec![0u8; len];
            let chunk = len.div_ceil(4 * threads);
            let read = bytes
                .par_chunks_mut(chunk)
                .enumerate()
                .try_for_each(|(k, part)| file.read_exact_at(part, (k * chunk) as u64));
            if read.is_ok() && file.metadata()?.len() == meta.len() {
                return Ok(bytes);
            }
        }
    }
    std::fs::read(path)
}

/// Files from this size on are read in parallel chunks by [`read_file`].
#[cfg(unix)]
const PAR_READ_MIN_BYTES: u64 = 8 << 20;

/// Logs what reading `input` skipped and found; no points is an error.
fn report(input: &Input, header: Option<&str>, skipped: usize, points: usize) -> Result<()> {
    let (name, format) = (&input.name, input.format);
    if let Some(h) = header {
        tracing::info!("{name}: skipped header line {h:?}");
    }
    if skipped > 0 {
        match format {
            InputFormat::Text => {
                tracing::info!("{name}: skipped {skipped} blank or comment lines")
            }
            _ => tracing::warn!("{name}: skipped {skipped} non-point records"),
        }
    }
    tracing::info!("{name}: {points} points ({format:?})");
    if points == 0 {
        bail!("{name}: no points (the file is empty or has only comments)");
    }
    Ok(())
}

/// The output format: `--format`, else the extension, else JSON.
pub fn output_format(flag: Option<OutputFormat>, path: Option<&Path>) -> Result<OutputFormat> {
    if let Some(f) = flag {
        return Ok(f);
    }
    match path {
        None => Ok(OutputFormat::Json),
        Some(p) if is_stdout(p) => Ok(OutputFormat::Json),
        Some(p) => match OutputFormat::from_path(p) {
            Some(f) => Ok(f),
            None => bail!(
                "{}: cannot tell the output format from the extension; use --format \
                 (json, svg, geojson, dxf, wkt, text)",
                p.display()
            ),
        },
    }
}

/// Whether the output path `p` is `-`: standard output, as the input `-` is standard input.
pub fn is_stdout(p: &Path) -> bool {
    p.as_os_str() == "-"
}

/// Writes layers of curves to `path` in `format` (standard output where `path` is `-`).
pub fn write_layers(layers: &[Layer], format: OutputFormat, path: &Path) -> Result<()> {
    write_bytes(&io::write_curves(layers, format)?, path)
}

/// Writes `bytes` to the file `path` (its folder created), or to standard output where
/// `path` is `-`.
pub fn write_bytes(bytes: &[u8], path: &Path) -> Result<()> {
    if is_stdout(path) {
        use std::io::Write;
        let mut out = std::io::stdout().lock();
        return out
            .write_all(bytes)
            .and_then(|()| out.flush())
            .context("writing standard output");
    }
    crate::create_parent(path)?;
    std::fs::write(path, bytes).with_context(|| format!("cannot write {}", path.display()))
}

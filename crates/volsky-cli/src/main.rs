//! `volsky`: render, view, probe and compare from the command line.
//!
//! Exit codes: 0 success, 1 runtime failure (no GPU, I/O), 2 bad input
//! (flags, scene file, images), each with a message naming what to fix.

mod bench;
mod probe;
mod render;
mod report;
mod sweep;
mod view;

use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;
use volsky::composite::{image_io, metrics};
use volsky::params::check_range;
use volsky::{Error, ParamError, Scene};

#[derive(Parser)]
#[command(name = "volsky", version, about = "Atmospheric scattering and volumetric light on the GPU")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene (the embedded default scene unless --scene is given).
    Render(Box<render::RenderArgs>),
    /// Evaluate the atmosphere model at one point, on the GPU and the CPU.
    #[command(subcommand)]
    Probe(probe::ProbeCommand),
    /// Compare two PNG or EXR images (A is the reference).
    Compare(CompareArgs),
    /// Time methods on one adapter and compare each with a converged reference.
    Bench(bench::BenchArgs),
    /// Score volsky against converged brute force over seeded random views.
    Sweep(sweep::SweepArgs),
    /// The interactive viewer: fly through a scene and change the light, the
    /// air and the fog live (or, with --frames, a scripted headless run).
    View(Box<view::ViewArgs>),
    /// Scene files: `--print-default` prints the embedded default scene as
    /// a complete TOML file (docs/SCENE.md describes every field).
    Scene(SceneArgs),
}

#[derive(Args)]
struct SceneArgs {
    /// Print the default scene, every field written, as TOML.
    #[arg(long)]
    print_default: bool,
}

#[derive(Args)]
struct CompareArgs {
    /// Reference image (PNG or EXR).
    a: PathBuf,
    /// Test image (PNG or EXR).
    b: PathBuf,
    /// Exposure applied to EXR radiance before FLIP and PSNR.
    #[arg(long, default_value_t = volsky::composite::metrics::COMPARISON_EXPOSURE, allow_negative_numbers = true)]
    exposure: f64,
    /// Print one JSON object instead of text (psnr_db is null for identical images).
    #[arg(long)]
    json: bool,
    /// Write the FLIP error map (magma colours) as a PNG.
    #[arg(long)]
    flip_map: Option<PathBuf>,
}

pub(crate) fn param(field: &str, value: impl ToString, allowed: &str) -> Error {
    Error::Param(ParamError { field: field.into(), value: value.to_string(), allowed: allowed.into() })
}

/// An output path must end in `.ext` (any case): the file is written after
/// the frame renders, so a wrong one must fail before it.
pub(crate) fn check_extension(flag: &str, path: &std::path::Path, ext: &str) -> Result<(), Error> {
    match path.extension().and_then(|e| e.to_str()) {
        Some(e) if e.eq_ignore_ascii_case(ext) => Ok(()),
        _ => Err(param(flag, path.display(), &format!("a file name ending in .{ext}"))),
    }
}

pub(crate) fn write_json(path: &std::path::Path, value: &serde_json::Value) -> Result<(), Error> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| Error::Output { path: path.display().to_string(), message: e.to_string() })?;
    }
    std::fs::write(path, serde_json::to_string_pretty(value).expect("JSON serialises"))
        .map_err(|e| Error::Output { path: path.display().to_string(), message: e.to_string() })
}

fn compare(args: CompareArgs) -> Result<(), Error> {
    check_range("--exposure", args.exposure, 1e-6, 1e6)?;
    let a = image_io::load_image(&args.a)?;
    let b = image_io::load_image(&args.b)?;
    if a.is_hdr != b.is_hdr {
        let kind = |hdr: bool| if hdr { "EXR radiance" } else { "PNG display values" };
        return Err(param(
            "B",
            args.b.display(),
            &format!("an image of the same kind as A, {} (B holds {})", kind(a.is_hdr), kind(b.is_hdr)),
        ));
    }
    let (m, map) = metrics::compare_with_map(&a, &b, args.exposure)?;
    if let Some(path) = &args.flip_map {
        let rgb = metrics::flip_map_magma(m.width, m.height, &map);
        let rgba: Vec<u8> = rgb.chunks_exact(3).flat_map(|p| [p[0], p[1], p[2], 255]).collect();
        image_io::write_png(path, m.width, m.height, &rgba)?;
    }
    if args.json {
        println!("{}", serde_json::to_string(&m).expect("metrics serialise"));
    } else {
        println!(
            "FLIP mean {:.5}  p99 {:.5}  PSNR {:.2} dB  max |diff| {:.4e}  NaN/Inf pixels {}",
            m.flip_mean, m.flip_p99, m.psnr_db, m.max_abs_diff, m.nan_inf_pixels
        );
    }
    Ok(())
}

fn scene(args: SceneArgs) -> Result<(), Error> {
    if !args.print_default {
        return Err(param("volsky scene", "(no flag)", "--print-default"));
    }
    println!("# volsky's default scene: every field, with its default (docs/SCENE.md).");
    print!("{}", Scene::default_scene().to_toml());
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Render(a) => render::run(*a),
        Command::Probe(p) => probe::run(p),
        Command::Compare(c) => compare(c),
        Command::Bench(b) => bench::run(b),
        Command::Sweep(s) => sweep::run(s),
        Command::Scene(s) => scene(s),
        Command::View(v) => view::run(*v),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("volsky: error: {e}");
            ExitCode::from(if e.is_user_input() { 2 } else { 1 })
        }
    }
}

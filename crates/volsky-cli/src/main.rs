//! `volsky`: render, probe and compare from the command line.
//!
//! Exit codes: 0 success, 1 runtime failure (no GPU, I/O), 2 bad input
//! (flags, scene file, images), each with a message naming what to fix.

use clap::{Args, Parser, Subcommand};
use serde_json::json;
use std::path::PathBuf;
use std::process::ExitCode;
use volsky::composite::{image_io, metrics};
use volsky::params::check_range;
use volsky::reference::atmosphere::{
    compute_optical_depth_to_top_atmosphere_boundary, transmittance_from_optical_depth, ExactTransmittance,
};
use volsky::reference::multiple_scattering::AtmosphereTables;
use volsky::reference::single_scattering::integrate_sky_ray;
use volsky::{Context, Error, Method, ParamError, RenderOptions, Renderer, Scene};

#[derive(Parser)]
#[command(name = "volsky", version, about = "Atmospheric scattering and volumetric light on the GPU")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene (the embedded default scene unless --scene is given).
    Render(Box<RenderArgs>),
    /// Evaluate the atmosphere model at one point, on the GPU and the CPU.
    #[command(subcommand)]
    Probe(ProbeCommand),
    /// Compare two PNG or EXR images (A is the reference).
    Compare(CompareArgs),
    /// Time methods on one adapter and compare each with a converged reference.
    Bench(BenchArgs),
    /// Score volsky against converged brute force over seeded random views.
    Sweep(SweepArgs),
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
struct SweepArgs {
    /// Random views to render.
    #[arg(long, default_value_t = 24)]
    views: u32,
    /// Seed of the views (the same seed gives the same views).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    #[arg(long, default_value_t = 320)]
    width: u32,
    #[arg(long, default_value_t = 180)]
    height: u32,
    /// Steps of the converged brute-force reference.
    #[arg(long, default_value_t = 512)]
    reference_steps: u32,
    /// Steps of the brute force scored beside volsky.
    #[arg(long, default_value_t = 128)]
    brute_steps: u32,
    /// Scene (embedded name or file) whose terrain, atmosphere and quality
    /// the views use (the default scene otherwise); its camera and sun are
    /// replaced.
    #[arg(long)]
    scene: Option<String>,
    /// Worst views to list with their render command lines.
    #[arg(long, default_value_t = 5)]
    worst: usize,
    /// Write every view's results as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
}

#[derive(Args)]
struct BenchArgs {
    /// Methods to time, comma-separated (brute, volsky).
    #[arg(long, default_value = "brute,volsky")]
    methods: String,
    /// Scenes to bench, comma-separated: embedded names (default, side-lit,
    /// sun-behind, horizon, high-altitude, high-sun) or scene files.
    #[arg(long, alias = "scene", default_value = "default,side-lit,sun-behind,horizon,high-altitude,high-sun")]
    scenes: String,
    #[arg(long, default_value_t = 1920)]
    width: u32,
    #[arg(long, default_value_t = 1080)]
    height: u32,
    /// Timed frames per configuration, interleaved round-robin with the
    /// scene's other configurations (and its equal-quality brute force),
    /// after the frame that measured its quality, which is its warm-up; the
    /// median is reported.
    #[arg(long, default_value_t = 5)]
    frames: u32,
    /// Steps of the converged brute-force reference that FLIP is measured against.
    #[arg(long, default_value_t = 512)]
    reference_steps: u32,
    /// Brute-force step counts to search, cheapest first, for the first one at
    /// least as good as volsky on each scene (equal quality); empty to skip.
    /// The search stops there: the step count below it is the one that fell
    /// short. Counts from --reference-steps up are skipped. About 12 % apart
    /// from 128 up, so that brute force is not charged much more than it needs.
    #[arg(long, default_value = "8,12,16,24,32,48,64,80,96,112,128,144,160,176,192,224,256,320,384,448")]
    equal_quality_steps: String,
    /// Write the results as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
}

#[derive(Args)]
struct RenderArgs {
    /// Scene: an embedded name (default, side-lit, sun-behind, horizon,
    /// high-altitude, high-sun) or a scene file (TOML); see
    /// crates/volsky/src/params/default_scene.toml.
    #[arg(long)]
    scene: Option<String>,
    /// Volumetric method: volsky (epipolar sampling with min-max trees) or brute.
    #[arg(long, default_value = "volsky")]
    method: String,
    /// Image width in pixels (output.width).
    #[arg(long)]
    width: Option<u32>,
    /// Image height in pixels (output.height).
    #[arg(long)]
    height: Option<u32>,
    /// Sun elevation above the horizon, degrees.
    #[arg(long, allow_negative_numbers = true)]
    sun_elevation_deg: Option<f64>,
    /// Sun compass azimuth (clockwise from north), degrees.
    #[arg(long, allow_negative_numbers = true)]
    sun_azimuth_deg: Option<f64>,
    /// Camera position X,Y,Z in metres (east, north, up).
    #[arg(long, allow_hyphen_values = true)]
    camera_pos: Option<String>,
    /// Camera height above the ground at its x, y in metres (camera.agl_m);
    /// replaces the z of --camera-pos.
    #[arg(long, allow_negative_numbers = true)]
    camera_agl_m: Option<f64>,
    /// Camera heading (clockwise from north), degrees.
    #[arg(long, allow_negative_numbers = true)]
    camera_yaw_deg: Option<f64>,
    /// Single scattering alone (atmosphere.multiple_scattering = false).
    #[arg(long)]
    single_scattering: bool,
    /// Camera pitch above the horizontal, degrees.
    #[arg(long, allow_negative_numbers = true)]
    camera_pitch_deg: Option<f64>,
    /// Camera roll about the view direction, clockwise as the camera sees
    /// it, degrees.
    #[arg(long, allow_negative_numbers = true)]
    camera_roll_deg: Option<f64>,
    /// Vertical field of view, degrees.
    #[arg(long, allow_negative_numbers = true)]
    fov_deg: Option<f64>,
    /// Brute force's ray-march steps per pixel (quality.steps; --method
    /// brute only).
    #[arg(long)]
    steps: Option<u32>,
    /// The far level's ray-march steps (quality.far_steps; --method volsky).
    #[arg(long)]
    far_steps: Option<u32>,
    /// Sun shadow-map size in texels (quality.shadow_map_size).
    #[arg(long)]
    shadow_map_size: Option<u32>,
    /// Tone curve (output.tonemap): aces or clamp.
    #[arg(long)]
    tonemap: Option<String>,
    /// Epipolar slices of the far level (quality.slices; 0 = auto).
    #[arg(long)]
    slices: Option<u32>,
    /// Samples per epipolar slice (quality.samples_per_slice; 0 = auto).
    #[arg(long)]
    samples_per_slice: Option<u32>,
    /// Fixed exposure, a factor on radiance (output.exposure); default: auto
    /// exposure from the frame's log-average luminance.
    #[arg(long, allow_negative_numbers = true, conflicts_with_all = ["exposure_ev100", "auto_exposure"])]
    exposure: Option<f64>,
    /// A physical camera's exposure value at ISO 100 (output.exposure_ev100;
    /// sunny 16 is about 15).
    #[arg(long, allow_negative_numbers = true, conflicts_with = "auto_exposure")]
    exposure_ev100: Option<f64>,
    /// Auto exposure even where the scene file fixes one.
    #[arg(long)]
    auto_exposure: bool,
    /// Auto exposure's compensation in EV, positive brightens
    /// (output.exposure_compensation_ev).
    #[arg(long, allow_negative_numbers = true)]
    exposure_compensation_ev: Option<f64>,
    /// sRGB PNG output.
    #[arg(short = 'o', long = "output", default_value = "out/default.png")]
    output: PathBuf,
    /// Linear radiance (W m^-2 sr^-1 nm^-1) as OpenEXR.
    #[arg(long)]
    exr: Option<PathBuf>,
    /// Per-pass GPU timings and frame facts as JSON.
    #[arg(long)]
    stats_json: Option<PathBuf>,
    /// Far-level debug view over the image (method volsky): epipolar (slices,
    /// samples by kind: green initial, red refined, blue interpolated; yellow
    /// fallback pixels) or tree (deciding tree level: red leaves .. blue root).
    #[arg(long)]
    debug: Option<String>,
}

#[derive(Subcommand)]
enum ProbeCommand {
    /// Transmittance from a point to the top of the atmosphere.
    Transmittance {
        /// Altitude above the ground, metres.
        #[arg(long, allow_negative_numbers = true)]
        altitude_m: f64,
        /// Cosine of the view zenith angle.
        #[arg(long, allow_negative_numbers = true)]
        mu: f64,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Sky radiance of the default atmosphere (no sun disk), W m^-2 sr^-1 nm^-1.
    Sky {
        /// Altitude above the ground, metres.
        #[arg(long, allow_negative_numbers = true)]
        altitude_m: f64,
        /// Sun zenith angle, degrees (90 is on the horizon).
        #[arg(long, allow_negative_numbers = true)]
        sun_zenith_deg: f64,
        /// View zenith angle, degrees (0 looks straight up).
        #[arg(long, allow_negative_numbers = true)]
        view_zenith_deg: f64,
        /// View azimuth measured from the sun's azimuth, degrees.
        #[arg(long, allow_negative_numbers = true)]
        view_azimuth_deg: f64,
        /// Single scattering alone; without it, single plus multiple scattering.
        #[arg(long)]
        single_scattering: bool,
        /// Ray-march steps.
        #[arg(long, default_value_t = 256)]
        steps: u32,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Irradiance on a horizontal surface from the sun and from the sky,
    /// W m^-2 nm^-1: the GPU's tables against the CPU twin's.
    Irradiance {
        /// Altitude above the ground, metres.
        #[arg(long, allow_negative_numbers = true)]
        altitude_m: f64,
        /// Sun zenith angle, degrees (90 is on the horizon).
        #[arg(long, allow_negative_numbers = true)]
        sun_zenith_deg: f64,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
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

fn param(field: &str, value: impl ToString, allowed: &str) -> Error {
    Error::Param(ParamError { field: field.into(), value: value.to_string(), allowed: allowed.into() })
}

fn parse_camera_pos(s: &str) -> Result<[f64; 3], Error> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let bad = || param("--camera-pos", s, "three comma-separated numbers in metres, e.g. 0,-16000,1800");
    if parts.len() != 3 {
        return Err(bad());
    }
    let mut v = [0.0; 3];
    for (slot, p) in v.iter_mut().zip(parts) {
        *slot = p.parse::<f64>().map_err(|_| bad())?;
    }
    Ok(v)
}

/// An output path must end in `.ext` (any case): the file is written after
/// the frame renders, so a wrong one must fail before it.
fn check_extension(flag: &str, path: &std::path::Path, ext: &str) -> Result<(), Error> {
    match path.extension().and_then(|e| e.to_str()) {
        Some(e) if e.eq_ignore_ascii_case(ext) => Ok(()),
        _ => Err(param(flag, path.display(), &format!("a file name ending in .{ext}"))),
    }
}

fn write_json(path: &std::path::Path, value: &serde_json::Value) -> Result<(), Error> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| Error::Output { path: path.display().to_string(), message: e.to_string() })?;
    }
    std::fs::write(path, serde_json::to_string_pretty(value).expect("JSON serialises"))
        .map_err(|e| Error::Output { path: path.display().to_string(), message: e.to_string() })
}

fn render(args: RenderArgs) -> Result<(), Error> {
    let mut scene = match &args.scene {
        Some(name) => Scene::named_or_file(name)?,
        None => Scene::default_scene(),
    };
    let method = Method::parse(&args.method)?;
    let debug = match &args.debug {
        Some(d) => volsky::far::DebugView::parse(d)?,
        None => volsky::far::DebugView::None,
    };
    if let Some(w) = args.width {
        scene.output.width = w;
    }
    if let Some(h) = args.height {
        scene.output.height = h;
    }
    if let Some(e) = args.sun_elevation_deg {
        scene.sun.elevation_deg = e;
    }
    if let Some(a) = args.sun_azimuth_deg {
        scene.sun.azimuth_deg = a;
    }
    if let Some(p) = &args.camera_pos {
        scene.camera.position_m = parse_camera_pos(p)?;
    }
    if let Some(h) = args.camera_agl_m {
        scene.camera.agl_m = Some(h);
    }
    if let Some(y) = args.camera_yaw_deg {
        scene.camera.yaw_deg = y;
    }
    if args.single_scattering {
        scene.atmosphere.multiple_scattering = false;
    }
    if let Some(p) = args.camera_pitch_deg {
        scene.camera.pitch_deg = p;
    }
    if let Some(f) = args.fov_deg {
        scene.camera.fov_y_deg = f;
    }
    if let Some(s) = args.steps {
        if method != Method::Brute {
            return Err(param("--steps", s, "only with --method brute (the far level's steps are --far-steps)"));
        }
        scene.quality.steps = s;
    }
    if let Some(s) = args.far_steps {
        if method != Method::Volsky {
            return Err(param("--far-steps", s, "only with --method volsky (brute force's steps are --steps)"));
        }
        scene.quality.far_steps = s;
    }
    if let Some(n) = args.shadow_map_size {
        scene.quality.shadow_map_size = n;
    }
    if let Some(t) = &args.tonemap {
        scene.output.tonemap = match t.as_str() {
            "aces" => volsky::params::Tonemap::Aces,
            "clamp" => volsky::params::Tonemap::Clamp,
            _ => return Err(param("--tonemap", t, "aces, clamp")),
        };
    }
    if let Some(r) = args.camera_roll_deg {
        scene.camera.roll_deg = r;
    }
    if let Some(e) = args.exposure {
        scene.output.set_fixed_exposure(e);
    }
    if let Some(ev) = args.exposure_ev100 {
        scene.output.exposure = None;
        scene.output.exposure_ev100 = Some(ev);
    }
    if args.auto_exposure {
        scene.output.exposure = None;
        scene.output.exposure_ev100 = None;
    }
    if let Some(c) = args.exposure_compensation_ev {
        scene.output.exposure_compensation_ev = c;
    }
    if let Some(n) = args.slices {
        scene.quality.slices = n;
    }
    if let Some(n) = args.samples_per_slice {
        scene.quality.samples_per_slice = n;
    }
    // Validate before touching the GPU so bad input fails fast with exit 2.
    check_extension("--output", &args.output, "png")?;
    if let Some(exr) = &args.exr {
        check_extension("--exr", exr, "exr")?;
    }
    scene.validate()?;
    volsky::scene::check_camera_above_ground(
        &scene,
        &volsky::scene::Heightfield::generate(&scene.terrain, scene.atmosphere.bottom_radius_m),
    )?;
    let ctx = Context::new()?;
    let mut renderer = Renderer::new(&ctx);
    let frame = renderer.render(&scene, method, &RenderOptions { debug, ..Default::default() })?;
    image_io::write_png(&args.output, frame.width, frame.height, &frame.ldr)?;
    if let Some(exr) = &args.exr {
        image_io::write_exr(exr, frame.width, frame.height, &frame.hdr)?;
    }
    let s = &frame.stats;
    if let Some(path) = &args.stats_json {
        let passes: serde_json::Map<String, serde_json::Value> =
            s.passes.iter().map(|(n, ms)| (n.clone(), json!(ms))).collect();
        write_json(
            path,
            &json!({
                "adapter": s.adapter,
                "width": s.width,
                "height": s.height,
                "method": s.method,
                "passes": passes,
                "total_ms": s.total_ms,
                "timing": s.timing,
                "steps": scene.quality.steps,
                "shadow_map_size": scene.quality.shadow_map_size,
                "camera_position_m": frame.setup.camera_position.to_array(),
                "samples": s.samples,
                "work": s.work,
                "exposure": frame.exposure,
            }),
        )?;
    }
    let mode = match scene.output.exposure_mode() {
        volsky::params::Exposure::Auto { .. } => "auto exposure",
        volsky::params::Exposure::Ev100(_) => "camera exposure",
        volsky::params::Exposure::Fixed(_) => "fixed exposure",
    };
    eprintln!(
        "volsky: {}x{} {} on {} in {:.2} ms ({}), {mode} EV100 {:.2} (x{:.3}, log-average {:.4} cd/m^2) -> {}",
        s.width,
        s.height,
        s.method,
        s.adapter,
        s.total_ms,
        s.timing,
        frame.exposure.ev100,
        frame.exposure.exposure,
        frame.exposure.log_average_luminance,
        args.output.display()
    );
    Ok(())
}

fn print_rgb(label: &str, gpu: [f64; 3], cpu: [f64; 3], units: &str, json_out: bool, extra: serde_json::Value) {
    if json_out {
        let mut v = json!({ "wavelengths_nm": [680, 550, 440], "units": units, "gpu": gpu, "cpu": cpu });
        if let (Some(obj), Some(extra)) = (v.as_object_mut(), extra.as_object()) {
            obj.extend(extra.clone());
        }
        println!("{v}");
    } else {
        println!("{label} ({units}) at 680/550/440 nm");
        println!("  gpu: {:.6e} {:.6e} {:.6e}", gpu[0], gpu[1], gpu[2]);
        println!("  cpu: {:.6e} {:.6e} {:.6e}", cpu[0], cpu[1], cpu[2]);
    }
}

fn probe(cmd: ProbeCommand) -> Result<(), Error> {
    let atm = volsky::params::Atmosphere::default();
    let thickness = atm.top_radius_m - atm.bottom_radius_m;
    match cmd {
        ProbeCommand::Transmittance { altitude_m, mu, json } => {
            check_range("--altitude-m", altitude_m, 0.0, thickness)?;
            check_range("--mu", mu, -1.0, 1.0)?;
            let ctx = Context::new()?;
            let probe = volsky::probe::Probe::new(&ctx, &atm)?;
            let r = atm.bottom_radius_m + altitude_m;
            let out = probe.functions(&[[r as f32, mu as f32, 1.0, 1.0]])?[0];
            let gpu = out.transmittance_to_top.map(|v| v as f64);
            let column = compute_optical_depth_to_top_atmosphere_boundary(&atm, r, mu, 20_000);
            let cpu = transmittance_from_optical_depth(&atm, column).to_array();
            print_rgb("transmittance to the top of the atmosphere", gpu, cpu, "1", json, json!({}));
        }
        ProbeCommand::Sky {
            altitude_m,
            sun_zenith_deg,
            view_zenith_deg,
            view_azimuth_deg,
            single_scattering,
            steps,
            json,
        } => {
            let atm = volsky::params::Atmosphere { multiple_scattering: !single_scattering, ..atm };
            check_range("--altitude-m", altitude_m, 0.0, 1.0e6)?;
            check_range("--sun-zenith-deg", sun_zenith_deg, 0.0, 180.0)?;
            check_range("--view-zenith-deg", view_zenith_deg, 0.0, 180.0)?;
            check_range("--view-azimuth-deg", view_azimuth_deg, -360.0, 360.0)?;
            check_range("--steps", steps as f64, 1.0, 100_000.0)?;
            let ctx = Context::new()?;
            let probe = volsky::probe::Probe::new(&ctx, &atm)?;
            let (vz, va, sz) =
                (view_zenith_deg.to_radians(), view_azimuth_deg.to_radians(), sun_zenith_deg.to_radians());
            let gpu = probe.sky(&[[altitude_m as f32, vz as f32, va as f32, sz as f32]], steps)?[0].map(|v| v as f64);
            let planet_center = glam::DVec3::new(0.0, 0.0, -(atm.bottom_radius_m + altitude_m));
            let dir = glam::DVec3::new(vz.sin() * va.sin(), vz.sin() * va.cos(), vz.cos());
            let sun = glam::DVec3::new(0.0, sz.sin(), sz.cos());
            // Single scattering against direct integration of the sun's
            // transmittance; with multiple scattering, against the CPU twins
            // of all three tables.
            let exact = ExactTransmittance { steps: 1000 };
            let tables;
            let lut: &dyn volsky::reference::atmosphere::SunTransmittance = if single_scattering {
                &exact
            } else {
                tables = AtmosphereTables::build(&atm);
                &tables
            };
            let s = integrate_sky_ray(&atm, lut, planet_center, sun, dir, steps);
            print_rgb(
                "sky radiance",
                gpu,
                s.inscatter.to_array(),
                "W m^-2 sr^-1 nm^-1",
                json,
                json!({ "scattering": if single_scattering { "single" } else { "single+multiple" }, "steps": steps }),
            );
        }
        ProbeCommand::Irradiance { altitude_m, sun_zenith_deg, json } => {
            check_range("--altitude-m", altitude_m, 0.0, thickness)?;
            check_range("--sun-zenith-deg", sun_zenith_deg, 0.0, 180.0)?;
            let ctx = Context::new()?;
            let probe = volsky::probe::Probe::new(&ctx, &atm)?;
            // The GPU's tables, read back and looked up by the CPU twin of the
            // lookup; the CPU's built by the twins of the passes.
            let (ms, irradiance) = probe.sky_luts().read(&ctx)?;
            let gpu = AtmosphereTables::from_gpu(&probe.lut().build_and_read(&ctx, &(&atm).into())?, &ms, &irradiance);
            let cpu = AtmosphereTables::build(&atm);
            let (r, mu_s) = (atm.bottom_radius_m + altitude_m, sun_zenith_deg.to_radians().cos());
            use volsky::reference::atmosphere::SunTransmittance;
            let direct = |t: &AtmosphereTables| {
                (glam::DVec3::from_array(atm.solar_irradiance)
                    * t.get_transmittance_to_sun(&atm, r, mu_s)
                    * mu_s.max(0.0))
                .to_array()
            };
            let sky = |t: &AtmosphereTables| t.get_sky_irradiance(&atm, r, mu_s).to_array();
            if json {
                println!(
                    "{}",
                    json!({
                        "wavelengths_nm": [680, 550, 440],
                        "units": "W m^-2 nm^-1",
                        "direct": { "gpu": direct(&gpu), "cpu": direct(&cpu) },
                        "sky": { "gpu": sky(&gpu), "cpu": sky(&cpu) },
                    })
                );
            } else {
                print_rgb(
                    "direct irradiance (horizontal)",
                    direct(&gpu),
                    direct(&cpu),
                    "W m^-2 nm^-1",
                    false,
                    json!({}),
                );
                print_rgb("sky irradiance (horizontal)", sky(&gpu), sky(&cpu), "W m^-2 nm^-1", false, json!({}));
            }
        }
    }
    Ok(())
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

fn bench(args: BenchArgs) -> Result<(), Error> {
    use volsky::bench;
    check_range("--frames", args.frames as f64, 1.0, 1000.0)?;
    check_range("--reference-steps", args.reference_steps as f64, 1.0, 4096.0)?;
    let methods: Vec<Method> =
        args.methods.split(',').map(|m| Method::parse_field("--methods", m.trim())).collect::<Result<_, _>>()?;
    let mut equal_quality_steps = bench::parse_steps("--equal-quality-steps", &args.equal_quality_steps)?;
    // At the reference's own step count brute force matches it by definition.
    if equal_quality_steps.iter().any(|&n| n >= args.reference_steps) {
        eprintln!(
            "volsky bench: equal-quality step counts of {} and more are skipped (the reference has {} steps)",
            args.reference_steps, args.reference_steps
        );
        equal_quality_steps.retain(|&n| n < args.reference_steps);
    }
    let mut scenes = Vec::new();
    for name in args.scenes.split(',').map(str::trim).filter(|n| !n.is_empty()) {
        let mut scene = Scene::named_or_file(name)?;
        scene.output.width = args.width;
        scene.output.height = args.height;
        scene.validate()?;
        volsky::scene::check_camera_above_ground(
            &scene,
            &volsky::scene::Heightfield::generate(&scene.terrain, scene.atmosphere.bottom_radius_m),
        )?;
        scenes.push((name.to_string(), scene));
    }
    if scenes.is_empty() {
        return Err(param("--scenes", &args.scenes, "one or more embedded scene names or scene files"));
    }
    let config = bench::BenchConfig {
        width: args.width,
        height: args.height,
        frames: args.frames,
        reference_steps: args.reference_steps,
        equal_quality_steps,
        methods,
    };
    bench::check_config(&scenes, &config)?;
    let ctx = Context::new()?;
    let mut renderer = Renderer::new(&ctx);
    eprintln!("volsky bench: {}x{} on {}", args.width, args.height, ctx.adapter_name());
    let report = bench::run(&mut renderer, &scenes, &config, |line| eprintln!("{line}"))?;
    print_bench(&report);
    if let Some(path) = &args.json {
        write_json(path, &serde_json::to_value(&report).expect("the report serialises"))?;
    }
    Ok(())
}

/// The bench's tables: per scene and method, then equal quality per scene.
fn print_bench(r: &volsky::bench::BenchReport) {
    let f = |v: Option<f64>, unit: &str| v.map(|s| format!("{s:.2}{unit}")).unwrap_or_else(|| "-".into());
    println!("adapter: {} ({})", r.adapter, r.timing);
    println!(
        "{}x{}, median of {} interleaved frames, FLIP against brute force with {} steps",
        r.width, r.height, r.frames, r.reference_steps
    );
    println!(
        "| scene | method | steps | frame ms | volumetric ms | FLIP mean | FLIP p99 | rays/pixel | fetches/pixel |"
    );
    println!("|---|---|---:|---:|---:|---:|---:|---:|---:|");
    for s in &r.scenes {
        let eq = s.equal_quality.as_ref().and_then(|e| e.brute.as_ref());
        for m in s.methods.iter().chain(eq) {
            println!(
                "| {} | {} | {} | {:.1} | {} | {:.4} | {:.4} | {:.4} | {:.2} |",
                s.scene,
                m.method,
                m.steps,
                m.timing.total_ms,
                f(m.timing.volumetric_ms, ""),
                m.flip.mean,
                m.flip.p99,
                m.rays_per_pixel,
                m.fetches_per_pixel
            );
        }
    }
    if r.scenes.iter().all(|s| s.equal_quality.is_none()) {
        println!("equal quality: not searched (no volsky, or --equal-quality-steps empty)");
        return;
    }
    println!();
    println!("Equal quality: brute force's step count that reaches volsky's mean FLIP, and volsky's speed-ups over it");
    println!("| scene | volsky FLIP | brute steps | brute FLIP | volumetric speedup | frame speedup | fewer fetches | frame ceiling |");
    println!("|---|---:|---:|---:|---:|---:|---:|---:|");
    for s in &r.scenes {
        let Some(e) = &s.equal_quality else { continue };
        let (steps, flip) = match &e.brute {
            Some(b) => (b.steps.to_string(), format!("{:.4}", b.flip.mean)),
            None => (
                format!("> {}", e.tried.last().map(|t| t.0).unwrap_or(0)),
                e.tried.last().map(|t| format!("{:.4}", t.1)).unwrap_or_default(),
            ),
        };
        println!(
            "| {} | {:.4} | {steps} | {flip} | {} | {} | {} | {} |",
            s.scene,
            e.target_flip_mean,
            f(e.volumetric_speedup, "x"),
            f(e.frame_speedup, "x"),
            f(e.fetch_ratio, "x"),
            f(e.frame_speedup_ceiling, "x")
        );
    }
    println!(
        "geometric mean over the scenes: {} in the volumetric passes, {} per frame, {} fewer shadow-map fetches",
        f(r.geomean_volumetric_speedup, "x"),
        f(r.geomean_frame_speedup, "x"),
        f(r.geomean_fetch_ratio, "x")
    );
    if !r.scenes_without_equal_quality.is_empty() {
        println!(
            "no brute force tried reached volsky's quality on: {} (left out of the means; volsky's advantage there is larger than any ratio shown)",
            r.scenes_without_equal_quality.join(", ")
        );
    }
}

fn sweep(args: SweepArgs) -> Result<(), Error> {
    use volsky::sweep;
    let base = match &args.scene {
        Some(name) => Scene::named_or_file(name)?,
        None => Scene::default_scene(),
    };
    check_range("--views", args.views as f64, 1.0, 10_000.0)?;
    check_range("--reference-steps", args.reference_steps as f64, 1.0, 4096.0)?;
    check_range("--brute-steps", args.brute_steps as f64, 1.0, 4096.0)?;
    let config = sweep::SweepConfig {
        views: args.views,
        seed: args.seed,
        width: args.width,
        height: args.height,
        reference_steps: args.reference_steps,
        comparison_steps: args.brute_steps,
    };
    let views = sweep::random_views(args.views, args.seed, base.terrain.size_m, base.atmosphere.bottom_radius_m);
    for v in &views {
        let mut s = v.apply(&base);
        s.output.width = args.width;
        s.output.height = args.height;
        s.validate()?;
    }
    let ctx = Context::new()?;
    let mut renderer = Renderer::new(&ctx);
    println!(
        "sweep: {} views, seed {}, {}x{} on {}; FLIP against brute force with {} steps",
        args.views,
        args.seed,
        args.width,
        args.height,
        ctx.adapter_name(),
        args.reference_steps
    );
    println!(
        "| view | kind | agl m | pitch | sun el | volsky mean | volsky p99 | brute {} mean | brute {} p99 | rays marched |",
        args.brute_steps, args.brute_steps
    );
    println!("|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|");
    let results = sweep::run(&mut renderer, &base, &config, &views, |r| {
        let v = &r.view;
        println!(
            "| {} | {} | {:.0} | {:.1} | {:.1} | {:.4} | {:.4} | {:.4} | {:.4} | {} |",
            v.index,
            v.kind,
            v.agl_m,
            v.pitch_deg,
            v.sun_elevation_deg,
            r.volsky.mean,
            r.volsky.p99,
            r.brute.mean,
            r.brute.p99,
            r.samples.map(|s| s.ray_marched).unwrap_or(0)
        );
    })?;
    let (median, brute_median) = sweep::medians(&results);
    let worst = results.iter().map(|r| r.volsky.mean).fold(0.0, f64::max);
    println!(
        "median mean FLIP: volsky {median:.4}, brute force {} steps {brute_median:.4}; worst volsky {worst:.4}",
        args.brute_steps
    );
    let mut by_error: Vec<&sweep::ViewResult> = results.iter().collect();
    by_error.sort_by(|a, b| b.volsky.mean.total_cmp(&a.volsky.mean));
    println!("worst views:");
    for r in by_error.iter().take(args.worst) {
        println!(
            "  view {} (mean {:.4}, p99 {:.4}): volsky render {}",
            r.view.index,
            r.volsky.mean,
            r.volsky.p99,
            r.view.render_flags(args.width, args.height)
        );
    }
    let failures = sweep::failures(&results, &sweep::Goals::default());
    let goals = sweep::Goals::default();
    if failures.is_empty() {
        println!(
            "goals met: every view mean <= {}, p99 <= {}, median <= {}",
            goals.max_view_mean, goals.max_view_p99, goals.max_median
        );
    } else {
        println!("goals missed:");
        for f in &failures {
            println!("  {f}");
        }
    }
    if let Some(path) = &args.json {
        write_json(
            path,
            &json!({
                "adapter": ctx.adapter_name(),
                "seed": args.seed,
                "width": args.width,
                "height": args.height,
                "reference_steps": args.reference_steps,
                "brute_steps": args.brute_steps,
                "median_volsky_flip_mean": median,
                "median_brute_flip_mean": brute_median,
                "failures": failures,
                "views": results,
            }),
        )?;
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
        Command::Render(a) => render(*a),
        Command::Probe(p) => probe(p),
        Command::Compare(c) => compare(c),
        Command::Bench(b) => bench(b),
        Command::Sweep(s) => sweep(s),
        Command::Scene(s) => scene(s),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("volsky: error: {e}");
            ExitCode::from(if e.is_user_input() { 2 } else { 1 })
        }
    }
}

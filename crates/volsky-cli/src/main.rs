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
use volsky::reference::ray::get_ray_segment;
use volsky::reference::single_scattering::integrate_single_scattering;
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
    Render(RenderArgs),
    /// Evaluate the atmosphere model at one point, on the GPU and the CPU.
    #[command(subcommand)]
    Probe(ProbeCommand),
    /// Compare two PNG or EXR images (A is the reference).
    Compare(CompareArgs),
    /// Time methods on one adapter and compare each with a converged reference.
    Bench(BenchArgs),
}

#[derive(Args)]
struct BenchArgs {
    /// Methods to time, comma-separated (brute, volsky).
    #[arg(long, default_value = "brute,volsky")]
    methods: String,
    /// Scene file (TOML); the embedded default scene otherwise.
    #[arg(long)]
    scene: Option<PathBuf>,
    #[arg(long, default_value_t = 1920)]
    width: u32,
    #[arg(long, default_value_t = 1080)]
    height: u32,
    /// Timed frames per method, interleaved round-robin with the other methods
    /// (and the equal-quality brute force), after the frame that measured its
    /// quality, which is its warm-up; the median is reported.
    #[arg(long, default_value_t = 5)]
    frames: u32,
    /// Steps of the converged brute-force reference that FLIP is measured against.
    #[arg(long, default_value_t = 512)]
    reference_steps: u32,
    /// Brute-force step counts to search, cheapest first, for the first one at
    /// least as good as volsky (equal quality); empty to skip. The search stops
    /// there: the step count below it is the one that fell short. Counts from
    /// --reference-steps up are skipped. The default list is about 12 % apart
    /// from 128 up, so that brute force is not charged much more than it needs.
    #[arg(long, default_value = "16,24,32,48,64,80,96,112,128,144,160,176,192,224,256")]
    equal_quality_steps: String,
    /// Write the results as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
}

#[derive(Args)]
struct RenderArgs {
    /// Scene file (TOML); see crates/volsky/src/params/default_scene.toml.
    #[arg(long)]
    scene: Option<PathBuf>,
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
    /// Camera heading (clockwise from north), degrees.
    #[arg(long, allow_negative_numbers = true)]
    camera_yaw_deg: Option<f64>,
    /// Camera pitch above the horizontal, degrees.
    #[arg(long, allow_negative_numbers = true)]
    camera_pitch_deg: Option<f64>,
    /// Vertical field of view, degrees.
    #[arg(long, allow_negative_numbers = true)]
    fov_deg: Option<f64>,
    /// Ray-march steps per pixel (quality.steps).
    #[arg(long)]
    steps: Option<u32>,
    /// Epipolar slices of the far level (quality.slices; 0 = auto).
    #[arg(long)]
    slices: Option<u32>,
    /// Samples per epipolar slice (quality.samples_per_slice; 0 = auto).
    #[arg(long)]
    samples_per_slice: Option<u32>,
    /// Exposure (output.exposure).
    #[arg(long, allow_negative_numbers = true)]
    exposure: Option<f64>,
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
        /// Single scattering only (the only order implemented so far).
        #[arg(long)]
        single_scattering: bool,
        /// Ray-march steps.
        #[arg(long, default_value_t = 256)]
        steps: u32,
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
    #[arg(long, default_value_t = 12.0, allow_negative_numbers = true)]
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
        Some(path) => Scene::load(path)?,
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
    if let Some(y) = args.camera_yaw_deg {
        scene.camera.yaw_deg = y;
    }
    if let Some(p) = args.camera_pitch_deg {
        scene.camera.pitch_deg = p;
    }
    if let Some(f) = args.fov_deg {
        scene.camera.fov_y_deg = f;
    }
    if let Some(s) = args.steps {
        scene.quality.steps = s;
    }
    if let Some(e) = args.exposure {
        scene.output.exposure = e;
    }
    if let Some(n) = args.slices {
        scene.quality.slices = n;
    }
    if let Some(n) = args.samples_per_slice {
        scene.quality.samples_per_slice = n;
    }
    // Validate before touching the GPU so bad input fails fast with exit 2.
    scene.validate()?;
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
                "samples": s.samples,
            }),
        )?;
    }
    eprintln!(
        "volsky: {}x{} {} on {} in {:.2} ms ({}) -> {}",
        s.width,
        s.height,
        s.method,
        s.adapter,
        s.total_ms,
        s.timing,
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
            let gpu = [out[15], out[16], out[17]].map(|v| v as f64);
            let column = compute_optical_depth_to_top_atmosphere_boundary(&atm, r, mu, 20_000);
            let cpu = transmittance_from_optical_depth(&atm, column).to_array();
            print_rgb("transmittance to the top of the atmosphere", gpu, cpu, "1", json, json!({}));
        }
        ProbeCommand::Sky {
            altitude_m,
            sun_zenith_deg,
            view_zenith_deg,
            view_azimuth_deg,
            single_scattering: _,
            steps,
            json,
        } => {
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
            let seg = get_ray_segment(&atm, planet_center, glam::DVec3::ZERO, dir);
            let exact = ExactTransmittance { steps: 1000 };
            let s = integrate_single_scattering(
                &atm,
                &exact,
                planet_center,
                sun,
                glam::DVec3::ZERO,
                dir,
                seg.t_start,
                seg.t_end,
                steps,
                &|_| 1.0,
            );
            print_rgb(
                "sky radiance",
                gpu,
                s.inscatter.to_array(),
                "W m^-2 sr^-1 nm^-1",
                json,
                json!({ "scattering": "single", "steps": steps }),
            );
        }
    }
    Ok(())
}

fn compare(args: CompareArgs) -> Result<(), Error> {
    check_range("--exposure", args.exposure, 1e-6, 1e6)?;
    let a = image_io::load_image(&args.a)?;
    let b = image_io::load_image(&args.b)?;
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

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// One method's timing: median GPU ms per frame, per pass, and the last frame.
struct Timing {
    total_ms: f64,
    passes: Vec<(String, f64)>,
    /// Median CPU wall clock of `Renderer::render` (submit, wait, read back):
    /// a check on the timestamps, which some drivers place badly.
    wall_ms: f64,
}

/// Times each (scene, method) over `frames` rounds, round-robin: frame k of
/// every configuration runs before frame k + 1 of any, so a machine that
/// speeds up or slows down during the run (a shared CPU adapter does) moves
/// all of them alike. Medians per configuration. Every configuration must
/// have been rendered once already (the bench's quality frames), which is
/// its warm-up.
fn time_interleaved(renderer: &mut Renderer, configs: &[(Scene, Method)], frames: u32) -> Result<Vec<Timing>, Error> {
    let mut totals = vec![Vec::new(); configs.len()];
    let mut walls = vec![Vec::new(); configs.len()];
    let mut passes: Vec<Vec<(String, Vec<f64>)>> = vec![Vec::new(); configs.len()];
    for _ in 0..frames {
        for (c, (scene, method)) in configs.iter().enumerate() {
            let start = std::time::Instant::now();
            let f = renderer.render(scene, *method, &RenderOptions::default())?;
            walls[c].push(start.elapsed().as_secs_f64() * 1e3);
            totals[c].push(f.stats.total_ms);
            for (name, ms) in &f.stats.passes {
                match passes[c].iter_mut().find(|(n, _)| n == name) {
                    Some((_, v)) => v.push(*ms),
                    None => passes[c].push((name.clone(), vec![*ms])),
                }
            }
        }
    }
    Ok(totals
        .into_iter()
        .zip(passes)
        .zip(walls)
        .map(|((t, p), w)| Timing {
            total_ms: median(t),
            passes: p.into_iter().map(|(n, v)| (n, median(v))).collect(),
            wall_ms: median(w),
        })
        .collect())
}

/// Passes that belong to the volumetric method itself (not the shared
/// shadow map, scene, tables and composite).
const SHARED_PASSES: &[&str] = &["optical_depth_lut", "shadow_map", "scene", "composite"];

fn volumetric_ms(passes: &[(String, f64)]) -> Option<f64> {
    let v: f64 = passes.iter().filter(|(n, _)| !SHARED_PASSES.contains(&n.as_str())).map(|(_, ms)| ms).sum();
    (!passes.is_empty()).then_some(v)
}

fn flip_of(reference: &[u8], frame: &volsky::Frame) -> (f64, f64) {
    let rgb = |rgba: &[u8]| -> Vec<u8> { rgba.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect() };
    metrics::flip_stats(&metrics::flip_map(frame.width, frame.height, &rgb(reference), &rgb(&frame.ldr)))
}

fn bench(args: BenchArgs) -> Result<(), Error> {
    let mut scene = match &args.scene {
        Some(path) => Scene::load(path)?,
        None => Scene::default_scene(),
    };
    scene.output.width = args.width;
    scene.output.height = args.height;
    check_range("--frames", args.frames as f64, 1.0, 1000.0)?;
    check_range("--reference-steps", args.reference_steps as f64, 1.0, 4096.0)?;
    let methods: Vec<Method> = args.methods.split(',').map(|m| Method::parse(m.trim())).collect::<Result<_, _>>()?;
    let parse_steps = |s: &str| -> Result<Vec<u32>, Error> {
        s.split(',')
            .filter(|t| !t.trim().is_empty())
            .map(|t| {
                t.trim()
                    .parse::<u32>()
                    .ok()
                    .filter(|n| (1..=4096).contains(n))
                    .ok_or_else(|| param("--equal-quality-steps", s, "comma-separated step counts in 1 ..= 4096"))
            })
            .collect()
    };
    let mut equal_steps = parse_steps(&args.equal_quality_steps)?;
    equal_steps.sort_unstable();
    equal_steps.dedup();
    // At the reference's own step count brute force matches it by definition.
    if equal_steps.iter().any(|&n| n >= args.reference_steps) {
        eprintln!(
            "volsky bench: equal-quality step counts of {} and more are skipped (the reference has {} steps)",
            args.reference_steps, args.reference_steps
        );
        equal_steps.retain(|&n| n < args.reference_steps);
    }
    scene.validate()?;
    let ctx = Context::new()?;
    let adapter = ctx.adapter_name();
    let mut renderer = Renderer::new(&ctx);
    eprintln!("volsky bench: {}x{} on {adapter}", args.width, args.height);

    let mut reference_scene = scene.clone();
    reference_scene.quality.steps = args.reference_steps;
    let reference = renderer.render(&reference_scene, Method::Brute, &RenderOptions::default())?.ldr;

    // Quality first, one frame each: the methods, then the equal-quality
    // search (Fig. 12 of the paper), brute-force step counts cheapest first
    // up to the first whose FLIP is at most volsky's.
    let mut quality = Vec::new();
    for &method in &methods {
        let frame = renderer.render(&scene, method, &RenderOptions::default())?;
        let (flip_mean, flip_p99) = flip_of(&reference, &frame);
        eprintln!("  {:<8} FLIP {flip_mean:.4}", method.name());
        quality.push((flip_mean, flip_p99, frame.stats.samples));
    }
    let volsky_flip = methods.iter().position(|&m| m == Method::Volsky).map(|i| quality[i].0);
    let mut tried = Vec::new();
    let mut chosen = None;
    if let (Some(target), false) = (volsky_flip, equal_steps.is_empty()) {
        for &steps in &equal_steps {
            let mut s = scene.clone();
            s.quality.steps = steps;
            let (flip_mean, _) = flip_of(&reference, &renderer.render(&s, Method::Brute, &RenderOptions::default())?);
            eprintln!("  brute {steps:>4} steps  FLIP {flip_mean:.4}");
            tried.push(json!({ "steps": steps, "flip_mean": flip_mean }));
            if flip_mean <= target {
                chosen = Some(steps);
                break;
            }
        }
    }

    // Then time everything in one interleaved run.
    let mut configs: Vec<(Scene, Method)> = methods.iter().map(|&m| (scene.clone(), m)).collect();
    let brute_index = methods.iter().position(|&m| m == Method::Brute);
    let chosen_index = chosen.map(|steps| match brute_index {
        Some(b) if steps == scene.quality.steps => b,
        _ => {
            let mut s = scene.clone();
            s.quality.steps = steps;
            configs.push((s, Method::Brute));
            configs.len() - 1
        }
    });
    eprintln!("  timing {} configurations x {} frames, interleaved", configs.len(), args.frames);
    let timings = time_interleaved(&mut renderer, &configs, args.frames)?;
    let results: Vec<_> = methods
        .iter()
        .zip(&timings)
        .zip(quality)
        .map(|((&m, t), (flip_mean, flip_p99, samples))| {
            (m, t.total_ms, t.passes.clone(), flip_mean, flip_p99, samples)
        })
        .collect();
    let wall_of = |m: Method| methods.iter().position(|&x| x == m).map(|i| timings[i].wall_ms);
    let brute_ms = results.iter().find(|r| r.0 == Method::Brute).map(|r| r.1);
    let brute_volumetric = results.iter().find(|r| r.0 == Method::Brute).and_then(|r| volumetric_ms(&r.2));

    let mut equal_quality = serde_json::Value::Null;
    if let Some(target) = volsky_flip.filter(|_| !equal_steps.is_empty()) {
        let volsky = results.iter().find(|r| r.0 == Method::Volsky);
        let volsky_ms = volsky.map(|r| r.1).unwrap_or(f64::NAN);
        let volsky_volumetric = volsky.and_then(|r| volumetric_ms(&r.2));
        // The passes both methods run (SHARED_PASSES): with free volumetric
        // passes volsky's frame would take this, which bounds its frame
        // speedup on this adapter.
        let volsky_shared = volsky_volumetric.map(|v| volsky_ms - v);
        let timed = chosen_index.map(|i| &timings[i]);
        equal_quality = json!({
            "target_flip_mean": target,
            "tried": tried,
            "brute_steps": chosen,
            "brute_total_ms": timed.map(|t| t.total_ms),
            "brute_volumetric_ms": timed.and_then(|t| volumetric_ms(&t.passes)),
            "speedup_of_volsky": timed.map(|t| t.total_ms / volsky_ms),
            "brute_wall_ms": timed.map(|t| t.wall_ms),
            "wall_speedup_of_volsky": timed.zip(wall_of(Method::Volsky)).map(|(t, v)| t.wall_ms / v),
            "volumetric_speedup_of_volsky":
                timed.and_then(|t| volumetric_ms(&t.passes).zip(volsky_volumetric).map(|(b, v)| b / v)),
            "volsky_shared_ms": volsky_shared,
            "frame_speedup_ceiling": timed.zip(volsky_shared).map(|(t, shared)| t.total_ms / shared),
        });
    }

    println!("adapter: {adapter}");
    println!(
        "{}x{}, median of {} interleaved frames, FLIP against brute force with {} steps",
        args.width, args.height, args.frames, args.reference_steps
    );
    println!("| method | frame ms | volumetric ms | FLIP mean | FLIP p99 | frame speedup | volumetric speedup |");
    println!("|---|---:|---:|---:|---:|---:|---:|");
    let mut methods_json = serde_json::Map::new();
    for (method, total, passes, flip_mean, flip_p99, samples) in &results {
        let speedup = brute_ms.map(|b| b / total);
        let volumetric = volumetric_ms(passes);
        let volumetric_speedup = brute_volumetric.zip(volumetric).map(|(b, v)| b / v);
        let fmt = |v: Option<f64>, unit: &str| v.map(|s| format!("{s:.2}{unit}")).unwrap_or_else(|| "-".into());
        println!(
            "| {} | {total:.3} | {} | {flip_mean:.4} | {flip_p99:.4} | {} | {} |",
            method.name(),
            fmt(volumetric, ""),
            fmt(speedup, "x"),
            fmt(volumetric_speedup, "x")
        );
        let passes: serde_json::Map<String, serde_json::Value> =
            passes.iter().map(|(n, ms)| (n.clone(), json!(ms))).collect();
        methods_json.insert(
            method.name().to_string(),
            json!({
                "total_ms": total,
                "passes": passes,
                "flip_mean": flip_mean,
                "flip_p99": flip_p99,
                "speedup_vs_brute": speedup,
                "volumetric_ms": volumetric,
                "volumetric_speedup_vs_brute": volumetric_speedup,
                "wall_ms": wall_of(*method),
                "wall_speedup_vs_brute": wall_of(Method::Brute).zip(wall_of(*method)).map(|(b, v)| b / v),
                "samples": samples,
            }),
        );
    }
    let walls: Vec<String> =
        methods.iter().filter_map(|&m| wall_of(m).map(|w| format!("{} {w:.1} ms", m.name()))).collect();
    println!("wall clock per frame (render call, read-back included): {}", walls.join(", "));
    if !equal_quality.is_null() && equal_quality["brute_steps"].is_null() {
        println!("equal quality: no brute-force step count tried ({}) reached volsky's FLIP", args.equal_quality_steps);
    }
    if let Some(chosen) = equal_quality.get("brute_steps").and_then(|v| v.as_u64()) {
        println!(
            "equal quality: brute force needs {chosen} steps ({:.3} ms) to match volsky's FLIP; volsky is {:.2}x faster per frame, {:.2}x in the volumetric passes",
            equal_quality["brute_total_ms"].as_f64().unwrap_or(f64::NAN),
            equal_quality["speedup_of_volsky"].as_f64().unwrap_or(f64::NAN),
            equal_quality["volumetric_speedup_of_volsky"].as_f64().unwrap_or(f64::NAN)
        );
        if let Some(ceiling) = equal_quality["frame_speedup_ceiling"].as_f64() {
            println!(
                "frame speedup ceiling here: the passes both methods run ({}) take {:.3} ms of volsky's frame, so with free volumetric passes it would be {ceiling:.2}x",
                SHARED_PASSES.join(", "),
                equal_quality["volsky_shared_ms"].as_f64().unwrap_or(f64::NAN)
            );
        }
    }
    if let Some(path) = &args.json {
        write_json(
            path,
            &json!({
                "adapter": adapter,
                "width": args.width,
                "height": args.height,
                "frames": args.frames,
                "reference_steps": args.reference_steps,
                "brute_steps": scene.quality.steps,
                "timing": results.first().map(|_| if ctx.timestamps { "gpu_timestamps" } else { "cpu_wall_clock" }),
                "methods": methods_json,
                "equal_quality": equal_quality,
            }),
        )?;
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Render(a) => render(a),
        Command::Probe(p) => probe(p),
        Command::Compare(c) => compare(c),
        Command::Bench(b) => bench(b),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("volsky: error: {e}");
            ExitCode::from(if e.is_user_input() { 2 } else { 1 })
        }
    }
}

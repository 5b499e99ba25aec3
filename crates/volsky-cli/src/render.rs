//! `volsky render`: one frame of a scene, its flags applied over the
//! scene file's values.

use crate::{check_extension, param, write_json};
use clap::Args;
use serde_json::json;
use std::path::PathBuf;
use volsky::composite::image_io;
use volsky::{Context, Error, Method, RenderOptions, Renderer, Scene};

#[derive(Args)]
pub struct RenderArgs {
    /// Scene: an embedded name (default, side-lit, sun-behind, horizon,
    /// high-altitude, high-sun; with fog and lights: fog-valley,
    /// airport-dusk) or a scene file (TOML); see
    /// crates/volsky/src/params/default_scene.toml.
    #[arg(long)]
    scene: Option<String>,
    /// Volumetric method: volsky (the near level's froxels in front of the
    /// far level's epipolar sampling with min-max trees), brute, or one of
    /// the paper's baselines: engelhardt2010 (epipolar sampling, equal
    /// steps with a shadow-map test at each) and chen2011 (epipolar
    /// sampling, a rectified shadow map's min-max trees, equal steps),
    /// which draw fog and lights with volsky's near level in front of
    /// their own far level, and ali2016 (brute force's march at
    /// 1/quality.subsample resolution with soft shadows, upsampled; fog
    /// and lights too).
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
    /// Start from the scene's bookmarked view NAME (the viewer saves them);
    /// the --camera-* flags then apply over it.
    #[arg(long)]
    bookmark: Option<String>,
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
    /// Algorithm 1's sample distribution (the paper's Table 3): config1
    /// (43 froxel slices / 43 far steps), config2 (30 / 60), config3 (26 / 70).
    #[arg(long)]
    preset: Option<String>,
    /// Where the near level ends and the far level starts, metres (quality.split_m).
    #[arg(long)]
    split_m: Option<f64>,
    /// Local lights' halos, drawn per pixel within this many froxels of each
    /// light (quality.halo_froxels; 0 leaves the lights to the froxels).
    #[arg(long)]
    halo_froxels: Option<f64>,
    /// Time in seconds (fog.time_s): the fog's noise drifts with the wind.
    #[arg(long, allow_negative_numbers = true)]
    time_s: Option<f64>,
    /// Equal ray-march steps (quality.steps): brute force's per pixel, the
    /// baselines' per marched ray.
    #[arg(long)]
    steps: Option<u32>,
    /// ali2016's march resolution divisor per axis (quality.subsample;
    /// --method ali2016).
    #[arg(long)]
    subsample: Option<u32>,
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
    /// Debug view over the image (method volsky): epipolar (slices,
    /// samples by kind: green initial, red refined, blue interpolated; yellow
    /// fallback pixels), tree (deciding tree level: red leaves .. blue root),
    /// or froxels[:K] (the near level's depth slice K, the middle one by
    /// default: red lights per light cluster, cyan the fog's extinction,
    /// froxel edges dark; scenes with fog or lights).
    #[arg(long)]
    debug: Option<String>,
}

/// Three comma-separated numbers (a position in metres) given to `flag`.
pub fn parse_position(flag: &str, s: &str) -> Result<[f64; 3], Error> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let bad = || param(flag, s, "three comma-separated numbers in metres, e.g. 0,-16000,1800");
    if parts.len() != 3 {
        return Err(bad());
    }
    let mut v = [0.0; 3];
    for (slot, p) in v.iter_mut().zip(parts) {
        *slot = p.parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(bad)?;
    }
    Ok(v)
}

pub fn run(args: RenderArgs) -> Result<(), Error> {
    let mut scene = match &args.scene {
        Some(name) => Scene::named_or_file(name)?,
        None => Scene::default_scene(),
    };
    let method = Method::parse(&args.method)?;
    let froxels = args.debug.as_deref().and_then(|d| d.strip_prefix("froxels"));
    let debug = match &args.debug {
        Some(d) if froxels.is_none() => volsky::far::DebugView::parse(d)?,
        _ => volsky::far::DebugView::None,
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
    if let Some(b) = &args.bookmark {
        scene.apply_bookmark(b)?;
    }
    if let Some(p) = &args.camera_pos {
        scene.camera.position_m = parse_position("--camera-pos", p)?;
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
    if let Some(t) = args.time_s {
        scene.fog.time_s = t;
    }
    if let Some(p) = &args.preset {
        scene.quality.apply_preset(p)?;
    }
    if let Some(d) = args.split_m {
        scene.quality.split_m = d;
    }
    if let Some(h) = args.halo_froxels {
        scene.quality.halo_froxels = h;
    }
    if let Some(s) = args.steps {
        if method == Method::Volsky {
            return Err(param(
                "--steps",
                s,
                "only with --method brute, engelhardt2010, chen2011 or ali2016 (volsky's steps are --far-steps)",
            ));
        }
        scene.quality.steps = s;
    }
    if let Some(n) = args.subsample {
        if method != Method::Ali2016 {
            return Err(param("--subsample", n, "only with --method ali2016"));
        }
        scene.quality.subsample = n;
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
    volsky::world::check_scene(&scene)?;
    let ctx = Context::new()?;
    let mut renderer = Renderer::new(&ctx);
    // froxels[:K]: the middle slice by default (the renderer checks K).
    let debug_froxels = match froxels {
        None => None,
        Some("") => Some(scene.quality.froxel_grid(scene.output.width, scene.output.height)[2] / 2),
        Some(k) => Some(k.strip_prefix(':').and_then(|k| k.parse::<u32>().ok()).ok_or_else(|| {
            param(
                "--debug",
                args.debug.as_deref().unwrap_or(""),
                "epipolar, tree, froxels or froxels:K (a depth slice)",
            )
        })?),
    };
    let options = RenderOptions { debug, debug_froxels, ..Default::default() };
    let frame = renderer.render(&scene, method, &options)?;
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
                "near": s.near,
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

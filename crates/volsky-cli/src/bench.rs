//! `volsky bench`: times methods on one adapter and scores each against a
//! converged reference (volsky::bench runs the search; this prints it).

use crate::{param, write_json};
use clap::Args;
use std::path::PathBuf;
use volsky::bench;
use volsky::params::check_range;
use volsky::{Context, Error, Method, Renderer, Scene};

#[derive(Args)]
pub struct BenchArgs {
    /// Methods to time, comma-separated (brute, volsky, engelhardt2010,
    /// chen2011, ali2016); with --report all five unless given.
    #[arg(long)]
    methods: Option<String>,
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
    /// Step counts to search, cheapest first, for each method with equal
    /// steps (brute, engelhardt2010): the first one at least as good as
    /// volsky on each scene (equal quality); empty to skip.
    /// The search stops there: the step count below it is the one that fell
    /// short. Counts from --reference-steps up are skipped. About 12 % apart
    /// from 128 up, so that brute force is not charged much more than it needs.
    #[arg(long, default_value = "8,12,16,24,32,48,64,80,96,112,128,144,160,176,192,224,256,320,384,448")]
    equal_quality_steps: String,
    /// Write the results as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Reproduce the paper's evaluation instead: Tables 1 to 3 and Figs. 11
    /// and 12 for --methods (all five by default) over --scenes, written
    /// with charts to --out/<adapter>/<date>/ (results.json, report.md,
    /// PNGs). Table 2's sizes are --width x --height, 4/3 and 2 times it
    /// per axis (1080p, 1440p, 4K).
    #[arg(long)]
    report: bool,
    /// With --report: a reduced set that takes minutes on a CPU adapter:
    /// two scenes at 320 x 180 (Table 2 up to 640 x 360), 2 frames, a
    /// 256-step reference and step counts 16 to 128.
    #[arg(long)]
    quick: bool,
    /// With --report: where the report's folder goes.
    #[arg(long, default_value = "bench-results")]
    out: PathBuf,
    /// Bench the near level instead (issue 12): frame cost with 1, 16, ...
    /// local lights, then Algorithm 1's presets (Table 3) with time, the
    /// near level's share and FLIP. --scenes, --methods and
    /// --equal-quality-steps do not apply.
    #[arg(long)]
    near: bool,
    /// With --near: the scene whose lights are subsampled (a seeded random
    /// subset of each count).
    #[arg(long, default_value = "airport-dusk")]
    light_scene: String,
    /// With --near: the light counts, comma-separated; the first is the
    /// one the others are relative to.
    #[arg(long, default_value = "1,16,64,256")]
    light_counts: String,
    /// With --near: the scenes that every preset runs on.
    #[arg(long, default_value = "fog-valley,airport-dusk")]
    preset_scenes: String,
    /// With --near: the size FLIP is scored at (brute force through media at
    /// full size takes hours on a CPU adapter); times are at --width x --height.
    #[arg(long, default_value_t = 320)]
    flip_width: u32,
    #[arg(long, default_value_t = 180)]
    flip_height: u32,
}

pub fn run(args: BenchArgs) -> Result<(), Error> {
    check_range("--frames", args.frames as f64, 1.0, 1000.0)?;
    check_range("--reference-steps", args.reference_steps as f64, 1.0, 4096.0)?;
    if args.near {
        return run_near(args);
    }
    if args.report {
        return run_report(args);
    }
    let methods = parse_methods(args.methods.as_deref().unwrap_or("brute,volsky"))?;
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
        scenes.push((name.to_string(), load(name, args.width, args.height)?));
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

fn parse_methods(list: &str) -> Result<Vec<Method>, Error> {
    let methods: Vec<Method> =
        list.split(',').map(|m| Method::parse_field("--methods", m.trim())).collect::<Result<_, _>>()?;
    if methods.is_empty() {
        return Err(param("--methods", list, "one or more of brute, volsky, engelhardt2010, chen2011, ali2016"));
    }
    Ok(methods)
}

/// `--report`: the paper's tables and figures, written with charts.
fn run_report(args: BenchArgs) -> Result<(), Error> {
    let all = Method::ALL.iter().map(|m| m.name()).collect::<Vec<_>>().join(",");
    let methods = parse_methods(args.methods.as_deref().unwrap_or(&all))?;
    if !methods.contains(&Method::Volsky) {
        return Err(param("--methods", methods.len(), "a list that holds volsky (the budget and the quality target)"));
    }
    // --quick's defaults, where the flags were left at theirs.
    let quick_default = |v: u32, full: u32, quick: u32| if args.quick && v == full { quick } else { v };
    let width = quick_default(args.width, 1920, 320);
    let height = quick_default(args.height, 1080, 180);
    let frames = quick_default(args.frames, 5, 2);
    let reference_steps = quick_default(args.reference_steps, 512, 256);
    let default_scenes = "default,side-lit,sun-behind,horizon,high-altitude,high-sun";
    let scene_list =
        if args.quick && args.scenes == default_scenes { "default,side-lit" } else { args.scenes.as_str() };
    let default_steps = "8,12,16,24,32,48,64,80,96,112,128,144,160,176,192,224,256,320,384,448";
    let steps_list = if args.quick && args.equal_quality_steps == default_steps {
        "16,32,64,128"
    } else {
        &args.equal_quality_steps
    };
    let step_counts: Vec<u32> =
        bench::parse_steps("--equal-quality-steps", steps_list)?.into_iter().filter(|&n| n < reference_steps).collect();
    let mut scenes = Vec::new();
    for name in scene_list.split(',').map(str::trim).filter(|n| !n.is_empty()) {
        scenes.push((name.to_string(), load(name, width, height)?));
    }
    if scenes.is_empty() {
        return Err(param("--scenes", scene_list, "one or more embedded scene names or scene files"));
    }
    let resolutions = vec![(width, height), (width * 4 / 3, height * 4 / 3), (width * 2, height * 2)];
    for &(w, h) in &resolutions {
        check_range("--width", w as f64, 16.0, 8192.0)?;
        check_range("--height", h as f64, 16.0, 8192.0)?;
    }
    let bench =
        bench::BenchConfig { width, height, frames, reference_steps, equal_quality_steps: step_counts, methods };
    bench::check_config(&scenes, &bench)?;
    let config = bench::paper::PaperConfig { bench, scenes, resolutions };
    let ctx = Context::new()?;
    let mut renderer = Renderer::new(&ctx);
    eprintln!("volsky bench --report: {width}x{height} on {}", ctx.adapter_name());
    let bar = indicatif::ProgressBar::new(bench::paper::units(&config));
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} {elapsed} {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    // Without a terminal the bar is hidden, and so would be its lines.
    let log = |line: &str| if bar.is_hidden() { eprintln!("{line}") } else { bar.println(line) };
    let report = bench::paper::run(&mut renderer, &config, log, || bar.inc(1))?;
    bar.finish_and_clear();
    let dir = crate::report::report_dir(&args.out, &report.adapter);
    crate::report::write(&dir, &report)?;
    println!("{}", crate::report::markdown(&report));
    println!("report written to {}", dir.display());
    Ok(())
}

/// A scene by name or file at the bench's size, checked against the terrain.
fn load(name: &str, width: u32, height: u32) -> Result<Scene, Error> {
    let mut scene = Scene::named_or_file(name)?;
    scene.output.width = width;
    scene.output.height = height;
    volsky::world::check_scene(&scene)?;
    Ok(scene)
}

fn run_near(args: BenchArgs) -> Result<(), Error> {
    for (field, v) in [("--flip-width", args.flip_width), ("--flip-height", args.flip_height)] {
        check_range(field, v as f64, 16.0, 8192.0)?;
    }
    let light_counts = bench::parse_counts(
        "--light-counts",
        &args.light_counts,
        volsky::params::media::MAX_LIGHTS as u32,
        "light counts",
    )?;
    if light_counts.is_empty() {
        return Err(param("--light-counts", &args.light_counts, "one or more light counts"));
    }
    let mut preset_scenes = Vec::new();
    for name in args.preset_scenes.split(',').map(str::trim).filter(|n| !n.is_empty()) {
        preset_scenes.push((name.to_string(), load(name, args.width, args.height)?));
    }
    let config = bench::near::NearBenchConfig {
        width: args.width,
        height: args.height,
        frames: args.frames,
        flip_width: args.flip_width,
        flip_height: args.flip_height,
        reference_steps: args.reference_steps,
        light_scene: (args.light_scene.clone(), load(&args.light_scene, args.width, args.height)?),
        light_counts,
        preset_scenes,
    };
    bench::near::check_config(&config)?;
    let ctx = Context::new()?;
    let mut renderer = Renderer::new(&ctx);
    eprintln!("volsky bench --near: {}x{} on {}", args.width, args.height, ctx.adapter_name());
    let r = bench::near::run(&mut renderer, &config, |line| eprintln!("{line}"))?;
    let f = |v: Option<f64>, scale: f64, unit: &str| v.map(|s| format!("{:.1}{unit}", s * scale)).unwrap_or("-".into());
    println!("adapter: {} ({})", r.adapter, r.timing);
    println!("{}x{}, median of {} interleaved frames", r.width, r.height, r.frames);
    println!();
    println!("Local lights (scene {}, a seeded random subset of its lights)", r.light_scene);
    println!(
        "| lights | lights per cluster (mean / most) | halos per tile (mean / most) | frame ms | near ms | wall ms | frame / first | wall / first |"
    );
    println!("|---:|---:|---:|---:|---:|---:|---:|---:|");
    for l in &r.lights {
        println!(
            "| {} | {:.2} / {} | {:.2} / {} | {:.1} | {} | {:.1} | {:.2}x | {:.2}x |",
            l.lights,
            l.lights_per_cluster_mean,
            l.lights_per_cluster_max,
            l.halos_per_tile_mean,
            l.halos_per_tile_max,
            l.timing.total_ms,
            f(l.near_ms, 1.0, ""),
            l.timing.wall_ms,
            l.frame_ratio,
            l.wall_ratio
        );
    }
    println!();
    println!(
        "Presets (Algorithm 1, the paper's Table 3): FLIP at {}x{} against brute force with {} steps, at the exposure the scene's settings give it",
        r.flip_width, r.flip_height, r.reference_steps
    );
    println!(
        "froxel passes by wall clock: the frame's wall ms less that of the same frame with a 4x4x4 froxel grid and no halos"
    );
    println!(
        "| scene | preset | T1 / T2 | frame ms | near ms | near share | wall ms | froxel wall ms | froxel share | FLIP mean | FLIP p99 |"
    );
    println!("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for p in &r.presets {
        println!(
            "| {} | {} | {} / {} | {:.1} | {} | {} | {:.1} | {:.1} | {:.1} % | {:.4} | {:.4} |",
            p.scene,
            p.preset,
            p.t1,
            p.t2,
            p.timing.total_ms,
            f(p.near_ms, 1.0, ""),
            f(p.near_share, 100.0, " %"),
            p.timing.wall_ms,
            p.froxel_wall_ms,
            100.0 * p.froxel_wall_share,
            p.flip.mean,
            p.flip.p99
        );
    }
    if let Some(path) = &args.json {
        write_json(path, &serde_json::to_value(&r).expect("the report serialises"))?;
    }
    Ok(())
}

/// The bench's tables: per scene and method, then equal quality per scene
/// for each searched method.
fn print_bench(r: &volsky::bench::BenchReport) {
    let f = |v: Option<f64>, unit: &str| v.map(|s| format!("{s:.2}{unit}")).unwrap_or_else(|| "-".into());
    println!("adapter: {} ({})", r.adapter, r.timing);
    println!(
        "{}x{}, median of {} interleaved frames, FLIP against brute force with {} steps",
        r.width, r.height, r.frames, r.reference_steps
    );
    println!(
        "| scene | method | steps | frame ms | volumetric ms | FLIP mean | FLIP p99 | rays/pixel | fetches/pixel | table bytes/pixel |"
    );
    println!("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|");
    for s in &r.scenes {
        let chosen = s.equal_quality.iter().filter_map(|e| e.chosen.as_ref());
        for m in s.methods.iter().chain(chosen) {
            println!(
                "| {} | {} | {} | {:.1} | {} | {:.4} | {:.4} | {:.4} | {:.2} | {:.0} |",
                s.scene,
                m.method,
                m.steps,
                m.timing.total_ms,
                f(m.timing.volumetric_ms, ""),
                m.flip.mean,
                m.flip.p99,
                m.rays_per_pixel,
                m.fetches_per_pixel,
                m.table_bytes_per_pixel
            );
        }
    }
    if r.equal_quality_means.is_empty() {
        println!("equal quality: not searched (no volsky, no other method, or --equal-quality-steps empty)");
        return;
    }
    for means in &r.equal_quality_means {
        let method = means.method;
        println!();
        println!(
            "Equal quality: {method}'s step count that reaches volsky's mean FLIP, and volsky's speed-ups over it"
        );
        println!(
            "| scene | volsky FLIP | {method} steps | {method} FLIP | volumetric speedup | frame speedup | fewer fetches | frame ceiling |"
        );
        println!("|---|---:|---:|---:|---:|---:|---:|---:|");
        for s in &r.scenes {
            let Some(e) = s.equal_quality.iter().find(|e| e.method == method) else { continue };
            let (steps, flip) = match &e.chosen {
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
                match (e.volumetric_speedup, e.volumetric_speedup_lower_bound) {
                    (None, Some(b)) => format!("> {b:.2}x"),
                    (v, _) => f(v, "x"),
                },
                f(e.frame_speedup, "x"),
                f(e.fetch_ratio, "x"),
                f(e.frame_speedup_ceiling, "x")
            );
        }
        println!(
            "geometric mean over the scenes ({method}): {} in the volumetric passes, {} per frame, {} fewer shadow-map fetches",
            f(means.volumetric_speedup, "x"),
            f(means.frame_speedup, "x"),
            f(means.fetch_ratio, "x")
        );
        if !means.scenes_without_equal_quality.is_empty() {
            println!(
                "no {method} step count tried reached volsky's quality on: {} (left out of the means; volsky's advantage there is larger than any ratio shown)",
                means.scenes_without_equal_quality.join(", ")
            );
        }
    }
}

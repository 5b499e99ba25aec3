//! `volsky sweep`: a method (volsky by default) against converged brute
//! force over seeded random views (volsky::sweep runs and scores them).

use crate::write_json;
use clap::Args;
use std::path::PathBuf;
use volsky::params::check_range;
use volsky::sweep;
use volsky::{Context, Error, Method, Renderer, Scene};

#[derive(Args)]
pub struct SweepArgs {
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
    /// The method to score: volsky, or a baseline (engelhardt2010).
    #[arg(long, default_value = "volsky")]
    method: String,
    /// Steps of the brute force scored beside the method.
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

pub fn run(args: SweepArgs) -> Result<(), Error> {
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
        method: Method::parse(&args.method)?,
    };
    let name = config.method.name();
    let views = sweep::views(&base, &config)?;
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
        "| view | kind | agl m | pitch | sun el | {name} mean | {name} p99 | brute {} mean | brute {} p99 | rays marched |",
        args.brute_steps, args.brute_steps
    );
    println!("|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|");
    let report = sweep::report(&mut renderer, &base, &config, &views, |r| {
        let v = &r.view;
        println!(
            "| {} | {} | {:.0} | {:.1} | {:.1} | {:.4} | {:.4} | {:.4} | {:.4} | {} |",
            v.index,
            v.kind,
            v.agl_m,
            v.pitch_deg,
            v.sun_elevation_deg,
            r.tested.mean,
            r.tested.p99,
            r.brute.mean,
            r.brute.p99,
            r.samples.map(|s| s.ray_marched).unwrap_or(0)
        );
    })?;
    println!(
        "median mean FLIP: {name} {:.4}, brute force {} steps {:.4}; worst {name} {:.4}",
        report.median_flip_mean, args.brute_steps, report.median_brute_flip_mean, report.worst_flip_mean
    );
    let mut by_error: Vec<&sweep::ViewResult> = report.views.iter().collect();
    by_error.sort_by(|a, b| b.tested.mean.total_cmp(&a.tested.mean));
    println!("worst views:");
    for r in by_error.iter().take(args.worst) {
        println!(
            "  view {} (mean {:.4}, p99 {:.4}): volsky render --method {name} {}",
            r.view.index,
            r.tested.mean,
            r.tested.p99,
            r.view.render_flags(args.width, args.height)
        );
    }
    let goals = sweep::Goals::default();
    if report.failures.is_empty() {
        println!(
            "goals met: every view mean <= {}, p99 <= {}, median <= {}",
            goals.max_view_mean, goals.max_view_p99, goals.max_median
        );
    } else {
        println!("goals missed:");
        for f in &report.failures {
            println!("  {f}");
        }
    }
    if let Some(path) = &args.json {
        write_json(path, &serde_json::to_value(&report).expect("the report serialises"))?;
    }
    Ok(())
}

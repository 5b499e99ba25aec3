//! The far level over seeded random views (volsky::sweep), at the defaults,
//! against 512-step brute force: every view's mean FLIP at most 0.008 and
//! its p99 at most 0.08, the median over the views at most 0.004, and no
//! view black with the sun up. These are the goals of the far level, not
//! bounds fitted to what it measures; lavapipe measured the numbers in the
//! comment of `far_level_meets_its_goals_over_random_views`. Fails, never
//! skips, when no adapter is found under CI or VOLSKY_REQUIRE_GPU.

use volsky::sweep::{self, Goals, SweepConfig};
use volsky::{Renderer, Scene};

/// Views in the CI sweep (the issue asks for at least 24) and their seed.
const VIEWS: u32 = 24;
const SEED: u64 = 1;

mod common;
use common::gpu;

/// Lavapipe (llvmpipe, LLVM 15.0.6) measured, seed 1, with multiple
/// scattering (eleventh round): median 0.0024, worst view 0.0047 (view 18,
/// 7.5 km up into a sun 1.6 degrees high), worst p99 0.055 (view 23, from
/// orbit; 0.069 before the horizon band reached 2.5 pixels into the sky,
/// far::HORIZON_BAND_SKY_PIXELS); brute force at 128 steps had a median of
/// 0.0005. (An earlier round's code measured 0.0021, 0.0044 and 0.027.)
#[test]
fn far_level_meets_its_goals_over_random_views() {
    let Some(ctx) = gpu() else { return };
    let mut renderer = Renderer::new(&ctx);
    let base = Scene::default_scene();
    let config = SweepConfig { views: VIEWS, seed: SEED, ..SweepConfig::default() };
    assert_eq!((config.width, config.height, config.reference_steps), (320, 180, 512));
    let views = sweep::random_views(VIEWS, SEED, base.terrain.size_m, base.atmosphere.bottom_radius_m);
    let results = sweep::run(&mut renderer, &base, &config, &views, |r| {
        eprintln!(
            "view {:>2} {:<5} agl {:>7.0} m pitch {:>5.1} sun {:>5.1}: volsky {:.4} / {:.4}, brute {} {:.4} / {:.4}",
            r.view.index,
            r.view.kind,
            r.view.agl_m,
            r.view.pitch_deg,
            r.view.sun_elevation_deg,
            r.tested.mean,
            r.tested.p99,
            config.comparison_steps,
            r.brute.mean,
            r.brute.p99
        );
    })
    .unwrap();
    assert_eq!(results.len(), VIEWS as usize);
    let (median, brute_median) = sweep::medians(&results);
    eprintln!("median: volsky {median:.4}, brute force {brute_median:.4}");
    let failures = sweep::failures(&results, &Goals::default());
    let commands: Vec<String> = results
        .iter()
        .filter(|r| failures.iter().any(|f| f.starts_with(&format!("view {}:", r.view.index))))
        .map(|r| format!("volsky render {}", r.view.render_flags(config.width, config.height)))
        .collect();
    assert!(failures.is_empty(), "{failures:#?}\nre-render with:\n{}", commands.join("\n"));
}

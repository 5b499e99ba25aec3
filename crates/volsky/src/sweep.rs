//! Seeded random-view sweeps: the far level against converged brute force
//! over what a flight simulator sees, not over one view. Each view is
//! rendered with the method under test (volsky by default), with brute force at the reference's step count
//! (the converged image) and with brute force at `comparison_steps` (what a
//! plain per-pixel march of that many steps achieves), and both are scored
//! against the reference with FLIP on the display images.
//!
//! The distribution ([`random_views`]):
//! - camera 20 m to 20 km above the ground (log-uniform), and one view in
//!   ten from orbit (100 to 400 km up, pitched so that the limb is in view);
//! - pitch -30 to +15 degrees, any heading;
//! - sun -4 to 85 degrees above the horizon, any azimuth, so it falls on
//!   screen, off screen and behind the camera;
//! - seven views in ten over the terrain tile, the rest past its edge.

use crate::composite::metrics;
use crate::error::Result;
use crate::far::SampleStats;
use crate::frame::{Method, RenderOptions, Renderer};
use crate::params::Scene;
use crate::rng::SplitMix64;

/// One random view: where the camera is, where it looks, where the sun is.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct View {
    pub index: u32,
    /// World x, y of the camera. units: m
    pub position_m: [f64; 2],
    /// Camera height above the ground at its x, y. units: m
    pub agl_m: f64,
    pub yaw_deg: f64,
    pub pitch_deg: f64,
    pub sun_elevation_deg: f64,
    pub sun_azimuth_deg: f64,
    /// "low" (below 2 km), "high" or "orbit", for reading the results.
    pub kind: &'static str,
}

impl View {
    /// The scene with this view's camera and sun.
    pub fn apply(&self, base: &Scene) -> Scene {
        let mut s = base.clone();
        s.camera.position_m = [self.position_m[0], self.position_m[1], 0.0];
        s.camera.agl_m = Some(self.agl_m);
        s.camera.yaw_deg = self.yaw_deg;
        s.camera.pitch_deg = self.pitch_deg;
        s.camera.roll_deg = 0.0;
        s.sun.elevation_deg = self.sun_elevation_deg;
        s.sun.azimuth_deg = self.sun_azimuth_deg;
        s
    }

    /// The `volsky render` flags that render this view again.
    pub fn render_flags(&self, width: u32, height: u32) -> String {
        format!(
            "--camera-pos {:.1},{:.1},0 --camera-agl-m {:.1} --camera-yaw-deg {:.2} --camera-pitch-deg {:.2} \
             --sun-elevation-deg {:.2} --sun-azimuth-deg {:.2} --width {width} --height {height}",
            self.position_m[0],
            self.position_m[1],
            self.agl_m,
            self.yaw_deg,
            self.pitch_deg,
            self.sun_elevation_deg,
            self.sun_azimuth_deg
        )
    }
}

/// Share of views from orbit.
const ORBIT_SHARE: f64 = 0.1;
/// Share of views whose camera is over the terrain tile.
const OVER_TERRAIN_SHARE: f64 = 0.7;

/// `count` views drawn from the sweep's distribution with `seed`, for a
/// terrain tile of side `terrain_size_m` centred on the origin, on a planet
/// of radius `bottom_radius_m`.
pub fn random_views(count: u32, seed: u64, terrain_size_m: f64, bottom_radius_m: f64) -> Vec<View> {
    let mut rng = SplitMix64(seed);
    let half = 0.5 * terrain_size_m;
    (0..count)
        .map(|index| {
            let orbit = rng.uniform(0.0, 1.0) < ORBIT_SHARE;
            let over_terrain = rng.uniform(0.0, 1.0) < OVER_TERRAIN_SHARE;
            let position_m = if over_terrain {
                [rng.uniform(-half, half), rng.uniform(-half, half)]
            } else {
                // Past the edge: up to another half tile beyond it.
                let angle = rng.uniform(0.0, std::f64::consts::TAU);
                let r = rng.uniform(1.0, 1.5) * half / angle.cos().abs().max(angle.sin().abs());
                [r * angle.cos(), r * angle.sin()]
            };
            let (agl_m, pitch_deg) = if orbit {
                let agl = rng.uniform(100_000.0, 400_000.0);
                // The horizon's dip below the horizontal seen from there.
                let dip = (bottom_radius_m / (bottom_radius_m + agl)).acos().to_degrees();
                (agl, rng.uniform(-dip - 20.0, -dip + 10.0))
            } else {
                (20.0 * 1000f64.powf(rng.uniform(0.0, 1.0)), rng.uniform(-30.0, 15.0))
            };
            View {
                index,
                position_m,
                agl_m,
                yaw_deg: rng.uniform(0.0, 360.0),
                pitch_deg,
                sun_elevation_deg: rng.uniform(-4.0, 85.0),
                sun_azimuth_deg: rng.uniform(0.0, 360.0),
                kind: if orbit {
                    "orbit"
                } else if agl_m < 2_000.0 {
                    "low"
                } else {
                    "high"
                },
            }
        })
        .collect()
}

/// Mean and 99th-percentile FLIP of a display image against the reference.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Flip {
    pub mean: f64,
    pub p99: f64,
}

/// What one view measured.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ViewResult {
    pub view: View,
    /// The method under test (SweepConfig::method) against the reference.
    pub tested: Flip,
    /// Brute force at the comparison step count against the reference.
    pub brute: Flip,
    /// Mean display value of the reference image, 0 .. 255 (black views
    /// with the sun up are failures, not perfect matches).
    pub reference_mean_value: f64,
    pub tested_mean_value: f64,
    /// The far level's counts for this view (epipolar methods).
    pub samples: Option<SampleStats>,
}

/// The sweep's settings.
#[derive(Debug, Clone)]
pub struct SweepConfig {
    pub views: u32,
    pub seed: u64,
    pub width: u32,
    pub height: u32,
    /// Steps of the converged brute-force reference.
    pub reference_steps: u32,
    /// Steps of the brute force shown beside the method under test.
    pub comparison_steps: u32,
    /// The method under test (volsky by default).
    pub method: Method,
}

impl Default for SweepConfig {
    fn default() -> Self {
        Self {
            views: 24,
            seed: 1,
            width: 320,
            height: 180,
            reference_steps: 512,
            comparison_steps: 128,
            method: Method::Volsky,
        }
    }
}

fn rgb(rgba: &[u8]) -> Vec<u8> {
    rgba.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect()
}

fn mean_value(rgba: &[u8]) -> f64 {
    let v = rgb(rgba);
    v.iter().map(|&c| c as f64).sum::<f64>() / v.len() as f64
}

/// Renders every view of `views` on `base` (whose terrain, atmosphere and
/// quality it keeps) and scores it; `progress` sees each result as it comes.
pub fn run(
    renderer: &mut Renderer,
    base: &Scene,
    config: &SweepConfig,
    views: &[View],
    mut progress: impl FnMut(&ViewResult),
) -> Result<Vec<ViewResult>> {
    let mut out = run_methods(renderer, base, config, views, &[config.method], |_, r| progress(r))?;
    Ok(out.pop().expect("one method"))
}

/// As `run` for each of `methods` in place of config.method, rendering
/// each view's reference and comparison brute force once for all of them;
/// one list of results per method, in their order. `progress` sees (method
/// index, result).
pub fn run_methods(
    renderer: &mut Renderer,
    base: &Scene,
    config: &SweepConfig,
    views: &[View],
    methods: &[Method],
    mut progress: impl FnMut(usize, &ViewResult),
) -> Result<Vec<Vec<ViewResult>>> {
    let mut results: Vec<Vec<ViewResult>> = methods.iter().map(|_| Vec::with_capacity(views.len())).collect();
    for view in views {
        let mut scene = view.apply(base);
        scene.output.width = config.width;
        scene.output.height = config.height;
        scene.output.set_fixed_exposure(metrics::COMPARISON_EXPOSURE);
        let options = RenderOptions::default();
        let mut reference_scene = scene.clone();
        reference_scene.quality.steps = config.reference_steps;
        let reference = renderer.render(&reference_scene, Method::Brute, &options)?.ldr;
        let mut brute_scene = scene.clone();
        brute_scene.quality.steps = config.comparison_steps;
        let brute = renderer.render(&brute_scene, Method::Brute, &options)?;
        let score = |ldr: &[u8]| {
            let (mean, p99) =
                metrics::flip_stats(&metrics::flip_map(config.width, config.height, &rgb(&reference), &rgb(ldr)));
            Flip { mean, p99 }
        };
        let brute_flip = score(&brute.ldr);
        for (i, &method) in methods.iter().enumerate() {
            let tested = renderer.render(&scene, method, &options)?;
            let result = ViewResult {
                view: view.clone(),
                tested: score(&tested.ldr),
                brute: brute_flip,
                reference_mean_value: mean_value(&reference),
                tested_mean_value: mean_value(&tested.ldr),
                samples: tested.stats.samples,
            };
            progress(i, &result);
            results[i].push(result);
        }
    }
    Ok(results)
}

/// The sweep's quality goals at the defaults (issue: far level on every view).
#[derive(Debug, Clone, Copy)]
pub struct Goals {
    /// Most mean FLIP of any view.
    pub max_view_mean: f64,
    /// Most 99th-percentile FLIP of any view.
    pub max_view_p99: f64,
    /// Most median over the views of the mean FLIP.
    pub max_median: f64,
}

impl Default for Goals {
    fn default() -> Self {
        Self { max_view_mean: 0.008, max_view_p99: 0.08, max_median: 0.004 }
    }
}

/// A display image whose mean value is under this (of 255) counts as black.
pub const BLACK_MEAN_VALUE: f64 = 1.0;

/// The median of the views' mean FLIP for the method under test and for
/// brute force.
pub fn medians(results: &[ViewResult]) -> (f64, f64) {
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        let n = v.len();
        if n == 0 {
            f64::NAN
        } else if n % 2 == 1 {
            v[n / 2]
        } else {
            0.5 * (v[n / 2 - 1] + v[n / 2])
        }
    };
    (median(results.iter().map(|r| r.tested.mean).collect()), median(results.iter().map(|r| r.brute.mean).collect()))
}

/// Every way the results miss the goals, one line each (empty: all met).
/// A view that renders black with the sun above the horizon fails: black
/// matches black perfectly, so FLIP alone would pass it.
pub fn failures(results: &[ViewResult], goals: &Goals) -> Vec<String> {
    let mut out = Vec::new();
    for r in results {
        let v = &r.view;
        if r.tested.mean > goals.max_view_mean {
            out.push(format!("view {}: mean FLIP {:.4} > {}", v.index, r.tested.mean, goals.max_view_mean));
        }
        if r.tested.p99 > goals.max_view_p99 {
            out.push(format!("view {}: p99 FLIP {:.4} > {}", v.index, r.tested.p99, goals.max_view_p99));
        }
        if v.sun_elevation_deg > 0.0
            && (r.reference_mean_value < BLACK_MEAN_VALUE || r.tested_mean_value < BLACK_MEAN_VALUE)
        {
            out.push(format!(
                "view {}: black with the sun {:.1} deg up (mean value: reference {:.2}, tested {:.2})",
                v.index, v.sun_elevation_deg, r.reference_mean_value, r.tested_mean_value
            ));
        }
    }
    let (median, _) = medians(results);
    // A NaN median (no views) fails too.
    if median.is_nan() || median > goals.max_median {
        out.push(format!("median mean FLIP {median:.4} > {}", goals.max_median));
    }
    out
}

/// A whole sweep: its settings, each view's result and the summary, as
/// `volsky sweep --json` writes it.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SweepReport {
    pub adapter: String,
    pub seed: u64,
    pub width: u32,
    pub height: u32,
    pub reference_steps: u32,
    pub brute_steps: u32,
    /// The method under test (SweepConfig::method).
    pub method: &'static str,
    pub median_flip_mean: f64,
    pub median_brute_flip_mean: f64,
    pub worst_flip_mean: f64,
    /// The goals (`Goals::default`) that views missed; empty when all met.
    pub failures: Vec<String>,
    pub views: Vec<ViewResult>,
}

/// The random views of `config` on `base`, each checked (ranges, camera
/// above the terrain) before any GPU work.
pub fn views(base: &Scene, config: &SweepConfig) -> Result<Vec<View>> {
    let views = random_views(config.views, config.seed, base.terrain.size_m, base.atmosphere.bottom_radius_m);
    for v in &views {
        let mut s = v.apply(base);
        s.output.width = config.width;
        s.output.height = config.height;
        crate::world::check_scene(&s)?;
    }
    Ok(views)
}

/// Runs the sweep (`run`) and summarises it.
pub fn report(
    renderer: &mut Renderer,
    base: &Scene,
    config: &SweepConfig,
    views: &[View],
    progress: impl FnMut(&ViewResult),
) -> Result<SweepReport> {
    let results = run(renderer, base, config, views, progress)?;
    let (median, brute_median) = medians(&results);
    Ok(SweepReport {
        adapter: renderer.context().adapter_name(),
        seed: config.seed,
        width: config.width,
        height: config.height,
        reference_steps: config.reference_steps,
        brute_steps: config.comparison_steps,
        method: config.method.name(),
        median_flip_mean: median,
        median_brute_flip_mean: brute_median,
        worst_flip_mean: results.iter().map(|r| r.tested.mean).fold(0.0, f64::max),
        failures: failures(&results, &Goals::default()),
        views: results,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn views_are_seeded_and_cover_the_distribution() {
        let a = random_views(400, 7, 40_960.0, 6.36e6);
        assert_eq!(a, random_views(400, 7, 40_960.0, 6.36e6));
        assert_ne!(a, random_views(400, 8, 40_960.0, 6.36e6));
        let share = |f: &dyn Fn(&View) -> bool| a.iter().filter(|v| f(v)).count() as f64 / a.len() as f64;
        assert!((0.05..0.15).contains(&share(&|v| v.kind == "orbit")));
        assert!((0.2..0.4).contains(&share(&|v| v.position_m[0].abs().max(v.position_m[1].abs()) > 20_480.0)));
        assert!(share(&|v| v.sun_elevation_deg < 0.0) > 0.02);
        assert!(share(&|v| v.agl_m < 100.0) > 0.1);
        for v in a.iter().filter(|v| v.kind != "orbit") {
            assert!((20.0..=20_000.0).contains(&v.agl_m), "{v:?}");
            assert!((-30.0..=15.0).contains(&v.pitch_deg), "{v:?}");
        }
        for v in &a {
            assert!((-4.0..=85.0).contains(&v.sun_elevation_deg) && (0.0..360.0).contains(&v.sun_azimuth_deg));
            let s = v.apply(&Scene::default_scene());
            s.validate().unwrap_or_else(|e| panic!("view {v:?}: {e}"));
        }
    }

    fn result(mean: f64, p99: f64, reference: f64, tested: f64, sun: f64) -> ViewResult {
        let view = random_views(1, 1, 40_960.0, 6.36e6).remove(0);
        ViewResult {
            view: View { sun_elevation_deg: sun, ..view },
            tested: Flip { mean, p99 },
            brute: Flip { mean: 0.0, p99: 0.0 },
            reference_mean_value: reference,
            tested_mean_value: tested,
            samples: None,
        }
    }

    /// Each goal fails when missed; black frames with the sun up fail even
    /// though black matches black with a FLIP of 0.
    #[test]
    fn failures_name_every_missed_goal() {
        let g = Goals::default();
        assert!(failures(&[result(0.002, 0.02, 80.0, 80.0, 10.0)], &g).is_empty());
        let f = failures(&[result(0.009, 0.02, 80.0, 80.0, 10.0)], &g);
        assert!(f.iter().any(|m| m.contains("mean FLIP 0.0090")) && f.iter().any(|m| m.starts_with("median")));
        assert!(failures(&[result(0.002, 0.09, 80.0, 80.0, 10.0)], &g).iter().any(|m| m.contains("p99")));
        let median = [result(0.005, 0.02, 80.0, 80.0, 10.0), result(0.005, 0.02, 80.0, 80.0, 10.0)];
        assert_eq!(failures(&median, &g).len(), 1);
        assert!(failures(&[result(0.0, 0.0, 0.0, 0.0, 10.0)], &g).iter().any(|m| m.contains("black")));
        assert!(failures(&[result(0.0, 0.0, 80.0, 0.2, 10.0)], &g).iter().any(|m| m.contains("black")));
        assert!(failures(&[result(0.0, 0.0, 0.0, 0.0, -3.0)], &g).is_empty());
    }
}

//! `volsky bench --near`: the near level's costs (issue 12's benchmark).
//! - Local lights: one scene with 1, 16, ... of its lights (a seeded
//!   random subset), each timed beside the others, relative to the first.
//! - Algorithm 1's presets (the paper's Table 3): each fog scene at every
//!   preset, its time and the near level's share of the frame, and its
//!   FLIP against converged brute force with the same media and lights.
//!
//! Brute force through media at full size takes hours on a CPU adapter, so
//! FLIP is scored at its own (smaller) size, at the exposure the scene's
//! own settings give the reference; times are at the bench's size.
//! Per-pass timestamps give the near level's share. On lavapipe they do
//! not: a pass's time lands in other passes or between them (at 640 x 360,
//! airport-dusk's froxel lighting read 0.02 ms with 64 depth slices and
//! 2287 ms with 256, and the min-max tree's unchanged pass 0.1 and 95 ms),
//! so the wall clock of the whole render call is reported beside them, the
//! light ratios are taken from both, and the froxel passes are also timed
//! as the difference from the same frame with a 4 x 4 x 4 grid and no
//! halos (the froxel passes and the halo pass together).

use super::{comparison_scene, flip_of, time_interleaved, Timing};
use crate::error::{Error, Result};
use crate::frame::{Method, RenderOptions, Renderer};
use crate::params::{Scene, PRESETS};
use crate::rng::SplitMix64;
use crate::sweep::Flip;

/// The near level's passes (frame stats names).
pub const NEAR_PASSES: &[&str] =
    &["fog_shadow", "fog_density", "light_lists", "froxel_lighting", "froxel_integrate", "near_halos"];

/// The near bench's settings.
#[derive(Debug, Clone)]
pub struct NearBenchConfig {
    pub width: u32,
    pub height: u32,
    pub frames: u32,
    /// The size FLIP is scored at.
    pub flip_width: u32,
    pub flip_height: u32,
    /// Steps of the converged brute-force reference (at the FLIP size).
    pub reference_steps: u32,
    /// The scene whose lights are subsampled, and the light counts.
    pub light_scene: (String, Scene),
    pub light_counts: Vec<u32>,
    /// The scenes every preset runs on.
    pub preset_scenes: Vec<(String, Scene)>,
}

/// One light count.
#[derive(Debug, Clone, serde::Serialize)]
pub struct LightRow {
    pub lights: u32,
    pub timing: Timing,
    /// The near passes' GPU ms (None without timestamps).
    pub near_ms: Option<f64>,
    pub lights_per_cluster_mean: f64,
    pub lights_per_cluster_max: u32,
    /// Lights in a screen tile's halo list (each pixel integrates their
    /// halos), mean and most.
    pub halos_per_tile_mean: f64,
    pub halos_per_tile_max: u32,
    /// Frame time (GPU timestamps' sum) over the first row's.
    pub frame_ratio: f64,
    /// Wall clock of the render call over the first row's.
    pub wall_ratio: f64,
}

/// One scene at one preset.
#[derive(Debug, Clone, serde::Serialize)]
pub struct PresetRow {
    pub scene: String,
    pub preset: &'static str,
    /// Froxel depth slices (T1) and far steps (T2).
    pub t1: u32,
    pub t2: u32,
    pub timing: Timing,
    pub near_ms: Option<f64>,
    /// near_ms over the frame's GPU ms.
    pub near_share: Option<f64>,
    /// The same frame with a 4 x 4 x 4 froxel grid and no halos (the froxel
    /// and halo passes next to free; the fog volumes and far level
    /// unchanged), timed beside it.
    pub minimal_grid: Timing,
    /// The froxel passes by the wall clock: the difference of the two, and
    /// its share of the frame's wall clock.
    pub froxel_wall_ms: f64,
    pub froxel_wall_share: f64,
    /// Against brute force at the FLIP size, both at the exposure of
    /// `flip_exposure`.
    pub flip: Flip,
    /// The factor on radiance that the scene's exposure settings gave the
    /// reference. units: sr nm m^2 W^-1
    pub flip_exposure: f64,
}

#[derive(Debug, Clone, serde::Serialize)]
pub struct NearBenchReport {
    pub version: &'static str,
    pub adapter: String,
    pub timing: &'static str,
    pub width: u32,
    pub height: u32,
    pub frames: u32,
    pub flip_width: u32,
    pub flip_height: u32,
    pub reference_steps: u32,
    pub light_scene: String,
    pub lights: Vec<LightRow>,
    pub presets: Vec<PresetRow>,
}

fn near_ms(t: &Timing) -> Option<f64> {
    (!t.passes.is_empty())
        .then(|| t.passes.iter().filter(|(n, _)| NEAR_PASSES.contains(&n.as_str())).map(|(_, ms)| ms).sum())
}

/// `scene` with a seeded random subset of `n` of its lights (in their order).
pub fn with_light_subset(scene: &Scene, n: u32, seed: u64) -> Scene {
    let mut order: Vec<usize> = (0..scene.lights.len()).collect();
    let mut rng = SplitMix64(seed);
    for i in (1..order.len()).rev() {
        let j = (rng.next_u64() % (i as u64 + 1)) as usize;
        order.swap(i, j);
    }
    let mut keep: Vec<usize> = order.into_iter().take(n as usize).collect();
    keep.sort_unstable();
    let mut s = scene.clone();
    s.lights = keep.into_iter().map(|i| scene.lights[i].clone()).collect();
    s
}

/// Refuses settings that cannot run, before any rendering.
pub fn check_config(config: &NearBenchConfig) -> Result<()> {
    let (name, scene) = &config.light_scene;
    let available = scene.lights.len() as u32;
    if let Some(&n) = config.light_counts.iter().find(|&&n| n == 0 || n > available) {
        return Err(Error::Param(crate::ParamError {
            field: "--light-counts".into(),
            value: n.to_string(),
            allowed: format!("1 ..= {available} (the lights of scene {name})"),
        }));
    }
    for (name, scene) in &config.preset_scenes {
        if scene.quality.steps >= config.reference_steps {
            return Err(Error::Param(crate::ParamError {
                field: "--reference-steps".into(),
                value: config.reference_steps.to_string(),
                allowed: format!("more than scene {name}'s quality.steps ({})", scene.quality.steps),
            }));
        }
    }
    Ok(())
}

pub fn run(renderer: &mut Renderer, config: &NearBenchConfig, mut log: impl FnMut(&str)) -> Result<NearBenchReport> {
    check_config(config)?;
    let (w, h) = (config.width, config.height);
    let (light_name, light_base) = &config.light_scene;
    log(&format!("lights: scene {light_name}"));
    let base = comparison_scene(light_base, w, h)?;
    let configs: Vec<(Scene, Method)> =
        config.light_counts.iter().map(|&n| (with_light_subset(&base, n, 1), Method::Volsky)).collect();
    let mut per_cluster = Vec::new();
    for (scene, method) in &configs {
        let f = renderer.render(scene, *method, &RenderOptions::default())?;
        let near = f.stats.near.expect("a scene with lights has a near level");
        log(&format!(
            "  {:>4} lights: {:.2} per cluster (most {}), {:.2} halos per tile (most {})",
            scene.lights.len(),
            near.lights_per_cluster_mean,
            near.lights_per_cluster_max,
            near.halos_per_tile_mean,
            near.halos_per_tile_max
        ));
        per_cluster.push(near);
    }
    let timings = time_interleaved(renderer, &configs, config.frames)?;
    let first = timings[0].clone();
    let lights = config
        .light_counts
        .iter()
        .zip(timings)
        .zip(per_cluster)
        .map(|((&n, timing), near)| LightRow {
            lights: n,
            near_ms: near_ms(&timing),
            lights_per_cluster_mean: near.lights_per_cluster_mean,
            lights_per_cluster_max: near.lights_per_cluster_max,
            halos_per_tile_mean: near.halos_per_tile_mean,
            halos_per_tile_max: near.halos_per_tile_max,
            frame_ratio: timing.total_ms / first.total_ms,
            wall_ratio: timing.wall_ms / first.wall_ms,
            timing,
        })
        .collect();

    let mut presets = Vec::new();
    for (name, scene) in &config.preset_scenes {
        log(&format!("presets: scene {name}"));
        // Scored at the exposure the scene's own settings give the
        // reference (auto exposure unless it fixes one): the fixed
        // comparison exposure of the day scenes shows a dusk scene nearly
        // black, and nearly any error passes unseen there.
        let mut reference_scene = scene.clone();
        reference_scene.output.width = config.flip_width;
        reference_scene.output.height = config.flip_height;
        reference_scene.quality.steps = config.reference_steps;
        reference_scene.validate()?;
        let truth = renderer.render(&reference_scene, Method::Brute, &RenderOptions::default())?;
        let (reference, exposure) = (truth.ldr, truth.exposure.exposure);
        let mut small = comparison_scene(scene, config.flip_width, config.flip_height)?;
        small.output.set_fixed_exposure(exposure);
        let mut configs = Vec::new();
        let mut flips = Vec::new();
        log(&format!("  reference exposure {exposure:.4}"));
        for &(preset, _, _) in PRESETS {
            let mut s = small.clone();
            s.quality.apply_preset(preset)?;
            let f = renderer.render(&s, Method::Volsky, &RenderOptions::default())?;
            let flip = flip_of(config.flip_width, config.flip_height, &reference, &f.ldr);
            log(&format!("  {preset}: FLIP {:.4} at {}x{}", flip.mean, config.flip_width, config.flip_height));
            flips.push(flip);
            let mut full = comparison_scene(scene, w, h)?;
            full.quality.apply_preset(preset)?;
            // The halos are left to the froxels there: on a 4 x 4 x 4 grid
            // the halo radius (2 froxels) would span the screen and hand
            // every pixel every light. So the difference is the cost of the
            // froxel passes and the halo pass together.
            let mut minimal = full.clone();
            minimal.quality.froxels = [4, 4, 4];
            minimal.quality.halo_froxels = 0.0;
            for s in [&full, &minimal] {
                renderer.render(s, Method::Volsky, &RenderOptions::default())?;
            }
            configs.push((full, Method::Volsky));
            configs.push((minimal, Method::Volsky));
        }
        let timings = time_interleaved(renderer, &configs, config.frames)?;
        for ((&(preset, t1, t2), pair), flip) in PRESETS.iter().zip(timings.chunks_exact(2)).zip(flips) {
            let (timing, minimal_grid) = (pair[0].clone(), pair[1].clone());
            let near = near_ms(&timing);
            let froxel_wall_ms = timing.wall_ms - minimal_grid.wall_ms;
            presets.push(PresetRow {
                scene: name.clone(),
                preset,
                t1,
                t2,
                near_share: near.map(|n| n / timing.total_ms),
                near_ms: near,
                froxel_wall_share: froxel_wall_ms / timing.wall_ms,
                froxel_wall_ms,
                minimal_grid,
                timing,
                flip,
                flip_exposure: exposure,
            });
        }
    }
    Ok(NearBenchReport {
        version: env!("CARGO_PKG_VERSION"),
        adapter: renderer.context().adapter_name(),
        timing: if renderer.context().timestamps { "gpu_timestamps" } else { "cpu_wall_clock" },
        width: w,
        height: h,
        frames: config.frames,
        flip_width: config.flip_width,
        flip_height: config.flip_height,
        reference_steps: config.reference_steps,
        light_scene: light_name.clone(),
        lights,
        presets,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn light_subsets_are_seeded_and_nested_in_order() {
        let scene = Scene::named_or_file("airport-dusk").unwrap();
        let a = with_light_subset(&scene, 16, 1);
        let b = with_light_subset(&scene, 16, 1);
        assert_eq!(a.lights.len(), 16);
        assert_eq!(format!("{:?}", a.lights), format!("{:?}", b.lights));
        let all = with_light_subset(&scene, scene.lights.len() as u32, 1);
        assert_eq!(format!("{:?}", all.lights), format!("{:?}", scene.lights));
        // The first 16 of the seeded order are a subset of its first 64.
        let c = with_light_subset(&scene, 64, 1);
        for l in &a.lights {
            assert!(c.lights.iter().any(|m| format!("{m:?}") == format!("{l:?}")));
        }
    }
}

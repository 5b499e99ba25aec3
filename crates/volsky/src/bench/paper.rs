//! `volsky bench --report`: the paper's evaluation (Tan et al. 2020,
//! Tables 1 to 3 and Figs. 11 and 12) for every method on one adapter.
//! - Table 1: per-stage time of each method at the base size on the first
//!   scene, in the paper's columns (`paper_column` maps volsky's passes).
//!   The tables built once (optical depth, multiple scattering, sky
//!   irradiance) are timed apart, from a fresh renderer's first frame.
//! - Table 2: frame time and FPS of each method at three sizes, and the
//!   cost ratio from the first to the last (1080p to 4K by default).
//! - Table 3 and Fig. 11: per scene, each method's step counts timed
//!   cheapest first while the frame stays within volsky's (the budget);
//!   the largest that fits, and its FLIP against converged brute force.
//! - Fig. 12: the equal-quality bench (bench::run) over the scenes.
//!
//! Every timing is the median of interleaved frames (bench's
//! time_interleaved), in GPU timestamps where the adapter has them.

use super::{comparison_scene, flip_of, time_interleaved, BenchConfig, BenchReport, Timing};
use crate::error::Result;
use crate::frame::{Method, RenderOptions, Renderer, WorkCounts};
use crate::params::Scene;
use crate::sweep::Flip;

/// The paper's Table 1 columns, in its order (total last, computed).
pub const PAPER_COLUMNS: &[&str] =
    &["shadow map", "optical depth", "binary tree", "multi-light", "density", "integration"];

/// The paper's Table 1 column of one of volsky's passes (frame stats
/// names); None for the passes the paper leaves out of its stages (the
/// scene's own drawing, the composite, exposure and tone map).
pub fn paper_column(pass: &str) -> Option<&'static str> {
    Some(match pass {
        "shadow_map" | "spot_shadow_maps" => "shadow map",
        "optical_depth_lut" | "multiple_scattering_lut" | "sky_irradiance_lut" | "sky_view_lut" => "optical depth",
        "minmax_tree" => "binary tree",
        "light_lists" | "froxel_lighting" | "near_halos" => "multi-light",
        "fog_density" | "fog_shadow" => "density",
        "scene" | "composite" | "exposure" | "tonemap" => return None,
        // Every march, refinement, interpolation and upsampling pass.
        _ => "integration",
    })
}

/// The tables a renderer builds once per atmosphere, not per frame.
pub const TABLE_PASSES: &[&str] = &["optical_depth_lut", "multiple_scattering_lut", "sky_irradiance_lut"];

/// The report's settings.
#[derive(Debug, Clone)]
pub struct PaperConfig {
    /// The size of Tables 1 and 3 and the figures, the frames, the
    /// reference, the methods, and in `equal_quality_steps` the step counts
    /// that Table 3's and Fig. 12's searches try, cheapest first (Fig. 12
    /// is `bench::run_with` with this config).
    pub bench: BenchConfig,
    /// The scenes of Table 3, Figs. 11 and 12; the first is Tables 1 and 2's.
    pub scenes: Vec<(String, Scene)>,
    /// Table 2's sizes, smallest first.
    pub resolutions: Vec<(u32, u32)>,
}

/// One method's row of Table 1: ms per paper column, and the total.
#[derive(Debug, Clone, serde::Serialize)]
pub struct StageRow {
    pub method: &'static str,
    /// (column, ms) in PAPER_COLUMNS' order.
    pub stages: Vec<(&'static str, f64)>,
    /// Sum of the stages (the paper's "total": the volumetric work and the
    /// shadow map, without the scene's drawing and the composite).
    pub total_ms: f64,
    /// The whole frame's GPU ms.
    pub frame_ms: f64,
    /// The fastest and slowest timed frame.
    pub frame_ms_range: (f64, f64),
    pub work: WorkCounts,
    pub rays_per_pixel: f64,
    pub fetches_per_pixel: f64,
    /// Bytes of the atmosphere's tables read per pixel (WorkCounts::table_bytes).
    pub table_bytes_per_pixel: f64,
}

/// One method at one size (Table 2).
#[derive(Debug, Clone, serde::Serialize)]
pub struct ResolutionRow {
    pub method: &'static str,
    pub width: u32,
    pub height: u32,
    pub frame_ms: f64,
    /// The fastest and slowest timed frame.
    pub frame_ms_range: (f64, f64),
    pub fps: f64,
    pub work: WorkCounts,
}

/// One method on one scene within the time budget (Table 3, Fig. 11).
#[derive(Debug, Clone, serde::Serialize)]
pub struct BudgetRow {
    pub method: &'static str,
    /// The largest step count that fit (the method's own default for
    /// volsky); None if even the cheapest tried did not.
    pub steps: Option<u32>,
    pub frame_ms: Option<f64>,
    /// FLIP at that step count against converged brute force.
    pub flip: Option<Flip>,
    /// (steps, frame ms, volsky's frame ms in the same interleaved run,
    /// mean FLIP) of every count tried.
    pub tried: Vec<(u32, f64, f64, f64)>,
    /// Whether a count tried went over the budget; false when the largest
    /// count tried still fit (the method affords at least `steps`).
    pub limit_found: bool,
}

#[derive(Debug, Clone, serde::Serialize)]
pub struct BudgetScene {
    pub scene: String,
    /// volsky's frame ms at its defaults, timed alone (each candidate is
    /// held to volsky's time in its own interleaved run).
    pub budget_ms: f64,
    pub methods: Vec<BudgetRow>,
}

/// The whole report (`results.json`).
#[derive(Debug, Clone, serde::Serialize)]
pub struct PaperReport {
    pub version: &'static str,
    pub adapter: String,
    pub timing: &'static str,
    pub width: u32,
    pub height: u32,
    pub frames: u32,
    pub reference_steps: u32,
    /// The tables built once, ms each, from a fresh renderer's first frame.
    pub tables_built_once: Vec<(String, f64)>,
    pub table1: Vec<StageRow>,
    pub table2: Vec<ResolutionRow>,
    /// Per method: the last size's frame time over the first's.
    pub table2_cost_ratio: Vec<(&'static str, f64)>,
    pub table3: Vec<BudgetScene>,
    pub equal_quality: BenchReport,
}

fn stage_row(method: Method, timing: &Timing, work: WorkCounts, pixels: f64) -> StageRow {
    let stages: Vec<(&'static str, f64)> = PAPER_COLUMNS
        .iter()
        .map(|&c| {
            // + 0.0: an empty f64 sum is -0.0.
            let ms: f64 = timing.passes.iter().filter(|(p, _)| paper_column(p) == Some(c)).map(|(_, ms)| ms).sum();
            (c, ms + 0.0)
        })
        .collect();
    StageRow {
        method: method.name(),
        total_ms: stages.iter().map(|(_, ms)| ms).sum(),
        stages,
        frame_ms: timing.total_ms,
        frame_ms_range: timing.total_ms_range,
        work,
        rays_per_pixel: work.rays_marched as f64 / pixels,
        fetches_per_pixel: work.shadow_map_fetches as f64 / pixels,
        table_bytes_per_pixel: work.table_bytes() as f64 / pixels,
    }
}

/// Runs the report; `log` sees progress lines and `step` is called once
/// per unit of `units(config)`.
pub fn run(
    renderer: &mut Renderer,
    config: &PaperConfig,
    mut log: impl FnMut(&str),
    mut step: impl FnMut(),
) -> Result<PaperReport> {
    let (width, height) = (config.bench.width, config.bench.height);
    let (first_name, first) = config.scenes.first().expect("at least one scene");
    let base = comparison_scene(first, width, height)?;

    // The tables built once: a fresh renderer's first frame.
    let tables_built_once = {
        let mut fresh = Renderer::new(renderer.context());
        let f = fresh.render(&base, Method::Volsky, &RenderOptions::default())?;
        f.stats.passes.iter().filter(|(p, _)| TABLE_PASSES.contains(&p.as_str())).cloned().collect()
    };
    step();

    // Tables 1 and 2: every method on the first scene, at the base size
    // (Table 1) and at each of Table 2's, each size measured once (the base
    // size is Table 2's first in the CLI's sizes).
    let mut sizes = config.resolutions.clone();
    if !sizes.contains(&(width, height)) {
        sizes.insert(0, (width, height));
    }
    let mut table1 = Vec::new();
    let mut table2 = Vec::new();
    for &(w, h) in &sizes {
        log(&format!("tables 1 and 2: {first_name} at {w}x{h}"));
        let scene = comparison_scene(first, w, h)?;
        let mut works = Vec::new();
        for &m in &config.bench.methods {
            works.push(renderer.render(&scene, m, &RenderOptions::default())?.stats.work);
        }
        let configs: Vec<(Scene, Method)> = config.bench.methods.iter().map(|&m| (scene.clone(), m)).collect();
        let timings = time_interleaved(renderer, &configs, config.bench.frames)?;
        if (w, h) == (width, height) {
            let pixels = w as f64 * h as f64;
            table1 = config
                .bench
                .methods
                .iter()
                .zip(&timings)
                .zip(&works)
                .map(|((&m, t), &wk)| stage_row(m, t, wk, pixels))
                .collect();
        }
        if !config.resolutions.contains(&(w, h)) {
            step();
            continue;
        }
        for ((&m, t), work) in config.bench.methods.iter().zip(&timings).zip(works) {
            table2.push(ResolutionRow {
                method: m.name(),
                width: w,
                height: h,
                frame_ms: t.total_ms,
                frame_ms_range: t.total_ms_range,
                fps: 1e3 / t.total_ms,
                work,
            });
        }
        step();
    }
    let table2_cost_ratio = config
        .bench
        .methods
        .iter()
        .filter_map(|m| {
            let rows: Vec<&ResolutionRow> = table2.iter().filter(|r| r.method == m.name()).collect();
            Some((m.name(), rows.last()?.frame_ms / rows.first()?.frame_ms))
        })
        .collect();

    // Table 3 and Fig. 11, per scene; Fig. 12 scores against the same
    // references.
    let mut table3 = Vec::new();
    let mut references = Vec::new();
    for (name, s) in &config.scenes {
        log(&format!("table 3: {name}"));
        let scene = comparison_scene(s, width, height)?;
        let mut reference_scene = scene.clone();
        reference_scene.quality.steps = config.bench.reference_steps;
        let reference = renderer.render(&reference_scene, Method::Brute, &RenderOptions::default())?.ldr;
        references.push(reference.clone());
        let volsky = renderer.render(&scene, Method::Volsky, &RenderOptions::default())?;
        let budget = time_interleaved(renderer, &[(scene.clone(), Method::Volsky)], config.bench.frames)?[0].total_ms;
        let mut methods = Vec::new();
        for &m in &config.bench.methods {
            if m == Method::Volsky {
                methods.push(BudgetRow {
                    method: m.name(),
                    steps: Some(m.steps(&scene.quality)),
                    frame_ms: Some(budget),
                    flip: Some(flip_of(width, height, &reference, &volsky.ldr)),
                    tried: Vec::new(),
                    limit_found: true,
                });
                continue;
            }
            let mut row = BudgetRow {
                method: m.name(),
                steps: None,
                frame_ms: None,
                flip: None,
                tried: Vec::new(),
                limit_found: false,
            };
            for &steps in config.bench.equal_quality_steps.iter().filter(|&&n| n < config.bench.reference_steps) {
                let mut t = scene.clone();
                t.quality.steps = steps;
                let frame = renderer.render(&t, m, &RenderOptions::default())?;
                // Timed beside volsky, so that the machine's drift during
                // the search moves both alike.
                let pair = time_interleaved(renderer, &[(scene.clone(), Method::Volsky), (t, m)], config.bench.frames)?;
                let (ms, volsky_ms) = (pair[1].total_ms, pair[0].total_ms);
                let flip = flip_of(width, height, &reference, &frame.ldr);
                log(&format!(
                    "  {} {steps:>4} steps  {ms:.1} ms (volsky {volsky_ms:.1})  FLIP {:.4}",
                    m.name(),
                    flip.mean
                ));
                row.tried.push((steps, ms, volsky_ms, flip.mean));
                if ms > volsky_ms {
                    row.limit_found = true;
                    break;
                }
                row.steps = Some(steps);
                row.frame_ms = Some(ms);
                row.flip = Some(flip);
            }
            methods.push(row);
        }
        table3.push(BudgetScene { scene: name.clone(), budget_ms: budget, methods });
        step();
    }

    // Fig. 12: equal quality.
    log("fig. 12: equal quality");
    let equal_quality = super::run_with(renderer, &config.scenes, &config.bench, Some(&references), |line| log(line))?;
    step();
    let timing = if renderer.context().timestamps { "gpu_timestamps" } else { "cpu_wall_clock" };
    Ok(PaperReport {
        version: env!("CARGO_PKG_VERSION"),
        adapter: renderer.context().adapter_name(),
        timing,
        width,
        height,
        frames: config.bench.frames,
        reference_steps: config.bench.reference_steps,
        tables_built_once,
        table1,
        table2,
        table2_cost_ratio,
        table3,
        equal_quality,
    })
}

/// The units of work `run` reports through `step`, for a progress bar.
pub fn units(config: &PaperConfig) -> u64 {
    let base_apart = !config.resolutions.contains(&(config.bench.width, config.bench.height));
    1 + config.resolutions.len() as u64 + u64::from(base_apart) + config.scenes.len() as u64 + 1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn passes_map_to_the_papers_columns() {
        assert_eq!(paper_column("minmax_tree"), Some("binary tree"));
        assert_eq!(paper_column("froxel_lighting"), Some("multi-light"));
        assert_eq!(paper_column("march_refined"), Some("integration"));
        assert_eq!(paper_column("ali_upsample"), Some("integration"));
        assert_eq!(paper_column("tonemap"), None);
        for p in TABLE_PASSES {
            assert_eq!(paper_column(p), Some("optical depth"));
        }
    }
}

//! `volsky bench`: quality and speed of the methods, per bench scene, on one
//! adapter. For each scene: every method's FLIP against converged brute
//! force; the equal-quality search (the paper's Fig. 12): for every other
//! method with equal steps (brute, engelhardt2010), step counts cheapest
//! first up to the first at least as good as volsky; then every method and
//! those chosen configurations timed together, interleaved frame by frame. Speed-ups are ratios measured in one run on one adapter; the work
//! counts (rays marched, shadow-map texels, tree nodes) do not depend on it.

pub mod near;
pub mod paper;

use crate::composite::metrics;
use crate::error::{Error, Result};
use crate::frame::{Method, RenderOptions, Renderer, WorkCounts};
use crate::params::Scene;
use crate::sweep::Flip;

/// Passes that belong to the volumetric method itself are all but these,
/// which both methods run (the atmosphere's tables, shadow map, scene, and
/// the composite with its exposure and tone map).
pub const SHARED_PASSES: &[&str] = &[
    "optical_depth_lut",
    "multiple_scattering_lut",
    "sky_irradiance_lut",
    "shadow_map",
    "scene",
    "composite",
    "exposure",
    "tonemap",
];

/// The bench's settings.
#[derive(Debug, Clone)]
pub struct BenchConfig {
    pub width: u32,
    pub height: u32,
    /// Timed frames per configuration (after one untimed frame each).
    pub frames: u32,
    /// Steps of the converged brute-force reference.
    pub reference_steps: u32,
    /// Step counts the equal-quality search tries for each method with
    /// equal steps, cheapest first; empty skips the search.
    pub equal_quality_steps: Vec<u32>,
    pub methods: Vec<Method>,
}

/// One timed configuration: medians over the timed frames.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Timing {
    /// GPU ms per frame (timestamps), or wall clock without them.
    pub total_ms: f64,
    /// The fastest and the slowest of the timed frames' total_ms: the spread.
    pub total_ms_range: (f64, f64),
    /// The volumetric passes' GPU ms (all but SHARED_PASSES); None without timestamps.
    pub volumetric_ms: Option<f64>,
    /// GPU ms per pass.
    pub passes: Vec<(String, f64)>,
    /// Wall clock of the render call (submit, wait, read back).
    pub wall_ms: f64,
}

/// A method's results on one scene.
#[derive(Debug, Clone, serde::Serialize)]
pub struct MethodResult {
    pub method: &'static str,
    /// The step count its rays march (Method::steps: quality.steps, or volsky's far_steps).
    pub steps: u32,
    pub flip: Flip,
    pub timing: Timing,
    pub work: WorkCounts,
    /// Rays marched per pixel.
    pub rays_per_pixel: f64,
    /// Shadow-map texels read per pixel.
    pub fetches_per_pixel: f64,
    /// Bytes of the atmosphere's tables read per pixel (WorkCounts::table_bytes).
    pub table_bytes_per_pixel: f64,
    /// The far level's sample counts (volsky).
    pub samples: Option<crate::far::SampleStats>,
}

/// The equal-quality comparison of one method with volsky on one scene
/// (the paper's Fig. 12): the method's cheapest step count whose mean FLIP
/// is at most volsky's.
#[derive(Debug, Clone, serde::Serialize)]
pub struct EqualQuality {
    /// The method searched (one with equal steps: brute, engelhardt2010).
    pub method: &'static str,
    /// volsky's mean FLIP, which the method has to reach.
    pub target_flip_mean: f64,
    /// (steps, mean FLIP) of every step count tried.
    pub tried: Vec<(u32, f64)>,
    /// The first step count that reached the target, timed beside volsky;
    /// None if none tried did.
    pub chosen: Option<MethodResult>,
    /// The method's frame time over volsky's.
    pub frame_speedup: Option<f64>,
    /// The method's volumetric passes over volsky's.
    pub volumetric_speedup: Option<f64>,
    /// Where no count tried reached volsky's FLIP: the method's volumetric
    /// passes at the most steps tried, timed beside volsky, over volsky's.
    /// Reaching volsky's FLIP takes more steps, and more steps cost more,
    /// so its volumetric speed-up at equal quality is above this.
    pub volumetric_speedup_lower_bound: Option<f64>,
    pub wall_speedup: Option<f64>,
    /// The method's shadow-map texels over volsky's.
    pub fetch_ratio: Option<f64>,
    /// The passes every method runs, in volsky's frame: with free
    /// volumetric passes volsky's frame would take this long, which bounds
    /// its frame speedup on this adapter.
    pub volsky_shared_ms: Option<f64>,
    pub frame_speedup_ceiling: Option<f64>,
}

/// One scene's bench.
#[derive(Debug, Clone, serde::Serialize)]
pub struct SceneBench {
    pub scene: String,
    pub methods: Vec<MethodResult>,
    /// One per searched method (every benched method with equal steps,
    /// when volsky is benched and step counts are given).
    pub equal_quality: Vec<EqualQuality>,
}

/// A searched method's speed-ups at equal quality, as geometric means over
/// the scenes where it reached volsky's quality.
#[derive(Debug, Clone, serde::Serialize)]
pub struct EqualQualityMeans {
    pub method: &'static str,
    /// None if it reached volsky's quality on no scene.
    pub volumetric_speedup: Option<f64>,
    pub frame_speedup: Option<f64>,
    pub fetch_ratio: Option<f64>,
    /// Scenes where no step count tried reached volsky's quality (their
    /// speed-ups are lower bounds, and left out of the means).
    pub scenes_without_equal_quality: Vec<String>,
}

/// The whole bench.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BenchReport {
    /// volsky's version (the crate's) that ran the bench.
    pub version: &'static str,
    pub adapter: String,
    pub timing: &'static str,
    pub width: u32,
    pub height: u32,
    pub frames: u32,
    pub reference_steps: u32,
    pub scenes: Vec<SceneBench>,
    /// Per searched method, in the order of the bench's methods.
    pub equal_quality_means: Vec<EqualQualityMeans>,
}

/// One method's equal-quality search on a scene: the method, the (steps,
/// mean FLIP) tried, and the first step count that reached volsky's FLIP
/// with its FLIP and work.
type Search = (Method, Vec<(u32, f64)>, Option<(u32, Flip, WorkCounts)>);

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

fn geomean(v: &[f64]) -> Option<f64> {
    (!v.is_empty()).then(|| (v.iter().map(|x| x.ln()).sum::<f64>() / v.len() as f64).exp())
}

fn volumetric_ms(passes: &[(String, f64)]) -> Option<f64> {
    (!passes.is_empty())
        .then(|| passes.iter().filter(|(n, _)| !SHARED_PASSES.contains(&n.as_str())).map(|(_, ms)| ms).sum())
}

fn rgb(rgba: &[u8]) -> Vec<u8> {
    rgba.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect()
}

fn flip_of(width: u32, height: u32, reference: &[u8], test: &[u8]) -> Flip {
    let (mean, p99) = metrics::flip_stats(&metrics::flip_map(width, height, &rgb(reference), &rgb(test)));
    Flip { mean, p99 }
}

/// Times each (scene, method) over `frames` rounds, round-robin: frame k of
/// every configuration runs before frame k + 1 of any, so a machine that
/// speeds up or slows down during the run (a shared CPU adapter does) moves
/// all of them alike. Every configuration must have rendered once already,
/// which is its warm-up.
fn time_interleaved(renderer: &mut Renderer, configs: &[(Scene, Method)], frames: u32) -> Result<Vec<Timing>> {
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
        .map(|((t, p), w)| {
            let passes: Vec<(String, f64)> = p.into_iter().map(|(n, v)| (n, median(v))).collect();
            let range = (t.iter().copied().fold(f64::INFINITY, f64::min), t.iter().copied().fold(0.0, f64::max));
            Timing {
                total_ms: median(t),
                total_ms_range: range,
                volumetric_ms: volumetric_ms(&passes),
                passes,
                wall_ms: median(w),
            }
        })
        .collect())
}

/// `scene` at `width` x `height` and the fixed comparison exposure,
/// validated.
fn comparison_scene(scene: &Scene, width: u32, height: u32) -> Result<Scene> {
    let mut s = scene.clone();
    s.output.width = width;
    s.output.height = height;
    s.output.set_fixed_exposure(crate::composite::metrics::COMPARISON_EXPOSURE);
    s.validate()?;
    Ok(s)
}

/// Refuses a bench that cannot mean anything, before any rendering: a
/// reference with no more steps than the brute force it scores.
pub fn check_config(scenes: &[(String, Scene)], config: &BenchConfig) -> Result<()> {
    for (name, scene) in scenes {
        if config.methods.contains(&Method::Brute) && scene.quality.steps >= config.reference_steps {
            return Err(crate::ParamError {
                field: "--reference-steps".into(),
                value: config.reference_steps.to_string(),
                allowed: format!(
                    "more than the {} steps that brute force is scored with on scene {name} (its quality.steps)",
                    scene.quality.steps
                ),
            }
            .into());
        }
    }
    Ok(())
}

/// Benches every (name, scene) of `scenes` at `config`'s size; `log` sees
/// progress lines.
pub fn run(
    renderer: &mut Renderer,
    scenes: &[(String, Scene)],
    config: &BenchConfig,
    log: impl FnMut(&str),
) -> Result<BenchReport> {
    run_with(renderer, scenes, config, None, log)
}

/// As `run`, with each scene's converged reference (its display image at
/// config's size, reference steps and the comparison exposure) given where
/// the caller already rendered it.
pub fn run_with(
    renderer: &mut Renderer,
    scenes: &[(String, Scene)],
    config: &BenchConfig,
    references: Option<&[Vec<u8>]>,
    mut log: impl FnMut(&str),
) -> Result<BenchReport> {
    let (width, height) = (config.width, config.height);
    let pixels = (width as u64 * height as u64) as f64;
    check_config(scenes, config)?;
    let adapter = renderer.context().adapter_name();
    let mut out = Vec::new();
    for (i, (name, base)) in scenes.iter().enumerate() {
        let scene = comparison_scene(base, width, height)?;
        log(&format!("scene {name}"));
        let reference = match references {
            Some(r) => r[i].clone(),
            None => {
                let mut reference_scene = scene.clone();
                reference_scene.quality.steps = config.reference_steps;
                renderer.render(&reference_scene, Method::Brute, &RenderOptions::default())?.ldr
            }
        };

        // Quality first, one frame each (the warm-up of the timing).
        let mut quality = Vec::new();
        for &method in &config.methods {
            let frame = renderer.render(&scene, method, &RenderOptions::default())?;
            let flip = flip_of(width, height, &reference, &frame.ldr);
            log(&format!("  {:<8} FLIP {:.4}", method.name(), flip.mean));
            quality.push((flip, frame.stats.work, frame.stats.samples));
        }
        // The equal-quality search needs volsky and step counts to try; it
        // searches every method with equal steps.
        let volsky_index = config.methods.iter().position(|&m| m == Method::Volsky);
        let searched: Vec<Method> = match volsky_index {
            Some(_) if !config.equal_quality_steps.is_empty() => {
                config.methods.iter().copied().filter(|&m| m != Method::Volsky).collect()
            }
            _ => Vec::new(),
        };
        // Per searched method: the step counts tried, and the first that
        // reached volsky's FLIP.
        let mut searches: Vec<Search> = Vec::new();
        for &method in &searched {
            let target = quality[volsky_index.expect("searched needs volsky")].0.mean;
            let mut tried = Vec::new();
            let mut chosen = None;
            for &steps in config.equal_quality_steps.iter().filter(|&&n| n < config.reference_steps) {
                let mut s = scene.clone();
                s.quality.steps = steps;
                let frame = renderer.render(&s, method, &RenderOptions::default())?;
                let flip = flip_of(width, height, &reference, &frame.ldr);
                log(&format!("  {} {steps:>4} steps  FLIP {:.4}", method.name(), flip.mean));
                tried.push((steps, flip.mean));
                if flip.mean <= target {
                    chosen = Some((steps, flip, frame.stats.work));
                    break;
                }
            }
            searches.push((method, tried, chosen));
        }

        let mut configs: Vec<(Scene, Method)> = config.methods.iter().map(|&m| (scene.clone(), m)).collect();
        // Where each search's chosen configuration is timed (an index into
        // configs), or for a search that reached no count, its most steps
        // tried (the lower bound of its speed-up).
        let mut chosen_config = Vec::new();
        for (method, tried, chosen) in &searches {
            let steps = match chosen {
                Some((steps, _, _)) => Some(*steps),
                None => tried.last().map(|t| t.0),
            };
            chosen_config.push(steps.map(|steps| {
                let mut s = scene.clone();
                s.quality.steps = steps;
                configs.push((s, *method));
                configs.len() - 1
            }));
        }
        log(&format!("  timing {} configurations x {} frames, interleaved", configs.len(), config.frames));
        let timings = time_interleaved(renderer, &configs, config.frames)?;
        let result =
            |method: Method, steps: u32, flip: Flip, work: WorkCounts, samples, timing: &Timing| MethodResult {
                method: method.name(),
                steps,
                flip,
                timing: timing.clone(),
                work,
                rays_per_pixel: work.rays_marched as f64 / pixels,
                fetches_per_pixel: work.shadow_map_fetches as f64 / pixels,
                table_bytes_per_pixel: work.table_bytes() as f64 / pixels,
                samples,
            };
        let methods: Vec<MethodResult> = config
            .methods
            .iter()
            .zip(&quality)
            .zip(&timings)
            .map(|((&m, (flip, work, samples)), t)| result(m, m.steps(&scene.quality), *flip, *work, *samples, t))
            .collect();
        let equal_quality = searches
            .into_iter()
            .zip(chosen_config)
            .map(|((method, tried, chosen), at)| {
                let volsky = &methods[volsky_index.expect("searched needs volsky")];
                let lower_bound = match (&chosen, at) {
                    (None, Some(i)) => timings[i].volumetric_ms.zip(volsky.timing.volumetric_ms).map(|(b, v)| b / v),
                    _ => None,
                };
                let chosen = chosen.zip(at).map(|((steps, flip, work), i)| {
                    // Its own quality frame's counts: the timed frames repeat them.
                    result(method, steps, flip, work, None, &timings[i])
                });
                let shared = volsky.timing.volumetric_ms.map(|vol| volsky.timing.total_ms - vol);
                let ratio = |f: &dyn Fn(&MethodResult) -> Option<f64>| {
                    chosen.as_ref().and_then(|b| f(b).zip(f(volsky))).map(|(b, v)| b / v)
                };
                EqualQuality {
                    method: method.name(),
                    target_flip_mean: volsky.flip.mean,
                    tried,
                    frame_speedup: ratio(&|m| Some(m.timing.total_ms)),
                    volumetric_speedup: ratio(&|m| m.timing.volumetric_ms),
                    volumetric_speedup_lower_bound: lower_bound,
                    wall_speedup: ratio(&|m| Some(m.timing.wall_ms)),
                    fetch_ratio: ratio(&|m| Some(m.work.shadow_map_fetches as f64)),
                    volsky_shared_ms: shared,
                    frame_speedup_ceiling: chosen.as_ref().zip(shared).map(|(b, s)| b.timing.total_ms / s),
                    chosen,
                }
            })
            .collect();
        out.push(SceneBench { scene: name.clone(), methods, equal_quality });
    }
    let searched: Vec<&'static str> =
        config.methods.iter().filter(|&&m| m != Method::Volsky).map(|m| m.name()).collect();
    let equal_quality_means = searched
        .into_iter()
        .filter_map(|method| {
            let of_method: Vec<(&SceneBench, &EqualQuality)> = out
                .iter()
                .filter_map(|s| s.equal_quality.iter().find(|e| e.method == method).map(|e| (s, e)))
                .collect();
            if of_method.is_empty() {
                return None;
            }
            let reached: Vec<&EqualQuality> =
                of_method.iter().map(|(_, e)| *e).filter(|e| e.chosen.is_some()).collect();
            let mean = |f: &dyn Fn(&EqualQuality) -> Option<f64>| -> Option<f64> {
                let v: Vec<f64> = reached.iter().filter_map(|e| f(e)).collect();
                if v.len() == reached.len() {
                    geomean(&v)
                } else {
                    None
                }
            };
            Some(EqualQualityMeans {
                method,
                volumetric_speedup: mean(&|e| e.volumetric_speedup),
                frame_speedup: mean(&|e| e.frame_speedup),
                fetch_ratio: mean(&|e| e.fetch_ratio),
                scenes_without_equal_quality: of_method
                    .iter()
                    .filter(|(_, e)| e.chosen.is_none())
                    .map(|(s, _)| s.scene.clone())
                    .collect(),
            })
        })
        .collect();
    let timing = if renderer.context().timestamps { "gpu_timestamps" } else { "cpu_wall_clock" };
    Ok(BenchReport {
        version: env!("CARGO_PKG_VERSION"),
        adapter,
        timing,
        width,
        height,
        frames: config.frames,
        reference_steps: config.reference_steps,
        scenes: out,
        equal_quality_means,
    })
}

/// Parses a comma-separated list of brute-force step counts (`field` names
/// the flag in errors).
pub fn parse_steps(field: &str, s: &str) -> Result<Vec<u32>> {
    parse_counts(field, s, 4096, "step counts")
}

/// Parses a comma-separated list of counts in 1 ..= max, sorted and
/// without repeats (`what` names them in errors).
pub fn parse_counts(field: &str, s: &str, max: u32, what: &str) -> Result<Vec<u32>> {
    let mut v = s
        .split(',')
        .filter(|t| !t.trim().is_empty())
        .map(|t| {
            t.trim().parse::<u32>().ok().filter(|n| (1..=max).contains(n)).ok_or_else(|| {
                Error::Param(crate::ParamError {
                    field: field.into(),
                    value: s.into(),
                    allowed: format!("comma-separated {what} in 1 ..= {max}"),
                })
            })
        })
        .collect::<Result<Vec<u32>>>()?;
    v.sort_unstable();
    v.dedup();
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn geomean_and_steps() {
        assert!((geomean(&[2.0, 8.0]).unwrap() - 4.0).abs() < 1e-12);
        assert!(geomean(&[]).is_none());
        assert_eq!(parse_steps("--x", "64, 16,16,").unwrap(), vec![16, 64]);
        assert!(parse_steps("--x", "0").is_err());
        assert!(parse_steps("--x", "a").is_err());
        assert_eq!(median(vec![3.0, 1.0, 2.0]), 2.0);
        assert_eq!(volumetric_ms(&[("scene".into(), 5.0), ("march".into(), 2.0), ("unwarp".into(), 1.0)]), Some(3.0));
        assert_eq!(
            volumetric_ms(&[("tonemap".into(), 5.0), ("exposure".into(), 1.0), ("march".into(), 2.0)]),
            Some(2.0)
        );
    }
}

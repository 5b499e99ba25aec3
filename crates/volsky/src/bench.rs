//! `volsky bench`: quality and speed of the methods, per bench scene, on one
//! adapter. For each scene: every method's FLIP against converged brute
//! force; the equal-quality search (the paper's Fig. 12), brute-force step
//! counts cheapest first up to the first at least as good as volsky; then
//! every method and that brute force timed together, interleaved frame by
//! frame. Speed-ups are ratios measured in one run on one adapter; the work
//! counts (rays marched, shadow-map texels, tree nodes) do not depend on it.

pub mod near;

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
    /// Brute-force step counts the equal-quality search tries, cheapest
    /// first; empty skips the search.
    pub equal_quality_steps: Vec<u32>,
    pub methods: Vec<Method>,
}

/// One timed configuration: medians over the timed frames.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Timing {
    /// GPU ms per frame (timestamps), or wall clock without them.
    pub total_ms: f64,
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
    /// Brute force's step count (its quality.steps), or volsky's far_steps.
    pub steps: u32,
    pub flip: Flip,
    pub timing: Timing,
    pub work: WorkCounts,
    /// Rays marched per pixel.
    pub rays_per_pixel: f64,
    /// Shadow-map texels read per pixel.
    pub fetches_per_pixel: f64,
    /// The far level's sample counts (volsky).
    pub samples: Option<crate::far::SampleStats>,
}

/// The equal-quality comparison on one scene.
#[derive(Debug, Clone, serde::Serialize)]
pub struct EqualQuality {
    /// volsky's mean FLIP, which brute force has to reach.
    pub target_flip_mean: f64,
    /// (steps, mean FLIP) of every brute force tried.
    pub tried: Vec<(u32, f64)>,
    /// The first step count that reached the target, timed beside volsky;
    /// None if none tried did.
    pub brute: Option<MethodResult>,
    /// Brute force's frame time over volsky's.
    pub frame_speedup: Option<f64>,
    /// Brute force's volumetric passes over volsky's.
    pub volumetric_speedup: Option<f64>,
    pub wall_speedup: Option<f64>,
    /// Brute force's shadow-map texels over volsky's.
    pub fetch_ratio: Option<f64>,
    /// The passes both methods run, in volsky's frame: with free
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
    pub equal_quality: Option<EqualQuality>,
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
    /// Geometric means over the scenes where brute force reached volsky's
    /// quality (None if none did).
    pub geomean_volumetric_speedup: Option<f64>,
    pub geomean_frame_speedup: Option<f64>,
    pub geomean_fetch_ratio: Option<f64>,
    /// Scenes where no brute force tried reached volsky's quality (their
    /// speed-ups are lower bounds, and left out of the means).
    pub scenes_without_equal_quality: Vec<String>,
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
            Timing { total_ms: median(t), volumetric_ms: volumetric_ms(&passes), passes, wall_ms: median(w) }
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
    mut log: impl FnMut(&str),
) -> Result<BenchReport> {
    let (width, height) = (config.width, config.height);
    let pixels = (width as u64 * height as u64) as f64;
    check_config(scenes, config)?;
    let adapter = renderer.context().adapter_name();
    let mut out = Vec::new();
    for (name, base) in scenes {
        let scene = comparison_scene(base, width, height)?;
        log(&format!("scene {name}"));
        let mut reference_scene = scene.clone();
        reference_scene.quality.steps = config.reference_steps;
        let reference = renderer.render(&reference_scene, Method::Brute, &RenderOptions::default())?.ldr;

        // Quality first, one frame each (the warm-up of the timing).
        let mut quality = Vec::new();
        for &method in &config.methods {
            let frame = renderer.render(&scene, method, &RenderOptions::default())?;
            let flip = flip_of(width, height, &reference, &frame.ldr);
            log(&format!("  {:<8} FLIP {:.4}", method.name(), flip.mean));
            quality.push((flip, frame.stats.work, frame.stats.samples));
        }
        // The equal-quality search needs volsky and step counts to try.
        let volsky_index = config.methods.iter().position(|&m| m == Method::Volsky);
        let searched = volsky_index.filter(|_| !config.equal_quality_steps.is_empty());
        let mut tried = Vec::new();
        let mut chosen: Option<(u32, Flip, WorkCounts)> = None;
        if let Some(v) = searched {
            let target = quality[v].0.mean;
            for &steps in config.equal_quality_steps.iter().filter(|&&n| n < config.reference_steps) {
                let mut s = scene.clone();
                s.quality.steps = steps;
                let frame = renderer.render(&s, Method::Brute, &RenderOptions::default())?;
                let flip = flip_of(width, height, &reference, &frame.ldr);
                log(&format!("  brute {steps:>4} steps  FLIP {:.4}", flip.mean));
                tried.push((steps, flip.mean));
                if flip.mean <= target {
                    chosen = Some((steps, flip, frame.stats.work));
                    break;
                }
            }
        }

        let mut configs: Vec<(Scene, Method)> = config.methods.iter().map(|&m| (scene.clone(), m)).collect();
        if let Some((steps, _, _)) = &chosen {
            let mut s = scene.clone();
            s.quality.steps = *steps;
            configs.push((s, Method::Brute));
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
                samples,
            };
        let methods: Vec<MethodResult> = config
            .methods
            .iter()
            .zip(&quality)
            .zip(&timings)
            .map(|((&m, (flip, work, samples)), t)| {
                let steps = if m == Method::Brute { scene.quality.steps } else { scene.quality.far_steps };
                result(m, steps, *flip, *work, *samples, t)
            })
            .collect();
        let equal_quality = searched.map(|v| {
            let volsky = &methods[v];
            let brute = chosen
                .map(|(steps, flip, work)| result(Method::Brute, steps, flip, work, None, &timings[configs.len() - 1]));
            let shared = volsky.timing.volumetric_ms.map(|vol| volsky.timing.total_ms - vol);
            let ratio = |f: &dyn Fn(&MethodResult) -> Option<f64>| {
                brute.as_ref().and_then(|b| f(b).zip(f(volsky))).map(|(b, v)| b / v)
            };
            EqualQuality {
                target_flip_mean: volsky.flip.mean,
                tried: tried.clone(),
                frame_speedup: ratio(&|m| Some(m.timing.total_ms)),
                volumetric_speedup: ratio(&|m| m.timing.volumetric_ms),
                wall_speedup: ratio(&|m| Some(m.timing.wall_ms)),
                fetch_ratio: ratio(&|m| Some(m.work.shadow_map_fetches as f64)),
                volsky_shared_ms: shared,
                frame_speedup_ceiling: brute.as_ref().zip(shared).map(|(b, s)| b.timing.total_ms / s),
                brute,
            }
        });
        out.push(SceneBench { scene: name.clone(), methods, equal_quality });
    }
    let reached: Vec<&EqualQuality> =
        out.iter().filter_map(|s| s.equal_quality.as_ref()).filter(|e| e.brute.is_some()).collect();
    let collect = |f: &dyn Fn(&EqualQuality) -> Option<f64>| -> Option<f64> {
        let v: Vec<f64> = reached.iter().filter_map(|e| f(e)).collect();
        if v.len() == reached.len() {
            geomean(&v)
        } else {
            None
        }
    };
    let timing = if renderer.context().timestamps { "gpu_timestamps" } else { "cpu_wall_clock" };
    Ok(BenchReport {
        version: env!("CARGO_PKG_VERSION"),
        adapter,
        timing,
        width,
        height,
        frames: config.frames,
        reference_steps: config.reference_steps,
        geomean_volumetric_speedup: collect(&|e| e.volumetric_speedup),
        geomean_frame_speedup: collect(&|e| e.frame_speedup),
        geomean_fetch_ratio: collect(&|e| e.fetch_ratio),
        scenes_without_equal_quality: out
            .iter()
            .filter(|s| s.equal_quality.as_ref().is_some_and(|e| e.brute.is_none()))
            .map(|s| s.scene.clone())
            .collect(),
        scenes: out,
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

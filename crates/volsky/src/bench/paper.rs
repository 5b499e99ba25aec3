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
    /// The evaluation's goals, checked against the numbers above.
    pub goals: Vec<GoalCheck>,
}

/// At equal quality, the geometric mean over the scenes of brute force's
/// volumetric time over volsky's that the evaluation aims for. The paper
/// measured 18.4.
pub const GOAL_EQUAL_QUALITY_SPEEDUP: f64 = 25.0;
/// The most volsky's frame may cost at 3840x2160 over 1920x1080. The
/// paper measured 2.05.
pub const GOAL_COST_RATIO: f64 = 1.6;
/// The sizes of GOAL_COST_RATIO.
pub const GOAL_COST_RATIO_SIZES: ((u32, u32), (u32, u32)) = ((1920, 1080), (3840, 2160));

/// A goal's verdict: `NotDecided` where the report's numbers cannot settle
/// it (a method that never reached volsky's FLIP within the step counts
/// tried, Table 2 at other sizes than the goal's, or a method not run).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    Met,
    Missed,
    NotDecided,
}

impl Verdict {
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Met => "met",
            Verdict::Missed => "missed",
            Verdict::NotDecided => "not decided",
        }
    }
}

/// One goal, its verdict, and what was measured: where a goal is missed,
/// by how much.
#[derive(Debug, Clone, serde::Serialize)]
pub struct GoalCheck {
    pub goal: String,
    pub verdict: Verdict,
    pub measured: String,
}

/// One method's Table 2 span: its first size, its last, and the last
/// size's frame time over the first's.
pub type SizeRatio = ((u32, u32), (u32, u32), f64);

/// Checks the evaluation's three goals against a report's numbers: volsky
/// ahead of every other method at equal quality on every scene (volumetric
/// passes), brute force's geometric-mean volumetric speed-up at least
/// GOAL_EQUAL_QUALITY_SPEEDUP, and volsky's Table 2 cost ratio at most
/// GOAL_COST_RATIO from 1080p to 4K. `table2` gives volsky's (first size,
/// last size, ratio) where Table 2 ran it.
pub fn check_goals(equal_quality: &BenchReport, table2: Option<SizeRatio>) -> Vec<GoalCheck> {
    let mut goals = Vec::new();

    // Ahead of every method, on every scene.
    // `bounded`: pairs where the method did not reach volsky's FLIP and was
    // already slower at the most steps tried, so that volsky is ahead.
    let (mut behind, mut unreached, mut bounded, mut untimed, mut ahead) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), 0usize);
    for scene in &equal_quality.scenes {
        for e in &scene.equal_quality {
            match (&e.chosen, e.volumetric_speedup) {
                (Some(_), Some(x)) if x > 1.0 => ahead += 1,
                (Some(_), Some(x)) => behind.push(format!("{} on {}: {x:.2}x", e.method, scene.scene)),
                (Some(_), None) => untimed.push(format!("{} on {}", e.method, scene.scene)),
                (None, _) => {
                    let most = e.tried.last().map(|t| t.0).unwrap_or(0);
                    match e.volumetric_speedup_lower_bound {
                        // Slower than volsky already at its most steps,
                        // and still short of volsky's FLIP there.
                        Some(x) if x > 1.0 => {
                            bounded.push(format!("{} on {} (over {x:.2}x at {most} steps)", e.method, scene.scene))
                        }
                        Some(x) => unreached.push(format!(
                            "{} on {} (not within {most} steps, where it took {x:.2}x volsky's time)",
                            e.method, scene.scene
                        )),
                        None => unreached.push(format!("{} on {} (not within {most} steps)", e.method, scene.scene)),
                    }
                }
            }
        }
    }
    let verdict = if !behind.is_empty() {
        Verdict::Missed
    } else if !unreached.is_empty() || !untimed.is_empty() || ahead + bounded.len() == 0 {
        Verdict::NotDecided
    } else {
        Verdict::Met
    };
    let mut measured = format!("ahead in {} scene-method pairs", ahead + bounded.len());
    if !bounded.is_empty() {
        measured += &format!(
            "; of these, short of volsky's FLIP at the most steps tried and already slower there: {}",
            bounded.join(", ")
        );
    }
    if !behind.is_empty() {
        measured += &format!("; behind (the method's volumetric time over volsky's): {}", behind.join(", "));
    }
    if !unreached.is_empty() {
        measured += &format!("; volsky's FLIP not reached: {}", unreached.join(", "));
    }
    if !untimed.is_empty() {
        measured += &format!("; reached, without a volumetric timing (no GPU timestamps): {}", untimed.join(", "));
    }
    goals.push(GoalCheck {
        goal: "volsky ahead of every method at equal quality on every scene (volumetric passes)".into(),
        verdict,
        measured,
    });

    // Brute force's geometric mean.
    let goal = format!(
        "geometric mean at equal quality at least {GOAL_EQUAL_QUALITY_SPEEDUP}x brute force (volumetric passes)"
    );
    let brute = equal_quality.equal_quality_means.iter().find(|m| m.method == "brute");
    goals.push(match brute.and_then(|m| m.volumetric_speedup.map(|x| (m, x))) {
        Some((m, x)) => {
            let mut measured = if x >= GOAL_EQUAL_QUALITY_SPEEDUP {
                format!("{x:.2}x")
            } else {
                format!("{x:.2}x, short by a factor {:.2}", GOAL_EQUAL_QUALITY_SPEEDUP / x)
            };
            if !m.scenes_without_equal_quality.is_empty() {
                measured += &format!(
                    " (over the scenes where brute force reached volsky's FLIP; not: {})",
                    m.scenes_without_equal_quality.join(", ")
                );
            }
            let verdict = if x >= GOAL_EQUAL_QUALITY_SPEEDUP { Verdict::Met } else { Verdict::Missed };
            GoalCheck { goal, verdict, measured }
        }
        None => GoalCheck {
            goal,
            verdict: Verdict::NotDecided,
            measured: "brute force did not reach volsky's FLIP on any scene, or was not run".into(),
        },
    });

    // The cost from 1080p to 4K.
    let goal = format!("volsky's frame cost from 1920x1080 to 3840x2160 at most {GOAL_COST_RATIO}x");
    goals.push(match table2 {
        Some((first, last, ratio)) => {
            let at_goal_sizes = (first, last) == GOAL_COST_RATIO_SIZES;
            let verdict = match (at_goal_sizes, ratio <= GOAL_COST_RATIO) {
                (false, _) => Verdict::NotDecided,
                (true, true) => Verdict::Met,
                (true, false) => Verdict::Missed,
            };
            let mut measured = format!("{ratio:.2}x from {}x{} to {}x{}", first.0, first.1, last.0, last.1);
            if verdict == Verdict::Missed {
                measured += &format!(", over by a factor {:.2}", ratio / GOAL_COST_RATIO);
            }
            if !at_goal_sizes {
                measured += " (not the goal's sizes)";
            }
            GoalCheck { goal, verdict, measured }
        }
        None => GoalCheck { goal, verdict: Verdict::NotDecided, measured: "volsky not in Table 2".into() },
    });
    goals
}

/// A method's span of Table 2 (SizeRatio); None where it has no rows.
fn table2_span(table2: &[ResolutionRow], method: Method) -> Option<SizeRatio> {
    let rows: Vec<&ResolutionRow> = table2.iter().filter(|r| r.method == method.name()).collect();
    let (first, last) = (rows.first()?, rows.last()?);
    Some(((first.width, first.height), (last.width, last.height), last.frame_ms / first.frame_ms))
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
    let table2_cost_ratio =
        config.bench.methods.iter().filter_map(|m| Some((m.name(), table2_span(&table2, *m)?.2))).collect();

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
    let goals = check_goals(&equal_quality, table2_span(&table2, Method::Volsky));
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
        goals,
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
    use crate::bench::{EqualQuality, EqualQualityMeans, MethodResult, SceneBench};

    /// An equal-quality search of `method` on a scene: reached with the
    /// volumetric speed-up, or (None) not reached within 256 steps.
    fn search(method: &'static str, speedup: Option<f64>) -> EqualQuality {
        search_bounded(method, speedup, None)
    }

    fn search_bounded(method: &'static str, speedup: Option<f64>, lower_bound: Option<f64>) -> EqualQuality {
        let chosen = speedup.map(|_| MethodResult {
            method,
            steps: 128,
            flip: Flip { mean: 0.002, p99: 0.02 },
            timing: Timing {
                total_ms: 10.0,
                total_ms_range: (9.0, 11.0),
                volumetric_ms: Some(8.0),
                passes: Vec::new(),
                wall_ms: 12.0,
            },
            work: WorkCounts::default(),
            rays_per_pixel: 1.0,
            fetches_per_pixel: 1.0,
            table_bytes_per_pixel: 1.0,
            samples: None,
        });
        EqualQuality {
            method,
            target_flip_mean: 0.002,
            tried: vec![(128, 0.0019), (256, 0.0015)],
            chosen,
            frame_speedup: speedup,
            volumetric_speedup: speedup,
            volumetric_speedup_lower_bound: lower_bound,
            wall_speedup: speedup,
            fetch_ratio: speedup,
            volsky_shared_ms: None,
            frame_speedup_ceiling: None,
        }
    }

    fn report(scenes: Vec<(&str, Vec<EqualQuality>)>, brute_mean: Option<f64>) -> BenchReport {
        BenchReport {
            version: "test",
            adapter: "test".into(),
            timing: "gpu_timestamps",
            width: 1920,
            height: 1080,
            frames: 1,
            reference_steps: 512,
            scenes: scenes
                .into_iter()
                .map(|(name, eq)| SceneBench { scene: name.into(), methods: Vec::new(), equal_quality: eq })
                .collect(),
            equal_quality_means: vec![EqualQualityMeans {
                method: "brute",
                volumetric_speedup: brute_mean,
                frame_speedup: brute_mean,
                fetch_ratio: brute_mean,
                scenes_without_equal_quality: Vec::new(),
            }],
        }
    }

    const GOAL_SIZES: ((u32, u32), (u32, u32)) = GOAL_COST_RATIO_SIZES;

    #[test]
    fn goals_are_met_missed_or_left_undecided_by_the_numbers() {
        let verdicts = |g: &[GoalCheck]| g.iter().map(|g| g.verdict).collect::<Vec<_>>();
        use Verdict::*;
        // Every goal met.
        let r = report(vec![("a", vec![search("brute", Some(30.0)), search("chen2011", Some(1.5))])], Some(30.0));
        let g = check_goals(&r, Some((GOAL_SIZES.0, GOAL_SIZES.1, 1.4)));
        assert_eq!(verdicts(&g), [Met, Met, Met], "{g:?}");
        // Missed, each with by how much.
        let r = report(vec![("a", vec![search("brute", Some(9.0)), search("chen2011", Some(0.8))])], Some(9.0));
        let g = check_goals(&r, Some((GOAL_SIZES.0, GOAL_SIZES.1, 2.4)));
        assert_eq!(verdicts(&g), [Missed, Missed, Missed], "{g:?}");
        assert!(g[0].measured.contains("chen2011 on a: 0.80x"), "{}", g[0].measured);
        assert!(g[1].measured.contains("9.00x, short by a factor 2.78"), "{}", g[1].measured);
        assert!(g[2].measured.contains("2.40x") && g[2].measured.contains("factor 1.50"), "{}", g[2].measured);
        // Not decided: a method that never reached volsky's FLIP, Table 2
        // at other sizes, brute force without a mean.
        let r = report(vec![("a", vec![search("brute", Some(30.0)), search("ali2016", None)])], None);
        let g = check_goals(&r, Some(((640, 360), (1280, 720), 1.2)));
        assert_eq!(verdicts(&g), [NotDecided, NotDecided, NotDecided], "{g:?}");
        assert!(g[0].measured.contains("ali2016 on a (not within 256 steps)"), "{}", g[0].measured);
        assert!(g[2].measured.contains("not the goal's sizes"), "{}", g[2].measured);
        // Not reached but already slower at its most steps: volsky is
        // ahead; not reached and faster there: not decided.
        let r =
            report(vec![("a", vec![search("brute", Some(30.0)), search_bounded("ali2016", None, Some(1.3))])], None);
        let g = check_goals(&r, None);
        assert_eq!(g[0].verdict, Met, "{g:?}");
        assert!(g[0].measured.contains("ali2016 on a (over 1.30x at 256 steps)"), "{}", g[0].measured);
        let r = report(vec![("a", vec![search_bounded("ali2016", None, Some(0.7))])], None);
        let g = check_goals(&r, None);
        assert_eq!(g[0].verdict, NotDecided, "{g:?}");
        assert!(g[0].measured.contains("where it took 0.70x volsky's time"), "{}", g[0].measured);
        // Reached, but on an adapter without timestamps: not decided.
        let mut untimed = search("chen2011", Some(2.0));
        untimed.volumetric_speedup = None;
        let g = check_goals(&report(vec![("a", vec![untimed])], None), None);
        assert_eq!(g[0].verdict, NotDecided, "{g:?}");
        assert!(g[0].measured.contains("without a volumetric timing (no GPU timestamps): chen2011 on a"), "{g:?}");
        // One method behind outweighs one not reached.
        let r = report(vec![("a", vec![search("brute", Some(0.9))]), ("b", vec![search("brute", None)])], Some(0.9));
        assert_eq!(check_goals(&r, None)[0].verdict, Missed);
    }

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

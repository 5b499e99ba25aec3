//! The paper's baselines (issue 13) against brute force, on lavapipe: each
//! renders the same scene, shadow map and atmosphere as volsky, and differs
//! from it only in its method. Fails, never skips, when no adapter is found
//! under CI or VOLSKY_REQUIRE_GPU.

use volsky::composite::metrics::{flip_map, flip_stats, COMPARISON_EXPOSURE};
use volsky::sweep::{self, Goals, SweepConfig};
use volsky::{Method, RenderOptions, Renderer, Scene};

mod common;
use common::gpu;

fn rgb(rgba: &[u8]) -> Vec<u8> {
    rgba.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect()
}

/// The three baselines over the first 12 views of the seed-1 sweep (320 x
/// 180, against 512-step brute force, each view's reference rendered once
/// for all three).
///
/// engelhardt2010 is volsky's epipolar sampling, refinement and unwarp with
/// brute force's equal-step march at each marched sample and fallback
/// pixel, and chen2011 the same with trees over a rectified map, so both
/// should meet the far level's own goals (sweep::Goals: every view's mean
/// FLIP at most 0.008, p99 at most 0.08, median at most 0.004): their error
/// is the interpolation's, as volsky's is. Lavapipe (llvmpipe, LLVM 15.0.6)
/// measured, seed 1, 24 views: engelhardt2010 median 0.0024, worst view
/// 0.0048 (view 18), worst p99 0.055 (view 23); chen2011 0.0025, 0.0047
/// (view 8), 0.055; volsky 0.0024, 0.0047 and 0.055 on the same views.
///
/// ali2016 marches one ray per 4 x 4 pixels, so it misses what is thinner
/// than a block: shaft edges, ridges, and seen from orbit the planet's
/// limb, where its error is largest. Measured, 24 views: median 0.0100,
/// worst view 0.0341 (view 15, from orbit), worst p99 0.696 (view 23, from
/// orbit). The first 12 views, with no orbit among them: median 0.0096,
/// worst view 0.0139 (view 8), worst p99 0.231 (view 2). Its bounds, 1.5
/// times those 12 views' figures, hold the method to what it measured;
/// they are not the far level's goals, which it misses by design.
#[test]
fn the_baselines_over_random_views() {
    let Some(ctx) = gpu() else { return };
    let mut renderer = Renderer::new(&ctx);
    let base = Scene::default_scene();
    let config = SweepConfig { views: 12, seed: 1, ..SweepConfig::default() };
    let views = sweep::views(&base, &config).unwrap();
    let methods = [Method::Engelhardt2010, Method::Chen2011, Method::Ali2016];
    let results = sweep::run_methods(&mut renderer, &base, &config, &views, &methods, |i, r| {
        eprintln!("view {:>2}: {} {:.4} / {:.4}", r.view.index, methods[i].name(), r.tested.mean, r.tested.p99)
    })
    .unwrap();
    let ali_goals = Goals { max_view_mean: 0.021, max_view_p99: 0.35, max_median: 0.0144 };
    for (method, r) in methods.iter().zip(&results) {
        assert_eq!(r.len(), 12);
        let goals = if *method == Method::Ali2016 { ali_goals } else { Goals::default() };
        let failures = sweep::failures(r, &goals);
        assert!(failures.is_empty(), "{}: {failures:#?}", method.name());
    }
}

/// The two epipolar methods mark the same samples (refinement on depth is
/// the same code; refinement on in-scattering may mark a few more or fewer,
/// as the marched values differ). engelhardt2010 reads no tree, and reads
/// the shadow map at most 4 texels (one PCF) per step of each marched ray
/// and at least once per step inside the map, where volsky's trees decide
/// most steps without a fetch.
#[test]
fn engelhardt2010_marches_volskys_samples_with_a_test_per_step() {
    let Some(ctx) = gpu() else { return };
    let mut renderer = Renderer::new(&ctx);
    let mut scene = Scene::default_scene();
    scene.output.width = 320;
    scene.output.height = 180;
    scene.output.set_fixed_exposure(COMPARISON_EXPOSURE);
    let options = RenderOptions::default();
    let volsky = renderer.render(&scene, Method::Volsky, &options).unwrap();
    let engelhardt = renderer.render(&scene, Method::Engelhardt2010, &options).unwrap();
    let (v, e) = (volsky.stats.work, engelhardt.stats.work);
    eprintln!("volsky {v:?}\nengelhardt2010 {e:?}");
    assert_eq!(e.tree_nodes_visited, 0);
    let marched = |w: volsky::WorkCounts| w.rays_marched as f64;
    assert!(
        (marched(e) - marched(v)).abs() <= 0.02 * marched(v),
        "rays marched: {} vs {}",
        e.rays_marched,
        v.rays_marched
    );
    let steps = scene.quality.steps as u64;
    assert!(e.shadow_map_fetches <= 4 * steps * e.rays_marched, "{e:?}");
    assert!(e.shadow_map_fetches > 2 * v.shadow_map_fetches, "per-step tests read more than the trees: {e:?} {v:?}");
    // And its picture is volsky's to within their interpolation's error.
    let (mean, _) = flip_stats(&flip_map(320, 180, &rgb(&volsky.ldr), &rgb(&engelhardt.ldr)));
    eprintln!("FLIP engelhardt2010 against volsky: {mean:.4}");
    assert!(mean < 0.008, "mean FLIP {mean} between the two epipolar methods");
}

/// The default scene at 320x180 and the comparison exposure.
fn small_default() -> Scene {
    let mut scene = Scene::default_scene();
    scene.output.width = 320;
    scene.output.height = 180;
    scene.output.set_fixed_exposure(COMPARISON_EXPOSURE);
    scene
}

/// chen2011's trees are exact against its own rectified map: at every
/// step of every marked sample, the tree's lit fraction equals the test of
/// the step against the rectified depth at every leaf it crosses (Far::
/// check_tree with FAR_RECTIFIED), and no step fetches the shadow map (the
/// leaves hold the rectified depths themselves).
#[test]
fn chen2011_rectified_verdicts_equal_the_per_step_test() {
    let Some(ctx) = gpu() else { return };
    let mut renderer = Renderer::new(&ctx);
    let mut views = vec![small_default()];
    let config = SweepConfig { views: 3, seed: 5, ..SweepConfig::default() };
    for v in sweep::views(&views[0], &config).unwrap() {
        views.push(v.apply(&views[0]));
    }
    for scene in &views {
        let frame = renderer.render(scene, Method::Chen2011, &RenderOptions::default()).unwrap();
        let check = renderer.check_far_tree().unwrap();
        eprintln!("{check:?} {:?}", frame.stats.work);
        assert!(check.checked > 1000, "{check:?}");
        assert_eq!(check.mismatched, 0, "{check:?}");
        assert_eq!(check.decided_by_tree, check.checked, "{check:?}");
    }
}

/// The pixels of a frame on a depth edge: the 3x3 neighbourhood mixes sky
/// and terrain, or its terrain distances span more than a factor of 1.3
/// (CPU ray casts into the frame's terrain).
fn depth_edges(renderer: &Renderer, frame: &volsky::Frame) -> Vec<bool> {
    let hf = renderer.heightfield().unwrap();
    let setup = &frame.setup;
    let (w, h) = (frame.width as usize, frame.height as usize);
    let distance: Vec<f64> = (0..w * h)
        .map(|i| {
            let pixel = glam::DVec2::new((i % w) as f64 + 0.5, (i / w) as f64 + 0.5);
            let dir = setup.camera_ray_direction(pixel);
            hf.intersect_ray(setup.camera_position, dir, volsky::world::CAMERA_NEAR_M, f64::INFINITY).unwrap_or(-1.0)
        })
        .collect();
    (0..w * h)
        .map(|i| {
            let (x, y) = ((i % w) as i64, (i / w) as i64);
            let mut lo = f64::INFINITY;
            let mut hi = 0.0f64;
            let mut sky = false;
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let (u, v) = ((x + dx).clamp(0, w as i64 - 1), (y + dy).clamp(0, h as i64 - 1));
                    let d = distance[v as usize * w + u as usize];
                    if d < 0.0 {
                        sky = true;
                    } else {
                        lo = lo.min(d);
                        hi = hi.max(d);
                    }
                }
            }
            (sky && hi > 0.0) || hi > 1.3 * lo
        })
        .collect()
}

/// ali2016's joint bilateral upsampling against a full-resolution march of
/// the same method (quality.subsample 1: every pixel marches its own ray
/// with the same soft shadows, and the upsampling takes each pixel's own
/// texel), over the pixels on depth edges, where an upsampling that ignored
/// depth would blend the sky or a far slope into a ridge's silhouette.
#[test]
fn ali2016_upsampling_holds_depth_edges() {
    let Some(ctx) = gpu() else { return };
    let mut renderer = Renderer::new(&ctx);
    let scene = small_default();
    let options = RenderOptions::default();
    let mut full = scene.clone();
    full.quality.subsample = 1;
    let reference = renderer.render(&full, Method::Ali2016, &options).unwrap();
    assert_eq!(reference.stats.work.rays_marched, 320 * 180);
    let low = renderer.render(&scene, Method::Ali2016, &options).unwrap();
    assert_eq!(low.stats.work.rays_marched, 80 * 45);
    let edges = depth_edges(&renderer, &low);
    let map = flip_map(320, 180, &rgb(&reference.ldr), &rgb(&low.ldr));
    let on_edges: Vec<f32> = map.iter().zip(&edges).filter(|(_, &e)| e).map(|(&f, _)| f).collect();
    let (edge_mean, edge_p99) = flip_stats(&on_edges);
    let (mean, _) = flip_stats(&map);
    eprintln!("{} edge pixels: FLIP mean {edge_mean:.4} p99 {edge_p99:.4}; whole image {mean:.4}", on_edges.len());
    assert!(on_edges.len() > 500, "the default view has ridges against the sky: {}", on_edges.len());
    // Lavapipe (llvmpipe, LLVM 15.0.6) measured 0.0510 on 1355 edge pixels
    // (whole image 0.0120); the same upsampling without its depth weight
    // (plain bilinear) measured 0.1660. The bound sits between them: the
    // blocks of 4 x 4 pixels still miss ridges thinner than a block.
    assert!(edge_mean < 0.08, "edge FLIP mean {edge_mean}");
}

/// An embedded fog scene at 160x90 with 64 steps and the comparison
/// exposure, for the baselines' fog tests.
fn fog_comparison_scene(name: &str) -> Scene {
    let mut scene = Scene::named_or_file(name).unwrap();
    scene.output.width = 160;
    scene.output.height = 90;
    scene.quality.steps = 64;
    scene.output.set_fixed_exposure(COMPARISON_EXPOSURE);
    scene
}

/// ali2016 renders a scene's fog and lights as brute force does, at low
/// resolution (brute force's media march per 4 x 4 block, in chunks, its
/// transmittance upsampled with the in-scattering). On fog-valley at
/// 160x90 with 64 steps, against brute force with the same steps, lavapipe
/// (llvmpipe, LLVM 15.0.6) measured mean FLIP 0.0501: at this size a block
/// is 1/40 of the image across, and the valleys' fog edges and the shafts
/// are thinner than that. The bound is 1.5 times that.
#[test]
fn ali2016_renders_the_fog() {
    let Some(ctx) = gpu() else { return };
    let mut renderer = Renderer::new(&ctx);
    let scene = fog_comparison_scene("fog-valley");
    let options = RenderOptions::default();
    let brute = renderer.render(&scene, Method::Brute, &options).unwrap();
    let ali = renderer.render(&scene, Method::Ali2016, &options).unwrap();
    assert_eq!(ali.stats.work.rays_marched, 40 * 23);
    let (mean, p99) = flip_stats(&flip_map(160, 90, &rgb(&brute.ldr), &rgb(&ali.ldr)));
    eprintln!("fog-valley: ali2016 against brute force, FLIP mean {mean:.4} p99 {p99:.4}");
    assert!(mean < 0.075, "mean FLIP {mean}");
}

/// The epipolar baselines on fog and lights: volsky's near level up to the
/// split, their own far level behind it (engelhardt2010's test per step,
/// chen2011's rectified trees, both with equal steps), so that on these
/// scenes they differ from volsky in the far level alone. Against brute
/// force with the same steps each stays near volsky's own FLIP: measured
/// at 160x90 on lavapipe (llvmpipe, LLVM 15.0.6), fog-valley
/// engelhardt2010 0.0728 and chen2011 0.0745 against volsky's 0.0726
/// (the valleys' fog edges at this size, shared by all three), airport-dusk
/// 0.0023 and 0.0023 against 0.0014. The bound, 1.25 times volsky's plus
/// 0.002, holds both with room for lavapipe's run-to-run change.
#[test]
fn the_epipolar_baselines_render_fog_and_lights_with_the_near_level() {
    let Some(ctx) = gpu() else { return };
    let mut renderer = Renderer::new(&ctx);
    for name in ["fog-valley", "airport-dusk"] {
        let scene = fog_comparison_scene(name);
        let options = RenderOptions::default();
        let brute = renderer.render(&scene, Method::Brute, &options).unwrap();
        let flip = |m: Method, renderer: &mut Renderer| {
            let f = renderer.render(&scene, m, &options).unwrap();
            assert!(f.stats.near.is_some(), "{name} {m:?}: no near level");
            flip_stats(&flip_map(160, 90, &rgb(&brute.ldr), &rgb(&f.ldr)))
        };
        let (volsky, _) = flip(Method::Volsky, &mut renderer);
        for m in [Method::Engelhardt2010, Method::Chen2011] {
            let (mean, p99) = flip(m, &mut renderer);
            eprintln!("{name}: {m:?} FLIP mean {mean:.4} p99 {p99:.4}, volsky {volsky:.4}");
            assert!(mean <= 1.25 * volsky + 0.002, "{name} {m:?}: mean FLIP {mean} against volsky's {volsky}");
        }
    }
}

//! The two-level pipeline (near level + far level, Algorithm 1) against
//! converged brute force with the same fog and lights, the split's seam,
//! and the light lists against their CPU twin. Bounds were set on lavapipe
//! (llvmpipe, LLVM 15.0.6); each says what it measured. Fails, never
//! skips, when no adapter is found under CI or VOLSKY_REQUIRE_GPU.

use glam::{DVec3, UVec2, UVec3};
use volsky::composite::metrics::{flip_map, flip_stats, COMPARISON_EXPOSURE};
use volsky::near::froxel::{get_cluster_bounds, light_halo_radius, sphere_box_gap, sphere_touches_column};
use volsky::params::media::{Fog, FogCluster, FogVolume, Light, LightKind, VolumeShape};
use volsky::reference::media::LocalLight;
use volsky::rng::SplitMix64;
use volsky::{Frame, Method, RenderOptions, Renderer, Scene};

mod common;
use common::{gpu, sun_2005_airlight};

fn rgb(v: &[u8]) -> Vec<u8> {
    v.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect()
}

fn flip(a: &Frame, b: &Frame) -> (f64, f64) {
    let (mean, p99) = flip_stats(&flip_map(a.width, a.height, &rgb(&a.ldr), &rgb(&b.ldr)));
    (mean, p99)
}

/// The default terrain at 160 x 90, a fixed exposure and a small shadow map.
fn base(camera_agl: f64, pitch_deg: f64) -> Scene {
    let mut s = Scene::default_scene();
    s.output.set_fixed_exposure(COMPARISON_EXPOSURE);
    s.output.width = 160;
    s.output.height = 90;
    s.quality.shadow_map_size = 1024;
    s.terrain.resolution = 256;
    s.camera.position_m = [0.0, -17_000.0, 0.0];
    s.camera.agl_m = Some(camera_agl);
    s.camera.pitch_deg = pitch_deg;
    s
}

/// Ground fog that the camera sits in, a warm point light and a spot:
/// looking along the horizon, so the far level carries the height fog past
/// the split (1.5 km) for tens of kilometres.
fn ground_fog() -> Scene {
    let mut s = base(30.0, 2.0);
    s.sun.elevation_deg = 10.0;
    s.sun.azimuth_deg = 30.0;
    s.fog = Fog { density_per_m: 0.003, base_height_m: 300.0, scale_height_m: 50.0, ..Default::default() };
    s.lights = vec![
        Light {
            position_m: [60.0, -16_700.0, 150.0],
            intensity_cd: Some(2.0e5),
            color: Some([1.0, 0.7, 0.4]),
            range_m: 600.0,
            ..Default::default()
        },
        Light {
            kind: LightKind::Spot,
            position_m: [-80.0, -16_800.0, 180.0],
            direction: [0.2, 0.4, -1.0],
            intensity_cd: Some(1.0e6),
            range_m: 500.0,
            inner_cone_deg: 10.0,
            outer_cone_deg: 20.0,
            ..Default::default()
        },
    ];
    s
}

/// Looking down into a noisy cluster, an ellipsoid and a light, so that
/// every ray meets the ground within a few kilometres and 256 brute-force
/// steps converge.
fn clusters_below() -> Scene {
    let mut s = base(250.0, -35.0);
    s.sun.elevation_deg = 9.0;
    s.sun.azimuth_deg = 40.0;
    s.fog = Fog {
        density_per_m: 0.0008,
        base_height_m: 250.0,
        scale_height_m: 100.0,
        noise_octaves: 2,
        noise_scale_m: 250.0,
        clusters: vec![FogCluster {
            center_m: [100.0, -16_700.0, 200.0],
            offset_std_m: [150.0, 150.0, 30.0],
            spheroids: 8,
            radius_m: 120.0,
            density_per_m: 0.006,
            noise: 0.6,
            ..Default::default()
        }],
        volumes: vec![FogVolume {
            shape: VolumeShape::Ellipsoid,
            center_m: [-200.0, -16_600.0, 220.0],
            half_extent_m: [200.0, 200.0, 80.0],
            density_per_m: 0.004,
            edge_falloff_m: 50.0,
            ..Default::default()
        }],
        ..Default::default()
    };
    s.lights = vec![Light {
        position_m: [0.0, -16_750.0, 260.0],
        intensity_cd: Some(3.0e5),
        color: Some([1.0, 0.7, 0.4]),
        range_m: 700.0,
        ..Default::default()
    }];
    s
}

fn render(r: &mut Renderer, scene: &Scene, method: Method) -> Frame {
    r.render(scene, method, &RenderOptions::default()).unwrap()
}

/// Set to write the stored references (stored_reference) instead of
/// reading them: `VOLSKY_WRITE_REFERENCES=1 scripts/test --test near`.
const WRITE_REFERENCES: &str = "VOLSKY_WRITE_REFERENCES";

/// The mean over an image (RGB sRGB bytes) of each channel, linear.
fn mean_linear_rgb(rgb: &[u8]) -> [f64; 3] {
    let mut sum = [0.0; 3];
    for p in rgb.chunks_exact(3) {
        for c in 0..3 {
            sum[c] += volsky::composite::image_io::srgb_to_linear(p[c] as f32 / 255.0) as f64;
        }
    }
    sum.map(|v| v * 3.0 / rgb.len() as f64)
}

/// Volsky's mean and p99 FLIP at 320 x 180 against the stored reference
/// at `path` (stored_reference) for `scene` at 160 x 90, whose brute force
/// with `steps` there is `truth`.
fn score_at_320x180(
    r: &mut Renderer,
    path: &str,
    scene: &Scene,
    steps: u32,
    truth: &Frame,
    staleness: f64,
) -> (f64, f64) {
    let mut scene = scene.clone();
    scene.output.width = 320;
    scene.output.height = 180;
    let stored = stored_reference(r, path, &scene, steps, truth, staleness);
    let volsky = render(r, &scene, Method::Volsky);
    assert!(volsky.hdr.iter().all(|v| v.is_finite()), "{path}: NaN or Inf");
    flip_stats(&flip_map(320, 180, &stored, &rgb(&volsky.ldr)))
}

/// How far a stored reference's mean of each channel (mean_linear_rgb)
/// may stray from a fresh brute-force render's at half its size. units: 1
const STALE_MEAN_DRIFT: f64 = 0.02;

/// sRGB bytes, RGB, of an image w x h averaged over 2 x 2 blocks.
fn downsample_2x(rgb: &[u8], w: usize, h: usize) -> Vec<u8> {
    let mut out = Vec::with_capacity(rgb.len() / 4);
    for y in 0..h / 2 {
        for x in 0..w / 2 {
            for c in 0..3 {
                let at = |dx: usize, dy: usize| rgb[((2 * y + dy) * w + 2 * x + dx) * 3 + c] as u32;
                out.push(((at(0, 0) + at(1, 0) + at(0, 1) + at(1, 1) + 2) / 4) as u8);
            }
        }
    }
    out
}

/// Converged brute force of `scene` (a fixed exposure, an even size) with
/// `steps`, stored as a PNG at `path` (relative to the workspace), as RGB
/// sRGB bytes: brute force at 320 x 180 takes minutes on lavapipe where
/// the lights are many, so CI reads it. Kept honest by `fresh`, a brute
/// force render of the same scene at half the size (the caller's
/// reference at 160 x 90), which the stored image, averaged over 2 x 2
/// pixels, must match within mean FLIP `staleness` (the measured gap
/// between the two sizes, less than any change of the media or lights
/// would make). With WRITE_REFERENCES set it renders and writes the PNG.
fn stored_reference(r: &mut Renderer, path: &str, scene: &Scene, steps: u32, fresh: &Frame, staleness: f64) -> Vec<u8> {
    let (w, h) = (scene.output.width as usize, scene.output.height as usize);
    assert!(scene.output.exposure.is_some() || scene.output.exposure_ev100.is_some(), "{path}: a fixed exposure");
    let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").join(path);
    if std::env::var_os(WRITE_REFERENCES).is_some() {
        let mut reference = scene.clone();
        reference.quality.steps = steps;
        let frame = render(r, &reference, Method::Brute);
        volsky::composite::image_io::write_png(&file, frame.width, frame.height, &frame.ldr).unwrap();
        eprintln!("wrote {}", file.display());
    }
    let image = volsky::composite::image_io::load_image(&file)
        .unwrap_or_else(|e| panic!("{path}: {e} (write it with {WRITE_REFERENCES}=1)"));
    assert_eq!((image.width as usize, image.height as usize), (w, h), "{path}: size");
    let stored: Vec<u8> = image.values.iter().flat_map(|p| p.map(|v| (v * 255.0).round() as u8)).collect();
    assert_eq!((fresh.width as usize * 2, fresh.height as usize * 2), (w, h), "{path}: the fresh render's size");
    let (gap, _) = flip_stats(&flip_map(fresh.width, fresh.height, &rgb(&fresh.ldr), &downsample_2x(&stored, w, h)));
    let (a, b) = (mean_linear_rgb(&rgb(&fresh.ldr)), mean_linear_rgb(&stored));
    let drift = (0..3).map(|c| (b[c] / a[c] - 1.0).abs()).fold(0.0, f64::max);
    eprintln!(
        "{path}: stored reference against fresh brute force at half size: mean FLIP {gap:.4}, \
         mean radiance per channel {:.4} / {:.4} / {:.4} times the fresh one's",
        b[0] / a[0],
        b[1] / a[1],
        b[2] / a[2]
    );
    assert!(
        drift <= STALE_MEAN_DRIFT,
        "{path}: the stored reference's mean radiance differs from brute force now by {drift} (at most \
         {STALE_MEAN_DRIFT}); rewrite it with {WRITE_REFERENCES}=1 if brute force changed on purpose"
    );
    assert!(
        gap <= staleness,
        "{path}: the stored reference differs from brute force now by mean FLIP {gap} (at most {staleness}); \
         rewrite it with {WRITE_REFERENCES}=1 if brute force changed on purpose"
    );
    stored
}

#[test]
fn two_levels_match_converged_brute_force_on_fog_and_lights() {
    let Some(ctx) = gpu() else { return };
    let mut r = Renderer::new(&ctx);
    // (name, scene, reference steps, bound on volsky's mean FLIP). Measured
    // on lavapipe: ground fog 0.0354 (brute force at 64 steps, measured
    // when this test still rendered it, 0.227: its equal steps over tens
    // of kilometres skip the fog near the camera); clusters below 0.0336
    // (brute force at 64 steps 0.0014: its rays are short there). The near level's froxels are 12 pixels wide at 160x90
    // (13 x 8 of them) and its depth slices tens of metres at the split, so
    // the fog's edges, the spot's cone and the ground's fogged shading
    // blur: the near level's resolution. Bounds 1.5 times the measurements.
    for (name, scene, steps, bound, bound_320, staleness) in [
        ("ground fog", ground_fog(), 1024, 0.054, 0.034, 0.02),
        ("clusters below", clusters_below(), 256, 0.051, 0.027, 0.02),
    ] {
        let mut reference = scene.clone();
        reference.quality.steps = steps;
        let truth = render(&mut r, &reference, Method::Brute);
        let volsky = render(&mut r, &scene, Method::Volsky);
        let near = volsky.stats.near.expect("a scene with fog has a near level");
        assert_eq!(near.froxels, [13, 8, 64], "{name}: froxels at 160x90");
        let (mean, p99) = flip(&truth, &volsky);
        eprintln!("{name}: volsky mean FLIP {mean:.4} (p99 {p99:.3})");
        assert!(mean <= bound, "{name}: volsky mean FLIP {mean} against {steps}-step brute force (bound {bound})");
        let path = format!("crates/volsky/tests/references/{}.png", name.replace(' ', "_"));
        let (mean_320, p99_320) = score_at_320x180(&mut r, &path, &scene, steps, &truth, staleness);
        eprintln!("{name} 320x180: volsky mean FLIP {mean_320:.4} (p99 {p99_320:.3})");
        assert!(mean_320 <= bound_320, "{name}: volsky mean FLIP {mean_320} at 320x180 (bound {bound_320})");
        assert!(volsky.hdr.iter().all(|v| v.is_finite()), "{name}: NaN or Inf");
        // The fog is there: the same view without it differs.
        let mut clear = scene.clone();
        clear.fog = Fog::default();
        clear.lights.clear();
        let (without, _) = flip(&render(&mut r, &clear, Method::Volsky), &volsky);
        assert!(without > 0.05, "{name}: fog changes the image by mean FLIP {without} only");
    }
}

/// Mean luminance of each row of an image (sRGB values, enough for a step).
fn row_profile(f: &Frame) -> Vec<f64> {
    (0..f.height as usize)
        .map(|y| {
            let row = &f.ldr[y * f.width as usize * 4..(y + 1) * f.width as usize * 4];
            row.chunks_exact(4).map(|p| 0.2126 * p[0] as f64 + 0.7152 * p[1] as f64 + 0.0722 * p[2] as f64).sum::<f64>()
                / f.width as f64
        })
        .collect()
}

#[test]
fn moving_the_split_leaves_no_seam() {
    let Some(ctx) = gpu() else { return };
    let mut r = Renderer::new(&ctx);
    // Looking down the ground fog: the ground's distance grows up the image
    // through both splits, so a seam would be a step across rows.
    let mut scene = ground_fog();
    scene.camera.pitch_deg = -12.0;
    scene.lights.clear();
    let mut frames = Vec::new();
    for split in [300.0, 1500.0] {
        let mut s = scene.clone();
        s.quality.split_m = split;
        frames.push(render(&mut r, &s, Method::Volsky));
    }
    let (mean, p99) = flip(&frames[0], &frames[1]);
    eprintln!("split 300 m against 1500 m: mean FLIP {mean:.4}, p99 {p99:.3}");
    // Measured 0.0227 on lavapipe (0.0253 before the pixels took the height
    // fog's optical depth along their own rays): the two levels sample the fog
    // differently (froxels 12 pixels wide against the far level's samples
    // and growing steps), so moving the split moves which one renders the
    // fog from 300 m to 1.5 km (against 1024-step brute force at 320x180,
    // before that change, the split at 1.5 km scored 0.022 and at 300 m
    // 0.015). (Before the far
    // level's samples took the fog's transmittance into their carry, this
    // was 0.0995.) Bound 1.5 times the measurement; the seam itself is the
    // profile check below.
    assert!(mean <= 0.034, "split 300 m against 1500 m: mean FLIP {mean}");
    // The ground's rows, below the horizon (row 27 of 90 at this pitch);
    // the splits fall near rows 66 (300 m) and 35 (1.5 km).
    for (split, f) in [(300, &frames[0]), (1500, &frames[1])] {
        let p = row_profile(f);
        assert!(seams(&p[30..]).is_empty(), "split {split} m: steps at rows {:?} (from 30)", seams(&p[30..]));
    }
    // The check finds a step of 6 grey levels added to a smooth profile.
    let smooth: Vec<f64> = (0..60).map(|i| 100.0 + 0.5 * i as f64).collect();
    let stepped: Vec<f64> = smooth.iter().enumerate().map(|(i, v)| v + if i >= 30 { 6.0 } else { 0.0 }).collect();
    assert!(seams(&smooth).is_empty() && seams(&stepped) == vec![29], "{:?}", seams(&stepped));
}

/// Rows of a luminance profile whose step to the next row is more than
/// twice the larger of the steps beside it (plus one grey level for
/// rounding): a seam, where the profile's own gradient changes slowly.
fn seams(profile: &[f64]) -> Vec<usize> {
    let jumps: Vec<f64> = profile.windows(2).map(|w| (w[1] - w[0]).abs()).collect();
    (1..jumps.len() - 1).filter(|&i| jumps[i] > 2.0 * jumps[i - 1].max(jumps[i + 1]) + 1.0).collect()
}

#[test]
fn light_lists_hold_exactly_the_lights_that_reach_each_cluster() {
    let Some(ctx) = gpu() else { return };
    let mut r = Renderer::new(&ctx);
    let mut scene = base(100.0, -5.0);
    scene.output.width = 320;
    scene.output.height = 180;
    scene.fog.density_per_m = 2.0e-4;
    let mut rng = SplitMix64(11);
    scene.lights = (0..256)
        .map(|_| Light {
            position_m: [
                rng.uniform(-1500.0, 1500.0),
                -17_000.0 + rng.uniform(-300.0, 2000.0),
                rng.uniform(0.0, 400.0),
            ],
            radiant_intensity: Some([1.0; 3]),
            range_m: rng.uniform(20.0, 400.0),
            ..Default::default()
        })
        .collect();
    let frame = render(&mut r, &scene, Method::Volsky);
    let (near, lists) = r.read_near_light_lists().unwrap().expect("a near level");
    assert_eq!(lists.len() as u32, near.cluster_count());
    let lights: Vec<LocalLight> = scene
        .lights
        .iter()
        .map(|l| {
            let l = LocalLight::from_params(l);
            LocalLight { position: l.position - frame.setup.camera_position, ..l }
        })
        .collect();
    let (mut listed, mut borderline) = (0usize, 0usize);
    for (index, list) in lists.iter().enumerate() {
        let n = near.clusters;
        let i = index as u32;
        let c = UVec3::new(i % n.x, (i / n.x) % n.y, i / (n.x * n.y));
        let b = get_cluster_bounds(&near, &frame.setup, c);
        for (k, l) in lights.iter().enumerate() {
            let gap = sphere_box_gap(l.position, l.range, &b);
            let on_gpu = list.contains(&(k as u32));
            // f32 on the GPU against f64 here: a light within a centimetre
            // (and 1e-5 of its range) of the box's surface may go either way.
            if gap.abs() < 0.01 + 1e-5 * l.range {
                borderline += 1;
                continue;
            }
            assert_eq!(on_gpu, gap < 0.0, "cluster {c}, light {k}: gap {gap} m, listed {on_gpu}");
            listed += on_gpu as usize;
        }
    }
    eprintln!("{listed} (cluster, light) pairs listed, {borderline} on a box's surface");
    assert!(listed > 256, "the lights reach few clusters: {listed}");
    // The halo lists: per screen tile, the lights whose halo (the sphere of
    // light_halo_radius, within the range) reaches its column of froxels.
    let halos = r.read_near_halo_lists().unwrap().expect("a near level");
    assert_eq!(halos.len() as u32, near.tile_count());
    let (mut halo_listed, mut halo_borderline) = (0usize, 0usize);
    for (index, list) in halos.iter().enumerate() {
        let t = UVec2::new(index as u32 % near.clusters.x, index as u32 / near.clusters.x);
        for (k, l) in lights.iter().enumerate() {
            let radius = light_halo_radius(&near, l.position).min(l.range);
            let on_gpu = list.contains(&(k as u32));
            let e = 0.01 + 1e-5 * radius;
            let (outer, inner) = (
                sphere_touches_column(&near, &frame.setup, t, l.position, radius + e),
                sphere_touches_column(&near, &frame.setup, t, l.position, radius - e),
            );
            if outer != inner {
                halo_borderline += 1;
                continue;
            }
            assert_eq!(on_gpu, inner, "tile {t}, light {k}: halo radius {radius} m, listed {on_gpu}");
            halo_listed += on_gpu as usize;
        }
    }
    eprintln!("{halo_listed} (tile, light) halo pairs listed, {halo_borderline} on a column's surface");
    assert!(halo_listed > 64, "the halos reach few tiles: {halo_listed}");
    let stats = frame.stats.near.unwrap();
    assert_eq!(stats.lights, 256);
    assert!(stats.lights_per_cluster_max as usize <= 256 && stats.lights_per_cluster_mean > 0.0);
}

/// Seeded random views with random fog and lights: height fog, on every
/// other view a noisy box, and up to three lights, looking down at the ground within
/// a few kilometres (so that 384 brute-force steps converge).
fn random_fog_views(n: u32, seed: u64) -> Vec<Scene> {
    let mut rng = SplitMix64(seed);
    (0..n)
        .map(|_| {
            let mut s = base(rng.uniform(30.0, 400.0), rng.uniform(-45.0, -30.0));
            s.camera.position_m = [rng.uniform(-8000.0, 8000.0), rng.uniform(-16_000.0, -6000.0), 0.0];
            s.camera.yaw_deg = rng.uniform(0.0, 360.0);
            s.sun.elevation_deg = rng.uniform(4.0, 50.0);
            s.sun.azimuth_deg = rng.uniform(0.0, 360.0);
            s.fog.density_per_m = rng.uniform(2.0e-4, 2.0e-3);
            s.fog.scale_height_m = rng.uniform(40.0, 300.0);
            s.fog.noise_octaves = 2;
            s
        })
        .collect()
}

/// The random fog views' stored references against brute force at 160 x 90
/// (stored_reference): mean FLIP at most this.
const RANDOM_VIEW_STALENESS: f64 = 0.02;

#[test]
fn two_levels_stay_close_to_brute_force_over_random_fog_views() {
    let Some(ctx) = gpu() else { return };
    let mut r = Renderer::new(&ctx);
    let mut rng = SplitMix64(5);
    let mut worst: f64 = 0.0;
    let mut means = Vec::new();
    let (mut worst_320, mut means_320): (f64, Vec<f64>) = (0.0, Vec::new());
    for (i, mut scene) in random_fog_views(8, 3).into_iter().enumerate() {
        // The fog's base and media near where the camera looks, from its
        // ground position.
        let hf = volsky::world::Heightfield::generate(&scene.terrain, scene.atmosphere.bottom_radius_m);
        let [x, y, _] = scene.camera.position_m;
        let ground = volsky::world::ground_z(&hf, scene.atmosphere.bottom_radius_m, x, y);
        scene.fog.base_height_m = ground + rng.uniform(0.0, 150.0);
        let yaw = scene.camera.yaw_deg.to_radians();
        let ahead = DVec3::new(x + 400.0 * yaw.sin(), y + 400.0 * yaw.cos(), ground);
        if i % 2 == 0 {
            scene.fog.volumes.push(FogVolume {
                center_m: [ahead.x, ahead.y, ground + 60.0],
                half_extent_m: [200.0, 150.0, 60.0],
                density_per_m: rng.uniform(0.002, 0.006),
                edge_falloff_m: 30.0,
                noise: 0.5,
                ..Default::default()
            });
        }
        for k in 0..(i % 4) {
            scene.lights.push(Light {
                position_m: [ahead.x + 80.0 * k as f64, ahead.y - 50.0 * k as f64, ground + 20.0],
                intensity_cd: Some(rng.uniform(1.0e4, 3.0e5)),
                range_m: 500.0,
                ..Default::default()
            });
        }
        let mut reference = scene.clone();
        reference.quality.steps = 384;
        let truth = render(&mut r, &reference, Method::Brute);
        let volsky = render(&mut r, &scene, Method::Volsky);
        let (mean, p99) = flip(&truth, &volsky);
        let path = format!("crates/volsky/tests/references/random_fog_view_{i}.png");
        let (mean_320, p99_320) = score_at_320x180(&mut r, &path, &scene, 384, &truth, RANDOM_VIEW_STALENESS);
        eprintln!("view {i}: volsky mean FLIP {mean:.4}, p99 {p99:.3}; at 320x180 {mean_320:.4}, p99 {p99_320:.3}");
        worst = worst.max(mean);
        means.push(mean);
        worst_320 = worst_320.max(mean_320);
        means_320.push(mean_320);
    }
    means.sort_by(f64::total_cmp);
    let median = means[means.len() / 2];
    means_320.sort_by(f64::total_cmp);
    let median_320 = means_320[means_320.len() / 2];
    eprintln!("median {median:.4}, worst {worst:.4}; at 320x180 median {median_320:.4}, worst {worst_320:.4}");
    // Measured on lavapipe (seed 3): median 0.0202, worst 0.0284 (view 6);
    // 0.0227 and 0.0344 before the pixels took the height fog's optical
    // depth along their own rays (common::froxel::near_lookup). The froxels
    // are 12 pixels wide at 160x90 and the depth slices grow to tens of
    // metres, so the volumes' edges, the sun's shafts and the lights' smooth
    // glow blur: bounds 1.5 times the measurements.
    assert!(median <= 0.030, "median mean FLIP {median}");
    assert!(worst <= 0.043, "worst mean FLIP {worst}");
    // At 320 x 180, against the stored references (384 steps at that size,
    // stored_reference; each within mean FLIP 0.007 to 0.012 of brute force
    // at 160 x 90 averaged over 2 x 2 pixels, mean radiance within 0.06 %):
    // median 0.0083, worst 0.0133 (view 6). The froxels scale with the
    // image (27 x 15 here), 12 pixels wide at both sizes; the error lies
    // along the fog's edges, the shafts and the lights' glow, a band a
    // froxel wide whose share of the pixels halves when the pixels double
    // per side. Bounds 1.5 times the measurements.
    assert!(median_320 <= 0.0125, "median mean FLIP at 320x180 {median_320}");
    assert!(worst_320 <= 0.020, "worst mean FLIP at 320x180 {worst_320}");
}

#[test]
fn the_embedded_fog_scenes_render_with_both_levels() {
    let Some(ctx) = gpu() else { return };
    let mut r = Renderer::new(&ctx);
    for (name, lights) in [("fog-valley", 0), ("airport-dusk", 280)] {
        let mut scene = Scene::named_or_file(name).unwrap();
        scene.output.width = 160;
        scene.output.height = 90;
        let frame = render(&mut r, &scene, Method::Volsky);
        let near = frame.stats.near.expect("fog and lights make a near level");
        assert_eq!(near.lights, lights, "{name}");
        assert!(frame.hdr.iter().all(|v| v.is_finite()), "{name}: NaN or Inf");
        let passes: Vec<&str> = frame.stats.passes.iter().map(|(n, _)| n.as_str()).collect();
        for pass in ["light_lists", "froxel_lighting", "froxel_integrate", "near_halos", "march", "unwarp"] {
            assert!(passes.contains(&pass), "{name}: no {pass} pass in {passes:?}");
        }
        // fog-valley's clusters are baked into the shadow and density volumes.
        assert_eq!(passes.contains(&"fog_density"), name == "fog-valley", "{name}: {passes:?}");
    }
}

/// With fog and lights, as without, frames after the first create no
/// buffer, texture or bind group: the media's buffers and volumes, the
/// froxel volumes, the light lists and brute force's chunk targets are
/// kept while their sizes hold.
/// Volsky's mean and p99 FLIP against brute force with `steps` (at the
/// scene's fixed exposure, or else the one that auto exposure gives brute
/// force), and that brute force, printed under `name`. (Brute force at 64
/// steps, which the bounds' comments quote beside volsky, is not rendered
/// here: it only printed, and it cost CI half a minute on airport-dusk.)
fn score_at_reference_exposure(r: &mut Renderer, name: &str, scene: &Scene, steps: u32) -> (f64, f64, Frame) {
    let mut reference = scene.clone();
    reference.quality.steps = steps;
    let truth = render(r, &reference, Method::Brute);
    let mut scene = scene.clone();
    if scene.output.exposure.is_none() && scene.output.exposure_ev100.is_none() {
        scene.output.set_fixed_exposure(truth.exposure.exposure);
    }
    let volsky = render(r, &scene, Method::Volsky);
    assert!(volsky.stats.near.is_some(), "{name}: the fog makes a near level");
    let (mean, p99) = flip(&truth, &volsky);
    eprintln!("{name}: volsky mean FLIP {mean:.4} (p99 {p99:.3})");
    (mean, p99, truth)
}

#[test]
fn the_embedded_fog_scenes_against_brute_force() {
    let Some(ctx) = gpu() else { return };
    let mut r = Renderer::new(&ctx);
    // Each at the README pictures' exposure (scripts/doc-images: half an
    // EV over what auto exposure gives brute force; the fixed comparison
    // exposure shows airport-dusk nearly black, where any error passes).
    // At 160 x 90 against brute force rendered here (256 steps, and 128 on
    // airport-dusk: 128 and 256 differ there by mean FLIP 0.0058, and 256
    // took over a minute of CI on its 280 lights), and at 320 x 180
    // against the README's brute-force picture with 512 steps
    // (docs/images/*_brute.png, stored_reference: minutes to render
    // airport-dusk's 280 lights on lavapipe).
    //
    // Measured on lavapipe at 160 x 90: fog-valley 0.0542 (brute force at
    // 64 steps 0.0332), airport-dusk 0.0213 against 128 steps (0.0186
    // against 256; brute force at 64 steps 0.0056 against 256); at
    // 320 x 180: fog-valley 0.0305, airport-dusk 0.0093 (the README's
    // figures). The stored references against brute force at 160 x 90:
    // mean FLIP 0.0265 and 0.0211 (edges, the sun and the lamps sampled at
    // other points), mean radiance within 0.6 % per channel. The bounds
    // below were set at 1.5 times the 256-step measurements; airport-dusk's
    // at 160 x 90 is 1.3 times its 128-step one.
    //
    // At 160 x 90 the froxels are 13 x 8, each 6.7 degrees tall, at
    // 320 x 180 27 x 15: fog-valley's valley clusters and near shafts are
    // smeared over them. airport-dusk's ground fog, tens of metres thick
    // and seen edge-on along the horizon, scored 0.0534 at 160 x 90 and
    // 0.034 at 320 x 180 while the froxels' centre rays held its optical
    // depth; each pixel now takes the height fog's along its own ray
    // (common::froxel::near_lookup; fog-valley moved from 0.0496 at
    // 160 x 90, at auto exposure), and what is left is mostly the runway
    // lights' glow. (airport-dusk measured 0.21 here before brute force's
    // march through its 279 lights was fixed: lavapipe's loop limiter cut
    // that march short, so the reference itself was wrong;
    // tests/media.rs brute_force_through_many_lights_marches_every_step.)
    // (name, EV100, brute force's steps at 160 x 90, bound there, bound at
    // 320 x 180, the stored reference's staleness bound)
    for (name, ev, steps, bound, bound_320, staleness) in
        [("fog-valley", 12.5, 256, 0.082, 0.046, 0.040), ("airport-dusk", 5.5, 128, 0.028, 0.014, 0.029)]
    {
        let mut scene = Scene::named_or_file(name).unwrap();
        scene.output.exposure = None;
        scene.output.exposure_ev100 = Some(ev);
        scene.output.width = 160;
        scene.output.height = 90;
        let (mean, _, truth) = score_at_reference_exposure(&mut r, &format!("{name} 160x90"), &scene, steps);
        assert!(mean <= bound, "{name}: volsky mean FLIP {mean} against {steps}-step brute force (bound {bound})");

        let file = format!("docs/images/{}_brute.png", name.replace('-', "_"));
        let (mean, p99) = score_at_320x180(&mut r, &file, &scene, 512, &truth, staleness);
        eprintln!("{name} 320x180: volsky mean FLIP {mean:.4} (p99 {p99:.3})");
        assert!(mean <= bound_320, "{name}: volsky mean FLIP {mean} against 512-step brute force (bound {bound_320})");
        if name == "airport-dusk" {
            scene.output.width = 320;
            scene.output.height = 180;
            let stored = stored_reference(&mut r, &file, &scene, 512, &truth, staleness);
            lights_past_the_split_glow(&mut r, &scene, &stored);
        }
    }
}

/// airport-dusk with the split at 1.5 km instead of its 8 km: the runway
/// lights 3 to 5 km away are past the near level, where only the halos
/// (near_halos) give them a glow, against brute force (`truth`, 320 x 180).
fn lights_past_the_split_glow(r: &mut Renderer, scene: &Scene, truth: &[u8]) {
    let mut scene = scene.clone();
    scene.quality.split_m = 1500.0;
    let volsky = render(r, &scene, Method::Volsky);
    let map = flip_map(320, 180, truth, &rgb(&volsky.ldr));
    let (mean, _) = flip_stats(&map);
    // The runway's glow: rows 75 to 100, columns 120 to 200.
    let glow_mean = mean_over(&map, 320, 75..100, 120..200);
    eprintln!("airport-dusk, split 1.5 km, 320x180: volsky mean FLIP {mean:.4}, over the runway's glow {glow_mean:.4}");
    // Measured on lavapipe: 0.0063 over the image and 0.0307 over the
    // glow (0.0066 and 0.0322 before the far level's horizon band reached
    // 2.5 pixels into the sky). Before the halos reached past the split the lights there had
    // no glow: 0.0075 and 0.0553, the glow's pixels up to 40 sRGB levels
    // dark. What is left is the glow outside the halos' spheres (two
    // froxels' widths about each light), which nothing past the split
    // holds. Bounds 1.5 times the measurements.
    assert!(mean <= 0.010, "split 1.5 km: mean FLIP {mean}");
    assert!(glow_mean <= 0.048, "split 1.5 km: mean FLIP over the runway's glow {glow_mean}");
}

/// airport-dusk's ground fog without its lights, at 320 x 180: a layer
/// tens of metres thick seen edge-on from 175 m, whose optical depth
/// changes from one pixel row to the next along the horizon, where a
/// froxel is 3.3 degrees tall.
#[test]
fn a_thin_fog_layer_seen_edge_on_takes_each_pixels_own_optical_depth() {
    let Some(ctx) = gpu() else { return };
    let mut r = Renderer::new(&ctx);
    let mut scene = Scene::named_or_file("airport-dusk").unwrap();
    scene.lights.clear();
    scene.output.width = 320;
    scene.output.height = 180;
    let (mean, p99, _) = score_at_reference_exposure(&mut r, "thin fog layer", &scene, 1024);
    // Measured on lavapipe: 0.0067 (p99 0.052; brute force at 64 steps
    // 0.0051). With the froxels' own height-fog optical depth, along their
    // centre rays, the same view scored 0.0302 (p99 0.204, by `volsky
    // compare` of the CLI's renders): a bright band along the horizon.
    // Bounds 1.5 times the measurements, well under that.
    assert!(mean <= 0.010, "thin fog layer: volsky mean FLIP {mean} against 1024-step brute force");
    assert!(p99 <= 0.078, "thin fog layer: p99 FLIP {p99}");
}

#[test]
fn fog_frames_after_warm_up_create_nothing() {
    let Some(ctx) = gpu() else { return };
    let mut r = Renderer::new(&ctx);
    let mut scene = clusters_below();
    scene.quality.steps = 48;
    for method in [Method::Volsky, Method::Brute] {
        render(&mut r, &scene, method);
    }
    let warm = ctx.allocations();
    for (yaw, sun, time) in [(40.0, 20.0, 5.0), (200.0, 6.0, 60.0)] {
        scene.camera.yaw_deg = yaw;
        scene.sun.elevation_deg = sun;
        scene.fog.time_s = time;
        for method in [Method::Volsky, Method::Brute] {
            let frame = render(&mut r, &scene, method);
            assert!(frame.hdr.iter().all(|v| v.is_finite()));
            assert_eq!(ctx.allocations(), warm, "{} at yaw {yaw}, sun {sun} created resources", method.name());
        }
    }
}

/// The near level's table reads, counted exactly: froxel_lighting reads,
/// per froxel, the sun's transmittance (one bilinear lookup, 4 texels), the
/// multiple-scattering table (three, 12) and, where the fog scatters, the
/// sky irradiance (one, 4): 20 texels. froxel_integrate reads no table, and
/// near_halos none without lights. Halving the depth slices leaves the far
/// level's work as it was, so the frame's count drops by 20 per froxel
/// removed, exactly. The fog (a scale height of 2 km) scatters at every
/// froxel, as the exact count needs.
#[test]
fn the_near_levels_table_reads_are_counted_per_froxel() {
    let Some(ctx) = gpu() else { return };
    let mut r = Renderer::new(&ctx);
    let mut scene = base(30.0, 2.0);
    scene.fog = Fog { density_per_m: 0.001, base_height_m: 300.0, scale_height_m: 2000.0, ..Default::default() };
    assert!(scene.lights.is_empty());
    let mut counts = Vec::new();
    for slices in [64, 32] {
        scene.quality.froxels = [0, 0, slices];
        let frame = render(&mut r, &scene, Method::Volsky);
        let near = frame.stats.near.expect("a scene with fog has a near level");
        assert_eq!(near.froxels, [13, 8, slices]);
        counts.push((frame.stats.work.table_texels, frame.stats.samples.expect("volsky has sample stats")));
    }
    let ((full, full_samples), (half, half_samples)) = (&counts[0], &counts[1]);
    assert_eq!(
        (full_samples.ray_marched, full_samples.interpolated, full_samples.fallback_pixels),
        (half_samples.ray_marched, half_samples.interpolated, half_samples.fallback_pixels),
        "the far level's work does not depend on the froxels' depth slices"
    );
    assert_eq!(full - half, 13 * 8 * 32 * 20, "table texels with 64 slices {full}, with 32 {half}");
}

/// Mean radiance (green band) of a frame.
fn mean_radiance(f: &Frame) -> f64 {
    f.hdr.chunks_exact(4).map(|p| p[1] as f64).sum::<f64>() / (f.hdr.len() / 4) as f64
}

#[test]
fn the_split_blend_zone_shares_the_medium_between_the_levels() {
    let Some(ctx) = gpu() else { return };
    let mut r = Renderer::new(&ctx);
    // Over the blend zone the near level takes 1 - w of the medium and the
    // far level w, so the frame may change with the zone's width only by
    // how the two levels sample it, never by medium counted twice or lost.
    for (name, mut scene) in [("ground fog", ground_fog()), ("clusters below", clusters_below())] {
        scene.quality.split_m = 800.0;
        scene.camera.pitch_deg = scene.camera.pitch_deg.min(-12.0);
        let frames: Vec<Frame> = [0.0, 0.4]
            .iter()
            .map(|&b| {
                let mut s = scene.clone();
                s.quality.split_blend = b;
                render(&mut r, &s, Method::Volsky)
            })
            .collect();
        let (mean, _) = flip(&frames[0], &frames[1]);
        let (hard, blended) = (mean_radiance(&frames[0]), mean_radiance(&frames[1]));
        eprintln!("{name}: split blend 0 against 0.4: mean FLIP {mean:.4}, mean radiance {hard:.5} / {blended:.5}");
        // Measured on lavapipe: 0.0086 and 0.0065 (mean radiance within
        // 0.1 %). With the far level's share left out of its march (the
        // zone's medium counted twice) the same renders differed by 0.031
        // and 0.053, the mean radiance by 0.9 % and 6 %. Bounds 1.5 times the
        // measurements, and a radiance change of 0.5 %.
        let bound = if name == "ground fog" { 0.013 } else { 0.010 };
        assert!(mean <= bound, "{name}: split blend 0 against 0.4: mean FLIP {mean} (bound {bound})");
        assert!((blended / hard - 1.0).abs() < 0.005, "{name}: mean radiance {hard} against {blended}");
    }
}

/// Ground fog at night lit by a spot 20 m above the ground, looking north
/// along rising terrain, seen from 300 m up.
fn spot_scene(position_agl: f64, direction: [f64; 3], shadow: bool) -> Scene {
    let mut s = base(300.0, -25.0);
    // Night: the spot alone, at an exposure that shows its beam.
    s.output.set_fixed_exposure(3000.0);
    s.sun.elevation_deg = -6.0;
    s.fog = Fog { density_per_m: 0.002, base_height_m: 2000.0, scale_height_m: 200.0, ..Default::default() };
    let hf = volsky::world::Heightfield::generate(&s.terrain, s.atmosphere.bottom_radius_m);
    let (x, y) = (0.0, -16_700.0);
    let ground = hf.surface_at(x, y).map_or(0.0, |(z, _)| z);
    s.lights = vec![Light {
        kind: LightKind::Spot,
        position_m: [x, y, ground + position_agl],
        direction,
        intensity_cd: Some(5.0e6),
        range_m: 2500.0,
        inner_cone_deg: 25.0,
        outer_cone_deg: 40.0,
        shadow,
        ..Default::default()
    }];
    s
}

#[test]
fn spot_shadow_maps_hold_the_terrain_seen_from_the_light_and_shadow_its_light() {
    let Some(ctx) = gpu() else { return };
    let mut r = Renderer::new(&ctx);
    let scene = spot_scene(20.0, [0.0, 1.0, -0.02], true);
    let frame = render(&mut r, &scene, Method::Volsky);
    let (atlas, size) = r.read_spot_shadow_atlas().unwrap();
    assert_eq!((size, atlas.len()), (512, 512 * 512));
    // Every 16th texel: the map's depth made linear against the distance
    // along the axis at which the ray through the texel's centre meets
    // the CPU's heightfield; where the ray meets none within the range,
    // the map is empty (cleared to 1).
    let hf = r.heightfield().unwrap().clone();
    let camera = frame.setup.camera_position;
    let light = LocalLight {
        position: DVec3::from(scene.lights[0].position_m) - camera,
        shadow_tile: Some(0),
        ..LocalLight::from_params(&scene.lights[0])
    };
    let view = light.shadow_view().unwrap();
    let inverse = view.clip_from_camera.inverse();
    let (mut agree, mut hits, mut empty, mut misses) = (0, 0, 0, 0);
    for j in (8..512).step_by(16) {
        for i in (8..512).step_by(16) {
            let ndc = glam::DVec2::new((i as f64 + 0.5) / 256.0 - 1.0, 1.0 - (j as f64 + 0.5) / 256.0);
            let a = inverse * glam::DVec4::new(ndc.x, ndc.y, 0.0, 1.0);
            let b = inverse * glam::DVec4::new(ndc.x, ndc.y, 1.0, 1.0);
            let (a, b) = (a.truncate() / a.w, b.truncate() / b.w);
            let dir = (b - a).normalize();
            let d = atlas[j * 512 + i] as f64;
            match hf.intersect_ray(a + camera, dir, 0.0, (b - a).length()) {
                Some(t) => {
                    hits += 1;
                    let z_cpu = (a + dir * t - light.position).dot(light.direction);
                    let z_map = view.near * view.far / (view.far - d * (view.far - view.near));
                    agree += ((z_map - z_cpu).abs() <= 2.0 + 0.01 * z_cpu) as u32;
                }
                None => {
                    misses += 1;
                    empty += (d >= 0.999_999) as u32;
                }
            }
        }
    }
    eprintln!("spot shadow map: {agree} of {hits} hits agree, {empty} of {misses} misses empty");
    // Measured: every one (582 hits, 442 misses). Texels on a ridge's edge
    // may fall either side of it: 98 % each.
    assert!(hits > 200 && misses > 100, "the view holds terrain and sky: {hits} hits, {misses} misses");
    assert!(agree as f64 >= 0.98 * hits as f64, "{agree} of {hits} texels hold the terrain's distance");
    assert!(empty as f64 >= 0.98 * misses as f64, "{empty} of {misses} texels without terrain are empty");

    // The lookup's twin on the map against the CPU's heightfield: points in
    // the cone are lit where no terrain lies between them and the spot.
    let mut rng = SplitMix64(5);
    let (mut same, mut tried, mut hidden, mut hidden_same) = (0, 0, 0, 0);
    while tried < 8000 {
        let ndc = glam::DVec2::new(rng.uniform(-0.7, 0.7), rng.uniform(-0.7, 0.7));
        let a = inverse * glam::DVec4::new(ndc.x, ndc.y, 0.0, 1.0);
        let b = inverse * glam::DVec4::new(ndc.x, ndc.y, 1.0, 1.0);
        let (a, b) = (a.truncate() / a.w, b.truncate() / b.w);
        let p = a + (b - a) * rng.uniform(0.01, 0.8);
        let to_p = p - light.position;
        // Points under the terrain are in no one's view; skip them.
        let world = p + camera;
        if hf.surface_at(world.x, world.y).is_some_and(|(z, _)| world.z < z + 3.0) {
            continue;
        }
        tried += 1;
        let cast = hf.intersect_ray(light.position + camera, to_p.normalize(), 0.0, to_p.length()).is_none();
        let twin = volsky::reference::media::spot_shadow_visibility(&view, &atlas, 512, p);
        same += ((twin > 0.5) == cast) as u32;
        hidden += (!cast) as u32;
        hidden_same += (!cast && twin <= 0.5) as u32;
    }
    eprintln!(
        "spot shadow lookup: {same} of {tried} points agree with the heightfield ({hidden_same} of {hidden} hidden)"
    );
    assert!(hidden > 50, "the cone holds points that the terrain hides: {hidden}");
    assert!(hidden_same as f64 >= 0.9 * hidden as f64, "{hidden_same} of {hidden} hidden points dark");
    // Points within a texel or the bias of a ridge's shadow edge may fall
    // either side: 97 % of all, 90 % of the hidden ones.
    assert!(same as f64 >= 0.97 * tried as f64, "{same} of {tried}");

    // A spot 30 m under the ground shining up: unshadowed its beam lights
    // the fog above the ground; shadowed the ground stops all of it, for
    // both methods.
    let mut radiance = Vec::new();
    for method in [Method::Volsky, Method::Brute] {
        let mut per = Vec::new();
        for (shadow, light) in [(false, true), (true, true), (false, false)] {
            let mut s = spot_scene(-30.0, [0.0, 0.3, 1.0], shadow);
            s.quality.steps = 128;
            if !light {
                s.lights[0].intensity_cd = Some(0.0);
            }
            per.push(mean_radiance(&render(&mut r, &s, method)));
        }
        eprintln!("{}: beam {:.3e}, shadowed {:.3e}, dark {:.3e}", method.name(), per[0], per[1], per[2]);
        radiance.push(per);
    }
    // Measured: the shadowed beam adds 11 % of the beam with volsky and
    // 0.8 % by brute force. Brute force's is the light that reaches within
    // the bias (1 m plus 1 %) above the ground; volsky's froxels that
    // straddle the ground take the light of their sample when it lies
    // under the ground, between the spot and the surface, where the spot
    // does shine. Bounds: 15 % and 2 %.
    for ((method, per), bound) in ["volsky", "brute"].iter().zip(&radiance).zip([0.15, 0.02]) {
        let beam = per[0] - per[2];
        assert!(beam > 0.3 * per[2], "{method}: the unshadowed beam adds {beam} to {}", per[2]);
        let left = per[1] - per[2];
        assert!(left.abs() <= bound * beam, "{method}: the shadowed beam adds {left} of {beam} (bound {bound})");
    }
}

/// Two rows of 12 lamps (3000 cd, 6 to 27 m above the ground, 60 m apart)
/// running away from a camera 20 m up in ground fog at dusk.
fn lamps_in_fog() -> Scene {
    let mut s = base(20.0, -2.0);
    s.camera.fov_y_deg = 50.0;
    s.sun.elevation_deg = -5.0;
    s.sun.azimuth_deg = 250.0;
    s.fog = Fog {
        density_per_m: 0.004,
        base_height_m: 170.0,
        scale_height_m: 40.0,
        albedo: 0.95,
        phase_g: 0.6,
        ..Default::default()
    };
    s.lights = (0..24)
        .map(|k| Light {
            position_m: [if k % 2 == 0 { -20.0 } else { 20.0 }, -16_940.0 + 60.0 * (k / 2) as f64, 150.0],
            intensity_cd: Some(3000.0),
            color: Some([1.0, 0.85, 0.6]),
            range_m: 400.0,
            ..Default::default()
        })
        .collect();
    s
}

/// The mean of a FLIP map `width` pixels wide over rows `rows` and columns
/// `columns`.
fn mean_over(map: &[f32], width: usize, rows: std::ops::Range<usize>, columns: std::ops::Range<usize>) -> f64 {
    let n = rows.len() * columns.len();
    rows.flat_map(|y| columns.clone().map(move |x| map[y * width + x] as f64)).sum::<f64>() / n as f64
}

/// Mean FLIP over the rows where the lamps glow (the middle 40 % of the
/// image).
fn flip_over_lamps(a: &Frame, b: &Frame) -> f64 {
    let map = flip_map(a.width, a.height, &rgb(&a.ldr), &rgb(&b.ldr));
    let (w, h) = (a.width as usize, a.height as usize);
    mean_over(&map, w, h * 3 / 10..h * 7 / 10, 0..w)
}

#[test]
fn lamps_in_fog_glow_per_pixel_as_brute_force_draws_them() {
    let Some(ctx) = gpu() else { return };
    let mut r = Renderer::new(&ctx);
    let mut scene = lamps_in_fog();
    let mut reference = scene.clone();
    reference.quality.steps = 256;
    reference.output.exposure = None;
    let truth = render(&mut r, &reference, Method::Brute);
    scene.output.set_fixed_exposure(truth.exposure.exposure);
    let halos = render(&mut r, &scene, Method::Volsky);
    let mut blocks = scene.clone();
    blocks.quality.halo_froxels = 0.0;
    let without = render(&mut r, &blocks, Method::Volsky);
    let (on, off) = (flip_over_lamps(&truth, &halos), flip_over_lamps(&truth, &without));
    let stats = halos.stats.near.unwrap();
    eprintln!(
        "lamps in fog: mean FLIP over the lamps {on:.4} with halos, {off:.4} without; whole image {:.4} / {:.4}; \
         halos per tile {:.1} (max {})",
        flip(&truth, &halos).0,
        flip(&truth, &without).0,
        stats.halos_per_tile_mean,
        stats.halos_per_tile_max
    );
    // Measured on lavapipe: 0.0635 over the lamps' rows with halos, 0.0876
    // without (whole image 0.0694 / 0.0798; 0.0738 and 0.1005 over the
    // rows before the pixels took the height fog's optical depth along
    // their own rays). Much of what is left is the sky seen through the
    // fog, common to both.
    assert!(stats.halos_per_tile_max > 0, "no halo was listed");
    assert!(on < 0.85 * off, "halos {on} against froxel-only lights {off}");
    assert!(on < 0.095, "halos {on}");
}

/// The two-level pipeline's image of one point light in a box of
/// homogeneous isotropic fog, with the sun's light off, against Sun et al.
/// 2005 per pixel (tests/common::sun_2005_airlight): the froxels' smooth
/// part plus the pixels' halos make the whole inverse square.
#[test]
fn a_point_light_in_homogeneous_fog_renders_as_sun_2005_per_pixel() {
    let Some(ctx) = gpu() else { return };
    let mut r = Renderer::new(&ctx);
    let mut scene = base(3000.0, 8.0);
    scene.atmosphere.solar_irradiance = [0.0; 3];
    let (sigma_t, albedo, intensity) = (0.004, 0.9, 50.0);
    // The camera stands 3 km above the ground at (0, -17 000), which is
    // at 138 m there; the box holds everything the view sees within the
    // split (1.5 km), past which the fog has let through e^-6 of the light.
    let camera_z = 3138.0;
    scene.fog = Fog {
        volumes: vec![FogVolume {
            center_m: [0.0, -17_000.0, camera_z],
            half_extent_m: [3000.0, 3000.0, 1500.0],
            density_per_m: sigma_t,
            albedo,
            phase_g: 0.0,
            ..Default::default()
        }],
        ..Default::default()
    };
    let offset = DVec3::new(25.0, 160.0, 12.0);
    scene.lights = vec![Light {
        position_m: [offset.x, -17_000.0 + offset.y, camera_z + offset.z],
        radiant_intensity: Some([intensity; 3]),
        range_m: 1.0e5,
        ..Default::default()
    }];
    let mut errors = Vec::new();
    for halo_froxels in [2.0, 0.0] {
        scene.quality.halo_froxels = halo_froxels;
        let frame = render(&mut r, &scene, Method::Volsky);
        let s = DVec3::from(scene.lights[0].position_m) - frame.setup.camera_position;
        let (w, h) = (frame.width as usize, frame.height as usize);
        let (mut sum, mut count, mut worst) = (0.0, 0usize, 0.0f64);
        let mut peak = 0.0f64;
        let closed: Vec<f64> = (0..w * h)
            .map(|i| {
                let dir =
                    frame.setup.camera_ray_direction(glam::DVec2::new((i % w) as f64 + 0.5, (i / w) as f64 + 0.5));
                let gamma = (s.dot(dir) / s.length()).clamp(-1.0, 1.0).acos();
                let v = sun_2005_airlight(sigma_t, albedo * sigma_t, intensity, s.length(), gamma, 1500.0);
                peak = peak.max(v);
                v
            })
            .collect();
        // The lamp itself, drawn over the pixels within 1 of its image, is
        // not the airlight.
        let clip = frame.setup.clip_from_camera * s.extend(1.0);
        let image =
            glam::DVec2::new((clip.x / clip.w * 0.5 + 0.5) * w as f64, (0.5 - clip.y / clip.w * 0.5) * h as f64);
        for (i, &c) in closed.iter().enumerate() {
            // Where the glow is: within 1/100 of its peak.
            let centre = glam::DVec2::new((i % w) as f64 + 0.5, (i / w) as f64 + 0.5);
            let on_lamp = (centre - image).abs().max_element() < 1.0;
            if c < 0.01 * peak || on_lamp {
                continue;
            }
            let g = frame.hdr[4 * i + 1] as f64;
            let e = (g / c - 1.0).abs();
            sum += e;
            worst = worst.max(e);
            count += 1;
        }
        let mean = sum / count as f64;
        eprintln!(
            "halo_froxels {halo_froxels}: {count} pixels in the glow, relative error mean {mean:.4}, worst {worst:.3}"
        );
        errors.push((mean, worst));
    }
    // Measured on lavapipe at 160 x 90: with halos a mean relative error
    // of 0.021 over the glow's 3 582 pixels (worst 0.099), with the
    // froxels alone 0.46 (worst 5.6: the glow smeared over 12-pixel
    // froxels). What is left: the froxels' trilinear smooth part, the 6
    // halo samples, the air (not in the closed form, 1/300 of the fog's
    // extinction) and f32. The bounds are about 2.5 times the measurements.
    let ((with, with_worst), (without, _)) = (errors[0], errors[1]);
    assert!(with < 0.5 * without, "halos {with} against froxels alone {without}");
    assert!(with < 0.05 && with_worst < 0.25, "mean {with}, worst {with_worst}");
}

/// The sum over the pixels around the brightest one (7 x 7) of the green
/// radiance that `a` has over `b`, times each pixel's solid angle: the
/// irradiance at the camera of what `a` adds there. W m^-2 nm^-1
fn excess_irradiance(a: &Frame, b: &Frame) -> f64 {
    let (w, h) = (a.width as i64, a.height as i64);
    let excess =
        |x: i64, y: i64| (a.hdr[(4 * (y * w + x) + 1) as usize] - b.hdr[(4 * (y * w + x) + 1) as usize]) as f64;
    let brightest = (0..w * h).max_by(|&i, &j| excess(i % w, i / w).total_cmp(&excess(j % w, j / w))).unwrap();
    let (cx, cy) = (brightest % w, brightest / w);
    let mut sum = 0.0;
    for y in (cy - 3).max(0)..(cy + 4).min(h) {
        for x in (cx - 3).max(0)..(cx + 4).min(w) {
            sum += excess(x, y) * pixel_solid_angle(a, x as f64, y as f64);
        }
    }
    sum
}

/// The solid angle of the pixel whose corner is (x, y), as the spread of
/// its corner rays. units: sr
fn pixel_solid_angle(f: &Frame, x: f64, y: f64) -> f64 {
    let ray = |x: f64, y: f64| f.setup.camera_ray_direction(glam::DVec2::new(x, y));
    let o = ray(x, y);
    (ray(x + 1.0, y) - o).cross(ray(x, y + 1.0) - o).length()
}

/// excess_irradiance over the whole image.
fn excess_over_image(a: &Frame, b: &Frame) -> f64 {
    let w = a.width as usize;
    (0..w * a.height as usize)
        .map(|i| (a.hdr[4 * i + 1] - b.hdr[4 * i + 1]) as f64 * pixel_solid_angle(a, (i % w) as f64, (i / w) as f64))
        .sum()
}

/// A lamp seen directly through clear air is a point: the pixels around its
/// image hold its irradiance at the camera, I T / d^2, with T the air's
/// transmittance between them (integrated here on the CPU); a spot
/// turned away and a lamp under the ground add none, and a row of lamps
/// across the view delivers them all. Alike in both methods.
#[test]
fn a_lamp_seen_directly_delivers_its_irradiance_at_the_camera() {
    let Some(ctx) = gpu() else { return };
    let mut r = Renderer::new(&ctx);
    let mut scene = base(30.0, 0.0);
    let intensity = 50.0;
    let lamp = |position: DVec3, intensity: f64, kind: LightKind| Light {
        kind,
        position_m: position.to_array(),
        direction: [0.0, 1.0, 0.0],
        radiant_intensity: Some([intensity; 3]),
        range_m: 2000.0,
        inner_cone_deg: 10.0,
        outer_cone_deg: 20.0,
        ..Default::default()
    };
    let probe = render(&mut r, &scene, Method::Volsky);
    let camera = probe.setup.camera_position;
    let ahead = camera + DVec3::new(0.0, 400.0, 10.0);
    // 30 m under the ground 400 m ahead: a lamp under the ground.
    let (ground, _) = r.heightfield().unwrap().surface_at(ahead.x, ahead.y).expect("the terrain reaches 400 m ahead");
    let buried = DVec3::new(ahead.x, ahead.y, ground - 30.0);
    // A lamp's irradiance at the camera through the air, whose
    // transmittance is a fine midpoint sum here.
    let atm = scene.atmosphere.clone();
    let irradiance = |lamp: DVec3| {
        use volsky::reference::atmosphere::{get_extinction, get_layer_densities};
        let planet = DVec3::new(0.0, 0.0, -atm.bottom_radius_m);
        let steps = 4000;
        let dt = (lamp - camera).length() / steps as f64;
        let depth: f64 = (0..steps)
            .map(|i| {
                let p = camera + (lamp - camera).normalize() * ((i as f64 + 0.5) * dt);
                let h = (p - planet).length() - atm.bottom_radius_m;
                get_extinction(&atm, get_layer_densities(&atm, h)).y * dt
            })
            .sum();
        intensity * (-depth).exp() / (lamp - camera).length_squared()
    };
    let expected = irradiance(ahead);
    // A row of 31 lamps across the view, 10 m apart: their images fall on
    // either side of the lamp lists' tile edges.
    let row: Vec<DVec3> = (0..31).map(|k| ahead + DVec3::new(10.0 * (k as f64 - 15.0), 0.0, 0.0)).collect();
    let row_expected: f64 = row.iter().map(|&p| irradiance(p)).sum();
    for method in [Method::Volsky, Method::Brute] {
        let mut excess = |position: DVec3, kind: LightKind| {
            scene.lights = vec![lamp(position, intensity, kind)];
            let lit = render(&mut r, &scene, method);
            scene.lights = vec![lamp(position, intensity * 1.0e-6, kind)];
            let dark = render(&mut r, &scene, method);
            excess_irradiance(&lit, &dark)
        };
        let seen = excess(ahead, LightKind::Point);
        let away = excess(ahead, LightKind::Spot);
        let under = excess(buried, LightKind::Point);
        scene.lights = row.iter().map(|&p| lamp(p, intensity, LightKind::Point)).collect();
        let lit = render(&mut r, &scene, method);
        scene.lights = row.iter().map(|&p| lamp(p, intensity * 1.0e-6, LightKind::Point)).collect();
        let dark = render(&mut r, &scene, method);
        let whole = excess_over_image(&lit, &dark);
        eprintln!(
            "{}: lamp irradiance {seen:.5e} against {expected:.5e} (ratio {:.5}); spot turned away {away:.2e}, \
             under the ground {under:.2e}; a row of 31 {whole:.5e} against {row_expected:.5e} (ratio {:.5})",
            method.name(),
            seen / expected,
            whole / row_expected
        );
        assert!((whole / row_expected - 1.0).abs() < 0.01, "{}: row {whole} against {row_expected}", method.name());
        // The table's air transmittance (a difference of two columns to the
        // top of the atmosphere) and f32: measured within 0.1 % on lavapipe
        // (1.00061 in both methods). The rest is the air's glow around the
        // lamp, some 1e-4 of it; the row's sum over the whole image holds
        // all 31 glows too (1.0049 volsky, 1.0036 brute force).
        assert!((seen / expected - 1.0).abs() < 0.01, "{}: {seen} against {expected}", method.name());
        assert!(away < 1.0e-3 * expected && under < 1.0e-3 * expected, "{}: {away}, {under}", method.name());
    }
}

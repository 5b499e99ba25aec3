//! The near level's media on the GPU against their CPU twins and closed
//! forms: the fog's density and optical depth (common::media), local
//! lights and brute force's march with fog (common::media_scattering).
//! Fails, never skips, when no adapter is found under CI or
//! VOLSKY_REQUIRE_GPU.

use glam::DVec3;
use volsky::composite::metrics::{flip_map, flip_stats, COMPARISON_EXPOSURE};
use volsky::constants::{MEDIA_AIR, MEDIA_AMBIENT};
use volsky::params::media::{Fog, FogCluster, FogVolume, Light, VolumeShape};
use volsky::params::{Atmosphere, Scene};
use volsky::probe::Probe;
use volsky::reference::media::{fog_optical_depth, get_fog, get_fog_altitude, MediaFrame};
use volsky::reference::media_scattering::integrate_media_scattering;
use volsky::reference::multiple_scattering::AtmosphereTables;
use volsky::reference::noise::fog_noise;
use volsky::reference::render::{render as reference_render, Visibility};
use volsky::reference::shadow::ShadowMapData;
use volsky::world::media::Media;
use volsky::{Method, RenderOptions, Renderer};

mod common;
use common::{gpu, sun_2005_airlight};

const BOTTOM_RADIUS: f64 = 6_360_000.0;

/// The camera (the MediaFrame's origin) 500 m above the sphere at the
/// scene origin.
fn media_frame(fog: &Fog, lights: &[Light], steps: u32) -> (MediaFrame, DVec3) {
    let camera = DVec3::new(0.0, 0.0, 500.0);
    let planet_center = DVec3::new(0.0, 0.0, -BOTTOM_RADIUS) - camera;
    (
        MediaFrame::new(
            &Media::new(fog, lights),
            camera,
            (500.0, BOTTOM_RADIUS),
            steps,
            DVec3::new(0.3, 0.5, 0.4).normalize(),
        ),
        planet_center,
    )
}

/// Height fog, two noisy clusters and two volumes around the camera.
fn mixed_fog() -> Fog {
    Fog {
        density_per_m: 0.001,
        base_height_m: 300.0,
        scale_height_m: 120.0,
        noise_scale_m: 150.0,
        wind_m_per_s: [4.0, -2.0, 0.0],
        time_s: 30.0,
        clusters: vec![
            FogCluster {
                center_m: [200.0, 800.0, 520.0],
                offset_std_m: [200.0, 150.0, 40.0],
                spheroids: 20,
                radius_m: 120.0,
                density_per_m: 0.006,
                noise: 0.7,
                seed: 3,
                ..Default::default()
            },
            FogCluster { center_m: [-400.0, 300.0, 450.0], spheroids: 8, seed: 4, ..Default::default() },
        ],
        volumes: vec![
            FogVolume {
                center_m: [0.0, 500.0, 480.0],
                half_extent_m: [300.0, 200.0, 60.0],
                density_per_m: 0.003,
                edge_falloff_m: 30.0,
                noise: 0.5,
                ..Default::default()
            },
            FogVolume {
                shape: VolumeShape::Ellipsoid,
                center_m: [100.0, 1200.0, 600.0],
                half_extent_m: [250.0, 250.0, 150.0],
                density_per_m: 0.002,
                phase_g: -0.2,
                ..Default::default()
            },
        ],
        ..Default::default()
    }
}

#[test]
fn gpu_fog_density_and_optical_depth_match_their_twin() {
    let Some(ctx) = gpu() else { return };
    let probe = Probe::new(&ctx, &Atmosphere::default()).unwrap();
    let (m, planet_center) = media_frame(&mixed_fog(), &[], 16);
    let mut rng = volsky::rng::SplitMix64(17);
    let sun = DVec3::new(0.3, 0.5, 0.2).normalize();
    let points: Vec<(DVec3, DVec3, f64)> = (0..2048)
        .map(|i| {
            let p = DVec3::new(rng.uniform(-800.0, 600.0), rng.uniform(0.0, 1600.0), rng.uniform(-200.0, 300.0));
            let dir = if i % 2 == 0 {
                sun
            } else {
                DVec3::new(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)).normalize()
            };
            (p, dir, if i % 2 == 0 { -1.0 } else { rng.uniform(10.0, 1500.0) })
        })
        .collect();
    let gpu = probe.fog_points(&m, planet_center, &points, 16).unwrap();
    let (mut fogged, mut worst) = (0, [0.0f64; 4]);
    for ((p, dir, d), g) in points.iter().zip(&gpu) {
        let h = get_fog_altitude(&m.height_fog, planet_center, *p);
        let fog = get_fog(&m, *p, h);
        let depth = fog_optical_depth(&m, planet_center, *p, *dir, *d, 16);
        if fog.sigma_t > fog.sigma_t.min(0.0) + 2e-3 {
            fogged += 1;
        }
        // f32 against f64: the noise's lattice sums and the spheroids'
        // exponentials round at about 1e-6 relative; 1e-3 leaves room for
        // f32 positions a kilometre out and still fails on a wrong term.
        let errors = [
            (g.sigma_t as f64 - fog.sigma_t).abs() / (fog.sigma_t + 1e-6),
            (g.sigma_s as f64 - fog.sigma_s).abs() / (fog.sigma_s + 1e-6),
            (g.noise as f64 - fog_noise(&m, *p)).abs(),
            (g.optical_depth as f64 - depth).abs() / (depth + 1e-3),
        ];
        for (w, e) in worst.iter_mut().zip(errors) {
            *w = w.max(e);
        }
        assert!((g.altitude as f64 - h).abs() < 1e-3 + 1e-6 * h.abs(), "altitude {} vs {h} at {p}", g.altitude);
    }
    eprintln!(
        "worst relative errors (sigma_t, sigma_s, noise abs, optical depth): {worst:?}; {fogged} points in dense fog"
    );
    assert!(fogged > 100, "the points miss the fog: {fogged} in dense fog");
    assert!(worst.iter().all(|&e| e < 1e-3), "GPU and CPU differ: {worst:?}");
}

/// A box of homogeneous fog around the camera, no air, no sun: what a
/// segment sees is the fog alone.
fn homogeneous_box(sigma_t: f64, albedo: f64) -> Fog {
    Fog {
        volumes: vec![FogVolume {
            center_m: [0.0, 0.0, 500.0],
            half_extent_m: [5000.0, 5000.0, 400.0],
            density_per_m: sigma_t,
            albedo,
            phase_g: 0.0,
            ..Default::default()
        }],
        ..Default::default()
    }
}

fn dark_atmosphere() -> Atmosphere {
    Atmosphere { solar_irradiance: [0.0; 3], ..Default::default() }
}

#[test]
fn homogeneous_fog_transmittance_is_exp_minus_sigma_t_d() {
    let Some(ctx) = gpu() else { return };
    let atm = dark_atmosphere();
    let probe = Probe::new(&ctx, &atm).unwrap();
    let sigma_t = 0.003;
    let (m, planet_center) = media_frame(&homogeneous_box(sigma_t, 0.9), &[], 16);
    let table = AtmosphereTables::build(&atm);
    let segments: Vec<(DVec3, DVec3)> = [10.0, 200.0, 1000.0, 3000.0]
        .iter()
        .flat_map(|&d| {
            [
                (DVec3::ZERO, DVec3::new(0.0, d, 0.0)),
                (DVec3::new(5.0, 0.0, 0.0), DVec3::new(5.0 + d * 0.6, d * 0.8, 0.0)),
            ]
        })
        .collect();
    let gpu = probe.media_segments(&m, planet_center, DVec3::Z, &segments, 64, 0).unwrap();
    for ((a, b), g) in segments.iter().zip(&gpu) {
        let d = (*b - *a).length();
        let exact = (-sigma_t * d).exp();
        let cpu = integrate_media_scattering(
            &atm,
            &table,
            &m,
            planet_center,
            DVec3::Z,
            *a,
            (*b - *a) / d,
            0.0,
            d,
            64,
            0,
            &|_| 1.0,
        );
        for c in 0..3 {
            // Midpoint steps through a homogeneous box are exact; f32's
            // exp and sums leave about 1e-6.
            assert!((cpu.transmittance[c] - exact).abs() < 1e-12, "CPU {} vs {exact} over {d} m", cpu.transmittance[c]);
            assert!(
                (g.transmittance[c] as f64 - exact).abs() < 1e-5,
                "GPU {} vs {exact} over {d} m",
                g.transmittance[c]
            );
        }
    }
}

#[test]
fn point_light_in_homogeneous_fog_matches_sun_2005_and_a_converged_march() {
    let Some(ctx) = gpu() else { return };
    let atm = dark_atmosphere();
    let probe = Probe::new(&ctx, &atm).unwrap();
    let (sigma_t, albedo) = (0.002, 0.8);
    let intensity = 50.0;
    // A range far beyond the segment: the window (1 - (d / range)^4)^2
    // stays within 1e-8 of 1.
    let light = Light {
        position_m: [30.0, 400.0, 510.0],
        radiant_intensity: Some([intensity; 3]),
        range_m: 1.0e5,
        ..Default::default()
    };
    let (m, planet_center) = media_frame(&homogeneous_box(sigma_t, albedo), std::slice::from_ref(&light), 16);
    let table = AtmosphereTables::build(&atm);
    let s = m.lights[0].position;
    let t = 1000.0;
    let dir = DVec3::Y;
    let gamma = (s.dot(dir) / s.length()).acos();
    let closed = sun_2005_airlight(sigma_t, albedo * sigma_t, intensity, s.length(), gamma, t);
    let cpu = |steps| {
        integrate_media_scattering(
            &atm,
            &table,
            &m,
            planet_center,
            DVec3::Z,
            DVec3::ZERO,
            dir,
            0.0,
            t,
            steps,
            0,
            &|_| 1.0,
        )
    };
    let converged = cpu(40_000).inscatter.x;
    eprintln!("Sun et al. 2005: {closed:.6e}; CPU march, 40 000 steps: {converged:.6e}");
    // The march's midpoint rule on a peak 32 m wide at 2.5 cm steps is
    // converged to well under 1e-4; Simpson's rule on F is smoother still.
    assert!((converged / closed - 1.0).abs() < 1e-4, "march {converged} vs closed form {closed}");
    let steps = 4096;
    let g = probe.media_segments(&m, planet_center, DVec3::Z, &[(DVec3::ZERO, dir * t)], steps, 0).unwrap()[0];
    let c = cpu(steps).inscatter;
    for ch in 0..3 {
        // The same steps in f32: 4096 sums of a sharply peaked integrand.
        assert!((g.inscatter[ch] as f64 / c[ch] - 1.0).abs() < 1e-3, "GPU {:?} vs CPU {c}", g.inscatter);
    }
    // At 4096 steps (25 cm) the march is within 0.1 % of the closed form.
    assert!((c.x / closed - 1.0).abs() < 1e-3, "{} vs {closed}", c.x);
}

/// Enough steps that lavapipe's loop limit (BRUTE_CHUNK_LOOP_BUDGET) cuts
/// a march that is not chunked: 22 of them ran in one invocation here.
const STEPS: u32 = 128;
#[test]
fn gpu_media_scattering_with_air_sun_and_lights_matches_its_twin() {
    let Some(ctx) = gpu() else { return };
    let atm = Atmosphere::default();
    let probe = Probe::new(&ctx, &atm).unwrap();
    let lights = vec![
        Light { position_m: [50.0, 600.0, 520.0], intensity_cd: Some(2.0e5), range_m: 2000.0, ..Default::default() },
        Light {
            kind: volsky::params::LightKind::Spot,
            position_m: [-100.0, 900.0, 560.0],
            direction: [0.2, -1.0, -0.3],
            radiant_intensity: Some([40.0, 30.0, 20.0]),
            range_m: 1500.0,
            inner_cone_deg: 10.0,
            outer_cone_deg: 25.0,
            ..Default::default()
        },
    ];
    let (m, planet_center) = media_frame(&mixed_fog(), &lights, 16);
    let (ms, irradiance) = probe.sky_luts().read(&ctx).unwrap();
    let table =
        AtmosphereTables::from_gpu(&probe.lut().build_and_read(&ctx, &(&atm).into()).unwrap(), &ms, &irradiance);
    let sun = DVec3::new(0.2, 0.6, 0.15).normalize();
    let segments: Vec<(DVec3, DVec3)> = (0..24)
        .map(|i| {
            let a = i as f64 * 0.26;
            (DVec3::ZERO, DVec3::new(a.sin() * 900.0, 400.0 + a.cos().abs() * 1200.0, (i as f64 - 12.0) * 15.0))
        })
        .collect();
    for flags in [MEDIA_AIR | MEDIA_AMBIENT, 0] {
        let gpu = probe.media_segments(&m, planet_center, sun, &segments, STEPS, flags).unwrap();
        let mut worst: f64 = 0.0;
        for ((a, b), g) in segments.iter().zip(&gpu) {
            let d = (*b - *a).length();
            let c = integrate_media_scattering(
                &atm,
                &table,
                &m,
                planet_center,
                sun,
                *a,
                (*b - *a) / d,
                0.0,
                d,
                STEPS,
                flags,
                &|_| 1.0,
            );
            for ch in 0..3 {
                worst = worst.max((g.inscatter[ch] as f64 - c.inscatter[ch]).abs() / c.inscatter[ch].abs().max(1e-6));
                worst = worst.max((g.transmittance[ch] as f64 - c.transmittance[ch]).abs());
            }
        }
        eprintln!("flags {flags}: worst relative difference {worst:.2e}");
        // The same integral in f32 and f64, through the same tables: 1e-3.
        assert!(worst < 1e-3, "flags {flags}: GPU and CPU differ by {worst}");
    }
}

/// A small scene with every kind of fog and a few lights, at a fixed exposure.
fn foggy_scene() -> Scene {
    let mut s = Scene::default_scene();
    s.output.set_fixed_exposure(COMPARISON_EXPOSURE);
    s.output.width = 160;
    s.output.height = 90;
    // 96 steps: with these media a step takes up to 1258 loop iterations,
    // so the GPU marches them in chunks (BRUTE_CHUNK_LOOP_BUDGET).
    s.quality.steps = 96;
    s.quality.shadow_map_size = 1024;
    s.terrain.resolution = 256;
    s.camera.pitch_deg = -2.0;
    s.sun.elevation_deg = 8.0;
    s.sun.azimuth_deg = 30.0;
    let mut fog = mixed_fog();
    fog.base_height_m = 600.0;
    fog.density_per_m = 0.0004;
    for k in &mut fog.clusters {
        k.center_m = [k.center_m[0], k.center_m[1] - 15_000.0, 1100.0];
    }
    for v in &mut fog.volumes {
        v.center_m = [v.center_m[0], v.center_m[1] - 14_000.0, 1000.0];
        v.half_extent_m = v.half_extent_m.map(|h| h * 2.0);
        v.edge_falloff_m = v.edge_falloff_m.min(60.0);
    }
    s.fog = fog;
    s.lights = vec![Light {
        position_m: [-300.0, -15_500.0, 1150.0],
        intensity_cd: Some(2.0e6),
        color: Some([1.0, 0.6, 0.3]),
        range_m: 3000.0,
        ..Default::default()
    }];
    s
}

#[test]
fn gpu_brute_with_fog_matches_the_cpu_reference_image() {
    let Some(ctx) = gpu() else { return };
    let mut renderer = Renderer::new(&ctx);
    let scene = foggy_scene();
    let options = RenderOptions { read_shadow_map: true, ..Default::default() };
    assert_eq!(Media::new(&scene.fog, &scene.lights).brute_chunk_steps(96, 16), 21);
    let frame = renderer.render(&scene, Method::Brute, &options).unwrap();
    let hf = renderer.heightfield().unwrap().clone();
    let table = AtmosphereTables::build(&scene.atmosphere);
    let map = ShadowMapData { depth: frame.shadow_map.as_ref().unwrap(), size: scene.quality.shadow_map_size };
    let reference =
        reference_render(&scene, &frame.setup, &hf, &table, &Visibility::ShadowMap(map), scene.quality.steps);
    let expected = reference.to_ldr(&frame.setup);
    let rgb = |v: &[u8]| v.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect::<Vec<u8>>();
    let flip = flip_map(160, 90, &rgb(&expected), &rgb(&frame.ldr));
    let (mean, p99) = flip_stats(&flip);
    eprintln!("brute with fog, GPU vs CPU: mean FLIP {mean:.4}, p99 {p99:.4} on {}", ctx.adapter_name());
    // The same integral with the same shadow map and steps: f32 against
    // f64 and rasterised against ray-cast silhouettes, as for the clear
    // scene's 0.02 (tests/gpu.rs).
    assert!(mean <= 0.02, "mean FLIP {mean}, p99 {p99}");
    // The fog is there: against the same view without it, most pixels change.
    let mut clear = scene.clone();
    clear.fog = Fog::default();
    clear.lights.clear();
    let clear_frame = renderer.render(&clear, Method::Brute, &RenderOptions::default()).unwrap();
    let (clear_mean, _) = flip_stats(&flip_map(160, 90, &rgb(&clear_frame.ldr), &rgb(&frame.ldr)));
    assert!(clear_mean > 0.1, "fog changes the image by mean FLIP {clear_mean} only");
}

/// Brute force through many lights runs its whole march: lavapipe ends
/// every loop of an invocation once they have taken 65 535 iterations
/// between them, and brute force splits its march into chunks under that
/// (world::media::loop_iterations_per_step). With airport-dusk's 279 lights
/// and the per-light cost that bound used to assume, chunks of 53 steps ran
/// past the limit and the march stopped short: the sky came out 11 % darker
/// (log-average luminance) than without the lights. Here the lights are
/// made negligible (1e-6 cd), so that the image must equal the image
/// without them, and the fog is left out, so that only the lights' loop
/// costs anything.
#[test]
fn brute_force_through_many_lights_marches_every_step() {
    let Some(ctx) = gpu() else { return };
    let mut renderer = Renderer::new(&ctx);
    let mut scene = Scene::named_or_file("airport-dusk").unwrap();
    scene.output.width = 160;
    scene.output.height = 90;
    scene.output.set_fixed_exposure(COMPARISON_EXPOSURE);
    scene.quality.steps = 48;
    scene.fog = Fog::default();
    scene.lights.retain(|l| l.intensity_cd.is_some_and(|cd| cd < 1.0e5));
    for l in &mut scene.lights {
        l.intensity_cd = Some(1.0e-6);
    }
    assert!(scene.lights.len() >= 250, "{} lights", scene.lights.len());
    let mut dark = scene.clone();
    dark.lights.clear();
    let radiance = |s: &Scene, r: &mut Renderer| {
        let f = r.render(s, Method::Brute, &RenderOptions::default()).unwrap();
        f.hdr.chunks_exact(4).map(|p| p[1] as f64).sum::<f64>() / (f.hdr.len() / 4) as f64
    };
    let (with, without) = (radiance(&scene, &mut renderer), radiance(&dark, &mut renderer));
    eprintln!("mean radiance with {} negligible lights {with:.6e}, without {without:.6e}", scene.lights.len());
    // The lights add at most 1e-6 cd each: the two must agree to f32
    // rounding of the sums (a march cut short loses 10 % and more).
    assert!((with / without - 1.0).abs() < 1e-4, "with {with}, without {without}");
}

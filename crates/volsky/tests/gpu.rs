//! GPU tests. They run on whatever adapter `Context::new` picks (Mesa
//! lavapipe in CI). Without an adapter they fail when CI or
//! VOLSKY_REQUIRE_GPU is set (scripts/test sets it) and skip, loudly,
//! only on a developer's machine.

use glam::{DVec2, DVec3};
use std::path::PathBuf;
use volsky::composite::metrics::{flip_map, flip_stats};
use volsky::params::{Atmosphere, Scene};
use volsky::probe::Probe;
use volsky::reference::atmosphere::{self as ra, OpticalDepthTable};
use volsky::reference::math::safe_sqrt;
use volsky::reference::multiple_scattering::{self as rms, AtmosphereTables};
use volsky::reference::render::{render as reference_render, Visibility};
use volsky::reference::shadow::ShadowMapData;
use volsky::reference::single_scattering as rss;
use volsky::world::Heightfield;
use volsky::{Context, Frame, Method, RenderOptions, Renderer};

fn gpu() -> Option<Context> {
    match Context::new() {
        Ok(ctx) => {
            eprintln!("adapter: {}", ctx.adapter_name());
            Some(ctx)
        }
        Err(e) => {
            if std::env::var_os("CI").is_some() || std::env::var_os("VOLSKY_REQUIRE_GPU").is_some() {
                panic!("no GPU adapter, and CI/VOLSKY_REQUIRE_GPU forbids skipping: {e}");
            }
            eprintln!("SKIPPED: no GPU adapter ({e})");
            None
        }
    }
}

/// The default scene at the fixed exposure that image comparisons use (its
/// own default is auto exposure).
fn default_scene() -> Scene {
    let mut s = Scene::default_scene();
    s.output.set_fixed_exposure(volsky::composite::metrics::COMPARISON_EXPOSURE);
    s
}

/// A small, quick version of the default scene.
fn small_scene(width: u32, height: u32) -> Scene {
    let mut s = default_scene();
    s.output.width = width;
    s.output.height = height;
    s.quality.steps = 64;
    s.quality.shadow_map_size = 1024;
    s.terrain.resolution = 256;
    s
}

/// Writes actual, expected and FLIP images plus an HTML page under
/// target/test-output/NAME/ and returns the folder.
fn write_report(
    name: &str,
    width: u32,
    height: u32,
    actual: &[u8],
    expected: &[u8],
    flip: &[f32],
    summary: &str,
) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../target/test-output").join(name);
    std::fs::create_dir_all(&dir).unwrap();
    let png = volsky::composite::image_io::write_png;
    png(&dir.join("actual.png"), width, height, actual).unwrap();
    png(&dir.join("expected.png"), width, height, expected).unwrap();
    let diff: Vec<u8> =
        flip.iter().flat_map(|&e| [(e * 255.0) as u8, (e * 255.0) as u8, (e * 255.0) as u8, 255]).collect();
    png(&dir.join("flip.png"), width, height, &diff).unwrap();
    let html = format!(
        "<html><body><h3>{name}</h3><p>{summary}</p><table><tr><th>actual (GPU)</th><th>expected (CPU)</th><th>FLIP</th></tr>\
         <tr><td><img src=actual.png width=480></td><td><img src=expected.png width=480></td><td><img src=flip.png width=480></td></tr></table></body></html>"
    );
    std::fs::write(dir.join("report.html"), html).unwrap();
    dir
}

/// Renders `scene` by brute force on the GPU, reading the shadow map back,
/// and returns what the CPU reference needs to render the same view.
fn render_for_reference(renderer: &mut Renderer, scene: &Scene) -> (Frame, Heightfield, AtmosphereTables) {
    let options = RenderOptions { read_shadow_map: true, ..Default::default() };
    let frame = renderer.render(scene, Method::Brute, &options).unwrap();
    let hf = renderer.heightfield().unwrap().clone();
    (frame, hf, AtmosphereTables::build(&scene.atmosphere))
}

/// The tables the GPU built for `probe`'s atmosphere, read back: the CPU
/// twins then look up exactly what the GPU does.
fn gpu_tables(ctx: &Context, probe: &Probe, atm: &Atmosphere) -> AtmosphereTables {
    let (ms, irradiance) = probe.sky_luts().read(ctx).unwrap();
    AtmosphereTables::from_gpu(&probe.lut().build_and_read(ctx, &atm.into()).unwrap(), &ms, &irradiance)
}

fn shadow_map_of<'a>(frame: &'a Frame, scene: &Scene) -> ShadowMapData<'a> {
    ShadowMapData { depth: frame.shadow_map.as_ref().unwrap(), size: scene.quality.shadow_map_size }
}

fn rgba_to_rgb(rgba: &[u8]) -> Vec<u8> {
    rgba.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect()
}

#[test]
fn gpu_optical_depth_table_matches_direct_integration() {
    let Some(ctx) = gpu() else { return };
    let atm = Atmosphere::default();
    let probe = Probe::new(&ctx, &atm).unwrap();
    let texels = probe.lut().build_and_read(&ctx, &(&atm).into()).unwrap();
    let table = OpticalDepthTable::from_gpu(&texels);
    let worst = ra::table_worst_relative_error(&atm, &table);
    eprintln!("worst relative transmittance error of the GPU table: {worst:.2e}");
    assert!(worst <= 5e-3, "worst relative error {worst}");
    // The GPU table is the CPU twin's table to f32 precision, compared as
    // optical depth per channel (500 f32 additions per texel; lavapipe
    // measured 2.4e-4 relative at worst).
    let cpu = OpticalDepthTable::build(&atm);
    for (g, c) in table.texels.iter().zip(&cpu.texels) {
        let tau_g = ra::transmittance_from_optical_depth(&atm, *g);
        let tau_c = ra::transmittance_from_optical_depth(&atm, *c);
        for k in 0..3 {
            let (a, b) = (-tau_g[k].ln(), -tau_c[k].ln());
            assert!((a - b).abs() <= 1e-3 * b + 1e-5, "{g} vs {c}: optical depth {a} vs {b}");
        }
    }
}

/// The multiple-scattering and sky irradiance tables the GPU builds are
/// their CPU twins' (built from the GPU's optical depth table) to f32
/// precision: 256 directions x 20 steps per texel, and 64 x 24 for the
/// irradiance, summed in f32: every number within 2e-3 of itself plus 1e-4
/// of its largest magnitude in the table. The multiple-scattering texel
/// holds 12 numbers (the isotropic term, then three anisotropic factors,
/// each rgb, in to_tiles order). The factors are sums over the sphere of
/// terms of both signs, which cancel (exactly, where the sun is at the
/// zenith), so f32 cannot give them to 2e-3 of themselves; what they are
/// for is the source they add to the isotropic term (their shapes are at
/// most 3 in size), so they are held to 2e-3 of the texel's isotropic term
/// in their channel.
#[test]
fn gpu_sky_tables_match_their_cpu_twins() {
    use volsky::reference::multiple_scattering::{build_multiple_scattering_table, build_sky_irradiance_table};
    let Some(ctx) = gpu() else { return };
    let ms_numbers = |t: &volsky::reference::multiple_scattering::MultipleScatteringTable| -> Vec<Vec<f64>> {
        t.texels.iter().map(|x| x.to_tiles().iter().flat_map(|v| v.to_array()).collect()).collect()
    };
    let rgb_numbers = |t: &volsky::reference::multiple_scattering::SkyTable| -> Vec<Vec<f64>> {
        t.texels.iter().map(|x| x.to_array().to_vec()).collect()
    };
    for atm in [Atmosphere::default(), Atmosphere { ground_albedo: 0.8, mie_g: 0.5, ..Atmosphere::default() }] {
        let probe = Probe::new(&ctx, &atm).unwrap();
        let gpu = gpu_tables(&ctx, &probe, &atm);
        let cpu_ms = build_multiple_scattering_table(&atm, &gpu.optical_depth);
        let cpu_irradiance = build_sky_irradiance_table(&atm, &gpu.optical_depth, &cpu_ms);
        for (name, g, c) in [
            ("multiple scattering", ms_numbers(&gpu.multiple_scattering), ms_numbers(&cpu_ms)),
            ("sky irradiance", rgb_numbers(&gpu.sky_irradiance), rgb_numbers(&cpu_irradiance)),
        ] {
            assert_eq!(g.len(), c.len(), "{name}: texel counts");
            let peaks: Vec<f64> = (0..c[0].len()).map(|k| c.iter().map(|t| t[k].abs()).fold(0.0, f64::max)).collect();
            assert!(peaks[0] > 0.0 && peaks.iter().all(|p| p.is_finite()), "{name}: peaks {peaks:?}");
            let mut worst: f64 = 0.0;
            for (i, (a, b)) in g.iter().zip(&c).enumerate() {
                for k in 0..b.len() {
                    let scale = if name == "multiple scattering" && k >= 3 { b[k % 3] } else { b[k].abs() };
                    let e = (a[k] - b[k]).abs() / (scale + 1e-4 * peaks[k % 3]);
                    assert!(e <= 2e-3, "{name} texel {i}, number {k}: GPU {} CPU {} ({e})", a[k], b[k]);
                    worst = worst.max(e);
                }
            }
            eprintln!("{name} (g {}, albedo {}): worst relative difference {worst:.2e}", atm.mie_g, atm.ground_albedo);
        }
    }
}

/// Twilight, where light scattered twice or more is nearly all there is:
/// the zenith sky 200 m up with the sun 2, 4 and 6 degrees below the
/// horizon is non-zero, finite and falls as the sun sinks, and multiple
/// scattering adds to single scattering at every sun angle from noon down.
#[test]
fn twilight_zenith_sky_is_lit_and_falls_with_the_sun() {
    let Some(ctx) = gpu() else { return };
    let zenith_sky = |atm: &Atmosphere, sun_elevation_deg: f64| -> [f32; 3] {
        let probe = Probe::new(&ctx, atm).unwrap();
        let sun_zenith = (90.0 - sun_elevation_deg).to_radians() as f32;
        probe.sky(&[[200.0, 0.0, 0.0, sun_zenith]], 256).unwrap()[0]
    };
    let multiple = Atmosphere::default();
    let single = Atmosphere { multiple_scattering: false, ..Atmosphere::default() };
    let mut last = [f32::INFINITY; 3];
    for elevation in [-2.0, -4.0, -6.0] {
        let l = zenith_sky(&multiple, elevation);
        for k in 0..3 {
            assert!(l[k].is_finite() && l[k] > 0.0, "sun {elevation} deg: {l:?}");
            assert!(l[k] < last[k], "sun {elevation} deg: {l:?} not below {last:?}");
        }
        last = l;
    }
    for elevation in [60.0, 20.0, 5.0, 1.0, -2.0] {
        let (m, s) = (zenith_sky(&multiple, elevation), zenith_sky(&single, elevation));
        for k in 0..3 {
            assert!(m[k] > s[k], "sun {elevation} deg, channel {k}: multiple {m:?} single {s:?}");
        }
    }
}

fn close(gpu: f32, cpu: f64, rel: f64, abs: f64) -> bool {
    (gpu as f64 - cpu).abs() <= rel * cpu.abs() + abs
}

/// Every shared WGSL function in probe_functions.wgsl against its Rust twin,
/// over a grid of altitudes, view and sun directions.
#[test]
fn shared_wgsl_functions_match_their_rust_twins() {
    let Some(ctx) = gpu() else { return };
    let atm = Atmosphere::default();
    let probe = Probe::new(&ctx, &atm).unwrap();
    let table = OpticalDepthTable::from_gpu(&probe.lut().build_and_read(&ctx, &(&atm).into()).unwrap());
    let tables = gpu_tables(&ctx, &probe, &atm);
    let mut inputs = Vec::new();
    for &h in &[1.0, 150.0, 1_200.0, 8_000.0, 25_000.0, 45_000.0, 59_500.0] {
        let r = atm.bottom_radius_m + h;
        for mi in 0..13 {
            let mu = -1.0 + 2.0 * mi as f64 / 12.0;
            for si in 0..9 {
                let mu_s = -0.3 + 1.3 * si as f64 / 8.0;
                inputs.push([r as f32, mu as f32, mu_s as f32, (0.97 * mu) as f32]);
            }
        }
    }
    let out = probe.functions(&inputs).unwrap();
    assert_eq!(out.len(), inputs.len());
    for (input, g) in inputs.iter().zip(&out) {
        let [r, mu, mu_s, nu] = input.map(|v| v as f64);
        let ctx_msg = format!("r {r} mu {mu} mu_s {mu_s}: {g:?}");
        let rectified = volsky::far::minmax::rectified_lit_fraction(mu, mu_s, nu);
        assert!(close(g.rectified_lit_fraction, rectified, 0.0, 1e-5), "rectified {ctx_msg} vs {rectified}");
        let d = ra::get_layer_densities(&atm, r - atm.bottom_radius_m);
        for k in 0..3 {
            assert!(close(g.densities[k], d[k], 1e-3, 1e-6), "densities {ctx_msg}");
        }
        assert!(close(g.rayleigh_phase, ra::rayleigh_phase_function(nu), 1e-5, 0.0), "rayleigh {ctx_msg}");
        assert!(close(g.mie_phase, ra::mie_phase_function(atm.mie_g, nu), 1e-4, 0.0), "mie {ctx_msg}");
        let uv = ra::optical_depth_lut_uv_from_r_mu(&atm, r, mu);
        let [u, v] = g.lut_uv;
        assert!(close(u, uv.x, 0.0, 2e-4) && close(v, uv.y, 0.0, 2e-4), "uv {ctx_msg} vs {uv}");
        let back = ra::get_r_mu_from_optical_depth_lut_uv(&atm, DVec2::new(u as f64, v as f64));
        let [r_back, mu_back] = g.r_mu_from_uv;
        assert!(close(r_back, back.x, 0.0, 2.0) && close(mu_back, back.y, 0.0, 2e-3), "r_mu {ctx_msg} vs {back}");
        let column = ra::get_optical_depth_to_top_atmosphere_boundary(&atm, &table, r, mu);
        for k in 0..3 {
            assert!(close(g.columns[k], column[k], 2e-3, 1.0), "column {ctx_msg} vs {column}");
        }
        let t_sun = ra::get_transmittance_to_sun(&atm, &table, r, mu_s);
        let t_top = ra::get_transmittance_to_top_atmosphere_boundary(&atm, &table, r, mu);
        for k in 0..3 {
            assert!(close(g.transmittance_to_sun[k], t_sun[k], 2e-3, 2e-5), "t_sun {ctx_msg} vs {t_sun}");
            assert!(close(g.transmittance_to_top[k], t_top[k], 2e-3, 2e-5), "t_top {ctx_msg} vs {t_top}");
        }
        // The air's source of far/interpolate.wgsl, from the tables the GPU
        // built (its carry below).
        let dir = DVec3::new(safe_sqrt(1.0 - mu * mu), 0.0, mu);
        let sun = DVec3::new(safe_sqrt(1.0 - mu_s * mu_s), 0.0, mu_s);
        let source = rms::air_source(&atm, &tables, DVec3::new(0.0, 0.0, r), sun, dir, 0.5 * (1.0 + mu));
        let floor = 1e-5 * source.j.max_element();
        for k in 0..3 {
            assert!(close(g.air_source[k], source.j[k], 3e-3, floor), "source {ctx_msg} vs {source:?}");
        }
        // The far march's interpolated multiple scattering (far::march).
        let per_unit = |p: DVec3| rms::MultipleScatteringPerUnit::at(&atm, &tables, p, sun, dir);
        let p0 = DVec3::new(0.0, 0.0, r);
        let ms = rms::MultipleScatteringPerUnit::quadratic(
            [per_unit(p0 - 2000.0 * dir), per_unit(p0), per_unit(p0 + 2000.0 * dir)],
            0.3,
        )
        .source(&atm, d);
        let floor = 1e-5 * ms.max_element();
        for k in 0..3 {
            assert!(close(g.multiple_scattering_source[k], ms[k], 3e-3, floor), "ms {ctx_msg} vs {ms}");
        }
        let d_top = ra::distance_to_top_atmosphere_boundary(&atm, r, mu);
        assert!(close(g.distance_to_top, d_top, 1e-5, 2.0), "d_top {ctx_msg}");
        let d_bottom = ra::distance_to_bottom_atmosphere_boundary(&atm, r, mu);
        assert!(close(g.distance_to_bottom, d_bottom, 1e-4, 2.0), "d_bottom {ctx_msg}");
        // Rays grazing the horizon may flip in f32; compare away from it.
        let mu_horizon = -safe_sqrt(1.0 - (atm.bottom_radius_m / r).powi(2));
        if (mu - mu_horizon).abs() > 1e-3 {
            let hits = ra::ray_intersects_ground(&atm, r, mu);
            assert_eq!(g.hits_ground, hits, "ground {ctx_msg}");
            let half = 0.5
                * if hits {
                    ra::distance_to_bottom_atmosphere_boundary(&atm, r, mu)
                } else {
                    ra::distance_to_top_atmosphere_boundary(&atm, r, mu)
                };
            let t_half = ra::get_transmittance_along_ray(&atm, &table, r, mu, half, hits);
            for k in 0..3 {
                assert!(close(g.transmittance_half_ray[k], t_half[k], 3e-3, 3e-5), "t_half {ctx_msg} vs {t_half}");
            }
            // The carry of far/interpolate.wgsl, from there to the half ray.
            let dd = if mu_s > 0.3 { 1000.0 } else { -1000.0 };
            let carried = rss::carry_by_source(source.j, t_top, t_half, source.j, source.sigma_t, dd);
            let floor = 1e-5 * carried.max_element().max(source.j.max_element());
            for k in 0..3 {
                assert!(close(g.carry_by_source[k], carried[k], 5e-3, floor), "carry {ctx_msg} vs {carried}");
            }
        }
    }
}

/// The GPU sky integral (single and multiple scattering) against its CPU
/// twin with the same tables and steps.
#[test]
fn gpu_sky_matches_cpu_twin() {
    let Some(ctx) = gpu() else { return };
    let atm = Atmosphere::default();
    let probe = Probe::new(&ctx, &atm).unwrap();
    let table = gpu_tables(&ctx, &probe, &atm);
    let steps = 128;
    let mut rays = Vec::new();
    for &h in &[2.0f64, 1_500.0, 12_000.0, 80_000.0] {
        for &vz in &[0.0f64, 45.0, 85.0, 92.0, 120.0] {
            for &va in &[0.0f64, 90.0, 180.0] {
                for &sz in &[10.0f64, 60.0, 89.0, 95.0] {
                    rays.push([h, vz.to_radians(), va.to_radians(), sz.to_radians()]);
                }
            }
        }
    }
    let gpu_rays: Vec<[f32; 4]> = rays.iter().map(|r| r.map(|v| v as f32)).collect();
    let out = probe.sky(&gpu_rays, steps).unwrap();
    for (ray, g) in rays.iter().zip(&out) {
        let [h, vz, va, sz] = *ray;
        let planet_center = DVec3::new(0.0, 0.0, -(atm.bottom_radius_m + h));
        let dir = DVec3::new(vz.sin() * va.sin(), vz.sin() * va.cos(), vz.cos());
        let sun = DVec3::new(0.0, sz.sin(), sz.cos());
        let s = volsky::reference::single_scattering::integrate_sky_ray(&atm, &table, planet_center, sun, dir, steps);
        // Relative 0.5 %, plus an absolute floor of 1e-3 of a bright sky
        // (0.05): f32 positions relative to the planet centre resolve 0.5 m,
        // which matters only for metre-long rays into the ground.
        for k in 0..3 {
            assert!(close(g[k], s.inscatter[k], 5e-3, 5e-5), "ray {ray:?}: gpu {g:?} cpu {}", s.inscatter);
        }
    }
}

/// The twin tests' two views at 160x90: the default one, and at sunset.
fn twin_cases() -> [(&'static str, Scene); 2] {
    let mut sunset = small_scene(160, 90);
    sunset.sun.elevation_deg = 2.0;
    [("default", small_scene(160, 90)), ("sunset", sunset)]
}

/// A GPU image against its CPU twin's at 160x90: FLIP, the report under
/// target/test-output/REPORT/, and the twin tests' bound.
fn assert_matches_twin(ctx: &Context, report: &str, name: &str, gpu_ldr: &[u8], expected: &[u8]) {
    let flip = flip_map(160, 90, &rgba_to_rgb(expected), &rgba_to_rgb(gpu_ldr));
    let (mean, p99) = flip_stats(&flip);
    let summary = format!("mean FLIP {mean:.4}, p99 {p99:.4} on {}", ctx.adapter_name());
    let dir = write_report(report, 160, 90, gpu_ldr, expected, &flip, &summary);
    eprintln!("{name}: {summary} (report in {})", dir.display());
    // Same integral, same shadow map, same steps: what remains is f32 vs
    // f64 and rasterised vs ray-cast silhouettes. 0.02 is the bound;
    // lavapipe measured well under it.
    assert!(mean <= 0.02, "{name}: {summary}");
}

/// GPU brute force against the CPU reference with the same shadow map, 160x90.
#[test]
fn gpu_brute_matches_cpu_reference_image() {
    let Some(ctx) = gpu() else { return };
    let mut renderer = Renderer::new(&ctx);
    for (name, scene) in twin_cases() {
        let (frame, hf, table) = render_for_reference(&mut renderer, &scene);
        let reference = reference_render(
            &scene,
            &frame.setup,
            &hf,
            &table,
            &Visibility::ShadowMap(shadow_map_of(&frame, &scene)),
            scene.quality.steps,
        );
        let expected = reference.to_ldr(&frame.setup);
        assert_matches_twin(&ctx, &format!("brute_vs_cpu_{name}"), name, &frame.ldr, &expected);
    }
}

/// No NaN or Inf in any pixel, for either method, for suns from -10 to 90
/// degrees and cameras from 1 m to 100 km altitude.
#[test]
fn no_nan_or_inf_across_sun_and_altitude() {
    let Some(ctx) = gpu() else { return };
    let mut renderer = Renderer::new(&ctx);
    for &altitude in &[1.0, 100.0, 3_000.0, 20_000.0, 100_000.0] {
        for &elevation in &[-10.0, -4.0, -0.5, 0.0, 2.0, 10.0, 45.0, 90.0] {
            let mut scene = small_scene(160, 90);
            scene.quality.steps = 24;
            scene.quality.shadow_map_size = 512;
            scene.terrain.resolution = 128;
            // Over the tile's sea-level border, so that 1 m is above the ground.
            scene.camera.position_m = [0.0, -21_000.0, altitude];
            scene.camera.pitch_deg = if altitude > 10_000.0 { -20.0 } else { 2.0 };
            scene.sun.elevation_deg = elevation;
            for method in Method::ALL {
                let frame = renderer.render(&scene, *method, &RenderOptions::default()).unwrap();
                let bad = frame.hdr.iter().filter(|v| !v.is_finite()).count();
                let case = format!("{} at altitude {altitude} m, sun {elevation} deg", method.name());
                assert_eq!(bad, 0, "{bad} non-finite values, {case}");
                assert!(frame.hdr.iter().all(|&v| v >= 0.0), "negative radiance, {case}");
            }
        }
    }
}

fn pixel(frame: &volsky::Frame, x: u32, y: u32) -> [f32; 3] {
    let i = ((y * frame.width + x) * 4) as usize;
    [frame.hdr[i], frame.hdr[i + 1], frame.hdr[i + 2]]
}

/// The looks the issue asks for, checked on radiance: blue sky at noon, a
/// red-orange horizon at sunset, black space and a bright limb from 100 km,
/// shadowed valleys darker than sunlit slopes.
#[test]
fn pictures_have_the_expected_look() {
    let Some(ctx) = gpu() else { return };
    let mut renderer = Renderer::new(&ctx);

    let mut noon = small_scene(160, 90);
    noon.sun.elevation_deg = 60.0;
    noon.camera.pitch_deg = 30.0;
    let f = renderer.render(&noon, Method::Brute, &RenderOptions::default()).unwrap();
    let sky = pixel(&f, 80, 5);
    assert!(sky[2] > sky[1] && sky[1] > sky[0], "noon zenith sky is blue: {sky:?}");

    let mut sunset = small_scene(160, 90);
    sunset.sun.elevation_deg = 2.0;
    sunset.camera.position_m = [0.0, -21_000.0, 300.0];
    sunset.camera.pitch_deg = 1.0;
    sunset.camera.yaw_deg = sunset.sun.azimuth_deg + 25.0;
    let f = renderer.render(&sunset, Method::Brute, &RenderOptions::default()).unwrap();
    // Just above the horizon, beside the sun: the lowest row whose ray
    // meets neither the terrain nor the planet (the terrain is no longer
    // black at sunset: the sky lights it).
    let hf = renderer.heightfield().unwrap().clone();
    let horizon_row = (0..90).rev().find(|&y| {
        let dir = f.setup.camera_ray_direction(DVec2::new(20.5, y as f64 + 0.5));
        let seg = volsky::reference::ray::get_ray_segment(&sunset.atmosphere, f.setup.planet_center, DVec3::ZERO, dir);
        dir.z > 0.01
            && !seg.hits_ground
            && hf.intersect_ray(f.setup.camera_position, dir, volsky::world::CAMERA_NEAR_M, f64::INFINITY).is_none()
    });
    let p = pixel(&f, 20, horizon_row.expect("a sky row"));
    assert!(p[0] > p[1] && p[1] > p[2], "sunset horizon is red-orange: {p:?}");

    let mut space = small_scene(160, 90);
    space.camera.position_m = [0.0, -30_000.0, 100_000.0];
    space.camera.pitch_deg = -8.0;
    space.sun.elevation_deg = 30.0;
    space.sun.azimuth_deg = 100.0;
    let f = renderer.render(&space, Method::Brute, &RenderOptions::default()).unwrap();
    let top = pixel(&f, 80, 0);
    assert!(top.iter().all(|&c| c < 1e-6), "space above the limb is black: {top:?}");
    let column: Vec<f32> = (0..90).map(|y| pixel(&f, 80, y)[2]).collect();
    let brightest = column.iter().cloned().fold(0.0, f32::max);
    let limb = column.iter().position(|&c| c == brightest).unwrap();
    assert!(limb > 0 && limb < 89, "the limb is inside the frame (row {limb})");
}

#[test]
fn stats_name_the_passes_when_timestamps_exist() {
    let Some(ctx) = gpu() else { return };
    let mut renderer = Renderer::new(&ctx);
    let f = renderer.render(&small_scene(160, 90), Method::Brute, &RenderOptions::default()).unwrap();
    assert_eq!(f.stats.method, "brute");
    assert!(f.stats.total_ms > 0.0);
    if ctx.timestamps {
        let names: Vec<&str> = f.stats.passes.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(
            names,
            [
                "optical_depth_lut",
                "multiple_scattering_lut",
                "sky_irradiance_lut",
                "shadow_map",
                "scene",
                "brute",
                "composite",
                "exposure",
                "tonemap"
            ]
        );
        // The tables are cached: the second frame does not rebuild them.
        let g = renderer.render(&small_scene(160, 90), Method::Brute, &RenderOptions::default()).unwrap();
        assert!(!g.stats.passes.iter().any(|(n, _)| n.ends_with("_lut")));
    }
}

/// The CPU reference's exact visibility (a ray cast towards the sun) against
/// its shadow-map visibility: the two differ only by the shadow map's
/// resolution and bias, so at a tiny size they agree closely.
#[test]
fn cpu_exact_visibility_agrees_with_the_shadow_map() {
    let Some(ctx) = gpu() else { return };
    let mut renderer = Renderer::new(&ctx);
    let (w, h) = (64, 36);
    let mut scene = small_scene(w, h);
    scene.quality.steps = 16;
    scene.quality.shadow_map_size = 2048;
    let (frame, hf, table) = render_for_reference(&mut renderer, &scene);
    let with_map =
        reference_render(&scene, &frame.setup, &hf, &table, &Visibility::ShadowMap(shadow_map_of(&frame, &scene)), 16);
    let exact = reference_render(&scene, &frame.setup, &hf, &table, &Visibility::Exact, 16);
    assert!(exact.radiance.iter().all(|p| p.is_finite()));
    let (a, b) = (rgba_to_rgb(&with_map.to_ldr(&frame.setup)), rgba_to_rgb(&exact.to_ldr(&frame.setup)));
    let (mean, p99) = flip_stats(&flip_map(w, h, &a, &b));
    eprintln!("exact vs shadow-map visibility: mean FLIP {mean:.4}, p99 {p99:.4}");
    // Shadow edges move by about a texel (20 m) plus the 1.5-texel bias.
    assert!(mean <= 0.03, "mean FLIP {mean}");
    // Exact visibility shadows something: the image is not the unshadowed one.
    let unshadowed = reference_render(
        &scene,
        &frame.setup,
        &hf,
        &table,
        &Visibility::ShadowMap(ShadowMapData { depth: &[1.0; 4], size: 2 }),
        16,
    );
    let c = rgba_to_rgb(&unshadowed.to_ldr(&frame.setup));
    let (mean_unshadowed, _) = flip_stats(&flip_map(w, h, &c, &b));
    assert!(mean_unshadowed > 2.0 * mean, "shadows matter: {mean_unshadowed} vs {mean}");
}

/// The far level's image cases at 320x180: the sun on screen, off screen,
/// behind the camera, a low view along the horizon, and the planet from
/// 100 km; with the (mean, p99) FLIP bounds of volsky against converged brute
/// force (FAR_REFERENCE_STEPS). Lavapipe measured (0.0040, 0.026), (0.0043,
/// 0.024), (0.0016, 0.015), (0.0080, 0.046) and (0.0048, 0.022) at the
/// defaults (416 slices of 104 samples here, refinement on in-scattering and
/// at the pixels); the bounds are about 1.5 times the measurements before
/// the fallback pixels took their visibility from the nearer slice's tree
/// (which moved the horizon from 0.0072 and 0.035 to 0.0080 and 0.046: its
/// many fallback pixels see the shafts along a line a fraction of a slice
/// away). What error is left
/// is interpolation across shaft edges and 96 growing steps (the far level's
/// visibility over each step is exact at the tree's resolution, so its shaft
/// edges do not alias with the steps). For context, brute force at its
/// default 128 steps measured 0.0011 to 0.0033 in the other views but 0.0222
/// along the horizon, where its equal steps are kilometres long on the sky's
/// rays and miss the mountains' shadows in the haze: there volsky is the more
/// accurate of the two.
fn far_cases() -> Vec<(&'static str, Scene, (f64, f64))> {
    let base = || {
        let mut s = small_scene(320, 180);
        s.quality.steps = 128;
        s
    };
    let mut off_screen = base();
    off_screen.camera.yaw_deg = 70.0;
    let mut behind = base();
    behind.camera.yaw_deg = 190.0;
    behind.camera.pitch_deg = -4.0;
    let mut orbit = base();
    orbit.camera.position_m = [0.0, -30_000.0, 100_000.0];
    orbit.camera.pitch_deg = -20.0;
    let mut horizon = base();
    horizon.camera.position_m = [3_000.0, -21_000.0, 40.0];
    horizon.camera.pitch_deg = 0.5;
    horizon.camera.yaw_deg = 25.0;
    horizon.sun.elevation_deg = 3.0;
    vec![
        ("sun_on_screen", base(), (0.008, 0.053)),
        ("sun_off_screen", off_screen, (0.008, 0.034)),
        ("sun_behind", behind, (0.0035, 0.024)),
        ("horizon", horizon, (0.011, 0.052)),
        ("orbit", orbit, (0.0072, 0.033)),
    ]
}

/// The views of the far-level defects, on the default scene at 320x180, each
/// held to the sweep's goal for a single view (mean FLIP 0.008, p99 0.08):
/// - side-lit, the sun perpendicular to the view (15 and 5 degrees up): the
///   epipole at infinity had been clamped to 100 screen diagonals in a
///   direction that ignored the aspect ratio, so the slices left the sun's
///   planes and their trees read the wrong shadow-map lines (distant haze
///   lost, a shaft missing). Measured before the fix (640x360): 0.110 and
///   0.050; after, at 320x180: 0.0041 and 0.0054.
/// - streaks in the sky along the horizon from 14.8 km: interpolation of the
///   horizon's bright band across sparse slices. Before: 0.019; after:
///   0.0050 (denser slices at this size, the band refined on in-scattering
///   and at the pixels, and the planet's sphere and the terrain at each
///   sample's own distance).
fn defect_cases() -> Vec<(&'static str, Scene)> {
    let base = || {
        let mut s = default_scene();
        s.output.width = 320;
        s.output.height = 180;
        s
    };
    let side_lit = |elevation: f64| {
        let mut s = base();
        s.camera.position_m = [0.0, 0.0, 1_500.0];
        s.camera.pitch_deg = 0.0;
        s.sun.elevation_deg = elevation;
        s.sun.azimuth_deg = 90.0;
        s
    };
    let mut streaks = base();
    streaks.camera.position_m = [-11_613.0, 7_518.0, 14_761.0];
    streaks.camera.yaw_deg = 92.1;
    streaks.camera.pitch_deg = -24.6;
    streaks.sun.elevation_deg = 12.0;
    streaks.sun.azimuth_deg = 51.6;
    vec![("side_lit_15", side_lit(15.0)), ("side_lit_5", side_lit(5.0)), ("altitude_streaks", streaks)]
}

#[test]
fn far_level_defects_stay_fixed() {
    let Some(ctx) = gpu() else { return };
    let mut renderer = Renderer::new(&ctx);
    let goals = volsky::sweep::Goals::default();
    for (name, scene) in defect_cases() {
        let mut reference_scene = scene.clone();
        reference_scene.quality.steps = FAR_REFERENCE_STEPS;
        let brute = renderer.render(&reference_scene, Method::Brute, &RenderOptions::default()).unwrap();
        let volsky = renderer.render(&scene, Method::Volsky, &RenderOptions::default()).unwrap();
        let (w, h) = (scene.output.width, scene.output.height);
        let flip = flip_map(w, h, &rgba_to_rgb(&brute.ldr), &rgba_to_rgb(&volsky.ldr));
        let (mean, p99) = flip_stats(&flip);
        let summary = format!("mean FLIP {mean:.4}, p99 {p99:.4} on {}", ctx.adapter_name());
        write_report(&format!("far_defect_{name}"), w, h, &volsky.ldr, &brute.ldr, &flip, &summary);
        eprintln!("{name}: {summary}");
        assert!(mean <= goals.max_view_mean && p99 <= goals.max_view_p99, "{name}: {summary}");
    }
}

/// Steps of the converged brute force that the far level's image cases are
/// measured against.
const FAR_REFERENCE_STEPS: u32 = 512;

/// volsky (epipolar sampling + min-max trees) against converged brute force
/// with the same shadow map.
#[test]
fn volsky_matches_brute_force() {
    let Some(ctx) = gpu() else { return };
    let mut renderer = Renderer::new(&ctx);
    for (name, scene, (max_mean, max_p99)) in far_cases() {
        // Converged brute force as the reference; brute force at the scene's
        // own 128 steps only for context.
        let mut reference_scene = scene.clone();
        reference_scene.quality.steps = FAR_REFERENCE_STEPS;
        let brute = renderer.render(&reference_scene, Method::Brute, &RenderOptions::default()).unwrap();
        let brute_128 = renderer.render(&scene, Method::Brute, &RenderOptions::default()).unwrap();
        let volsky = renderer.render(&scene, Method::Volsky, &RenderOptions::default()).unwrap();
        assert!(volsky.hdr.iter().all(|v| v.is_finite()), "{name}: non-finite pixels");
        let (w, h) = (scene.output.width, scene.output.height);
        let flip = flip_map(w, h, &rgba_to_rgb(&brute.ldr), &rgba_to_rgb(&volsky.ldr));
        let (mean, p99) = flip_stats(&flip);
        let (mean_128, p99_128) = flip_stats(&flip_map(w, h, &rgba_to_rgb(&brute.ldr), &rgba_to_rgb(&brute_128.ldr)));
        let samples = volsky.stats.samples.unwrap();
        let summary = format!(
            "mean FLIP {mean:.4}, p99 {p99:.4} (brute force at {} steps: {mean_128:.4}, {p99_128:.4}) on {}; {samples:?}",
            scene.quality.steps,
            ctx.adapter_name()
        );
        write_report(&format!("volsky_vs_brute_{name}"), w, h, &volsky.ldr, &brute.ldr, &flip, &summary);
        eprintln!("{name}: {summary}");
        // Bounds and why: see far_cases.
        assert!(mean <= max_mean, "{name}: {summary}");
        assert!(p99 <= max_p99, "{name}: {summary}");
    }
}

/// At the defaults on the default scene at 1920x1080, at most 15 % of the
/// pixels' worth of rays are marched (epipolar samples plus fallback pixels).
#[test]
fn far_level_marches_few_rays_at_1080p() {
    let Some(ctx) = gpu() else { return };
    let mut renderer = Renderer::new(&ctx);
    let mut scene = default_scene();
    scene.output.width = 1920;
    scene.output.height = 1080;
    let frame = renderer.render(&scene, Method::Volsky, &RenderOptions::default()).unwrap();
    let s = frame.stats.samples.unwrap();
    let pixels = (1920 * 1080) as f64;
    let fraction = (s.ray_marched + s.fallback_pixels) as f64 / pixels;
    eprintln!("1080p: {s:?}; {:.2} % of pixels marched", fraction * 100.0);
    assert!(fraction <= 0.15, "{:.2} % of pixels ray-marched: {s:?}", fraction * 100.0);
    assert!(s.ray_marched > 0 && s.interpolated > s.ray_marched, "{s:?}");
    assert!(s.shadow_map_fetches * 10 < s.brute_force_shadow_map_fetches, "{s:?}");
}

/// On the GPU, at every march step of every marked sample (both batches of
/// the march list), the lit fraction from the tree's walk equals the PCF
/// fetched at every leaf the step crosses, over shadow maps of several suns,
/// views and sizes.
#[test]
fn gpu_tree_lit_fraction_equals_per_leaf_test() {
    let Some(ctx) = gpu() else { return };
    let mut renderer = Renderer::new(&ctx);
    let mut scenes: Vec<(String, Scene)> = far_cases().into_iter().map(|(n, s, _)| (n.to_string(), s)).collect();
    // Seeded variety of suns and cameras.
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut rand = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    for i in 0..6 {
        let mut s = small_scene(160, 90);
        s.sun.elevation_deg = 1.0 + 40.0 * rand();
        s.sun.azimuth_deg = 360.0 * rand() - 180.0;
        s.camera.yaw_deg = 360.0 * rand() - 180.0;
        s.camera.pitch_deg = -10.0 + 15.0 * rand();
        s.camera.position_m = [8_000.0 * rand() - 4_000.0, -18_000.0 + 10_000.0 * rand(), 2_800.0 + 1_000.0 * rand()];
        scenes.push((format!("random {i}"), s));
    }
    // Shadow maps whose trees the build lays out differently: fewer leaves
    // than threads (128), 16 leaves a thread (4096), and leaves capped at
    // MAX_TREE_LEAVES, two texels long (8192).
    for size in [128, 4096, 8192] {
        let mut s = scenes[0].1.clone();
        s.quality.shadow_map_size = size;
        scenes.push((format!("sun_on_screen, {size}^2 shadow map"), s));
    }
    // The second march batch too (refinement on in-scattering, the default),
    // against the first batch alone.
    let mut refined = scenes[0].1.clone();
    scenes[0].1.quality.inscatter_refinement_threshold = 0.0;
    refined.quality.inscatter_refinement_threshold = 0.05;
    scenes.push(("sun_on_screen, refined on in-scattering".to_string(), refined));
    let mut total = 0;
    let mut first_checked = None;
    for (name, scene) in scenes {
        renderer.render(&scene, Method::Volsky, &RenderOptions::default()).unwrap();
        let check = renderer.check_far_tree().unwrap();
        eprintln!("{name}: {check:?}");
        assert_eq!(check.mismatched, 0, "{name}: {check:?}");
        total += check.checked;
        // Tree nodes should settle most steps without touching the map.
        assert!(check.decided_by_tree * 2 > check.checked, "{name}: {check:?}");
        // The first scene marches one batch; its refined twin, the last
        // scene, marches the same first batch and a second one.
        let first = *first_checked.get_or_insert(check.checked);
        if name.ends_with("refined on in-scattering") {
            assert!(check.checked > first, "the second batch was not checked: {check:?}");
        }
    }
    assert!(total > 10_000, "only {total} steps checked");
}

/// Refinement on in-scattering (the option) marches the samples between
/// marched neighbours whose in-scattering breaks (shaft edges), and that
/// improves the picture.
#[test]
fn inscatter_refinement_adds_samples_at_shaft_edges() {
    let Some(ctx) = gpu() else { return };
    let mut renderer = Renderer::new(&ctx);
    let mut scene = small_scene(320, 180);
    scene.quality.steps = 128;
    let brute = renderer.render(&scene, Method::Brute, &RenderOptions::default()).unwrap();
    scene.quality.inscatter_refinement_threshold = 0.0;
    let plain = renderer.render(&scene, Method::Volsky, &RenderOptions::default()).unwrap();
    scene.quality.inscatter_refinement_threshold = 0.05;
    let refined = renderer.render(&scene, Method::Volsky, &RenderOptions::default()).unwrap();
    let (a, b) = (plain.stats.samples.unwrap(), refined.stats.samples.unwrap());
    assert!(b.ray_marched > a.ray_marched, "{a:?} vs {b:?}");
    let flip = |f: &Frame| flip_stats(&flip_map(320, 180, &rgba_to_rgb(&brute.ldr), &rgba_to_rgb(&f.ldr))).0;
    let (fa, fb) = (flip(&plain), flip(&refined));
    eprintln!("in-scattering refinement: {} -> {} marched, FLIP {fa:.4} -> {fb:.4}", a.ray_marched, b.ray_marched);
    // Lavapipe measured 12 280 -> 36 131 marched samples and FLIP 0.0066 ->
    // 0.0050 (24 % less) at 416 x 104 samples; the interpolation error along
    // slices at shaft edges is most of what this view's error is, so ask for
    // at least 10 %.
    assert!(fb <= fa * 0.9, "FLIP {fa} -> {fb}");
}

/// Refinement at the pixels (quality.pixel_refinement_threshold) marches the
/// pixels whose neighbouring samples disagree once carried to the pixel's
/// ray, which is where an edge runs along the slices: here the planet's limb
/// from 173 km (view 14 of the seed-1 sweep), whose bright line the slices
/// cross at a grazing angle.
#[test]
fn pixel_refinement_marches_pixels_across_unresolved_edges() {
    let Some(ctx) = gpu() else { return };
    let mut renderer = Renderer::new(&ctx);
    let base = default_scene();
    let view = volsky::sweep::random_views(15, 1, base.terrain.size_m, base.atmosphere.bottom_radius_m).remove(14);
    assert_eq!(view.kind, "orbit");
    let mut scene = view.apply(&base);
    scene.output.width = 320;
    scene.output.height = 180;
    let mut reference_scene = scene.clone();
    reference_scene.quality.steps = FAR_REFERENCE_STEPS;
    let brute = renderer.render(&reference_scene, Method::Brute, &RenderOptions::default()).unwrap();
    let refined = renderer.render(&scene, Method::Volsky, &RenderOptions::default()).unwrap();
    scene.quality.pixel_refinement_threshold = 0.0;
    let plain = renderer.render(&scene, Method::Volsky, &RenderOptions::default()).unwrap();
    let (a, b) = (plain.stats.samples.unwrap(), refined.stats.samples.unwrap());
    let flip = |f: &Frame| flip_stats(&flip_map(320, 180, &rgba_to_rgb(&brute.ldr), &rgba_to_rgb(&f.ldr)));
    let ((ma, pa), (mb, pb)) = (flip(&plain), flip(&refined));
    eprintln!(
        "pixel refinement: {} -> {} fallback pixels, FLIP mean {ma:.4} -> {mb:.4}, p99 {pa:.4} -> {pb:.4}",
        a.fallback_pixels, b.fallback_pixels
    );
    assert!(b.fallback_pixels > a.fallback_pixels, "{a:?} vs {b:?}");
    assert!(b.fallback_pixels * 5 < 320 * 180, "marches under a fifth of the pixels: {b:?}");
    // Lavapipe measured 1849 -> 3074 fallback pixels, mean 0.0074 -> 0.0041
    // and p99 0.1066 -> 0.0212.
    assert!(pb <= 0.6 * pa && mb < ma, "FLIP mean {ma} -> {mb}, p99 {pa} -> {pb}");
}

/// Auto exposure (the default): the exposure pass's log-average luminance
/// and EV100 equal its CPU twin's on the frame's own HDR image, the display
/// image is that HDR at that exposure, the metered EV100 falls as the sun
/// sets, and a fixed factor and a camera's EV100 pass through.
#[test]
fn exposure_pass_meters_the_frame_like_its_twin() {
    use volsky::params::Exposure;
    use volsky::reference::tonemap::{display_encode, exposure_from_ev100, log_average_luminance, resolve_exposure};
    let Some(ctx) = gpu() else { return };
    let mut renderer = Renderer::new(&ctx);
    let mut scene = small_scene(160, 90);
    let mut last_ev = f64::INFINITY;
    let modes = [
        (60.0, None, None),
        (6.0, None, None),
        (1.0, None, None),
        (-3.0, None, None),
        (6.0, Some(7.5), None),
        (6.0, None, Some(14.0)),
    ];
    for (elevation, fixed, ev100) in modes {
        scene.sun.elevation_deg = elevation;
        scene.output.exposure = fixed;
        scene.output.exposure_ev100 = ev100;
        let frame = renderer.render(&scene, Method::Brute, &RenderOptions::default()).unwrap();
        let pixels = || frame.hdr.chunks(4).map(|p| [p[0] as f64, p[1] as f64, p[2] as f64]);
        let cpu = resolve_exposure(scene.output.exposure_mode(), log_average_luminance(pixels()));
        let gpu = frame.exposure;
        eprintln!("sun {elevation} {:?}: gpu {gpu:?}, cpu {cpu:?}", scene.output.exposure_mode());
        // f32 sums of 14 400 logarithms: 1e-4 relative.
        assert!((gpu.log_average_luminance / cpu.log_average_luminance - 1.0).abs() < 1e-4, "{gpu:?} vs {cpu:?}");
        assert!((gpu.ev100 - cpu.ev100).abs() < 1e-3 && (gpu.exposure / cpu.exposure - 1.0).abs() < 1e-3);
        match scene.output.exposure_mode() {
            Exposure::Auto { .. } => {
                assert!(gpu.ev100 < last_ev, "sun {elevation}: EV100 {} after {last_ev}", gpu.ev100);
                last_ev = gpu.ev100;
            }
            Exposure::Fixed(k) => assert!((gpu.exposure / k - 1.0).abs() < 1e-6, "{gpu:?}"),
            Exposure::Ev100(ev) => {
                assert!((gpu.ev100 - ev).abs() < 1e-4 && (gpu.exposure / exposure_from_ev100(ev) - 1.0).abs() < 1e-5)
            }
        }
        // The tone-map pass: the HDR at the exposure, within an 8-bit step.
        for (p, d) in pixels().zip(frame.ldr.chunks(4)) {
            let e = display_encode(p, gpu.exposure, scene.output.tonemap);
            for k in 0..3 {
                assert!((e[k] * 255.0 - d[k] as f64).abs() <= 1.0, "{p:?}: {e:?} vs {d:?}");
            }
        }
    }
}

/// With the default (auto) exposure, noon, sunset (sun 1 degree up) and
/// dusk (3 degrees under) from the default camera and from 200 m above the
/// ground neither wash out nor go black: the display image's mean lies in
/// the middle of the range and most pixels are neither clipped nor black.
/// At the old fixed exposure of 12, noon's mean was 206 to 211 of 255 and
/// dusk's 18 to 22 (lavapipe): the "washes out noon and buries dusk";
/// auto exposure gave 95 to 118 for all six.
#[test]
fn auto_exposure_keeps_noon_sunset_and_dusk_visible() {
    let Some(ctx) = gpu() else { return };
    let mut renderer = Renderer::new(&ctx);
    for agl in [None, Some(200.0)] {
        for elevation in [60.0, 1.0, -3.0] {
            let mut scene = Scene::default_scene();
            scene.output.width = 160;
            scene.output.height = 90;
            scene.quality.steps = 64;
            scene.camera.agl_m = agl;
            scene.sun.elevation_deg = elevation;
            let frame = renderer.render(&scene, Method::Brute, &RenderOptions::default()).unwrap();
            let mean_value = |ldr: &[u8]| {
                ldr.chunks(4).map(|p| (p[0] as f64 + p[1] as f64 + p[2] as f64) / 3.0).sum::<f64>()
                    / (ldr.len() / 4) as f64
            };
            let mean = mean_value(&frame.ldr);
            let mid = frame.ldr.chunks(4).filter(|p| p[..3].iter().any(|&c| (16..240).contains(&c))).count() as f64
                / (frame.ldr.len() / 4) as f64;
            scene.output.set_fixed_exposure(12.0);
            let fixed = mean_value(&renderer.render(&scene, Method::Brute, &RenderOptions::default()).unwrap().ldr);
            eprintln!(
                "agl {agl:?} sun {elevation}: EV100 {:.2}, mean {mean:.1}, mid-tone share {mid:.2}; at exposure 12 mean {fixed:.1}",
                frame.exposure.ev100
            );
            assert!((60.0..170.0).contains(&mean), "agl {agl:?} sun {elevation}: mean display value {mean:.1}");
            assert!(mid > 0.8, "agl {agl:?} sun {elevation}: {mid:.2} of pixels in mid-tones");
            if elevation < 0.0 {
                assert!(fixed < 30.0, "dusk at exposure 12 is no longer dark ({fixed:.1}): revisit this test");
            }
            if elevation > 45.0 {
                assert!(fixed > 190.0, "noon at exposure 12 is no longer washed out ({fixed:.1}): revisit this test");
            }
        }
    }
}

/// A view from above the terrain with sky in most of the frame, for the
/// sky-view table's tests: (name, scene) at `width` x `height`.
fn sky_view_cases(width: u32, height: u32) -> Vec<(&'static str, Scene)> {
    let view = |z: f64, pitch: f64, elevation: f64, azimuth: f64| {
        let mut s = default_scene();
        s.output.width = width;
        s.output.height = height;
        s.camera.position_m = [0.0, -17_000.0, z];
        s.camera.pitch_deg = pitch;
        s.sun.elevation_deg = elevation;
        s.sun.azimuth_deg = azimuth;
        s
    };
    vec![
        ("6km_side_sun", view(6_000.0, 4.0, 20.0, 60.0)),
        ("12km_low_sun_behind", view(12_000.0, 10.0, 5.0, 200.0)),
        ("3km_high_sun", view(3_000.0, 8.0, 45.0, 300.0)),
        ("40km_into_sun", view(40_000.0, -5.0, 2.0, 10.0)),
    ]
}

/// The GPU's sky-view table against its CPU twin (f64, on the GPU's own
/// atmosphere tables) on a grid of its texels: within 1e-3 (relative, with
/// a floor of 1e-3 of the brightest texel's value). lavapipe measured 2.0e-5
/// at worst over the four views. (When the GPU still worked the table's
/// frame out in f32, asin(R / r) put the rows next to the horizon up to
/// 3.9e-2 off; the frame now comes from Rust in f64.)
#[test]
fn sky_view_table_matches_its_cpu_twin() {
    use volsky::far::sky_view::{sky_view_texel, SKY_VIEW_LUT_HEIGHT, SKY_VIEW_LUT_WIDTH};
    let Some(ctx) = gpu() else { return };
    let mut renderer = Renderer::new(&ctx);
    // The GPU's own atmosphere tables, read back: the twin then checks the
    // table's integral and mapping, not the tables' build (near the
    // planet's shadow a grazing ray amplifies their 1e-4 differences).
    let atm = Atmosphere::default();
    let probe = Probe::new(&ctx, &atm).unwrap();
    let tables = gpu_tables(&ctx, &probe, &atm);
    for (name, scene) in sky_view_cases(160, 90) {
        let frame = renderer.render(&scene, Method::Volsky, &RenderOptions::default()).unwrap();
        assert!(frame.stats.samples.unwrap().sky_view_texels > 0, "{name}: the table was not built");
        let lut = renderer.read_sky_view_lut().unwrap();
        let texel = |i: u32, j: u32| {
            let k = 4 * (j * SKY_VIEW_LUT_WIDTH + i) as usize;
            DVec3::new(lut[k] as f64, lut[k + 1] as f64, lut[k + 2] as f64)
        };
        let brightest = (0..SKY_VIEW_LUT_WIDTH * SKY_VIEW_LUT_HEIGHT)
            .map(|n| texel(n % SKY_VIEW_LUT_WIDTH, n / SKY_VIEW_LUT_WIDTH).max_element())
            .fold(0.0, f64::max);
        let mut worst: f64 = 0.0;
        for i in (0..SKY_VIEW_LUT_WIDTH).step_by(23) {
            for j in [0, 1, 2, 5, 11, 30, 64, 100, SKY_VIEW_LUT_HEIGHT - 1] {
                let cpu = sky_view_texel(
                    &scene.atmosphere,
                    &tables,
                    frame.setup.planet_center,
                    frame.setup.sun_direction,
                    (i, j),
                );
                let gpu = texel(i, j);
                let error = ((gpu - cpu).abs() / (cpu.abs() + DVec3::splat(1e-3 * brightest))).max_element();
                worst = worst.max(error);
                assert!(error < 1e-3, "{name} texel ({i}, {j}): gpu {gpu:?} cpu {cpu:?}");
            }
        }
        eprintln!("{name}: worst relative error {worst:.2e}");
    }
}

/// The sky-view table serves the sky rays that no terrain shadow can reach
/// at the marched sky's quality: over four views from above the terrain at
/// 320x180, volsky's mean FLIP against 512-step brute force with the table
/// is within 0.0006 of its FLIP without it, while the rays it marches fall
/// by 46 to 61 %. lavapipe measured, with and without: 6 km 0.00375 and
/// 0.00400, 12 km 0.00290 and 0.00253, 3 km 0.00230 and 0.00218, 40 km
/// 0.00376 and 0.00329 (the bound is the worst difference, 0.00047, and a
/// margin for other adapters).
/// Where a shadow could reach (a camera below the peaks, a sun under the
/// horizon) the table is neither built nor used.
#[test]
fn sky_view_table_serves_the_sky_at_the_marched_quality() {
    let Some(ctx) = gpu() else { return };
    let mut renderer = Renderer::new(&ctx);
    for (name, scene) in sky_view_cases(320, 180) {
        let mut reference = scene.clone();
        reference.quality.steps = 512;
        let reference = renderer.render(&reference, Method::Brute, &RenderOptions::default()).unwrap();
        let with_table = renderer.render(&scene, Method::Volsky, &RenderOptions::default()).unwrap();
        let mut marched = scene.clone();
        marched.quality.sky_view_table = false;
        let without = renderer.render(&marched, Method::Volsky, &RenderOptions::default()).unwrap();
        let flip = |f: &Frame| flip_stats(&flip_map(320, 180, &rgba_to_rgb(&reference.ldr), &rgba_to_rgb(&f.ldr))).0;
        let (a, b) = (flip(&with_table), flip(&without));
        let (sa, sb) = (with_table.stats.samples.unwrap(), without.stats.samples.unwrap());
        eprintln!(
            "{name}: FLIP {a:.5} with the table, {b:.5} without; rays marched {} -> {}, sky-view pixels {}, samples {}",
            sb.ray_marched + sb.fallback_pixels,
            sa.ray_marched + sa.fallback_pixels,
            sa.sky_view_pixels,
            sa.sky_view_samples
        );
        assert!(a <= b + 0.0006, "{name}: FLIP {a:.5} with the sky-view table, {b:.5} without");
        assert!(sa.sky_view_pixels > 320 * 180 / 10, "{name}: {sa:?}");
        assert!(sa.ray_marched < sb.ray_marched, "{name}: {sa:?} vs {sb:?}");
        assert_eq!((sb.sky_view_pixels, sb.sky_view_samples, sb.sky_view_texels), (0, 0, 0));
    }
    let mut below_peaks = default_scene();
    below_peaks.output.width = 160;
    below_peaks.output.height = 90;
    let mut night = sky_view_cases(160, 90).remove(0).1;
    night.sun.elevation_deg = -2.0;
    for (name, scene) in [("below the peaks", below_peaks), ("sun under the horizon", night)] {
        let s = renderer.render(&scene, Method::Volsky, &RenderOptions::default()).unwrap().stats.samples.unwrap();
        assert_eq!((s.sky_view_pixels, s.sky_view_samples, s.sky_view_texels), (0, 0, 0), "{name}");
    }
}

/// After warm-up, a frame at an unchanged size creates no buffers, textures
/// or bind groups: every pass keeps its bind groups, and the uniforms are
/// written into buffers made once. Counted through the context, over new
/// views and suns, both methods, a debug view and a new atmosphere (which
/// rebuilds the tables). A new size then does create (so the count sees).
#[test]
fn frames_after_warm_up_create_nothing() {
    let Some(ctx) = gpu() else { return };
    let mut renderer = Renderer::new(&ctx);
    let mut scene = small_scene(160, 90);
    let plain = RenderOptions::default();
    let debug = RenderOptions { debug: volsky::far::DebugView::Epipolar, ..Default::default() };
    for (method, options) in [(Method::Volsky, &plain), (Method::Brute, &plain), (Method::Volsky, &debug)] {
        renderer.render(&scene, method, options).unwrap();
    }
    let warm = ctx.allocations();
    for (yaw, sun) in [(40.0, 20.0), (200.0, 3.0), (300.0, 60.0)] {
        scene.camera.yaw_deg = yaw;
        scene.sun.elevation_deg = sun;
        for (method, options) in [(Method::Volsky, &plain), (Method::Brute, &plain), (Method::Volsky, &debug)] {
            let frame = renderer.render(&scene, method, options).unwrap();
            assert!(frame.hdr.iter().all(|v| v.is_finite()));
            assert_eq!(ctx.allocations(), warm, "{} at yaw {yaw}, sun {sun} created resources", method.name());
        }
    }
    scene.atmosphere.mie_scattering = scene.atmosphere.mie_scattering.map(|m| m * 2.0);
    scene.atmosphere.mie_extinction = scene.atmosphere.mie_extinction.map(|m| m * 2.0);
    renderer.render(&scene, Method::Volsky, &plain).unwrap();
    assert_eq!(ctx.allocations(), warm, "a new atmosphere created resources");
    scene.output.width = 200;
    renderer.render(&scene, Method::Volsky, &plain).unwrap();
    let resized = ctx.allocations();
    assert!(resized.textures > warm.textures && resized.bind_groups > warm.bind_groups, "{resized:?} vs {warm:?}");
}

/// common::unwarp's blend on the GPU against its twin far::unwarp over
/// random cases: weights, sky and surface samples and pixels, the carry,
/// the horizon band and each decision (blended, nearer slice alone, outside,
/// fallback). A decision can differ between f32 and f64 only where a
/// quantity sits within rounding of its threshold, which random values hit
/// about once in 10^5 cases; at most 2 of the 4096 may differ.
#[test]
fn gpu_unwarp_blend_matches_its_twin() {
    use volsky::far::unwarp::{blend_unwarp_samples, UnwarpDecision, UnwarpPixel, UnwarpSample};
    let Some(ctx) = gpu() else { return };
    let probe = Probe::new(&ctx, &Atmosphere::default()).unwrap();
    let mut rng = volsky::rng::SplitMix64(7);
    let mut u = || -> f64 { rng.next_f64() };
    let (mut rows, mut cpu) = (Vec::new(), Vec::new());
    let rows_per_case = volsky::probe::PROBE_UNWARP_ROWS as usize;
    for _ in 0..4096 {
        let pixel_surface = if u() < 0.5 { 1.0 } else { 0.0 };
        let log_length = 5.0 + 6.0 * u();
        let cutoff = 2.0 * (1.0 + 0.05 + 0.2 * u()).ln();
        let w_slice0 = if u() < 0.15 { 0.0 } else { u() };
        let mut samples = [UnwarpSample::default(); 4];
        for (k, s) in samples.iter_mut().enumerate() {
            let side = (k / 2) as u32;
            let t = DVec3::new(-2.0 * u(), -2.0 * u(), -2.0 * u());
            *s = UnwarpSample {
                inscatter: DVec3::new(u(), u(), u()) * 0.1 * (1.0 + 3.0 * u()),
                level: (4.0 * u()).floor(),
                transmittance: t,
                surface: if u() < 0.85 { pixel_surface } else { 1.0 - pixel_surface },
                log_length: log_length + cutoff * (2.4 * u() - 1.2),
                w_slice: if side == 0 { w_slice0 } else { 1.0 - w_slice0 },
                w_sample: if u() < 0.1 { 0.0 } else { u() },
                side,
            };
        }
        let p = UnwarpPixel {
            log_length,
            surface: pixel_surface,
            transmittance: DVec3::new(u(), u(), u()),
            cutoff,
            refinement_threshold: if u() < 0.2 { 0.0 } else { 0.5 * u() },
            near_side: (u() < 0.5) as u32,
            near_horizon: u() < 0.1,
            outside: u() < 0.2,
        };
        for s in &samples {
            let f = |v: DVec3| [v.x as f32, v.y as f32, v.z as f32];
            let (a, b) = (f(s.inscatter), f(s.transmittance));
            rows.push([a[0], a[1], a[2], s.level as f32]);
            rows.push([b[0], b[1], b[2], s.surface as f32]);
            rows.push([s.log_length as f32, s.w_slice as f32, s.w_sample as f32, s.side as f32]);
        }
        rows.push([p.log_length as f32, p.surface as f32, p.cutoff as f32, p.refinement_threshold as f32]);
        let t = p.transmittance.as_vec3();
        rows.push([t.x, t.y, t.z, p.near_side as f32]);
        rows.push([p.near_horizon as u32 as f32, p.outside as u32 as f32, 0.0, 0.0]);
        rows.push([0.0; 4]);
        assert_eq!(rows.len() % rows_per_case, 0);
        cpu.push(blend_unwarp_samples(&p, &samples));
    }
    let gpu = probe.unwarp(&rows).unwrap();
    let per_case = volsky::probe::PROBE_UNWARP_OUTPUTS as usize;
    let (mut differ, mut seen) = (0, [0usize; 4]);
    for (i, c) in cpu.iter().enumerate() {
        let g = &gpu[i * per_case..(i + 1) * per_case];
        if g[7] as u32 != c.decision as u32 {
            differ += 1;
            continue;
        }
        seen[c.decision as usize] += 1;
        let values = [
            c.inscatter.x,
            c.inscatter.y,
            c.inscatter.z,
            c.level,
            c.transmittance.x,
            c.transmittance.y,
            c.transmittance.z,
        ];
        for (k, v) in values.iter().enumerate() {
            // f32: the log-length difference of two ~10-magnitude logs carries
            // ~1e-6 into a depth weight, which near the cutoff is itself small.
            assert!(close(g[k], *v, 1e-3, 1e-6), "case {i} ({:?}) value {k}: GPU {} CPU {v}", c.decision, g[k]);
        }
    }
    assert!(differ <= 2, "{differ} decisions differ");
    for d in [UnwarpDecision::Blended, UnwarpDecision::NearSlice, UnwarpDecision::Outside, UnwarpDecision::Fallback] {
        assert!(seen[d as usize] >= 20, "decision {d:?} came up {} times: {seen:?}", seen[d as usize]);
    }
    eprintln!("unwarp decisions (blended, near slice, outside, fallback): {seen:?}; {differ} differ");
}

/// common::refinement's tests on the GPU against their twin
/// far::refinement over random cases: log lengths near and across the
/// threshold and invalid ones, in-scattering pairs, initial samples. A
/// verdict can differ between f32 and f64 only within rounding of the
/// threshold, which random values hit about once in 10^5 cases; at most 2
/// of the 8192 may differ, and both verdicts must come up often.
#[test]
fn gpu_refinement_tests_match_their_twin() {
    use volsky::far::refinement::{
        is_depth_break, is_initial_sample, is_inscatter_break, is_valid_log_length, REFINE_INVALID_LOG_LENGTH,
    };
    let Some(ctx) = gpu() else { return };
    let probe = Probe::new(&ctx, &Atmosphere::default()).unwrap();
    let mut rng = volsky::rng::SplitMix64(11);
    let mut u = || -> f64 { rng.next_f64() };
    let (mut rows, mut cpu) = (Vec::new(), Vec::new());
    for _ in 0..8192 {
        let t = (1.0 + 0.02 + 0.3 * u()).ln();
        let a = if u() < 0.1 { REFINE_INVALID_LOG_LENGTH } else { 3.0 + 8.0 * u() };
        let b = if u() < 0.1 { REFINE_INVALID_LOG_LENGTH } else { a + t * (4.0 * u() - 2.0) };
        let b = if a == REFINE_INVALID_LOG_LENGTH && u() < 0.5 { REFINE_INVALID_LOG_LENGTH } else { b };
        let ca = DVec3::new(u(), u(), u()) * 10f64.powf(4.0 * u() - 3.0);
        let cb = if u() < 0.05 { DVec3::ZERO } else { ca * (1.0 + t * (4.0 * u() - 2.0)) };
        let (n, step) = (2 + (1000.0 * u()) as u32, 1 + (16.0 * u()) as u32);
        let k = (n as f64 * u()) as u32;
        let f = |v: DVec3| [v.x as f32, v.y as f32, v.z as f32];
        rows.push([a as f32, b as f32, t as f32, k as f32]);
        rows.push([f(ca)[0], f(ca)[1], f(ca)[2], n as f32]);
        rows.push([f(cb)[0], f(cb)[1], f(cb)[2], step as f32]);
        // The twin on the f32 inputs the GPU sees.
        let (a32, b32, t32) = (a as f32 as f64, b as f32 as f64, t as f32 as f64);
        let (ca32, cb32) = (f(ca).map(f64::from), f(cb).map(f64::from));
        cpu.push([
            is_depth_break(a32, b32, t32),
            is_inscatter_break(DVec3::from_array(ca32), DVec3::from_array(cb32), t32),
            is_initial_sample(k, n, step),
            is_valid_log_length(a32),
        ]);
    }
    let gpu = probe.refinement(&rows).unwrap();
    let per_case = volsky::probe::PROBE_REFINEMENT_OUTPUTS as usize;
    let mut differ = [0usize; 4];
    let mut trues = [0usize; 4];
    for (i, c) in cpu.iter().enumerate() {
        for (j, &v) in c.iter().enumerate() {
            trues[j] += v as usize;
            if (gpu[i * per_case + j] == 1.0) != v {
                differ[j] += 1;
            }
        }
    }
    assert_eq!(differ[2] + differ[3], 0, "initial-sample or validity verdicts differ: {differ:?}");
    assert!(differ[0] + differ[1] <= 2, "break verdicts differ: {differ:?}");
    for (j, &n) in trues.iter().enumerate() {
        assert!((400..=8192 - 400).contains(&n), "verdict {j} is true {n} times of 8192: {trues:?}");
    }
    eprintln!("refinement verdicts true (depth, in-scattering, initial, valid): {trues:?}; differ {differ:?}");
}

/// An interactive viewer's frames (RenderOptions::reuse_unchanged): a frame
/// whose camera and sun have not moved skips the sun's shadow map and the
/// far level's trees and gives the same image; a new sun draws both again.
/// With keep_images_on_gpu the frame reads no image back, and
/// Renderer::display_texture holds the display image.
#[test]
fn still_frames_reuse_the_shadow_map_and_the_trees() {
    let Some(ctx) = gpu() else { return };
    let mut renderer = Renderer::new(&ctx);
    let mut scene = small_scene(160, 90);
    let full = renderer.render(&scene, Method::Volsky, &RenderOptions::default()).unwrap();
    let reuse = RenderOptions { reuse_unchanged: true, ..Default::default() };
    let still = renderer.render(&scene, Method::Volsky, &reuse).unwrap();
    let built = |f: &Frame| f.stats.samples.unwrap().tree_build_fetches;
    let ran = |f: &Frame, pass: &str| f.stats.passes.iter().any(|(n, _)| n == pass);
    assert!(built(&full) > 0);
    assert_eq!(built(&still), 0, "the trees were built again");
    assert_eq!(still.ldr, full.ldr, "the still frame differs");
    assert!(ctx.timestamps, "this test reads the pass list from timestamp queries (lavapipe has them)");
    assert!(ran(&full, "shadow_map") && ran(&full, "minmax_tree"));
    assert!(!ran(&still, "shadow_map") && !ran(&still, "minmax_tree"), "{:?}", still.stats.passes);

    let kept = RenderOptions { keep_images_on_gpu: true, ..reuse.clone() };
    let frame = renderer.render(&scene, Method::Volsky, &kept).unwrap();
    assert!(frame.hdr.is_empty() && frame.ldr.is_empty());
    let texture = renderer.display_texture().expect("a frame was rendered");
    let r = volsky::gpu::Readback::new(&ctx, "display", texture.width(), texture.height(), 4);
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    r.copy_from(&mut encoder, texture, wgpu::TextureAspect::All);
    ctx.queue.submit([encoder.finish()]);
    assert_eq!(r.read(&ctx).unwrap(), full.ldr, "the display texture differs from the read-back image");

    scene.sun.elevation_deg += 5.0;
    let moved = renderer.render(&scene, Method::Volsky, &reuse).unwrap();
    assert!(built(&moved) > 0 && ran(&moved, "shadow_map"), "a new sun must redraw: {:?}", moved.stats.passes);
    let fresh = Renderer::new(&ctx).render(&scene, Method::Volsky, &RenderOptions::default()).unwrap();
    assert_eq!(moved.ldr, fresh.ldr, "the redrawn frame differs from a fresh renderer's");
}

/// Parameter blocks bound as read-only storage buffers (what the viewer
/// uses on lavapipe, ParameterBinding) give the image of uniform buffers:
/// the same bytes read by the same shaders, for brute force and volsky, on
/// the default view and on airport-dusk's fog, lights and near level.
#[test]
fn storage_parameter_blocks_give_the_uniform_image() {
    use volsky::gpu::ParameterBinding;
    let Some(ctx) = gpu() else { return };
    let mut storage_ctx = ctx.clone();
    storage_ctx.parameter_binding = ParameterBinding::Storage;
    let mut dusk = Scene::named_or_file("airport-dusk").unwrap();
    (dusk.output.width, dusk.output.height) = (160, 90);
    dusk.quality.steps = 64;
    let small = small_scene(160, 90);
    let cases = [
        ("default", &small, Method::Volsky),
        ("default", &small, Method::Brute),
        ("airport-dusk", &dusk, Method::Volsky),
    ];
    for (name, scene, method) in cases {
        let uniform = Renderer::new(&ctx).render(scene, method, &RenderOptions::default()).unwrap();
        let storage = Renderer::new(&storage_ctx).render(scene, method, &RenderOptions::default()).unwrap();
        assert_eq!(storage.hdr.len(), uniform.hdr.len());
        assert!(storage.hdr.iter().all(|v| v.is_finite()), "{name} {method:?}: a non-finite value");
        let worst =
            storage.hdr.iter().zip(&uniform.hdr).map(|(a, b)| (a - b).abs() / b.abs().max(1e-6)).fold(0.0f32, f32::max);
        // Measured 0 on lavapipe (bit-identical); the margin is for a GPU
        // compiler that schedules the two kinds of load differently.
        assert!(worst <= 1e-5, "{name} {method:?}: storage differs from uniform by up to {worst} (relative)");
    }
}

/// The atmosphere's table reads (common::table_count, WorkCounts::table_texels)
/// are counted per lookup. Each march step reads one bilinear lookup of the
/// optical depth table (the sun's transmittance, 4 texels) and, with
/// multiple scattering, three of its table's tiles (12). Brute force reads
/// them at every step of every pixel; ali2016 at every step of every
/// low-resolution ray, plus each full-resolution pixel's own transmittance
/// in the upsampling (two optical-depth lookups, 8 texels); engelhardt2010 at every step of every
/// marched ray, plus two optical-depth lookups (8 texels) for each marched
/// sample's transmittance in the march, each sample's with a source in the
/// interpolation, and each pixel's own in the unwarp: exact counts. volsky
/// skips the sun's lookup in shadowed steps and stops where the ray is
/// opaque, so engelhardt2010's count with volsky's far steps bounds it,
/// plus the air's source that volsky's interpolation reads at the
/// interpolated samples on surfaces (far/interpolate.wgsl).
#[test]
fn table_reads_are_counted_per_lookup() {
    let Some(ctx) = gpu() else { return };
    let mut renderer = Renderer::new(&ctx);
    let options = RenderOptions::default();
    let mut scene = small_scene(160, 90);
    scene.quality.steps = 8;
    let pixels = 160u64 * 90;
    let brute = renderer.render(&scene, Method::Brute, &options).unwrap().stats.work;
    assert_eq!(brute.table_texels, pixels * 8 * 16, "{brute:?}");
    assert_eq!(brute.table_bytes(), brute.table_texels * volsky::frame::TABLE_TEXEL_BYTES);
    assert_eq!(volsky::gpu::TABLE_FORMAT.block_copy_size(None), Some(volsky::frame::TABLE_TEXEL_BYTES as u32));
    let mut single = scene.clone();
    single.atmosphere.multiple_scattering = false;
    let brute_single = renderer.render(&single, Method::Brute, &options).unwrap().stats.work;
    assert_eq!(brute_single.table_texels, pixels * 8 * 4, "{brute_single:?}");
    let ali = renderer.render(&scene, Method::Ali2016, &options).unwrap().stats.work;
    assert_eq!(ali.table_texels, ali.rays_marched * 8 * 16 + 8 * pixels, "{ali:?}");

    let far_count = |steps: u64, s: &volsky::far::SampleStats| {
        16 * steps * (s.ray_marched + s.fallback_pixels)
            + 8 * s.ray_marched
            + 8 * (s.ray_marched + s.interpolated)
            + 8 * pixels
    };
    scene.quality.steps = 32;
    let e = renderer.render(&scene, Method::Engelhardt2010, &options).unwrap().stats;
    let s = e.samples.expect("an epipolar method has sample stats");
    assert_eq!(e.work.table_texels, far_count(32, &s), "{:?} {s:?}", e.work);
    let v = renderer.render(&scene, Method::Volsky, &options).unwrap().stats;
    let s = v.samples.expect("volsky has sample stats");
    assert_eq!(s.sky_view_texels, 0, "the default view has no sky-view table to build");
    // volsky's march reads the sun's transmittance (4 texels) at each step
    // and the multiple-scattering table (12) at the start and at each
    // FAR_MS_STRIDE steps' middle and end (far::march); engelhardt2010
    // marches brute force's integrator, 16 texels a step. volsky's
    // interpolation also reads the air's source (16 texels) at each
    // interpolated sample that ends on a surface.
    let steps = scene.quality.far_steps as u64;
    let strided = 4 * steps + 12 * (2 * steps.div_ceil(volsky::constants::FAR_MS_STRIDE as u64) + 1);
    let upper = far_count(steps, &s) - (16 * steps - strided) * (s.ray_marched + s.fallback_pixels)
        + 16 * s.interpolated
        + 4 * (s.sky_view_samples + s.sky_view_pixels);
    let lower = 8 * (s.ray_marched + s.interpolated) + 8 * pixels;
    assert!((lower..=upper).contains(&v.work.table_texels), "{:?}: not in {lower}..={upper}", v.work);
}

/// A frame's table reads pass 2^32 texels (brute force at 4096 steps: at
/// 352 x 198, 4.57e9), so the count carries into its high word. The one
/// test above the 320 x 180 of the others: 320 x 180 at the 4096-step limit
/// reads 3.8e9 texels, short of 2^32.
#[test]
fn table_reads_count_past_two_to_the_32() {
    let Some(ctx) = gpu() else { return };
    let mut scene = small_scene(352, 198);
    scene.quality.steps = 4096;
    let work = Renderer::new(&ctx).render(&scene, Method::Brute, &RenderOptions::default()).unwrap().stats.work;
    assert_eq!(work.table_texels, 352 * 198 * 4096 * 16, "{work:?}");
    assert!(work.table_texels > u32::MAX as u64);
}

/// ali2016 on the GPU against its CPU twin (reference::ali): brute force's
/// march at each 4 x 4 block's centre with the soft shadows
/// (common::soft_shadow, twin reference::shadow::soft_shadow_visibility),
/// the joint bilateral upsampling guided by the rays' lengths
/// (ali_upsample.wgsl) and the composite, with the GPU's shadow map and the
/// same steps, on the default view and at sunset.
#[test]
fn gpu_ali2016_matches_its_cpu_twin() {
    let Some(ctx) = gpu() else { return };
    let mut renderer = Renderer::new(&ctx);
    for (name, scene) in twin_cases() {
        let options = RenderOptions { read_shadow_map: true, ..Default::default() };
        let ali = renderer.render(&scene, Method::Ali2016, &options).unwrap();
        let reference = volsky::reference::ali::render_ali(
            &scene,
            &ali.setup,
            renderer.heightfield().unwrap(),
            &AtmosphereTables::build(&scene.atmosphere),
            &shadow_map_of(&ali, &scene),
            scene.quality.steps,
        );
        // Beside what brute force's twin test leaves, the upsampling's
        // weights where a ray's length differs between the two by a rounding.
        assert_matches_twin(&ctx, &format!("ali_vs_cpu_{name}"), name, &ali.ldr, &reference.to_ldr(&ali.setup));
    }
}

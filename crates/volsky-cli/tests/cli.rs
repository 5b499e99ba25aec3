//! The `volsky` binary as users and scripts see it: exit codes, messages,
//! JSON shapes. Tests that need a GPU fail in CI without one (see gpu()).

use std::path::PathBuf;
use std::process::{Command, Output};

fn volsky(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_volsky")).args(args).output().expect("volsky runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn tmp(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("cli");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// True when a GPU test may run; false (skip) only off CI without an adapter.
fn gpu() -> bool {
    let ok = volsky::Context::new().is_ok();
    if !ok {
        if std::env::var_os("CI").is_some() || std::env::var_os("VOLSKY_REQUIRE_GPU").is_some() {
            panic!("no GPU adapter, and CI/VOLSKY_REQUIRE_GPU forbids skipping");
        }
        eprintln!("SKIPPED: no GPU adapter");
    }
    ok
}

/// Exit code 2 and a message naming the field, its value and the allowed range.
fn assert_bad_input(args: &[&str], field: &str) {
    let o = volsky(args);
    let msg = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {msg}");
    assert!(msg.contains(field), "{args:?}: message should name {field}: {msg}");
    assert!(!msg.contains("panicked"), "{msg}");
}

#[test]
fn bad_flags_exit_2_naming_the_field() {
    assert_bad_input(&["render", "--width", "0"], "output.width");
    assert_bad_input(&["render", "--width", "99999"], "output.width");
    assert_bad_input(&["render", "--sun-elevation-deg", "95"], "sun.elevation_deg");
    assert_bad_input(&["render", "--sun-azimuth-deg", "nan"], "sun.azimuth_deg");
    assert_bad_input(&["render", "--camera-pos", "1,2"], "--camera-pos");
    assert_bad_input(&["render", "--camera-pos", "0,0,-50"], "camera.position_m");
    // A leading minus is a coordinate, not a flag.
    assert_bad_input(&["render", "--camera-pos", "-1,2"], "--camera-pos");
    assert_bad_input(&["render", "--camera-pos", "-100,0,-50"], "camera.position_m");
    assert_bad_input(&["render", "--camera-pitch-deg", "-100"], "camera.pitch_deg");
    assert_bad_input(&["render", "--fov-deg", "180"], "camera.fov_y_deg");
    assert_bad_input(&["render", "--method", "brute", "--steps", "0"], "quality.steps");
    // --steps is brute force's and --far-steps the far level's: each is
    // refused where it would do nothing.
    assert_bad_input(&["render", "--steps", "64"], "--steps");
    assert_bad_input(&["render", "--method", "brute", "--far-steps", "64"], "--far-steps");
    assert_bad_input(&["render", "--far-steps", "0"], "quality.far_steps");
    assert_bad_input(&["render", "--shadow-map-size", "3"], "quality.shadow_map_size");
    assert_bad_input(&["render", "--tonemap", "filmic"], "--tonemap");
    assert_bad_input(&["render", "--camera-roll-deg", "nan"], "camera.roll_deg");
    assert_bad_input(&["bench", "--methods", "brute", "--reference-steps", "64"], "--reference-steps");
    assert_bad_input(&["render", "--exposure", "-1"], "output.exposure");
    assert_bad_input(&["render", "--exposure-ev100", "40"], "output.exposure_ev100");
    assert_bad_input(&["render", "--exposure-compensation-ev", "nan"], "output.exposure_compensation_ev");
    assert_bad_input(&["render", "--exposure", "12", "--exposure-ev100", "14"], "--exposure-ev100");
    assert_bad_input(&["render", "--method", "magic"], "--method");
    assert_bad_input(&["sweep", "--method", "magic"], "--method");
    assert_bad_input(&["render", "--debug", "rays"], "--debug");
    assert_bad_input(&["render", "--width", "64", "--height", "36", "--method", "brute", "--debug", "tree"], "--debug");
    // The froxel view needs a near level, and a slice the grid has.
    assert_bad_input(&["render", "--width", "64", "--height", "36", "--debug", "froxels"], "--debug");
    let fog = ["render", "--scene", "fog-valley", "--width", "64", "--height", "36", "--debug"];
    assert_bad_input(&[&fog[..], &["froxels:64"]].concat(), "--debug");
    assert_bad_input(&[&fog[..], &["froxels:a"]].concat(), "--debug");
    assert_bad_input(&["render", "--slices", "3"], "quality.slices");
    assert_bad_input(&["render", "--samples-per-slice", "4096"], "quality.samples_per_slice");
    assert_bad_input(&["bench", "--methods", "brute,fast"], "`--methods`");
    assert_bad_input(&["bench", "--equal-quality-steps", "8,x"], "--equal-quality-steps");
    assert_bad_input(&["bench", "--frames", "0"], "--frames");
    assert_bad_input(&["render", "--width", "wide"], "--width");
    assert_bad_input(&["probe", "transmittance", "--altitude-m", "-5", "--mu", "0.5"], "--altitude-m");
    assert_bad_input(&["probe", "transmittance", "--altitude-m", "5", "--mu", "1.5"], "--mu");
    assert_bad_input(
        &[
            "probe",
            "sky",
            "--altitude-m",
            "0",
            "--sun-zenith-deg",
            "200",
            "--view-zenith-deg",
            "0",
            "--view-azimuth-deg",
            "0",
        ],
        "--sun-zenith-deg",
    );
    let o = volsky(&["render", "--sun-elevation-deg", "95"]);
    let msg = stderr(&o);
    assert!(msg.contains("95") && msg.contains("-90 ..= 90"), "value and range: {msg}");
}

#[test]
fn bad_scene_files_exit_2() {
    let unknown = tmp("unknown.toml");
    std::fs::write(&unknown, "[camera]\nzoom = 2\n").unwrap();
    assert_bad_input(&["render", "--scene", unknown.to_str().unwrap()], "zoom");
    let malformed = tmp("malformed.toml");
    std::fs::write(&malformed, "[sun\nelevation_deg = 3\n").unwrap();
    assert_bad_input(&["render", "--scene", malformed.to_str().unwrap()], "malformed.toml");
    let out_of_range = tmp("range.toml");
    std::fs::write(&out_of_range, "[atmosphere]\nmie_g = 1.2\n").unwrap();
    assert_bad_input(&["render", "--scene", out_of_range.to_str().unwrap()], "atmosphere.mie_g");
    assert_bad_input(&["render", "--scene", "/nonexistent/scene.toml"], "/nonexistent/scene.toml");
    // An unknown name lists the embedded scenes.
    assert_bad_input(&["render", "--scene", "side-lot"], "side-lit");
    assert_bad_input(&["bench", "--scenes", "default,nowhere"], "nowhere");
}

/// Fog and lights out of range, and what cannot render them yet, exit 2
/// naming the field.
#[test]
fn bad_media_exit_2_naming_the_field() {
    let cases = [
        ("[fog]\ndensity_per_m = -0.1\n", "fog.density_per_m"),
        ("[fog]\nscale_height_m = 0.0\n", "fog.scale_height_m"),
        ("[[fog.volumes]]\nalbedo = 1.5\n", "fog.volumes[0].albedo"),
        ("[[fog.volumes]]\nshape = \"cone\"\n", "cone"),
        ("[[fog.clusters]]\nspheroids = 0\n", "fog.clusters[0].spheroids"),
        ("[[fog.clusters]]\ndensity_per_m = -1.0\n", "fog.clusters[0].density_per_m"),
        ("[[fog.clusters]]\nphase_g = 1.0\n", "fog.clusters[0].phase_g"),
        (
            "[[lights]]\nkind = \"spot\"\nradiant_intensity = [1.0, 1.0, 1.0]\ninner_cone_deg = 40.0\nouter_cone_deg = 30.0\n",
            "lights[0].inner_cone_deg",
        ),
        ("[[lights]]\nposition_m = [nan, 0.0, 10.0]\nintensity_cd = 100.0\n", "lights[0].position_m.x"),
        ("[[lights]]\nrange_m = 100.0\n", "lights[0].radiant_intensity"),
        ("[[lights]]\nintensity_cd = 10.0\nradiant_intensity = [1.0, 1.0, 1.0]\n", "lights[0].intensity_cd"),
        ("[[lights]]\nradiant_intensity = [1.0, -1.0, 1.0]\n", "lights[0].radiant_intensity.g"),
        ("[quality]\nsplit_blend = 1.5\n", "quality.split_blend"),
        ("[quality]\nhalo_froxels = -1.0\n", "quality.halo_froxels"),
        ("[quality]\nspot_shadow_map_size = 32\n", "quality.spot_shadow_map_size"),
        ("[[lights]]\nintensity_cd = 10.0\nshadow = true\n", "lights[0].shadow"),
        (
            "[[lights]]\nkind = \"spot\"\nintensity_cd = 10.0\nshadow = true\nouter_cone_deg = 80.0\n",
            "lights[0].outer_cone_deg",
        ),
    ];
    for (i, (text, field)) in cases.iter().enumerate() {
        let path = tmp(&format!("media_{i}.toml"));
        std::fs::write(&path, text).unwrap();
        assert_bad_input(&["render", "--method", "brute", "--scene", path.to_str().unwrap()], field);
    }
    let shadowed = tmp("many_shadowed_spots.toml");
    let spot = "{ kind = \"spot\", position_m = [0.0, 0.0, 10.0], intensity_cd = 100.0, shadow = true },\n";
    std::fs::write(&shadowed, format!("lights = [\n{}]\n", spot.repeat(9))).unwrap();
    assert_bad_input(&["render", "--method", "brute", "--scene", shadowed.to_str().unwrap()], "lights[8].shadow");
    let many = tmp("many_lights.toml");
    let light = "{ position_m = [0.0, 0.0, 10.0], intensity_cd = 100.0 },\n";
    std::fs::write(&many, format!("lights = [\n{}]\n", light.repeat(1025))).unwrap();
    assert_bad_input(&["render", "--method", "brute", "--scene", many.to_str().unwrap()], "at most 1024 lights");
    assert_bad_input(&["probe", "media", "--from", "0,0,100", "--to", "0,1", "--no-atmosphere"], "--to");
    assert_bad_input(&["render", "--preset", "config9"], "--preset");
    assert_bad_input(&["render", "--split-m", "5"], "quality.split_m");
    assert_bad_input(&["render", "--halo-froxels", "9"], "quality.halo_froxels");
    assert_bad_input(&["probe", "media", "--from", "0,0,-500", "--to", "0,10,100"], "--from");
}

#[test]
fn compare_rejects_missing_and_mismatched_images() {
    assert_bad_input(&["compare", "/nonexistent/a.png", "/nonexistent/b.png"], "/nonexistent/a.png");
    let a = tmp("a.png");
    let b = tmp("b.png");
    image::RgbImage::new(8, 8).save(&a).unwrap();
    image::RgbImage::new(9, 8).save(&b).unwrap();
    assert_bad_input(&["compare", a.to_str().unwrap(), b.to_str().unwrap()], "9x8");
    let not_image = tmp("not_image.png");
    std::fs::write(&not_image, "hello").unwrap();
    assert_bad_input(&["compare", not_image.to_str().unwrap(), a.to_str().unwrap()], "not_image.png");
}

#[test]
fn render_writes_images_and_stats() {
    if !gpu() {
        return;
    }
    let png = tmp("r.png");
    let exr = tmp("r.exr");
    let stats = tmp("r.json");
    let o = volsky(&[
        "render",
        "--width",
        "160",
        "--height",
        "90",
        "-o",
        png.to_str().unwrap(),
        "--exr",
        exr.to_str().unwrap(),
        "--stats-json",
        stats.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let img = image::open(&png).unwrap();
    assert_eq!((img.width(), img.height()), (160, 90));
    let hdr = image::open(&exr).unwrap().to_rgb32f();
    assert!(hdr.pixels().all(|p| p.0.iter().all(|c| c.is_finite() && *c >= 0.0)));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    for key in ["adapter", "width", "height", "method", "passes", "total_ms"] {
        assert!(v.get(key).is_some(), "stats JSON lacks {key}: {v}");
    }
    assert_eq!(v["width"], 160);
    assert_eq!(v["method"], "volsky", "volsky is the default method");
    for key in [
        "ray_marched",
        "interpolated",
        "fallback_pixels",
        "tree_nodes_visited",
        "shadow_map_fetches",
        "brute_force_shadow_map_fetches",
    ] {
        assert!(v["samples"].get(key).is_some(), "stats JSON lacks samples.{key}: {v}");
    }
    assert!(v["total_ms"].as_f64().unwrap() > 0.0);
    // The default is auto exposure: metered, and the message says so.
    let ev100 = v["exposure"]["ev100"].as_f64().unwrap();
    assert!((5.0..18.0).contains(&ev100), "{v}");
    assert!(v["exposure"]["log_average_luminance"].as_f64().unwrap() > 0.0, "{v}");
    assert!(stderr(&o).contains("auto exposure EV100"), "{}", stderr(&o));

    // compare: an image against itself, and against a different render.
    let o = volsky(&["compare", png.to_str().unwrap(), png.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let m: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(m["flip_mean"], 0.0);
    assert_eq!(m["nan_inf_pixels"], 0);
    let other = tmp("r2.png");
    let o = volsky(&[
        "render",
        "--width",
        "160",
        "--height",
        "90",
        "--sun-elevation-deg",
        "40",
        "-o",
        other.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = volsky(&["compare", png.to_str().unwrap(), other.to_str().unwrap(), "--json"]);
    let m: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for key in ["flip_mean", "flip_p99", "psnr_db", "max_abs_diff", "nan_inf_pixels"] {
        assert!(m.get(key).is_some(), "compare JSON lacks {key}: {m}");
    }
    assert!(m["flip_mean"].as_f64().unwrap() > 0.01, "{m}");
    let o = volsky(&["compare", exr.to_str().unwrap(), exr.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // Radiance against display values is refused, not compared.
    assert_bad_input(&["compare", exr.to_str().unwrap(), png.to_str().unwrap()], "`B`");
}

/// A probe's "gpu" and "cpu" arrays, asserted to agree to 0.5 %.
fn gpu_and_cpu(v: &serde_json::Value) -> (Vec<f64>, Vec<f64>) {
    let gpu: Vec<f64> = serde_json::from_value(v["gpu"].clone()).unwrap();
    let cpu: Vec<f64> = serde_json::from_value(v["cpu"].clone()).unwrap();
    for (g, c) in gpu.iter().zip(&cpu) {
        assert!((g - c).abs() <= 5e-3 * c, "gpu {gpu:?} cpu {cpu:?}");
    }
    (gpu, cpu)
}

#[test]
fn probes_print_gpu_and_cpu_in_the_documented_shape() {
    if !gpu() {
        return;
    }
    let o = volsky(&[
        "probe",
        "sky",
        "--altitude-m",
        "0",
        "--sun-zenith-deg",
        "30",
        "--view-zenith-deg",
        "60",
        "--view-azimuth-deg",
        "90",
        "--single-scattering",
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["wavelengths_nm"], serde_json::json!([680, 550, 440]));
    assert_eq!(v["units"], "W m^-2 sr^-1 nm^-1");
    let gpu: Vec<f64> = serde_json::from_value(v["gpu"].clone()).unwrap();
    let cpu: Vec<f64> = serde_json::from_value(v["cpu"].clone()).unwrap();
    for (g, c) in gpu.iter().zip(&cpu) {
        assert!((g - c).abs() <= 5e-3 * c, "gpu {gpu:?} cpu {cpu:?}");
    }
    // A clear daytime sky is blue: more radiance at 440 nm than at 680 nm.
    assert!(cpu[2] > cpu[0]);

    let o = volsky(&["probe", "transmittance", "--altitude-m", "0", "--mu", "1", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let (_, cpu) = gpu_and_cpu(&v);
    assert!(cpu[0] > cpu[1] && cpu[1] > cpu[2], "red passes best: {cpu:?}");

    // Without --single-scattering the sky has multiple scattering too:
    // brighter in every channel than single scattering alone.
    let sky = |single: bool| {
        let mut args = vec!["probe", "sky", "--altitude-m", "0", "--sun-zenith-deg", "30", "--view-zenith-deg", "60"];
        args.extend(["--view-azimuth-deg", "90", "--json"]);
        if single {
            args.push("--single-scattering");
        }
        let o = volsky(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let (gpu, _) = gpu_and_cpu(&v);
        (v["scattering"].as_str().unwrap().to_string(), gpu)
    };
    let (multiple, single) = (sky(false), sky(true));
    assert_eq!((multiple.0.as_str(), single.0.as_str()), ("single+multiple", "single"));
    assert!(multiple.1.iter().zip(&single.1).all(|(m, s)| m > s), "{multiple:?} vs {single:?}");

    let o = volsky(&["probe", "irradiance", "--altitude-m", "0", "--sun-zenith-deg", "30", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["wavelengths_nm"], serde_json::json!([680, 550, 440]));
    assert_eq!(v["units"], "W m^-2 nm^-1");
    for part in ["direct", "sky"] {
        let gpu: Vec<f64> = serde_json::from_value(v[part]["gpu"].clone()).unwrap();
        let cpu: Vec<f64> = serde_json::from_value(v[part]["cpu"].clone()).unwrap();
        for (g, c) in gpu.iter().zip(&cpu) {
            assert!(*c > 0.0 && (g - c).abs() <= 2e-3 * c, "{part}: gpu {gpu:?} cpu {cpu:?}");
        }
    }
    // The sky gives a blue light, weaker than the sun's.
    let sky: Vec<f64> = serde_json::from_value(v["sky"]["cpu"].clone()).unwrap();
    let direct: Vec<f64> = serde_json::from_value(v["direct"]["cpu"].clone()).unwrap();
    assert!(sky[2] > sky[0] && (0..3).all(|k| sky[k] < direct[k]), "sky {sky:?} direct {direct:?}");
}

/// `probe media` prints transmittance and in-scattering, each with gpu and
/// cpu, that agree; fog alone (--no-atmosphere) is grey.
#[test]
fn probe_media_prints_gpu_and_cpu() {
    if !gpu() {
        return;
    }
    let scene = tmp("probe_media.toml");
    std::fs::write(
        &scene,
        "[[fog.volumes]]\ncenter_m = [0.0, 500.0, 100.0]\nhalf_extent_m = [300.0, 300.0, 80.0]\n\
         density_per_m = 0.004\n[[lights]]\nposition_m = [20.0, 450.0, 110.0]\nintensity_cd = 5000.0\n",
    )
    .unwrap();
    let args = ["probe", "media", "--scene", scene.to_str().unwrap(), "--from", "0,0,100", "--to", "0,900,100"];
    for air in [true, false] {
        let mut a = args.to_vec();
        if !air {
            a.push("--no-atmosphere");
        }
        a.push("--json");
        let o = volsky(&a);
        assert!(o.status.success(), "{}", stderr(&o));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(v["atmosphere"], air);
        assert_eq!(v["in_scattering"]["units"], "W m^-2 sr^-1 nm^-1");
        let (_, t) = gpu_and_cpu(&v["transmittance"]);
        let (_, l) = gpu_and_cpu(&v["in_scattering"]);
        // 600 m of fog at 0.004 m^-1 (and 900 m of air).
        let fog_only = (-0.004f64 * 600.0).exp();
        if air {
            assert!(t.iter().all(|&x| x < fog_only) && l.iter().all(|&x| x > 0.0), "{t:?} {l:?}");
        } else {
            // Midpoint steps of 900/1024 m place the box's hard edges to
            // within a step: ln T within 0.004 x 0.88 of the exact -2.4.
            assert!(
                t.iter().all(|&x| (x.ln() - fog_only.ln()).abs() <= 0.004 * 900.0 / 1024.0),
                "{t:?} against {fog_only}"
            );
            assert!(t[0] == t[2], "fog alone is grey: {t:?}");
        }
    }
    // A shadowed spot: the probe has no terrain, so it shadows nothing
    // (its atlas is a placeholder), on the GPU as on the CPU.
    let spot = tmp("probe_media_spot.toml");
    std::fs::write(
        &spot,
        "[fog]\ndensity_per_m = 0.002\nbase_height_m = 500.0\n[[lights]]\nkind = \"spot\"\n\
         position_m = [0.0, 400.0, 130.0]\ndirection = [0.0, 0.0, -1.0]\nintensity_cd = 5000.0\nshadow = true\n",
    )
    .unwrap();
    let mut a = vec!["probe", "media", "--scene", spot.to_str().unwrap(), "--from", "0,0,100"];
    a.extend(["--to", "0,900,100", "--no-atmosphere", "--json"]);
    let o = volsky(&a);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let (gpu, _) = gpu_and_cpu(&v["in_scattering"]);
    assert!(gpu.iter().all(|&x| x > 0.0), "the spot lights the fog under it: {gpu:?}");
}

#[test]
fn debug_views_paint_over_the_image() {
    if !gpu() {
        return;
    }
    let plain = tmp("plain.png");
    let epipolar = tmp("epipolar.png");
    let tree = tmp("tree.png");
    for (path, extra) in [(&plain, None), (&epipolar, Some("epipolar")), (&tree, Some("tree"))] {
        let mut args = vec!["render", "--width", "160", "--height", "90", "-o", path.to_str().unwrap()];
        if let Some(view) = extra {
            args.extend(["--debug", view]);
        }
        let o = volsky(&args);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let load = |p: &PathBuf| image::open(p).unwrap().to_rgb8();
    let (a, b, c) = (load(&plain), load(&epipolar), load(&tree));
    let differing =
        |x: &image::RgbImage, y: &image::RgbImage| x.pixels().zip(y.pixels()).filter(|(p, q)| p != q).count();
    assert!(differing(&a, &b) > 160 * 90 / 2, "the epipolar view paints most pixels");
    assert!(differing(&a, &c) > 160 * 90 / 2, "the tree view paints most pixels");
    // Initial samples are green, refined red, interpolated blue; all three
    // kinds appear (refinement on in-scattering marches many at this size).
    let greens = b.pixels().filter(|p| p.0[1] > 200 && p.0[0] < 60 && p.0[2] < 90).count();
    let blues = b.pixels().filter(|p| p.0[2] > 200 && p.0[0] < 90).count();
    let reds = b.pixels().filter(|p| p.0[0] > 200 && p.0[1] < 90 && p.0[2] < 90).count();
    assert!(greens > 50 && blues > 50 && reds > 50, "greens {greens}, blues {blues}, reds {reds}");
}

#[test]
fn the_froxel_debug_view_shows_the_fog_and_the_light_clusters() {
    if !gpu() {
        return;
    }
    let plain = tmp("froxels_plain.png");
    let debug = tmp("froxels_debug.png");
    // airport-dusk's slice 44 of 64 lies about 1.2 km out: ground fog below
    // the horizon, the runway's lights in the light clusters above it.
    for (path, extra) in [(&plain, None), (&debug, Some("froxels:44"))] {
        let mut args = vec!["render", "--scene", "airport-dusk", "--width", "160", "--height", "90"];
        args.extend(["-o", path.to_str().unwrap()]);
        if let Some(view) = extra {
            args.extend(["--debug", view]);
        }
        let o = volsky(&args);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let load = |p: &PathBuf| image::open(p).unwrap().to_rgb8();
    let (a, b) = (load(&plain), load(&debug));
    let differing = a.pixels().zip(b.pixels()).filter(|(p, q)| p != q).count();
    assert!(differing > 160 * 90 / 2, "the froxel view paints most pixels ({differing})");
    let count = |rows: std::ops::Range<u32>, f: &dyn Fn(&image::Rgb<u8>) -> bool| {
        rows.flat_map(|y| (0..160).map(move |x| (x, y))).filter(|&(x, y)| f(b.get_pixel(x, y))).count()
    };
    let cyan = count(60..90, &|p| p.0[1] as i32 > p.0[0] as i32 + 40 && p.0[2] as i32 > p.0[0] as i32 + 40);
    let red = count(0..30, &|p| p.0[0] as i32 > p.0[1] as i32 + 40);
    assert!(cyan > 160 * 30 / 2, "fog (cyan) below: {cyan} pixels");
    assert!(red > 160 * 30 / 4, "lights (red) above: {red} pixels");
}

#[test]
fn bench_writes_the_documented_json() {
    if !gpu() {
        return;
    }
    let json = tmp("bench.json");
    let o = volsky(&[
        "bench",
        "--methods",
        "brute,volsky,engelhardt2010",
        "--scenes",
        "default,side-lit",
        "--width",
        "64",
        "--height",
        "36",
        "--frames",
        "1",
        "--reference-steps",
        "256",
        "--equal-quality-steps",
        "32,8,32",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let table = String::from_utf8_lossy(&o.stdout);
    assert!(table.contains("| default | brute |") && table.contains("| side-lit | volsky |"), "{table}");
    assert!(table.contains("geometric mean over the scenes"), "{table}");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert!(v["adapter"].is_string());
    assert_eq!(v["version"], env!("CARGO_PKG_VERSION"), "{v}");
    let scenes = v["scenes"].as_array().unwrap();
    assert_eq!(scenes.len(), 2, "{v}");
    for s in scenes {
        let methods = s["methods"].as_array().unwrap();
        for m in methods {
            for key in [
                "method",
                "steps",
                "flip",
                "timing",
                "work",
                "rays_per_pixel",
                "fetches_per_pixel",
                "table_bytes_per_pixel",
            ] {
                assert!(m.get(key).is_some(), "{} lacks {key}: {m}", s["scene"]);
            }
            // Every method reads the atmosphere's tables at every step it marches.
            assert!(m["table_bytes_per_pixel"].as_f64().unwrap() > 0.0, "{m}");
            assert!(m["work"]["table_texels"].as_u64().unwrap() > 0, "{m}");
            let t = &m["timing"];
            assert!(t["total_ms"].as_f64().unwrap() > 0.0);
            // The wall clock holds the GPU work, so it cannot be shorter.
            assert!(t["wall_ms"].as_f64().unwrap() >= t["total_ms"].as_f64().unwrap(), "{m}");
            assert!(m["work"]["shadow_map_fetches"].as_u64().unwrap() > 0, "{m}");
        }
        let brute = methods.iter().find(|m| m["method"] == "brute").unwrap();
        assert_eq!(brute["rays_per_pixel"], 1.0, "{brute}");
        let volsky = methods.iter().find(|m| m["method"] == "volsky").unwrap();
        assert!(volsky["samples"]["ray_marched"].as_u64().unwrap() > 0);
        // Each method with equal steps is searched: step counts cheapest
        // first, stopping at the first whose FLIP is at most volsky's; every
        // one before it fell short.
        let searched = s["equal_quality"].as_array().unwrap();
        let names: Vec<&str> = searched.iter().map(|e| e["method"].as_str().unwrap()).collect();
        assert_eq!(names, ["brute", "engelhardt2010"], "{s}");
        for eq in searched {
            let method = eq["method"].as_str().unwrap();
            let means = v["equal_quality_means"].as_array().unwrap().iter().find(|m| m["method"] == method).unwrap();
            let target = eq["target_flip_mean"].as_f64().unwrap();
            assert_eq!(target, volsky["flip"]["mean"].as_f64().unwrap());
            let tried = eq["tried"].as_array().unwrap();
            assert!((1..=2).contains(&tried.len()), "{eq}");
            assert_eq!(tried[0][0], 8, "{eq}");
            let (last, before) = tried.split_last().unwrap();
            assert!(before.iter().all(|t| t[1].as_f64().unwrap() > target), "{eq}");
            if eq["chosen"].is_null() {
                assert_eq!(tried.len(), 2, "{eq}");
                assert!(last[1].as_f64().unwrap() > target, "{eq}");
                assert!(means["scenes_without_equal_quality"].as_array().unwrap().contains(&s["scene"]), "{v}");
            } else {
                assert_eq!(eq["chosen"]["method"], method, "{eq}");
                assert_eq!(eq["chosen"]["steps"], last[0], "{eq}");
                assert!(last[1].as_f64().unwrap() <= target, "{eq}");
                // Free volumetric passes would make volsky faster than it is.
                let shared = eq["volsky_shared_ms"].as_f64().unwrap();
                assert!(shared > 0.0 && shared < volsky["timing"]["total_ms"].as_f64().unwrap(), "{eq}");
                assert!(eq["frame_speedup_ceiling"].as_f64().unwrap() > eq["frame_speedup"].as_f64().unwrap(), "{eq}");
                let fetches = eq["chosen"]["work"]["shadow_map_fetches"].as_f64().unwrap()
                    / volsky["work"]["shadow_map_fetches"].as_f64().unwrap();
                assert!((eq["fetch_ratio"].as_f64().unwrap() - fetches).abs() < 1e-9 * fetches, "{eq}");
            }
        }
        // engelhardt2010 marches epipolar samples with a shadow-map test at
        // every step: it builds and reads no tree.
        let engelhardt = methods.iter().find(|m| m["method"] == "engelhardt2010").unwrap();
        assert_eq!(engelhardt["work"]["tree_nodes_visited"], 0, "{engelhardt}");
        assert_eq!(engelhardt["samples"]["tree_build_fetches"], 0, "{engelhardt}");
        assert!(engelhardt["samples"]["ray_marched"].as_u64().unwrap() > 0, "{engelhardt}");
    }
}

/// `bench --report --quick` at a tiny size with two methods writes the
/// paper's tables as JSON and markdown, and the three charts. Every number
/// it reports is finite, and every time and count positive; timings are
/// never compared.
#[test]
fn bench_report_writes_tables_and_charts() {
    assert_bad_input(&["bench", "--report", "--methods", "brute,ali2016"], "--methods");
    if !gpu() {
        return;
    }
    let out = tmp("bench-results");
    let _ = std::fs::remove_dir_all(&out);
    let o = volsky(&[
        "bench",
        "--report",
        "--quick",
        "--methods",
        "brute,volsky",
        "--scenes",
        "default",
        "--width",
        "64",
        "--height",
        "36",
        "--frames",
        "1",
        "--equal-quality-steps",
        "8,32",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // bench-results/<adapter>/<date>/
    let adapter = std::fs::read_dir(&out).unwrap().next().unwrap().unwrap().path();
    let dir = std::fs::read_dir(&adapter).unwrap().next().unwrap().unwrap().path();
    for chart in ["stages.png", "flip_vs_time.png", "resolution.png"] {
        let image = image::open(dir.join(chart)).unwrap_or_else(|e| panic!("{chart}: {e}"));
        assert!(image.width() >= 400 && image.height() >= 300, "{chart}");
    }
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    for title in
        ["## Goals", "Table 1", "Table 2", "Table 3", "Fig. 11", "Fig. 12", "table bytes/pixel", "Table bytes: texels"]
    {
        assert!(md.contains(title), "report.md lacks {title}");
    }
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("results.json")).unwrap()).unwrap();
    fn numbers(v: &serde_json::Value, path: &str, out: &mut Vec<(String, f64)>) {
        match v {
            serde_json::Value::Number(n) => out.push((path.to_string(), n.as_f64().unwrap())),
            serde_json::Value::Array(a) => {
                a.iter().enumerate().for_each(|(i, x)| numbers(x, &format!("{path}[{i}]"), out))
            }
            serde_json::Value::Object(o) => o.iter().for_each(|(k, x)| numbers(x, &format!("{path}.{k}"), out)),
            _ => {}
        }
    }
    let mut all = Vec::new();
    numbers(&v, "", &mut all);
    assert!(all.len() > 50, "{v}");
    for (path, x) in &all {
        assert!(x.is_finite() && *x >= 0.0, "{path} = {x}");
    }
    let t1 = v["table1"].as_array().unwrap();
    assert_eq!(t1.len(), 2);
    for row in t1 {
        assert!(row["frame_ms"].as_f64().unwrap() > 0.0 && row["total_ms"].as_f64().unwrap() > 0.0, "{row}");
        assert!(row["work"]["rays_marched"].as_u64().unwrap() > 0, "{row}");
        assert!(row["table_bytes_per_pixel"].as_f64().unwrap() > 0.0, "{row}");
        let columns: Vec<&str> = row["stages"].as_array().unwrap().iter().map(|c| c[0].as_str().unwrap()).collect();
        assert_eq!(columns, ["shadow map", "optical depth", "binary tree", "multi-light", "density", "integration"]);
    }
    // Three sizes per method, and the cost ratio from the first to the last.
    assert_eq!(v["table2"].as_array().unwrap().len(), 6, "{}", v["table2"]);
    let sizes: Vec<u64> = v["table2"].as_array().unwrap().iter().map(|r| r["width"].as_u64().unwrap()).collect();
    assert_eq!(sizes, [64, 64, 85, 85, 128, 128], "{sizes:?}");
    assert!(v["table2_cost_ratio"].as_array().unwrap().iter().all(|r| r[1].as_f64().unwrap() > 0.0));
    let t3 = v["table3"].as_array().unwrap();
    assert_eq!(t3.len(), 1);
    assert!(t3[0]["budget_ms"].as_f64().unwrap() > 0.0);
    assert!(!v["tables_built_once"].as_array().unwrap().is_empty(), "{v}");
    assert_eq!(v["equal_quality"]["scenes"].as_array().unwrap().len(), 1);
    // The three goals, each with a verdict; at 64x36 the cost ratio's
    // sizes are not the goal's, so it cannot be decided.
    let goals = v["goals"].as_array().unwrap();
    assert_eq!(goals.len(), 3, "{goals:?}");
    for g in goals {
        assert!(["met", "missed", "not_decided"].contains(&g["verdict"].as_str().unwrap()), "{g}");
        assert!(!g["measured"].as_str().unwrap().is_empty(), "{g}");
    }
    assert_eq!(goals[2]["verdict"], "not_decided", "{}", goals[2]);
    assert!(md.contains("not the goal's sizes"), "{md}");
}

/// The camera is placed by its height above the ground, and refused under
/// the ground with the camera's height and the ground's in the message.
#[test]
fn camera_placement_above_the_ground() {
    // The ground at (0, 0) is about 1375 m high.
    let o = volsky(&["render", "--camera-pos", "0,0,1200", "--sun-elevation-deg", "2"]);
    let msg = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{msg}");
    assert!(msg.contains("camera.position_m.z") && msg.contains("1200.0 m") && msg.contains("1374."), "{msg}");
    assert!(msg.contains("--camera-agl-m"), "the message names the fix: {msg}");
    let file = tmp("under.toml");
    std::fs::write(&file, "[camera]\nposition_m = [0.0, 0.0, 1000.0]\n").unwrap();
    assert_bad_input(&["render", "--scene", file.to_str().unwrap()], "camera.position_m.z");
    assert_bad_input(&["render", "--camera-agl-m", "0.1"], "camera.agl_m");
    assert_bad_input(&["render", "--camera-agl-m", "-20"], "camera.agl_m");
    if !gpu() {
        return;
    }
    let png = tmp("agl.png");
    let stats = tmp("agl.json");
    let o = volsky(&[
        "render",
        "--camera-pos",
        "0,0,1200",
        "--camera-agl-m",
        "50",
        "--width",
        "64",
        "--height",
        "36",
        "-o",
        png.to_str().unwrap(),
        "--stats-json",
        stats.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    let z = v["camera_position_m"][2].as_f64().unwrap();
    assert!((1374.0..1376.0).contains(&(z - 50.0)), "camera at z {z}: {v}");
}

/// A small sweep prints its table, the worst views' command lines and
/// whether the goals were met, and writes every view to JSON.
#[test]
fn sweep_prints_views_and_worst_command_lines() {
    assert_bad_input(&["sweep", "--views", "0"], "--views");
    if !gpu() {
        return;
    }
    let json = tmp("sweep.json");
    let o = volsky(&[
        "sweep",
        "--views",
        "2",
        "--seed",
        "5",
        "--width",
        "64",
        "--height",
        "36",
        "--reference-steps",
        "64",
        "--brute-steps",
        "16",
        "--worst",
        "1",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("worst views:") && out.contains("volsky render --method volsky --camera-pos"), "{out}");
    assert!(out.contains("goals met") || out.contains("goals missed"), "{out}");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let views = v["views"].as_array().unwrap();
    assert_eq!(views.len(), 2);
    for r in views {
        assert!(r["tested"]["mean"].as_f64().unwrap() >= 0.0 && r["brute"]["p99"].as_f64().is_some(), "{r}");
        assert!(r["view"]["agl_m"].as_f64().unwrap() >= 20.0, "{r}");
    }
    // The printed command line renders that view again.
    assert_eq!(v["method"], "volsky", "{v}");
    let line = out.lines().find(|l| l.contains("volsky render --method")).unwrap();
    let flags: Vec<&str> = line.split("volsky render ").nth(1).unwrap().split_whitespace().collect();
    let png = tmp("worst.png");
    let mut args = vec!["render"];
    args.extend(&flags);
    args.extend(["-o", png.to_str().unwrap()]);
    let o = volsky(&args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
}

/// An output name the writer cannot honour fails before rendering, with
/// exit 2, and leaves no file behind.
#[test]
fn wrong_output_names_fail_before_rendering() {
    let jpg = tmp("x.jpg");
    let _ = std::fs::remove_file(&jpg);
    assert_bad_input(&["render", "-o", jpg.to_str().unwrap()], "--output");
    assert!(!jpg.exists(), "a failed render left {}", jpg.display());
    assert_bad_input(&["render", "-o", tmp("y.png").to_str().unwrap(), "--exr", "y.png"], "--exr");
}

/// `scene --print-default` prints a complete scene file that reads back as
/// the default scene; without the flag it says what it needs.
#[test]
fn scene_print_default_round_trips() {
    let o = volsky(&["scene", "--print-default"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8(o.stdout).unwrap();
    let parsed = volsky::Scene::from_toml(&text, "<printed>").unwrap();
    assert_eq!(parsed, volsky::Scene::default_scene());
    for table in ["[atmosphere]", "[camera]", "[sun]", "[terrain]", "[quality]", "[output]"] {
        assert!(text.contains(table), "{table} missing:\n{text}");
    }
    assert_bad_input(&["scene"], "--print-default");
}

/// An adapter named by VOLSKY_ADAPTER that is not there: exit 1, and the
/// message quotes the name as the user wrote it.
#[test]
fn unknown_adapter_names_the_variable_plainly() {
    let o = Command::new(env!("CARGO_BIN_EXE_volsky"))
        .args(["render", "--width", "64", "--height", "36", "-o", tmp("a.png").to_str().unwrap()])
        .env("VOLSKY_ADAPTER", "NoSuchAdapter")
        .output()
        .unwrap();
    let msg = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{msg}");
    assert!(msg.contains("VOLSKY_ADAPTER=NoSuchAdapter matches no adapter"), "{msg}");
    assert!(!msg.contains("Some("), "{msg}");
}

/// The viewer's bookmarks live in the scene file; `render --bookmark`
/// renders one, an unknown name lists the scene's, and a bookmark out of
/// range is refused naming its field.
#[test]
fn render_takes_a_bookmarked_view() {
    let scene = tmp("bookmarks.toml");
    let good =
        "[[bookmarks]]\nname = \"tower\"\nposition_m = [1000.0, -15000.0, 2500.0]\nyaw_deg = 45.0\npitch_deg = -5.0\n";
    std::fs::write(&scene, good).unwrap();
    let s = scene.to_str().unwrap();
    assert_bad_input(&["render", "--scene", s, "--bookmark", "runway"], "--bookmark");
    let o = volsky(&["render", "--scene", s, "--bookmark", "runway"]);
    assert!(stderr(&o).contains("tower"), "the message lists the scene's bookmarks: {}", stderr(&o));
    let bad = tmp("bookmarks-bad.toml");
    std::fs::write(&bad, good.replace("pitch_deg = -5.0", "pitch_deg = -95.0")).unwrap();
    assert_bad_input(&["render", "--scene", bad.to_str().unwrap()], "bookmarks.0.pitch_deg");
    if !gpu() {
        return;
    }
    let out = tmp("bookmark.png");
    let json = tmp("bookmark.json");
    let o = volsky(&[
        "render",
        "--scene",
        s,
        "--bookmark",
        "tower",
        "--width",
        "64",
        "--height",
        "36",
        "-o",
        out.to_str().unwrap(),
        "--stats-json",
        json.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let stats: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let camera: Vec<f64> = stats["camera_position_m"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    assert_eq!(camera, [1000.0, -15000.0, 2500.0], "the bookmark's position was not used");
}

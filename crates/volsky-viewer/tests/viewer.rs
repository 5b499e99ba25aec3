//! The viewer's state on the GPU, without a window: a scene file reloaded
//! when it changes on disk (a broken one leaves the scene and shows the
//! error), and FLIP against brute force on demand. GPU tests fail in CI
//! without an adapter (VOLSKY_REQUIRE_GPU), never skip.

use std::path::PathBuf;
use std::time::{Duration, SystemTime};
use volsky::Scene;
use volsky_viewer::{Replay, ViewOptions, Viewer, FIXED_DT_S};

fn gpu() -> Option<volsky::Context> {
    match volsky::Context::new() {
        Ok(c) => Some(c),
        Err(e) => {
            if std::env::var_os("CI").is_some() || std::env::var_os("VOLSKY_REQUIRE_GPU").is_some() {
                panic!("no GPU adapter ({e}), and CI/VOLSKY_REQUIRE_GPU forbids skipping");
            }
            eprintln!("SKIPPED: no GPU adapter: {e}");
            None
        }
    }
}

fn tmp(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("viewer-state");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn frame(v: &mut Viewer) {
    let raw = egui::RawInput {
        screen_rect: Some(egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(640.0, 360.0))),
        ..Default::default()
    };
    let _ = v.run_frame(raw, FIXED_DT_S);
}

/// Writes `scene` to `path` with a modification time `later` seconds on,
/// so that the change shows whatever the file system's time resolution.
fn write_scene(path: &std::path::Path, text: &str, later: u64) {
    std::fs::write(path, text).unwrap();
    let f = std::fs::File::options().write(true).open(path).unwrap();
    f.set_modified(SystemTime::now() + Duration::from_secs(later)).unwrap();
}

#[test]
fn a_scene_file_is_reloaded_when_it_changes_and_a_broken_one_is_reported() {
    let Some(ctx) = gpu() else { return };
    let path = tmp("reloaded.toml");
    let mut scene = Scene::default_scene();
    scene.sun.elevation_deg = 6.0;
    write_scene(&path, &scene.to_toml(), 0);
    let opts =
        ViewOptions { scene: Some(path.display().to_string()), render_size: Some((64, 36)), ..Default::default() };
    let mut v = Viewer::new(ctx, wgpu::TextureFormat::Rgba8Unorm, &opts).unwrap();
    frame(&mut v);
    assert_eq!(v.scene().sun.elevation_deg, 6.0);
    scene.sun.elevation_deg = 30.0;
    write_scene(&path, &scene.to_toml(), 10);
    // The file is checked twice a second of viewing time: 15 frames.
    for _ in 0..16 {
        frame(&mut v);
    }
    assert_eq!(v.scene().sun.elevation_deg, 30.0, "the changed file was not reloaded");
    assert!(v.last_error().is_none(), "{:?}", v.last_error());
    write_scene(&path, "[sun]\nelevation_deg = \"high\"\n", 20);
    for _ in 0..16 {
        frame(&mut v);
    }
    assert_eq!(v.scene().sun.elevation_deg, 30.0, "a broken file replaced the scene");
    let (message, user_input) = v.last_error().expect("the broken file is reported");
    assert!(user_input && message.contains("elevation_deg"), "{message}");
}

/// FLIP against brute force on demand (the Debug panel's button; a
/// replay's "flip" action): finite, and small at the defaults.
#[test]
fn flip_against_brute_force_on_demand() {
    let Some(ctx) = gpu() else { return };
    let replay = Replay::parse("[[event]]\nframe = 1\naction = \"flip\"\n", "flip.toml").unwrap();
    let opts = ViewOptions { render_size: Some((160, 90)), replay: Some(replay), ..Default::default() };
    let mut v = Viewer::new(ctx, wgpu::TextureFormat::Rgba8Unorm, &opts).unwrap();
    frame(&mut v);
    assert!(v.flip().is_none());
    frame(&mut v);
    let (mean, p99) = v.flip().expect("the replay asked for FLIP");
    // volsky against 256-step brute force on the default view at 160x90;
    // the sweep's goal for a view is 0.008 (at 320x180).
    assert!(mean.is_finite() && p99.is_finite() && mean > 0.0, "{mean} {p99}");
    assert!(mean < 0.02, "FLIP mean {mean}");
    assert_eq!(v.run_stats()["flip_against_brute"]["reference_steps"], 256);
}

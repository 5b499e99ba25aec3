//! `volsky view` as a user and CI run it: in a window under Xvfb, and
//! offscreen without a display. Each run's screenshot is checked (not blank,
//! sky above terrain, the egui panel present); an input replay moves the
//! camera and changes the time of day, and the scene file saved beside the
//! screenshot reproduces the view through `volsky render`. Thresholds were
//! set on lavapipe (llvmpipe, LLVM 15.0.6).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use volsky::composite::image_io::{load_image, LoadedImage};
use volsky::Scene;

fn tmp(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("viewer");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn run(mut c: Command) -> Output {
    let o = c.output().expect("the command starts");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{c:?} failed ({:?}): {err}", o.status.code());
    assert!(!err.contains("panicked"), "{err}");
    o
}

/// `volsky view ARGS` in a virtual X display (xvfb-run, which scripts/setup
/// installs; a missing one fails the test, never skips it).
fn view_in_xvfb(args: &[&str]) -> Output {
    let found = Command::new("xvfb-run").arg("--help").output().is_ok();
    assert!(found, "xvfb-run is missing: run scripts/setup (it installs xvfb and the X11 libraries winit loads)");
    let mut c = Command::new("xvfb-run");
    c.args(["-a", "-s", "-screen 0 1280x800x24", env!("CARGO_BIN_EXE_volsky"), "view"]).args(args);
    run(c)
}

fn view_offscreen(args: &[&str]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_volsky"));
    c.arg("view").arg("--offscreen").args(args).env_remove("DISPLAY").env_remove("WAYLAND_DISPLAY");
    run(c)
}

/// The window and render sizes that check_window expects.
const SIZES: [&str; 6] = ["--window", "960x540", "--width", "320", "--height", "180"];

fn luma(p: [f32; 3]) -> f32 {
    0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2]
}

fn pixel(img: &LoadedImage, x: u32, y: u32) -> [f32; 3] {
    img.values[(y * img.width + x) as usize]
}

/// The screenshot of a 960x540 window: not blank, the panel on the left,
/// the view on the right with sky above terrain.
fn check_window(path: &Path) {
    check_window_of(path, (960, 540));
}

/// check_window for a window of `size`.
fn check_window_of(path: &Path, size: (u32, u32)) {
    let img = load_image(path).unwrap();
    assert_eq!((img.width, img.height), size, "{}", path.display());
    // Not blank: the luminance varies over the window.
    let n = img.values.len() as f32;
    let mean = img.values.iter().map(|p| luma(*p)).sum::<f32>() / n;
    let sd = (img.values.iter().map(|p| (luma(*p) - mean).powi(2)).sum::<f32>() / n).sqrt();
    // Measured 0.19 to 0.21 with the panel and the view.
    assert!(sd > 0.05, "a blank window: luminance sd {sd}");
    // The egui panel: x 4..200 is inside it at any of its widths. Its
    // dark-theme fill (27, 27, 27) covers most of it, with light text.
    let (mut fill, mut text, mut total) = (0, 0, 0);
    for y in 0..img.height {
        for x in 4..200 {
            let p = pixel(&img, x, y);
            total += 1;
            if p.iter().all(|c| (c * 255.0 - 27.0).abs() <= 8.0) {
                fill += 1;
            }
            if luma(p) > 0.55 {
                text += 1;
            }
        }
    }
    let (fill, text) = (fill as f64 / total as f64, text as f64 / total as f64);
    // Measured: fill 0.69 to 0.71, text 0.031 of the strip.
    assert!(fill > 0.5, "the panel's fill covers {fill:.3} of its strip");
    assert!(text > 0.01, "the panel has no text: {text:.4} of its strip is light");
    // The view: in a strip at the right (clear of the overlay), the rows
    // that are not the letterbox's (10, 10, 10) are the image.
    let band = img.width - 60..img.width - 10;
    let row_mean = |y: u32| {
        let mut s = [0.0f32; 3];
        for x in band.clone() {
            let p = pixel(&img, x, y);
            (0..3).for_each(|c| s[c] += p[c] / band.len() as f32);
        }
        s
    };
    let rows: Vec<u32> =
        (0..img.height).filter(|&y| row_mean(y).iter().any(|c| (c * 255.0 - 10.0).abs() > 4.0)).collect();
    assert!(rows.len() > 200, "the view has {} rows", rows.len());
    let part = |r: &[u32]| {
        let mut s = [0.0f32; 3];
        for &y in r {
            let m = row_mean(y);
            (0..3).for_each(|c| s[c] += m[c] / r.len() as f32);
        }
        s
    };
    let k = rows.len() / 5;
    let (top, bottom) = (part(&rows[..k]), part(&rows[rows.len() - k..]));
    // Sky at the top: blue above green and red. Terrain at the bottom:
    // green (or brown) above blue, lit or not (measured: the default view's top
    // (0.34, 0.48, 0.62), bottom (0.16, 0.19, 0.14); the replay's afternoon
    // top (0.23, 0.40, 0.61), bottom (0.27, 0.37, 0.29)).
    assert!(top[2] > top[1] && top[2] > top[0] + 0.1, "the top of the view is not sky: {top:?}");
    assert!(bottom[1] > bottom[2], "the bottom of the view is not terrain: {bottom:?}");
}

/// An input replay in the window: W for 10 frames at 200 m/s (1/30 s
/// each, so 66.7 m), a 200-pixel look right (30 degrees), the clock to
/// 17:15, Mie g to 0.7. The saved scene holds all of it, and `volsky
/// render` of it gives the viewer's image.
#[test]
fn the_viewer_replays_input_in_a_window_and_its_saved_scene_reproduces_the_view() {
    let replay = tmp("replay.toml");
    std::fs::write(
        &replay,
        r#"
[[event]]
frame = 0
key = "W"
[[event]]
frame = 10
key = "W"
down = false
[[event]]
frame = 3
look = [200.0, 0.0]
[[event]]
frame = 5
set = "time_of_day_h"
value = 17.25
[[event]]
frame = 6
set = "atmosphere.mie_g"
value = 0.7
"#,
    )
    .unwrap();
    let shot = tmp("window.png");
    let stats = tmp("window-stats.json");
    let r = replay.to_str().unwrap();
    let args = ["--frames", "14", "--input-replay", r, "--screenshot", shot.to_str().unwrap()];
    view_in_xvfb(&[&SIZES[..], &args, &["--stats-json", stats.to_str().unwrap()]].concat());
    check_window(&shot);
    let saved = Scene::load(&tmp("window-view.toml")).unwrap();
    let start = Scene::default_scene();
    let moved = glam::DVec3::from_array(saved.camera.position_m) - glam::DVec3::from_array(start.camera.position_m);
    // 3 frames north, then 7 at heading 30; the ground clamp leaves the
    // default camera (1062 m above the ground) alone.
    let expected = glam::DVec3::new(7.0 * 30f64.to_radians().sin(), 3.0 + 7.0 * 30f64.to_radians().cos(), 0.0) * 200.0
        / 30.0
        * 3f64.to_radians().cos();
    assert!((moved - expected).truncate().length() < 0.01, "moved {moved:?}, expected {expected:?}");
    assert!((saved.camera.yaw_deg - 30.0).abs() < 1e-9, "{}", saved.camera.yaw_deg);
    let (el, az) = volsky_viewer::clock::sun_position(45.0, 172, 17.25);
    assert!((saved.sun.elevation_deg - el).abs() < 1e-9 && (saved.sun.azimuth_deg - az).abs() < 1e-9);
    assert_ne!(saved.sun, start.sun);
    assert_eq!(saved.atmosphere.mie_g, 0.7);
    assert_eq!((saved.output.width, saved.output.height), (320, 180));
    let stats: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    assert_eq!(stats["frames"], 14);
    // It renders only on change: 10 frames of motion (the look and the
    // sets fall within them), and once for the screenshot's view images.
    let renders = stats["renders"].as_u64().unwrap();
    assert!((10..=12).contains(&renders), "{renders} renders in 14 frames");

    let rendered = tmp("window-render.png");
    let mut c = Command::new(env!("CARGO_BIN_EXE_volsky"));
    c.args(["render", "--scene", tmp("window-view.toml").to_str().unwrap(), "-o", rendered.to_str().unwrap()]);
    run(c);
    let mut c = Command::new(env!("CARGO_BIN_EXE_volsky"));
    c.args(["compare", "--json", tmp("window-view.png").to_str().unwrap(), rendered.to_str().unwrap()]);
    let m: serde_json::Value = serde_json::from_slice(&run(c).stdout).unwrap();
    // Measured 0 (bit-identical: the same Renderer entry point and scene);
    // the margin is for an adapter that orders its atomics differently.
    let flip = m["flip_mean"].as_f64().unwrap();
    assert!(flip <= 1e-4, "volsky render of the saved scene differs from the view: FLIP {flip}");
}

/// A replayed resize reaches the window: the surface is configured at the
/// new size, and the last frame, panels and view, fills it.
#[test]
fn the_window_resizes() {
    let replay = tmp("resize-replay.toml");
    std::fs::write(&replay, "[[event]]\nframe = 1\nwindow = [800, 450]\n").unwrap();
    let shot = tmp("resized.png");
    let args = ["--frames", "6", "--input-replay", replay.to_str().unwrap(), "--screenshot", shot.to_str().unwrap()];
    view_in_xvfb(&[&SIZES[..], &args].concat());
    check_window_of(&shot, (800, 450));
}

/// Without a display the same frames are painted offscreen.
#[test]
fn the_viewer_runs_offscreen_without_a_display() {
    let shot = tmp("offscreen.png");
    view_offscreen(&[&SIZES[..], &["--frames", "3", "--screenshot", shot.to_str().unwrap()]].concat());
    check_window(&shot);
    let view = load_image(&tmp("offscreen-view.png")).unwrap();
    assert_eq!((view.width, view.height), (320, 180));
    let exr = load_image(&tmp("offscreen-view.exr")).unwrap();
    assert!(exr.is_hdr && exr.values.iter().all(|p| p.iter().all(|c| c.is_finite() && *c >= 0.0)));
}

/// Frame after frame of a moving camera, the viewer's memory stays flat.
/// On lavapipe it binds its parameter blocks as storage buffers for this
/// (volsky::gpu::ParameterBinding): with uniform buffers its driver
/// compiles 5 shaders anew per volsky frame and keeps them all.
///
/// The check reads the anonymous resident pages (heap, driver memory),
/// not all resident pages: the mapped libraries' pages are dropped and
/// faulted back under the machine's memory pressure, and a CI run saw
/// the whole resident set go from 270 MB at the 4th frame to 327 MB at
/// the 40th, where this machine holds 326 to 352 MB throughout. Measured
/// on lavapipe (llvmpipe, LLVM 15.0.6), anonymous pages: 254 to 271 MB
/// over the 40 frames; with uniform buffers, 255 MB at the 4th frame and
/// 361 MB at the 40th.
#[test]
fn the_viewers_memory_stays_flat_over_frames() {
    let replay = tmp("memory-replay.toml");
    std::fs::write(&replay, "[[event]]\nframe = 0\nkey = \"W\"\n").unwrap();
    let stats = tmp("memory-stats.json");
    let r = replay.to_str().unwrap();
    let args = ["--frames", "40", "--input-replay", r, "--stats-json", stats.to_str().unwrap()];
    view_offscreen(&[&SIZES[..], &args].concat());
    let stats: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    let renders = stats["renders"].as_u64().unwrap();
    assert!(renders >= 39, "{renders} renders in 40 frames: the camera should move every frame");
    let first = stats["anonymous_mb_after_first_tenth"].as_f64().unwrap();
    let last = stats["anonymous_mb_at_end"].as_f64().unwrap();
    // The leak's 106 MB over these frames fails it; the bound leaves room
    // for the allocator's own swings (17 MB between frames seen here).
    assert!(last - first < 30.0, "anonymous memory grew from {first:.0} to {last:.0} MB over 36 frames");
}

fn assert_bad(args: &[&str], field: &str) {
    let o = Command::new(env!("CARGO_BIN_EXE_volsky")).arg("view").args(args).output().unwrap();
    let msg = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {msg}");
    assert!(msg.contains(field), "{args:?}: message should name {field}: {msg}");
    assert!(!msg.contains("panicked"), "{msg}");
}

#[test]
fn bad_viewer_input_exits_2_naming_the_field() {
    assert_bad(&["--window", "10x10", "--offscreen", "--frames", "1"], "--window");
    assert_bad(&["--window", "wide", "--offscreen", "--frames", "1"], "--window");
    assert_bad(&["--frames", "0", "--offscreen"], "--frames");
    assert_bad(&["--offscreen"], "--frames");
    assert_bad(&["--screenshot", "a.png"], "--screenshot");
    assert_bad(&["--screenshot", "a.jpg", "--frames", "1"], "--screenshot");
    assert_bad(&["--method", "fast", "--offscreen", "--frames", "1"], "--method");
    assert_bad(&["--compare", "volsky", "--offscreen", "--frames", "1"], "--compare");
    assert_bad(&["--scene", "no-such-scene", "--offscreen", "--frames", "1"], "no-such-scene");
    let replay = tmp("bad-replay.toml");
    std::fs::write(&replay, "[[event]]\nframe = 0\nkey = \"Banana\"\n").unwrap();
    assert_bad(&["--input-replay", replay.to_str().unwrap(), "--offscreen", "--frames", "1"], "event[0].key");
    std::fs::write(&replay, "[[event]]\nframe = 0\nwindow = [20, 450]\n").unwrap();
    assert_bad(&["--input-replay", replay.to_str().unwrap(), "--offscreen", "--frames", "1"], "event[0].window");
    // A replay that sets a field out of range fails the run, naming it.
    std::fs::write(&replay, "[[event]]\nframe = 0\nset = \"sun.elevation_deg\"\nvalue = 120.0\n").unwrap();
    let r = replay.to_str().unwrap();
    assert_bad(
        &["--input-replay", r, "--offscreen", "--frames", "2", "--width", "64", "--height", "36"],
        "sun.elevation_deg",
    );
}

//! volsky's interactive viewer: a winit window with egui panels over the
//! library's [`volsky::Renderer`], the same entry point `volsky render`
//! uses. Only this crate depends on winit and egui.
//!
//! `run` opens the window, or with `ViewOptions::offscreen` (or where no
//! display exists) renders the same frames, panels included, into an
//! offscreen image: `volsky view --frames N --screenshot F` works headless.

pub mod app;
pub mod camera;
pub mod clock;
mod offscreen;
mod panels;
pub mod perf;
pub mod replay;
mod window;

pub use app::{ViewOptions, Viewer};
pub use replay::Replay;
use volsky::Error;

/// The time step of a run with a fixed frame count (--frames), so that a
/// replay moves the camera the same on every machine. units: s
pub const FIXED_DT_S: f64 = 1.0 / 30.0;

/// Whether a window can open here (an X11 or Wayland display is set).
pub fn display_available() -> bool {
    let set = |k: &str| std::env::var_os(k).is_some_and(|v| !v.is_empty());
    cfg!(any(target_os = "windows", target_os = "macos")) || set("DISPLAY") || set("WAYLAND_DISPLAY")
}

/// Runs the viewer until its window closes (or its frames are done).
pub fn run(opts: ViewOptions) -> Result<(), Error> {
    if let (Some(shot), None) = (&opts.screenshot, opts.frames) {
        return Err(volsky::Error::Param(volsky::ParamError {
            field: "--screenshot".into(),
            value: shot.display().to_string(),
            allowed: "with --frames N (interactively, F12 writes screenshots)".into(),
        }));
    }
    if opts.offscreen || !display_available() {
        if opts.frames.is_none() {
            return Err(volsky::Error::Param(volsky::ParamError {
                field: "--frames".into(),
                value: "(unset) without a display".into(),
                allowed: "a frame count: without a window (--offscreen, or no DISPLAY / WAYLAND_DISPLAY) the viewer \
                          runs N frames and exits"
                    .into(),
            }));
        }
        return offscreen::run(&opts);
    }
    window::run(opts)
}

/// What a finished run with --frames leaves: its stats file, and an error
/// if the last frames had one.
pub(crate) fn finish(viewer: &Viewer, opts: &ViewOptions) -> Result<(), Error> {
    if let Some(path) = &opts.stats_json {
        let text = serde_json::to_string_pretty(&viewer.run_stats()).expect("JSON serialises");
        std::fs::write(path, text)
            .map_err(|e| Error::Output { path: path.display().to_string(), message: e.to_string() })?;
    }
    match viewer.last_error() {
        Some((message, true)) => Err(Error::Input { path: "volsky view".into(), message }),
        Some((message, false)) => Err(Error::Gpu(message)),
        None => Ok(()),
    }
}

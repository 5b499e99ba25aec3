//! `volsky view`: the interactive viewer (crates/volsky-viewer), or with
//! --frames a scripted run that writes a screenshot and exits.

use crate::{check_extension, param};
use clap::Args;
use std::path::PathBuf;
use volsky::{Error, Method};
use volsky_viewer::{Replay, ViewOptions};

#[derive(Args)]
pub struct ViewArgs {
    /// Scene: an embedded name (default, side-lit, ..., fog-valley,
    /// airport-dusk) or a scene file, reloaded when it changes on disk.
    #[arg(long)]
    scene: Option<String>,
    /// Volumetric method shown (switched live in the Method panel).
    #[arg(long, default_value = "volsky")]
    method: String,
    /// A second method on the right of a split screen.
    #[arg(long)]
    compare: Option<String>,
    /// Fixed render width in pixels; default: the view's size in the window.
    #[arg(long, requires = "height")]
    width: Option<u32>,
    /// Fixed render height in pixels (with --width).
    #[arg(long, requires = "width")]
    height: Option<u32>,
    /// The window's size, WIDTHxHEIGHT in logical pixels.
    #[arg(long, default_value = "1280x720")]
    window: String,
    /// Present without waiting for vertical sync.
    #[arg(long)]
    no_vsync: bool,
    /// Run this many frames, then exit (with --screenshot, write the last).
    #[arg(long)]
    frames: Option<u32>,
    /// With --frames: the last frame's window as PNG, and beside it
    /// NAME-view.png and NAME-view.exr (the view alone: display image and
    /// linear radiance).
    #[arg(long)]
    screenshot: Option<PathBuf>,
    /// A TOML file of input events by frame number (keys, mouse look, wheel,
    /// panel changes, actions); see crates/volsky-viewer/src/replay.rs.
    #[arg(long)]
    input_replay: Option<PathBuf>,
    /// Where "Save scene" (Ctrl+S) writes the current view and parameters.
    #[arg(long, default_value = "volsky-view.toml")]
    save_scene: PathBuf,
    /// No window: paint the same frames offscreen (needs --frames).
    #[arg(long)]
    offscreen: bool,
    /// With --frames: frame times and resident memory over the run, as JSON.
    #[arg(long)]
    stats_json: Option<PathBuf>,
}

fn parse_size(flag: &str, s: &str) -> Result<(u32, u32), Error> {
    use volsky_viewer::replay::{WINDOW_MAX, WINDOW_MIN};
    let bad = || param(flag, s, &format!("WIDTHxHEIGHT, each {WINDOW_MIN} ..= {WINDOW_MAX}, e.g. 1280x720"));
    let (w, h) = s.split_once('x').ok_or_else(bad)?;
    let w: u32 = w.trim().parse().map_err(|_| bad())?;
    let h: u32 = h.trim().parse().map_err(|_| bad())?;
    if !(WINDOW_MIN..=WINDOW_MAX).contains(&w) || !(WINDOW_MIN..=WINDOW_MAX).contains(&h) {
        return Err(bad());
    }
    Ok((w, h))
}

pub fn run(args: ViewArgs) -> Result<(), Error> {
    let method = Method::parse(&args.method)?;
    let compare = args.compare.as_deref().map(|c| Method::parse_field("--compare", c)).transpose()?;
    let window_size = parse_size("--window", &args.window)?;
    let render_size = match (args.width, args.height) {
        (Some(w), Some(h)) => {
            for (flag, v) in [("--width", w), ("--height", h)] {
                if !(16..=8192).contains(&v) {
                    return Err(param(flag, v, "16 ..= 8192"));
                }
            }
            Some((w, h))
        }
        _ => None,
    };
    if let Some(n) = args.frames {
        if n == 0 {
            return Err(param("--frames", n, "at least 1"));
        }
    }
    if let Some(p) = &args.screenshot {
        check_extension("--screenshot", p, "png")?;
    }
    if let Some(p) = &args.stats_json {
        check_extension("--stats-json", p, "json")?;
    }
    check_extension("--save-scene", &args.save_scene, "toml")?;
    let replay = args.input_replay.as_deref().map(Replay::load).transpose()?;
    volsky_viewer::run(ViewOptions {
        scene: args.scene,
        method,
        compare,
        render_size,
        window_size,
        vsync: !args.no_vsync,
        frames: args.frames,
        screenshot: args.screenshot,
        replay,
        save_scene: args.save_scene,
        offscreen: args.offscreen,
        stats_json: args.stats_json,
    })
}

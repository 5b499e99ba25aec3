//! Input replay: a TOML file that scripts keys, the mouse and panel changes
//! by frame number, so that a headless run (or a test) drives the viewer as
//! a user would.
//!
//! ```toml
//! [[event]]
//! frame = 0
//! key = "W"            # held from frame 0 ...
//! [[event]]
//! frame = 30
//! key = "W"
//! down = false         # ... to frame 30
//! [[event]]
//! frame = 10
//! look = [120.0, -30.0] # mouse-look drag, pixels (x right, y down)
//! [[event]]
//! frame = 12
//! wheel = 2.0          # wheel notches: speed x 1.2 each
//! [[event]]
//! frame = 40
//! set = "time_of_day_h" # a panel field (Viewer::set) or a scene field
//! value = 17.5          # ("atmosphere.mie_g", "fog.height_fog.density" ...)
//! [[event]]
//! frame = 50
//! window = [800, 450]  # resize the window (logical pixels) or the
//!                      # offscreen image
//! [[event]]
//! frame = 59
//! action = "save_scene" # or "screenshot", "reload_scene", "flip" (FLIP
//!                       # against brute force, also in --stats-json)
//! path = "view.toml"
//! ```

use serde::Deserialize;
use std::path::{Path, PathBuf};
use volsky::{Error, ParamError};

/// A replayed key: egui's key names ("W", "ArrowUp", "F12" ...) or "Shift".
#[derive(Debug, Clone, PartialEq)]
pub enum ReplayKey {
    Key(egui::Key),
    Shift,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Action {
    Screenshot(Option<PathBuf>),
    SaveScene(Option<PathBuf>),
    ReloadScene,
    /// FLIP of the view against brute force (the Debug panel's button).
    Flip,
}

#[derive(Debug, Clone, PartialEq)]
pub enum EventKind {
    Key {
        key: ReplayKey,
        down: bool,
    },
    Look([f64; 2]),
    Wheel(f64),
    Set {
        field: String,
        value: toml::Value,
    },
    /// A new window size, logical pixels.
    Window([u32; 2]),
    Action(Action),
}

#[derive(Debug, Clone, PartialEq)]
pub struct ReplayEvent {
    pub frame: u32,
    pub kind: EventKind,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFile {
    #[serde(default)]
    event: Vec<RawEvent>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawEvent {
    frame: u32,
    key: Option<String>,
    down: Option<bool>,
    look: Option<[f64; 2]>,
    wheel: Option<f64>,
    set: Option<String>,
    value: Option<toml::Value>,
    window: Option<[u32; 2]>,
    action: Option<String>,
    path: Option<PathBuf>,
}

/// The sizes a replayed window may take, pixels a side.
pub const WINDOW_MIN: u32 = 64;
pub const WINDOW_MAX: u32 = 8192;

/// The replay's events, in frame order (a file's order within a frame).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Replay {
    pub events: Vec<ReplayEvent>,
}

fn bad(field: String, value: impl ToString, allowed: &str) -> Error {
    Error::Param(ParamError { field, value: value.to_string(), allowed: allowed.into() })
}

impl Replay {
    pub fn load(path: &Path) -> Result<Replay, Error> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| Error::Input { path: path.display().to_string(), message: e.to_string() })?;
        Self::parse(&text, &path.display().to_string())
    }

    pub fn parse(text: &str, path: &str) -> Result<Replay, Error> {
        let raw: RawFile =
            toml::from_str(text).map_err(|e| Error::SceneParse { path: path.into(), message: e.to_string() })?;
        let mut events = Vec::new();
        for (i, e) in raw.event.into_iter().enumerate() {
            let field = |name: &str| format!("{path}: event[{i}].{name}");
            let given = [
                e.key.is_some(),
                e.look.is_some(),
                e.wheel.is_some(),
                e.set.is_some(),
                e.window.is_some(),
                e.action.is_some(),
            ];
            if given.iter().filter(|g| **g).count() != 1 {
                return Err(bad(
                    format!("{path}: event[{i}]"),
                    format!("frame {}", e.frame),
                    "exactly one of key, look, wheel, set, window, action",
                ));
            }
            let kind = if let Some(k) = e.key {
                let key = if k.eq_ignore_ascii_case("shift") {
                    ReplayKey::Shift
                } else {
                    ReplayKey::Key(egui::Key::from_name(&k).ok_or_else(|| {
                        bad(field("key"), &k, "an egui key name (W, A, S, D, Q, E, R, F, ArrowUp, F12 ...) or Shift")
                    })?)
                };
                EventKind::Key { key, down: e.down.unwrap_or(true) }
            } else if let Some(l) = e.look {
                if !l.iter().all(|v| v.is_finite()) {
                    return Err(bad(field("look"), format!("{l:?}"), "two finite numbers of pixels"));
                }
                EventKind::Look(l)
            } else if let Some(w) = e.wheel {
                if !(w.is_finite() && w.abs() <= 100.0) {
                    return Err(bad(field("wheel"), w, "-100 ..= 100 notches"));
                }
                EventKind::Wheel(w)
            } else if let Some(s) = e.set {
                let value = e.value.ok_or_else(|| bad(field("value"), "(missing)", "a value for the field set"))?;
                EventKind::Set { field: s, value }
            } else if let Some(w) = e.window {
                if !w.iter().all(|v| (WINDOW_MIN..=WINDOW_MAX).contains(v)) {
                    return Err(bad(
                        field("window"),
                        format!("{w:?}"),
                        &format!("{WINDOW_MIN} ..= {WINDOW_MAX} pixels a side"),
                    ));
                }
                EventKind::Window(w)
            } else {
                let a = e.action.expect("one was given");
                EventKind::Action(match a.as_str() {
                    "screenshot" => Action::Screenshot(e.path),
                    "save_scene" => Action::SaveScene(e.path),
                    "reload_scene" => Action::ReloadScene,
                    "flip" => Action::Flip,
                    _ => return Err(bad(field("action"), &a, "screenshot, save_scene, reload_scene, flip")),
                })
            };
            events.push(ReplayEvent { frame: e.frame, kind });
        }
        events.sort_by_key(|e| e.frame);
        Ok(Replay { events })
    }

    /// The events of frame `frame`.
    pub fn at(&self, frame: u32) -> impl Iterator<Item = &ReplayEvent> {
        self.events.iter().filter(move |e| e.frame == frame)
    }

    pub fn last_frame(&self) -> Option<u32> {
        self.events.last().map(|e| e.frame)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_replay_parses_in_frame_order() {
        let r = Replay::parse(
            r#"
            [[event]]
            frame = 5
            set = "time_of_day_h"
            value = 17.5
            [[event]]
            frame = 0
            key = "W"
            [[event]]
            frame = 3
            key = "shift"
            down = false
            [[event]]
            frame = 4
            action = "save_scene"
            path = "a.toml"
            [[event]]
            frame = 6
            window = [800, 450]
            "#,
            "r.toml",
        )
        .unwrap();
        let frames: Vec<u32> = r.events.iter().map(|e| e.frame).collect();
        assert_eq!(frames, [0, 3, 4, 5, 6]);
        assert_eq!(r.events[4].kind, EventKind::Window([800, 450]));
        assert_eq!(r.events[0].kind, EventKind::Key { key: ReplayKey::Key(egui::Key::W), down: true });
        assert_eq!(r.events[1].kind, EventKind::Key { key: ReplayKey::Shift, down: false });
        assert_eq!(r.events[2].kind, EventKind::Action(Action::SaveScene(Some("a.toml".into()))));
        assert_eq!(r.at(5).count(), 1);
    }

    #[test]
    fn bad_events_name_their_field() {
        let e = Replay::parse("[[event]]\nframe = 1\nkey = \"Banana\"\n", "r.toml").unwrap_err();
        assert!(e.is_user_input());
        assert!(e.to_string().contains("event[0].key"), "{e}");
        let e = Replay::parse("[[event]]\nframe = 1\nkey = \"W\"\nwheel = 1.0\n", "r.toml").unwrap_err();
        assert!(e.to_string().contains("exactly one of"), "{e}");
        let e = Replay::parse("[[event]]\nframe = 1\naction = \"dance\"\n", "r.toml").unwrap_err();
        assert!(e.to_string().contains("event[0].action"), "{e}");
        let e = Replay::parse("[[event]]\nframe = 1\nbogus = 3\n", "r.toml").unwrap_err();
        assert!(e.is_user_input(), "{e}");
    }
}

//! The viewer's state and its frame: input, panels, camera, the renders
//! (only when something changed) and the painted UI. The window
//! (`window.rs`) and the offscreen host (`offscreen.rs`) both drive it, so
//! that tests run the same code a user sees.

use crate::camera::{CameraController, CameraMode, Controls, Pose};
use crate::clock::SunClock;
use crate::perf::PerfHistory;
use crate::replay::{Action, EventKind, Replay, ReplayKey};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::time::SystemTime;
use volsky::composite::image_io;
use volsky::far::DebugView;
use volsky::world::{ground_z, Heightfield};
use volsky::{Context, Error, FrameStats, Method, ParamError, RenderOptions, Renderer, Scene};

/// The least height above the ground the camera is kept at. units: m
pub const MIN_CLEARANCE_M: f64 = 2.0;

/// How `volsky view` was asked to run.
#[derive(Debug, Clone)]
pub struct ViewOptions {
    /// An embedded scene name or a scene file; None for the default scene.
    pub scene: Option<String>,
    pub method: Method,
    /// A second method, shown on the right of a split screen.
    pub compare: Option<Method>,
    /// A fixed render size; None follows the view's size in the window.
    pub render_size: Option<(u32, u32)>,
    /// The window's inner size. units: logical pixels
    pub window_size: (u32, u32),
    pub vsync: bool,
    /// Run this many frames, then write the screenshot and exit.
    pub frames: Option<u32>,
    pub screenshot: Option<PathBuf>,
    pub replay: Option<Replay>,
    /// Where "save scene" writes.
    pub save_scene: PathBuf,
    /// Render without a window (no display needed).
    pub offscreen: bool,
    /// Frame times and memory over the run, as JSON.
    pub stats_json: Option<PathBuf>,
}

impl Default for ViewOptions {
    fn default() -> Self {
        Self {
            scene: None,
            method: Method::Volsky,
            compare: None,
            render_size: None,
            window_size: (1280, 720),
            vsync: true,
            frames: None,
            screenshot: None,
            replay: None,
            save_scene: PathBuf::from("volsky-view.toml"),
            offscreen: false,
            stats_json: None,
        }
    }
}

/// Where the scene came from, for reloads.
struct SceneSource {
    label: String,
    path: Option<PathBuf>,
    modified: Option<SystemTime>,
    checked_at: f64,
}

fn modified(path: &Path) -> Option<SystemTime> {
    std::fs::metadata(path).and_then(|m| m.modified()).ok()
}

/// One side of the view: a renderer and its image in egui.
struct ViewSide {
    renderer: Renderer,
    texture: Option<(egui::TextureId, (u32, u32))>,
    stats: Option<FrameStats>,
    /// The exposure the side's last frame was displayed at (FLIP compares
    /// at it). units: sr nm m^2 W^-1
    exposure: Option<f64>,
}

/// What the last render was made from; a frame that would render the same
/// renders nothing.
#[derive(Clone, PartialEq)]
struct RenderKey {
    scene: Scene,
    methods: (Method, Option<Method>),
    debug: DebugView,
    froxel_slice: Option<u32>,
    shadow_map: bool,
    frame_index: u32,
}

/// FLIP of the view against brute force, on demand.
pub struct FlipView {
    pub mean: f64,
    pub p99: f64,
    pub reference_steps: u32,
    pub texture: egui::TextureHandle,
}

/// A screenshot the host takes after painting: the window's image here.
pub struct ScreenshotRequest {
    pub path: PathBuf,
}

pub struct Viewer {
    pub(crate) ctx: Context,
    pub(crate) egui_ctx: egui::Context,
    pub(crate) egui_renderer: egui_wgpu::Renderer,
    pub(crate) scene: Scene,
    source: SceneSource,
    terrain: (volsky::params::Terrain, f64, Heightfield),
    pub(crate) pose: Pose,
    pub(crate) controller: CameraController,
    pub(crate) clock: SunClock,
    pub(crate) sun_follows_clock: bool,
    pub(crate) animate_fog: bool,
    pub(crate) method: Method,
    pub(crate) compare: Option<Method>,
    /// Where the split screen divides, as a fraction of the view's width.
    pub(crate) split: f32,
    sides: Vec<ViewSide>,
    last_key: Option<RenderKey>,
    /// The passes the last render ran (empty when this frame rendered nothing).
    pub(crate) passes_this_frame: Vec<(String, f64)>,
    pub(crate) debug: DebugView,
    pub(crate) froxel_slice: Option<u32>,
    pub(crate) show_shadow_map: bool,
    pub(crate) shadow_texture: Option<egui::TextureHandle>,
    pub(crate) flip: Option<FlipView>,
    pub(crate) flip_steps: u32,
    pub(crate) flip_requested: bool,
    /// A window size that a replay asked for, for the host to apply.
    pub window_request: Option<[u32; 2]>,
    pub(crate) perf: PerfHistory,
    pub(crate) error: Option<String>,
    /// The error shown, and whether the user's input caused it (the exit
    /// code of a run with --frames).
    last_error: Option<(String, bool)>,
    pub(crate) status: String,
    /// Fields clamped after an out-of-range entry, until this time. units: s
    pub(crate) marked: HashMap<String, f64>,
    pub(crate) render_scale: f32,
    pub(crate) show_overlay: bool,
    pub(crate) jitter: bool,
    pub(crate) render_size: Option<(u32, u32)>,
    pub(crate) save_path: PathBuf,
    pub(crate) new_bookmark: String,
    replay: Replay,
    replay_shift: bool,
    pending_look: [f64; 2],
    pending_wheel: f64,
    /// Frames run so far.
    pub frame: u32,
    /// Seconds of viewing so far (fixed steps with --frames). units: s
    pub(crate) time: f64,
    renders: u32,
    pub(crate) screenshots: Vec<ScreenshotRequest>,
    pub(crate) device_lost: std::sync::Arc<std::sync::Mutex<Option<String>>>,
    /// When the last frame began (the overlay's FPS and the run's wall-clock
    /// frame times).
    last_frame_at: Option<std::time::Instant>,
}

fn param(field: &str, value: impl ToString, allowed: &str) -> Error {
    Error::Param(ParamError { field: field.into(), value: value.to_string(), allowed: allowed.into() })
}

/// The scene named on the command line: an embedded name or a file.
fn load_scene(name: Option<&str>) -> Result<(Scene, SceneSource), Error> {
    let scene = match name {
        Some(n) => Scene::named_or_file(n)?,
        None => Scene::default_scene(),
    };
    let label = name.unwrap_or("default").to_string();
    let path = name.filter(|n| !volsky::params::EMBEDDED_SCENES.iter().any(|(e, _)| e == n)).map(PathBuf::from);
    let modified = path.as_deref().and_then(modified);
    Ok((scene, SceneSource { label, path, modified, checked_at: 0.0 }))
}

/// The camera of a scene as a pose, its height above the ground resolved.
fn pose_of(scene: &Scene, hf: &Heightfield) -> Pose {
    let p = volsky::world::camera_world_position(scene, hf);
    let c = &scene.camera;
    Pose { position: p, yaw_deg: c.yaw_deg, pitch_deg: c.pitch_deg, roll_deg: c.roll_deg }
}

impl Viewer {
    pub fn new(mut ctx: Context, output_format: wgpu::TextureFormat, opts: &ViewOptions) -> Result<Viewer, Error> {
        // A viewer renders frame after frame: on lavapipe its renderers
        // read their parameter blocks from storage buffers, so that memory
        // stays flat (volsky::gpu::ParameterBinding).
        ctx.bind_for_many_frames();
        let (mut scene, source) = load_scene(opts.scene.as_deref())?;
        let hf = volsky::world::check_scene(&scene)?;
        if opts.compare == Some(opts.method) {
            return Err(param(
                "--compare",
                opts.method.name(),
                "a method other than --method's (the split screen compares two)",
            ));
        }
        let pose = pose_of(&scene, &hf);
        scene.camera.agl_m = None;
        let egui_renderer = egui_wgpu::Renderer::new(&ctx.device, output_format, egui_wgpu::RendererOptions::default());
        let egui_ctx = egui::Context::default();
        let device_lost = std::sync::Arc::new(std::sync::Mutex::new(None));
        let lost = device_lost.clone();
        ctx.device.set_device_lost_callback(move |reason, message| {
            let m = format!("the GPU device was lost ({reason:?}): {message}");
            eprintln!("volsky view: {m}");
            *lost.lock().expect("no panic holds it") = Some(m);
        });
        let side =
            |ctx: &Context| ViewSide { renderer: Renderer::new(ctx), texture: None, stats: None, exposure: None };
        let mut sides = vec![side(&ctx)];
        if opts.compare.is_some() {
            sides.push(side(&ctx));
        }
        Ok(Viewer {
            egui_renderer,
            egui_ctx,
            terrain: (scene.terrain.clone(), scene.atmosphere.bottom_radius_m, hf),
            scene,
            source,
            pose,
            controller: CameraController::default(),
            clock: SunClock::default(),
            sun_follows_clock: false,
            animate_fog: false,
            method: opts.method,
            compare: opts.compare,
            split: 0.5,
            sides,
            last_key: None,
            passes_this_frame: Vec::new(),
            debug: DebugView::None,
            froxel_slice: None,
            show_shadow_map: false,
            shadow_texture: None,
            flip: None,
            flip_steps: 256,
            flip_requested: false,
            window_request: None,
            perf: PerfHistory::default(),
            error: None,
            last_error: None,
            status: String::new(),
            marked: HashMap::new(),
            render_scale: 1.0,
            show_overlay: true,
            jitter: false,
            render_size: opts.render_size,
            save_path: opts.save_scene.clone(),
            new_bookmark: String::new(),
            replay: opts.replay.clone().unwrap_or_default(),
            replay_shift: false,
            pending_look: [0.0; 2],
            pending_wheel: 0.0,
            frame: 0,
            time: 0.0,
            renders: 0,
            screenshots: Vec::new(),
            device_lost,
            last_frame_at: None,
            ctx,
        })
    }

    pub fn adapter(&self) -> String {
        self.ctx.adapter_name()
    }

    /// The scene as the last frame rendered it.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    pub fn pose(&self) -> Pose {
        self.pose
    }

    /// Shows an error in the window and on stderr.
    pub(crate) fn report(&mut self, e: impl std::fmt::Display) {
        self.report_as(e, false);
    }

    fn report_as(&mut self, e: impl std::fmt::Display, user_input: bool) {
        let m = e.to_string();
        eprintln!("volsky view: {m}");
        self.error = Some(m.clone());
        self.last_error = Some((m, user_input));
    }

    fn clear_error(&mut self) {
        self.error = None;
        self.last_error = None;
    }

    /// The error on screen, if any, and whether it was the user's input.
    pub fn last_error(&self) -> Option<(String, bool)> {
        self.error.as_ref().and(self.last_error.clone())
    }

    /// One frame: replay events, the panels, the camera, a render if
    /// anything changed, and the UI's shapes. `dt` is the time since the
    /// last frame. units: s
    pub fn run_frame(&mut self, mut raw: egui::RawInput, dt: f64) -> egui::FullOutput {
        self.time += dt;
        // A replay types into the window as if it had the keyboard focus:
        // egui drops held keys when the window loses it, and in a virtual
        // display without a window manager it never has it.
        if !self.replay.events.is_empty() {
            raw.focused = true;
            raw.events.retain(|e| !matches!(e, egui::Event::WindowFocused(false)));
        }
        self.apply_replay(&mut raw);
        if let Some(m) = self.device_lost.lock().expect("no panic holds it").clone() {
            self.error = Some(m);
        }
        self.check_reload();
        let egui_ctx = self.egui_ctx.clone();
        let out = egui_ctx.run_ui(raw, |ui| self.ui(ui, dt));
        self.frame += 1;
        out
    }

    /// Applies this frame's replay events: keys go to egui as key events,
    /// the mouse to the camera, panel changes to their fields.
    fn apply_replay(&mut self, raw: &mut egui::RawInput) {
        let events: Vec<_> = self.replay.at(self.frame).cloned().collect();
        for e in events {
            match e.kind {
                EventKind::Key { key: ReplayKey::Shift, down } => {
                    self.replay_shift = down;
                    let modifiers = egui::Modifiers { shift: down, ..Default::default() };
                    raw.events.push(egui::Event::ModifiersChanged(modifiers));
                }
                EventKind::Key { key: ReplayKey::Key(key), down } => raw.events.push(egui::Event::Key {
                    key,
                    physical_key: None,
                    pressed: down,
                    repeat: false,
                    modifiers: egui::Modifiers { shift: self.replay_shift, ..Default::default() },
                }),
                EventKind::Look(l) => {
                    self.pending_look[0] += l[0];
                    self.pending_look[1] += l[1];
                }
                EventKind::Wheel(w) => self.pending_wheel += w,
                EventKind::Set { field, value } => {
                    if let Err(err) = self.set(&field, &value) {
                        let user = err.is_user_input();
                        self.report_as(format!("replay frame {}: {err}", self.frame), user);
                    }
                }
                EventKind::Action(Action::Screenshot(p)) => {
                    let path = p.unwrap_or_else(|| PathBuf::from(format!("volsky-view-{}.png", self.frame)));
                    self.screenshots.push(ScreenshotRequest { path });
                }
                EventKind::Action(Action::SaveScene(p)) => {
                    let path = p.unwrap_or_else(|| self.save_path.clone());
                    self.save_scene(&path);
                }
                EventKind::Window(size) => self.window_request = Some(size),
                EventKind::Action(Action::ReloadScene) => self.reload(),
                EventKind::Action(Action::Flip) => self.flip_requested = true,
            }
        }
    }

    /// Sets a panel field by name (input replays): the viewer's own
    /// (time_of_day_h, method, compare, camera.mode, ...) or any scene
    /// field by its dotted path in the scene file.
    pub fn set(&mut self, field: &str, value: &toml::Value) -> Result<(), Error> {
        let num = || {
            value
                .as_float()
                .or_else(|| value.as_integer().map(|i| i as f64))
                .filter(|v| v.is_finite())
                .ok_or_else(|| param(field, value, "a number"))
        };
        let text = || value.as_str().ok_or_else(|| param(field, value, "a string"));
        let boolean = || value.as_bool().ok_or_else(|| param(field, value, "true or false"));
        let in_range =
            |v: f64, lo: f64, hi: f64| volsky::params::check_range(field, v, lo, hi).map_err(Error::Param).map(|_| v);
        match field {
            "time_of_day_h" => {
                self.clock.hours = in_range(num()?, 0.0, 24.0)?;
                self.sun_follows_clock = true;
            }
            "clock.latitude_deg" => self.clock.latitude_deg = in_range(num()?, -90.0, 90.0)?,
            "clock.day_of_year" => self.clock.day_of_year = in_range(num()?, 1.0, 365.0)? as u32,
            "clock.hours_per_second" => self.clock.hours_per_second = in_range(num()?, -24.0, 24.0)?,
            "sun_follows_clock" => self.sun_follows_clock = boolean()?,
            "animate_fog" => self.animate_fog = boolean()?,
            "show_overlay" => self.show_overlay = boolean()?,
            "method" => self.method = Method::parse_field(field, text()?)?,
            "compare" => {
                let m = Method::parse_field(field, text()?)?;
                self.set_compare(Some(m));
            }
            "camera.mode" => {
                self.controller.mode = match text()? {
                    "free" => CameraMode::Free,
                    "flight" => CameraMode::Flight,
                    other => return Err(param(field, other, "free, flight")),
                }
            }
            "camera.speed_mps" => {
                self.controller.speed_mps =
                    in_range(num()?, crate::camera::SPEED_RANGE.0, crate::camera::SPEED_RANGE.1)?
            }
            "camera.airspeed_mps" => {
                let (lo, hi) = crate::camera::AIRSPEED_RANGE;
                self.controller.airspeed_mps = in_range(num()?, lo, hi)?
            }
            "preset" => self.scene.quality.apply_preset(text()?)?,
            "debug" => self.debug = DebugView::parse(text()?)?,
            _ => {
                let mut scene = set_scene_field(&self.scene, field, value)?;
                scene.validate()?;
                if field.starts_with("camera.") {
                    let hf = &self.terrain.2;
                    self.pose = pose_of(&scene, hf);
                    scene.camera.agl_m = None;
                }
                self.scene = scene;
            }
        }
        Ok(())
    }

    pub(crate) fn set_compare(&mut self, m: Option<Method>) {
        self.compare = m.filter(|m| *m != self.method);
        if self.compare.is_some() && self.sides.len() < 2 {
            self.sides.push(ViewSide {
                renderer: Renderer::new(&self.ctx),
                texture: None,
                stats: None,
                exposure: None,
            });
        }
    }

    /// Reloads the scene file when it changed on disk (checked twice a
    /// second). A file that fails to load leaves the scene as it was.
    fn check_reload(&mut self) {
        let Some(path) = self.source.path.clone() else { return };
        if self.time - self.source.checked_at < 0.5 {
            return;
        }
        self.source.checked_at = self.time;
        let m = modified(&path);
        if m != self.source.modified {
            self.source.modified = m;
            self.reload();
        }
    }

    pub(crate) fn reload(&mut self) {
        let name = self.source.path.as_ref().map(|p| p.display().to_string()).unwrap_or(self.source.label.clone());
        match Scene::named_or_file(&name).and_then(|s| volsky::world::check_scene(&s).map(|hf| (s, hf))) {
            Ok((mut scene, hf)) => {
                self.pose = pose_of(&scene, &hf);
                scene.camera.agl_m = None;
                if let Some((w, h)) = self.render_size {
                    (scene.output.width, scene.output.height) = (w, h);
                }
                self.terrain = (scene.terrain.clone(), scene.atmosphere.bottom_radius_m, hf);
                self.scene = scene;
                self.clear_error();
                self.status = format!("reloaded {name}");
            }
            Err(e) => self.report_as(format!("reloading {name}: {e} (the scene is unchanged)"), true),
        }
    }

    /// Writes the current view and parameters as a scene file that
    /// `volsky render --scene` reproduces.
    pub(crate) fn save_scene(&mut self, path: &Path) {
        let text = format!(
            "# Saved by volsky view (frame {}, method {}); `volsky render --scene {} --method {}` renders this view.\n{}",
            self.frame,
            self.method.name(),
            path.display(),
            self.method.name(),
            self.scene.to_toml()
        );
        match std::fs::write(path, text) {
            Ok(()) => self.status = format!("saved {}", path.display()),
            Err(e) => self.report(format!("cannot write {}: {e}", path.display())),
        }
    }

    /// The camera input of this frame, from egui's keys (unless a text
    /// field has the keyboard) and the mouse.
    fn controls(&mut self, ui: &egui::Ui, look: [f64; 2], wheel: f64) -> Controls {
        let typing = ui.ctx().egui_wants_keyboard_input();
        let axis = |pos: egui::Key, neg: egui::Key| {
            if typing {
                return 0.0;
            }
            ui.input(|i| (i.key_down(pos) as i32 - i.key_down(neg) as i32) as f64)
        };
        use egui::Key;
        let pending_look = std::mem::take(&mut self.pending_look);
        let pending_wheel = std::mem::take(&mut self.pending_wheel);
        Controls {
            forward: axis(Key::W, Key::S),
            right: axis(Key::D, Key::A),
            up: axis(Key::E, Key::Q),
            throttle: axis(Key::R, Key::F),
            look: [look[0] + pending_look[0], look[1] + pending_look[1]],
            wheel: wheel + pending_wheel,
            fast: ui.input(|i| i.modifiers.shift),
        }
    }

    /// Moves the camera and the sun, keeping the camera above the ground.
    fn advance(&mut self, controls: &Controls, dt: f64) {
        self.controller.update(&mut self.pose, controls, dt);
        let (_, r, hf) = &self.terrain;
        let ground = ground_z(hf, *r, self.pose.position.x, self.pose.position.y);
        self.pose.position.z = self.pose.position.z.max(ground + MIN_CLEARANCE_M);
        let c = &mut self.scene.camera;
        c.position_m = self.pose.position.to_array();
        c.yaw_deg = self.pose.yaw_deg;
        c.pitch_deg = self.pose.pitch_deg;
        c.roll_deg = self.pose.roll_deg;
        if self.sun_follows_clock {
            self.clock.advance(dt);
            let (el, az) = self.clock.sun();
            self.scene.sun.elevation_deg = el;
            self.scene.sun.azimuth_deg = az;
        }
        if self.animate_fog {
            self.scene.fog.time_s += dt;
        }
        if self.terrain.0 != self.scene.terrain || self.terrain.1 != self.scene.atmosphere.bottom_radius_m {
            let hf = Heightfield::generate(&self.scene.terrain, self.scene.atmosphere.bottom_radius_m);
            self.terrain = (self.scene.terrain.clone(), self.scene.atmosphere.bottom_radius_m, hf);
        }
    }

    /// Height of the camera above the ground at its x, y. units: m
    pub fn height_above_ground(&self) -> f64 {
        let (_, r, hf) = &self.terrain;
        self.pose.position.z - ground_z(hf, *r, self.pose.position.x, self.pose.position.y)
    }

    fn render_key(&self) -> RenderKey {
        RenderKey {
            scene: self.scene.clone(),
            methods: (self.method, self.compare),
            debug: self.debug,
            froxel_slice: self.froxel_slice,
            shadow_map: self.show_shadow_map,
            frame_index: if self.jitter { self.renders } else { 0 },
        }
    }

    fn options_for(&self, method: Method, first: bool, images: bool) -> RenderOptions {
        let volsky_view = method == Method::Volsky;
        RenderOptions {
            read_shadow_map: first && self.show_shadow_map,
            debug: if volsky_view { self.debug } else { DebugView::None },
            frame_index: if self.jitter { self.renders } else { 0 },
            debug_froxels: self.froxel_slice.filter(|_| volsky_view && self.scene.has_media()),
            keep_images_on_gpu: !images,
            reuse_unchanged: true,
        }
    }

    /// Renders both sides if anything that they depend on changed.
    fn render_if_changed(&mut self) {
        self.passes_this_frame.clear();
        let key = self.render_key();
        if self.last_key.as_ref() == Some(&key) {
            return;
        }
        let methods: Vec<Method> = std::iter::once(self.method).chain(self.compare).collect();
        for (i, method) in methods.into_iter().enumerate() {
            let options = self.options_for(method, i == 0, false);
            let result = self.sides[i].renderer.render(&self.scene, method, &options);
            match result {
                Ok(frame) => {
                    if i == 0 {
                        self.passes_this_frame = frame.stats.passes.clone();
                        self.perf.push_render(frame.stats.total_ms, &frame.stats.passes);
                        if let Some(depths) = &frame.shadow_map {
                            self.shadow_texture =
                                Some(shadow_map_texture(&self.egui_ctx, depths, self.scene.quality.shadow_map_size));
                        }
                    }
                    self.sides[i].stats = Some(frame.stats);
                    self.sides[i].exposure = Some(frame.exposure.exposure);
                    self.register_texture(i);
                    if self.error.as_deref().is_some_and(|e| e.starts_with("render: ")) {
                        self.clear_error();
                    }
                }
                Err(e) => {
                    let user = e.is_user_input();
                    self.report_as(format!("render: {e}"), user);
                    break;
                }
            }
        }
        self.renders += 1;
        self.last_key = Some(key);
    }

    /// Shows side `i`'s display image in egui (registered once per size).
    fn register_texture(&mut self, i: usize) {
        let side = &mut self.sides[i];
        let Some(texture) = side.renderer.display_texture() else { return };
        let size = (texture.width(), texture.height());
        if side.texture.is_some_and(|(_, s)| s == size) {
            return;
        }
        let view = texture.create_view(&Default::default());
        let (device, filter) = (&self.ctx.device, wgpu::FilterMode::Linear);
        let id = match side.texture {
            Some((id, _)) => {
                self.egui_renderer.update_egui_texture_from_wgpu_texture(device, &view, filter, id);
                id
            }
            None => self.egui_renderer.register_native_texture(device, &view, filter),
        };
        side.texture = Some((id, size));
    }

    pub(crate) fn side_texture(&self, i: usize) -> Option<egui::TextureId> {
        self.sides.get(i).and_then(|s| s.texture.map(|(id, _)| id))
    }

    pub(crate) fn side_stats(&self, i: usize) -> Option<&FrameStats> {
        self.sides.get(i).and_then(|s| s.stats.as_ref())
    }

    /// The render size for a view of `px` physical pixels.
    fn render_size_for(&self, px: egui::Vec2) -> (u32, u32) {
        if let Some(s) = self.render_size {
            return s;
        }
        let s = self.render_scale as f64;
        let even = |v: f32| (((v as f64 * s) as u32) & !1).clamp(16, 8192);
        (even(px.x), even(px.y))
    }

    /// The whole UI of one frame.
    fn ui(&mut self, ui: &mut egui::Ui, dt: f64) {
        crate::panels::side_panel(self, ui);
        let frame = egui::Frame::NONE.fill(egui::Color32::from_gray(10));
        egui::CentralPanel::default().frame(frame).show(ui, |ui| {
            let rect = ui.available_rect_before_wrap();
            let response = ui.allocate_rect(rect, egui::Sense::click_and_drag());
            let ppp = ui.ctx().pixels_per_point();
            let (w, h) = self.render_size_for(rect.size() * ppp);
            (self.scene.output.width, self.scene.output.height) = (w, h);
            let drag = if response.dragged() { response.drag_delta() } else { egui::Vec2::ZERO };
            let wheel = if response.hovered() { ui.input(|i| i.smooth_scroll_delta.y) as f64 / 50.0 } else { 0.0 };
            let controls = self.controls(ui, [drag.x as f64 * ppp as f64, drag.y as f64 * ppp as f64], wheel);
            self.advance(&controls, dt);
            if ui.input(|i| i.key_pressed(egui::Key::F12)) && !ui.ctx().egui_wants_keyboard_input() {
                let path = PathBuf::from(format!("volsky-view-{}.png", self.frame));
                self.screenshots.push(ScreenshotRequest { path });
            }
            self.render_if_changed();
            if self.flip_requested {
                self.flip_requested = false;
                self.compute_flip();
            }
            self.paint_view(ui, rect, (w, h));
            if self.show_overlay {
                crate::panels::overlay(self, ui, rect);
            }
        });
        crate::panels::debug_windows(self, ui);
        let now = std::time::Instant::now();
        let wall = self.last_frame_at.map_or(dt, |t| now.duration_since(t).as_secs_f64());
        self.last_frame_at = Some(now);
        self.perf.push_frame(dt, wall, crate::perf::memory());
    }

    /// The image (or the two halves of a split screen), fitted to the view.
    fn paint_view(&self, ui: &egui::Ui, rect: egui::Rect, size: (u32, u32)) {
        let aspect = size.0 as f32 / size.1 as f32;
        let fitted = if rect.width() / rect.height() > aspect {
            egui::Rect::from_center_size(rect.center(), egui::vec2(rect.height() * aspect, rect.height()))
        } else {
            egui::Rect::from_center_size(rect.center(), egui::vec2(rect.width(), rect.width() / aspect))
        };
        let painter = ui.painter_at(rect);
        let white = egui::Color32::WHITE;
        let Some(a) = self.side_texture(0) else { return };
        match (self.compare, self.side_texture(1)) {
            (Some(_), Some(b)) => {
                let s = self.split.clamp(0.0, 1.0);
                let x = fitted.left() + fitted.width() * s;
                let left = egui::Rect::from_min_max(fitted.min, egui::pos2(x, fitted.bottom()));
                let right = egui::Rect::from_min_max(egui::pos2(x, fitted.top()), fitted.max);
                let uv = |r0: f32, r1: f32| egui::Rect::from_min_max(egui::pos2(r0, 0.0), egui::pos2(r1, 1.0));
                painter.image(a, left, uv(0.0, s), white);
                painter.image(b, right, uv(s, 1.0), white);
                painter.line_segment([egui::pos2(x, fitted.top()), egui::pos2(x, fitted.bottom())], (1.5, white));
            }
            _ => {
                let uv = egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0));
                painter.image(a, fitted, uv, white);
            }
        }
    }

    /// FLIP of the current view against brute force with `flip_steps`
    /// steps, at the same fixed exposure (the one the view was displayed
    /// at, this frame's render), shown as a heat map with its mean.
    fn compute_flip(&mut self) {
        let method = self.method;
        let run = |v: &mut Viewer| -> Result<FlipView, Error> {
            let exposure = v.sides[0].exposure.ok_or_else(|| Error::Gpu("FLIP: the view has not rendered".into()))?;
            let options = v.options_for(method, false, true);
            let options = RenderOptions { debug: DebugView::None, debug_froxels: None, ..options };
            let mut reference_scene = v.scene.clone();
            reference_scene.quality.steps = v.flip_steps;
            reference_scene.output.set_fixed_exposure(exposure);
            let mut test_scene = v.scene.clone();
            test_scene.output.set_fixed_exposure(exposure);
            let test = v.sides[0].renderer.render(&test_scene, method, &options)?;
            let reference = v.sides[0].renderer.render(&reference_scene, Method::Brute, &options)?;
            let map = volsky::composite::metrics::flip_map(test.width, test.height, &reference.ldr, &test.ldr);
            let (mean, p99) = volsky::composite::metrics::flip_stats(&map);
            let rgb = volsky::composite::metrics::flip_map_magma(test.width, test.height, &map);
            let image = egui::ColorImage::from_rgb([test.width as usize, test.height as usize], &rgb);
            let texture = v.egui_ctx.load_texture("flip", image, egui::TextureOptions::LINEAR);
            Ok(FlipView { mean, p99, reference_steps: v.flip_steps, texture })
        };
        match run(self) {
            Ok(f) => {
                self.status = format!("FLIP against brute force ({} steps): mean {:.4}", f.reference_steps, f.mean);
                self.flip = Some(f);
            }
            Err(e) => self.report(format!("FLIP: {e}")),
        }
        // The side's image was overwritten: render it again next frame.
        self.last_key = None;
    }

    /// Writes, beside a window screenshot at `path`, the view alone:
    /// `NAME-view.png` (display image), `NAME-view.exr` (linear radiance)
    /// and `NAME-view.toml`, the scene file that `volsky render --scene`
    /// renders the same image from (debug views aside).
    pub(crate) fn write_view_images(&mut self, path: &Path) -> Result<PathBuf, Error> {
        let options = self.options_for(self.method, false, true);
        let frame = self.sides[0].renderer.render(&self.scene, self.method, &options)?;
        let stem = path.with_extension("").display().to_string();
        let [png, exr, toml] = ["png", "exr", "toml"].map(|e| PathBuf::from(format!("{stem}-view.{e}")));
        image_io::write_png(&png, frame.width, frame.height, &frame.ldr)?;
        image_io::write_exr(&exr, frame.width, frame.height, &frame.hdr)?;
        self.save_scene(&toml);
        // The side's image was rendered again; its texture is unchanged.
        Ok(PathBuf::from(format!("{stem}-view.{{png,exr,toml}}")))
    }

    /// Paints the UI into `target` (and, for pending screenshots, into an
    /// offscreen copy that is read back and written as PNG).
    pub fn paint(
        &mut self,
        output: egui::FullOutput,
        target: &wgpu::TextureView,
        format: wgpu::TextureFormat,
        size_in_pixels: [u32; 2],
    ) -> Result<(), Error> {
        let device = self.ctx.device.clone();
        let queue = self.ctx.queue.clone();
        let ppp = output.pixels_per_point;
        let jobs = self.egui_ctx.tessellate(output.shapes, ppp);
        for (id, deltas) in &output.textures_delta.set {
            for delta in deltas {
                self.egui_renderer.update_texture(&device, &queue, *id, delta);
            }
        }
        let screen = egui_wgpu::ScreenDescriptor { size_in_pixels, pixels_per_point: ppp };
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("viewer ui") });
        let mut commands = self.egui_renderer.update_buffers(&device, &queue, &mut encoder, &jobs, &screen);
        self.encode_ui(&mut encoder, target, &jobs, &screen);
        let shots = std::mem::take(&mut self.screenshots);
        let capture = (!shots.is_empty()).then(|| {
            let texture = ui_target(&self.ctx, "viewer screenshot", (size_in_pixels[0], size_in_pixels[1]), format);
            let view = texture.create_view(&Default::default());
            self.encode_ui(&mut encoder, &view, &jobs, &screen);
            let r =
                volsky::gpu::Readback::new(&self.ctx, "screenshot readback", size_in_pixels[0], size_in_pixels[1], 4);
            r.copy_from(&mut encoder, &texture, wgpu::TextureAspect::All);
            r
        });
        commands.push(encoder.finish());
        queue.submit(commands);
        for id in &output.textures_delta.free {
            self.egui_renderer.free_texture(id);
        }
        if let Some(r) = capture {
            let mut rgba = r.read(&self.ctx)?;
            if matches!(format, wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb) {
                rgba.chunks_exact_mut(4).for_each(|p| p.swap(0, 2));
            }
            for shot in shots {
                image_io::write_png(&shot.path, size_in_pixels[0], size_in_pixels[1], &rgba)?;
                let view = self.write_view_images(&shot.path)?;
                self.status = format!("wrote {} and {}", shot.path.display(), view.display());
                eprintln!("volsky view: {}", self.status);
            }
        }
        Ok(())
    }

    fn encode_ui(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
        jobs: &[egui::ClippedPrimitive],
        screen: &egui_wgpu::ScreenDescriptor,
    ) {
        let pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("viewer ui"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: target,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::BLACK), store: wgpu::StoreOp::Store },
            })],
            ..Default::default()
        });
        self.egui_renderer.render(&mut pass.forget_lifetime(), jobs, screen);
    }

    /// Frame-time and memory figures of the run so far, and the last
    /// FLIP against brute force if one was asked for, for --stats-json.
    pub fn run_stats(&self) -> serde_json::Value {
        let mut s = self.perf.summary(self.frame, self.renders, &self.adapter());
        if let Some(f) = &self.flip {
            s["flip_against_brute"] =
                serde_json::json!({"mean": f.mean, "p99": f.p99, "reference_steps": f.reference_steps});
        }
        s
    }

    /// The last FLIP against brute force: (mean, p99).
    pub fn flip(&self) -> Option<(f64, f64)> {
        self.flip.as_ref().map(|f| (f.mean, f.p99))
    }
}

/// A texture the UI can be painted into and read back from.
pub(crate) fn ui_target(ctx: &Context, label: &str, size: (u32, u32), format: wgpu::TextureFormat) -> wgpu::Texture {
    let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC;
    volsky::gpu::texture_2d(ctx, label, size, format, usage)
}

/// A scene with one field (a dotted path in the scene file) replaced.
pub fn set_scene_field(scene: &Scene, field: &str, value: &toml::Value) -> Result<Scene, Error> {
    let mut root = toml::Value::try_from(scene).expect("a scene serialises");
    let mut node = &mut root;
    let parts: Vec<&str> = field.split('.').collect();
    let unknown = || {
        param(
            field,
            value,
            "a viewer field (time_of_day_h, clock.latitude_deg, clock.day_of_year, clock.hours_per_second, \
             sun_follows_clock, animate_fog, show_overlay, method, compare, camera.mode, camera.speed_mps, camera.airspeed_mps, \
             preset, debug) or a scene field by its path (docs/SCENE.md), e.g. sun.elevation_deg",
        )
    };
    for (i, part) in parts.iter().enumerate() {
        let last = i + 1 == parts.len();
        node = match node {
            toml::Value::Table(t) => {
                if last {
                    t.insert(part.to_string(), value.clone());
                    break;
                }
                t.get_mut(*part).ok_or_else(unknown)?
            }
            toml::Value::Array(a) => {
                let k: usize = part.parse().map_err(|_| unknown())?;
                let len = a.len();
                let slot = a.get_mut(k).ok_or_else(|| param(field, k, &format!("an index below {len}")))?;
                if last {
                    *slot = value.clone();
                    break;
                }
                slot
            }
            _ => return Err(unknown()),
        };
    }
    let text = toml::to_string(&root).expect("a table serialises");
    Scene::from_toml(&text, &format!("<{field} = {value}>")).map_err(|e| match e {
        Error::SceneParse { message, .. } => {
            param(field, value, &format!("a value the scene file accepts ({message})"))
        }
        other => other,
    })
}

/// The shadow map's depths as a grey image (near white), at most 512 wide.
fn shadow_map_texture(ctx: &egui::Context, depths: &[f32], size: u32) -> egui::TextureHandle {
    let step = (size / 512).max(1) as usize;
    let n = size as usize / step;
    let mut pixels = Vec::with_capacity(n * n);
    for y in 0..n {
        for x in 0..n {
            let d = depths[(y * step) * size as usize + x * step];
            pixels.push(egui::Color32::from_gray((255.0 * (1.0 - d.clamp(0.0, 1.0))) as u8));
        }
    }
    let image = egui::ColorImage { size: [n, n], pixels, source_size: egui::vec2(n as f32, n as f32) };
    ctx.load_texture("shadow_map", image, egui::TextureOptions::LINEAR)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scene_field_is_set_by_its_path() {
        let scene = Scene::default_scene();
        let s = set_scene_field(&scene, "atmosphere.mie_g", &toml::Value::Float(0.7)).unwrap();
        assert_eq!(s.atmosphere.mie_g, 0.7);
        let s = set_scene_field(&scene, "camera.position_m.2", &toml::Value::Float(2500.0)).unwrap();
        assert_eq!(s.camera.position_m[2], 2500.0);
        // Unknown fields and wrong types name the field.
        let e = set_scene_field(&scene, "atmosphere.bogus", &toml::Value::Float(1.0)).unwrap_err();
        assert!(e.is_user_input() && e.to_string().contains("atmosphere.bogus"), "{e}");
        let e = set_scene_field(&scene, "sun.elevation_deg", &toml::Value::String("high".into())).unwrap_err();
        assert!(e.to_string().contains("sun.elevation_deg"), "{e}");
        let e = set_scene_field(&scene, "nothing.here", &toml::Value::Float(1.0)).unwrap_err();
        assert!(e.to_string().contains("time_of_day_h"), "lists the viewer's fields: {e}");
    }
}

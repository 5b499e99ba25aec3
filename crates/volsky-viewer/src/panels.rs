//! The panels: one collapsible section per parameter group, every number
//! with its unit and range. A value typed out of range is clamped, and its
//! field is marked in red for a few seconds with the range it was held to.

use crate::app::Viewer;
use crate::camera::{CameraMode, AIRSPEED_RANGE, SPEED_RANGE};
use egui::{Color32, RichText, Ui};
use std::collections::HashMap;
use volsky::far::DebugView;
use volsky::params::{FogCluster, FogVolume, Light, LightKind, VolumeShape, PRESETS};
use volsky::Method;

/// How long a clamped field stays marked. units: s
const MARK_S: f64 = 4.0;
const MARK: Color32 = Color32::from_rgb(255, 90, 90);

/// What a number field needs besides its value: where marks go, and now.
struct Fields<'a> {
    marks: &'a mut HashMap<String, f64>,
    now: f64,
    changed: bool,
}

impl Fields<'_> {
    /// A number in lo ..= hi with its unit. `id` is the scene file's path
    /// of the field (shown on hover).
    fn num(&mut self, ui: &mut Ui, id: &str, label: &str, v: &mut f64, lo: f64, hi: f64, unit: &str) {
        let mut x = *v;
        let marked = self.marks.get(id).is_some_and(|t| *t > self.now);
        ui.horizontal(|ui| {
            ui.label(label);
            // A drag moves a value by 1 % per pixel, and a zero by a
            // 100 000th of its range.
            let speed = if x == 0.0 { (hi - lo) / 1.0e5 } else { x.abs() * 0.01 }.min((hi - lo) / 2000.0);
            let r = ui.add(egui::DragValue::new(&mut x).speed(speed).suffix(format!(" {unit}")));
            let r = r.on_hover_text(format!("{id}: {lo} ..= {hi} {unit}"));
            if marked {
                ui.painter().rect_stroke(r.rect.expand(1.0), 2.0, (1.5, MARK), egui::StrokeKind::Outside);
                ui.label(RichText::new(format!("clamped to {lo} ..= {hi}")).color(MARK).small());
            }
        });
        if !x.is_finite() {
            x = if v.is_finite() { *v } else { lo };
            self.marks.insert(id.to_string(), self.now + MARK_S);
        }
        if x < lo || x > hi {
            x = x.clamp(lo, hi);
            self.marks.insert(id.to_string(), self.now + MARK_S);
        }
        if x != *v {
            *v = x;
            self.changed = true;
        }
    }

    fn int(&mut self, ui: &mut Ui, id: &str, label: &str, v: &mut u32, lo: u32, hi: u32) {
        let mut x = *v as f64;
        self.num(ui, id, label, &mut x, lo as f64, hi as f64, "");
        *v = x.round() as u32;
    }

    fn vec3(&mut self, ui: &mut Ui, id: &str, label: &str, v: &mut [f64; 3], lo: f64, hi: f64, unit: &str) {
        ui.label(label);
        for (axis, c) in ["x", "y", "z"].iter().zip(v.iter_mut()) {
            self.num(ui, &format!("{id}.{axis}"), &format!("  {axis}"), c, lo, hi, unit);
        }
    }
}

pub fn side_panel(v: &mut Viewer, ui: &mut Ui) {
    egui::Panel::left("parameters").resizable(true).default_size(290.0).show(ui, |ui| {
        egui::ScrollArea::vertical().show(ui, |ui| {
            ui.heading("volsky");
            ui.label(RichText::new(v.adapter()).small());
            if let Some(e) = v.error.clone() {
                ui.label(RichText::new(e).color(MARK));
                if ui.small_button("dismiss").clicked() {
                    v.error = None;
                }
            }
            if !v.status.is_empty() {
                ui.label(RichText::new(&v.status).small());
            }
            let now = v.time;
            let mut marks = std::mem::take(&mut v.marked);
            let mut f = Fields { marks: &mut marks, now, changed: false };
            scene_section(v, ui);
            camera_section(v, ui, &mut f);
            time_section(v, ui, &mut f);
            atmosphere_section(v, ui, &mut f);
            fog_section(v, ui, &mut f);
            lights_section(v, ui, &mut f);
            quality_section(v, ui, &mut f);
            method_section(v, ui);
            debug_section(v, ui, &mut f);
            marks.retain(|_, t| *t > now);
            v.marked = marks;
        });
    });
}

fn scene_section(v: &mut Viewer, ui: &mut Ui) {
    egui::CollapsingHeader::new("Scene").default_open(true).show(ui, |ui| {
        ui.horizontal(|ui| {
            if ui.button("Reload").clicked() {
                v.reload();
            }
            if ui.button("Save scene (Ctrl+S)").clicked() {
                let p = v.save_path.clone();
                v.save_scene(&p);
            }
        });
        let mut path = v.save_path.display().to_string();
        if ui.add(egui::TextEdit::singleline(&mut path).desired_width(200.0)).changed() {
            v.save_path = path.into();
        }
        if ui.input(|i| i.modifiers.command && i.key_pressed(egui::Key::S)) {
            let p = v.save_path.clone();
            v.save_scene(&p);
        }
        ui.label("Bookmarks (saved in the scene file)");
        let mut go = None;
        let mut delete = None;
        for (i, b) in v.scene.bookmarks.iter().enumerate() {
            ui.horizontal(|ui| {
                if ui.button(&b.name).clicked() {
                    go = Some(i);
                }
                if ui.small_button("x").clicked() {
                    delete = Some(i);
                }
            });
        }
        if let Some(i) = go {
            let b = v.scene.bookmarks[i].clone();
            v.pose.position = glam::DVec3::from_array(b.position_m);
            (v.pose.yaw_deg, v.pose.pitch_deg, v.pose.roll_deg) = (b.yaw_deg, b.pitch_deg, b.roll_deg);
        }
        if let Some(i) = delete {
            v.scene.bookmarks.remove(i);
        }
        ui.horizontal(|ui| {
            ui.add(egui::TextEdit::singleline(&mut v.new_bookmark).desired_width(120.0).hint_text("name"));
            if ui.button("Bookmark view").clicked() {
                let name = if v.new_bookmark.trim().is_empty() {
                    format!("view {}", v.scene.bookmarks.len() + 1)
                } else {
                    v.new_bookmark.trim().to_string()
                };
                let p = v.pose;
                v.scene.bookmarks.push(volsky::params::Bookmark {
                    name,
                    position_m: p.position.to_array(),
                    yaw_deg: p.yaw_deg,
                    pitch_deg: p.pitch_deg,
                    roll_deg: p.roll_deg,
                });
                v.new_bookmark.clear();
            }
        });
    });
}

fn camera_section(v: &mut Viewer, ui: &mut Ui, f: &mut Fields) {
    egui::CollapsingHeader::new("Camera").default_open(true).show(ui, |ui| {
        ui.horizontal(|ui| {
            ui.radio_value(&mut v.controller.mode, CameraMode::Free, "free");
            ui.radio_value(&mut v.controller.mode, CameraMode::Flight, "flight");
        });
        match v.controller.mode {
            CameraMode::Free => {
                ui.label(RichText::new("WASD move, Q/E down/up, drag to look, wheel speed, Shift x5").small());
                let (lo, hi) = SPEED_RANGE;
                f.num(ui, "camera.speed_mps", "speed", &mut v.controller.speed_mps, lo, hi, "m/s");
            }
            CameraMode::Flight => {
                ui.label(RichText::new("W/S pitch, A/D bank, R/F or wheel airspeed").small());
                let (lo, hi) = AIRSPEED_RANGE;
                f.num(ui, "camera.airspeed_mps", "airspeed", &mut v.controller.airspeed_mps, lo, hi, "m/s");
            }
        }
        let alt = v.scene.camera_altitude_m();
        ui.label(format!("altitude {alt:.0} m above sea level, {:.0} m above the ground", v.height_above_ground()));
        let p = &mut v.pose;
        let mut pos = p.position.to_array();
        f.vec3(ui, "camera.position_m", "position (east, north, up)", &mut pos, -1.0e7, 1.0e7, "m");
        p.position = glam::DVec3::from_array(pos);
        f.num(ui, "camera.yaw_deg", "heading", &mut p.yaw_deg, -360.0, 360.0, "deg");
        f.num(ui, "camera.pitch_deg", "pitch", &mut p.pitch_deg, -89.0, 89.0, "deg");
        f.num(ui, "camera.roll_deg", "bank", &mut p.roll_deg, -180.0, 180.0, "deg");
        f.num(ui, "camera.fov_y_deg", "vertical field of view", &mut v.scene.camera.fov_y_deg, 1.0, 170.0, "deg");
    });
}

fn time_section(v: &mut Viewer, ui: &mut Ui, f: &mut Fields) {
    egui::CollapsingHeader::new("Time of day and sun").default_open(true).show(ui, |ui| {
        ui.checkbox(&mut v.sun_follows_clock, "the sun follows the clock");
        if v.sun_follows_clock {
            let c = &mut v.clock;
            ui.add(egui::Slider::new(&mut c.hours, 0.0..=24.0).text("local solar time").suffix(" h"));
            f.num(ui, "clock.hours_per_second", "animation", &mut c.hours_per_second, -24.0, 24.0, "h/s");
            f.num(ui, "clock.latitude_deg", "latitude", &mut c.latitude_deg, -90.0, 90.0, "deg");
            f.int(ui, "clock.day_of_year", "day of the year", &mut c.day_of_year, 1, 365);
            let s = &v.scene.sun;
            ui.label(format!("sun: elevation {:.2} deg, azimuth {:.2} deg", s.elevation_deg, s.azimuth_deg));
        } else {
            let s = &mut v.scene.sun;
            f.num(ui, "sun.elevation_deg", "sun elevation", &mut s.elevation_deg, -90.0, 90.0, "deg");
            f.num(ui, "sun.azimuth_deg", "sun azimuth", &mut s.azimuth_deg, -360.0, 360.0, "deg");
        }
    });
}

/// A scale on an RGB coefficient against Earth's default.
fn scale_rgb(ui: &mut Ui, f: &mut Fields, id: &str, label: &str, values: &mut [[f64; 3]], default: [f64; 3]) {
    let mut k = values[0][1] / default[1].max(1e-30);
    let before = k;
    f.num(ui, id, label, &mut k, 0.0, 100.0, "x Earth");
    if k != before {
        for v in values.iter_mut() {
            *v = default.map(|d| d * k);
        }
    }
}

fn atmosphere_section(v: &mut Viewer, ui: &mut Ui, f: &mut Fields) {
    egui::CollapsingHeader::new("Atmosphere").show(ui, |ui| {
        let earth = volsky::params::Atmosphere::default();
        let a = &mut v.scene.atmosphere;
        let mut r = [a.rayleigh_scattering];
        scale_rgb(ui, f, "atmosphere.rayleigh_scattering", "Rayleigh", &mut r, earth.rayleigh_scattering);
        a.rayleigh_scattering = r[0];
        let mut m = [a.mie_scattering, a.mie_extinction];
        let ratio = earth.mie_extinction[1] / earth.mie_scattering[1];
        let mut k = a.mie_scattering[1] / earth.mie_scattering[1];
        let before = k;
        f.num(ui, "atmosphere.mie_scattering", "Mie (haze)", &mut k, 0.0, 100.0, "x Earth");
        if k != before {
            m = [earth.mie_scattering.map(|d| d * k), earth.mie_scattering.map(|d| d * k * ratio)];
        }
        [a.mie_scattering, a.mie_extinction] = m;
        let mut o = [a.ozone_absorption];
        scale_rgb(ui, f, "atmosphere.ozone_absorption", "ozone", &mut o, earth.ozone_absorption);
        a.ozone_absorption = o[0];
        f.num(ui, "atmosphere.mie_g", "Mie g", &mut a.mie_g, -0.999, 0.999, "");
        f.num(ui, "atmosphere.ground_albedo", "ground albedo", &mut a.ground_albedo, 0.0, 1.0, "");
        ui.checkbox(&mut a.multiple_scattering, "multiple scattering");
    });
}

fn fog_section(v: &mut Viewer, ui: &mut Ui, f: &mut Fields) {
    egui::CollapsingHeader::new("Fog").show(ui, |ui| {
        let fog = &mut v.scene.fog;
        ui.label("height fog");
        f.num(ui, "fog.density_per_m", "  density", &mut fog.density_per_m, 0.0, 1.0, "1/m");
        f.num(ui, "fog.base_height_m", "  base height", &mut fog.base_height_m, -1.0e4, 1.0e5, "m");
        f.num(ui, "fog.scale_height_m", "  scale height", &mut fog.scale_height_m, 1.0, 1.0e5, "m");
        f.num(ui, "fog.albedo", "  albedo", &mut fog.albedo, 0.0, 1.0, "");
        f.num(ui, "fog.phase_g", "  HG g", &mut fog.phase_g, -0.99, 0.99, "");
        ui.label("noise and wind");
        f.num(ui, "fog.noise_scale_m", "  noise scale", &mut fog.noise_scale_m, 1.0, 1.0e5, "m");
        f.int(ui, "fog.noise_octaves", "  octaves", &mut fog.noise_octaves, 1, 8);
        f.vec3(ui, "fog.wind_m_per_s", "  wind", &mut fog.wind_m_per_s, -100.0, 100.0, "m/s");
        f.num(ui, "fog.time_s", "  time", &mut fog.time_s, -1.0e6, 1.0e6, "s");
        ui.checkbox(&mut v.animate_fog, "drift with the viewing time");
        let ahead = v.pose.position + v.pose.forward() * 800.0;
        let fog = &mut v.scene.fog;
        let mut delete = None;
        for (i, c) in fog.clusters.iter_mut().enumerate() {
            egui::CollapsingHeader::new(format!("cluster {i}")).show(ui, |ui| {
                let id = format!("fog.clusters.{i}");
                f.vec3(ui, &format!("{id}.center_m"), "centre", &mut c.center_m, -1.0e6, 1.0e6, "m");
                f.vec3(ui, &format!("{id}.offset_std_m"), "spread (std)", &mut c.offset_std_m, 0.0, 1.0e5, "m");
                f.int(ui, &format!("{id}.spheroids"), "spheroids", &mut c.spheroids, 1, 256);
                f.num(ui, &format!("{id}.radius_m"), "radius", &mut c.radius_m, 1.0, 1.0e5, "m");
                f.num(ui, &format!("{id}.density_per_m"), "density", &mut c.density_per_m, 0.0, 1.0, "1/m");
                f.num(ui, &format!("{id}.noise"), "noise", &mut c.noise, 0.0, 1.0, "");
                f.int(ui, &format!("{id}.seed"), "seed", &mut c.seed, 0, u32::MAX);
                if ui.button("delete").clicked() {
                    delete = Some(i);
                }
            });
        }
        if let Some(i) = delete {
            fog.clusters.remove(i);
        }
        let mut delete = None;
        for (i, c) in fog.volumes.iter_mut().enumerate() {
            egui::CollapsingHeader::new(format!("volume {i}")).show(ui, |ui| {
                let id = format!("fog.volumes.{i}");
                ui.horizontal(|ui| {
                    ui.radio_value(&mut c.shape, VolumeShape::Box, "box");
                    ui.radio_value(&mut c.shape, VolumeShape::Ellipsoid, "ellipsoid");
                });
                f.vec3(ui, &format!("{id}.center_m"), "centre", &mut c.center_m, -1.0e6, 1.0e6, "m");
                f.vec3(ui, &format!("{id}.half_extent_m"), "half extent", &mut c.half_extent_m, 1.0, 1.0e5, "m");
                f.num(ui, &format!("{id}.density_per_m"), "density", &mut c.density_per_m, 0.0, 1.0, "1/m");
                f.num(ui, &format!("{id}.edge_falloff_m"), "edge falloff", &mut c.edge_falloff_m, 0.0, 1.0e5, "m");
                f.num(ui, &format!("{id}.noise"), "noise", &mut c.noise, 0.0, 1.0, "");
                if ui.button("delete").clicked() {
                    delete = Some(i);
                }
            });
        }
        if let Some(i) = delete {
            fog.volumes.remove(i);
        }
        ui.horizontal(|ui| {
            if ui.button("add cluster ahead").clicked() {
                fog.clusters.push(FogCluster { center_m: ahead.to_array(), ..Default::default() });
            }
            if ui.button("add volume ahead").clicked() {
                fog.volumes.push(FogVolume { center_m: ahead.to_array(), ..Default::default() });
            }
        });
    });
}

fn lights_section(v: &mut Viewer, ui: &mut Ui, f: &mut Fields) {
    egui::CollapsingHeader::new(format!("Lights ({})", v.scene.lights.len())).show(ui, |ui| {
        let ahead = v.pose.position + v.pose.forward() * 300.0;
        let mut delete = None;
        for (i, l) in v.scene.lights.iter_mut().enumerate().take(32) {
            egui::CollapsingHeader::new(format!("light {i}")).show(ui, |ui| {
                let id = format!("lights.{i}");
                ui.horizontal(|ui| {
                    ui.radio_value(&mut l.kind, LightKind::Point, "point");
                    ui.radio_value(&mut l.kind, LightKind::Spot, "spot");
                });
                f.vec3(ui, &format!("{id}.position_m"), "position", &mut l.position_m, -1.0e6, 1.0e6, "m");
                if l.radiant_intensity.is_none() {
                    let mut cd = l.intensity_cd.unwrap_or(1000.0);
                    f.num(ui, &format!("{id}.intensity_cd"), "intensity", &mut cd, 0.0, 1.0e9, "cd");
                    l.intensity_cd = Some(cd);
                    let mut rgb = l.color.unwrap_or([1.0; 3]).map(|c| c as f32);
                    ui.horizontal(|ui| {
                        ui.label("colour (linear)");
                        if ui.color_edit_button_rgb(&mut rgb).changed() {
                            l.color = Some(rgb.map(|c| c as f64));
                        }
                    });
                } else if let Some(ri) = l.radiant_intensity.as_mut() {
                    f.vec3(ui, &format!("{id}.radiant_intensity"), "W/(sr nm)", ri, 0.0, 1.0e6, "");
                }
                f.num(ui, &format!("{id}.range_m"), "range", &mut l.range_m, 0.1, 1.0e5, "m");
                if l.kind == LightKind::Spot {
                    f.vec3(ui, &format!("{id}.direction"), "axis", &mut l.direction, -1.0, 1.0, "");
                    f.num(ui, &format!("{id}.inner_cone_deg"), "inner cone", &mut l.inner_cone_deg, 0.0, 89.0, "deg");
                    f.num(ui, &format!("{id}.outer_cone_deg"), "outer cone", &mut l.outer_cone_deg, 0.1, 89.9, "deg");
                    ui.checkbox(&mut l.shadow, "terrain shadows");
                }
                if ui.button("delete").clicked() {
                    delete = Some(i);
                }
            });
        }
        if v.scene.lights.len() > 32 {
            ui.label(format!("(the first 32 of {} are listed)", v.scene.lights.len()));
        }
        if let Some(i) = delete {
            v.scene.lights.remove(i);
        }
        if ui.button("add a light ahead").clicked() {
            v.scene.lights.push(Light {
                position_m: ahead.to_array(),
                intensity_cd: Some(20_000.0),
                color: Some([1.0, 0.8, 0.6]),
                range_m: 600.0,
                ..Default::default()
            });
        }
    });
}

fn quality_section(v: &mut Viewer, ui: &mut Ui, f: &mut Fields) {
    egui::CollapsingHeader::new("Quality").show(ui, |ui| {
        ui.horizontal(|ui| {
            for (name, t1, t2) in PRESETS {
                if ui.button(*name).on_hover_text(format!("{t1} froxel slices, {t2} far steps")).clicked() {
                    let _ = v.scene.quality.apply_preset(name);
                }
            }
        });
        let q = &mut v.scene.quality;
        f.int(ui, "quality.far_steps", "far steps (T2)", &mut q.far_steps, 1, 1024);
        f.int(ui, "quality.froxels.depth", "froxel slices (T1)", &mut q.froxels[2], 4, 512);
        f.int(ui, "quality.steps", "equal steps (brute, baselines)", &mut q.steps, 1, 4096);
        f.int(ui, "quality.slices", "epipolar slices (0 auto)", &mut q.slices, 0, 4096);
        f.int(ui, "quality.samples_per_slice", "samples per slice (0 auto)", &mut q.samples_per_slice, 0, 1024);
        f.int(ui, "quality.initial_sample_step", "initial sample step", &mut q.initial_sample_step, 1, 256);
        f.num(ui, "quality.refinement_threshold", "depth refinement", &mut q.refinement_threshold, 1e-3, 10.0, "");
        let t = &mut q.inscatter_refinement_threshold;
        f.num(ui, "quality.inscatter_refinement_threshold", "in-scatter refinement", t, 0.0, 10.0, "");
        let t = &mut q.pixel_refinement_threshold;
        f.num(ui, "quality.pixel_refinement_threshold", "pixel refinement", t, 0.0, 10.0, "");
        ui.checkbox(&mut q.sky_view_table, "sky-view table");
        f.int(ui, "quality.shadow_map_size", "shadow map", &mut q.shadow_map_size, 64, 8192);
        f.num(ui, "quality.shadow_distance_m", "shadow distance", &mut q.shadow_distance_m, 100.0, 1.0e6, "m");
        f.num(ui, "quality.split_m", "split", &mut q.split_m, 10.0, 1.0e5, "m");
        f.num(ui, "quality.split_blend", "split blend", &mut q.split_blend, 0.0, 0.9, "");
        f.int(ui, "quality.media_shadow_steps", "fog shadow steps", &mut q.media_shadow_steps, 1, 256);
        f.num(ui, "quality.halo_froxels", "light halos", &mut q.halo_froxels, 0.0, 8.0, "froxels");
        f.int(ui, "quality.froxels.x", "froxels x (0 auto)", &mut q.froxels[0], 0, 1024);
        f.int(ui, "quality.froxels.y", "froxels y (0 auto)", &mut q.froxels[1], 0, 1024);
        let c = &mut q.light_cluster_froxels;
        for (k, axis) in ["x", "y", "depth"].iter().enumerate() {
            f.int(
                ui,
                &format!("quality.light_cluster_froxels.{axis}"),
                &format!("light cluster {axis}"),
                &mut c[k],
                1,
                64,
            );
        }
        f.int(ui, "quality.spot_shadow_map_size", "spot shadow maps", &mut q.spot_shadow_map_size, 64, 2048);
        f.int(ui, "quality.subsample", "ali2016 subsample", &mut q.subsample, 1, 16);
        let mut scale = v.render_scale as f64;
        f.num(ui, "viewer.render_scale", "render scale", &mut scale, 0.1, 1.0, "");
        v.render_scale = scale as f32;
        ui.checkbox(&mut v.jitter, "jitter the froxels per frame");
        let o = &v.scene.output;
        ui.label(format!("render size {} x {}", o.width, o.height));
    });
}

fn method_section(v: &mut Viewer, ui: &mut Ui) {
    egui::CollapsingHeader::new("Method").default_open(true).show(ui, |ui| {
        let combo = |ui: &mut Ui, id: &str, m: &mut Method| {
            egui::ComboBox::from_id_salt(id).selected_text(m.name()).show_ui(ui, |ui| {
                for x in Method::ALL {
                    ui.selectable_value(m, *x, x.name());
                }
            });
        };
        let mut m = v.method;
        combo(ui, "method", &mut m);
        if m != v.method {
            v.method = m;
            if v.compare == Some(m) {
                v.set_compare(None);
            }
        }
        let mut split = v.compare.is_some();
        ui.checkbox(&mut split, "split screen against");
        if split {
            let mut b = v.compare.unwrap_or(if v.method == Method::Brute { Method::Volsky } else { Method::Brute });
            combo(ui, "compare", &mut b);
            v.set_compare(Some(b));
            ui.add(egui::Slider::new(&mut v.split, 0.0..=1.0).text("divide"));
        } else {
            v.set_compare(None);
        }
    });
}

fn debug_section(v: &mut Viewer, ui: &mut Ui, f: &mut Fields) {
    egui::CollapsingHeader::new("Debug views").show(ui, |ui| {
        ui.horizontal(|ui| {
            ui.radio_value(&mut v.debug, DebugView::None, "none");
            ui.radio_value(&mut v.debug, DebugView::Epipolar, "epipolar");
            ui.radio_value(&mut v.debug, DebugView::Tree, "tree levels");
        });
        let media = v.scene.has_media();
        let mut froxels = v.froxel_slice.is_some();
        ui.add_enabled(media, egui::Checkbox::new(&mut froxels, "froxel slice"));
        if froxels && media {
            let slices = v.scene.quality.froxel_grid(v.scene.output.width, v.scene.output.height)[2];
            let mut k = v.froxel_slice.unwrap_or(slices / 2).min(slices - 1);
            f.int(ui, "viewer.froxel_slice", "slice", &mut k, 0, slices - 1);
            v.froxel_slice = Some(k);
        } else {
            v.froxel_slice = None;
        }
        ui.checkbox(&mut v.show_shadow_map, "shadow map");
        ui.checkbox(&mut v.show_overlay, "performance overlay");
        ui.horizontal(|ui| {
            if ui.button("FLIP against brute force").clicked() {
                v.flip_requested = true;
            }
            f.int(ui, "viewer.flip_steps", "steps", &mut v.flip_steps, 16, 4096);
        });
    });
}

/// The performance overlay over the view: FPS, the render's time, the
/// passes that ran this frame, a rolling graph of per-pass GPU times and
/// the sample counts.
pub fn overlay(v: &Viewer, ui: &mut Ui, rect: egui::Rect) {
    let area =
        egui::Area::new(egui::Id::unique("volsky perf overlay")).fixed_pos(rect.left_top() + egui::vec2(8.0, 8.0));
    area.show(ui.ctx(), |ui| {
        egui::Frame::popup(ui.style()).fill(Color32::from_black_alpha(170)).show(ui, |ui| {
            ui.set_max_width(330.0);
            let stats = v.side_stats(0);
            ui.label(format!("{:.1} FPS  ·  {}", v.perf.fps(), v.method.name()));
            if let Some(s) = stats {
                let timing = if s.timing == "gpu_timestamps" { "GPU" } else { "wall" };
                ui.label(format!("render {:.1} ms ({timing}), {} x {}", s.total_ms, s.width, s.height));
                let w = &s.work;
                let px = (s.width as f64 * s.height as f64).max(1.0);
                ui.label(format!(
                    "rays {:.3}/px  ·  shadow texels {:.2}/px  ·  tree nodes {:.2}/px",
                    w.rays_marched as f64 / px,
                    w.shadow_map_fetches as f64 / px,
                    w.tree_nodes_visited as f64 / px
                ));
                if let Some(sm) = &s.samples {
                    ui.label(format!(
                        "{} x {} epipolar: {} marched, {} interpolated, {} fallback px",
                        sm.slices, sm.samples_per_slice, sm.ray_marched, sm.interpolated, sm.fallback_pixels
                    ));
                }
            }
            if let (Some(m), Some(s)) = (v.compare, v.side_stats(1)) {
                ui.label(format!("right: {} {:.1} ms", m.name(), s.total_ms));
            }
            if v.passes_this_frame.is_empty() {
                ui.label(RichText::new("passes this frame: none (nothing changed)").small());
            } else {
                let names: Vec<&str> = v.passes_this_frame.iter().map(|(n, _)| n.as_str()).collect();
                ui.label(RichText::new(format!("passes this frame: {}", names.join(", "))).small());
            }
            graph(v, ui);
            if let Some(m) = crate::perf::memory() {
                let mb = |b: u64| b as f64 / 1048576.0;
                let text = format!("resident {:.0} MB ({:.0} MB anonymous)", mb(m.resident), mb(m.anonymous));
                ui.label(RichText::new(text).small());
            }
        });
    });
}

/// Stacked per-pass times of the last renders, a colour per pass.
fn graph(v: &Viewer, ui: &mut Ui) {
    let (rect, _) = ui.allocate_exact_size(egui::vec2(320.0, 70.0), egui::Sense::hover());
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 2.0, Color32::from_black_alpha(120));
    let renders = &v.perf.renders;
    let max = renders.iter().map(|(t, _)| *t).fold(1e-3, f64::max);
    let n = crate::perf::HISTORY as f32;
    let mut colours: Vec<&str> = Vec::new();
    for (i, (_, passes)) in renders.iter().enumerate() {
        let x = rect.left() + rect.width() * (i as f32 + 0.5) / n;
        let mut y = rect.bottom();
        for (name, ms) in passes {
            let k = match colours.iter().position(|c| c == name) {
                Some(k) => k,
                None => {
                    colours.push(name);
                    colours.len() - 1
                }
            };
            let h = rect.height() * (*ms / max) as f32;
            let c = egui::epaint::Hsva::new((k as f32 * 0.13) % 1.0, 0.7, 0.9, 1.0);
            painter.line_segment([egui::pos2(x, y), egui::pos2(x, y - h)], (rect.width() / n, Color32::from(c)));
            y -= h;
        }
    }
    painter.text(
        rect.left_top() + egui::vec2(3.0, 2.0),
        egui::Align2::LEFT_TOP,
        format!("{max:.0} ms"),
        egui::FontId::proportional(10.0),
        Color32::WHITE,
    );
    // The legend: each pass in its colour, with the last render's time.
    if let Some((_, last)) = renders.back() {
        ui.horizontal_wrapped(|ui| {
            ui.spacing_mut().item_spacing.x = 6.0;
            for (name, ms) in last {
                let k = colours.iter().position(|c| c == name).unwrap_or(0);
                let c = egui::epaint::Hsva::new((k as f32 * 0.13) % 1.0, 0.7, 0.9, 1.0);
                ui.label(RichText::new(format!("{name} {ms:.1}")).color(Color32::from(c)).small());
            }
        });
    }
}

/// The shadow map and the FLIP heat map, in their own windows.
pub fn debug_windows(v: &mut Viewer, ui: &mut Ui) {
    let ctx = ui.ctx().clone();
    if v.show_shadow_map {
        if let Some(t) = &v.shadow_texture {
            let mut open = true;
            egui::Window::new("sun shadow map").open(&mut open).default_width(260.0).show(&ctx, |ui| {
                ui.image((t.id(), egui::vec2(256.0, 256.0)));
                ui.label(RichText::new("depth from the sun, near white").small());
            });
            v.show_shadow_map = open;
        }
    }
    let mut close = false;
    if let Some(flip) = &v.flip {
        let mut open = true;
        egui::Window::new("FLIP against brute force").open(&mut open).default_width(340.0).show(&ctx, |ui| {
            let size = flip.texture.size_vec2();
            let scale = (320.0 / size.x).min(1.0);
            ui.image((flip.texture.id(), size * scale));
            ui.label(format!(
                "mean {:.4}, p99 {:.4} (reference: brute force, {} steps, same exposure)",
                flip.mean, flip.p99, flip.reference_steps
            ));
        });
        close = !open;
    }
    if close {
        v.flip = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Runs `f` inside one egui frame.
    fn in_frame(f: impl FnMut(&mut Ui)) {
        let ctx = egui::Context::default();
        let _ = ctx.run_ui(egui::RawInput::default(), f);
    }

    #[test]
    fn an_out_of_range_value_is_clamped_and_its_field_marked() {
        let mut marks = HashMap::new();
        let (mut high, mut fine, mut nan) = (5.0, 0.5, f64::NAN);
        in_frame(|ui| {
            let mut f = Fields { marks: &mut marks, now: 10.0, changed: false };
            f.num(ui, "atmosphere.mie_g", "Mie g", &mut high, -0.999, 0.999, "");
            f.num(ui, "fog.albedo", "albedo", &mut fine, 0.0, 1.0, "");
            assert!(f.changed);
        });
        assert_eq!(high, 0.999);
        assert_eq!(fine, 0.5);
        assert_eq!(marks.get("atmosphere.mie_g"), Some(&(10.0 + MARK_S)));
        assert!(!marks.contains_key("fog.albedo"));
        in_frame(|ui| {
            let mut f = Fields { marks: &mut marks, now: 11.0, changed: false };
            // A value that is not a number (a scene file's) is held at the
            // range's edge too.
            f.num(ui, "fog.phase_g", "g", &mut nan, -0.99, 0.99, "");
        });
        assert!(nan.is_finite(), "{nan}");
    }
}

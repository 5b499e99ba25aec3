//! The CPU side of the scene: camera, sun, terrain heightfield and the
//! per-frame setup computed from them in f64. No GPU code: the stages and
//! the CPU reference both build on it.

pub mod media;
pub mod terrain;

use crate::error::ParamError;
use crate::params::{Exposure, Scene, Tonemap, MIN_CAMERA_ALTITUDE_M};
use glam::{DMat4, DVec2, DVec3, DVec4};
pub use terrain::Heightfield;

/// Near plane of the camera's reverse-Z infinite projection. units: m
pub const CAMERA_NEAR_M: f64 = 0.25;
/// Shadow-map depth bias and surface normal offset, in shadow-map texels.
const SHADOW_BIAS_TEXELS: f64 = 1.5;
/// The shadow map's side in the world takes 2^(k / this) metres.
const SHADOW_SIDE_STEPS_PER_OCTAVE: f64 = 8.0;
/// Texels kept spare so that snapping to whole texels still covers the fit.
const SHADOW_SNAP_MARGIN_TEXELS: f64 = 2.0;

/// Unit vector towards the sun from its elevation and compass azimuth.
pub fn sun_direction(elevation_deg: f64, azimuth_deg: f64) -> DVec3 {
    let (e, a) = (elevation_deg.to_radians(), azimuth_deg.to_radians());
    DVec3::new(a.sin() * e.cos(), a.cos() * e.cos(), e.sin())
}

/// Camera basis (right, up, forward) from compass yaw, pitch and roll.
pub fn camera_basis(yaw_deg: f64, pitch_deg: f64, roll_deg: f64) -> (DVec3, DVec3, DVec3) {
    let (y, p, r) = (yaw_deg.to_radians(), pitch_deg.to_radians(), roll_deg.to_radians());
    let forward = DVec3::new(y.sin() * p.cos(), y.cos() * p.cos(), p.sin());
    let right0 = DVec3::new(y.cos(), -y.sin(), 0.0);
    let up0 = right0.cross(forward);
    // Positive roll turns the camera clockwise as seen from behind it.
    let right = right0 * r.cos() - up0 * r.sin();
    let up = up0 * r.cos() + right0 * r.sin();
    (right, up, forward)
}

/// Right-handed perspective projection (the camera looks down -z) with an
/// infinite far plane and reversed depth: depth 1 at `near`, 0 at infinity,
/// which spends f32 depth precision evenly from 1 m to the horizon.
pub fn perspective_infinite_reverse(fov_y: f64, aspect: f64, near: f64) -> DMat4 {
    let f = 1.0 / (0.5 * fov_y).tan();
    DMat4::from_cols(
        DVec4::new(f / aspect, 0.0, 0.0, 0.0),
        DVec4::new(0.0, f, 0.0, 0.0),
        DVec4::new(0.0, 0.0, 0.0, -1.0),
        DVec4::new(0.0, 0.0, near, 0.0),
    )
}

/// Height of the ground under world (x, y): the terrain's surface on the
/// tile, the planet's sphere of radius `bottom_radius` past its edge.
/// units: m (world z)
pub fn ground_z(hf: &Heightfield, bottom_radius: f64, x: f64, y: f64) -> f64 {
    match hf.surface_at(x, y) {
        Some((z, _)) => z,
        None => (bottom_radius * bottom_radius - x * x - y * y).max(0.0).sqrt() - bottom_radius,
    }
}

/// The camera's world position: position_m, or with `camera.agl_m` its x, y
/// at that height above the ground.
pub fn camera_world_position(scene: &Scene, hf: &Heightfield) -> DVec3 {
    let [x, y, z] = scene.camera.position_m;
    match scene.camera.agl_m {
        Some(agl) => DVec3::new(x, y, ground_z(hf, scene.atmosphere.bottom_radius_m, x, y) + agl),
        None => DVec3::new(x, y, z),
    }
}

/// Refuses a camera under the ground (or within MIN_CAMERA_ALTITUDE_M of
/// it), which would see the terrain from below or render black.
pub fn check_camera_above_ground(scene: &Scene, hf: &Heightfield) -> Result<(), ParamError> {
    let p = camera_world_position(scene, hf);
    let ground = ground_z(hf, scene.atmosphere.bottom_radius_m, p.x, p.y);
    let lowest = ground + MIN_CAMERA_ALTITUDE_M;
    if p.z >= lowest {
        return Ok(());
    }
    // With camera.agl_m the camera is at least that far above the ground,
    // which validation keeps above the minimum; only position_m's z can fail.
    Err(ParamError {
        field: "camera.position_m.z".into(),
        value: format!(
            "{:.1} m, under the ground, which is at z = {ground:.1} m at x = {:.1}, y = {:.1}",
            p.z, p.x, p.y
        ),
        allowed: format!(
            "at least {lowest:.1} m here ({MIN_CAMERA_ALTITUDE_M} m above the ground), or a height above the ground with camera.agl_m (--camera-agl-m)"
        ),
    })
}

/// Checks a scene before any GPU work: every field in its range, and the
/// camera above the terrain; returns that terrain.
pub fn check_scene(scene: &Scene) -> Result<Heightfield, crate::error::Error> {
    scene.validate()?;
    let hf = Heightfield::generate(&scene.terrain, scene.atmosphere.bottom_radius_m);
    check_camera_above_ground(scene, &hf)?;
    Ok(hf)
}

/// Everything about one frame that the CPU computes in f64: camera and light
/// matrices, sun, terrain placement. The GPU gets it as `GpuFrame`; the CPU
/// reference uses it directly.
#[derive(Debug, Clone)]
pub struct FrameSetup {
    pub width: u32,
    pub height: u32,
    /// World position of the camera. units: m
    pub camera_position: DVec3,
    /// Camera-relative position -> reverse-Z clip space.
    pub clip_from_camera: DMat4,
    pub camera_from_clip: DMat4,
    /// Camera-relative position -> shadow-map clip space (x, y in [-1, 1], depth in [0, 1]).
    pub light_from_camera: DMat4,
    /// Camera-relative planet centre. units: m
    pub planet_center: DVec3,
    pub sun_direction: DVec3,
    /// units: shadow-map depth (0..1)
    pub shadow_bias: f64,
    /// units: m
    pub shadow_normal_offset: f64,
    pub shadow_map_size: u32,
    /// Camera-relative xy of terrain vertex (0, 0). units: m
    pub terrain_origin: DVec2,
    pub terrain_cell_size: f64,
    pub terrain_resolution: u32,
    pub steps: u32,
    /// Brute force's steps per chunk (world::media::brute_chunk_steps).
    pub brute_chunk_steps: u32,
    pub exposure: Exposure,
    pub tonemap: Tonemap,
}

impl FrameSetup {
    pub fn new(scene: &Scene, hf: &Heightfield) -> FrameSetup {
        let cam = &scene.camera;
        let (width, height) = (scene.output.width, scene.output.height);
        let camera_position = camera_world_position(scene, hf);
        let (right, up, forward) = camera_basis(cam.yaw_deg, cam.pitch_deg, cam.roll_deg);
        let view = DMat4::from_cols(
            DVec4::new(right.x, up.x, -forward.x, 0.0),
            DVec4::new(right.y, up.y, -forward.y, 0.0),
            DVec4::new(right.z, up.z, -forward.z, 0.0),
            DVec4::W,
        );
        let aspect = width as f64 / height as f64;
        let proj = perspective_infinite_reverse(cam.fov_y_deg.to_radians(), aspect, CAMERA_NEAR_M);
        let clip_from_camera = proj * view;
        let camera_from_clip = clip_from_camera.inverse();
        let sun = sun_direction(scene.sun.elevation_deg, scene.sun.azimuth_deg);
        let size = scene.quality.shadow_map_size;
        let (light_from_world, texel_m, depth_range_m) =
            fit_shadow_map(hf, camera_position, &camera_from_clip, sun, scene.quality.shadow_distance_m, size);
        let half = 0.5 * hf.size_m;
        FrameSetup {
            width,
            height,
            camera_position,
            clip_from_camera,
            camera_from_clip,
            light_from_camera: light_from_world * DMat4::from_translation(camera_position),
            planet_center: DVec3::new(0.0, 0.0, -scene.atmosphere.bottom_radius_m) - camera_position,
            sun_direction: sun,
            shadow_bias: SHADOW_BIAS_TEXELS * texel_m / depth_range_m,
            shadow_normal_offset: SHADOW_BIAS_TEXELS * texel_m,
            shadow_map_size: size,
            terrain_origin: DVec2::new(-half - camera_position.x, -half - camera_position.y),
            terrain_cell_size: hf.cell_m,
            terrain_resolution: hf.resolution,
            steps: scene.quality.steps,
            brute_chunk_steps: media::brute_chunk_steps(
                &scene.fog,
                &scene.lights,
                scene.quality.steps,
                scene.quality.media_shadow_steps,
            ),
            exposure: scene.output.exposure_mode(),
            tonemap: scene.output.tonemap,
        }
    }

    /// Unit ray direction through pixel coordinates (x, y) (pixel centres at
    /// +0.5). Twin: WGSL camera_ray_direction.
    pub fn camera_ray_direction(&self, pixel: DVec2) -> DVec3 {
        let ndc = DVec2::new(pixel.x / self.width as f64 * 2.0 - 1.0, 1.0 - pixel.y / self.height as f64 * 2.0);
        let p = self.camera_from_clip * DVec4::new(ndc.x, ndc.y, 1.0, 1.0);
        (p.truncate() / p.w).normalize()
    }

    /// A screen rectangle (x, y, width, height in pixels) that holds every
    /// pixel whose ray meets the planet's sphere of radius `bottom_radius`
    /// (the ground pass draws nothing elsewhere), or None where no ray does.
    /// The rays at the corners of a 32 x 18 grid are tested against the cone
    /// of directions towards the sphere, widened by a cell's angular size, so
    /// that no pixel of a cell that the cone touches is left out.
    pub fn ground_scissor(&self, bottom_radius: f64) -> Option<(u32, u32, u32, u32)> {
        let distance = self.planet_center.length();
        if distance <= bottom_radius {
            return Some((0, 0, self.width, self.height));
        }
        let to_center = self.planet_center / distance;
        let cone = (bottom_radius / distance).asin();
        let (gx, gy) = (GROUND_SCISSOR_CELLS.0, GROUND_SCISSOR_CELLS.1);
        let (cw, ch) = (self.width as f64 / gx as f64, self.height as f64 / gy as f64);
        let corner = |i: u32, j: u32| self.camera_ray_direction(DVec2::new(i as f64 * cw, j as f64 * ch));
        // The widest cell is the centre one (the projection is perspective).
        let (ci, cj) = (gx / 2, gy / 2);
        let cell = corner(ci, cj).angle_between(corner(ci + 1, cj + 1));
        let (mut lo, mut hi) = ((gx, gy), (0, 0));
        for j in 0..=gy {
            for i in 0..=gx {
                if corner(i, j).angle_between(to_center) < cone + cell {
                    lo = (lo.0.min(i.saturating_sub(1)), lo.1.min(j.saturating_sub(1)));
                    hi = (hi.0.max((i + 1).min(gx)), hi.1.max((j + 1).min(gy)));
                }
            }
        }
        if lo.0 >= hi.0 || lo.1 >= hi.1 {
            return None;
        }
        let px = |c: u32, step: f64, size: u32| ((c as f64 * step).round() as u32).min(size);
        let (x0, y0) = (px(lo.0, cw, self.width), px(lo.1, ch, self.height));
        let (x1, y1) = (px(hi.0, cw, self.width), px(hi.1, ch, self.height));
        Some((x0, y0, x1 - x0, y1 - y0))
    }
}

/// Grid of the ground pass's scissor test (FrameSetup::ground_scissor).
const GROUND_SCISSOR_CELLS: (u32, u32) = (32, 18);

/// Fits the orthographic sun projection to the part of the terrain that the
/// view can see within `distance` metres, keeping every possible caster
/// between the sun and that region. Returns (light_clip_from_world, world size
/// of one texel, depth range) in metres.
fn fit_shadow_map(
    hf: &Heightfield,
    camera: DVec3,
    camera_from_clip: &DMat4,
    sun: DVec3,
    distance: f64,
    size: u32,
) -> (DMat4, f64, f64) {
    let half = 0.5 * hf.size_m;
    // The view frustum's footprint: camera plus the four far corners.
    let mut lo = DVec2::new(camera.x, camera.y);
    let mut hi = lo;
    for (x, y) in [(-1.0, -1.0), (1.0, -1.0), (-1.0, 1.0), (1.0, 1.0)] {
        let p = *camera_from_clip * DVec4::new(x, y, 1.0, 1.0);
        let dir = (p.truncate() / p.w).normalize();
        let far = camera + dir * distance;
        lo = lo.min(DVec2::new(far.x, far.y));
        hi = hi.max(DVec2::new(far.x, far.y));
    }
    lo = lo.max(DVec2::splat(-half));
    hi = hi.min(DVec2::splat(half));
    if lo.x >= hi.x || lo.y >= hi.y {
        lo = DVec2::splat(-half);
        hi = DVec2::splat(half);
    }
    let forward = -sun;
    let right = if forward.cross(DVec3::Z).length() > 1e-6 { forward.cross(DVec3::Z).normalize() } else { DVec3::X };
    let up = right.cross(forward);
    let box_corners = |lo: DVec2, hi: DVec2| {
        let mut c = Vec::with_capacity(8);
        for x in [lo.x, hi.x] {
            for y in [lo.y, hi.y] {
                for z in [hf.z_min, hf.z_max] {
                    c.push(DVec3::new(x, y, z));
                }
            }
        }
        c
    };
    let fitted = box_corners(lo, hi);
    let all = box_corners(DVec2::splat(-half), DVec2::splat(half));
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    let mut far = f64::MIN;
    for p in &fitted {
        x0 = x0.min(p.dot(right));
        x1 = x1.max(p.dot(right));
        y0 = y0.min(p.dot(up));
        y1 = y1.max(p.dot(up));
        far = far.max(p.dot(forward));
    }
    let near = all.iter().map(|p| p.dot(forward)).fold(f64::MAX, f64::min) - 1.0;
    let far = far + 1.0;
    // Stable texels while the camera moves or turns: along each of the sun's
    // two axes the map's extent only takes values on a geometric grid (steps
    // of 2^(1/8), about 9 %), and the map sits at whole texels of a grid fixed
    // to those axes in the world. Shadows and shafts then shift by whole
    // texels instead of shimmering.
    let snap = |lo: f64, hi: f64| -> (f64, f64) {
        let side =
            2f64.powf(((hi - lo).max(1.0).log2() * SHADOW_SIDE_STEPS_PER_OCTAVE).ceil() / SHADOW_SIDE_STEPS_PER_OCTAVE);
        let texel = side / (size as f64 - SHADOW_SNAP_MARGIN_TEXELS);
        let start = ((0.5 * (lo + hi) - 0.5 * texel * size as f64) / texel).floor() * texel;
        (start, texel)
    };
    let (x0, texel_x) = snap(x0, x1);
    let (y0, texel_y) = snap(y0, y1);
    let texel = texel_x.max(texel_y);
    let n = size as f64;
    let (sx, sy, sz) = (2.0 / (texel_x * n), 2.0 / (texel_y * n), 1.0 / (far - near));
    // Rows: x' = sx (p.right - x0) - 1, y' = sy (p.up - y0) - 1, z' = sz (p.forward - near).
    let m = DMat4::from_cols(
        DVec4::new(sx * right.x, sy * up.x, sz * forward.x, 0.0),
        DVec4::new(sx * right.y, sy * up.y, sz * forward.y, 0.0),
        DVec4::new(sx * right.z, sy * up.z, sz * forward.z, 0.0),
        DVec4::new(-sx * x0 - 1.0, -sy * y0 - 1.0, -sz * near, 1.0),
    );
    (m, texel, far - near)
}
#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sun_and_camera_conventions() {
        let s = sun_direction(0.0, 90.0);
        assert!((s - DVec3::X).length() < 1e-12, "azimuth 90 is east");
        let (r, u, f) = camera_basis(0.0, 0.0, 0.0);
        assert!((f - DVec3::Y).length() < 1e-12 && (r - DVec3::X).length() < 1e-12 && (u - DVec3::Z).length() < 1e-12);
        let (_, _, f) = camera_basis(0.0, 90.0, 0.0);
        assert!((f - DVec3::Z).length() < 1e-12, "straight up is well defined");
    }

    #[test]
    fn centre_pixel_looks_forward_and_corners_span_the_fov() {
        let mut scene = Scene::default_scene();
        scene.terrain.resolution = 32;
        scene.output.width = 160;
        scene.output.height = 90;
        let hf = Heightfield::generate(&scene.terrain, scene.atmosphere.bottom_radius_m);
        let setup = FrameSetup::new(&scene, &hf);
        let (_, _, f) = camera_basis(scene.camera.yaw_deg, scene.camera.pitch_deg, 0.0);
        let centre = setup.camera_ray_direction(DVec2::new(80.0, 45.0));
        assert!((centre - f).length() < 1e-9);
        let top = setup.camera_ray_direction(DVec2::new(80.0, 0.0));
        let half_fov = top.dot(f).acos().to_degrees();
        assert!((half_fov - scene.camera.fov_y_deg / 2.0).abs() < 1e-6, "{half_fov}");
    }

    #[test]
    fn shadow_map_covers_the_visible_terrain() {
        let scene = Scene::default_scene();
        let hf = Heightfield::generate(&Terrain { resolution: 64, ..scene.terrain.clone() }, 6.36e6);
        let setup = FrameSetup::new(&scene, &hf);
        // A terrain point in front of the camera lands inside the map.
        let p = DVec3::new(0.0, 0.0, hf.surface_at(0.0, 0.0).unwrap().0) - setup.camera_position;
        let c = setup.light_from_camera * p.extend(1.0);
        assert!(c.x.abs() <= 1.0 && c.y.abs() <= 1.0 && (0.0..=1.0).contains(&c.z), "{c}");
    }
    /// Culling keeps every chunk that the camera's pixels see, drops no
    /// chunk with a vertex inside the camera's or the shadow map's clip
    /// volume, and drops part of the tile in the default view and most of
    /// it looking down.
    #[test]
    fn terrain_culling_keeps_what_the_views_see() {
        // The default view, the horizon view, 50 km up, and straight down from 6 km.
        let views = [
            (None, None, None),
            (Some([3_000.0, -21_000.0, 40.0]), Some(0.5), Some(3.0)),
            (Some([0.0, -30_000.0, 50_000.0]), Some(-60.0), None),
            (Some([2_000.0, 1_000.0, 6_000.0]), Some(-89.0), None),
        ];
        for (v, (position, pitch, sun)) in views.into_iter().enumerate() {
            let mut scene = Scene::default_scene();
            (scene.output.width, scene.output.height) = (320, 180);
            if let Some(p) = position {
                scene.camera.position_m = p;
            }
            if let Some(p) = pitch {
                scene.camera.pitch_deg = p;
            }
            if let Some(e) = sun {
                scene.sun.elevation_deg = e;
            }
            let hf = Heightfield::generate(&scene.terrain, scene.atmosphere.bottom_radius_m);
            let setup = FrameSetup::new(&scene, &hf);
            let mesh = hf.mesh();
            let chunks = &mesh.chunks;
            let per_row = (hf.resolution - 1).div_ceil(terrain::TERRAIN_CHUNK_CELLS);
            let seen =
                |m: &DMat4| chunks.iter().map(|c| c.may_be_visible(m, setup.camera_position)).collect::<Vec<_>>();
            let (camera, sun) = (seen(&setup.clip_from_camera), seen(&setup.light_from_camera));
            let mut hits = 0;
            for py in (0..180).step_by(4) {
                for px in (0..320).step_by(4) {
                    let dir = setup.camera_ray_direction(DVec2::new(px as f64 + 0.5, py as f64 + 0.5));
                    let Some(t) = hf.intersect_ray(setup.camera_position, dir, 0.0, 1e6) else { continue };
                    let p = setup.camera_position + dir * t;
                    let cell = |x: f64| (((x + 0.5 * hf.size_m) / hf.cell_m) as u32).min(hf.resolution - 2);
                    let chunk = (cell(p.y) / terrain::TERRAIN_CHUNK_CELLS * per_row
                        + cell(p.x) / terrain::TERRAIN_CHUNK_CELLS) as usize;
                    assert!(camera[chunk], "view {v}: pixel ({px}, {py}) sees chunk {chunk}, which was culled");
                    hits += 1;
                }
            }
            // No vertex of a culled chunk is inside the view's clip volume,
            // for the camera and for the shadow map (which covers only the
            // terrain within shadow_distance_m, so it may drop seen chunks).
            let inside = |m: &DMat4, p: DVec3| {
                let c = *m * (p - setup.camera_position).extend(1.0);
                c.x.abs() <= c.w && c.y.abs() <= c.w && c.z >= 0.0 && c.z <= c.w
            };
            for (m, kept) in [(&setup.clip_from_camera, &camera), (&setup.light_from_camera, &sun)] {
                for (chunk, _) in mesh.chunks.iter().zip(kept.iter()).filter(|(_, &k)| !k) {
                    for &i in &mesh.indices[chunk.indices.start as usize..chunk.indices.end as usize] {
                        let p = hf.vertex_position(i % hf.resolution, i / hf.resolution);
                        assert!(!inside(m, p), "view {v}: vertex {i} of a culled chunk is in view");
                    }
                }
            }
            assert!(hits > 500, "view {v}: {hits} pixels hit the terrain");
            let kept = camera.iter().filter(|&&k| k).count();
            match v {
                // Measured: the default view keeps 182 of the 256 chunks (it
                // looks across the tile from its southern part).
                0 => assert!(kept * 10 < chunks.len() * 8, "the camera keeps {kept} of {} chunks", chunks.len()),
                // Straight down from 6 km sees a few kilometres of the tile.
                3 => assert!(kept * 4 < chunks.len(), "looking down keeps {kept} of {} chunks", chunks.len()),
                _ => {}
            }
        }
    }

    /// The ground pass's scissor holds every pixel whose ray meets the
    /// planet's sphere, in views from 40 m to orbit, level, down and up; it
    /// leaves out the sky above the horizon in the default view, and is
    /// empty looking up.
    #[test]
    fn ground_scissor_holds_every_pixel_that_sees_the_planet() {
        let mut views = Vec::new();
        for (pos, pitch) in [
            ([0.0, -21_000.0, 3_000.0], 0.0),
            ([3_000.0, -21_000.0, 40.0], 0.5),
            ([0.0, -30_000.0, 100_000.0], -20.0),
            ([0.0, 0.0, 800_000.0], -89.0),
            ([0.0, 0.0, 2_000.0], -60.0),
            ([0.0, 0.0, 2_000.0], 60.0),
        ] {
            let mut scene = Scene::default_scene();
            (scene.output.width, scene.output.height) = (320, 180);
            scene.camera.position_m = pos;
            scene.camera.pitch_deg = pitch;
            views.push(scene);
        }
        let hf = Heightfield::generate(&Terrain { resolution: 32, ..Terrain::default() }, 6.36e6);
        for (v, scene) in views.iter().enumerate() {
            let setup = FrameSetup::new(scene, &hf);
            let atm = &scene.atmosphere;
            let scissor = setup.ground_scissor(atm.bottom_radius_m);
            let mut ground = 0;
            for y in 0..180 {
                for x in 0..320 {
                    let dir = setup.camera_ray_direction(DVec2::new(x as f64 + 0.5, y as f64 + 0.5));
                    let seg = crate::reference::ray::get_ray_segment(atm, setup.planet_center, DVec3::ZERO, dir);
                    if seg.hits_ground {
                        ground += 1;
                        let (x0, y0, w, h) =
                            scissor.unwrap_or_else(|| panic!("view {v}: pixel ({x}, {y}) sees ground"));
                        assert!(
                            x >= x0 && x < x0 + w && y >= y0 && y < y0 + h,
                            "view {v}: pixel ({x}, {y}) sees ground outside {scissor:?}"
                        );
                    }
                }
            }
            match v {
                0 => {
                    let (_, y0, _, _) = scissor.unwrap();
                    assert!(y0 > 45, "view {v}: the sky's rows are drawn: {scissor:?}");
                }
                5 => assert!(scissor.is_none() && ground == 0, "view {v}: {scissor:?}"),
                _ => assert!(ground > 0, "view {v} sees no ground"),
            }
        }
    }

    /// Moving the camera a little (here 7.3 m east, 2.9 m north, 1.1 m up,
    /// the yaw 0.2 degrees) keeps the shadow map's texel size and moves its
    /// grid by whole texels: what a shadow edge falls on stays put.
    #[test]
    fn shadow_map_texels_stay_fixed_in_the_world() {
        let mut scene = Scene::default_scene();
        let hf = Heightfield::generate(&Terrain { resolution: 64, ..scene.terrain.clone() }, 6.36e6);
        let a = FrameSetup::new(&scene, &hf);
        scene.camera.position_m[0] += 7.3;
        scene.camera.position_m[1] += 2.9;
        scene.camera.position_m[2] += 1.1;
        scene.camera.yaw_deg += 0.2;
        let b = FrameSetup::new(&scene, &hf);
        // World -> texel coordinates, x and y.
        let texel_of = |s: &FrameSetup, world: DVec3| {
            let c = s.light_from_camera * (world - s.camera_position).extend(1.0);
            DVec2::new(c.x + 1.0, c.y + 1.0) * 0.5 * s.shadow_map_size as f64
        };
        let o = DVec3::new(1234.5, -6789.0, 800.0);
        let e = o + DVec3::new(1000.0, 0.0, 0.0);
        let (ao, ae, bo, be) = (texel_of(&a, o), texel_of(&a, e), texel_of(&b, o), texel_of(&b, e));
        assert!(((ae - ao) - (be - bo)).length() < 1e-6, "texel size changed: {} vs {}", ae - ao, be - bo);
        let shift = bo - ao;
        assert!((shift - shift.round()).length() < 1e-6, "grid moved by {shift} texels");
    }
    use crate::params::Terrain;
}

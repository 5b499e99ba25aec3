//! Twin of shaders/common/media.wgsl: the fog's density and optical depth,
//! in f64, and the frame's media in camera-relative coordinates
//! (MediaFrame), which resources::media uploads as the GPU's copy.

use super::noise::fog_noise;
use crate::constants::{HEIGHT_FOG_GRAZING_MU_FACTOR, SPHEROID_SUPPORT};
use crate::params::media::{Light, LightKind, VolumeShape};
use crate::reference::tonemap::{CHANNELS_TO_LINEAR_SRGB, LUMINOUS_EFFICACY_RGB};
use crate::world::media::{Aabb, Media, Spheroid};
use glam::DVec3;

/// A local light, resolved.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalLight {
    pub kind: LightKind,
    /// units: m (world; camera-relative in a MediaFrame)
    pub position: DVec3,
    /// Unit cone axis (spots). units: 1
    pub direction: DVec3,
    /// units: W sr^-1 nm^-1
    pub radiant_intensity: DVec3,
    /// units: m
    pub range: f64,
    /// Cosines of the inner and outer cone angles (spots; -1 for points). units: 1
    pub cos_inner: f64,
    pub cos_outer: f64,
    /// Shadowed spots: the tile of the spot shadow atlas (in the scene's
    /// order of shadowed spots).
    pub shadow_tile: Option<u32>,
}

fn invert3(m: [[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    let c = |r0: usize, c0: usize, r1: usize, c1: usize| m[r0][c0] * m[r1][c1] - m[r0][c1] * m[r1][c0];
    [
        [c(1, 1, 2, 2) / det, -c(0, 1, 2, 2) / det, c(0, 1, 1, 2) / det],
        [-c(1, 0, 2, 2) / det, c(0, 0, 2, 2) / det, -c(0, 0, 1, 2) / det],
        [c(1, 0, 2, 1) / det, -c(0, 0, 2, 1) / det, c(0, 0, 1, 1) / det],
    ]
}

/// Radiant intensity per channel of a light given in candela with a linear
/// sRGB colour: the colour goes to the channels through the inverse of the
/// display's reference::tonemap::CHANNELS_TO_LINEAR_SRGB (negative parts,
/// colours outside the channels' gamut, are clipped to 0), and is then
/// scaled so that its luminous intensity, 683 lm W^-1 times the sum of the
/// channels weighted by the photopic curve (LUMINOUS_EFFICACY_RGB, the
/// same weights that turn radiance into luminance), equals intensity_cd.
/// White (1, 1, 1) is the colour of the sun above the atmosphere.
/// units: W sr^-1 nm^-1
pub fn radiant_intensity_from_candela(intensity_cd: f64, color: [f64; 3]) -> DVec3 {
    let inv = invert3(CHANNELS_TO_LINEAR_SRGB);
    let ch = DVec3::new(
        inv[0][0] * color[0] + inv[0][1] * color[1] + inv[0][2] * color[2],
        inv[1][0] * color[0] + inv[1][1] * color[1] + inv[1][2] * color[2],
        inv[2][0] * color[0] + inv[2][1] * color[1] + inv[2][2] * color[2],
    )
    .max(DVec3::ZERO);
    let lum = luminous_intensity(ch);
    if lum <= 0.0 {
        return DVec3::ZERO;
    }
    ch * (intensity_cd / lum)
}

/// Luminous intensity of a radiant intensity per channel. units: cd
pub fn luminous_intensity(radiant_intensity: DVec3) -> f64 {
    radiant_intensity.dot(DVec3::from(LUMINOUS_EFFICACY_RGB))
}

impl LocalLight {
    pub fn from_params(l: &Light) -> Self {
        let radiant_intensity = match (l.radiant_intensity, l.intensity_cd) {
            (Some(i), _) => DVec3::from(i),
            (None, Some(cd)) => radiant_intensity_from_candela(cd, l.color.unwrap_or([1.0; 3])),
            (None, None) => DVec3::ZERO,
        };
        let (cos_inner, cos_outer, direction) = match l.kind {
            LightKind::Point => (-1.0, -1.0, DVec3::Z),
            LightKind::Spot => (
                l.inner_cone_deg.to_radians().cos(),
                l.outer_cone_deg.to_radians().cos(),
                DVec3::from(l.direction).normalize(),
            ),
        };
        Self {
            kind: l.kind,
            position: DVec3::from(l.position_m),
            direction,
            radiant_intensity,
            range: l.range_m,
            cos_inner,
            cos_outer,
            shadow_tile: None,
        }
    }
}

/// A shadowed spot's shadow map: the perspective view of the terrain from
/// the light along its axis, twice the outer cone wide (a square tile of
/// the frame's spot shadow atlas; wgpu's depth range 0 .. 1 from `near` to
/// `far`, the light's range).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpotShadowView {
    /// Clip space from the light's frame (camera-relative in a MediaFrame).
    pub clip_from_camera: glam::DMat4,
    /// units: m
    pub near: f64,
    pub far: f64,
}

impl LocalLight {
    /// The shadow map's view, for shadowed spots.
    pub fn shadow_view(&self) -> Option<SpotShadowView> {
        self.shadow_tile?;
        // The light's frame, looking down -z along the axis.
        let f = self.direction;
        let up = if f.z.abs() > 0.9 { DVec3::Y } else { DVec3::Z };
        let side = f.cross(up).normalize();
        let u = side.cross(f);
        let eye = self.position;
        let view = glam::DMat4::from_cols(
            glam::DVec4::new(side.x, u.x, -f.x, 0.0),
            glam::DVec4::new(side.y, u.y, -f.y, 0.0),
            glam::DVec4::new(side.z, u.z, -f.z, 0.0),
            glam::DVec4::new(-side.dot(eye), -u.dot(eye), f.dot(eye), 1.0),
        );
        // Perspective, twice the outer cone wide, depth 0 at near and 1 at far.
        let near = crate::constants::SPOT_SHADOW_NEAR_M;
        let far = self.range.max(2.0 * near);
        let focal = 1.0 / self.cos_outer.clamp(-1.0, 1.0).acos().tan();
        let projection = glam::DMat4::from_cols(
            glam::DVec4::new(focal, 0.0, 0.0, 0.0),
            glam::DVec4::new(0.0, focal, 0.0, 0.0),
            glam::DVec4::new(0.0, 0.0, far / (near - far), -1.0),
            glam::DVec4::new(0.0, 0.0, near * far / (near - far), 0.0),
        );
        Some(SpotShadowView { clip_from_camera: projection * view, near, far })
    }
}

/// Twin of WGSL spot_shadow_visibility (common::media_scattering) on one
/// tile (`depths`, `size` x `size` row-major, as the atlas holds it): the
/// 2x2 PCF of "lit" verdicts, distance along the axis less the bias
/// against the map's depth made linear; 1 outside the map.
pub fn spot_shadow_visibility(view: &SpotShadowView, depths: &[f32], size: u32, p: DVec3) -> f64 {
    let clip = view.clip_from_camera * p.extend(1.0);
    if clip.w <= view.near {
        return 1.0;
    }
    let ndc = glam::DVec2::new(clip.x, clip.y) / clip.w;
    if ndc.x.abs() > 1.0 || ndc.y.abs() > 1.0 {
        return 1.0;
    }
    let n = size as f64;
    let x = glam::DVec2::new(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5) * n - 0.5;
    let f = x - x.floor();
    let z = clip.w - (crate::constants::SPOT_SHADOW_BIAS_M + crate::constants::SPOT_SHADOW_BIAS_SLOPE * clip.w);
    let lit = |i: f64, j: f64| {
        let (i, j) = (i.clamp(0.0, n - 1.0) as usize, j.clamp(0.0, n - 1.0) as usize);
        let d = depths[j * size as usize + i] as f64;
        let linear = view.near * view.far / (view.far - d * (view.far - view.near));
        if z <= linear {
            1.0
        } else {
            0.0
        }
    };
    let (x0, y0) = (x.x.floor(), x.y.floor());
    let top = lit(x0, y0) * (1.0 - f.x) + lit(x0 + 1.0, y0) * f.x;
    let bottom = lit(x0, y0 + 1.0) * (1.0 - f.x) + lit(x0 + 1.0, y0 + 1.0) * f.x;
    top * (1.0 - f.y) + bottom * f.y
}

/// A fog volume, camera-relative.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VolumeFrame {
    pub shape: VolumeShape,
    /// units: m
    pub center: DVec3,
    pub half_extent: DVec3,
    pub density: f64,
    pub edge_falloff: f64,
    pub noise: f64,
    pub albedo: f64,
    pub phase_g: f64,
}

/// A cluster's bounds, camera-relative.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClusterFrame {
    pub center: DVec3,
    pub radius: f64,
    pub first: u32,
    pub count: u32,
}

/// The frame's media as the GPU sees them (GpuMedia and its arrays), in
/// f64: positions relative to the camera.
#[derive(Debug, Clone, PartialEq)]
pub struct MediaFrame {
    /// units: m
    pub noise_offset: DVec3,
    /// units: m^-1
    pub noise_frequency: f64,
    pub noise_octaves: u32,
    pub permutation: [u32; 256],
    /// Box around the clusters and volumes, camera-relative (empty: min > max).
    pub fog_bounds: Aabb,
    pub height_fog: HeightFog,
    pub shadow_steps: u32,
    pub spheroids: Vec<Spheroid>,
    pub clusters: Vec<ClusterFrame>,
    pub volumes: Vec<VolumeFrame>,
    pub lights: Vec<LocalLight>,
    /// The light-space shadow volume's grid, where there are clusters or volumes.
    pub fog_shadow: Option<FogGrid>,
    /// The density volume's grid (axis-aligned over the fog's box), where
    /// there are clusters or volumes.
    pub fog_density: Option<FogGrid>,
}

/// The fog's light-space shadow volume: a box aligned with the sun's rays
/// around the clusters and volumes, w towards the sun, whose texels hold
/// their optical depth towards the sun (near::FogShadow builds it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FogGrid {
    /// Camera-relative corner (texel coordinates 0, 0, 0). units: m
    pub origin: DVec3,
    /// Unit axes u, v (across the sun's rays) and w (towards the sun).
    pub axes: [DVec3; 3],
    /// The box's sides along the axes. units: m
    pub extent: DVec3,
    pub size: glam::UVec3,
}

impl FogGrid {
    /// The box of `bounds` (camera-relative) in the sun's frame.
    pub fn new(bounds: &Aabb, sun_direction: DVec3, size: glam::UVec3) -> Self {
        let w = sun_direction.normalize();
        let u = w.cross(if w.z.abs() < 0.9 { DVec3::Z } else { DVec3::X }).normalize();
        let v = w.cross(u);
        let axes = [u, v, w];
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for k in 0..8 {
            let c = DVec3::new(
                if k & 1 != 0 { bounds.max.x } else { bounds.min.x },
                if k & 2 != 0 { bounds.max.y } else { bounds.min.y },
                if k & 4 != 0 { bounds.max.z } else { bounds.min.z },
            );
            let q = DVec3::new(c.dot(u), c.dot(v), c.dot(w));
            lo = lo.min(q);
            hi = hi.max(q);
        }
        Self { origin: u * lo.x + v * lo.y + w * lo.z, axes, extent: (hi - lo).max(DVec3::splat(1.0)), size }
    }

    /// The density volume's grid over `bounds` (camera-relative): texels
    /// across of at most FOG_DENSITY_TEXELS[0] along the longer horizontal
    /// side (square in x and y), FOG_DENSITY_TEXELS[2] in z.
    pub fn axis_aligned(bounds: &Aabb) -> Self {
        let [across, _, up] = crate::constants::FOG_DENSITY_TEXELS;
        let extent = (bounds.max - bounds.min).max(DVec3::splat(1.0));
        let cell = extent.x.max(extent.y) / across as f64;
        let size = glam::UVec3::new(
            ((extent.x / cell).ceil() as u32).clamp(2, across),
            ((extent.y / cell).ceil() as u32).clamp(2, across),
            up,
        );
        Self { origin: bounds.min, axes: [DVec3::X, DVec3::Y, DVec3::Z], extent, size }
    }

    /// Axis i in texels per metre.
    pub fn texels_per_m(&self, i: usize) -> DVec3 {
        self.axes[i] * (self.size[i] as f64 / self.extent[i])
    }

    /// Metres along the sun per texel in w.
    pub fn texel_step(&self) -> f64 {
        self.extent.z / self.size.z as f64
    }
}

impl MediaFrame {
    /// `media` seen from a camera at world `camera_position`, at an altitude
    /// above a sphere of radius `bottom_radius`, with the sun towards
    /// `sun_direction`.
    pub fn new(
        media: &Media,
        camera_position: DVec3,
        (camera_altitude, bottom_radius): (f64, f64),
        shadow_steps: u32,
        sun_direction: DVec3,
    ) -> Self {
        let fog = &media.fog;
        let rel = |p: DVec3| p - camera_position;
        let wind = DVec3::from(fog.wind_m_per_s);
        let fog_bounds = if media.bounds.is_empty() {
            media.bounds
        } else {
            // Padded so that the GPU's f32 copy still holds every point
            // of the fog; the CPU uses the same box, so both march the
            // same steps.
            let (lo, hi) = (rel(media.bounds.min), rel(media.bounds.max));
            let pad = |v: DVec3| DVec3::splat(v.abs().max_element() * 1e-6 + 1e-3);
            Aabb { min: lo - pad(lo), max: hi + pad(hi) }
        };
        Self {
            noise_offset: camera_position - wind * fog.time_s,
            noise_frequency: 1.0 / fog.noise_scale_m,
            noise_octaves: fog.noise_octaves,
            permutation: media.permutation,
            fog_bounds,
            height_fog: HeightFog {
                density: fog.density_per_m,
                base: fog.base_height_m,
                scale_height: fog.scale_height_m,
                albedo: fog.albedo,
                phase_g: fog.phase_g,
                camera_altitude,
                bottom_radius,
            },
            shadow_steps,
            spheroids: media.spheroids.iter().map(|s| Spheroid { center: rel(s.center), ..*s }).collect(),
            clusters: media
                .clusters
                .iter()
                .map(|c| {
                    // Padded for the f32 centres, as the box above.
                    let radius = c.radius * (1.0 + 1e-6) + 1e-3 + rel(c.center).abs().max_element() * 1e-6;
                    ClusterFrame { center: rel(c.center), radius, first: c.first, count: c.count }
                })
                .collect(),
            volumes: media
                .volumes
                .iter()
                .map(|v| VolumeFrame {
                    shape: v.shape,
                    center: rel(DVec3::from(v.center_m)),
                    half_extent: DVec3::from(v.half_extent_m),
                    density: v.density_per_m,
                    edge_falloff: v.edge_falloff_m,
                    noise: v.noise,
                    albedo: v.albedo,
                    phase_g: v.phase_g,
                })
                .collect(),
            lights: media
                .lights
                .iter()
                .scan(0u32, |tiles, l| {
                    let shadow_tile = l.shadow.then(|| {
                        *tiles += 1;
                        *tiles - 1
                    });
                    let l = LocalLight::from_params(l);
                    Some(LocalLight { position: rel(l.position), shadow_tile, ..l })
                })
                .collect(),
            fog_shadow: (!fog_bounds.is_empty()).then(|| {
                FogGrid::new(&fog_bounds, sun_direction, glam::UVec3::from(crate::constants::FOG_SHADOW_TEXELS))
            }),
            fog_density: (!fog_bounds.is_empty()).then(|| FogGrid::axis_aligned(&fog_bounds)),
        }
    }

    /// True with any fog or light.
    pub fn is_present(&self) -> bool {
        self.height_fog.density > 0.0
            || !self.clusters.is_empty()
            || !self.volumes.is_empty()
            || !self.lights.is_empty()
    }
}

/// Twin of WGSL HeightFog.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeightFog {
    /// units: m^-1
    pub density: f64,
    /// units: m
    pub base: f64,
    /// units: m
    pub scale_height: f64,
    pub albedo: f64,
    pub phase_g: f64,
    /// units: m
    pub camera_altitude: f64,
    /// units: m
    pub bottom_radius: f64,
}

/// Twin of WGSL FogSample.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FogSample {
    pub sigma_t: f64,
    pub sigma_s: f64,
    pub sigma_s_g: f64,
}

pub fn henyey_greenstein_phase(g: f64, nu: f64) -> f64 {
    let g2 = g * g;
    let d = (1.0 + g2 - 2.0 * g * nu).max(1e-6);
    (1.0 - g2) / (4.0 * std::f64::consts::PI * d * d.sqrt())
}

pub fn fog_phase(fog: FogSample, nu: f64) -> f64 {
    let g = if fog.sigma_s > 0.0 { fog.sigma_s_g / fog.sigma_s } else { 0.0 };
    henyey_greenstein_phase(g, nu)
}

pub fn get_fog_altitude(hf: &HeightFog, planet_center: DVec3, p: DVec3) -> f64 {
    let d = p.dot(p) - 2.0 * p.dot(planet_center);
    hf.camera_altitude + d / ((p - planet_center).length() + planet_center.length())
}

pub fn height_fog_density(hf: &HeightFog, h: f64) -> f64 {
    hf.density * (-(h - hf.base).max(0.0) / hf.scale_height).exp()
}

pub fn height_fog_column(hf: &HeightFog, h: f64) -> f64 {
    let hs = hf.scale_height;
    let x = h - hf.base;
    hf.density * if x < 0.0 { x - hs } else { -hs * (-x / hs).exp() }
}

pub fn height_fog_optical_depth(hf: &HeightFog, h: f64, mu: f64, d: f64) -> f64 {
    if hf.density <= 0.0 {
        return 0.0;
    }
    let hs = hf.scale_height;
    if d < 0.0 {
        let mu_min = HEIGHT_FOG_GRAZING_MU_FACTOR * (hs / hf.bottom_radius).sqrt();
        return -height_fog_column(hf, h) / mu.max(mu_min);
    }
    if (mu * d).abs() < 1e-3 * hs {
        return height_fog_density(hf, h + 0.5 * mu * d) * d;
    }
    (height_fog_column(hf, h + mu * d) - height_fog_column(hf, h)) / mu
}

pub fn spheroid_density(s: &Spheroid, p: DVec3, f: f64) -> f64 {
    let l = s.radius * ((1.0 - s.noise) + 2.0 * s.noise * f);
    let floor_value = (-SPHEROID_SUPPORT).exp();
    let phi = ((-(p - s.center).length() / l).exp() - floor_value) / (1.0 - floor_value);
    s.density * phi.max(0.0)
}

pub fn fog_volume_density(v: &VolumeFrame, p: DVec3, f: f64) -> f64 {
    let q = (p - v.center).abs();
    let depth = match v.shape {
        VolumeShape::Box => (v.half_extent - q).min_element(),
        VolumeShape::Ellipsoid => (1.0 - (q / v.half_extent).length()) * v.half_extent.min_element(),
    };
    if depth <= 0.0 {
        return 0.0;
    }
    let edge = if v.edge_falloff > 0.0 { super::math::smoothstep(0.0, v.edge_falloff, depth) } else { 1.0 };
    v.density * edge * ((1.0 - v.noise) + 2.0 * v.noise * f)
}

pub fn in_fog_bounds(media: &MediaFrame, p: DVec3) -> bool {
    p.cmpge(media.fog_bounds.min).all() && p.cmple(media.fog_bounds.max).all()
}

pub fn get_local_fog(media: &MediaFrame, p: DVec3) -> FogSample {
    let mut fog = FogSample::default();
    if !in_fog_bounds(media, p) {
        return fog;
    }
    let mut f = -1.0;
    for cluster in &media.clusters {
        if (p - cluster.center).length_squared() > cluster.radius * cluster.radius {
            continue;
        }
        for s in &media.spheroids[cluster.first as usize..(cluster.first + cluster.count) as usize] {
            let reach = SPHEROID_SUPPORT * s.radius * (1.0 + s.noise);
            if (p - s.center).length_squared() >= reach * reach {
                continue;
            }
            if f < 0.0 {
                f = fog_noise(media, p);
            }
            let sigma_t = spheroid_density(s, p, f);
            fog.sigma_t += sigma_t;
            fog.sigma_s += s.albedo * sigma_t;
            fog.sigma_s_g += s.albedo * sigma_t * s.phase_g;
        }
    }
    for v in &media.volumes {
        if (p - v.center).abs().cmpge(v.half_extent).any() {
            continue;
        }
        if f < 0.0 && v.noise > 0.0 {
            f = fog_noise(media, p);
        }
        let sigma_t = fog_volume_density(v, p, f.max(0.0));
        fog.sigma_t += sigma_t;
        fog.sigma_s += v.albedo * sigma_t;
        fog.sigma_s_g += v.albedo * sigma_t * v.phase_g;
    }
    fog
}

pub fn get_fog(media: &MediaFrame, p: DVec3, h: f64) -> FogSample {
    let mut fog = get_local_fog(media, p);
    let hf = &media.height_fog;
    let sigma_t = height_fog_density(hf, h);
    fog.sigma_t += sigma_t;
    fog.sigma_s += hf.albedo * sigma_t;
    fog.sigma_s_g += hf.albedo * sigma_t * hf.phase_g;
    fog
}

/// Twin of WGSL fog_bounds_segment: (t0, t1), t0 > t1 where the ray misses.
pub fn fog_bounds_segment(media: &MediaFrame, p: DVec3, dir: DVec3, t_max: f64) -> (f64, f64) {
    let safe = |d: f64| if d.abs() < 1e-20 { 1e-20 } else { d };
    let inv = DVec3::new(1.0 / safe(dir.x), 1.0 / safe(dir.y), 1.0 / safe(dir.z));
    let a = (media.fog_bounds.min - p) * inv;
    let b = (media.fog_bounds.max - p) * inv;
    let (lo, hi) = (a.min(b), a.max(b));
    (lo.max_element().max(0.0), hi.min_element().min(t_max))
}

pub fn fog_optical_depth(media: &MediaFrame, planet_center: DVec3, p: DVec3, dir: DVec3, d: f64, steps: u32) -> f64 {
    let up = (p - planet_center).normalize();
    let hf = &media.height_fog;
    let mut depth = height_fog_optical_depth(hf, get_fog_altitude(hf, planet_center, p), dir.dot(up), d);
    if media.clusters.is_empty() && media.volumes.is_empty() {
        return depth;
    }
    let (t0, t1) = fog_bounds_segment(media, p, dir, if d < 0.0 { 3.0e38 } else { d });
    if t1 <= t0 {
        return depth;
    }
    let dt = (t1 - t0) / steps as f64;
    for i in 0..steps {
        depth += get_local_fog(media, p + dir * (t0 + (i as f64 + 0.5) * dt)).sigma_t * dt;
    }
    depth
}

/// Twin of WGSL spot_cone: a light's cone towards unit direction `out`
/// from it (1 for a point light).
pub fn spot_cone(light: &LocalLight, out: DVec3) -> f64 {
    if light.cos_outer <= -1.0 {
        return 1.0;
    }
    super::math::smoothstep(light.cos_outer, light.cos_inner, out.dot(light.direction))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::media::{Fog, FogCluster, FogVolume};

    #[test]
    fn a_spot_shadow_view_looks_along_the_axis_over_the_outer_cone() {
        let params = Light {
            kind: LightKind::Spot,
            position_m: [10.0, -20.0, 30.0],
            direction: [0.3, 1.0, -0.4],
            intensity_cd: Some(1.0),
            range_m: 800.0,
            outer_cone_deg: 35.0,
            shadow: true,
            ..Default::default()
        };
        let light = LocalLight { shadow_tile: Some(0), ..LocalLight::from_params(&params) };
        let v = light.shadow_view().unwrap();
        let project = |p: DVec3| {
            let c = v.clip_from_camera * p.extend(1.0);
            (c.truncate() / c.w, c.w)
        };
        // On the axis: the map's centre, depth 0 at near and 1 at far, w the distance.
        for (d, depth) in [(v.near, 0.0), (v.far, 1.0)] {
            let (ndc, w) = project(light.position + light.direction * d);
            assert!(ndc.x.abs() < 1e-9 && ndc.y.abs() < 1e-9 && (ndc.z - depth).abs() < 1e-9, "{ndc}");
            assert!((w - d).abs() < 1e-9);
        }
        // On the outer cone, in any direction around the axis: the circle
        // inscribed in the map.
        let side = light.direction.any_orthonormal_vector();
        for k in 0..8 {
            let a = k as f64 * std::f64::consts::FRAC_PI_4;
            let across = side * a.cos() + light.direction.cross(side) * a.sin();
            let theta = 35f64.to_radians();
            let (ndc, _) = project(light.position + (light.direction * theta.cos() + across * theta.sin()) * 100.0);
            assert!((ndc.x.hypot(ndc.y) - 1.0).abs() < 1e-9, "{ndc}");
        }
        // Lights without a shadow have no view.
        assert!(LocalLight::from_params(&params).shadow_view().is_none());
    }

    fn frame_of(fog: &Fog) -> MediaFrame {
        MediaFrame::new(&Media::new(fog, &[]), DVec3::new(0.0, 0.0, 100.0), (100.0, 6_360_000.0), 16, DVec3::Z)
    }

    #[test]
    fn henyey_greenstein_integrates_to_one_with_mean_cosine_g() {
        for g in [-0.7, 0.0, 0.3, 0.8] {
            // Midpoint rule over nu: the integral over the sphere is 2 pi times it.
            let n = 200_000;
            let (mut total, mut mean) = (0.0, 0.0);
            for i in 0..n {
                let nu = -1.0 + (i as f64 + 0.5) * 2.0 / n as f64;
                let p = henyey_greenstein_phase(g, nu) * 2.0 * std::f64::consts::PI * 2.0 / n as f64;
                total += p;
                mean += p * nu;
            }
            assert!((total - 1.0).abs() < 1e-4, "g {g}: integral {total}");
            assert!((mean - g).abs() < 1e-3, "g {g}: mean cosine {mean}");
        }
    }

    #[test]
    fn height_fog_optical_depth_matches_numeric_integration() {
        let fog = Fog { density_per_m: 0.002, base_height_m: 50.0, scale_height_m: 80.0, ..Default::default() };
        let m = frame_of(&fog);
        let r = 6_360_000.0;
        for (h, mu, d) in [(10.0, 0.3, 900.0), (200.0, -0.2, 1200.0), (40.0, 0.0, 500.0), (300.0, 0.05, 3000.0)] {
            let n = 100_000;
            let dt = d / n as f64;
            let numeric: f64 =
                (0..n).map(|i| height_fog_density(&m.height_fog, h + mu * (i as f64 + 0.5) * dt) * dt).sum();
            let closed = height_fog_optical_depth(&m.height_fog, h, mu, d);
            assert!((closed - numeric).abs() < 1e-6 * numeric.max(1.0), "h {h} mu {mu} d {d}: {closed} vs {numeric}");
        }
        // Towards infinity, rising: H rho(h) / mu above the base.
        let up = height_fog_optical_depth(&m.height_fog, 130.0, 0.5, -1.0);
        assert!((up - 80.0 * height_fog_density(&m.height_fog, 130.0) / 0.5).abs() < 1e-9);
        // Level: the sphere's grazing depth sqrt(pi R H / 2) rho.
        let level = height_fog_optical_depth(&m.height_fog, 130.0, 0.0, -1.0);
        let grazing = (std::f64::consts::PI * r * 80.0 / 2.0).sqrt() * height_fog_density(&m.height_fog, 130.0);
        assert!((level / grazing - 1.0).abs() < 1e-9, "{level} vs {grazing}");
    }

    #[test]
    fn a_hard_edged_volume_is_uniform_inside_and_empty_outside() {
        let fog = Fog {
            volumes: vec![FogVolume { half_extent_m: [100.0, 50.0, 20.0], density_per_m: 0.01, ..Default::default() }],
            ..Default::default()
        };
        let m = frame_of(&fog);
        let c = m.volumes[0].center;
        assert_eq!(get_local_fog(&m, c).sigma_t, 0.01);
        assert_eq!(get_local_fog(&m, c + DVec3::new(99.0, 49.0, 19.0)).sigma_t, 0.01);
        assert_eq!(get_local_fog(&m, c + DVec3::new(101.0, 0.0, 0.0)).sigma_t, 0.0);
        let s = get_local_fog(&m, c);
        assert!((s.sigma_s - 0.9 * 0.01).abs() < 1e-15 && (s.sigma_s_g / s.sigma_s - 0.5).abs() < 1e-12);
    }

    #[test]
    fn a_soft_edge_rises_from_zero_at_the_surface() {
        let fog = Fog {
            volumes: vec![FogVolume {
                shape: VolumeShape::Ellipsoid,
                half_extent_m: [100.0, 100.0, 100.0],
                density_per_m: 0.01,
                edge_falloff_m: 20.0,
                ..Default::default()
            }],
            ..Default::default()
        };
        let m = frame_of(&fog);
        let c = m.volumes[0].center;
        let at = |r: f64| get_local_fog(&m, c + DVec3::new(r, 0.0, 0.0)).sigma_t;
        assert_eq!(at(0.0), 0.01);
        assert_eq!(at(79.0), 0.01);
        assert!(at(99.9) < 1e-4 && at(90.0) > 0.0 && at(90.0) < 0.01);
    }

    #[test]
    fn a_spheroid_peaks_at_its_centre_and_reaches_zero_at_its_support() {
        let k = FogCluster { spheroids: 1, offset_std_m: [0.0; 3], radius_m: 50.0, noise: 0.0, ..Default::default() };
        let fog = Fog { clusters: vec![k.clone()], ..Default::default() };
        let m = frame_of(&fog);
        let s = m.spheroids[0];
        assert_eq!(get_local_fog(&m, s.center).sigma_t, k.density_per_m);
        // Eq. 1 without noise: exp(-d / r), shifted to reach 0 at 4 r (r
        // is eq. 2's R_i, at most epsilon).
        assert!(s.radius <= 50.0 && s.radius > 10.0);
        let floor = (-SPHEROID_SUPPORT).exp();
        let d = 0.5 * s.radius;
        let expected = k.density_per_m * (((-d / s.radius).exp() - floor) / (1.0 - floor));
        let got = get_local_fog(&m, s.center + DVec3::new(d, 0.0, 0.0)).sigma_t;
        assert!((got - expected).abs() < 1e-12 * expected, "{got} vs {expected}");
        let support = SPHEROID_SUPPORT * s.radius;
        assert!(get_local_fog(&m, s.center + DVec3::new(support - 0.01, 0.0, 0.0)).sigma_t < 1e-4 * k.density_per_m);
        assert_eq!(get_local_fog(&m, s.center + DVec3::new(support + 0.01, 0.0, 0.0)).sigma_t, 0.0);
    }

    #[test]
    fn noise_shapes_a_spheroid_within_eq_1s_bounds() {
        // With ratio 1 the falloff length runs from 0 to 2 r with f: the
        // density at distance d lies between the ratio-0 sphere's at 2 r
        // and 0, and it varies around the sphere.
        let k = FogCluster { spheroids: 1, offset_std_m: [0.0; 3], radius_m: 50.0, noise: 1.0, ..Default::default() };
        let fog = Fog { clusters: vec![k.clone()], noise_scale_m: 40.0, ..Default::default() };
        let m = frame_of(&fog);
        let s = m.spheroids[0];
        let d = 1.2 * s.radius;
        let values: Vec<f64> = (0..64)
            .map(|i| {
                let a = i as f64 * 0.0981;
                get_local_fog(&m, s.center + DVec3::new(a.cos(), a.sin(), 0.3).normalize() * d).sigma_t
            })
            .collect();
        let (lo, hi) = values.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &v| (lo.min(v), hi.max(v)));
        let floor = (-SPHEROID_SUPPORT).exp();
        let bound = k.density_per_m * (((-d / (2.0 * s.radius)).exp() - floor) / (1.0 - floor));
        assert!(hi <= bound * (1.0 + 1e-12) && lo >= 0.0, "{lo} .. {hi}, bound {bound}");
        assert!(hi > 2.0 * lo + 1e-6 * k.density_per_m, "noise barely shapes it: {lo} .. {hi}");
    }

    #[test]
    fn candela_converts_to_radiant_intensity_and_back() {
        for color in [[1.0, 1.0, 1.0], [1.0, 0.5, 0.1], [0.2, 0.4, 1.0]] {
            let i = radiant_intensity_from_candela(5000.0, color);
            assert!((luminous_intensity(i) - 5000.0).abs() < 1e-6, "{i} from {color:?}");
            assert!(i.min_element() >= 0.0);
        }
        // White is the sun's colour: channels in the solar irradiance's ratio.
        let w = radiant_intensity_from_candela(1.0, [1.0; 3]);
        let sun = DVec3::from(crate::params::SOLAR_IRRADIANCE_BANDS);
        let ratio = w / sun;
        assert!((ratio.x / ratio.y - 1.0).abs() < 1e-6 && (ratio.z / ratio.y - 1.0).abs() < 1e-6, "{ratio}");
    }
}

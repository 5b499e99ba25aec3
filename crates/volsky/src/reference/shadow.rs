//! Twin of shaders/common/shadow.wgsl, over a shadow map read back from the GPU.

use crate::world::FrameSetup;
use glam::{DVec2, DVec3};

/// A shadow map on the CPU: depths row-major, `size` x `size`.
#[derive(Clone, Copy)]
pub struct ShadowMapData<'a> {
    pub depth: &'a [f32],
    pub size: u32,
}

/// Where camera-relative p falls in the shadow map: texel coordinates (uv
/// times the map size) and the biased light-space depth, or None outside
/// the map (lit). Twin: WGSL shadow_map_coords.
fn shadow_map_texel(shadow_map: &ShadowMapData<'_>, frame: &FrameSetup, p: DVec3) -> Option<(DVec2, f64)> {
    let clip = frame.light_from_camera * p.extend(1.0);
    let (u, v) = (clip.x * 0.5 + 0.5, 0.5 - clip.y * 0.5);
    if !(0.0..=1.0).contains(&u) || !(0.0..=1.0).contains(&v) {
        return None;
    }
    let n = shadow_map.size as f64;
    Some((DVec2::new(u * n, v * n), clip.z.clamp(0.0, 1.0) - frame.shadow_bias))
}

pub fn shadow_map_visibility(shadow_map: &ShadowMapData<'_>, frame: &FrameSetup, p: DVec3) -> f64 {
    shadow_map_texel(shadow_map, frame, p).map_or(1.0, |(texel, depth)| shadow_map_pcf(shadow_map, texel, depth))
}

/// The ali2016 baseline's soft sun visibility: the mean of four 2x2 PCF
/// lookups at (+-r, +-r) texels around the point, r =
/// ALI_SOFT_SHADOW_OFFSET_TEXELS. Twin: WGSL common::soft_shadow's
/// light_visibility.
pub fn soft_shadow_visibility(shadow_map: &ShadowMapData<'_>, frame: &FrameSetup, p: DVec3) -> f64 {
    let Some((c, depth)) = shadow_map_texel(shadow_map, frame, p) else {
        return 1.0;
    };
    let r = crate::constants::ALI_SOFT_SHADOW_OFFSET_TEXELS;
    let offsets = [DVec2::new(-r, -r), DVec2::new(r, -r), DVec2::new(-r, r), DVec2::new(r, r)];
    0.25 * offsets.iter().map(|&o| shadow_map_pcf(shadow_map, c + o, depth)).sum::<f64>()
}

/// The four texels around texel coordinates x and its bilinear weights:
/// `value` of each texel's depth, blended. Clamped to the map's edge texels.
/// Twin: WGSL shadow_map_texels with the blend its callers do.
fn shadow_map_bilinear(shadow_map: &ShadowMapData<'_>, texel: DVec2, value: impl Fn(f64) -> f64) -> f64 {
    let (x, y) = (texel.x - 0.5, texel.y - 0.5);
    let (fx, fy) = (x - x.floor(), y - y.floor());
    let hi = shadow_map.size as i64 - 1;
    let (ax, ay) = ((x.floor() as i64).clamp(0, hi), (y.floor() as i64).clamp(0, hi));
    let (bx, by) = ((x.floor() as i64 + 1).clamp(0, hi), (y.floor() as i64 + 1).clamp(0, hi));
    let v = |i: i64, j: i64| value(shadow_map.depth[(j * shadow_map.size as i64 + i) as usize] as f64);
    let top = v(ax, ay) + (v(bx, ay) - v(ax, ay)) * fx;
    let bottom = v(ax, by) + (v(bx, by) - v(ax, by)) * fx;
    top + (bottom - top) * fy
}

/// The shadow map's depth bilinearly interpolated at texel coordinates x,
/// over the PCF's four texels: chen2011's rectified map samples the map so.
/// Twin: WGSL shadow_map_bilinear_depth.
pub fn shadow_map_bilinear_depth(shadow_map: &ShadowMapData<'_>, texel: DVec2) -> f64 {
    shadow_map_bilinear(shadow_map, texel, |d| d)
}

/// 2x2 percentage-closer filter at texel coordinates x (uv times the map
/// size) for a biased light-space depth. Twin: WGSL shadow_map_pcf.
pub fn shadow_map_pcf(shadow_map: &ShadowMapData<'_>, texel: DVec2, depth: f64) -> f64 {
    shadow_map_bilinear(shadow_map, texel, |d| if depth <= d { 1.0 } else { 0.0 })
}

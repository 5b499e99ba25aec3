//! Twin of shaders/common/shadow.wgsl, over a shadow map read back from the GPU.

use crate::world::FrameSetup;
use glam::{DVec2, DVec3};

/// A shadow map on the CPU: depths row-major, `size` x `size`.
pub struct ShadowMapData<'a> {
    pub depth: &'a [f32],
    pub size: u32,
}

pub fn shadow_map_visibility(shadow_map: &ShadowMapData<'_>, frame: &FrameSetup, p: DVec3) -> f64 {
    let clip = frame.light_from_camera * p.extend(1.0);
    let (u, v) = (clip.x * 0.5 + 0.5, 0.5 - clip.y * 0.5);
    if !(0.0..=1.0).contains(&u) || !(0.0..=1.0).contains(&v) {
        return 1.0;
    }
    let depth = clip.z.clamp(0.0, 1.0) - frame.shadow_bias;
    let n = shadow_map.size as f64;
    shadow_map_pcf(shadow_map, DVec2::new(u * n, v * n), depth)
}

/// 2x2 percentage-closer filter at texel coordinates x (uv times the map
/// size) for a biased light-space depth. Twin: WGSL shadow_map_pcf.
pub fn shadow_map_pcf(shadow_map: &ShadowMapData<'_>, texel: DVec2, depth: f64) -> f64 {
    let (x, y) = (texel.x - 0.5, texel.y - 0.5);
    let (fx, fy) = (x - x.floor(), y - y.floor());
    let hi = shadow_map.size as i64 - 1;
    let (ax, ay) = ((x.floor() as i64).clamp(0, hi), (y.floor() as i64).clamp(0, hi));
    let (bx, by) = ((x.floor() as i64 + 1).clamp(0, hi), (y.floor() as i64 + 1).clamp(0, hi));
    let lit = |i: i64, j: i64| -> f64 {
        if depth <= shadow_map.depth[(j * shadow_map.size as i64 + i) as usize] as f64 {
            1.0
        } else {
            0.0
        }
    };
    let top = lit(ax, ay) + (lit(bx, ay) - lit(ax, ay)) * fx;
    let bottom = lit(ax, by) + (lit(bx, by) - lit(ax, by)) * fx;
    top + (bottom - top) * fy
}

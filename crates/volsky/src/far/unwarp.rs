//! Twin of shaders/common/unwarp.wgsl: the unwarp's blend of one pixel from
//! the epipolar samples around it, and its decision (the WGSL header gives
//! the weights and the carry).

use crate::reference::math::luminance;
use crate::reference::single_scattering::{carried_inscatter, CarrySource};
use glam::DVec3;

pub use crate::constants::UNWARP_MIN_TOTAL_WEIGHT;

/// What the unwarp did with a pixel (WGSL `UNWARP_*`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UnwarpDecision {
    Blended = 0,
    NearSlice = 1,
    Outside = 2,
    Fallback = 3,
}

/// Twin of WGSL `UnwarpSample`.
#[derive(Debug, Clone, Copy, Default)]
pub struct UnwarpSample {
    pub inscatter: DVec3,
    pub level: f64,
    pub transmittance: DVec3,
    pub surface: f64,
    pub log_length: f64,
    pub w_slice: f64,
    pub w_sample: f64,
    pub side: u32,
}

/// Twin of WGSL `UnwarpPixel`.
#[derive(Debug, Clone, Copy)]
pub struct UnwarpPixel {
    pub log_length: f64,
    pub surface: f64,
    pub transmittance: DVec3,
    pub cutoff: f64,
    pub refinement_threshold: f64,
    pub near_side: u32,
    pub near_horizon: bool,
    pub outside: bool,
}

/// Twin of WGSL `UnwarpResult`.
#[derive(Debug, Clone, Copy)]
pub struct UnwarpResult {
    pub inscatter: DVec3,
    pub level: f64,
    pub transmittance: DVec3,
    pub decision: UnwarpDecision,
}

/// Twin of WGSL blend_unwarp_samples.
pub fn blend_unwarp_samples(p: &UnwarpPixel, samples: &[UnwarpSample; 4]) -> UnwarpResult {
    let (mut l, mut total, mut level, mut lum_min, mut lum_max) = (DVec3::ZERO, 0.0, 0.0, f64::MAX, 0.0_f64);
    let (mut l_near, mut total_near, mut level_near) = (DVec3::ZERO, 0.0, 0.0);
    let (mut near_min, mut near_max, mut w_near_slice) = (f64::MAX, 0.0_f64, 0.0);
    for s in samples {
        if s.w_slice <= 0.0 || s.w_sample <= 0.0 {
            continue;
        }
        let log_ratio = p.log_length - s.log_length;
        let w_depth = (1.0 - log_ratio.abs() / p.cutoff).max(0.0);
        if w_depth <= 0.0 || s.surface != p.surface {
            continue;
        }
        let w = s.w_slice * s.w_sample * w_depth * w_depth;
        let carried = if p.surface == 0.0 {
            s.inscatter * (DVec3::ONE - p.transmittance)
        } else {
            let source = CarrySource { per_opacity: s.inscatter, log2_transmittance: s.transmittance };
            carried_inscatter(source, log_ratio.exp())
        };
        let y = luminance(carried);
        l += w * carried;
        (lum_min, lum_max) = (lum_min.min(y), lum_max.max(y));
        level += w * s.level;
        total += w;
        if s.side == p.near_side {
            l_near += w * carried;
            (near_min, near_max) = (near_min.min(y), near_max.max(y));
            level_near += w * s.level;
            total_near += w;
            w_near_slice = s.w_slice;
        }
    }
    let t = p.refinement_threshold;
    let disagree = t > 0.0 && lum_max > lum_min * (1.0 + t) && lum_max > 0.0;
    let near_agrees =
        near_max <= near_min * (1.0 + t) && total_near >= UNWARP_MIN_TOTAL_WEIGHT * w_near_slice && w_near_slice > 0.0;
    let result = |inscatter, level, transmittance, decision| UnwarpResult { inscatter, level, transmittance, decision };
    if total >= UNWARP_MIN_TOTAL_WEIGHT && !p.near_horizon && !disagree {
        result(l / total, level / total, p.transmittance, UnwarpDecision::Blended)
    } else if total >= UNWARP_MIN_TOTAL_WEIGHT && !p.near_horizon && near_agrees {
        result(l_near / total_near, level_near / total_near, p.transmittance, UnwarpDecision::NearSlice)
    } else if p.outside {
        result(DVec3::ZERO, -1.0, DVec3::ONE, UnwarpDecision::Outside)
    } else {
        result(DVec3::ZERO, -1.0, DVec3::ONE, UnwarpDecision::Fallback)
    }
}

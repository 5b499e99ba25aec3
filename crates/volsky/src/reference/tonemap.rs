//! Twins of shaders/common/tonemap.wgsl.

use crate::params::Tonemap;

pub fn tonemap_aces(x: f64) -> f64 {
    let (a, b, c, d, e) = (2.51, 0.03, 2.43, 0.59, 0.14);
    ((x * (a * x + b)) / (x * (c * x + d) + e)).clamp(0.0, 1.0)
}

pub fn linear_to_srgb(x: f64) -> f64 {
    if x <= 0.0031308 {
        x * 12.92
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    }
}

pub fn display_encode(radiance: [f64; 3], exposure: f64, tonemap: Tonemap) -> [f64; 3] {
    radiance.map(|c| {
        let x = (c * exposure).max(0.0);
        let mapped = match tonemap {
            Tonemap::Aces => tonemap_aces(x),
            Tonemap::Clamp => x.clamp(0.0, 1.0),
        };
        linear_to_srgb(mapped)
    })
}

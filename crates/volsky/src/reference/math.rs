//! Twins of shaders/common/math.wgsl.

pub const PI: f64 = std::f64::consts::PI;

pub fn clamp_cosine(mu: f64) -> f64 {
    mu.clamp(-1.0, 1.0)
}

pub fn safe_sqrt(a: f64) -> f64 {
    a.max(0.0).sqrt()
}

pub fn get_texture_coord_from_unit_range(x: f64, n: u32) -> f64 {
    0.5 / n as f64 + x * (1.0 - 1.0 / n as f64)
}

pub fn get_unit_range_from_texture_coord(u: f64, n: u32) -> f64 {
    (u - 0.5 / n as f64) / (1.0 - 1.0 / n as f64)
}

/// WGSL smoothstep.
pub fn smoothstep(e0: f64, e1: f64, x: f64) -> f64 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// Twin of WGSL luminance: Rec. 709 weights.
pub fn luminance(c: glam::DVec3) -> f64 {
    c.dot(glam::DVec3::new(0.2126, 0.7152, 0.0722))
}

pub fn mix(a: f64, b: f64, t: f64) -> f64 {
    a + (b - a) * t
}

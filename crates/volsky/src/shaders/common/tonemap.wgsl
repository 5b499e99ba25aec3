// Display transform. Twins: reference::tonemap.

// Narkowicz 2015 fit of the ACES filmic tone curve.
fn tonemap_aces(x: vec3<f32>) -> vec3<f32> {
    let a = 2.51;
    let b = 0.03;
    let c = 2.43;
    let d = 0.59;
    let e = 0.14;
    return clamp((x * (a * x + b)) / (x * (c * x + d) + e), vec3<f32>(0.0), vec3<f32>(1.0));
}

fn linear_to_srgb(x: vec3<f32>) -> vec3<f32> {
    let lo = x * 12.92;
    let hi = 1.055 * pow(x, vec3<f32>(1.0 / 2.4)) - 0.055;
    return select(hi, lo, x <= vec3<f32>(0.0031308));
}

// Exposed, tone-mapped, sRGB-encoded display value in [0, 1].
fn display_encode(radiance: vec3<f32>, exposure: f32, tonemap: u32) -> vec3<f32> {
    let x = max(radiance * exposure, vec3<f32>(0.0));
    var mapped = clamp(x, vec3<f32>(0.0), vec3<f32>(1.0));
    if tonemap == 0u {
        mapped = tonemap_aces(x);
    }
    return linear_to_srgb(mapped);
}

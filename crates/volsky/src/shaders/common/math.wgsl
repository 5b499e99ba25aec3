// Small numeric helpers. Twins: reference::math.

const PI: f32 = 3.14159265358979;

fn clamp_cosine(mu: f32) -> f32 {
    return clamp(mu, -1.0, 1.0);
}

fn safe_sqrt(a: f32) -> f32 {
    return sqrt(max(a, 0.0));
}

// Relative luminance of linear RGB (Rec. 709 weights). Twin:
// reference::math::luminance.
fn luminance(c: vec3<f32>) -> f32 {
    return dot(c, vec3<f32>(0.2126, 0.7152, 0.0722));
}

// Texture coordinate of the centre-aligned unit-range value x in a texture of
// n texels: x = 0 maps to the centre of the first texel, x = 1 to the last,
// so bilinear lookups never blend with the border.
fn get_texture_coord_from_unit_range(x: f32, n: u32) -> f32 {
    return 0.5 / f32(n) + x * (1.0 - 1.0 / f32(n));
}

fn get_unit_range_from_texture_coord(u: f32, n: u32) -> f32 {
    return (u - 0.5 / f32(n)) / (1.0 - 1.0 / f32(n));
}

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

// Linear sRGB of the channels' radiance (reference::spectral: the channels
// are spectral bands, and this is their least-squares colour matrix), scaled
// so that equal radiance in the three channels has luminance 1.
// Twin: reference::tonemap::channels_to_linear_srgb_of.
fn channels_to_linear_srgb(c: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(
        dot(vec3<f32>(CHANNELS_TO_SRGB_00, CHANNELS_TO_SRGB_01, CHANNELS_TO_SRGB_02), c),
        dot(vec3<f32>(CHANNELS_TO_SRGB_10, CHANNELS_TO_SRGB_11, CHANNELS_TO_SRGB_12), c),
        dot(vec3<f32>(CHANNELS_TO_SRGB_20, CHANNELS_TO_SRGB_21, CHANNELS_TO_SRGB_22), c),
    );
}

// Exposed, tone-mapped, sRGB-encoded display value in [0, 1].
// Twin: reference::tonemap::display_encode.
fn display_encode(radiance: vec3<f32>, exposure: f32, tonemap: u32) -> vec3<f32> {
    let x = max(channels_to_linear_srgb(radiance) * exposure, vec3<f32>(0.0));
    var mapped = clamp(x, vec3<f32>(0.0), vec3<f32>(1.0));
    if tonemap == 0u {
        mapped = tonemap_aces(x);
    }
    return linear_to_srgb(mapped);
}

// Luminance of a radiance in the three channels (W m^-2 sr^-1 nm^-1), in
// cd m^-2: 683 lm W^-1 times each channel's Y in
// reference::spectral::CHANNELS_TO_XYZ (LUMINOUS_EFFICACY_RGB).
// Twin: reference::tonemap::photometric_luminance.
fn photometric_luminance(radiance: vec3<f32>) -> f32 {
    return dot(max(radiance, vec3<f32>(0.0)), vec3<f32>(LUMINOUS_EFFICACY_R, LUMINOUS_EFFICACY_G, LUMINOUS_EFFICACY_B));
}

// The factor on radiance of a camera at ISO 100 and exposure value ev100:
// luminance over the luminance that saturates it, 1.2 * 2^ev100 cd m^-2
// (saturation-based sensitivity; Lagarde and de Rousiers 2014, 5.1).
// Twin: reference::tonemap::exposure_from_ev100.
fn exposure_from_ev100(ev100: f32) -> f32 {
    return LUMINANCE_PER_RADIANCE / (SATURATION_LUMINANCE_FACTOR * exp2(ev100));
}

// Inverse of exposure_from_ev100. Twin: reference::tonemap::ev100_from_exposure.
fn ev100_from_exposure(exposure: f32) -> f32 {
    return log2(LUMINANCE_PER_RADIANCE / (SATURATION_LUMINANCE_FACTOR * exposure));
}

// The EV100 a reflected-light meter reads for a scene whose log-average
// luminance is l_avg (cd m^-2): log2(l_avg S / K) at S = 100 and calibration
// K = 12.5, less the compensation, clamped. Twin: reference::tonemap::metered_ev100.
fn metered_ev100(l_avg: f32, compensation_ev: f32, min_ev100: f32, max_ev100: f32) -> f32 {
    let ev = log2(max(l_avg, LUMINANCE_FLOOR) * 100.0 / METER_CALIBRATION_K) - compensation_ev;
    return clamp(ev, min_ev100, max_ev100);
}

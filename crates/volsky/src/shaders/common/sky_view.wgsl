// Sky-view table after Hillaire 2020 (section 5.3): per frame, the in-
// scattering of the sky above the planet's horizon seen from the camera,
// unshadowed by terrain (the planet's shadow is in the sun's transmittance),
// over (u: azimuth from the sun about the camera's vertical, 0 .. pi, the
// sky being symmetric about the plane of the sun; v: the angle above the
// horizon, mapped by a square root so that rows crowd towards the horizon,
// where the sky changes fastest). Texel centres lie on the ends of both
// ranges, so the horizon and the sun's azimuth are sampled exactly.
// The far level serves from it the sky rays that no terrain shadow can
// reach (far.sky_view, sky_view_serves). Twins: far::sky_view.

#import common::types
#import common::math
#import common::atmosphere

fn sky_view_lut_size() -> vec2<u32> {
    return vec2<u32>(SKY_VIEW_LUT_WIDTH, SKY_VIEW_LUT_HEIGHT);
}

// The camera's local frame: its vertical, the horizontal towards the sun
// and the one across. Rust computes it in f64 once per frame
// (far::sky_view::sky_view_frame) and passes it in FarParams.
struct SkyViewFrame {
    up: vec3<f32>,
    towards_sun: vec3<f32>,
    side: vec3<f32>,
    // Zenith angle of the table's lowest row, just above the planet's
    // horizon. units: rad
    horizon_zenith: f32,
}

fn sky_view_frame(far: FarParams) -> SkyViewFrame {
    return SkyViewFrame(far.sky_view_up, far.sky_view_towards_sun, cross(far.sky_view_up, far.sky_view_towards_sun),
        far.sky_view_horizon_zenith);
}

// Texture coordinates of a direction above the horizon.
// Twin: far::sky_view::sky_view_uv.
fn sky_view_uv(f: SkyViewFrame, dir: vec3<f32>) -> vec2<f32> {
    let theta = acos(clamp(dot(dir, f.up), -1.0, 1.0));
    let phi = atan2(abs(dot(dir, f.side)), dot(dir, f.towards_sun));
    let x_phi = clamp(phi / PI, 0.0, 1.0);
    let x_elevation = sqrt(clamp((f.horizon_zenith - theta) / f.horizon_zenith, 0.0, 1.0));
    return vec2<f32>(get_texture_coord_from_unit_range(x_phi, SKY_VIEW_LUT_WIDTH),
        get_texture_coord_from_unit_range(x_elevation, SKY_VIEW_LUT_HEIGHT));
}

// Inverse of sky_view_uv. Twin: far::sky_view::get_direction_from_sky_view_uv.
fn get_direction_from_sky_view_uv(f: SkyViewFrame, uv: vec2<f32>) -> vec3<f32> {
    let phi = PI * get_unit_range_from_texture_coord(uv.x, SKY_VIEW_LUT_WIDTH);
    let x_elevation = get_unit_range_from_texture_coord(uv.y, SKY_VIEW_LUT_HEIGHT);
    let theta = f.horizon_zenith * (1.0 - x_elevation * x_elevation);
    let horizontal = f.towards_sun * cos(phi) + f.side * sin(phi);
    return normalize(f.up * cos(theta) + horizontal * sin(theta));
}

// Whether the table stands in for the march of a ray along dir: far.sky_view
// (far::FarSetup::sky_view) says every terrain shadow lies below the camera,
// and a ray that does not descend stays above them (and misses the terrain
// and the planet).
fn sky_view_serves(sky_view: u32, dir: vec3<f32>) -> bool {
    return sky_view == 1u && dir.z >= 0.0;
}

// The table's in-scattering along dir (bilinear). units: W m^-2 sr^-1 nm^-1
fn get_sky_view_inscatter(lut: texture_2d<f32>, f: SkyViewFrame, dir: vec3<f32>) -> vec3<f32> {
    return lut_bilinear(lut, sky_view_uv(f, dir), sky_view_lut_size());
}

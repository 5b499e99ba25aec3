// Uniform structs shared by every pass. Each mirrors a `#[repr(C)]` Rust struct
// in resources/uniforms.rs and far/uniforms.rs field by field (a naga test checks the offsets).
//
// Conventions (same names in Rust): r distance to the planet centre (m), mu cos
// of the view zenith angle, mu_s cos of the sun zenith angle, nu cos of the
// view-sun angle, h altitude above the planet's sphere (m). Positions are
// camera-relative (world position minus camera position), in metres, in the
// east-north-up world frame.

// Twin: resources::uniforms::GpuAtmosphere
struct AtmosphereParams {
    rayleigh_scattering: vec3<f32>,   // m^-1
    bottom_radius: f32,               // m
    mie_scattering: vec3<f32>,        // m^-1
    top_radius: f32,                  // m
    mie_extinction: vec3<f32>,        // m^-1
    rayleigh_scale_height: f32,       // m
    ozone_absorption: vec3<f32>,      // m^-1
    mie_scale_height: f32,            // m
    solar_irradiance: vec3<f32>,      // W m^-2 nm^-1
    mie_g: f32,
    ozone_center_altitude: f32,       // m
    ozone_half_width: f32,            // m
    sun_angular_radius: f32,          // rad
    ground_albedo: f32,
    multiple_scattering: f32,         // 1 with multiple scattering, 0 without
    _pad0: f32,
    _pad1: f32,
    _pad2: f32,
}

// Twin: resources::uniforms::GpuFrame
struct FrameParams {
    clip_from_camera: mat4x4<f32>,    // camera-relative position -> reverse-Z clip
    camera_from_clip: mat4x4<f32>,
    light_from_camera: mat4x4<f32>,   // camera-relative position -> shadow-map clip
    planet_center: vec3<f32>,         // camera-relative, m
    exposure: f32,                    // fixed factor on radiance (auto_exposure 0), sr nm m^2 W^-1
    sun_direction: vec3<f32>,         // unit vector towards the sun
    shadow_bias: f32,                 // shadow-map depth units
    camera_position: vec3<f32>,       // world, m
    tonemap: u32,                     // 0 ACES, 1 clamp
    terrain_origin: vec2<f32>,        // camera-relative xy of vertex (0, 0), m
    terrain_cell_size: f32,           // m
    terrain_resolution: u32,          // vertices per side
    viewport_size: vec2<f32>,         // pixels
    steps: u32,                       // ray-march steps per pixel
    shadow_map_size: u32,             // texels per side
    shadow_normal_offset: f32,        // m
    auto_exposure: u32,               // 1: metered from the frame; 0: exposure
    exposure_compensation_ev: f32,    // EV
    auto_exposure_min_ev100: f32,     // EV
    auto_exposure_max_ev100: f32,     // EV
    brute_chunk_steps: u32,           // brute force's march steps per chunk (one dispatch each)
    _pad1: f32,
    _pad2: f32,
}

// Twin: far::uniforms::GpuFar. The far level's per-frame setup.
struct FarParams {
    epipole: vec2<f32>,               // pixels times epipole_w: the sun's (or antisolar point's) projection
    screen_size: vec2<f32>,           // pixels
    slices: u32,
    samples_per_slice: u32,
    initial_sample_step: u32,         // samples between initially ray-marched ones
    far_steps: u32,                   // T2 of Algorithm 1
    refinement_threshold: f32,        // relative depth break between neighbours
    start_distance: f32,              // m, where the far level starts
    tree_leaves: u32,                 // leaves per slice's min-max tree (power of 2)
    tree_levels: u32,                 // log2(tree_leaves)
    far_point_distance: f32,          // m, along the slice's exit ray, defines D_uv
    debug_view: u32,                  // 0 none, 1 epipolar, 2 tree
    inscatter_refinement_threshold: f32, // relative in-scattering break between marched neighbours, 0 off
    epipole_w: f32,                   // homogeneous w of the epipole (x w, y w, w), unit length; 0 at infinity
    horizon_mu_min: f32,              // cos of view zenith: pixels between these two, near the
    horizon_mu_max: f32,              //   planet's horizon, march their own rays
    pixel_refinement_threshold: f32, // relative in-scattering difference of a pixel's samples that marches it, 0 off
    sky_view: u32,                    // 1: rays that do not descend come from the sky-view table
    sky_view_up: vec3<f32>,           // the sky-view table's frame (far::sky_view::SkyViewFrame):
    sky_view_horizon_zenith: f32,     //   the camera's vertical, the horizon's zenith angle (rad),
    sky_view_towards_sun: vec3<f32>,  //   the horizontal towards the sun
    _pad0: f32,
    fog: FarFog,                      // the scene's fog, for the far level's march
}

// Twin: far::uniforms::GpuFarFog. The fog as the far level reads it: height
// fog in closed form, the clusters and volumes from volume textures.
struct FarFog {
    height_fog: HeightFog,
    shadow: FogGrid,                  // the clusters' and volumes' depth towards the sun (fog_shadow)
    density: FogGrid,                 // their extinction and scattering (fog_density)
    blend_start: f32,                 // m, the split's blend zone (the far level starts here) ..
    blend_end: f32,                   // m, .. and the split, where the far level takes the whole medium
    _pad0: u32,
    _pad1: u32,
}

// The exposure a frame is shown at, written by the exposure pass.
// Twin: composite::GpuExposure (reference::tonemap::ExposureReading in f64).
struct ExposureResult {
    exposure: f32,                    // factor on radiance, sr nm m^2 W^-1
    ev100: f32,                       // EV
    log_average_luminance: f32,       // cd m^-2
    _pad0: f32,
}

// Twin: resources::media::GpuHeightFog. Exponential height fog: uniform
// up to the base, falling by e every scale height above it.
struct HeightFog {
    density: f32,                     // m^-1 at the base and below; 0 = none
    base: f32,                        // altitude, m
    scale_height: f32,                // m
    albedo: f32,
    phase_g: f32,
    camera_altitude: f32,             // m above the planet's sphere
    bottom_radius: f32,               // m, the sphere's
    _pad0: f32,
}

// Twin: resources::media::GpuFogGrid. The frame of a volume texture of
// the fog: the texel coordinates of camera-relative p are
// (dot(p - origin, u), dot(p - origin, v), dot(p - origin, w)), texel
// centres at half-integers.
struct FogGrid {
    origin: vec3<f32>,                // camera-relative, m
    enabled: u32,                     // 1 when the volume holds anything
    u: vec3<f32>,                     // texels per m along the volume's axes
    _pad0: f32,
    v: vec3<f32>,
    _pad1: f32,
    w: vec3<f32>,
    step: f32,                        // m per texel along w
    size: vec3<u32>,                  // texels
    _pad2: u32,
}

// Twin: resources::media::GpuMedia. The frame's fog and lights (params::media):
// height fog, the noise field, the fog's light-space shadow volume and the
// counts of the arrays in common::bindings. Positions are camera-relative.
struct MediaParams {
    noise_offset: vec3<f32>,          // m: the noise field is sampled at (p + noise_offset) noise_frequency
    noise_frequency: f32,             // m^-1
    fog_bounds_min: vec3<f32>,        // box around every fog cluster and volume, camera-relative m
    noise_octaves: u32,
    fog_bounds_max: vec3<f32>,
    cluster_count: u32,
    volume_count: u32,
    light_count: u32,
    shadow_steps: u32,                // midpoint steps of the fog marches towards the sun and the lights
    present: u32,                     // 1 with any fog or light
    height_fog: HeightFog,
    fog_shadow: FogGrid,              // the clusters' and volumes' depth towards the sun (fog_shadow pass)
    fog_density: FogGrid,             // their extinction and scattering (fog_density pass)
    permutation: array<vec4<u32>, 64>, // improved Perlin noise's permutation of 0..255, four per element
}

// Twin: resources::media::GpuFogSpheroid. One pseudo-spheroid (eqs. 1-2).
struct FogSpheroid {
    center: vec3<f32>,                // camera-relative, m
    radius: f32,                      // eq. 1's r, m
    density: f32,                     // extinction at the centre, m^-1
    noise: f32,                       // eq. 1's ratio
    albedo: f32,
    phase_g: f32,
}

// Twin: resources::media::GpuFogCluster. A cluster's bounding sphere and
// its spheroids in fog_spheroids.
struct FogCluster {
    center: vec3<f32>,                // camera-relative, m
    radius: f32,                      // m
    first: u32,
    count: u32,
    _pad0: u32,
    _pad1: u32,
}

// Twin: resources::media::GpuFogVolume. An axis-aligned box or ellipsoid.
struct FogVolume {
    center: vec3<f32>,                // camera-relative, m
    shape: u32,                       // FOG_VOLUME_BOX or FOG_VOLUME_ELLIPSOID
    half_extent: vec3<f32>,           // m
    density: f32,                     // m^-1
    edge_falloff: f32,                // m, 0 for a hard edge
    noise: f32,
    albedo: f32,
    phase_g: f32,
}

// Twin: resources::media::GpuLight. A point light (cos_outer = -1) or a spot.
struct LightParams {
    position: vec3<f32>,              // camera-relative, m
    range: f32,                       // m
    radiant_intensity: vec3<f32>,     // W sr^-1 nm^-1
    cos_inner: f32,
    direction: vec3<f32>,             // the spot's unit axis
    cos_outer: f32,
    shadow_tile: i32,                 // shadowed spots: the tile of spot_shadow_atlas; -1 none
    shadow_near: f32,                 // m, the shadow map's depth range
    shadow_far: f32,                  // m
    _pad0: u32,
}

// Twin: near::uniforms::GpuNear. The near level's froxel grid and light
// clusters for the frame.
struct NearParams {
    froxels: vec3<u32>,               // froxels along x, y and depth
    light_capacity: u32,              // list slots per light cluster
    clusters: vec3<u32>,              // light clusters along x, y and depth
    froxel_angle: f32,                // rad, a froxel's width at the screen's centre
    cluster_froxels: vec3<u32>,       // froxels per light cluster
    jitter: f32,                      // where in its depth slice each froxel is lit this frame, 0 .. 1
    split: f32,                       // m, where the near level ends and the far level starts
    depth_scale: f32,                 // m, the depth slices' d0 (constants::FROXEL_DEPTH_SCALE_M)
    blend_start: f32,                 // m, where the blend zone before the split starts (split_blend)
    debug_slice: u32,                 // the depth slice --debug froxels shows
    halo_froxels: f32,                // quality.halo_froxels, 0 = no halos (light_halo_radius)
    _pad0: f32,
    _pad1: f32,
    _pad2: f32,
}

// Camera rays and the part of a ray inside the atmosphere. Twins: reference::ray.

#import common::types
#import common::atmosphere

// Unit direction (camera-relative world frame) through the centre of a pixel.
fn camera_ray_direction(frame: FrameParams, pixel: vec2<f32>) -> vec3<f32> {
    let ndc = vec2<f32>(
        pixel.x / frame.viewport_size.x * 2.0 - 1.0,
        1.0 - pixel.y / frame.viewport_size.y * 2.0
    );
    // Reverse Z: depth 1 is the near plane.
    let p = frame.camera_from_clip * vec4<f32>(ndc, 1.0, 1.0);
    return normalize(p.xyz / p.w);
}

// Pixel coordinates of camera-relative p, and its clip w (positive in
// front of the camera).
fn camera_pixel(frame: FrameParams, p: vec3<f32>) -> vec3<f32> {
    let clip = frame.clip_from_camera * vec4<f32>(p, 1.0);
    let ndc = clip.xy / clip.w;
    return vec3<f32>(vec2<f32>(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5) * frame.viewport_size, clip.w);
}

// The lamp lists' screen tiles along x and y (composite::lamps::lamp_tiles).
fn lamp_tiles(frame: FrameParams) -> vec2<u32> {
    return (vec2<u32>(frame.viewport_size) + LAMP_TILE_PIXELS - 1u) / LAMP_TILE_PIXELS;
}

struct RaySegment {
    t_start: f32,     // m, where the ray enters the atmosphere (0 inside it)
    t_end: f32,       // m, where it hits the ground or leaves the atmosphere
    hits_ground: bool,
    r: f32,           // m, radius at the ray origin
    mu: f32,          // cos of the ray's zenith angle at its origin
}

// The interval of the ray origin + t dir (origin camera-relative) that lies
// inside the atmosphere. An empty interval has t_end <= t_start.
fn get_ray_segment(atm: AtmosphereParams, planet_center: vec3<f32>, origin: vec3<f32>, dir: vec3<f32>) -> RaySegment {
    let to_origin = origin - planet_center;
    let r = length(to_origin);
    let mu = dot(to_origin, dir) / r;
    var seg: RaySegment;
    seg.r = r;
    seg.mu = mu;
    seg.t_start = 0.0;
    seg.hits_ground = ray_intersects_ground(atm, r, mu);
    if r > atm.top_radius {
        // Outside: enter at the near root of the top sphere, if any.
        let discriminant = (atm.top_radius - r) * (atm.top_radius + r) + r * r * mu * mu;
        if mu >= 0.0 || discriminant < 0.0 {
            seg.t_end = 0.0;
            seg.hits_ground = false;
            return seg;
        }
        seg.t_start = -r * mu - sqrt(discriminant);
    }
    if seg.hits_ground {
        seg.t_end = distance_to_bottom_atmosphere_boundary(atm, r, mu);
    } else {
        seg.t_end = distance_to_top_atmosphere_boundary(atm, r, mu);
    }
    return seg;
}

// The far level's stretch (start, end) in metres of a pixel's ray: from
// start_distance, or where the ray enters the atmosphere from space, to the
// scene surface (surface_distance > 0) or out of the atmosphere. Empty
// (end <= start) where the ray misses the atmosphere. A surface pixel seen
// from inside the atmosphere needs no ray geometry.
fn far_ray_extent(atm: AtmosphereParams, planet_center: vec3<f32>, dir: vec3<f32>, start_distance: f32,
    surface_distance: f32) -> vec2<f32> {
    var extent = vec2<f32>(start_distance, surface_distance);
    if surface_distance <= 0.0 || length(planet_center) > atm.top_radius {
        let seg = get_ray_segment(atm, planet_center, vec3<f32>(0.0), dir);
        if surface_distance <= 0.0 {
            extent.y = seg.t_end;
        }
        extent.x = max(seg.t_start, start_distance);
    }
    return extent;
}

// Transmittance of the far level's stretch start .. end (metres) of the
// camera ray along dir, from two optical depth table lookups
// (get_transmittance_along_ray). Twin: reference::ray::get_far_ray_transmittance.
fn get_far_ray_transmittance(atm: AtmosphereParams, lut: texture_2d<f32>, planet_center: vec3<f32>,
    dir: vec3<f32>, start: f32, end: f32) -> vec3<f32> {
    let p0 = dir * start - planet_center;
    let r0 = length(p0);
    let mu0 = dot(p0, dir) / r0;
    return get_transmittance_along_ray(atm, lut, r0, mu0, max(end - start, 0.0), ray_intersects_ground(atm, r0, mu0));
}

// The camera's ray through a pixel's centre and the stretch of it that
// brute force marches: from where it enters the atmosphere to the scene's
// surface (surface_distance > 0) or to where it leaves the atmosphere or
// meets the planet. (dir, t_start, t_end).
struct PixelRay {
    dir: vec3<f32>,
    t_start: f32,     // m
    t_end: f32,       // m
}

fn get_pixel_ray(atm: AtmosphereParams, frame: FrameParams, pixel: vec2<u32>, surface_distance: f32) -> PixelRay {
    let dir = camera_ray_direction(frame, vec2<f32>(pixel) + 0.5);
    let seg = get_ray_segment(atm, frame.planet_center, vec3<f32>(0.0), dir);
    return PixelRay(dir, seg.t_start, select(seg.t_end, surface_distance, surface_distance > 0.0));
}

// Compute pass: the near level's lighting and density (the paper's IPMDE):
// at one point per froxel, jittered in depth within its slice, the air's
// and the fog's extinction and the light they scatter towards the camera,
// from the sun (shadow map, transmittance table, fog self-shadowing),
// the ambient terms and the local lights of the froxel's light cluster
// (common::media_scattering, as brute force evaluates them, the fog's
// self-shadowing from the light-space shadow volume). Each local light's
// inverse square, in its smooth part only (near_halos adds the halo), is
// averaged over the froxel's segment of its centre ray
// (froxel_light_strata), so that a light between two slices'
// centres is neither missed nor smeared: the depth slices need not
// resolve it, only the froxels' width across the screen.
// Writes the source J (rgb) and the fog's extinction (a); the air's is
// recomputed from the altitude where it is integrated. Rust: near::Near.

#import common::types
#import common::bindings
#import common::ray
#import common::shadow
#import common::froxel
#import common::media_scattering
#import common::table_count

@group(1) @binding(0) var<uniform> near: NearParams;
@group(1) @binding(1) var<storage, read> light_list_counts: array<u32>;
@group(1) @binding(2) var<storage, read> light_lists: array<u32>;
@group(1) @binding(3) var froxel_source: texture_storage_3d<rgba32float, write>;

fn light_visibility(p: vec3<f32>) -> f32 {
    let c = shadow_map_coords(frame, p);
    if c.w == 0.0 {
        return 1.0;
    }
    return shadow_map_pcf(shadow_map, frame.shadow_map_size, c.xy, c.z);
}

// One local light's light scattered towards -dir per metre, averaged
// over the segment [d0, d1] of the ray along dir from the camera, the
// segment's medium that of the froxel (as froxel_integrate holds each
// slice homogeneous), is a quadrature in strata of equal angle about the
// light: u = t - t0 = h_s tan(theta) (t0 the ray's closest approach, h_s
// its distance to the light but at least FROXEL_LIGHT_SAMPLING_RADIUS
// times the halo radius r, under which the smooth part stays flat), so
// that dt = (h_s^2 + u^2) / h_s dtheta cancels the inverse square: a
// segment that passes the light takes its peak whole, and one far from it
// has a single stratum at the froxel's jittered depth. The strata are at
// most FROXEL_LIGHT_STRATUM_RAD wide, at most FROXEL_LIGHT_STRATA of them
// (n; 0 where the light's range misses the segment). Each is lit as
// local_light_in_scattering lights a point, except the fog between it and
// the light: marched once, from the middle stratum, and scaled by
// distance for the others (the strata lie within one depth slice).
struct LightStrata {
    t0: f32,
    hs: f32,
    theta_a: f32,
    dtheta: f32,
    n: u32,
    // The fog's optical depth per metre towards the light. 1/m
    fog_per_m: f32,
    // The halo radius. m
    r: f32,
    // dtheta / (d1 - d0), the strata's weight before (h_s^2 + u^2) / h_s. rad/m
    weight: f32,
}

fn froxel_light_strata(dir: vec3<f32>, d0: f32, d1: f32, light: LightParams, r: f32) -> LightStrata {
    let t0 = dot(light.position, dir);
    let h = sqrt(max(dot(light.position, light.position) - t0 * t0, 0.0));
    let hs = max(h, max(r * FROXEL_LIGHT_SAMPLING_RADIUS, LIGHT_MIN_DISTANCE_M));
    let theta_a = atan((d0 - t0) / hs);
    let theta_b = atan((d1 - t0) / hs);
    let nearest = clamp(t0, d0, d1) - t0;
    var n = clamp(u32(ceil((theta_b - theta_a) / FROXEL_LIGHT_STRATUM_RAD)), 1u, FROXEL_LIGHT_STRATA);
    if h * h + nearest * nearest >= light.range * light.range {
        n = 0u;
    }
    let dtheta = (theta_b - theta_a) / f32(max(n, 1u));
    let p_mid = dir * (t0 + hs * tan(theta_a + (f32(n / 2u) + near.jitter) * dtheta));
    let v_mid = light.position - p_mid;
    let d_mid = max(length(v_mid), 1.0e-6);
    var fog_per_m = 0.0;
    if n > 0u {
        fog_per_m = fog_optical_depth(frame.planet_center, p_mid, v_mid / d_mid, d_mid, media.shadow_steps) / d_mid;
    }
    return LightStrata(t0, hs, theta_a, dtheta, n, fog_per_m, r, dtheta / (d1 - d0));
}

// Stratum i of a light's quadrature: its share of the segment's average.
// W m^-2 sr^-1 nm^-1 per m
fn froxel_light_stratum(dir: vec3<f32>, m: MediaSource, light: LightParams, s: LightStrata, i: u32) -> vec3<f32> {
    let u = s.hs * tan(s.theta_a + (f32(i) + near.jitter) * s.dtheta);
    let p = dir * (s.t0 + u);
    let a = local_light_arrival(light, p, s.r, false);
    if all(a.irradiance == vec3<f32>(0.0)) {
        return vec3<f32>(0.0);
    }
    let visibility = spot_shadow_visibility(light, p);
    let j = local_light_scattered(atmosphere, dir, m.densities, m.fog, true, a, s.fog_per_m * a.distance);
    return j * (visibility * s.weight * (s.hs * s.hs + u * u) / s.hs);
}

// The entry: this invocation's work, then the workgroup's table reads
// (common::table_count), in uniform control flow.
@compute @workgroup_size(FROXEL_WORKGROUP_SIZE_X, FROXEL_WORKGROUP_SIZE_Y, FROXEL_WORKGROUP_SIZE_Z)
fn main(
    @builtin(global_invocation_id) id: vec3<u32>,
    @builtin(local_invocation_index) local_index: u32,
) {
    light_froxel(id);
    add_table_reads(local_index);
}

fn light_froxel(id: vec3<u32>) {
    if any(id >= near.froxels) {
        return;
    }
    let dir = camera_ray_direction(frame, froxel_pixel(near, frame, vec2<f32>(id.xy) + 0.5));
    let slices = f32(near.froxels.z);
    let d0 = froxel_depth(near, f32(id.z) / slices);
    let d1 = froxel_depth(near, f32(id.z + 1u) / slices);
    let p = dir * froxel_depth(near, (f32(id.z) + near.jitter) / slices);
    let phase = media_phase(atmosphere, dir, frame.sun_direction);
    let m = get_media_source(atmosphere, optical_depth_lut, multiple_scattering_lut, sky_irradiance_lut,
        frame.planet_center, frame.sun_direction, p, dir, phase, MEDIA_AIR | MEDIA_AMBIENT | MEDIA_SHADOW_VOLUME);
    var j = m.j;
    let c = id / near.cluster_froxels;
    let cluster = (c.z * near.clusters.y + c.y) * near.clusters.x + c.x;
    let count = light_list_counts[cluster];
    // One loop over every listed light's strata: a loop of strata inside
    // the loop of lights, its trip count different between neighbouring
    // froxels, crashed lavapipe 22.3 (its queue thread, at dispatch).
    var k = 0u;
    var i = 0u;
    var light: LightParams;
    var strata: LightStrata;
    strata.n = 0u;
    loop {
        if i >= strata.n {
            if k >= count {
                break;
            }
            light = lights[light_lists[cluster * near.light_capacity + k]];
            strata = froxel_light_strata(dir, d0, d1, light, light_halo_radius(near, light.position));
            k += 1u;
            i = 0u;
            continue;
        }
        j += froxel_light_stratum(dir, m, light, strata, i);
        i += 1u;
    }
    textureStore(froxel_source, id, vec4<f32>(j, m.fog.sigma_t));
}

// Compute pass: the local lights' halos, per pixel. The froxels hold each
// light's inverse square only in its smooth part
// (common::media_scattering::light_falloff_smooth), which a froxel grid
// can resolve; the rest, the peak within light_halo_radius of the light
// (light_falloff_halo), is integrated here along each pixel's ray, for
// the lights of its screen tile's halo list (light_lists). The integral
// runs over the ray's chord through the halo's sphere, from the camera to
// the depth (the sky: the chord's end), with HALO_SAMPLES samples
// equiangular about the light: with t = t0 + h tan(theta) (t0 the ray's closest approach, h its
// distance to the light) dt = (h^2 + (t - t0)^2) / h dtheta, which
// cancels the inverse square. Each sample is lit as the froxels light a
// point (arrival, spot shadow, the fog and air between it and the light,
// scattering and phase), seen through the near level's transmittance to
// it and weighted by the near level's share in the split's blend zone;
// the fog there is the height fog's and the density volume's. Past the
// split no froxel holds a light's smooth part and the far level has no
// local lights, so there the halo takes the light's whole inverse square
// (inside the halo's sphere; the glow beyond it is left out), in the
// blend zone the far level's share of it, seen through the near level's
// transmittance to the split times the air's (the table) and the fog's
// (halo_fog_depth from the split's point) from the split on. The composite adds the result to the
// near level's in-scattering.
// Rust: near::Near.

#import common::types
#import common::bindings
#import common::ray
#import common::atmosphere
#import common::scattering
#import common::media
#import common::media_scattering
#import common::froxel
#import common::table_count

@group(1) @binding(0) var<uniform> near: NearParams;
@group(1) @binding(1) var<storage, read> halo_list_counts: array<u32>;
@group(1) @binding(2) var<storage, read> halo_lists: array<u32>;
@group(1) @binding(3) var scene_distance: texture_2d<f32>;
@group(1) @binding(4) var near_transmittance: texture_3d<f32>;
@group(1) @binding(5) var near_halos: texture_storage_2d<rgba32float, write>;

// Required by common::media_scattering (the sun's shadow): halos are
// local lights only.
fn light_visibility(p: vec3<f32>) -> f32 {
    return 1.0;
}

// The fog at p: the height fog's and the clusters' and volumes' from the
// density volume (as the far level reads them).
fn halo_fog(p: vec3<f32>, h: f32) -> FogSample {
    return with_height_fog(fog_density_sample(media.fog_density, fog_density, p), h);
}

// The fog's optical depth from p to a light at distance d along unit
// to_light: the height fog's closed form and the density volume's at the
// midpoint (d is at most a halo's radius).
fn halo_fog_depth(p: vec3<f32>, h: f32, to_light: vec3<f32>, d: f32) -> f32 {
    let up = normalize(p - frame.planet_center);
    let mid = p + to_light * (0.5 * d);
    return height_fog_optical_depth(media.height_fog, h, dot(to_light, up), d)
        + fog_density_sample(media.fog_density, fog_density, mid).sigma_t * d;
}

// The entry: this invocation's work, then the workgroup's table reads
// (common::table_count), in uniform control flow.
@compute @workgroup_size(WORKGROUP_SIZE_X, WORKGROUP_SIZE_Y, 1)
fn main(
    @builtin(global_invocation_id) id: vec3<u32>,
    @builtin(local_invocation_index) local_index: u32,
) {
    halo_pixel(id);
    add_table_reads(local_index);
}

fn halo_pixel(id: vec3<u32>) {
    let size = vec2<u32>(frame.viewport_size);
    if any(id.xy >= size) {
        return;
    }
    let distance = textureLoad(scene_distance, id.xy, 0).x;
    let s = select(3.0e38, distance, distance > 0.0);
    let dir = camera_ray_direction(frame, vec2<f32>(id.xy) + 0.5);
    let froxel = vec2<u32>((vec2<f32>(id.xy) + 0.5) / frame.viewport_size * vec2<f32>(near.froxels.xy));
    let tile = min(froxel / near.cluster_froxels.xy, near.clusters.xy - 1u);
    let index = tile.y * near.clusters.x + tile.x;
    let count = halo_list_counts[index];
    if count == 0u {
        textureStore(near_halos, id.xy, vec4<f32>(0.0, 0.0, 0.0, 1.0));
        return;
    }
    let jitter = pixel_hash(id.xy);
    let footprint = froxel_footprint(near, frame, id.xy);
    // The air's transmittance from the camera to the split (the table), the
    // near level's there, and the split's point and altitude, for the
    // samples past the split.
    let r_camera = length(frame.planet_center);
    let mu = dot(dir, -frame.planet_center / r_camera);
    let hits_ground = ray_intersects_ground(atmosphere, r_camera, mu);
    let air_to_split = get_transmittance_along_ray(atmosphere, optical_depth_lut, r_camera, mu, near.split, hits_ground);
    let seen_split = near_transmittance_at(near, near_transmittance, footprint, near.split);
    let p_split = dir * near.split;
    let altitude_split = get_fog_altitude(media.height_fog, frame.planet_center, p_split);
    var l = vec3<f32>(0.0);
    for (var k = 0u; k < count; k += 1u) {
        let light = lights[halo_lists[index * near.light_capacity + k]];
        let r = light_halo_radius(near, light.position);
        let reach = min(r, light.range);
        let t0 = dot(light.position, dir);
        let h2 = max(dot(light.position, light.position) - t0 * t0, 0.0);
        if h2 >= reach * reach {
            continue;
        }
        let half_chord = sqrt(reach * reach - h2);
        let ta = max(t0 - half_chord, 0.0);
        let tb = min(t0 + half_chord, s);
        if tb <= ta {
            continue;
        }
        let h = max(sqrt(h2), LIGHT_MIN_DISTANCE_M);
        let theta_a = atan((ta - t0) / h);
        let dtheta = (atan((tb - t0) / h) - theta_a) / f32(HALO_SAMPLES);
        for (var i = 0u; i < HALO_SAMPLES; i += 1u) {
            let u = h * tan(theta_a + (f32(i) + jitter) * dtheta);
            let t = t0 + u;
            let p = dir * t;
            let share = 1.0 - split_blend(near.blend_start, near.split, t);
            var a = local_light_arrival(light, p, r, true);
            if share < 1.0 {
                a.irradiance += (1.0 - share) * local_light_arrival(light, p, r, false).irradiance;
            }
            if all(a.irradiance == vec3<f32>(0.0)) {
                continue;
            }
            let visibility = spot_shadow_visibility(light, p);
            let altitude = get_fog_altitude(media.height_fog, frame.planet_center, p);
            let densities = get_layer_densities(atmosphere, length(p - frame.planet_center) - atmosphere.bottom_radius);
            let fog = halo_fog(p, altitude);
            let fog_depth = halo_fog_depth(p, altitude, a.to_light, a.distance);
            let j = local_light_scattered(atmosphere, dir, densities, fog, true, a, fog_depth) * visibility;
            var seen = near_transmittance_at(near, near_transmittance, footprint, t);
            if t > near.split {
                let air = get_transmittance_along_ray(atmosphere, optical_depth_lut, r_camera, mu, t, hits_ground)
                    / max(air_to_split, vec3<f32>(1e-30));
                seen = seen_split * min(air, vec3<f32>(1.0))
                    * exp(-halo_fog_depth(p_split, altitude_split, dir, t - near.split));
            }
            l += j * seen * (dtheta * (h * h + u * u) / h);
        }
    }
    textureStore(near_halos, id.xy, vec4<f32>(l, 1.0));
}

// Compute pass: the near level's lighting and density (the paper's IPMDE):
// at one point per froxel, jittered in depth within its slice, the air's
// and the fog's extinction and the light they scatter towards the camera,
// from the sun (shadow map, transmittance table, fog self-shadowing),
// the ambient terms and the local lights of the froxel's light cluster
// (common::media_scattering, as brute force evaluates them, the fog's
// self-shadowing from the light-space shadow volume), each light's
// inverse square in its smooth part only (near_halos adds the halo).
// Writes the source J (rgb) and the fog's extinction (a); the air's is
// recomputed from the altitude where it is integrated. Rust: near::Near.

#import common::types
#import common::bindings
#import common::ray
#import common::shadow
#import common::froxel
#import common::media_scattering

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

@compute @workgroup_size(FROXEL_WORKGROUP_SIZE_X, FROXEL_WORKGROUP_SIZE_Y, FROXEL_WORKGROUP_SIZE_Z)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if any(id >= near.froxels) {
        return;
    }
    let dir = camera_ray_direction(frame, froxel_pixel(near, frame, vec2<f32>(id.xy) + 0.5));
    let p = dir * froxel_depth(near, (f32(id.z) + near.jitter) / f32(near.froxels.z));
    let phase = media_phase(atmosphere, dir, frame.sun_direction);
    let m = get_media_source(atmosphere, optical_depth_lut, multiple_scattering_lut, sky_irradiance_lut,
        frame.planet_center, frame.sun_direction, p, dir, phase, MEDIA_AIR | MEDIA_AMBIENT | MEDIA_SHADOW_VOLUME);
    var j = m.j;
    let c = id / near.cluster_froxels;
    let cluster = (c.z * near.clusters.y + c.y) * near.clusters.x + c.x;
    let count = light_list_counts[cluster];
    for (var k = 0u; k < count; k += 1u) {
        let light = lights[light_lists[cluster * near.light_capacity + k]];
        j += local_light_in_scattering(atmosphere, frame.planet_center, p, dir, m.densities, m.fog, true,
            media.shadow_steps, light, light_halo_radius(near, light.position));
    }
    textureStore(froxel_source, id, vec4<f32>(j, m.fog.sigma_t));
}

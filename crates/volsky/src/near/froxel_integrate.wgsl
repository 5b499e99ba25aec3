// Compute pass: the near level's integration (the paper's Fig. 7). One
// thread per froxel column accumulates front to back, slice by slice, the
// in-scattered light L and transmittance T to each slice's far boundary,
// each slice homogeneous with its froxel's source and extinction (the
// fog's from froxel_lighting, the air's at the froxel's altitude), in the
// split's blend zone weighted by the near level's share of the medium. The
// transmittance's alpha holds the height fog's part of the optical depth
// (as the slices sampled it), which the composite replaces by each
// pixel's own (common::froxel::near_lookup): height fog tens of metres
// thick, seen edge-on, changes within one froxel's width. The composite
// reads the result at min(depth, split). Rust: near::Near.

#import common::types
#import common::bindings
#import common::ray
#import common::atmosphere
#import common::scattering
#import common::froxel
#import common::media

@group(1) @binding(0) var<uniform> near: NearParams;
@group(1) @binding(1) var froxel_source: texture_3d<f32>;
@group(1) @binding(2) var near_inscatter: texture_storage_3d<rgba32float, write>;
@group(1) @binding(3) var near_transmittance: texture_storage_3d<rgba32float, write>;

@compute @workgroup_size(WORKGROUP_SIZE_X, WORKGROUP_SIZE_Y, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if any(id.xy >= near.froxels.xy) {
        return;
    }
    let dir = camera_ray_direction(frame, froxel_pixel(near, frame, vec2<f32>(id.xy) + 0.5));
    let slices = f32(near.froxels.z);
    var l = vec3<f32>(0.0);
    var t = vec3<f32>(1.0);
    var height_fog_depth = 0.0;
    let hf = media.height_fog;
    var d0 = 0.0;
    for (var z = 0u; z < near.froxels.z; z += 1u) {
        let d1 = froxel_depth(near, f32(z + 1u) / slices);
        let p = dir * froxel_depth(near, (f32(z) + near.jitter) / slices);
        let h = length(p - frame.planet_center) - atmosphere.bottom_radius;
        let source = textureLoad(froxel_source, vec3<u32>(id.xy, z), 0);
        // In the split's blend zone the near level takes its share of the
        // medium (the far level the rest).
        let share = 1.0 - split_blend(near.blend_start, near.split, 0.5 * (d0 + d1));
        let sigma_t = share * (get_extinction(atmosphere, get_layer_densities(atmosphere, h)) + vec3<f32>(source.a));
        l += t * share * source.rgb * segment_integral(sigma_t, d1 - d0);
        t *= exp(-sigma_t * (d1 - d0));
        height_fog_depth += share * height_fog_density(hf, get_fog_altitude(hf, frame.planet_center, p)) * (d1 - d0);
        textureStore(near_inscatter, vec3<u32>(id.xy, z), vec4<f32>(l, 1.0));
        textureStore(near_transmittance, vec3<u32>(id.xy, z), vec4<f32>(t, height_fog_depth));
        d0 = d1;
    }
}

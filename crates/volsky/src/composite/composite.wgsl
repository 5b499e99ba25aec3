// Compute pass: out = scene * T + L, the sun disk behind sky pixels, with
// the near level in front where the frame has one: L = L_near + T_near
// L_far and T = T_near T_far, the near level read at min(depth, split)
// (common::froxel::near_lookup), its lights' halos (near_halos) added to
// L_near. Writes
// linear radiance (hdr) and, per workgroup, the sum of ln luminance over its
// pixels for the exposure pass. Rust: composite::Composite.

#import common::atmosphere
#import common::bindings
#import common::ray
#import common::tonemap
#import common::froxel

@group(1) @binding(0) var scene_color: texture_2d<f32>;
@group(1) @binding(1) var scene_distance: texture_2d<f32>;
@group(1) @binding(2) var inscatter: texture_2d<f32>;
@group(1) @binding(3) var transmittance: texture_2d<f32>;
@group(1) @binding(4) var hdr: texture_storage_2d<rgba32float, write>;
@group(1) @binding(5) var<storage, read_write> log_luminance_sums: array<f32>;
@group(1) @binding(6) var<uniform> near: NearParams;
@group(1) @binding(7) var near_inscatter: texture_3d<f32>;
@group(1) @binding(8) var near_transmittance: texture_3d<f32>;
@group(1) @binding(9) var near_halos: texture_2d<f32>;

// true in the pipeline of frames with a near level (composite::Composite):
// frames without one run a shader without its lookup.
override NEAR_LEVEL: bool = false;

const WORKGROUP_PIXELS: u32 = WORKGROUP_SIZE_X * WORKGROUP_SIZE_Y;
var<workgroup> partial_sums: array<f32, WORKGROUP_PIXELS>;

@compute @workgroup_size(WORKGROUP_SIZE_X, WORKGROUP_SIZE_Y, 1)
fn main(
    @builtin(global_invocation_id) id: vec3<u32>,
    @builtin(local_invocation_index) local: u32,
    @builtin(workgroup_id) group: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
) {
    let size = vec2<u32>(frame.viewport_size);
    var log_luminance = 0.0;
    if id.x < size.x && id.y < size.y {
        var scene = textureLoad(scene_color, id.xy, 0).rgb;
        let distance = textureLoad(scene_distance, id.xy, 0).x;
        if distance <= 0.0 {
            let dir = camera_ray_direction(frame, vec2<f32>(id.xy) + 0.5);
            scene = sun_disk_radiance(atmosphere, dot(dir, frame.sun_direction));
        }
        var l = textureLoad(inscatter, id.xy, 0).rgb;
        var t = textureLoad(transmittance, id.xy, 0).rgb;
        if NEAR_LEVEL {
            let n = near_lookup(near, frame, near_inscatter, near_transmittance, id.xy,
                select(near.split, distance, distance > 0.0));
            l = n.inscatter + textureLoad(near_halos, id.xy, 0).rgb + n.transmittance * l;
            t = n.transmittance * t;
        }
        let radiance = scene * t + l;
        textureStore(hdr, id.xy, vec4<f32>(radiance, 1.0));
        log_luminance = log(max(photometric_luminance(radiance), LUMINANCE_FLOOR));
    }
    // Tree reduction over the workgroup (pixels outside the image add 0).
    partial_sums[local] = log_luminance;
    workgroupBarrier();
    for (var stride = WORKGROUP_PIXELS / 2u; stride > 0u; stride = stride / 2u) {
        if local < stride {
            partial_sums[local] += partial_sums[local + stride];
        }
        workgroupBarrier();
    }
    if local == 0u {
        log_luminance_sums[group.y * groups.x + group.x] = partial_sums[0];
    }
}

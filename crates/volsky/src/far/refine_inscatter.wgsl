// Compute pass, per epipolar sample, after the first march: refinement on
// in-scattering (quality.inscatter_refinement_threshold > 0). An
// interpolated sample whose two ray-marched neighbours' in-scattered
// luminance differs by more than the relative threshold lies across a light
// shaft's edge: it is appended to the march list for a second march and
// marked (inscatter_marks 1) so that interpolation takes its own result.
// Every sample's mark is written, 0 elsewhere. Rust: far::Far.

#import common::types
#import common::epipolar
#import common::refinement

@group(1) @binding(0) var<uniform> far: FarParams;
@group(1) @binding(1) var interpolation_source: texture_2d<u32>;
@group(1) @binding(2) var marched_inscatter: texture_2d<f32>;
@group(1) @binding(3) var inscatter_marks: texture_storage_2d<r32uint, write>;
@group(1) @binding(4) var<storage, read_write> march_list: array<u32>;
@group(1) @binding(5) var<storage, read_write> counters: array<atomic<u32>, FAR_COUNTERS>;

@compute @workgroup_size(WORKGROUP_SIZE_X, WORKGROUP_SIZE_Y, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let k = id.x;
    let slice = id.y;
    if k >= far.samples_per_slice || slice >= far.slices {
        return;
    }
    let source = textureLoad(interpolation_source, vec2<u32>(k, slice), 0);
    var mark = 0u;
    if far.inscatter_refinement_threshold > 0.0 && source.z == KIND_INTERPOLATED && source.x != source.y {
        let a = textureLoad(marched_inscatter, vec2<u32>(source.x, slice), 0).rgb;
        let b = textureLoad(marched_inscatter, vec2<u32>(source.y, slice), 0).rgb;
        if is_inscatter_break(a, b, log(1.0 + far.inscatter_refinement_threshold)) {
            mark = 1u;
            let slot = atomicAdd(&counters[COUNTER_RAY_MARCHED], 1u);
            march_list[slot] = slice * far.samples_per_slice + k;
            atomicSub(&counters[COUNTER_INTERPOLATED], 1u);
        }
    }
    textureStore(inscatter_marks, vec2<u32>(k, slice), vec4<u32>(mark));
}

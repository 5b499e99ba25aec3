// Where an epipolar sample's result comes from, for the passes after the
// march (interpolate, debug_samples).
//
// The caller passes refinement's interpolation_source (refine.wgsl) and the
// marks of refinement on in-scattering (refine_inscatter.wgsl).

#import common::epipolar

// The sample's (left, right, kind) as refinement left it, except that a
// sample that refinement on in-scattering marched is a refined sample that
// takes its own result.
fn sample_source(
    interpolation_source: texture_2d<u32>,
    inscatter_marks: texture_2d<u32>,
    k: u32,
    slice: u32,
) -> vec4<u32> {
    if textureLoad(inscatter_marks, vec2<u32>(k, slice), 0).x != 0u {
        return vec4<u32>(k, k, KIND_REFINED, 0u);
    }
    return textureLoad(interpolation_source, vec2<u32>(k, slice), 0);
}

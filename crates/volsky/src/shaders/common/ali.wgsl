// The ali2016 baseline's parameters, shared by its passes
// (baselines/ali_march.wgsl, ali_continue.wgsl, ali_upsample.wgsl). Rust: baselines::ali::GpuAli.

struct AliParams {
    // The low-resolution grid.
    size: vec2<u32>,
    subsample: u32,
    _pad0: u32,
}

// The full-resolution pixel whose ray low-resolution texel `i` marches:
// the centre of its block, clamped to the image.
fn ali_block_centre(ali: AliParams, i: vec2<u32>, viewport: vec2<u32>) -> vec2<u32> {
    return min(i * ali.subsample + ali.subsample / 2u, viewport - 1u);
}

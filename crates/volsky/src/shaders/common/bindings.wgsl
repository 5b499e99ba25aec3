// Frame-level bindings of group 0. An entry file that imports this gets only the
// ones it uses in its (automatic) pipeline layout; Rust builds the bind group
// from that layout. Twin: gpu::FrameBindings, fields in binding order.

#import common::types

@group(0) @binding(0) var<uniform> atmosphere: AtmosphereParams;
@group(0) @binding(1) var<uniform> frame: FrameParams;
@group(0) @binding(2) var optical_depth_lut: texture_2d<f32>;
@group(0) @binding(3) var shadow_map: texture_depth_2d;
@group(0) @binding(4) var<storage, read> terrain_heights: array<f32>;
@group(0) @binding(5) var multiple_scattering_lut: texture_2d<f32>;
@group(0) @binding(6) var sky_irradiance_lut: texture_2d<f32>;
@group(0) @binding(7) var<uniform> media: MediaParams;
@group(0) @binding(8) var<storage, read> fog_spheroids: array<FogSpheroid>;
@group(0) @binding(9) var<storage, read> fog_clusters: array<FogCluster>;
@group(0) @binding(10) var<storage, read> fog_volumes: array<FogVolume>;
@group(0) @binding(11) var<storage, read> lights: array<LightParams>;
@group(0) @binding(12) var fog_shadow: texture_3d<f32>;
@group(0) @binding(13) var fog_density: texture_3d<f32>;
@group(0) @binding(14) var<storage, read> spot_shadow_matrices: array<mat4x4<f32>>;
@group(0) @binding(15) var spot_shadow_atlas: texture_depth_2d;
// The frame's table texel reads (common::table_count): a 64-bit count, low
// word first.
@group(0) @binding(16) var<storage, read_write> table_reads: array<atomic<u32>, 2>;

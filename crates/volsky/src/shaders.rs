//! WGSL assembly. Entry files pull shared code with `#import common::NAME`
//! lines; each library is pasted once, in first-import order. Rust owns every
//! size and count and injects them as WGSL `const`s in a prelude, so no
//! literal appears twice.

use crate::constants;
use crate::constants::PROBE_OUTPUTS;
use crate::constants::{
    MULTIPLE_SCATTERING_LUT_HEIGHT, MULTIPLE_SCATTERING_LUT_WIDTH, MULTIPLE_SCATTERING_RINGS,
    MULTIPLE_SCATTERING_STEPS, OPTICAL_DEPTH_LUT_HEIGHT, OPTICAL_DEPTH_LUT_STEPS, OPTICAL_DEPTH_LUT_WIDTH,
    SKY_IRRADIANCE_LUT_HEIGHT, SKY_IRRADIANCE_LUT_WIDTH, SKY_IRRADIANCE_RINGS, SKY_IRRADIANCE_STEPS,
};
use crate::reference::multiple_scattering::{RAYLEIGH_PHASE_L2, SH_L2};
use crate::reference::tonemap;

/// Workgroup size of the per-pixel compute passes.
pub const WORKGROUP_SIZE: (u32, u32) = (8, 8);

/// Shared WGSL libraries by import name.
const LIBRARIES: &[(&str, &str)] = &[
    ("common::types", include_str!("shaders/common/types.wgsl")),
    ("common::math", include_str!("shaders/common/math.wgsl")),
    ("common::bindings", include_str!("shaders/common/bindings.wgsl")),
    ("common::atmosphere", include_str!("shaders/common/atmosphere.wgsl")),
    ("common::ray", include_str!("shaders/common/ray.wgsl")),
    ("common::shadow", include_str!("shaders/common/shadow.wgsl")),
    ("common::scattering", include_str!("shaders/common/scattering.wgsl")),
    ("common::single_scattering", include_str!("shaders/common/single_scattering.wgsl")),
    ("common::surface", include_str!("shaders/common/surface.wgsl")),
    ("common::terrain", include_str!("shaders/common/terrain.wgsl")),
    ("common::tonemap", include_str!("shaders/common/tonemap.wgsl")),
    ("common::epipolar", include_str!("shaders/common/epipolar.wgsl")),
    ("common::minmax", include_str!("shaders/common/minmax.wgsl")),
    ("common::tree_walk", include_str!("shaders/common/tree_walk.wgsl")),
    ("common::far_march", include_str!("shaders/common/far_march.wgsl")),
    ("common::marked_sample", include_str!("shaders/common/marked_sample.wgsl")),
    ("common::sample_source", include_str!("shaders/common/sample_source.wgsl")),
    ("common::multiple_scattering", include_str!("shaders/common/multiple_scattering.wgsl")),
    ("common::sky_view", include_str!("shaders/common/sky_view.wgsl")),
    ("common::unwarp", include_str!("shaders/common/unwarp.wgsl")),
    ("common::refinement", include_str!("shaders/common/refinement.wgsl")),
    ("common::noise", include_str!("shaders/common/noise.wgsl")),
    ("common::media", include_str!("shaders/common/media.wgsl")),
    ("common::media_scattering", include_str!("shaders/common/media_scattering.wgsl")),
    ("common::fetch_count", include_str!("shaders/common/fetch_count.wgsl")),
    ("common::table_count", include_str!("shaders/common/table_count.wgsl")),
    ("common::brute_shadow", include_str!("shaders/common/brute_shadow.wgsl")),
    ("common::soft_shadow", include_str!("shaders/common/soft_shadow.wgsl")),
    ("common::ali", include_str!("shaders/common/ali.wgsl")),
    ("common::march_chunk", include_str!("shaders/common/march_chunk.wgsl")),
    ("common::froxel", include_str!("shaders/common/froxel.wgsl")),
];

/// Every entry file: (pipeline label, source). File, label and Rust field share a name.
pub const ENTRIES: &[(&str, &str)] = &[
    ("optical_depth_lut", include_str!("atmosphere/optical_depth_lut.wgsl")),
    ("multiple_scattering_lut", include_str!("atmosphere/multiple_scattering_lut.wgsl")),
    ("sky_irradiance_lut", include_str!("atmosphere/sky_irradiance_lut.wgsl")),
    ("shadow_map", include_str!("scene/shadow_map.wgsl")),
    ("scene_pass", include_str!("scene/scene_pass.wgsl")),
    ("spot_shadow_map", include_str!("scene/spot_shadow_map.wgsl")),
    ("brute", include_str!("baselines/brute.wgsl")),
    ("brute_continue", include_str!("baselines/brute_continue.wgsl")),
    ("ali_march", include_str!("baselines/ali_march.wgsl")),
    ("ali_continue", include_str!("baselines/ali_continue.wgsl")),
    ("ali_upsample", include_str!("baselines/ali_upsample.wgsl")),
    ("light_lists", include_str!("near/light_lists.wgsl")),
    ("froxel_lighting", include_str!("near/froxel_lighting.wgsl")),
    ("near_halos", include_str!("near/near_halos.wgsl")),
    ("froxel_integrate", include_str!("near/froxel_integrate.wgsl")),
    ("debug_froxels", include_str!("near/debug_froxels.wgsl")),
    ("fog_shadow", include_str!("near/fog_shadow.wgsl")),
    ("fog_density", include_str!("near/fog_density.wgsl")),
    ("composite", include_str!("composite/composite.wgsl")),
    ("lamp_lists", include_str!("composite/lamp_lists.wgsl")),
    ("exposure", include_str!("composite/exposure.wgsl")),
    ("tonemap", include_str!("composite/tonemap.wgsl")),
    ("slice_ends", include_str!("far/slice_ends.wgsl")),
    ("epipolar_coords", include_str!("far/epipolar_coords.wgsl")),
    ("refine", include_str!("far/refine.wgsl")),
    ("refine_inscatter", include_str!("far/refine_inscatter.wgsl")),
    ("march_args", include_str!("far/march_args.wgsl")),
    ("minmax_tree", include_str!("far/minmax_tree.wgsl")),
    ("march", include_str!("far/march.wgsl")),
    ("interpolate", include_str!("far/interpolate.wgsl")),
    ("unwarp", include_str!("far/unwarp.wgsl")),
    ("fallback_args", include_str!("far/fallback_args.wgsl")),
    ("fallback", include_str!("far/fallback.wgsl")),
    ("sky_view_lut", include_str!("far/sky_view_lut.wgsl")),
    ("tree_check", include_str!("far/tree_check.wgsl")),
    ("debug_pixels", include_str!("far/debug_pixels.wgsl")),
    ("debug_samples", include_str!("far/debug_samples.wgsl")),
    ("probe_functions", include_str!("probe/probe_functions.wgsl")),
    ("probe_sky", include_str!("probe/probe_sky.wgsl")),
    ("probe_unwarp", include_str!("probe/probe_unwarp.wgsl")),
    ("probe_refinement", include_str!("probe/probe_refinement.wgsl")),
    ("probe_media", include_str!("probe/probe_media.wgsl")),
];

/// The f64 constants that CPU twins share with WGSL.
const FLOAT_CONSTANTS: &[(&str, f64)] = &[
    ("EPIPOLAR_DENSITY_GAIN", constants::EPIPOLAR_DENSITY_GAIN),
    ("EPIPOLE_MIN_W", constants::EPIPOLE_MIN_W),
    ("LEAF_MARGIN_TEXELS", constants::LEAF_MARGIN_TEXELS),
    ("LINE_BACK_TEXELS", constants::LINE_BACK_TEXELS),
    ("SECTION_POINT_LEAVES", constants::SECTION_POINT_LEAVES),
    ("FAR_MIN_TRANSMITTANCE", constants::FAR_MIN_TRANSMITTANCE),
    ("UNWARP_MIN_TOTAL_WEIGHT", constants::UNWARP_MIN_TOTAL_WEIGHT),
    ("ALI_SOFT_SHADOW_OFFSET_TEXELS", constants::ALI_SOFT_SHADOW_OFFSET_TEXELS),
    ("ALI_BILATERAL_SIGMA", constants::ALI_BILATERAL_SIGMA),
    ("ALI_MIN_TOTAL_WEIGHT", constants::ALI_MIN_TOTAL_WEIGHT),
    ("REFINE_INVALID_LOG_LENGTH", constants::REFINE_INVALID_LOG_LENGTH),
    ("SPHEROID_SUPPORT", constants::SPHEROID_SUPPORT),
    ("NOISE_CONTRAST", constants::NOISE_CONTRAST),
    ("NOISE_OCTAVE_SHIFT", constants::NOISE_OCTAVE_SHIFT),
    ("HEIGHT_FOG_GRAZING_MU_FACTOR", constants::HEIGHT_FOG_GRAZING_MU_FACTOR),
    ("LIGHT_MIN_DISTANCE_M", constants::LIGHT_MIN_DISTANCE_M),
    ("SPOT_SHADOW_BIAS_M", constants::SPOT_SHADOW_BIAS_M),
    ("SPOT_SHADOW_BIAS_SLOPE", constants::SPOT_SHADOW_BIAS_SLOPE),
    ("NEAR_LOOKUP_DITHER", constants::NEAR_LOOKUP_DITHER),
    ("NEAR_OPACITY_FLOOR", constants::NEAR_OPACITY_FLOOR),
    ("NEAR_SOURCE_MEAN_WEIGHT", constants::NEAR_SOURCE_MEAN_WEIGHT),
    ("NEAR_HEIGHT_FOG_DEPTH_MAX", constants::NEAR_HEIGHT_FOG_DEPTH_MAX),
    ("HALO_MIN_RADIUS_M", constants::HALO_MIN_RADIUS_M),
    ("LAMP_DEPTH_MARGIN_M", constants::LAMP_DEPTH_MARGIN_M),
    ("FROXEL_LIGHT_SAMPLING_RADIUS", constants::FROXEL_LIGHT_SAMPLING_RADIUS),
    ("FROXEL_LIGHT_STRATUM_RAD", constants::FROXEL_LIGHT_STRATUM_RAD),
    ("LUMINOUS_EFFICACY_R", tonemap::LUMINOUS_EFFICACY_RGB[0]),
    ("LUMINOUS_EFFICACY_G", tonemap::LUMINOUS_EFFICACY_RGB[1]),
    ("LUMINOUS_EFFICACY_B", tonemap::LUMINOUS_EFFICACY_RGB[2]),
    ("LUMINANCE_PER_RADIANCE", tonemap::LUMINANCE_PER_RADIANCE),
    ("CHANNELS_TO_SRGB_00", tonemap::CHANNELS_TO_LINEAR_SRGB[0][0]),
    ("CHANNELS_TO_SRGB_01", tonemap::CHANNELS_TO_LINEAR_SRGB[0][1]),
    ("CHANNELS_TO_SRGB_02", tonemap::CHANNELS_TO_LINEAR_SRGB[0][2]),
    ("CHANNELS_TO_SRGB_10", tonemap::CHANNELS_TO_LINEAR_SRGB[1][0]),
    ("CHANNELS_TO_SRGB_11", tonemap::CHANNELS_TO_LINEAR_SRGB[1][1]),
    ("CHANNELS_TO_SRGB_12", tonemap::CHANNELS_TO_LINEAR_SRGB[1][2]),
    ("CHANNELS_TO_SRGB_20", tonemap::CHANNELS_TO_LINEAR_SRGB[2][0]),
    ("CHANNELS_TO_SRGB_21", tonemap::CHANNELS_TO_LINEAR_SRGB[2][1]),
    ("CHANNELS_TO_SRGB_22", tonemap::CHANNELS_TO_LINEAR_SRGB[2][2]),
    ("SATURATION_LUMINANCE_FACTOR", tonemap::SATURATION_LUMINANCE_FACTOR),
    ("METER_CALIBRATION_K", tonemap::METER_CALIBRATION_K),
    ("LUMINANCE_FLOOR", tonemap::LUMINANCE_FLOOR),
    ("SKY_VIEW_HORIZON_MARGIN", constants::SKY_VIEW_HORIZON_MARGIN),
    ("RAYLEIGH_PHASE_L2", RAYLEIGH_PHASE_L2),
    ("SH_L2_Z", SH_L2[0]),
    ("SH_L2_XZ", SH_L2[1]),
    ("SH_L2_X", SH_L2[2]),
];

/// The constants every module sees.
fn prelude() -> String {
    let consts: &[(&str, u32)] = &[
        ("OPTICAL_DEPTH_LUT_WIDTH", OPTICAL_DEPTH_LUT_WIDTH),
        ("OPTICAL_DEPTH_LUT_HEIGHT", OPTICAL_DEPTH_LUT_HEIGHT),
        ("OPTICAL_DEPTH_LUT_STEPS", OPTICAL_DEPTH_LUT_STEPS),
        ("MULTIPLE_SCATTERING_LUT_WIDTH", MULTIPLE_SCATTERING_LUT_WIDTH),
        ("MULTIPLE_SCATTERING_LUT_HEIGHT", MULTIPLE_SCATTERING_LUT_HEIGHT),
        ("MULTIPLE_SCATTERING_RINGS", MULTIPLE_SCATTERING_RINGS),
        ("MULTIPLE_SCATTERING_STEPS", MULTIPLE_SCATTERING_STEPS),
        ("SKY_IRRADIANCE_LUT_WIDTH", SKY_IRRADIANCE_LUT_WIDTH),
        ("SKY_IRRADIANCE_LUT_HEIGHT", SKY_IRRADIANCE_LUT_HEIGHT),
        ("SKY_IRRADIANCE_RINGS", SKY_IRRADIANCE_RINGS),
        ("SKY_IRRADIANCE_STEPS", SKY_IRRADIANCE_STEPS),
        ("FAR_MS_STRIDE", constants::FAR_MS_STRIDE),
        ("WORKGROUP_SIZE_X", WORKGROUP_SIZE.0),
        ("WORKGROUP_SIZE_Y", WORKGROUP_SIZE.1),
        ("EXPOSURE_WORKGROUP_SIZE", crate::constants::EXPOSURE_WORKGROUP_SIZE),
        ("PROBE_OUTPUTS", PROBE_OUTPUTS as u32),
        ("PROBE_WORKGROUP_SIZE", crate::constants::PROBE_WORKGROUP_SIZE),
        ("PROBE_UNWARP_ROWS", constants::PROBE_UNWARP_ROWS),
        ("PROBE_UNWARP_OUTPUTS", constants::PROBE_UNWARP_OUTPUTS),
        ("PROBE_REFINEMENT_ROWS", constants::PROBE_REFINEMENT_ROWS),
        ("PROBE_REFINEMENT_OUTPUTS", constants::PROBE_REFINEMENT_OUTPUTS),
        ("PROBE_MEDIA_ROWS", constants::PROBE_MEDIA_ROWS),
        ("PROBE_MEDIA_OUTPUTS", constants::PROBE_MEDIA_OUTPUTS),
        ("HALO_SAMPLES", constants::HALO_SAMPLES),
        ("FROXEL_LIGHT_STRATA", constants::FROXEL_LIGHT_STRATA),
        ("NEAR_HEIGHT_FOG_CHORDS", constants::NEAR_HEIGHT_FOG_CHORDS),
        ("LAMP_TILE_PIXELS", constants::LAMP_TILE_PIXELS),
        ("LAMP_LIST_WORKGROUP_SIZE", constants::LAMP_LIST_WORKGROUP_SIZE),
        ("MAX_SAMPLES_PER_SLICE", crate::params::MAX_SAMPLES_PER_SLICE),
        ("REFINE_WORKGROUP_SIZE", constants::REFINE_WORKGROUP_SIZE),
        ("MINMAX_WORKGROUP_SIZE", constants::MINMAX_WORKGROUP_SIZE),
        ("MARCH_WORKGROUP_SIZE", constants::MARCH_WORKGROUP_SIZE),
        ("SLICE_ENDS_WORKGROUP_SIZE", constants::SLICE_ENDS_WORKGROUP_SIZE),
        ("LEAF_BOX_TEXELS", constants::LEAF_BOX_TEXELS),
        ("MAX_WORKGROUPS_PER_DIMENSION", constants::MAX_WORKGROUPS_PER_DIMENSION),
        ("MAX_TREE_LEAVES_PER_THREAD", constants::MAX_TREE_LEAVES / constants::MINMAX_WORKGROUP_SIZE),
        ("FAR_COUNTERS", constants::FAR_COUNTERS),
        ("COUNTER_RAY_MARCHED", constants::Counter::RayMarched as u32),
        ("COUNTER_INTERPOLATED", constants::Counter::Interpolated as u32),
        ("COUNTER_FALLBACK_PIXELS", constants::Counter::FallbackPixels as u32),
        ("COUNTER_TREE_NODES_VISITED", constants::Counter::TreeNodesVisited as u32),
        ("COUNTER_SHADOW_MAP_FETCHES", constants::Counter::ShadowMapFetches as u32),
        ("COUNTER_MARCH_BASE", constants::Counter::MarchBase as u32),
        ("COUNTER_NEXT_MARCH_BASE", constants::Counter::NextMarchBase as u32),
        ("COUNTER_TREE_BUILD_FETCHES", constants::Counter::TreeBuildFetches as u32),
        ("COUNTER_FALLBACK_FETCHES", constants::Counter::FallbackFetches as u32),
        ("COUNTER_FALLBACK_TREE_NODES", constants::Counter::FallbackTreeNodes as u32),
        ("COUNTER_SKY_VIEW_SAMPLES", constants::Counter::SkyViewSamples as u32),
        ("COUNTER_SKY_VIEW_PIXELS", constants::Counter::SkyViewPixels as u32),
        ("SKY_VIEW_LUT_WIDTH", constants::SKY_VIEW_LUT_WIDTH),
        ("SKY_VIEW_LUT_HEIGHT", constants::SKY_VIEW_LUT_HEIGHT),
        ("SKY_VIEW_STEPS", constants::SKY_VIEW_STEPS),
        ("FOG_VOLUME_BOX", constants::FOG_VOLUME_BOX),
        ("FOG_VOLUME_ELLIPSOID", constants::FOG_VOLUME_ELLIPSOID),
        ("MEDIA_AIR", constants::MEDIA_AIR),
        ("MEDIA_AMBIENT", constants::MEDIA_AMBIENT),
        ("MEDIA_SHADOW_VOLUME", constants::MEDIA_SHADOW_VOLUME),
        ("FAR_FOG_TRANSMITTANCE_STEPS", constants::FAR_FOG_TRANSMITTANCE_STEPS),
        ("FAR_BLEND_STEPS", constants::FAR_BLEND_STEPS),
        ("LIGHT_LIST_WORKGROUP_SIZE", constants::LIGHT_LIST_WORKGROUP_SIZE),
        ("FROXEL_WORKGROUP_SIZE_X", constants::FROXEL_WORKGROUP_SIZE.0),
        ("FROXEL_WORKGROUP_SIZE_Y", constants::FROXEL_WORKGROUP_SIZE.1),
        ("FROXEL_WORKGROUP_SIZE_Z", constants::FROXEL_WORKGROUP_SIZE.2),
    ];
    let mut s = String::from("// Injected by volsky::shaders from Rust constants.\n");
    for (name, value) in consts {
        s.push_str(&format!("const {name}: u32 = {value}u;\n"));
    }
    // As f32 literals: Debug keeps a point or an exponent.
    for (name, value) in FLOAT_CONSTANTS {
        s.push_str(&format!("const {name}: f32 = {:?}f;\n", *value as f32));
    }
    s
}

fn library(name: &str) -> &'static str {
    LIBRARIES
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, src)| *src)
        .unwrap_or_else(|| panic!("unknown WGSL import `{name}`"))
}

fn expand(src: &str, out: &mut String, seen: &mut Vec<String>) {
    for line in src.lines() {
        if let Some(name) = line.trim().strip_prefix("#import ") {
            let name = name.trim().to_string();
            if !seen.contains(&name) {
                seen.push(name.clone());
                out.push_str(&format!("// ---- {name}\n"));
                expand(library(&name), out, seen);
            }
        } else {
            out.push_str(line);
            out.push('\n');
        }
    }
}

/// The complete WGSL of the entry file with the given label.
pub fn compose(label: &str) -> String {
    let src = ENTRIES
        .iter()
        .find(|(n, _)| *n == label)
        .map(|(_, s)| *s)
        .unwrap_or_else(|| panic!("unknown WGSL entry `{label}`"));
    let mut out = prelude();
    expand(src, &mut out, &mut Vec::new());
    out
}

/// How shaders read the parameter blocks (the atmosphere's, the frame's,
/// the media's, the far and near levels' and the baselines'), which hold
/// the same bytes either way.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ParameterBinding {
    /// Uniform buffers, what GPUs read fastest: the default.
    #[default]
    Uniform,
    /// Read-only storage buffers, for processes that render many frames
    /// on Mesa's lavapipe (llvmpipe). Its Vulkan driver (seen in Mesa
    /// 22.3.6) folds the uniform values that steer a shader's branches and
    /// loops into the shader and compiles it anew on every bind, keeping
    /// every compiled copy until the device is dropped: a frame of volsky
    /// compiles 5 shaders this way and holds 2 to 4 MB more memory than
    /// the last, without end. Storage buffers are not folded, so nothing
    /// is compiled after the first frame. They cost lavapipe 15 to 25 %
    /// more time per frame, which is why single renders, benchmarks and
    /// tests keep uniforms; the viewer switches (`for_many_frames`).
    Storage,
}

impl ParameterBinding {
    /// The binding for a process that renders frame after frame on this
    /// adapter: Storage on llvmpipe, else Uniform.
    pub fn for_many_frames(info: &wgpu::AdapterInfo) -> ParameterBinding {
        let llvmpipe = info.name.to_lowercase().contains("llvmpipe") || info.driver.to_lowercase().contains("llvmpipe");
        if llvmpipe {
            ParameterBinding::Storage
        } else {
            ParameterBinding::Uniform
        }
    }
}

/// The entry file's WGSL with its parameter blocks declared as `binding`
/// says: as written (`var<uniform>`), or as read-only storage buffers.
/// The two read the same bytes (WGSL lays a struct out alike in both
/// address spaces).
pub fn compose_for(label: &str, binding: ParameterBinding) -> String {
    let src = compose(label);
    match binding {
        ParameterBinding::Uniform => src,
        ParameterBinding::Storage => src.replace("var<uniform>", "var<storage, read>"),
    }
}

/// Compiles the entry file `label` into a shader module of the same label,
/// its parameter blocks bound as `binding` says.
pub fn module(device: &wgpu::Device, label: &str, binding: ParameterBinding) -> wgpu::ShaderModule {
    device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(compose_for(label, binding).into()),
    })
}

#[cfg(test)]
pub(crate) use tests::assert_layout;

/// (field name, byte offset) of each named field of a `#[repr(C)]` struct,
/// for `assert_layout`: `field_offsets!(GpuFar; epipole, screen_size)`.
#[cfg(test)]
macro_rules! field_offsets {
    ($t:ty; $($f:ident),* $(,)?) => {
        &[$((stringify!($f), std::mem::offset_of!($t, $f))),*]
    };
}
#[cfg(test)]
pub(crate) use field_offsets;

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(label: &str) -> naga::Module {
        let src = compose(label);
        naga::front::wgsl::parse_str(&src).unwrap_or_else(|e| panic!("{label}: {}", e.emit_to_string(&src)))
    }

    /// naga parses and validates every entry file, with no GPU.
    #[test]
    fn every_wgsl_entry_validates() {
        for (label, _) in ENTRIES {
            let module = parse(label);
            let mut validator =
                naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::default());
            if let Err(e) = validator.validate(&module) {
                panic!("{label}: {}", e.emit_to_string(&compose(label)));
            }
        }
    }

    /// With its parameter blocks as storage buffers (ParameterBinding::
    /// Storage), every entry file still validates, and each block it
    /// declares is read-only storage there.
    #[test]
    fn every_wgsl_entry_validates_with_storage_parameter_blocks() {
        for (label, _) in ENTRIES {
            let src = compose_for(label, ParameterBinding::Storage);
            let module =
                naga::front::wgsl::parse_str(&src).unwrap_or_else(|e| panic!("{label}: {}", e.emit_to_string(&src)));
            let mut validator =
                naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::default());
            if let Err(e) = validator.validate(&module) {
                panic!("{label}: {}", e.emit_to_string(&src));
            }
            let uniforms = compose(label).matches("var<uniform>").count();
            let blocks = module
                .global_variables
                .iter()
                .filter(|(_, g)| g.space == naga::AddressSpace::Storage { access: naga::StorageAccess::LOAD })
                .count();
            assert!(!src.contains("var<uniform>"), "{label}: a uniform left");
            assert!(blocks >= uniforms, "{label}: {uniforms} parameter blocks, {blocks} read-only storage buffers");
        }
    }

    /// The module's functions that `f` calls, directly or not (naga's calls
    /// statements, through every nested block).
    fn reachable(module: &naga::Module, f: &naga::Function) -> std::collections::HashSet<String> {
        fn calls(block: &naga::Block, out: &mut Vec<naga::Handle<naga::Function>>) {
            for s in block.iter() {
                match s {
                    naga::Statement::Call { function, .. } => out.push(*function),
                    naga::Statement::Block(b) => calls(b, out),
                    naga::Statement::If { accept, reject, .. } => {
                        calls(accept, out);
                        calls(reject, out);
                    }
                    naga::Statement::Switch { cases, .. } => cases.iter().for_each(|c| calls(&c.body, out)),
                    naga::Statement::Loop { body, continuing, .. } => {
                        calls(body, out);
                        calls(continuing, out);
                    }
                    _ => {}
                }
            }
        }
        let mut todo = Vec::new();
        calls(&f.body, &mut todo);
        let mut seen = std::collections::HashSet::new();
        let mut names = std::collections::HashSet::new();
        while let Some(h) = todo.pop() {
            if seen.insert(h) {
                let g = &module.functions[h];
                names.insert(g.name.clone().unwrap_or_default());
                calls(&g.body, &mut todo);
            }
        }
        names
    }

    /// Every pass that reads the atmosphere's tables counts the texels for
    /// the work counts (common::table_count): an entry point whose calls
    /// reach lut_bilinear_load calls add_table_reads, except the passes that
    /// are not counted, named here. A new volumetric pass that forgets it
    /// fails here rather than reporting too few table bytes.
    #[test]
    fn every_pass_that_reads_the_tables_counts_them() {
        // The tables built once per atmosphere, the scene and the composite
        // (the same for every method), the debug views and the probes.
        const UNCOUNTED: &[&str] = &[
            "multiple_scattering_lut",
            "sky_irradiance_lut",
            "scene_pass",
            "composite",
            "probe_functions",
            "probe_sky",
            "probe_media",
        ];
        let mut counted = Vec::new();
        for (label, _) in ENTRIES {
            let module = parse(label);
            // A render pipeline's stages together (the scene pass's
            // fragment stage reads the tables, its vertex stage does not).
            let calls: Vec<_> = module.entry_points.iter().map(|e| reachable(&module, &e.function)).collect();
            let reads = calls.iter().any(|c| c.contains("lut_bilinear_load"));
            let counts = calls.iter().any(|c| c.contains("add_table_reads"));
            if UNCOUNTED.contains(label) {
                assert!(reads, "{label} reads no table: take it off UNCOUNTED");
                assert!(!counts, "{label} counts its table reads: take it off UNCOUNTED");
            } else {
                assert_eq!(reads, counts, "{label}: reads the tables {reads}, counts them {counts}");
            }
            if counts {
                counted.push(*label);
            }
        }
        assert_eq!(
            counted,
            [
                "brute",
                "brute_continue",
                "ali_march",
                "ali_continue",
                "ali_upsample",
                "froxel_lighting",
                "near_halos",
                "march",
                "interpolate",
                "unwarp",
                "fallback",
                "sky_view_lut"
            ],
            "the counted passes (docs/ARCHITECTURE.md lists them)"
        );
    }

    /// Each WGSL library imports what it uses: alone, with its own imports
    /// and the prelude, it parses and validates. The libraries that read
    /// globals or a function that the entry file declares are the
    /// exceptions, named here with what they need.
    #[test]
    fn every_wgsl_library_carries_its_imports() {
        // single_scattering calls the visibility function that its entry
        // file defines (brute force's shadow map, the CPU reference's
        // choice): a hook, not a global.
        const NEEDS_THE_ENTRY: &[(&str, &str)] = &[
            ("single_scattering", "fn light_visibility"),
            ("media_scattering", "fn light_visibility"),
            ("march_chunk", "fn light_visibility"),
        ];
        for (name, _) in LIBRARIES {
            let mut src = prelude();
            expand(&format!("#import {name}"), &mut src, &mut Vec::new());
            let parsed = naga::front::wgsl::parse_str(&src);
            let validated = parsed.as_ref().ok().map(|m| {
                naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::default())
                    .validate(m)
                    .is_ok()
            });
            let ok = validated == Some(true);
            let exempt = NEEDS_THE_ENTRY.iter().any(|(n, _)| format!("common::{n}") == *name);
            if exempt {
                assert!(!ok, "{name} now stands alone: take it off NEEDS_THE_ENTRY");
            } else if let Err(e) = &parsed {
                panic!("{name} alone: {}", e.emit_to_string(&src));
            } else {
                assert!(ok, "{name} alone does not validate");
            }
        }
    }

    /// The prelude's float literals read back as the Rust constants' f32
    /// values, and no WGSL library defines one of them again.
    #[test]
    fn float_constants_reach_wgsl_unchanged() {
        let prelude = prelude();
        for &(name, value) in FLOAT_CONSTANTS {
            let line = prelude
                .lines()
                .find(|l| l.starts_with(&format!("const {name}: f32 = ")))
                .unwrap_or_else(|| panic!("{name} not in the prelude"));
            let literal = line.rsplit(" = ").next().unwrap().trim_end_matches(';').trim_end_matches('f');
            assert_eq!(literal.parse::<f32>().unwrap(), value as f32, "{line}");
            for (lib, src) in LIBRARIES.iter().chain(ENTRIES) {
                assert!(!src.contains(&format!("const {name}")), "{lib} defines {name} again");
            }
        }
    }

    #[test]
    fn every_library_is_imported_somewhere() {
        let all: String = ENTRIES.iter().map(|(_, s)| *s).collect::<Vec<_>>().join("\n")
            + &LIBRARIES.iter().map(|(_, s)| *s).collect::<Vec<_>>().join("\n");
        for (name, _) in LIBRARIES {
            assert!(all.contains(&format!("#import {name}")), "{name} is never imported");
        }
    }

    /// Checks a WGSL struct against its Rust twin: same member names in the
    /// same order, same offsets, same size.
    pub(crate) fn assert_layout(label: &str, wgsl_name: &str, rust: &[(&str, usize)], rust_size: usize) {
        let module = parse(label);
        let mut layouter = naga::proc::Layouter::default();
        layouter.update(module.to_ctx()).unwrap();
        let (handle, ty) = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some(wgsl_name))
            .unwrap_or_else(|| panic!("{wgsl_name} not in {label}"));
        let naga::TypeInner::Struct { members, span } = &ty.inner else {
            panic!("{wgsl_name} is not a struct");
        };
        let wgsl: Vec<(String, usize)> =
            members.iter().map(|m| (m.name.clone().unwrap_or_default(), m.offset as usize)).collect();
        let rust: Vec<(String, usize)> = rust.iter().map(|(n, o)| (n.to_string(), *o)).collect();
        assert_eq!(wgsl, rust, "{wgsl_name} members differ from the Rust struct");
        assert_eq!(*span as usize, rust_size, "{wgsl_name} size");
        assert_eq!(layouter[handle].size as usize, rust_size);
    }
}

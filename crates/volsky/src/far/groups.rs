//! The far level's group-1 structs, one per entry file, fields in `@binding` order
//! and named as the shader's globals (a test checks each with naga).

use crate::gpu::pass::pass_group;

pass_group!(
    /// Group 1 of debug_pixels.wgsl.
    DebugPixelsGroup for "debug_pixels" {
        0 far: buffer,
        1 hdr: view,
        2 inscatter: view,
        3 transmittance: view,
        4 ldr: view,
        5 exposure_result: buffer,
    }
);

pass_group!(
    /// Group 1 of debug_samples.wgsl.
    DebugSamplesGroup for "debug_samples" {
        0 far: buffer,
        1 epipolar_coordinates: view,
        2 interpolation_source: view,
        3 ldr: view,
        4 inscatter_marks: view,
    }
);

pass_group!(
    /// Group 1 of epipolar_coords.wgsl.
    EpipolarCoordsGroup for "epipolar_coords" {
        0 far: buffer,
        1 scene_distance: view,
        2 epipolar_coordinates: view,
        6 slice_records: buffer,
    }
);

pass_group!(
    /// Group 1 of fallback.wgsl.
    FallbackGroup for "fallback" {
        0 far: buffer,
        1 scene_distance: view,
        2 fallback_list: buffer,
        3 inscatter: view,
        4 transmittance: view,
        5 counters: buffer,
        6 shadow_lines: buffer,
        7 minmax_tree: view,
        8 slice_records: buffer,
    }
);

pass_group!(
    /// Group 1 of fallback_args.wgsl.
    FallbackArgsGroup for "fallback_args" {
        0 counters: buffer,
        1 fallback_args: buffer,
    }
);

pass_group!(
    /// Group 1 of interpolate.wgsl.
    InterpolateGroup for "interpolate" {
        0 far: buffer,
        1 interpolation_source: view,
        2 marched_inscatter: view,
        3 marched_transmittance: view,
        4 epipolar_inscatter: view,
        5 epipolar_transmittance: view,
        6 epipolar_coordinates: view,
        7 inscatter_marks: view,
        8 shadow_lines: buffer,
        9 minmax_tree: view,
        10 counters: buffer,
    }
);

pass_group!(
    /// Group 1 of march.wgsl.
    MarchGroup for "march" {
        0 far: buffer,
        1 epipolar_coordinates: view,
        2 march_list: buffer,
        3 shadow_lines: buffer,
        4 minmax_tree: view,
        5 marched_inscatter: view,
        6 marched_transmittance: view,
        7 counters: buffer,
        8 sky_view_lut: view,
    }
);

pass_group!(
    /// Group 1 of march_args.wgsl.
    MarchArgsGroup for "march_args" {
        0 counters: buffer,
        1 march_args: buffer,
    }
);

pass_group!(
    /// Group 1 of minmax_tree.wgsl.
    MinmaxTreeGroup for "minmax_tree" {
        0 far: buffer,
        1 shadow_lines: buffer,
        2 minmax_tree: view,
        3 counters: buffer,
        4 slice_records: buffer,
    }
);

pass_group!(
    /// Group 1 of refine.wgsl.
    RefineGroup for "refine" {
        0 far: buffer,
        1 epipolar_coordinates: view,
        2 interpolation_source: view,
        3 march_list: buffer,
        4 counters: buffer,
    }
);

pass_group!(
    /// Group 1 of refine_inscatter.wgsl.
    RefineInscatterGroup for "refine_inscatter" {
        0 far: buffer,
        1 interpolation_source: view,
        2 marched_inscatter: view,
        3 inscatter_marks: view,
        4 march_list: buffer,
        5 counters: buffer,
    }
);

pass_group!(
    /// Group 1 of sky_view_lut.wgsl.
    SkyViewLutGroup for "sky_view_lut" {
        0 far: buffer,
        1 sky_view_lut: view,
    }
);

pass_group!(
    /// Group 1 of slice_ends.wgsl.
    SliceEndsGroup for "slice_ends" {
        0 far: buffer,
        1 slice_records: buffer,
    }
);

pass_group!(
    /// Group 1 of tree_check.wgsl.
    TreeCheckGroup for "tree_check" {
        0 far: buffer,
        1 epipolar_coordinates: view,
        2 march_list: buffer,
        3 shadow_lines: buffer,
        4 minmax_tree: view,
        5 counters: buffer,
        6 check: buffer,
    }
);

pass_group!(
    /// Group 1 of unwarp.wgsl.
    UnwarpGroup for "unwarp" {
        0 far: buffer,
        1 scene_distance: view,
        2 epipolar_coordinates: view,
        3 epipolar_inscatter: view,
        4 epipolar_transmittance: view,
        5 inscatter: view,
        6 transmittance: view,
        7 counters: buffer,
        8 fallback_list: buffer,
        10 slice_records: buffer,
        11 sky_view_lut: view,
    }
);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gpu::pass::check_group;

    #[test]
    fn groups_name_their_shaders_globals() {
        check_group::<DebugPixelsGroup>();
        check_group::<DebugSamplesGroup>();
        check_group::<EpipolarCoordsGroup>();
        check_group::<FallbackGroup>();
        check_group::<FallbackArgsGroup>();
        check_group::<InterpolateGroup>();
        check_group::<MarchGroup>();
        check_group::<MarchArgsGroup>();
        check_group::<MinmaxTreeGroup>();
        check_group::<RefineGroup>();
        check_group::<RefineInscatterGroup>();
        check_group::<SkyViewLutGroup>();
        check_group::<SliceEndsGroup>();
        check_group::<TreeCheckGroup>();
        check_group::<UnwarpGroup>();
    }
}

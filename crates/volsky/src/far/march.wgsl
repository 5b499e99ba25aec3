// Compute pass (indirect, once per batch of the march list): ray-marches the
// samples that refinement (or refinement on in-scattering) marked,
// with growing steps and min-max tree visibility. The inscatter alpha keeps
// the mean deciding tree level (mean_decision_level) for --debug tree.
// In the engelhardt2010 baseline's pipeline (FAR_PER_STEP) each sample
// marches brute force's ray instead: frame.steps equal steps, each with its
// own PCF test of the shadow map, and no tree (behind a near level,
// integrate_far_fog's march with that test). Rust: far::Far.

#import common::types
#import common::bindings
#import common::ray
#import common::minmax
#import common::tree_walk
#import common::far_march
#import common::marked_sample
#import common::sky_view
#import common::brute_shadow
#import common::single_scattering
#import common::table_count

@group(1) @binding(0) var<uniform> far: FarParams;
@group(1) @binding(1) var epipolar_coordinates: texture_2d<f32>;
@group(1) @binding(2) var<storage, read> march_list: array<u32>;
@group(1) @binding(3) var<storage, read> shadow_lines: array<ShadowLine>;
@group(1) @binding(4) var minmax_tree: texture_2d<f32>;
@group(1) @binding(5) var marched_inscatter: texture_storage_2d<rgba32float, write>;
@group(1) @binding(6) var marched_transmittance: texture_storage_2d<rgba32float, write>;
@group(1) @binding(7) var<storage, read_write> counters: array<atomic<u32>, FAR_COUNTERS>;
@group(1) @binding(8) var sky_view_lut: texture_2d<f32>;

// The entry: this invocation's work, then the workgroup's table reads
// (common::table_count), in uniform control flow.
@compute @workgroup_size(MARCH_WORKGROUP_SIZE, 1, 1)
fn main(
    @builtin(global_invocation_id) id: vec3<u32>,
    @builtin(local_invocation_index) local_index: u32,
) {
    march_sample(id);
    add_table_reads(local_index);
}

fn march_sample(id: vec3<u32>) {
    // This batch of the march list (march_args.wgsl).
    let index = atomicLoad(&counters[COUNTER_MARCH_BASE]) + id.x;
    if index >= atomicLoad(&counters[COUNTER_RAY_MARCHED]) {
        return;
    }
    let m = marked_sample(far, epipolar_coordinates, march_list[index]);
    var counts = tree_counters();
    if FAR_PER_STEP && !FAR_BEHIND_NEAR {
        let s = integrate_single_scattering(atmosphere, optical_depth_lut, multiple_scattering_lut,
            frame.planet_center, frame.sun_direction, vec3<f32>(0.0), m.dir, m.t_start, m.t_end, frame.steps);
        textureStore(marched_inscatter, vec2<u32>(m.k, m.slice), vec4<f32>(s.inscatter, -1.0));
        counts.shadow_map_fetches = fetches;
    } else if !FAR_PER_STEP && sky_view_serves(far.sky_view, m.dir) {
        // No shadow can reach the ray: the table's sky (tree level -1: none).
        let f = sky_view_frame(far);
        textureStore(marched_inscatter, vec2<u32>(m.k, m.slice),
            vec4<f32>(get_sky_view_inscatter(sky_view_lut, f, m.dir), -1.0));
        atomicAdd(&counters[COUNTER_SKY_VIEW_SAMPLES], 1u);
    } else {
        let s = integrate_far(m.dir, m.t_start, m.t_end, slice_tree(far, shadow_lines[m.slice], m.slice), minmax_tree,
            far_march_steps(far), far.fog, &counts);
        textureStore(marched_inscatter, vec2<u32>(m.k, m.slice), vec4<f32>(s.inscatter, mean_decision_level(counts, far.tree_levels)));
    }
    // The table's transmittance (behind a near level with the fog's and the
    // blend zone's, as the unwarp takes the pixels'), not the march's: interpolation carries L / (1 - T) between
    // rays, and the pixels' own T comes from the table.
    let t = far_transmittance(far.fog, m.dir, m.t_start, m.t_end);
    textureStore(marched_transmittance, vec2<u32>(m.k, m.slice), vec4<f32>(t, 1.0));
    atomicAdd(&counters[COUNTER_TREE_NODES_VISITED], counts.nodes_visited);
    atomicAdd(&counters[COUNTER_SHADOW_MAP_FETCHES], counts.shadow_map_fetches);
}

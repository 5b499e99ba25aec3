// Compute pass, per frame (method volsky): the sky-view table
// (common::sky_view) from the camera. Each texel integrates its ray as brute
// force integrates a sky pixel (integrate_single_scattering: single
// scattering plus the multiple-scattering term, SKY_VIEW_STEPS equal steps over
// the ray's stretch in the atmosphere from far.start_distance), without
// terrain shadows. Rust: far::Far; twin: far::sky_view::sky_view_texel.

#import common::types
#import common::bindings
#import common::ray
#import common::single_scattering
#import common::sky_view
#import common::table_count

@group(1) @binding(0) var<uniform> far: FarParams;
@group(1) @binding(1) var sky_view_lut: texture_storage_2d<rgba32float, write>;

// The table holds the sky without terrain: every point sees the sun.
fn light_visibility(p: vec3<f32>) -> f32 {
    return 1.0;
}

// The entry: this invocation's work, then the workgroup's table reads
// (common::table_count), in uniform control flow.
@compute @workgroup_size(WORKGROUP_SIZE_X, WORKGROUP_SIZE_Y, 1)
fn main(
    @builtin(global_invocation_id) id: vec3<u32>,
    @builtin(local_invocation_index) local_index: u32,
) {
    sky_view_texel(id);
    add_table_reads(local_index);
}

fn sky_view_texel(id: vec3<u32>) {
    let size = sky_view_lut_size();
    if id.x >= size.x || id.y >= size.y {
        return;
    }
    let f = sky_view_frame(far);
    let dir = get_direction_from_sky_view_uv(f, (vec2<f32>(id.xy) + 0.5) / vec2<f32>(size));
    let extent = far_ray_extent(atmosphere, frame.planet_center, dir, far.start_distance, -1.0);
    let sky = integrate_single_scattering(atmosphere, optical_depth_lut, multiple_scattering_lut,
        frame.planet_center, frame.sun_direction, vec3<f32>(0.0), dir, extent.x, extent.y, SKY_VIEW_STEPS);
    textureStore(sky_view_lut, id.xy, vec4<f32>(sky.inscatter, 1.0));
}

// Compute pass for `volsky probe sky` and tests: scattered sky radiance along
// given rays (single scattering, plus multiple scattering where the
// atmosphere has it on), without terrain, shadows or the sun disk. Rust:
// probe::probe_sky. Each ray is (altitude m, view zenith rad, view azimuth
// from the sun rad, sun zenith rad); each output is radiance (rgb) and steps.

#import common::bindings
#import common::ray
#import common::single_scattering

@group(1) @binding(0) var<storage, read> rays: array<vec4<f32>>;
@group(1) @binding(1) var<storage, read_write> radiance: array<vec4<f32>>;

fn light_visibility(p: vec3<f32>) -> f32 {
    return 1.0;
}

@compute @workgroup_size(PROBE_WORKGROUP_SIZE, 1, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= arrayLength(&rays) {
        return;
    }
    let ray = rays[i];
    let planet_center = vec3<f32>(0.0, 0.0, -(atmosphere.bottom_radius + ray.x));
    let dir = vec3<f32>(sin(ray.y) * sin(ray.z), sin(ray.y) * cos(ray.z), cos(ray.y));
    let sun = vec3<f32>(0.0, sin(ray.w), cos(ray.w));
    let seg = get_ray_segment(atmosphere, planet_center, vec3<f32>(0.0), dir);
    let s = integrate_single_scattering(atmosphere, optical_depth_lut, multiple_scattering_lut, planet_center, sun,
        vec3<f32>(0.0), dir, seg.t_start, seg.t_end, frame.steps);
    radiance[i] = vec4<f32>(s.inscatter, f32(frame.steps));
}

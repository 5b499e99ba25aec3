// Render pass: the scene seen by the camera. Writes the surface radiance
// (scene_color) and the distance from the camera to the surface in metres
// (scene_distance, 0 where the ray escapes to the sky). Two draws: the
// terrain mesh, then the planet's sphere under every pixel the terrain left
// empty. Rust: scene::ScenePass.

#import common::bindings
#import common::ray
#import common::shadow
#import common::surface
#import common::terrain

struct TerrainVarying {
    @builtin(position) clip: vec4<f32>,
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
}

struct SceneTargets {
    @location(0) color: vec4<f32>,
    @location(1) distance: f32,
}

@vertex
fn vs_terrain(@builtin(vertex_index) vertex_index: u32) -> TerrainVarying {
    let i = terrain_grid_index(vertex_index);
    let p = terrain_position(i);
    var out: TerrainVarying;
    out.clip = frame.clip_from_camera * vec4<f32>(p, 1.0);
    out.position = p;
    out.normal = terrain_normal(i);
    return out;
}

fn surface_targets(p: vec3<f32>, n: vec3<f32>) -> SceneTargets {
    let visibility = shadow_map_visibility(shadow_map, frame, p + n * frame.shadow_normal_offset);
    var out: SceneTargets;
    out.color = vec4<f32>(shade_surface(atmosphere, optical_depth_lut, sky_irradiance_lut, frame.planet_center,
        frame.sun_direction, p, n, visibility), 1.0);
    out.distance = length(p);
    return out;
}

@fragment
fn fs_terrain(in: TerrainVarying) -> SceneTargets {
    return surface_targets(in.position, normalize(in.normal));
}

// A full-screen triangle at the far plane (reverse Z: depth 0).
@vertex
fn vs_ground(@builtin(vertex_index) vertex_index: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((vertex_index << 1u) & 2u), f32(vertex_index & 2u));
    return vec4<f32>(uv * 2.0 - 1.0, 0.0, 1.0);
}

@fragment
fn fs_ground(@builtin(position) frag: vec4<f32>) -> SceneTargets {
    let dir = camera_ray_direction(frame, frag.xy);
    let seg = get_ray_segment(atmosphere, frame.planet_center, vec3<f32>(0.0), dir);
    if !seg.hits_ground {
        discard;
    }
    let p = dir * seg.t_end;
    return surface_targets(p, normalize(p - frame.planet_center));
}

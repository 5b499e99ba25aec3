// Compute pass: out = scene * T + L, the sun disk behind sky pixels, with
// the near level in front where the frame has one: L = L_near + T_near
// L_far and T = T_near T_far, the near level read at min(depth, split)
// (common::froxel::near_lookup, with the height fog's optical depth along
// the pixel's own ray: common::froxel::pixel_height_fog_depth), its
// lights' halos (near_halos) added to L_near, and the lamps themselves
// (lamp_radiance). Writes
// linear radiance (hdr) and, per workgroup, the sum of ln luminance over its
// pixels for the exposure pass. Rust: composite::Composite.

#import common::atmosphere
#import common::bindings
#import common::ray
#import common::tonemap
#import common::froxel
#import common::media

@group(1) @binding(0) var scene_color: texture_2d<f32>;
@group(1) @binding(1) var scene_distance: texture_2d<f32>;
@group(1) @binding(2) var inscatter: texture_2d<f32>;
@group(1) @binding(3) var transmittance: texture_2d<f32>;
@group(1) @binding(4) var hdr: texture_storage_2d<rgba32float, write>;
@group(1) @binding(5) var<storage, read_write> log_luminance_sums: array<f32>;
@group(1) @binding(6) var<uniform> near: NearParams;
@group(1) @binding(7) var near_inscatter: texture_3d<f32>;
@group(1) @binding(8) var near_transmittance: texture_3d<f32>;
@group(1) @binding(9) var near_halos: texture_2d<f32>;
@group(1) @binding(10) var<storage, read> lamp_counts: array<u32>;
@group(1) @binding(11) var<storage, read> lamp_lists: array<u32>;

// true in the pipeline of frames with a near level (composite::Composite):
// frames without one run a shader without its lookup.
override NEAR_LEVEL: bool = false;

// The lamps seen directly: each local light is a point, whose irradiance
// at the camera, I spot T / d^2, is spread over the four pixels around its
// image by a tent filter (weights that sum to 1), as radiance: irradiance
// over the pixel's solid angle. T is the air's transmittance from the
// table times the fog's (fog_optical_depth) between the camera and the
// light, spot the cone towards the camera; the range's window is left
// out (it bounds what the light reaches in the medium, not where it is
// seen from). Terrain nearer than the light less LAMP_DEPTH_MARGIN_M hides
// it. A pixel walks the lights of its tile's lamp list (lamp_lists.wgsl).
// Brute force and volsky draw the lamps alike. W m^-2 sr^-1 nm^-1
fn lamp_radiance(pixel: vec2<u32>, distance: f32) -> vec3<f32> {
    var l = vec3<f32>(0.0);
    if media.light_count == 0u {
        return l;
    }
    let centre = vec2<f32>(pixel) + 0.5;
    let tiles = lamp_tiles(frame);
    let tile = pixel / LAMP_TILE_PIXELS;
    let index = tile.y * tiles.x + tile.x;
    let capacity = arrayLength(&lamp_lists) / (tiles.x * tiles.y);
    let count = lamp_counts[index];
    if count == 0u {
        return l;
    }
    let a = camera_ray_direction(frame, vec2<f32>(pixel));
    let solid_angle = length(cross(camera_ray_direction(frame, vec2<f32>(pixel) + vec2<f32>(1.0, 0.0)) - a,
        camera_ray_direction(frame, vec2<f32>(pixel) + vec2<f32>(0.0, 1.0)) - a));
    let r = length(frame.planet_center);
    for (var k = 0u; k < count; k += 1u) {
        let light = lights[lamp_lists[index * capacity + k]];
        let q = camera_pixel(frame, light.position);
        let w = max(vec2<f32>(1.0) - abs(q.xy - centre), vec2<f32>(0.0));
        let d = length(light.position);
        if w.x * w.y <= 0.0 || (distance > 0.0 && d > distance + LAMP_DEPTH_MARGIN_M) {
            continue;
        }
        let dir = light.position / d;
        let spot = spot_cone(light, -dir);
        let mu = dot(dir, -frame.planet_center / r);
        let air = get_transmittance_along_ray(atmosphere, optical_depth_lut, r, mu, d,
            ray_intersects_ground(atmosphere, r, mu));
        let fog = exp(-fog_optical_depth(frame.planet_center, vec3<f32>(0.0), dir, d, media.shadow_steps));
        let irradiance = light.radiant_intensity * air * (spot * fog / max(d * d, LIGHT_MIN_DISTANCE_M * LIGHT_MIN_DISTANCE_M));
        l += irradiance * (w.x * w.y / solid_angle);
    }
    return l;
}

const WORKGROUP_PIXELS: u32 = WORKGROUP_SIZE_X * WORKGROUP_SIZE_Y;
var<workgroup> partial_sums: array<f32, WORKGROUP_PIXELS>;

@compute @workgroup_size(WORKGROUP_SIZE_X, WORKGROUP_SIZE_Y, 1)
fn main(
    @builtin(global_invocation_id) id: vec3<u32>,
    @builtin(local_invocation_index) local: u32,
    @builtin(workgroup_id) group: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
) {
    let size = vec2<u32>(frame.viewport_size);
    var log_luminance = 0.0;
    if id.x < size.x && id.y < size.y {
        var scene = textureLoad(scene_color, id.xy, 0).rgb;
        let distance = textureLoad(scene_distance, id.xy, 0).x;
        if distance <= 0.0 {
            let dir = camera_ray_direction(frame, vec2<f32>(id.xy) + 0.5);
            scene = sun_disk_radiance(atmosphere, dot(dir, frame.sun_direction));
        }
        var l = textureLoad(inscatter, id.xy, 0).rgb;
        var t = textureLoad(transmittance, id.xy, 0).rgb;
        if NEAR_LEVEL {
            let d = select(near.split, distance, distance > 0.0);
            let dir = camera_ray_direction(frame, vec2<f32>(id.xy) + 0.5);
            let n = near_lookup(near, frame, near_inscatter, near_transmittance, id.xy, d,
                pixel_height_fog_depth(near, frame, dir, d));
            l = n.inscatter + textureLoad(near_halos, id.xy, 0).rgb + n.transmittance * l;
            t = n.transmittance * t;
        }
        let radiance = scene * t + l + lamp_radiance(id.xy, distance);
        textureStore(hdr, id.xy, vec4<f32>(radiance, 1.0));
        log_luminance = log(max(photometric_luminance(radiance), LUMINANCE_FLOOR));
    }
    // Tree reduction over the workgroup (pixels outside the image add 0).
    partial_sums[local] = log_luminance;
    workgroupBarrier();
    for (var stride = WORKGROUP_PIXELS / 2u; stride > 0u; stride = stride / 2u) {
        if local < stride {
            partial_sums[local] += partial_sums[local + stride];
        }
        workgroupBarrier();
    }
    if local == 0u {
        log_luminance_sums[group.y * groups.x + group.x] = partial_sums[0];
    }
}

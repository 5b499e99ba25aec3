// The near level's froxel grid: froxels are camera-aligned, x and y
// across the screen and depth along each ray, in slices that grow
// exponentially to the split; light clusters are blocks of froxels.
// Twin: near::froxel.

#import common::types
#import common::ray
#import common::scattering
#import common::media

// Distance along the ray of depth coordinate u in [0, 1]:
// d0 ((1 + split / d0)^u - 1). m
fn froxel_depth(near: NearParams, u: f32) -> f32 {
    return near.depth_scale * (pow(1.0 + near.split / near.depth_scale, u) - 1.0);
}

// Inverse of froxel_depth.
fn froxel_depth_coordinate(near: NearParams, d: f32) -> f32 {
    return log(1.0 + d / near.depth_scale) / log(1.0 + near.split / near.depth_scale);
}

// Pixel position of froxel-grid position xy (froxel units across the screen).
fn froxel_pixel(near: NearParams, frame: FrameParams, xy: vec2<f32>) -> vec2<f32> {
    return xy / vec2<f32>(near.froxels.xy) * frame.viewport_size;
}

struct Aabb {
    lo: vec3<f32>,
    hi: vec3<f32>,
}

// A box around light cluster c (camera-relative, m): its froxels' screen
// rectangle and depth range [d_a, d_b] span a piece of the pyramid of the
// rectangle's four corner rays, which lies between the planes across the
// rectangle's centre ray at view depths d_a cos_min and d_b (cos_min: the
// smallest cosine between a corner ray and the centre ray); the box holds
// the pyramid's eight corners between those planes, and so the piece.
fn get_cluster_bounds(near: NearParams, frame: FrameParams, c: vec3<u32>) -> Aabb {
    let f0 = c * near.cluster_froxels;
    let f1 = min(f0 + near.cluster_froxels, near.froxels);
    let d_a = froxel_depth(near, f32(f0.z) / f32(near.froxels.z));
    let d_b = froxel_depth(near, f32(f1.z) / f32(near.froxels.z));
    let center = camera_ray_direction(frame, froxel_pixel(near, frame, 0.5 * vec2<f32>(f0.xy + f1.xy)));
    var corners: array<vec3<f32>, 4>;
    var cos_min = 1.0;
    for (var k = 0u; k < 4u; k += 1u) {
        let xy = vec2<f32>(f32(select(f0.x, f1.x, (k & 1u) != 0u)), f32(select(f0.y, f1.y, (k & 2u) != 0u)));
        corners[k] = camera_ray_direction(frame, froxel_pixel(near, frame, xy));
        cos_min = min(cos_min, dot(corners[k], center));
    }
    var box = Aabb(vec3<f32>(3.0e38), vec3<f32>(-3.0e38));
    for (var k = 0u; k < 4u; k += 1u) {
        let along = dot(corners[k], center);
        for (var e = 0u; e < 2u; e += 1u) {
            let z = select(d_a * cos_min, d_b, e == 1u);
            let v = corners[k] * (z / along);
            box.lo = min(box.lo, v);
            box.hi = max(box.hi, v);
        }
    }
    return box;
}

// True when the sphere (centre, radius) reaches the box.
fn sphere_touches_box(center: vec3<f32>, radius: f32, box: Aabb) -> bool {
    let d = clamp(center, box.lo, box.hi) - center;
    return dot(d, d) <= radius * radius;
}

// The radius around a local light at camera-relative c inside which its
// inverse square's peak is the pixels' to integrate (near_halos;
// common::media_scattering::light_falloff_halo) and beyond which the
// froxels hold it: halo_froxels froxels' widths there (the froxels
// average each light along their depth slices, froxel_lighting, so only
// their width across the screen limits them), at least
// HALO_MIN_RADIUS_M; 0 without halos (halo_froxels 0: the froxels hold
// it all). Twin: near::froxel::light_halo_radius. m
fn light_halo_radius(near: NearParams, c: vec3<f32>) -> f32 {
    if near.halo_froxels <= 0.0 {
        return 0.0;
    }
    return max(near.halo_froxels * length(c) * near.froxel_angle, HALO_MIN_RADIUS_M);
}

// True when the sphere (centre, radius) reaches the column of froxels
// under screen tile t (cluster_froxels.xy froxels a side), extended past
// the split without end (the halos of lights beyond the split: near_halos):
// inside or across each of the four planes through the camera and the
// tile's edges, and not behind the camera along its centre ray
// (conservative at the column's edges and corners).
fn sphere_touches_column(near: NearParams, frame: FrameParams, t: vec2<u32>, center: vec3<f32>, radius: f32) -> bool {
    let f0 = t * near.cluster_froxels.xy;
    let f1 = min(f0 + near.cluster_froxels.xy, near.froxels.xy);
    let mid = camera_ray_direction(frame, froxel_pixel(near, frame, 0.5 * vec2<f32>(f0 + f1)));
    let along = dot(center, mid);
    if along < -radius {
        return false;
    }
    let c00 = camera_ray_direction(frame, froxel_pixel(near, frame, vec2<f32>(f0)));
    let c10 = camera_ray_direction(frame, froxel_pixel(near, frame, vec2<f32>(f32(f1.x), f32(f0.y))));
    let c11 = camera_ray_direction(frame, froxel_pixel(near, frame, vec2<f32>(f1)));
    let c01 = camera_ray_direction(frame, froxel_pixel(near, frame, vec2<f32>(f32(f0.x), f32(f1.y))));
    let corners = array<vec3<f32>, 4>(c00, c10, c11, c01);
    for (var k = 0u; k < 4u; k += 1u) {
        var n = normalize(cross(corners[k], corners[(k + 1u) % 4u]));
        // Orient each plane's normal towards the column's centre ray.
        n = select(n, -n, dot(n, mid) < 0.0);
        if dot(n, center) < -radius {
            return false;
        }
    }
    return true;
}

// A hash of a pixel in [0, 1) (the lookup's dither).
fn pixel_hash(pixel: vec2<u32>) -> f32 {
    var h = pixel.x * 1973u + pixel.y * 9277u + 26699u;
    h = (h ^ (h >> 15u)) * 0x2c1b3c6du;
    h = (h ^ (h >> 12u)) * 0x297a2d39u;
    h = h ^ (h >> 15u);
    return f32(h >> 8u) / 16777216.0;
}

// Where a pixel reads the froxel volumes across the screen: the four
// froxel columns around it and its bilinear weights between them. Column
// centres sit at half-froxel positions.
struct FroxelFootprint {
    x0: u32,
    x1: u32,
    y0: u32,
    y1: u32,
    w: vec2<f32>,
}

fn froxel_footprint(near: NearParams, frame: FrameParams, pixel: vec2<u32>) -> FroxelFootprint {
    let n = near.froxels;
    let xy = clamp((vec2<f32>(pixel) + 0.5) / frame.viewport_size * vec2<f32>(n.xy) - 0.5, vec2<f32>(0.0),
        vec2<f32>(n.xy - 1u));
    let x0 = u32(floor(xy.x));
    let y0 = u32(floor(xy.y));
    return FroxelFootprint(x0, min(x0 + 1u, n.x - 1u), y0, min(y0 + 1u, n.y - 1u), xy - floor(xy));
}

// A volume's depth texel z at a footprint, bilinear across the screen.
fn froxel_bilinear(volume: texture_3d<f32>, f: FroxelFootprint, z: u32) -> vec3<f32> {
    let v00 = textureLoad(volume, vec3<u32>(f.x0, f.y0, z), 0).rgb;
    let v10 = textureLoad(volume, vec3<u32>(f.x1, f.y0, z), 0).rgb;
    let v01 = textureLoad(volume, vec3<u32>(f.x0, f.y1, z), 0).rgb;
    let v11 = textureLoad(volume, vec3<u32>(f.x1, f.y1, z), 0).rgb;
    return mix(mix(v00, v10, f.w.x), mix(v01, v11, f.w.x), f.w.y);
}

// The height fog's optical depth along the pixel's ray (unit dir) from
// the camera to distance d (at most the split), weighted in the split's
// blend zone by the near level's share as froxel_integrate weights its
// slices: NEAR_HEIGHT_FOG_CHORDS chords before the blend zone and as many
// in it, each between exact altitudes (get_fog_altitude) in closed form
// (height_fog_optical_depth, exact for an altitude linear along the
// chord), each in the blend zone at its middle's share. m^-1 m
fn pixel_height_fog_depth(near: NearParams, frame: FrameParams, dir: vec3<f32>, d: f32) -> f32 {
    let hf = media.height_fog;
    if hf.density <= 0.0 {
        return 0.0;
    }
    let end = min(d, near.split);
    let n = NEAR_HEIGHT_FOG_CHORDS;
    var depth = 0.0;
    for (var k = 0u; k < 2u * n; k += 1u) {
        let in_blend = k >= n;
        let lo = select(0.0, near.blend_start, in_blend);
        let hi = select(near.blend_start, near.split, in_blend);
        let j = f32(k % n);
        let a = min(lo + (hi - lo) * j / f32(n), end);
        let b = min(lo + (hi - lo) * (j + 1.0) / f32(n), end);
        if b <= a {
            continue;
        }
        let ha = get_fog_altitude(hf, frame.planet_center, dir * a);
        let hb = get_fog_altitude(hf, frame.planet_center, dir * b);
        let share = 1.0 - split_blend(near.blend_start, near.split, 0.5 * (a + b));
        depth += share * height_fog_optical_depth(hf, ha, (hb - ha) / (b - a), b - a);
    }
    return depth;
}

// A transmittance volume's depth texel z at a footprint, bilinear across
// the screen: T (t) and T without the height fog (rest: T e^tau, tau the
// height fog's optical depth in the texel's alpha, froxel_integrate).
struct FroxelTransmittance {
    t: vec3<f32>,
    rest: vec3<f32>,
}

fn froxel_bilinear_transmittance(volume: texture_3d<f32>, f: FroxelFootprint, z: u32) -> FroxelTransmittance {
    let v00 = textureLoad(volume, vec3<u32>(f.x0, f.y0, z), 0);
    let v10 = textureLoad(volume, vec3<u32>(f.x1, f.y0, z), 0);
    let v01 = textureLoad(volume, vec3<u32>(f.x0, f.y1, z), 0);
    let v11 = textureLoad(volume, vec3<u32>(f.x1, f.y1, z), 0);
    let t = mix(mix(v00.rgb, v10.rgb, f.w.x), mix(v01.rgb, v11.rgb, f.w.x), f.w.y);
    let r00 = without_height_fog(v00);
    let r10 = without_height_fog(v10);
    let r01 = without_height_fog(v01);
    let r11 = without_height_fog(v11);
    return FroxelTransmittance(t, mix(mix(r00, r10, f.w.x), mix(r01, r11, f.w.x), f.w.y));
}

// T e^tau of a transmittance texel (T rgb, tau a): at most 1, as the
// height fog is part of T's medium; tau is capped where T has underflowed.
fn without_height_fog(v: vec4<f32>) -> vec3<f32> {
    return min(v.rgb * exp(min(v.a, NEAR_HEIGHT_FOG_DEPTH_MAX)), vec3<f32>(1.0));
}

// The near level at a pixel: L and T from the camera to distance d
// (at most the split) read from the integrated volumes trilinearly by
// hand (no filtering sampler needed): bilinear across the screen
// (froxel_footprint); depth texel k holds the result at the far boundary
// of slice k, so depth coordinate u (in slices) falls between texels
// u - 1 and u, and below 1 between the camera's (L 0, T 1) and texel 0.
// The depth coordinate is dithered by the pixel's hash,
// NEAR_LOOKUP_DITHER slices wide, against banding.
//
// The height fog's optical depth is the pixel's own, height_fog_depth
// along its ray (pixel_height_fog_depth), in place of the froxels':
// T = T_rest e^-height_fog_depth, T_rest the froxels' transmittance
// without their height fog. A thin fog layer seen edge-on changes within
// one froxel's width (at 1080p a froxel is 12 pixels, about 0.3 degrees
// at a 50-degree field of view), which the froxels' centre rays cannot
// resolve. The change of transmittance is lit with a source: L + S
// (T_froxels - T), S the source (L over opacity) of the slice that the
// ray ends in, leaning on the whole ray's mean source L / (1 - T_froxels)
// by NEAR_SOURCE_MEAN_WEIGHT where that slice is nearly clear; the
// opacity under S is at least NEAR_OPACITY_FLOOR.
fn near_lookup(
    near: NearParams,
    frame: FrameParams,
    inscatter: texture_3d<f32>,
    transmittance: texture_3d<f32>,
    pixel: vec2<u32>,
    d: f32,
    height_fog_depth: f32,
) -> Scattering {
    let n = near.froxels;
    let f = froxel_footprint(near, frame, pixel);
    let u = froxel_depth_coordinate(near, min(d, near.split)) * f32(n.z)
        + (pixel_hash(pixel) - 0.5) * NEAR_LOOKUP_DITHER;
    let z = clamp(u - 1.0, -1.0, f32(n.z - 1u));
    let z0 = floor(z);
    let wz = z - z0;
    // The two depth texels' L and T (k = 0 the nearer: the camera's L 0,
    // T 1 below texel 0).
    var texel_l = array<vec3<f32>, 2>(vec3<f32>(0.0), vec3<f32>(0.0));
    var texel_t = array<vec3<f32>, 2>(vec3<f32>(1.0), vec3<f32>(1.0));
    var rest = vec3<f32>(0.0);
    for (var k = 0u; k < 2u; k += 1u) {
        let zi = i32(z0) + i32(k);
        var texel = FroxelTransmittance(vec3<f32>(1.0), vec3<f32>(1.0));
        if zi >= 0 {
            let zz = min(u32(zi), n.z - 1u);
            texel_l[k] = froxel_bilinear(inscatter, f, zz);
            texel = froxel_bilinear_transmittance(transmittance, f, zz);
        }
        texel_t[k] = texel.t;
        rest += select(1.0 - wz, wz, k == 1u) * texel.rest;
    }
    let l = mix(texel_l[0], texel_l[1], wz);
    let t = mix(texel_t[0], texel_t[1], wz);
    let t_pixel = rest * exp(-height_fog_depth);
    // The source of the slice that the pixel's ray ends in (its L over its
    // opacity), leaning on the whole ray's mean source (L / (1 - T)) where
    // that slice holds little of the ray's opacity.
    let source = (texel_l[1] - texel_l[0] + NEAR_SOURCE_MEAN_WEIGHT * l)
        / max(texel_t[0] - texel_t[1] + NEAR_SOURCE_MEAN_WEIGHT * (1.0 - t), vec3<f32>(NEAR_OPACITY_FLOOR));
    return Scattering(max(l + source * (t - t_pixel), vec3<f32>(0.0)), t_pixel);
}

// The near level's transmittance from the camera to distance d (at most
// the split) at a pixel's footprint, as near_lookup reads it but without
// the dither, and with the froxels' own height fog (the halos' samples:
// taking the pixel's own there, as near_lookup does, took lamps in fog's
// mean FLIP over the lamps from 0.0635 to 0.0639, for 8 chords per light
// and pixel).
fn near_transmittance_at(near: NearParams, transmittance: texture_3d<f32>, f: FroxelFootprint, d: f32) -> vec3<f32> {
    let n = near.froxels;
    let z = clamp(froxel_depth_coordinate(near, min(d, near.split)) * f32(n.z) - 1.0, -1.0, f32(n.z - 1u));
    let z0 = floor(z);
    let wz = z - z0;
    var result = vec3<f32>(0.0);
    for (var k = 0u; k < 2u; k += 1u) {
        let zi = i32(z0) + i32(k);
        var t = vec3<f32>(1.0);
        if zi >= 0 {
            t = froxel_bilinear(transmittance, f, min(u32(zi), n.z - 1u));
        }
        result += select(1.0 - wz, wz, k == 1u) * t;
    }
    return result;
}

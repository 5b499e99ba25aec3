// The fog's density (the paper's IPMDE): height fog, pseudo-spheroid
// clusters (eqs. 1-2) and volumes, summed, and the fog's optical depth
// along a ray. Read from common::bindings' media arrays; positions are
// camera-relative. Twin: reference::media.
//
// Fog is grey: one sigma_t for the three channels, sigma_s = albedo
// sigma_t per component, and one Henyey-Greenstein lobe whose g is the
// scattering-weighted mean of the components' (params::media).

#import common::types
#import common::math
#import common::bindings
#import common::noise

struct FogSample {
    sigma_t: f32,                     // m^-1
    sigma_s: f32,                     // m^-1
    sigma_s_g: f32,                   // sum of sigma_s g over the components, m^-1
}

// Henyey-Greenstein: (1 - g^2) / (4 pi (1 + g^2 - 2 g nu)^1.5), nu the
// cosine between the directions to the viewer's side and to the light
// (nu = 1: forward scattering). units: sr^-1
fn henyey_greenstein_phase(g: f32, nu: f32) -> f32 {
    let g2 = g * g;
    let d = max(1.0 + g2 - 2.0 * g * nu, 1e-6);
    return (1.0 - g2) / (4.0 * PI * d * sqrt(d));
}

// The fog's phase function at nu: one lobe of the sample's mean g.
fn fog_phase(fog: FogSample, nu: f32) -> f32 {
    let g = select(0.0, fog.sigma_s_g / fog.sigma_s, fog.sigma_s > 0.0);
    return henyey_greenstein_phase(g, nu);
}

// Altitude above the planet's sphere of camera-relative p, as the camera's
// altitude plus the change, (|p|^2 - 2 p . c) / (|p - c| + |c|): exact,
// without the cancellation of |p - c| - R in f32 (half a metre at Earth's
// radius), which height fog with a scale height of metres would see.
fn get_fog_altitude(hf: HeightFog, planet_center: vec3<f32>, p: vec3<f32>) -> f32 {
    let d = dot(p, p) - 2.0 * dot(p, planet_center);
    return hf.camera_altitude + d / (length(p - planet_center) + length(planet_center));
}

// Height fog's extinction at altitude h: uniform up to the base, then
// falling by e every scale height. m^-1
fn height_fog_density(hf: HeightFog, h: f32) -> f32 {
    return hf.density * exp(-max(h - hf.base, 0.0) / hf.scale_height);
}

// The antiderivative of height_fog_density over altitude (continuous at the
// base, 0 at infinite altitude). m^-1 m
fn height_fog_column(hf: HeightFog, h: f32) -> f32 {
    let hs = hf.scale_height;
    let x = h - hf.base;
    return hf.density * select(-hs * exp(-x / hs), x - hs, x < 0.0);
}

// Height fog's optical depth from altitude h along a direction whose
// cosine with the local vertical is mu, for length d (d < 0: to infinity),
// on a flat planet: (F(h + mu d) - F(h)) / mu with F height_fog_column.
// Towards infinity a level or descending ray takes the grazing ray's
// depth: mu at least HEIGHT_FOG_GRAZING_MU_FACTOR sqrt(H / R), where the
// flat depth H rho / mu equals the spherical planet's sqrt(pi R H / 2) rho
// at the horizon (R: the sphere's radius).
fn height_fog_optical_depth(hf: HeightFog, h: f32, mu: f32, d: f32) -> f32 {
    if hf.density <= 0.0 {
        return 0.0;
    }
    let hs = hf.scale_height;
    if d < 0.0 {
        let mu_min = HEIGHT_FOG_GRAZING_MU_FACTOR * sqrt(hs / hf.bottom_radius);
        return -height_fog_column(hf, h) / max(mu, mu_min);
    }
    if abs(mu * d) < 1e-3 * hs {
        return height_fog_density(hf, h + 0.5 * mu * d) * d;
    }
    return (height_fog_column(hf, h + mu * d) - height_fog_column(hf, h)) / mu;
}

// A spheroid's extinction at p with the noise field's value f there (eq.
// 1): density exp(-|p - c| / l) with l = r ((1 - ratio) + 2 ratio f), less
// its value at SPHEROID_SUPPORT falloff lengths and rescaled, so that it
// reaches 0 there (world::media::SPHEROID_SUPPORT).
fn spheroid_density(s: FogSpheroid, p: vec3<f32>, f: f32) -> f32 {
    let l = s.radius * ((1.0 - s.noise) + 2.0 * s.noise * f);
    let floor_value = exp(-SPHEROID_SUPPORT);
    let phi = (exp(-length(p - s.center) / l) - floor_value) / (1.0 - floor_value);
    return s.density * max(phi, 0.0);
}

// A volume's extinction at p with the noise field's value f there: density
// inside, rising from 0 at the surface over edge_falloff (a smoothstep of
// the depth inside; an ellipsoid's depth is its normalised radius's
// shortfall from 1 times its smallest semi-axis), times (1 - noise) + 2
// noise f.
fn fog_volume_density(v: FogVolume, p: vec3<f32>, f: f32) -> f32 {
    let q = abs(p - v.center);
    var depth: f32;
    if v.shape == FOG_VOLUME_BOX {
        let inside = v.half_extent - q;
        depth = min(inside.x, min(inside.y, inside.z));
    } else {
        let smallest = min(v.half_extent.x, min(v.half_extent.y, v.half_extent.z));
        depth = (1.0 - length(q / v.half_extent)) * smallest;
    }
    if depth <= 0.0 {
        return 0.0;
    }
    var edge = 1.0;
    if v.edge_falloff > 0.0 {
        edge = smoothstep(0.0, v.edge_falloff, depth);
    }
    return v.density * edge * ((1.0 - v.noise) + 2.0 * v.noise * f);
}

// True when p is inside the box around every cluster and volume.
fn in_fog_bounds(p: vec3<f32>) -> bool {
    return all(p >= media.fog_bounds_min) && all(p <= media.fog_bounds_max);
}

// The clusters' and volumes' fog at p (not the height fog). The noise field
// is evaluated once, and only where a component that p is inside uses it.
fn get_local_fog(p: vec3<f32>) -> FogSample {
    var fog = FogSample(0.0, 0.0, 0.0);
    if !in_fog_bounds(p) {
        return fog;
    }
    var f = -1.0;
    for (var k = 0u; k < media.cluster_count; k += 1u) {
        let cluster = fog_clusters[k];
        let to_c = p - cluster.center;
        if dot(to_c, to_c) > cluster.radius * cluster.radius {
            continue;
        }
        for (var i = cluster.first; i < cluster.first + cluster.count; i += 1u) {
            let s = fog_spheroids[i];
            let to_s = p - s.center;
            let reach = SPHEROID_SUPPORT * s.radius * (1.0 + s.noise);
            if dot(to_s, to_s) >= reach * reach {
                continue;
            }
            if f < 0.0 {
                f = fog_noise(p);
            }
            let sigma_t = spheroid_density(s, p, f);
            fog.sigma_t += sigma_t;
            fog.sigma_s += s.albedo * sigma_t;
            fog.sigma_s_g += s.albedo * sigma_t * s.phase_g;
        }
    }
    for (var k = 0u; k < media.volume_count; k += 1u) {
        let v = fog_volumes[k];
        if any(abs(p - v.center) >= v.half_extent) {
            continue;
        }
        if f < 0.0 && v.noise > 0.0 {
            f = fog_noise(p);
        }
        let sigma_t = fog_volume_density(v, p, max(f, 0.0));
        fog.sigma_t += sigma_t;
        fog.sigma_s += v.albedo * sigma_t;
        fog.sigma_s_g += v.albedo * sigma_t * v.phase_g;
    }
    return fog;
}

// All the fog at p: height fog at its altitude h plus get_local_fog.
fn get_fog(p: vec3<f32>, h: f32) -> FogSample {
    return with_height_fog(get_local_fog(p), h);
}

// `fog` plus the height fog at altitude h.
fn with_height_fog(fog: FogSample, h: f32) -> FogSample {
    let hf = media.height_fog;
    let sigma_t = height_fog_density(hf, h);
    return FogSample(fog.sigma_t + sigma_t, fog.sigma_s + hf.albedo * sigma_t,
        fog.sigma_s_g + hf.albedo * sigma_t * hf.phase_g);
}

// The stretch [t0, t1] of the ray p + t dir (unit dir) for t in [0, t_max]
// inside the fog's box; t0 > t1 where it misses.
fn fog_bounds_segment(p: vec3<f32>, dir: vec3<f32>, t_max: f32) -> vec2<f32> {
    let inv = 1.0 / select(dir, vec3<f32>(1e-20), abs(dir) < vec3<f32>(1e-20));
    let a = (media.fog_bounds_min - p) * inv;
    let b = (media.fog_bounds_max - p) * inv;
    let lo = min(a, b);
    let hi = max(a, b);
    let t0 = max(max(lo.x, lo.y), max(lo.z, 0.0));
    let t1 = min(min(hi.x, hi.y), min(hi.z, t_max));
    return vec2<f32>(t0, t1);
}

// The fog's optical depth from p along unit dir for length d (d < 0: to
// infinity, towards the sun): height fog in closed form
// (height_fog_optical_depth), clusters and volumes by `steps` midpoint
// steps over the ray's stretch inside their box.
fn fog_optical_depth(planet_center: vec3<f32>, p: vec3<f32>, dir: vec3<f32>, d: f32, steps: u32) -> f32 {
    let up = normalize(p - planet_center);
    let hf = media.height_fog;
    var depth = height_fog_optical_depth(hf, get_fog_altitude(hf, planet_center, p), dot(dir, up), d);
    if media.cluster_count + media.volume_count == 0u {
        return depth;
    }
    let seg = fog_bounds_segment(p, dir, select(d, 3.0e38, d < 0.0));
    if seg.y <= seg.x {
        return depth;
    }
    let dt = (seg.y - seg.x) / f32(steps);
    for (var i = 0u; i < steps; i += 1u) {
        depth += get_local_fog(p + dir * (seg.x + (f32(i) + 0.5) * dt)).sigma_t * dt;
    }
    return depth;
}

// Texel coordinates of camera-relative p in a fog volume's grid.
fn fog_grid_coordinates(grid: FogGrid, p: vec3<f32>) -> vec3<f32> {
    let r = p - grid.origin;
    return vec3<f32>(dot(r, grid.u), dot(r, grid.v), dot(r, grid.w));
}

// A volume's texels at texel coordinates q (centres at half-integers),
// trilinear by hand, q clamped to the texel centres.
fn fog_grid_sample(grid: FogGrid, volume: texture_3d<f32>, q: vec3<f32>) -> vec4<f32> {
    let c = clamp(q - 0.5, vec3<f32>(0.0), vec3<f32>(grid.size) - 1.0);
    let i0 = vec3<u32>(floor(c));
    let i1 = min(i0 + 1u, grid.size - 1u);
    let f = c - floor(c);
    var sum = vec4<f32>(0.0);
    for (var k = 0u; k < 8u; k += 1u) {
        let pick = vec3<bool>((k & 1u) != 0u, (k & 2u) != 0u, (k & 4u) != 0u);
        let w = select(1.0 - f, f, pick);
        sum += w.x * w.y * w.z * textureLoad(volume, select(i0, i1, pick), 0);
    }
    return sum;
}

// The clusters' and volumes' optical depth from p towards the sun, from the
// light-space shadow volume (near::FogShadow): 0 where the sun's ray
// through p misses the volume's box or p lies beyond its sunward face, the
// whole column's where p lies beyond its far face.
fn fog_shadow_depth(grid: FogGrid, volume: texture_3d<f32>, p: vec3<f32>) -> f32 {
    if grid.enabled == 0u {
        return 0.0;
    }
    let q = fog_grid_coordinates(grid, p);
    let n = vec3<f32>(grid.size);
    if q.x < 0.0 || q.y < 0.0 || q.x > n.x || q.y > n.y || q.z > n.z {
        return 0.0;
    }
    return fog_grid_sample(grid, volume, q).x;
}

// The clusters' and volumes' fog at p from the density volume
// (near::FogShadow's fog_density pass): 0 outside its box.
fn fog_density_sample(grid: FogGrid, volume: texture_3d<f32>, p: vec3<f32>) -> FogSample {
    let q = fog_grid_coordinates(grid, p);
    let n = vec3<f32>(grid.size);
    if grid.enabled == 0u || any(q < vec3<f32>(0.0)) || any(q > n) {
        return FogSample(0.0, 0.0, 0.0);
    }
    let v = fog_grid_sample(grid, volume, q);
    return FogSample(v.x, v.y, v.z);
}

// A light's cone towards unit direction `out` from it: a smoothstep of
// the cosine from a spot's axis between cos_outer and cos_inner; 1 for a
// point light (cos_outer -1). Twin: reference::media::spot_cone.
fn spot_cone(light: LightParams, out: vec3<f32>) -> f32 {
    if light.cos_outer <= -1.0 {
        return 1.0;
    }
    return smoothstep(light.cos_outer, light.cos_inner, dot(out, light.direction));
}

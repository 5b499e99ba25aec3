// The far level's ray march (Algorithm 1, level L2): far.far_steps steps that
// grow linearly and sum exactly to t_end - t_start,
//   step_i = (t_end - t_start) 2 (i + 1) / (T2 (T2 + 1)),
// each weighted by its lit fraction (the multiple-scattering term, added at
// every step, is not): the walk of a slice's min-max tree over
// the step's whole stretch of shadow map (tree_lit_fraction), so shafts are
// resolved at the shadow map's resolution whatever the step length. A
// sample on a slice walks its own slice's tree; a fallback pixel, which lies
// between two slices, walks the nearer one's. Shadowed steps only
// attenuate; the march stops once the transmittance is ~0. Behind a near
// level (FAR_BEHIND_NEAR), each step adds the fog (far_fog_source) and
// takes the far level's share of the medium in the split's blend zone.
// Twin: far::march::integrate_far.
//
// The caller passes the tree to walk and the trees' texture (tree_walk);
// the rest comes from common::bindings.

#import common::atmosphere
#import common::bindings
#import common::ray
#import common::shadow
#import common::tree_walk
#import common::scattering
#import common::multiple_scattering
#import common::media

// FAR_MIN_TRANSMITTANCE comes from far::march (prelude).

// true in the pipelines of frames with a near level in front (the scene
// has fog or lights; far::NearVariants): the march adds the fog and weights
// the medium in the split's blend zone, and the transmittance has both. A
// pipeline constant, so that the far level alone runs none of that code.
override FAR_BEHIND_NEAR: bool = false;

// true in the engelhardt2010 baseline's pipelines (far::FarVisibility::
// PerStep): Engelhardt and Dachsbacher 2010 march every sample with equal
// steps and a shadow-map test at each, with no tree. march.wgsl and
// fallback.wgsl then run brute force's integrator (common::single_scattering,
// common::brute_shadow's PCF) in place of integrate_far, so that the two
// differ only in which rays they march.
override FAR_PER_STEP: bool = false;

// The fog at a step's midpoint p (air layer densities given), for scenes
// with fog: its extinction (a), and in rgb the sun's light scattered by
// the air and the fog, dimmed by the step's lit fraction and by the fog
// between p and the sun (height fog's closed form plus the shadow volume,
// as the near level), plus the sky's light on the fog (as
// get_media_source's ambient term). The clusters and volumes come from the
// density volume. Local lights are the near level's alone: a scene puts
// its split beyond the lights that matter.
fn far_fog_source(fog: FarFog, p: vec3<f32>, densities: vec3<f32>, nu: f32, visibility: f32) -> vec4<f32> {
    let to_p = p - frame.planet_center;
    let r = length(to_p);
    let mu_s = dot(to_p, frame.sun_direction) / r;
    let hf = fog.height_fog;
    let h = get_fog_altitude(hf, frame.planet_center, p);
    var local = fog_density_sample(fog.density, fog_density, p);
    let sigma_h = height_fog_density(hf, h);
    let sigma_t = local.sigma_t + sigma_h;
    let sigma_s = local.sigma_s + hf.albedo * sigma_h;
    let sample = FogSample(sigma_t, sigma_s, local.sigma_s_g + hf.albedo * sigma_h * hf.phase_g);
    var j = vec3<f32>(0.0);
    if sigma_s > 0.0 {
        j = sigma_s * get_sky_irradiance(atmosphere, sky_irradiance_lut, r, mu_s) / (2.0 * PI);
    }
    if visibility > 0.0 {
        let fog_depth = height_fog_optical_depth(hf, h, dot(frame.sun_direction, to_p / r), -1.0)
            + fog_shadow_depth(fog.shadow, fog_shadow, p);
        let scattering = atmosphere.rayleigh_scattering * densities.x * rayleigh_phase_function(nu)
            + atmosphere.mie_scattering * densities.y * mie_phase_function(atmosphere.mie_g, nu)
            + vec3<f32>(sigma_s * fog_phase(sample, nu));
        j += atmosphere.solar_irradiance * get_transmittance_to_sun(atmosphere, optical_depth_lut, r, mu_s)
            * scattering * (visibility * exp(-fog_depth));
    }
    return vec4<f32>(j, sigma_t);
}

// The fog's optical depth from camera-relative p along unit dir for length
// d, as the far level sees it: height fog in closed form, the density
// volume by `steps` midpoint steps over the ray's stretch inside its box.
fn far_fog_optical_depth(fog: FarFog, p: vec3<f32>, dir: vec3<f32>, d: f32, steps: u32) -> f32 {
    let hf = fog.height_fog;
    let up = normalize(p - frame.planet_center);
    var depth = height_fog_optical_depth(hf, get_fog_altitude(hf, frame.planet_center, p), dot(dir, up), d);
    if fog.density.enabled == 0u {
        return depth;
    }
    // The density volume's box, by its axis-aligned grid.
    let lo = fog.density.origin;
    let hi = lo + vec3<f32>(fog.density.size) / vec3<f32>(fog.density.u.x, fog.density.v.y, fog.density.w.z);
    let inv = 1.0 / select(dir, vec3<f32>(1e-20), abs(dir) < vec3<f32>(1e-20));
    let a = (lo - p) * inv;
    let b = (hi - p) * inv;
    let t0 = max(max(min(a.x, b.x), min(a.y, b.y)), max(min(a.z, b.z), 0.0));
    let t1 = min(min(max(a.x, b.x), max(a.y, b.y)), min(max(a.z, b.z), d));
    if t1 <= t0 {
        return depth;
    }
    let dt = (t1 - t0) / f32(steps);
    for (var i = 0u; i < steps; i += 1u) {
        depth += fog_density_sample(fog.density, fog_density, p + dir * (t0 + (f32(i) + 0.5) * dt)).sigma_t * dt;
    }
    return depth;
}

// The fog's extinction at camera-relative p, as the far level sees it. m^-1
fn far_fog_extinction(fog: FarFog, p: vec3<f32>) -> f32 {
    let hf = fog.height_fog;
    return height_fog_density(hf, get_fog_altitude(hf, frame.planet_center, p))
        + fog_density_sample(fog.density, fog_density, p).sigma_t;
}

// The far level's transmittance from t_start to t_end along unit dir, as
// its march accumulates it: the air's from the optical depth table, and
// behind a near level the fog's too, with the medium in the split's blend
// zone weighted by the far level's share (FAR_BLEND_STEPS midpoint steps;
// the zone is short, the air and fog there smooth).
fn far_transmittance(fog: FarFog, dir: vec3<f32>, t_start: f32, t_end: f32) -> vec3<f32> {
    if !FAR_BEHIND_NEAR {
        return get_far_ray_transmittance(atmosphere, optical_depth_lut, frame.planet_center, dir, t_start, t_end);
    }
    if t_end <= t_start {
        return vec3<f32>(1.0);
    }
    let zone_end = clamp(fog.blend_end, t_start, t_end);
    var t = get_far_ray_transmittance(atmosphere, optical_depth_lut, frame.planet_center, dir, zone_end, t_end);
    if t_end > zone_end {
        t *= exp(-far_fog_optical_depth(fog, dir * zone_end, dir, t_end - zone_end, FAR_FOG_TRANSMITTANCE_STEPS));
    }
    if zone_end > t_start {
        let dt = (zone_end - t_start) / f32(FAR_BLEND_STEPS);
        var depth = vec3<f32>(0.0);
        for (var i = 0u; i < FAR_BLEND_STEPS; i += 1u) {
            let d = t_start + (f32(i) + 0.5) * dt;
            let p = dir * d;
            let densities = get_layer_densities(atmosphere, length(p - frame.planet_center) - atmosphere.bottom_radius);
            depth += split_blend(fog.blend_start, fog.blend_end, d) * dt
                * (get_extinction(atmosphere, densities) + vec3<f32>(far_fog_extinction(fog, p)));
        }
        t *= exp(-depth);
    }
    return t;
}

// Boundary i of `steps` steps over span (0 at i = 0, span at i = steps):
// growing steps, or in the baselines' pipelines (chen2011's FAR_RECTIFIED,
// engelhardt2010's FAR_PER_STEP) equal ones.
fn far_step_boundary(i: u32, steps: u32, span: f32) -> f32 {
    if FAR_RECTIFIED || FAR_PER_STEP {
        return span * f32(i) / f32(steps);
    }
    return span * (f32(i) * f32(i + 1u)) / (f32(steps) * f32(steps + 1u));
}

// The steps of the far level's marches: far.far_steps growing ones, or
// the baselines' frame.steps equal ones.
fn far_march_steps(far: FarParams) -> u32 {
    return select(far.far_steps, frame.steps, FAR_RECTIFIED || FAR_PER_STEP);
}

// engelhardt2010's sun visibility behind a near level (FAR_PER_STEP): the
// shadow map's 2x2 PCF at the step's midpoint, no tree, its texels counted
// as brute force's are (common::brute_shadow).
fn per_step_visibility(p: vec3<f32>, counters: ptr<function, TreeCounters>) -> f32 {
    let v = shadow_map_visibility_counted(shadow_map, frame, p);
    (*counters).shadow_map_fetches += u32(v.y);
    return v.x;
}

// Step i of the march's `steps` over the stretch t_start .. t_start + span
// of the camera ray along dir: its ends, its length, its midpoint p
// (camera-relative) and to_p (from the planet's centre), and the air's
// layer densities there.
struct FarStep {
    t0: f32,
    t1: f32,
    dt: f32,
    p: vec3<f32>,
    to_p: vec3<f32>,
    densities: vec3<f32>,
}

fn far_step(dir: vec3<f32>, t_start: f32, span: f32, i: u32, steps: u32) -> FarStep {
    let t0 = t_start + far_step_boundary(i, steps, span);
    let t1 = t_start + far_step_boundary(i + 1u, steps, span);
    let p = dir * (0.5 * (t0 + t1));
    let to_p = p - frame.planet_center;
    return FarStep(t0, t1, t1 - t0, p, to_p,
        get_layer_densities(atmosphere, length(to_p) - atmosphere.bottom_radius));
}

// The far marches' multiple-scattering reads over one stride of steps
// (integrate_far's comment): the per-unit terms at its start (a), middle
// (m) and end (b), which lie at distances ta and tb along the ray.
struct MsStride {
    ta: f32,
    tb: f32,
    a: MultipleScatteringPerUnit,
    m: MultipleScatteringPerUnit,
    b: MultipleScatteringPerUnit,
}

fn ms_per_unit_at(dir: vec3<f32>, t: f32) -> MultipleScatteringPerUnit {
    return multiple_scattering_per_unit(atmosphere, multiple_scattering_lut, dir * t - frame.planet_center,
        frame.sun_direction, dir);
}

// The stride that ends where the march starts: the read at t_start, or
// none where the strides read their middles alone (read_ends false).
fn first_ms_stride(dir: vec3<f32>, t_start: f32, read_ends: bool) -> MsStride {
    var b = MultipleScatteringPerUnit(vec3<f32>(0.0), vec3<f32>(0.0));
    if read_ends {
        b = ms_per_unit_at(dir, t_start);
    }
    return MsStride(t_start, t_start, b, b, b);
}

// The stride after `prev`, ending at tb.
fn next_ms_stride(prev: MsStride, dir: vec3<f32>, tb: f32, read_ends: bool) -> MsStride {
    let m = ms_per_unit_at(dir, 0.5 * (prev.tb + tb));
    var b = m;
    if read_ends {
        b = ms_per_unit_at(dir, tb);
    }
    return MsStride(prev.tb, tb, prev.b, m, b);
}

// The parabola through the stride's three reads at distance t.
fn ms_in_stride(s: MsStride, t: f32) -> MultipleScatteringPerUnit {
    return quadratic_multiple_scattering(s.a, s.m, s.b, (t - s.ta) / max(s.tb - s.ta, 1e-3));
}

// Adds a step of source j and extinction sigma_t over dt to the march's
// result; true once the transmittance is ~0 in every channel.
fn add_far_step(result: ptr<function, Scattering>, j: vec3<f32>, sigma_t: vec3<f32>, dt: f32) -> bool {
    (*result).inscatter += (*result).transmittance * j * segment_integral(sigma_t, dt);
    (*result).transmittance *= exp(-sigma_t * dt);
    let t = (*result).transmittance;
    return max(t.x, max(t.y, t.z)) < FAR_MIN_TRANSMITTANCE;
}

fn integrate_far(
    dir: vec3<f32>,
    t_start: f32,
    t_end: f32,
    tree: SliceTree,
    minmax_tree: texture_2d<f32>,
    steps: u32,
    fog: FarFog,
    counters: ptr<function, TreeCounters>,
) -> Scattering {
    var result: Scattering;
    result.inscatter = vec3<f32>(0.0);
    result.transmittance = vec3<f32>(1.0);
    if t_end <= t_start {
        return result;
    }
    // Behind a near level, the march of its own. On lavapipe a branch on
    // FAR_BEHIND_NEAR inside this loop still cost the scenes without fog
    // (1080p default view, march 333 -> 500 to 650 ms with every pixel the
    // same), as the fog's branch on a uniform did (337 -> 587 ms): the
    // early return costs nothing.
    if FAR_BEHIND_NEAR {
        return integrate_far_fog(dir, t_start, t_end, tree, minmax_tree, steps, fog, counters);
    }
    let nu = dot(dir, frame.sun_direction);
    let phase_r = rayleigh_phase_function(nu);
    let phase_m = mie_phase_function(atmosphere.mie_g, nu);
    let span = t_end - t_start;
    var cache: NodeCache;
    cache.valid = false;
    var c0 = shadow_map_coords(frame, dir * t_start);
    // The multiple-scattering table (12 of a step's 16 table texels) is
    // read at the ends and the middle of every FAR_MS_STRIDE steps and
    // interpolated along the ray by the parabola through the three
    // (MsStride): it depends on the height and the sun's zenith angle,
    // which change smoothly along the ray, and on the view's shape, which
    // barely changes. The densities stay each step's own. The parabola, not
    // a line: a line's bias (3.5e-4 of the in-scattering, twin test
    // far::march) took the 1080p sun-behind view's mean FLIP from 0.00079
    // to 0.00127. A loop over the strides, not a branch in the step loop,
    // so that no adapter runs the reads at every step.
    var ms = first_ms_stride(dir, t_start, true);
    var opaque = false;
    for (var stride = 0u; stride < steps && !opaque; stride += FAR_MS_STRIDE) {
        let stride_end = min(stride + FAR_MS_STRIDE, steps);
        ms = next_ms_stride(ms, dir, t_start + far_step_boundary(stride_end, steps, span), true);
        for (var i = stride; i < stride_end; i += 1u) {
            let st = far_step(dir, t_start, span, i, steps);
            let sigma_t = get_extinction(atmosphere, st.densities);
            let c1 = shadow_map_coords(frame, dir * st.t1);
            let visibility = tree_lit_fraction(tree, minmax_tree, c0.xyz, c1.xyz, &cache, counters);
            c0 = c1;
            var j = multiple_scattering_from_per_unit(atmosphere, ms_in_stride(ms, 0.5 * (st.t0 + st.t1)),
                st.densities);
            if visibility > 0.0 {
                j += sun_in_scattering(atmosphere, optical_depth_lut, st.to_p, st.densities, frame.sun_direction,
                    phase_r, phase_m) * visibility;
            }
            opaque = add_far_step(&result, j, sigma_t, st.dt);
            if opaque {
                break;
            }
        }
    }
    return result;
}

// integrate_far's march behind a near level: the fog added at every step
// (far_fog_source in place of sun_in_scattering, and the fog's
// extinction), and the medium weighted by the far level's share of it in
// the split's blend zone. The baselines march it too: chen2011 with its
// rectified trees, engelhardt2010 with a shadow-map test per step.
fn integrate_far_fog(
    dir: vec3<f32>,
    t_start: f32,
    t_end: f32,
    tree: SliceTree,
    minmax_tree: texture_2d<f32>,
    steps: u32,
    fog: FarFog,
    counters: ptr<function, TreeCounters>,
) -> Scattering {
    var result = Scattering(vec3<f32>(0.0), vec3<f32>(1.0));
    let nu = dot(dir, frame.sun_direction);
    let span = t_end - t_start;
    var cache: NodeCache;
    cache.valid = false;
    var c0 = shadow_map_coords(frame, dir * t_start);
    // The multiple-scattering table as in integrate_far: read at the ends
    // and middle of every FAR_MS_STRIDE steps, interpolated by the
    // parabola. engelhardt2010 (FAR_PER_STEP), which tests the shadow map
    // at every step as brute force does, reads it at every step's middle as
    // brute force does.
    let stride_steps = select(FAR_MS_STRIDE, 1u, FAR_PER_STEP);
    var ms = first_ms_stride(dir, t_start, !FAR_PER_STEP);
    var opaque = false;
    for (var stride = 0u; stride < steps && !opaque; stride += stride_steps) {
        let stride_end = min(stride + stride_steps, steps);
        ms = next_ms_stride(ms, dir, t_start + far_step_boundary(stride_end, steps, span), !FAR_PER_STEP);
        for (var i = stride; i < stride_end; i += 1u) {
            let st = far_step(dir, t_start, span, i, steps);
            let c1 = shadow_map_coords(frame, dir * st.t1);
            var visibility: f32;
            var ms_step = ms.m;
            if FAR_PER_STEP {
                visibility = per_step_visibility(st.p, counters);
            } else {
                visibility = tree_lit_fraction(tree, minmax_tree, c0.xyz, c1.xyz, &cache, counters);
                ms_step = ms_in_stride(ms, 0.5 * (st.t0 + st.t1));
            }
            c0 = c1;
            let f = far_fog_source(fog, st.p, st.densities, nu, visibility);
            // In the split's blend zone the far level takes its share of the
            // medium (the near level the rest).
            let share = split_blend(fog.blend_start, fog.blend_end, 0.5 * (st.t0 + st.t1));
            let sigma_t = share * (get_extinction(atmosphere, st.densities) + vec3<f32>(f.a));
            let j = share * (multiple_scattering_from_per_unit(atmosphere, ms_step, st.densities) + f.rgb);
            opaque = add_far_step(&result, j, sigma_t, st.dt);
            if opaque {
                break;
            }
        }
    }
    return result;
}

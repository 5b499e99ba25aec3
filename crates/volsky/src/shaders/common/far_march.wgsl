// The far level's ray march (Algorithm 1, level L2): far.far_steps steps that
// grow linearly and sum exactly to t_end - t_start,
//   step_i = (t_end - t_start) 2 (i + 1) / (T2 (T2 + 1)),
// each weighted by its lit fraction (the multiple-scattering term, added at
// every step, is not): the walk of a slice's min-max tree over
// the step's whole stretch of shadow map (tree_lit_fraction), so shafts are
// resolved at the shadow map's resolution whatever the step length. A
// sample on a slice walks its own slice's tree; a fallback pixel, which lies
// between two slices, walks the nearer one's. Shadowed steps only
// attenuate; the march stops once the transmittance is ~0.
// Twin: far::march::integrate_far.
//
// The caller passes the tree to walk and the trees' texture (tree_walk);
// the rest comes from common::bindings.

#import common::atmosphere
#import common::bindings
#import common::shadow
#import common::tree_walk
#import common::scattering
#import common::multiple_scattering

// FAR_MIN_TRANSMITTANCE comes from far::march (prelude).

fn far_step_boundary(i: u32, steps: u32, span: f32) -> f32 {
    return span * (f32(i) * f32(i + 1u)) / (f32(steps) * f32(steps + 1u));
}

fn integrate_far(
    dir: vec3<f32>,
    t_start: f32,
    t_end: f32,
    tree: SliceTree,
    minmax_tree: texture_2d<f32>,
    steps: u32,
    counters: ptr<function, TreeCounters>,
) -> Scattering {
    var result: Scattering;
    result.inscatter = vec3<f32>(0.0);
    result.transmittance = vec3<f32>(1.0);
    if t_end <= t_start {
        return result;
    }
    let nu = dot(dir, frame.sun_direction);
    let phase_r = rayleigh_phase_function(nu);
    let phase_m = mie_phase_function(atmosphere.mie_g, nu);
    let span = t_end - t_start;
    var cache: NodeCache;
    cache.valid = false;
    var c0 = shadow_map_coords(frame, dir * t_start);
    for (var i = 0u; i < steps; i += 1u) {
        let t0 = t_start + far_step_boundary(i, steps, span);
        let t1 = t_start + far_step_boundary(i + 1u, steps, span);
        let dt = t1 - t0;
        let p = dir * (0.5 * (t0 + t1));
        let to_p = p - frame.planet_center;
        let densities = get_layer_densities(atmosphere, length(to_p) - atmosphere.bottom_radius);
        let sigma_t = get_extinction(atmosphere, densities);
        let c1 = shadow_map_coords(frame, dir * t1);
        let visibility = tree_lit_fraction(tree, minmax_tree, c0.xyz, c1.xyz, &cache, counters);
        c0 = c1;
        var j = multiple_scattering_in_scattering(atmosphere, multiple_scattering_lut, to_p, densities,
            frame.sun_direction, dir);
        if visibility > 0.0 {
            j += sun_in_scattering(atmosphere, optical_depth_lut, to_p, densities, frame.sun_direction,
                phase_r, phase_m) * visibility;
        }
        result.inscatter += result.transmittance * j * segment_integral(sigma_t, dt);
        result.transmittance *= exp(-sigma_t * dt);
        if max(result.transmittance.x, max(result.transmittance.y, result.transmittance.z)) < FAR_MIN_TRANSMITTANCE {
            break;
        }
    }
    return result;
}

// The result of integrating scattering along a ray, and the exact integral
// over one homogeneous segment. Twins: reference::single_scattering.

#import common::types
#import common::atmosphere

struct Scattering {
    inscatter: vec3<f32>,      // W m^-2 sr^-1 nm^-1
    transmittance: vec3<f32>,
}

// (1 - exp(-sigma_t dt)) / sigma_t, the exact integral of the transmittance
// over a homogeneous segment, with its limit dt where sigma_t dt is tiny.
fn segment_integral(sigma_t: vec3<f32>, dt: f32) -> vec3<f32> {
    let x = sigma_t * dt;
    let series = dt * (1.0 - 0.5 * x);
    let exact = (1.0 - exp(-x)) / max(sigma_t, vec3<f32>(1e-30));
    return select(exact, series, x < vec3<f32>(1e-3));
}

// Scattering of a ray carried to `ratio` times its length as if the medium
// along it were homogeneous: T becomes T^ratio and L grows with the opacity
// 1 - T. Interpolation uses it to move a neighbour's result to the distance
// of the sample or pixel being filled in. Twin: reference::single_scattering.
fn carry_scattering(s: Scattering, ratio: f32) -> Scattering {
    var out: Scattering;
    out.transmittance = pow(max(s.transmittance, vec3<f32>(1e-6)), vec3<f32>(ratio));
    let opacity = 1.0 - s.transmittance;
    out.inscatter = select(s.inscatter, s.inscatter * (1.0 - out.transmittance) / opacity, opacity > vec3<f32>(1e-4));
    return out;
}

// A ray's result prepared once for carrying to many neighbours (the
// unwarp carries each sample to every pixel around it): L / (1 - T), the
// in-scattering per unit opacity, and log2 T. carried_inscatter then gives
// carry_scattering's L with one exp2 per channel instead of a pow and a
// division. Twins: reference::single_scattering.
struct CarrySource {
    per_opacity: vec3<f32>,        // W m^-2 sr^-1 nm^-1 per unit opacity
    log2_transmittance: vec3<f32>,
}

fn carry_source(s: Scattering) -> CarrySource {
    return CarrySource(s.inscatter / max(1.0 - s.transmittance, vec3<f32>(1e-30)),
        log2(max(s.transmittance, vec3<f32>(1e-6))));
}

// L (1 - T^ratio) / (1 - T): carry_scattering's in-scattering. For a nearly
// transparent ray (1 - T under 1e-4, where carry_scattering keeps L) this
// is L times the ratio, as for a thin medium.
fn carried_inscatter(c: CarrySource, ratio: f32) -> vec3<f32> {
    return c.per_opacity * (1.0 - exp2(c.log2_transmittance * ratio));
}

// A neighbouring ray's in-scattering l carried to a ray that ends
// elsewhere: the stretch between the two ends, dd metres (the ray's length
// less the neighbour's), added (or taken away) as a homogeneous segment of
// source j (in-scattered radiance per metre) and extinction sigma_t, seen
// through the transmittance of its nearer end (t_from the neighbour's,
// t_to the ray's own): l +- j t_near (1 - exp(-sigma_t |dd|)) / sigma_t, at
// least 0. It takes the stretch's optical depth from its length, not from
// the difference of the two transmittances, which the table's
// interpolation swamps on short rays (1 - T of a few 1e-3). Where the
// source changes along the ray, as along one that descends through the air
// onto the ground, it holds where carry_scattering's homogeneous ray does
// not (far/interpolate.wgsl). Twin: reference::single_scattering.
fn carry_by_source(l: vec3<f32>, t_from: vec3<f32>, t_to: vec3<f32>, j: vec3<f32>, sigma_t: vec3<f32>, dd: f32)
    -> vec3<f32> {
    let t_near = select(t_to, t_from, dd > 0.0);
    return max(l + sign(dd) * j * t_near * segment_integral(sigma_t, abs(dd)), vec3<f32>(0.0));
}

// Sunlight scattered towards the viewer per metre at a point, before the
// sun's visibility: E_sun T_sun (sigma_s_R P_R + sigma_s_M P_M), with the
// point given by its offset from the planet centre and its layer densities.
// Twin: reference::single_scattering::sun_in_scattering.
fn sun_in_scattering(
    atm: AtmosphereParams,
    lut: texture_2d<f32>,
    to_p: vec3<f32>,
    densities: vec3<f32>,
    sun_direction: vec3<f32>,
    phase_r: f32,
    phase_m: f32,
) -> vec3<f32> {
    let r = length(to_p);
    let mu_s = dot(to_p, sun_direction) / r;
    return atm.solar_irradiance * get_transmittance_to_sun(atm, lut, r, mu_s)
        * (atm.rayleigh_scattering * densities.x * phase_r + atm.mie_scattering * densities.y * phase_m);
}

// The far level's share of the medium at distance t along a ray, in the
// split's blend zone [start, end]: 0 at its start rising smoothly to 1 at
// the split (the near level takes 1 minus it); a hard split without a zone.
// Twin: reference::single_scattering::split_blend.
fn split_blend(start: f32, end: f32, t: f32) -> f32 {
    if end <= start {
        return select(0.0, 1.0, t >= end);
    }
    return smoothstep(start, end, t);
}

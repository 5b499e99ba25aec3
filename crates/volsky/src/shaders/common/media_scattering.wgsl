// Light scattered by the air and the fog towards the viewer: local lights,
// and brute force's march through the atmosphere with fog (the ground
// truth of the near level). Twin: reference::media_scattering.
//
// The entry file defines
//   fn light_visibility(p: vec3<f32>) -> f32
// (the sun's shadow map, or 1 for probes), as for common::single_scattering.

#import common::types
#import common::math
#import common::bindings
#import common::atmosphere
#import common::scattering
#import common::multiple_scattering
#import common::media

// What a local light delivers at a point before anything absorbs it on
// the way: irradiance I spot window falloff, the unit direction towards
// the light and the distance to it. The falloff is the inverse square
// 1 / max(d, LIGHT_MIN_DISTANCE_M)^2 (a light is not a mathematical point)
// split at halo_radius R into a smooth part and the halo
// (light_falloff_smooth, light_falloff_halo): `halo` false gives the
// smooth part, which is all of it for R = 0 (brute force, the probe).
struct LightArrival {
    irradiance: vec3<f32>,            // W m^-2 nm^-1
    to_light: vec3<f32>,
    distance: f32,                    // m
}

// The inverse square's smooth part at squared distance d2 for halo radius
// r: 1 / max(d2, m^2) from r on, and (2 - d2 / r^2) / r^2 inside, which
// meets it at r with the same slope and is at most 2 / r^2 (the froxels
// resolve it where r spans a few froxels: common::froxel::light_halo_radius).
// Twin: reference::media_scattering::light_falloff_smooth. m^-2
fn light_falloff_smooth(d2: f32, r: f32) -> f32 {
    let r2 = r * r;
    if d2 >= r2 {
        return 1.0 / max(d2, LIGHT_MIN_DISTANCE_M * LIGHT_MIN_DISTANCE_M);
    }
    return (2.0 - d2 / r2) / r2;
}

// The rest of the inverse square: 0 from r on, peaked at the light (the
// halo, which near_halos integrates per pixel). r is at least
// 2 LIGHT_MIN_DISTANCE_M, so it is never negative; max() guards rounding.
// m^-2
fn light_falloff_halo(d2: f32, r: f32) -> f32 {
    if d2 >= r * r {
        return 0.0;
    }
    return max(1.0 / max(d2, LIGHT_MIN_DISTANCE_M * LIGHT_MIN_DISTANCE_M) - light_falloff_smooth(d2, r), 0.0);
}

// Inverse-square falloff times a window (1 - (d / range)^4)^2 that takes
// it smoothly to 0 at the range, times the spot's cone: a smoothstep of
// the cosine from the axis between cos_outer and cos_inner.
fn local_light_arrival(light: LightParams, p: vec3<f32>, halo_radius: f32, halo: bool) -> LightArrival {
    let v = light.position - p;
    let d2 = dot(v, v);
    var arrival = LightArrival(vec3<f32>(0.0), vec3<f32>(0.0, 0.0, 1.0), 0.0);
    if d2 >= light.range * light.range {
        return arrival;
    }
    let d = sqrt(d2);
    arrival.distance = d;
    arrival.to_light = select(vec3<f32>(0.0, 0.0, 1.0), v / d, d > 0.0);
    let x = d2 / (light.range * light.range);
    let window = (1.0 - x * x) * (1.0 - x * x);
    let spot = spot_cone(light, -arrival.to_light);
    let falloff = select(light_falloff_smooth(d2, halo_radius), light_falloff_halo(d2, halo_radius), halo);
    arrival.irradiance = light.radiant_intensity * (spot * window * falloff);
    return arrival;
}

// The fraction of a shadowed spot's light that the terrain lets through
// to p: the 2x2 PCF of the spot's tile of spot_shadow_atlas (the terrain
// seen from the light), comparing distances along the spot's axis (the
// map's depth made linear) less SPOT_SHADOW_BIAS_M plus
// SPOT_SHADOW_BIAS_SLOPE of the distance; 1 for lights without a shadow
// map and outside the map (where the spot's cone gives no light).
// Twin: reference::media::spot_shadow_visibility.
fn spot_shadow_visibility(light: LightParams, p: vec3<f32>) -> f32 {
    if light.shadow_tile < 0 {
        return 1.0;
    }
    let clip = spot_shadow_matrices[u32(light.shadow_tile)] * vec4<f32>(p, 1.0);
    if clip.w <= light.shadow_near {
        return 1.0;
    }
    let ndc = clip.xy / clip.w;
    if any(abs(ndc) > vec2<f32>(1.0)) {
        return 1.0;
    }
    let n = i32(textureDimensions(spot_shadow_atlas).y);
    let x = vec2<f32>(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5) * f32(n) - 0.5;
    let f = x - floor(x);
    let i0 = vec2<i32>(floor(x));
    let z = clip.w - (SPOT_SHADOW_BIAS_M + SPOT_SHADOW_BIAS_SLOPE * clip.w);
    // Four taps written out: a loop here would count against lavapipe's
    // per-invocation loop budget (world::media::loop_iterations_per_step).
    let a = clamp(i0, vec2<i32>(0), vec2<i32>(n - 1));
    let b = clamp(i0 + 1, vec2<i32>(0), vec2<i32>(n - 1));
    let x0 = light.shadow_tile * n;
    let l00 = spot_shadow_lit(light, vec2<i32>(x0 + a.x, a.y), z);
    let l10 = spot_shadow_lit(light, vec2<i32>(x0 + b.x, a.y), z);
    let l01 = spot_shadow_lit(light, vec2<i32>(x0 + a.x, b.y), z);
    let l11 = spot_shadow_lit(light, vec2<i32>(x0 + b.x, b.y), z);
    return mix(mix(l00, l10, f.x), mix(l01, l11, f.x), f.y);
}

// 1 where atlas texel t's depth, made linear, is at least distance z along
// the spot's axis.
fn spot_shadow_lit(light: LightParams, t: vec2<i32>, z: f32) -> f32 {
    let d = textureLoad(spot_shadow_atlas, t, 0);
    let near = light.shadow_near;
    let far = light.shadow_far;
    return select(0.0, 1.0, z <= near * far / (far - d * (far - near)));
}

// One local light's light scattered towards -dir per metre at p (air
// layer densities and fog given): the arrival (its smooth part for halo
// radius `halo_radius`, all of it for 0), times the transmittance of
// the air (p's extinction over the distance: lights reach at most 100 km)
// and of the fog between p and the light (fog_optical_depth, `steps`
// steps), times the scattering and phase functions at nu = dir .
// to_light, times the terrain's shadow for shadowed spots
// (spot_shadow_visibility). `air` false leaves the air out.
// W m^-2 sr^-1 nm^-1 per m
fn local_light_in_scattering(
    atm: AtmosphereParams,
    planet_center: vec3<f32>,
    p: vec3<f32>,
    dir: vec3<f32>,
    densities: vec3<f32>,
    fog: FogSample,
    air: bool,
    steps: u32,
    light: LightParams,
    halo_radius: f32,
) -> vec3<f32> {
    let a = local_light_arrival(light, p, halo_radius, false);
    if all(a.irradiance == vec3<f32>(0.0)) {
        return vec3<f32>(0.0);
    }
    let visibility = spot_shadow_visibility(light, p);
    if visibility <= 0.0 {
        return vec3<f32>(0.0);
    }
    let fog_depth = fog_optical_depth(planet_center, p, a.to_light, a.distance, steps);
    return local_light_scattered(atm, dir, densities, fog, air, a, fog_depth) * visibility;
}

// An arrival `a` at p scattered towards -dir per metre: times the
// transmittance of the air (p's extinction over the distance) and of
// the fog (optical depth fog_depth) between p and the light, times the
// scattering and phase functions at nu = dir . to_light.
// W m^-2 sr^-1 nm^-1 per m
fn local_light_scattered(
    atm: AtmosphereParams,
    dir: vec3<f32>,
    densities: vec3<f32>,
    fog: FogSample,
    air: bool,
    a: LightArrival,
    fog_depth: f32,
) -> vec3<f32> {
    let sigma_air = select(vec3<f32>(0.0), get_extinction(atm, densities), air);
    let sigma_r = select(vec3<f32>(0.0), atm.rayleigh_scattering * densities.x, air);
    let sigma_m = select(vec3<f32>(0.0), atm.mie_scattering * densities.y, air);
    let transmittance = exp(-(sigma_air * a.distance + fog_depth));
    let nu = dot(dir, a.to_light);
    let scattering = sigma_r * rayleigh_phase_function(nu) + sigma_m * mie_phase_function(atm.mie_g, nu)
        + vec3<f32>(fog.sigma_s * fog_phase(fog, nu));
    return a.irradiance * transmittance * scattering;
}

// What the medium does at one point of a ray along dir: its extinction
// (air plus fog) and the light it scatters towards -dir per metre from the
// sun and, with MEDIA_AMBIENT, the ambient terms, before local lights
// (the caller adds local_light_in_scattering for the lights that reach
// the point). The sun's source is E_sun T_sun V T_fog (sigma_s_R P_R +
// sigma_s_M P_M + sigma_s_fog P_HG), V = light_visibility(p) and T_fog
// the fog between the point and the sun (self-shadowing, fog_optical_depth
// to infinity, or with MEDIA_SHADOW_VOLUME the height fog's closed form
// plus fog_shadow_depth); the ambient terms are the air's multiple scattering
// (unshadowed, as without fog) and the sky's light on the fog,
// sigma_s_fog E_sky / (2 pi) (a uniform sky over the upper hemisphere,
// scattered isotropically, not dimmed by the fog). Without MEDIA_AIR the
// air takes no part and the sun arrives unattenuated (checks of the fog
// alone). `phase` holds the air's phase functions at nu = dir . sun.
struct MediaSource {
    j: vec3<f32>,                     // W m^-2 sr^-1 nm^-1 per m
    sigma_t: vec3<f32>,               // m^-1
    densities: vec3<f32>,             // the air's layer densities (0 without MEDIA_AIR)
    fog: FogSample,
}

fn get_media_source(
    atm: AtmosphereParams,
    lut: texture_2d<f32>,
    ms_lut: texture_2d<f32>,
    irradiance_lut: texture_2d<f32>,
    planet_center: vec3<f32>,
    sun_direction: vec3<f32>,
    p: vec3<f32>,
    dir: vec3<f32>,
    phase: vec3<f32>,
    flags: u32,
) -> MediaSource {
    let air = (flags & MEDIA_AIR) != 0u;
    let to_p = p - planet_center;
    let r = length(to_p);
    let mu_s = dot(to_p, sun_direction) / r;
    let densities = select(vec3<f32>(0.0), get_layer_densities(atm, r - atm.bottom_radius), air);
    let fog = get_fog(p, get_fog_altitude(media.height_fog, planet_center, p));
    let sigma_t = get_extinction(atm, densities) + vec3<f32>(fog.sigma_t);
    let sun_scattering = atm.rayleigh_scattering * densities.x * phase.x + atm.mie_scattering * densities.y * phase.y
        + vec3<f32>(fog.sigma_s * fog_phase(fog, phase.z));
    var j = vec3<f32>(0.0);
    if any(sun_scattering > vec3<f32>(0.0)) {
        var fog_depth = 0.0;
        if (flags & MEDIA_SHADOW_VOLUME) != 0u {
            let up = normalize(p - planet_center);
            let hf = media.height_fog;
            fog_depth = height_fog_optical_depth(hf, get_fog_altitude(hf, planet_center, p), dot(sun_direction, up), -1.0)
                + fog_shadow_depth(media.fog_shadow, fog_shadow, p);
        } else if media.height_fog.density > 0.0 || media.cluster_count + media.volume_count > 0u {
            fog_depth = fog_optical_depth(planet_center, p, sun_direction, -1.0, media.shadow_steps);
        }
        let t_sun = select(vec3<f32>(1.0), get_transmittance_to_sun(atm, lut, r, mu_s), air);
        j = atm.solar_irradiance * t_sun * sun_scattering * (light_visibility(p) * exp(-fog_depth));
    }
    if (flags & MEDIA_AMBIENT) != 0u {
        j += multiple_scattering_in_scattering(atm, ms_lut, to_p, densities, sun_direction, dir);
        if fog.sigma_s > 0.0 {
            j += fog.sigma_s * get_sky_irradiance(atm, irradiance_lut, r, mu_s) / (2.0 * PI);
        }
    }
    return MediaSource(j, sigma_t, densities, fog);
}

// The air's phase functions for a ray along dir (Rayleigh, Mie) and nu.
fn media_phase(atm: AtmosphereParams, dir: vec3<f32>, sun_direction: vec3<f32>) -> vec3<f32> {
    let nu = dot(dir, sun_direction);
    return vec3<f32>(rayleigh_phase_function(nu), mie_phase_function(atm.mie_g, nu), nu);
}

// Brute force with media: integrate_single_scattering's midpoint march
// (`steps` equal segments, each homogeneous) with get_media_source's
// extinction and source at each step, plus every local light. Marches
// steps first .. end of the `steps`, continuing from `state` (the result
// of the steps before `first`; L 0 and T 1 at the start), so that a march
// can run in chunks (constants::BRUTE_CHUNK_LOOP_BUDGET).
fn integrate_media_scattering(
    atm: AtmosphereParams,
    lut: texture_2d<f32>,
    ms_lut: texture_2d<f32>,
    irradiance_lut: texture_2d<f32>,
    planet_center: vec3<f32>,
    sun_direction: vec3<f32>,
    origin: vec3<f32>,
    dir: vec3<f32>,
    t_start: f32,
    t_end: f32,
    steps: u32,
    first: u32,
    end: u32,
    flags: u32,
    state: Scattering,
) -> Scattering {
    var result = state;
    if t_end <= t_start {
        return result;
    }
    let air = (flags & MEDIA_AIR) != 0u;
    let phase = media_phase(atm, dir, sun_direction);
    let dt = (t_end - t_start) / f32(steps);
    for (var i = first; i < end; i += 1u) {
        let p = origin + dir * (t_start + (f32(i) + 0.5) * dt);
        let m = get_media_source(atm, lut, ms_lut, irradiance_lut, planet_center, sun_direction, p, dir, phase, flags);
        var j = m.j;
        for (var k = 0u; k < media.light_count; k += 1u) {
            j += local_light_in_scattering(atm, planet_center, p, dir, m.densities, m.fog, air, media.shadow_steps,
                lights[k], 0.0);
        }
        result.inscatter += result.transmittance * j * segment_integral(m.sigma_t, dt);
        result.transmittance *= exp(-m.sigma_t * dt);
    }
    return result;
}

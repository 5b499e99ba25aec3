// Compute pass for tests and `volsky probe media`: evaluates the media
// functions (common::media, common::media_scattering) on given cases so
// that they can be compared with their Rust twins (reference::media,
// reference::media_scattering). Rust: probe::Probe::media. Each case is
// PROBE_MEDIA_ROWS rows of four floats:
//   (p, mode) (q, d) (flags, steps, first, end)
// with p camera-relative. Mode 0, a point: outputs get_fog(p)'s sigma_t,
// sigma_s and sigma_s_g, fog_noise(p), the fog altitude of p, and
// fog_optical_depth from p along unit direction q for length d (d < 0: to
// infinity). Mode 1, a segment from p to q: outputs the transmittance and
// in-scattered radiance of integrate_media_scattering's steps first ..
// end of `steps` over it, from L 0 and T 1, with `flags`, the sun visible
// everywhere (probes have no shadow map). Rust composes a long march's
// chunks (constants::BRUTE_CHUNK_LOOP_BUDGET). PROBE_MEDIA_OUTPUTS floats out per case.

#import common::bindings
#import common::media
#import common::media_scattering

@group(1) @binding(0) var<storage, read> inputs: array<vec4<f32>>;
@group(1) @binding(1) var<storage, read_write> outputs: array<f32>;

fn light_visibility(p: vec3<f32>) -> f32 {
    return 1.0;
}

@compute @workgroup_size(PROBE_WORKGROUP_SIZE, 1, 1)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= arrayLength(&inputs) / PROBE_MEDIA_ROWS {
        return;
    }
    let a = inputs[i * PROBE_MEDIA_ROWS];
    let b = inputs[i * PROBE_MEDIA_ROWS + 1u];
    let c = inputs[i * PROBE_MEDIA_ROWS + 2u];
    let o = i * PROBE_MEDIA_OUTPUTS;
    let p = a.xyz;
    if a.w == 0.0 {
        let h = get_fog_altitude(media.height_fog, frame.planet_center, p);
        let fog = get_fog(p, h);
        outputs[o] = fog.sigma_t;
        outputs[o + 1u] = fog.sigma_s;
        outputs[o + 2u] = fog.sigma_s_g;
        outputs[o + 3u] = fog_noise(p);
        outputs[o + 4u] = h;
        outputs[o + 5u] = fog_optical_depth(frame.planet_center, p, b.xyz, b.w, u32(c.y));
        outputs[o + 6u] = 0.0;
        outputs[o + 7u] = 0.0;
        return;
    }
    let length_m = length(b.xyz - p);
    let dir = (b.xyz - p) / max(length_m, 1e-6);
    let start = Scattering(vec3<f32>(0.0), vec3<f32>(1.0));
    let s = integrate_media_scattering(atmosphere, optical_depth_lut, multiple_scattering_lut, sky_irradiance_lut,
        frame.planet_center, frame.sun_direction, p, dir, 0.0, length_m, u32(c.y), u32(c.z), u32(c.w), u32(c.x), start);
    outputs[o] = s.transmittance.x;
    outputs[o + 1u] = s.transmittance.y;
    outputs[o + 2u] = s.transmittance.z;
    outputs[o + 3u] = s.inscatter.x;
    outputs[o + 4u] = s.inscatter.y;
    outputs[o + 5u] = s.inscatter.z;
    outputs[o + 6u] = 0.0;
    outputs[o + 7u] = 0.0;
}

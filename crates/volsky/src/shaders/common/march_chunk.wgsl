// Chunks of a per-pixel march through media (brute force's, and ali2016's
// at low resolution): the first frame.brute_chunk_steps steps of a ray's
// frame.steps, then each next chunk from the state the last one stored
// (constants::BRUTE_CHUNK_LOOP_BUDGET says why a march is split). The
// entry file defines light_visibility (common::media_scattering).

#import common::bindings
#import common::ray
#import common::media_scattering

// A chunk's result, and the steps marched so far.
struct MarchChunk {
    s: Scattering,
    end: u32,
}

// The chunk of `ray`'s march from step `first`, from the state so far.
fn march_media_chunk(ray: PixelRay, first: u32, state: Scattering) -> MarchChunk {
    let end = min(first + frame.brute_chunk_steps, frame.steps);
    let s = integrate_media_scattering(atmosphere, optical_depth_lut, multiple_scattering_lut, sky_irradiance_lut,
        frame.planet_center, frame.sun_direction, vec3<f32>(0.0), ray.dir, ray.t_start, ray.t_end, frame.steps,
        first, end, MEDIA_AIR | MEDIA_AMBIENT, state);
    return MarchChunk(s, end);
}

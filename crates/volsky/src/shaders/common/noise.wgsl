// Improved Perlin noise (Perlin 2002, "Improving noise"; the paper's f of
// eq. 1 after Green 2005, GPU Gems 2 ch. 26) and the fog's noise field.
// The permutation is the scene's (world::media::noise_permutation), from
// common::bindings' media uniform. Twin: reference::noise.

#import common::types
#import common::bindings

// 6t^5 - 15t^4 + 10t^3: zero first and second derivatives at 0 and 1.
fn perlin_fade(t: f32) -> f32 {
    return t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
}

// The dot product of (x, y, z) with one of the 12 edge gradients of a cube
// (16 cases, four repeated), picked by the hash's low four bits.
fn perlin_grad(hash: u32, x: f32, y: f32, z: f32) -> f32 {
    let h = hash & 15u;
    let u = select(y, x, h < 8u);
    let v = select(select(z, x, h == 12u || h == 14u), y, h < 4u);
    return select(-u, u, (h & 1u) == 0u) + select(-v, v, (h & 2u) == 0u);
}

// Entry i (mod 256) of the permutation: Perlin's doubled table without the copy.
fn noise_permutation_at(i: u32) -> u32 {
    let j = i & 255u;
    return media.permutation[j >> 2u][j & 3u];
}

// Noise at p, in about [-1, 1], zero at every lattice point.
fn improved_perlin_noise(p: vec3<f32>) -> f32 {
    let cell = floor(p);
    let x = p.x - cell.x;
    let y = p.y - cell.y;
    let z = p.z - cell.z;
    // i32 & 255 wraps negative cells as two's complement does.
    let xi = u32(i32(cell.x) & 255);
    let yi = u32(i32(cell.y) & 255);
    let zi = u32(i32(cell.z) & 255);
    let u = perlin_fade(x);
    let v = perlin_fade(y);
    let w = perlin_fade(z);
    let a = noise_permutation_at(xi) + yi;
    let aa = noise_permutation_at(a) + zi;
    let ab = noise_permutation_at(a + 1u) + zi;
    let b = noise_permutation_at(xi + 1u) + yi;
    let ba = noise_permutation_at(b) + zi;
    let bb = noise_permutation_at(b + 1u) + zi;
    let x0 = mix(perlin_grad(noise_permutation_at(aa), x, y, z), perlin_grad(noise_permutation_at(ba), x - 1.0, y, z), u);
    let x1 = mix(perlin_grad(noise_permutation_at(ab), x, y - 1.0, z),
        perlin_grad(noise_permutation_at(bb), x - 1.0, y - 1.0, z), u);
    let x2 = mix(perlin_grad(noise_permutation_at(aa + 1u), x, y, z - 1.0),
        perlin_grad(noise_permutation_at(ba + 1u), x - 1.0, y, z - 1.0), u);
    let x3 = mix(perlin_grad(noise_permutation_at(ab + 1u), x, y - 1.0, z - 1.0),
        perlin_grad(noise_permutation_at(bb + 1u), x - 1.0, y - 1.0, z - 1.0), u);
    return mix(mix(x0, x1, v), mix(x2, x3, v), w);
}

// The fog's noise field f at camera-relative p, normalised to [0, 1] with
// mean about 1/2: octaves of improved noise, each at twice the frequency
// and half the amplitude (and shifted off the previous lattice), divided
// by their amplitudes' sum, then 1/2 + NOISE_CONTRAST times that, clamped.
// The wind moves the field: media.noise_offset holds the camera's position
// less wind times time.
fn fog_noise(p: vec3<f32>) -> f32 {
    var q = (p + media.noise_offset) * media.noise_frequency;
    var sum = 0.0;
    var amplitude = 1.0;
    var total = 0.0;
    for (var o = 0u; o < media.noise_octaves; o += 1u) {
        sum += amplitude * improved_perlin_noise(q);
        total += amplitude;
        amplitude *= 0.5;
        q = q * 2.0 + vec3<f32>(NOISE_OCTAVE_SHIFT);
    }
    return clamp(0.5 + NOISE_CONTRAST * sum / total, 0.0, 1.0);
}

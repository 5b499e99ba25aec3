//! Twin of shaders/common/noise.wgsl: improved Perlin noise and the fog's
//! noise field, in f64.

use super::media::MediaFrame;
use crate::constants::{NOISE_CONTRAST, NOISE_OCTAVE_SHIFT};
use glam::DVec3;

pub fn perlin_fade(t: f64) -> f64 {
    t * t * t * (t * (t * 6.0 - 15.0) + 10.0)
}

pub fn perlin_grad(hash: u32, x: f64, y: f64, z: f64) -> f64 {
    let h = hash & 15;
    let u = if h < 8 { x } else { y };
    let v = if h < 4 {
        y
    } else if h == 12 || h == 14 {
        x
    } else {
        z
    };
    (if h & 1 == 0 { u } else { -u }) + (if h & 2 == 0 { v } else { -v })
}

pub fn noise_permutation_at(permutation: &[u32; 256], i: u32) -> u32 {
    permutation[(i & 255) as usize]
}

fn mix(a: f64, b: f64, t: f64) -> f64 {
    a + (b - a) * t
}

pub fn improved_perlin_noise(permutation: &[u32; 256], p: DVec3) -> f64 {
    let perm = |i: u32| noise_permutation_at(permutation, i);
    let cell = p.floor();
    let (x, y, z) = (p.x - cell.x, p.y - cell.y, p.z - cell.z);
    let xi = (cell.x as i64 & 255) as u32;
    let yi = (cell.y as i64 & 255) as u32;
    let zi = (cell.z as i64 & 255) as u32;
    let (u, v, w) = (perlin_fade(x), perlin_fade(y), perlin_fade(z));
    let a = perm(xi) + yi;
    let aa = perm(a) + zi;
    let ab = perm(a + 1) + zi;
    let b = perm(xi + 1) + yi;
    let ba = perm(b) + zi;
    let bb = perm(b + 1) + zi;
    let x0 = mix(perlin_grad(perm(aa), x, y, z), perlin_grad(perm(ba), x - 1.0, y, z), u);
    let x1 = mix(perlin_grad(perm(ab), x, y - 1.0, z), perlin_grad(perm(bb), x - 1.0, y - 1.0, z), u);
    let x2 = mix(perlin_grad(perm(aa + 1), x, y, z - 1.0), perlin_grad(perm(ba + 1), x - 1.0, y, z - 1.0), u);
    let x3 =
        mix(perlin_grad(perm(ab + 1), x, y - 1.0, z - 1.0), perlin_grad(perm(bb + 1), x - 1.0, y - 1.0, z - 1.0), u);
    mix(mix(x0, x1, v), mix(x2, x3, v), w)
}

/// The fog's noise field f in [0, 1] at camera-relative p.
pub fn fog_noise(media: &MediaFrame, p: DVec3) -> f64 {
    let mut q = (p + media.noise_offset) * media.noise_frequency;
    let (mut sum, mut amplitude, mut total) = (0.0, 1.0, 0.0);
    for _ in 0..media.noise_octaves {
        sum += amplitude * improved_perlin_noise(&media.permutation, q);
        total += amplitude;
        amplitude *= 0.5;
        q = q * 2.0 + DVec3::splat(NOISE_OCTAVE_SHIFT);
    }
    (0.5 + NOISE_CONTRAST * sum / total).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::media::noise_permutation;

    #[test]
    fn noise_is_zero_on_the_lattice_and_bounded_between() {
        let p = noise_permutation(3);
        let mut rng = crate::rng::SplitMix64(9);
        let mut max: f64 = 0.0;
        for _ in 0..20_000 {
            let q = DVec3::new(rng.uniform(-300.0, 300.0), rng.uniform(-300.0, 300.0), rng.uniform(-300.0, 300.0));
            assert_eq!(improved_perlin_noise(&p, q.floor()), 0.0);
            max = max.max(improved_perlin_noise(&p, q).abs());
        }
        // The 12-gradient improved noise stays within about +-1.04
        // (Perlin 2002's gradients have length sqrt(2)); a sampler with a
        // wrong fade or gradient blows past it or stays near 0.
        assert!(max > 0.5 && max < 1.1, "largest |noise| {max}");
    }

    #[test]
    fn noise_is_continuous_across_cells() {
        let p = noise_permutation(4);
        for i in -5..5 {
            let x = i as f64;
            for (y, z) in [(0.3, 0.7), (2.6, -1.2)] {
                let a = improved_perlin_noise(&p, DVec3::new(x - 1e-9, y, z));
                let b = improved_perlin_noise(&p, DVec3::new(x + 1e-9, y, z));
                assert!((a - b).abs() < 1e-7, "jump {a} -> {b} at x = {x}");
            }
        }
    }
}

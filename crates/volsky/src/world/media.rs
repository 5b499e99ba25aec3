//! The frame's media on the CPU, in f64 world coordinates: the fog
//! clusters' pseudo-spheroids drawn from their seeds (the paper's eq. 2),
//! their bounds, the noise field's permutation and the local lights. The GPU's
//! copy (resources::media) and the CPU twin (reference::media) both read it.

use crate::params::media::{Fog, FogVolume, Light};
use crate::rng::SplitMix64;
use glam::DVec3;

pub use crate::constants::SPHEROID_SUPPORT;

/// One pseudo-spheroid of a cluster.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spheroid {
    /// units: m (world)
    pub center: DVec3,
    /// Eq. 1's r. units: m
    pub radius: f64,
    /// Extinction at the centre. units: m^-1
    pub density: f64,
    /// Eq. 1's ratio. units: 1
    pub noise: f64,
    pub albedo: f64,
    pub phase_g: f64,
}

impl Spheroid {
    /// Distance from the centre beyond which the density is 0, whatever
    /// the noise. units: m
    pub fn support_radius(&self) -> f64 {
        SPHEROID_SUPPORT * self.radius * (1.0 + self.noise)
    }
}

/// A cluster's bounding sphere and its spheroids' range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClusterBounds {
    /// units: m (world)
    pub center: DVec3,
    /// units: m
    pub radius: f64,
    pub first: u32,
    pub count: u32,
}

/// An axis-aligned box. units: m (world)
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    pub min: DVec3,
    pub max: DVec3,
}

impl Aabb {
    pub const EMPTY: Aabb = Aabb { min: DVec3::splat(f64::INFINITY), max: DVec3::splat(f64::NEG_INFINITY) };

    pub fn is_empty(&self) -> bool {
        self.min.x > self.max.x
    }

    pub fn union(self, other: Aabb) -> Aabb {
        Aabb { min: self.min.min(other.min), max: self.max.max(other.max) }
    }
}

/// The frame's fog and lights.
#[derive(Debug, Clone, PartialEq)]
pub struct Media {
    pub fog: Fog,
    pub spheroids: Vec<Spheroid>,
    pub clusters: Vec<ClusterBounds>,
    pub volumes: Vec<FogVolume>,
    /// The scene's lights as given (reference::media::LocalLight resolves
    /// their intensity, which needs the channels' photometry).
    pub lights: Vec<Light>,
    /// Box around every cluster and volume (not the height fog, which
    /// has a closed form). units: m (world)
    pub bounds: Aabb,
    /// The noise field's permutation (improved Perlin noise).
    pub permutation: [u32; 256],
}

/// An upper bound on the loop iterations that one step of
/// common::media_scattering's march takes with `counts` (clusters,
/// spheroids, volumes, lights): the fog's density (the cluster, spheroid,
/// volume and noise-octave loops), the march towards the sun through it,
/// and for every light LIGHT_LOOP_ITERATIONS plus the same march. Each
/// iteration counts 2 and each loop 2 more: lavapipe's limiter counts a
/// `continue` as well as the loop's end. Measured there (a march cut
/// short, its steps counted against the CPU twin), with 16 shadow steps:
/// one box of fog, 149 per step (this bound: 310), with one light 284
/// (608); two clusters of 28 spheroids, two volumes and 4 noise octaves,
/// 1 129 (1 438), with two lights 3 449 (4 140).
pub fn loop_iterations_per_step(counts: [usize; 4], noise_octaves: u32, shadow_steps: u32) -> u64 {
    let [clusters, spheroids, volumes, lights] = counts.map(|c| c as u64);
    // Without clusters and volumes the fog is height fog alone, whose
    // depth towards a light or the sun has a closed form: no march.
    let (density, march) = if clusters + volumes == 0 {
        (4, 2)
    } else {
        let density = 2 * (clusters + spheroids + volumes + noise_octaves as u64) + 2 * clusters + 6;
        (density, 2 + shadow_steps as u64 * (density + 2))
    };
    4 + density + march + lights * (LIGHT_LOOP_ITERATIONS + march)
}

/// What one light costs a step of brute force's march on lavapipe's
/// limiter besides its fog march. Measured with airport-dusk's 279
/// lights and no fog (their intensity made negligible, so that a cut
/// march shows as a darker sky than without them): a one-chunk march was
/// cut between 32 and 40 steps, so a step takes between 1 638 and 2 048
/// iterations, 5.9 to 7.3 a light. The earlier 2 + 2 a light (1 126 a
/// step) let chunks of 53 steps run past the limit, and brute force lost
/// the far part of its rays through many lights. units: iterations
pub const LIGHT_LOOP_ITERATIONS: u64 = 8;

/// Steps per chunk of a march whose steps take `per_step` loop iterations,
/// within constants::BRUTE_CHUNK_LOOP_BUDGET (at least 1, at most `steps`).
pub fn chunk_steps(steps: u32, per_step: u64) -> u32 {
    ((crate::constants::BRUTE_CHUNK_LOOP_BUDGET as u64 / per_step.max(1)).max(1) as u32).min(steps)
}

/// Steps of brute force's march per chunk (one dispatch each) through a
/// scene's fog and lights, within constants::BRUTE_CHUNK_LOOP_BUDGET
/// (loop_iterations_per_step, from the counts alone: no spheroid is
/// drawn); `steps` (one chunk) without media.
pub fn brute_chunk_steps(fog: &Fog, lights: &[Light], steps: u32, shadow_steps: u32) -> u32 {
    if !fog.is_present() && lights.is_empty() {
        return steps;
    }
    let spheroids = fog.clusters.iter().map(|k| k.spheroids as usize).sum();
    let counts = [fog.clusters.len(), spheroids, fog.volumes.len(), lights.len()];
    chunk_steps(steps, loop_iterations_per_step(counts, fog.noise_octaves, shadow_steps))
}

/// A standard normal variate (Box-Muller).
fn normal(rng: &mut SplitMix64) -> f64 {
    let u1 = 1.0 - rng.next_f64();
    let u2 = rng.next_f64();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// Eq. 2: a cluster's spheroids, from its seed.
pub fn cluster_spheroids(k: &crate::params::media::FogCluster) -> Vec<Spheroid> {
    let mut rng = SplitMix64(0x0005_eed0_ff09 ^ (k.seed as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15));
    (0..k.spheroids)
        .map(|_| {
            let u = DVec3::new(normal(&mut rng), normal(&mut rng), normal(&mut rng));
            let center = DVec3::from(k.center_m) + DVec3::from(k.offset_mean_m) + DVec3::from(k.offset_std_m) * u;
            Spheroid {
                center,
                radius: k.radius_m / (u.x.abs() + u.y.abs() + 1.0),
                density: k.density_per_m,
                noise: k.noise,
                albedo: k.albedo,
                phase_g: k.phase_g,
            }
        })
        .collect()
}

/// A seeded permutation of 0..256 (Fisher-Yates): improved Perlin noise's
/// hash, which Perlin gives as one fixed random permutation.
pub fn noise_permutation(seed: u32) -> [u32; 256] {
    let mut p: [u32; 256] = std::array::from_fn(|i| i as u32);
    let mut rng = SplitMix64(0x00c0_ffee ^ seed as u64);
    for i in (1..256).rev() {
        let j = (rng.next_u64() % (i as u64 + 1)) as usize;
        p.swap(i, j);
    }
    p
}

impl Media {
    /// The media of a validated scene's fog and lights.
    pub fn new(fog: &Fog, lights: &[Light]) -> Self {
        let mut spheroids = Vec::new();
        let mut clusters = Vec::new();
        let mut bounds = Aabb::EMPTY;
        for k in &fog.clusters {
            let s = cluster_spheroids(k);
            let n = s.len() as f64;
            let center = s.iter().map(|s| s.center).sum::<DVec3>() / n;
            let radius = s.iter().map(|s| (s.center - center).length() + s.support_radius()).fold(0.0, f64::max);
            clusters.push(ClusterBounds { center, radius, first: spheroids.len() as u32, count: s.len() as u32 });
            bounds = bounds.union(Aabb { min: center - DVec3::splat(radius), max: center + DVec3::splat(radius) });
            spheroids.extend(s);
        }
        for v in &fog.volumes {
            let c = DVec3::from(v.center_m);
            let h = DVec3::from(v.half_extent_m);
            bounds = bounds.union(Aabb { min: c - h, max: c + h });
        }
        Self {
            fog: fog.clone(),
            spheroids,
            clusters,
            volumes: fog.volumes.clone(),
            lights: lights.to_vec(),
            bounds,
            permutation: noise_permutation(fog.noise_seed),
        }
    }

    /// Steps of brute force's march per chunk (brute_chunk_steps).
    pub fn brute_chunk_steps(&self, steps: u32, shadow_steps: u32) -> u32 {
        brute_chunk_steps(&self.fog, &self.lights, steps, shadow_steps)
    }

    /// True when there is fog or a light: the frame's volumetric passes
    /// take the media into account.
    pub fn is_present(&self) -> bool {
        self.fog.is_present() || !self.lights.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::media::FogCluster;

    #[test]
    fn the_same_seed_gives_the_same_clusters_and_another_seed_others() {
        let k = FogCluster { spheroids: 64, ..Default::default() };
        assert_eq!(cluster_spheroids(&k), cluster_spheroids(&k));
        let other = cluster_spheroids(&FogCluster { seed: 2, ..k.clone() });
        assert_ne!(cluster_spheroids(&k)[0].center, other[0].center);
    }

    #[test]
    fn spheroid_offsets_have_the_clusters_mean_and_deviation() {
        // 4096 offsets: the sample mean's standard error is beta / 64 and
        // the sample deviation's about beta / 90, so 5 % of beta (over
        // three standard errors of the mean) holds for a correct sampler
        // and fails for a wrong mean or deviation.
        let k = FogCluster {
            center_m: [1000.0, -2000.0, 500.0],
            offset_mean_m: [50.0, -30.0, 10.0],
            offset_std_m: [400.0, 200.0, 30.0],
            spheroids: 256,
            ..Default::default()
        };
        let mut offsets = Vec::new();
        for seed in 0..16 {
            for s in cluster_spheroids(&FogCluster { seed, ..k.clone() }) {
                offsets.push(s.center - DVec3::from(k.center_m));
            }
        }
        let n = offsets.len() as f64;
        let mean = offsets.iter().sum::<DVec3>() / n;
        let var = offsets.iter().map(|o| (*o - mean) * (*o - mean)).sum::<DVec3>() / (n - 1.0);
        let (alpha, beta) = (DVec3::from(k.offset_mean_m), DVec3::from(k.offset_std_m));
        for axis in 0..3 {
            assert!((mean[axis] - alpha[axis]).abs() < 0.05 * beta[axis], "mean {mean} against {alpha}");
            let sd = var[axis].sqrt();
            assert!((sd - beta[axis]).abs() < 0.05 * beta[axis], "deviation {sd} against {}", beta[axis]);
        }
    }

    #[test]
    fn radii_follow_eq_2() {
        let k = FogCluster { spheroids: 32, radius_m: 200.0, ..Default::default() };
        for s in cluster_spheroids(&k) {
            let u = (s.center - DVec3::from(k.center_m)) / DVec3::from(k.offset_std_m);
            let expected = 200.0 / (u.x.abs() + u.y.abs() + 1.0);
            assert!((s.radius - expected).abs() < 1e-9 * expected);
            assert!(s.radius <= 200.0);
        }
    }

    #[test]
    fn the_noise_permutation_is_a_permutation() {
        let mut p = noise_permutation(5).to_vec();
        assert_ne!(p, (0..256).collect::<Vec<u32>>());
        p.sort_unstable();
        assert_eq!(p, (0..256).collect::<Vec<u32>>());
    }
}

//! Twins of shaders/common/multiple_scattering.wgsl and of the passes that
//! build its two tables (atmosphere/multiple_scattering_lut.wgsl and
//! sky_irradiance_lut.wgsl), in f64.

use super::atmosphere::*;
use super::math::{clamp_cosine, get_texture_coord_from_unit_range, get_unit_range_from_texture_coord, safe_sqrt, PI};
use super::single_scattering::{integrate_single_scattering, segment_integral};
use crate::constants::{
    MULTIPLE_SCATTERING_LUT_HEIGHT, MULTIPLE_SCATTERING_LUT_TILES, MULTIPLE_SCATTERING_LUT_WIDTH,
    MULTIPLE_SCATTERING_RINGS, MULTIPLE_SCATTERING_STEPS, SKY_IRRADIANCE_LUT_HEIGHT, SKY_IRRADIANCE_LUT_WIDTH,
    SKY_IRRADIANCE_RINGS, SKY_IRRADIANCE_STEPS,
};
use crate::params::Atmosphere;
use glam::{DVec2, DVec3, DVec4};

/// Twin of WGSL sky_lut_uv: mu_s on a square-root scale either side of 0
/// and the altitude on a square-root scale.
pub fn sky_lut_uv(atm: &Atmosphere, r: f64, mu_s: f64, size: (u32, u32)) -> DVec2 {
    let mu_s = clamp_cosine(mu_s);
    let x_mu_s = 0.5 + 0.5 * mu_s.signum() * mu_s.abs().sqrt();
    let x_r = ((r - atm.bottom_radius_m) / (atm.top_radius_m - atm.bottom_radius_m)).clamp(0.0, 1.0).sqrt();
    DVec2::new(get_texture_coord_from_unit_range(x_mu_s, size.0), get_texture_coord_from_unit_range(x_r, size.1))
}

/// Twin of WGSL get_r_mu_s_from_sky_lut_uv.
pub fn get_r_mu_s_from_sky_lut_uv(atm: &Atmosphere, uv: DVec2, size: (u32, u32)) -> DVec2 {
    let x_mu_s = get_unit_range_from_texture_coord(uv.x, size.0);
    let x_r = get_unit_range_from_texture_coord(uv.y, size.1);
    let m = 2.0 * x_mu_s - 1.0;
    DVec2::new(atm.bottom_radius_m + x_r * x_r * (atm.top_radius_m - atm.bottom_radius_m), clamp_cosine(m * m.abs()))
}

/// The sky irradiance table: row-major rgb texels of `size`.
#[derive(Debug, Clone)]
pub struct SkyTable {
    pub size: (u32, u32),
    pub texels: Vec<DVec3>,
}

/// The texel centres of a table of `size` over (r, mu_s), row-major,
/// each given to `texel` in parallel.
fn build_over_r_mu_s<T: Send>(atm: &Atmosphere, size: (u32, u32), texel: impl Fn(f64, f64) -> T + Sync) -> Vec<T> {
    use rayon::prelude::*;
    (0..size.0 * size.1)
        .into_par_iter()
        .map(|i| {
            let uv =
                DVec2::new(((i % size.0) as f64 + 0.5) / size.0 as f64, ((i / size.0) as f64 + 0.5) / size.1 as f64);
            let rm = get_r_mu_s_from_sky_lut_uv(atm, uv, size);
            texel(rm.x, rm.y)
        })
        .collect()
}

impl SkyTable {
    /// A table the GPU built, read back.
    pub fn from_gpu(size: (u32, u32), texels: &[[f32; 4]]) -> Self {
        Self { size, texels: texels.iter().map(|t| DVec3::new(t[0] as f64, t[1] as f64, t[2] as f64)).collect() }
    }

    /// The table at texture coordinate uv (lut_bilinear).
    pub fn sample(&self, uv: DVec2) -> DVec3 {
        lut_bilinear(&|x, y| self.texels[(y * self.size.0 + x) as usize], uv, self.size)
    }
}

pub const MULTIPLE_SCATTERING_LUT_SIZE: (u32, u32) = (MULTIPLE_SCATTERING_LUT_WIDTH, MULTIPLE_SCATTERING_LUT_HEIGHT);
pub const SKY_IRRADIANCE_LUT_SIZE: (u32, u32) = (SKY_IRRADIANCE_LUT_WIDTH, SKY_IRRADIANCE_LUT_HEIGHT);

/// Rayleigh's phase function's second Legendre coefficient,
/// 2 pi int P_R(mu) P_2(mu) dmu (its zeroth is 1, its first 0, and it has
/// no others): the factor the phase function's convolution puts on a
/// radiance field's l = 2 spherical harmonics (Funk-Hecke).
pub const RAYLEIGH_PHASE_L2: f64 = 0.1;

/// Constants of the real spherical harmonics Y_2^0 = C0 (3 z^2 - 1),
/// Y_2^1 = C1 x z and Y_2^2 = C2 (x^2 - y^2), orthonormal over the sphere.
pub const SH_L2: [f64; 3] = [0.315_391_565_252_520_1, 1.092_548_430_592_079, 0.546_274_215_296_039_5];

/// One texel of the multiple-scattering table, per unit solar irradiance:
/// the isotropic source of every order from the second on per unit
/// scattering coefficient (W m^-2 sr^-1 nm^-1 per m^-1, like Hillaire's
/// Psi_ms), and the second order's anisotropic part per unit Rayleigh
/// scattering coefficient, as the factors on 3 z^2 - 1, x z and
/// 2 x^2 + z^2 - 1 of the view direction (x, y, z) in the frame with z up
/// and x horizontal towards the sun.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MultipleScatteringTexel {
    pub isotropic: DVec3,
    pub rayleigh_l2: [DVec3; 3],
}

impl MultipleScatteringTexel {
    pub const ZERO: Self = Self { isotropic: DVec3::ZERO, rayleigh_l2: [DVec3::ZERO; 3] };

    /// The texel's 12 numbers as the GPU stores them: three rgba tiles,
    /// (iso.rgb, a.r), (a.gb, b.rg), (b.b, c.rgb) with a, b, c the
    /// rayleigh_l2 factors.
    pub fn to_tiles(&self) -> [DVec4; 3] {
        let (i, [a, b, c]) = (self.isotropic, self.rayleigh_l2);
        [DVec4::new(i.x, i.y, i.z, a.x), DVec4::new(a.y, a.z, b.x, b.y), DVec4::new(b.z, c.x, c.y, c.z)]
    }

    pub fn from_tiles(t: [DVec4; 3]) -> Self {
        Self {
            isotropic: t[0].truncate(),
            rayleigh_l2: [
                DVec3::new(t[0].w, t[1].x, t[1].y),
                DVec3::new(t[1].z, t[1].w, t[2].x),
                DVec3::new(t[2].y, t[2].z, t[2].w),
            ],
        }
    }
}

/// The multiple-scattering table over (r, mu_s); on the GPU its three
/// tiles lie side by side along x.
#[derive(Debug, Clone)]
pub struct MultipleScatteringTable {
    pub size: (u32, u32),
    pub texels: Vec<MultipleScatteringTexel>,
}

impl MultipleScatteringTable {
    /// A table the GPU built, read back: MULTIPLE_SCATTERING_LUT_TILES
    /// tiles of `size` side by side, row-major.
    pub fn from_gpu(size: (u32, u32), texels: &[[f32; 4]]) -> Self {
        let width = size.0 * MULTIPLE_SCATTERING_LUT_TILES;
        let load = |x: u32, y: u32, tile: u32| {
            let t = texels[(y * width + tile * size.0 + x) as usize];
            DVec4::new(t[0] as f64, t[1] as f64, t[2] as f64, t[3] as f64)
        };
        let texels = (0..size.0 * size.1)
            .map(|i| {
                let (x, y) = (i % size.0, i / size.0);
                MultipleScatteringTexel::from_tiles([load(x, y, 0), load(x, y, 1), load(x, y, 2)])
            })
            .collect();
        Self { size, texels }
    }

    /// Twin of WGSL multiple_scattering_bilinear: the three tiles at uv
    /// with one set of taps.
    pub fn sample(&self, uv: DVec2) -> MultipleScatteringTexel {
        let t = lut_bilinear_taps(uv, self.size);
        let load = |(x, y): (u32, u32)| self.texels[(y * self.size.0 + x) as usize].to_tiles();
        let (c00, c10, c01, c11) = (load(t.i0), load((t.i1.0, t.i0.1)), load((t.i0.0, t.i1.1)), load(t.i1));
        let tile = |k: usize| c00[k].lerp(c10[k], t.f.x).lerp(c01[k].lerp(c11[k], t.f.x), t.f.y);
        MultipleScatteringTexel::from_tiles([tile(0), tile(1), tile(2)])
    }
}

/// Twin of the multiple_scattering_lut pass's sphere_direction.
pub fn sphere_direction(i: u32) -> DVec3 {
    let n = MULTIPLE_SCATTERING_RINGS;
    let cos_theta = 1.0 - 2.0 * ((i / n) as f64 + 0.5) / n as f64;
    let phi = 2.0 * PI * ((i % n) as f64 + 0.5) / n as f64;
    let sin_theta = safe_sqrt(1.0 - cos_theta * cos_theta);
    DVec3::new(sin_theta * phi.cos(), sin_theta * phi.sin(), cos_theta)
}

/// Twin of the pass's multiple_scattering_ray: (L_1, f') per unit solar
/// irradiance, the sunlight scattered once towards the point from dir
/// (with the phase functions, and the ground's bounce) and the fraction of
/// light of unit radiance that the ray's medium scatters.
pub fn multiple_scattering_ray(
    atm: &Atmosphere,
    lut: &dyn SunTransmittance,
    r: f64,
    dir: DVec3,
    sun: DVec3,
) -> (DVec3, DVec3) {
    let mu = dir.z;
    let hits_ground = ray_intersects_ground(atm, r, mu);
    let t_end = if hits_ground {
        distance_to_bottom_atmosphere_boundary(atm, r, mu)
    } else {
        distance_to_top_atmosphere_boundary(atm, r, mu)
    };
    let dt = t_end / MULTIPLE_SCATTERING_STEPS as f64;
    let nu = dir.dot(sun);
    let (phase_r, phase_m) = (rayleigh_phase_function(nu), mie_phase_function(atm.mie_g, nu));
    let (beta_r, beta_m) = (rgb(atm.rayleigh_scattering), rgb(atm.mie_scattering));
    let (mut l, mut f, mut t) = (DVec3::ZERO, DVec3::ZERO, DVec3::ONE);
    for i in 0..MULTIPLE_SCATTERING_STEPS {
        let p = DVec3::new(0.0, 0.0, r) + dir * ((i as f64 + 0.5) * dt);
        let r_p = p.length();
        let densities = get_layer_densities(atm, r_p - atm.bottom_radius_m);
        let sigma_t = get_extinction(atm, densities);
        let (sigma_r, sigma_m) = (beta_r * densities.x, beta_m * densities.y);
        let w = t * segment_integral(sigma_t, dt);
        l += w * (sigma_r * phase_r + sigma_m * phase_m) * lut.get_transmittance_to_sun(atm, r_p, p.dot(sun) / r_p);
        f += w * (sigma_r + sigma_m);
        let x = -sigma_t * dt;
        t *= DVec3::new(x.x.exp(), x.y.exp(), x.z.exp());
    }
    if hits_ground {
        let ground = DVec3::new(0.0, 0.0, r) + dir * t_end;
        let mu_s = ground.dot(sun) / ground.length();
        l +=
            t * lut.get_transmittance_to_sun(atm, atm.bottom_radius_m, mu_s) * (mu_s.max(0.0) * atm.ground_albedo / PI);
    }
    (l, f)
}

/// Twin of the multiple_scattering_lut pass: each texel from
/// MULTIPLE_SCATTERING_RINGS^2 rays spread evenly over the sphere.
pub fn build_multiple_scattering_table(atm: &Atmosphere, lut: &dyn SunTransmittance) -> MultipleScatteringTable {
    let size = MULTIPLE_SCATTERING_LUT_SIZE;
    let texels = build_over_r_mu_s(atm, size, |r, mu_s| {
        let sun = DVec3::new(safe_sqrt(1.0 - mu_s * mu_s), 0.0, mu_s);
        let n = MULTIPLE_SCATTERING_RINGS * MULTIPLE_SCATTERING_RINGS;
        let (mut mean, mut f_ms, mut l2) = (DVec3::ZERO, DVec3::ZERO, [DVec3::ZERO; 3]);
        for i in 0..n {
            let d = sphere_direction(i);
            let (l, f) = multiple_scattering_ray(atm, lut, r, d, sun);
            mean += l;
            f_ms += f;
            l2[0] += l * (3.0 * d.z * d.z - 1.0);
            l2[1] += l * (d.x * d.z);
            l2[2] += l * (d.x * d.x - d.y * d.y);
        }
        // Means over the sphere; the shapes' times 4 pi, the harmonics'
        // constants squared and Rayleigh's 1/10 (twin of the pass's k).
        let per_direction = 1.0 / n as f64;
        let k = 4.0 * PI * per_direction * RAYLEIGH_PHASE_L2;
        MultipleScatteringTexel {
            isotropic: mean * per_direction / (DVec3::ONE - f_ms * per_direction).max(DVec3::splat(1e-3)),
            rayleigh_l2: [0, 1, 2].map(|m| l2[m] * (k * SH_L2[m] * SH_L2[m])),
        }
    });
    MultipleScatteringTable { size, texels }
}

/// The sun's transmittance from one table and multiple scattering from
/// another: what the sky irradiance pass binds while it builds its table.
struct SunAndMultipleScattering<'a> {
    lut: &'a dyn SunTransmittance,
    ms: &'a MultipleScatteringTable,
}

impl SunTransmittance for SunAndMultipleScattering<'_> {
    fn get_transmittance_to_sun(&self, atm: &Atmosphere, r: f64, mu_s: f64) -> DVec3 {
        self.lut.get_transmittance_to_sun(atm, r, mu_s)
    }

    fn get_multiple_scattering(&self, atm: &Atmosphere, r: f64, mu_s: f64) -> MultipleScatteringTexel {
        get_multiple_scattering(atm, self.ms, r, mu_s)
    }

    fn get_sky_irradiance(&self, _: &Atmosphere, _: f64, _: f64) -> DVec3 {
        DVec3::ZERO
    }
}

/// Twin of the sky_irradiance_lut pass: horizontal sky irradiance, W m^-2
/// nm^-1, the sky along each ray from integrate_single_scattering.
pub fn build_sky_irradiance_table(
    atm: &Atmosphere,
    lut: &dyn SunTransmittance,
    ms: &MultipleScatteringTable,
) -> SkyTable {
    let sources = SunAndMultipleScattering { lut, ms };
    let texels = build_over_r_mu_s(atm, SKY_IRRADIANCE_LUT_SIZE, |r, mu_s| {
        let sun = DVec3::new(safe_sqrt(1.0 - mu_s * mu_s), 0.0, mu_s);
        let n = SKY_IRRADIANCE_RINGS;
        let mut e = DVec3::ZERO;
        for i in 0..n * n {
            let cos_theta = ((i / n) as f64 + 0.5) / n as f64;
            let phi = 2.0 * PI * ((i % n) as f64 + 0.5) / n as f64;
            let sin_theta = safe_sqrt(1.0 - cos_theta * cos_theta);
            let dir = DVec3::new(sin_theta * phi.cos(), sin_theta * phi.sin(), cos_theta);
            let t_end = distance_to_top_atmosphere_boundary(atm, r, cos_theta);
            let origin = DVec3::new(0.0, 0.0, r);
            let sky = integrate_single_scattering(
                atm,
                &sources,
                DVec3::ZERO,
                sun,
                origin,
                dir,
                0.0,
                t_end,
                SKY_IRRADIANCE_STEPS,
                &|_| 1.0,
            );
            e += sky.inscatter * (cos_theta * 2.0 * PI / (n * n) as f64);
        }
        e
    });
    SkyTable { size: SKY_IRRADIANCE_LUT_SIZE, texels }
}

/// The optical depth table with the two tables built from it: what the GPU
/// frame binds, on the CPU. As a SunTransmittance it gives the CPU twins
/// multiple scattering and sky light.
#[derive(Debug, Clone)]
pub struct AtmosphereTables {
    pub optical_depth: OpticalDepthTable,
    pub multiple_scattering: MultipleScatteringTable,
    pub sky_irradiance: SkyTable,
}

impl AtmosphereTables {
    /// All three tables built on the CPU.
    pub fn build(atm: &Atmosphere) -> Self {
        let optical_depth = OpticalDepthTable::build(atm);
        let multiple_scattering = build_multiple_scattering_table(atm, &optical_depth);
        let sky_irradiance = build_sky_irradiance_table(atm, &optical_depth, &multiple_scattering);
        Self { optical_depth, multiple_scattering, sky_irradiance }
    }

    /// The three tables the GPU built, read back (OpticalDepthLut and SkyLuts).
    pub fn from_gpu(optical_depth: &[[f32; 4]], multiple_scattering: &[[f32; 4]], sky_irradiance: &[[f32; 4]]) -> Self {
        Self {
            optical_depth: OpticalDepthTable::from_gpu(optical_depth),
            multiple_scattering: MultipleScatteringTable::from_gpu(MULTIPLE_SCATTERING_LUT_SIZE, multiple_scattering),
            sky_irradiance: SkyTable::from_gpu(SKY_IRRADIANCE_LUT_SIZE, sky_irradiance),
        }
    }
}

impl SunTransmittance for AtmosphereTables {
    fn get_transmittance_to_sun(&self, atm: &Atmosphere, r: f64, mu_s: f64) -> DVec3 {
        get_transmittance_to_sun(atm, &self.optical_depth, r, mu_s)
    }

    fn get_multiple_scattering(&self, atm: &Atmosphere, r: f64, mu_s: f64) -> MultipleScatteringTexel {
        get_multiple_scattering(atm, &self.multiple_scattering, r, mu_s)
    }

    fn get_sky_irradiance(&self, atm: &Atmosphere, r: f64, mu_s: f64) -> DVec3 {
        get_sky_irradiance(atm, &self.sky_irradiance, r, mu_s)
    }
}

/// Twin of WGSL get_multiple_scattering: the table's texel at (r, mu_s)
/// times E_sun, zero with multiple scattering off.
pub fn get_multiple_scattering(
    atm: &Atmosphere,
    table: &MultipleScatteringTable,
    r: f64,
    mu_s: f64,
) -> MultipleScatteringTexel {
    if !atm.multiple_scattering {
        return MultipleScatteringTexel::ZERO;
    }
    let e = rgb(atm.solar_irradiance);
    let t = table.sample(sky_lut_uv(atm, r, mu_s, table.size));
    MultipleScatteringTexel { isotropic: e * t.isotropic, rayleigh_l2: t.rayleigh_l2.map(|c| e * c) }
}

/// Twin of WGSL multiple_scattering_in_scattering: the source per metre of
/// light scattered twice or more towards -dir at a point (offset to_p from
/// the planet centre).
pub fn multiple_scattering_in_scattering(
    atm: &Atmosphere,
    lut: &dyn SunTransmittance,
    to_p: DVec3,
    densities: DVec3,
    sun_direction: DVec3,
    dir: DVec3,
) -> DVec3 {
    MultipleScatteringPerUnit::at(atm, lut, to_p, sun_direction, dir).source(atm, densities)
}

/// Twin of WGSL MultipleScatteringPerUnit: multiple_scattering_in_scattering
/// per unit scattering coefficient at a point, for one view direction; the
/// source is max(sigma_s_M mie + sigma_s_R rayleigh, 0). The far march reads
/// it at each `FAR_MS_STRIDE` steps' ends and middle and interpolates it
/// between (far::march).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MultipleScatteringPerUnit {
    /// units: W m^-2 sr^-1 nm^-1 per m^-1
    pub mie: DVec3,
    /// units: W m^-2 sr^-1 nm^-1 per m^-1
    pub rayleigh: DVec3,
}

impl MultipleScatteringPerUnit {
    /// Twin of WGSL multiple_scattering_per_unit, at offset to_p from the
    /// planet centre.
    pub fn at(atm: &Atmosphere, lut: &dyn SunTransmittance, to_p: DVec3, sun_direction: DVec3, dir: DVec3) -> Self {
        let r = to_p.length();
        let (mu_s, z) = (to_p.dot(sun_direction) / r, to_p.dot(dir) / r);
        let ms = lut.get_multiple_scattering(atm, r, mu_s);
        let aniso = rayleigh_l2_shape(ms.rayleigh_l2, z, view_towards_sun(dir.dot(sun_direction), z, mu_s));
        Self { mie: ms.isotropic, rayleigh: ms.isotropic + aniso }
    }

    /// The parabola through p[0], p[1] and p[2] at w = 0, 1/2 and 1, at w
    /// (twin of the far march's interpolation in far_march.wgsl).
    pub fn quadratic(p: [Self; 3], w: f64) -> Self {
        let q = [2.0 * (w - 0.5) * (w - 1.0), -4.0 * w * (w - 1.0), 2.0 * w * (w - 0.5)];
        Self {
            mie: p[0].mie * q[0] + p[1].mie * q[1] + p[2].mie * q[2],
            rayleigh: p[0].rayleigh * q[0] + p[1].rayleigh * q[1] + p[2].rayleigh * q[2],
        }
    }

    /// Twin of WGSL multiple_scattering_from_per_unit: the source per metre
    /// at layer densities `densities`. units: W m^-2 sr^-1 nm^-1 m^-1
    pub fn source(self, atm: &Atmosphere, densities: DVec3) -> DVec3 {
        (rgb(atm.mie_scattering) * densities.y * self.mie + rgb(atm.rayleigh_scattering) * densities.x * self.rayleigh)
            .max(DVec3::ZERO)
    }
}

/// Twin of WGSL AirSource: the air at a point as a source.
#[derive(Debug, Clone, Copy)]
pub struct AirSource {
    /// In-scattered radiance per metre. units: W m^-2 sr^-1 nm^-1 m^-1
    pub j: DVec3,
    /// units: 1/m
    pub sigma_t: DVec3,
}

/// Twin of WGSL air_source: the radiance the air at a point (offset to_p
/// from the planet centre) scatters towards -dir per metre, the sun's
/// single scattering times its visibility plus multiple scattering, and
/// its extinction.
pub fn air_source(
    atm: &Atmosphere,
    lut: &dyn SunTransmittance,
    to_p: DVec3,
    sun_direction: DVec3,
    dir: DVec3,
    visibility: f64,
) -> AirSource {
    let densities = get_layer_densities(atm, to_p.length() - atm.bottom_radius_m);
    let nu = dir.dot(sun_direction);
    let sun = super::single_scattering::sun_in_scattering(
        atm,
        lut,
        to_p,
        densities,
        sun_direction,
        rayleigh_phase_function(nu),
        mie_phase_function(atm.mie_g, nu),
    );
    AirSource {
        j: visibility * sun + multiple_scattering_in_scattering(atm, lut, to_p, densities, sun_direction, dir),
        sigma_t: get_extinction(atm, densities),
    }
}

/// Twin of WGSL view_towards_sun: the view direction's component along the
/// horizontal towards the sun, from nu = dir . sun, its vertical component
/// z and mu_s; 0 when the sun is at the zenith or the nadir, where the
/// table's texel is symmetric about the vertical.
pub fn view_towards_sun(nu: f64, z: f64, mu_s: f64) -> f64 {
    let s2 = 1.0 - mu_s * mu_s;
    if s2 > 1e-6 {
        ((nu - z * mu_s) / s2.sqrt()).clamp(-1.0, 1.0)
    } else {
        0.0
    }
}

/// Twin of WGSL rayleigh_l2_shape: the anisotropic part of the second order
/// per unit Rayleigh scattering coefficient, for the view direction (x, ., z).
pub fn rayleigh_l2_shape(c: [DVec3; 3], z: f64, x: f64) -> DVec3 {
    c[0] * (3.0 * z * z - 1.0) + c[1] * (x * z) + c[2] * (2.0 * x * x + z * z - 1.0)
}

/// Twin of WGSL get_sky_irradiance.
pub fn get_sky_irradiance(atm: &Atmosphere, table: &SkyTable, r: f64, mu_s: f64) -> DVec3 {
    table.sample(sky_lut_uv(atm, r, mu_s, table.size))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The tables' texel centres map back to themselves.
    #[test]
    fn sky_lut_mapping_round_trips() {
        let atm = Atmosphere::default();
        for size in [MULTIPLE_SCATTERING_LUT_SIZE, SKY_IRRADIANCE_LUT_SIZE] {
            for (x, y) in [(0, 0), (size.0 - 1, size.1 - 1), (size.0 / 3, size.1 / 2)] {
                let uv = DVec2::new((x as f64 + 0.5) / size.0 as f64, (y as f64 + 0.5) / size.1 as f64);
                let rm = get_r_mu_s_from_sky_lut_uv(&atm, uv, size);
                let back = sky_lut_uv(&atm, rm.x, rm.y, size);
                assert!((back - uv).abs().max_element() < 1e-12, "{size:?} ({x}, {y}): {uv} -> {back}");
            }
        }
    }

    /// The sphere's directions cover it evenly: they sum to zero, and the
    /// mean of z^2 is a third, as over the sphere.
    #[test]
    fn sphere_directions_are_even() {
        let n = MULTIPLE_SCATTERING_RINGS * MULTIPLE_SCATTERING_RINGS;
        let dirs: Vec<DVec3> = (0..n).map(sphere_direction).collect();
        let sum: DVec3 = dirs.iter().sum();
        assert!(sum.length() < 1e-9, "{sum}");
        let z2 = dirs.iter().map(|d| d.z * d.z).sum::<f64>() / n as f64;
        assert!((z2 - 1.0 / 3.0).abs() < 0.01, "{z2}");
        assert!(dirs.iter().all(|d| (d.length() - 1.0).abs() < 1e-12));
    }
}

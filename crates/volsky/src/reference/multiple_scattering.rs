//! Twins of shaders/common/multiple_scattering.wgsl and of the passes that
//! build its two tables (atmosphere/multiple_scattering_lut.wgsl and
//! sky_irradiance_lut.wgsl), in f64.

use super::atmosphere::*;
use super::math::{clamp_cosine, get_texture_coord_from_unit_range, get_unit_range_from_texture_coord, safe_sqrt, PI};
use super::single_scattering::{integrate_single_scattering, segment_integral};
use crate::atmosphere::{
    MULTIPLE_SCATTERING_LUT_HEIGHT, MULTIPLE_SCATTERING_LUT_WIDTH, MULTIPLE_SCATTERING_RINGS,
    MULTIPLE_SCATTERING_STEPS, SKY_IRRADIANCE_LUT_HEIGHT, SKY_IRRADIANCE_LUT_WIDTH, SKY_IRRADIANCE_RINGS,
    SKY_IRRADIANCE_STEPS,
};
use crate::params::Atmosphere;
use glam::{DVec2, DVec3};

pub fn sky_lut_uv(atm: &Atmosphere, r: f64, mu_s: f64, size: (u32, u32)) -> DVec2 {
    let x_mu_s = (0.5 + 0.5 * mu_s).clamp(0.0, 1.0);
    let x_r = ((r - atm.bottom_radius_m) / (atm.top_radius_m - atm.bottom_radius_m)).clamp(0.0, 1.0);
    DVec2::new(get_texture_coord_from_unit_range(x_mu_s, size.0), get_texture_coord_from_unit_range(x_r, size.1))
}

pub fn get_r_mu_s_from_sky_lut_uv(atm: &Atmosphere, uv: DVec2, size: (u32, u32)) -> DVec2 {
    let x_mu_s = get_unit_range_from_texture_coord(uv.x, size.0);
    let x_r = get_unit_range_from_texture_coord(uv.y, size.1);
    DVec2::new(atm.bottom_radius_m + x_r * (atm.top_radius_m - atm.bottom_radius_m), clamp_cosine(2.0 * x_mu_s - 1.0))
}

/// One of the two small tables: row-major rgb texels of `size`.
#[derive(Debug, Clone)]
pub struct SkyTable {
    pub size: (u32, u32),
    pub texels: Vec<DVec3>,
}

impl SkyTable {
    /// A table the GPU built, read back.
    pub fn from_gpu(size: (u32, u32), texels: &[[f32; 4]]) -> Self {
        Self { size, texels: texels.iter().map(|t| DVec3::new(t[0] as f64, t[1] as f64, t[2] as f64)).collect() }
    }

    fn build(atm: &Atmosphere, size: (u32, u32), texel: impl Fn(f64, f64) -> DVec3 + Sync) -> Self {
        use rayon::prelude::*;
        let texels = (0..size.0 * size.1)
            .into_par_iter()
            .map(|i| {
                let uv = DVec2::new(
                    ((i % size.0) as f64 + 0.5) / size.0 as f64,
                    ((i / size.0) as f64 + 0.5) / size.1 as f64,
                );
                let rm = get_r_mu_s_from_sky_lut_uv(atm, uv, size);
                texel(rm.x, rm.y)
            })
            .collect();
        Self { size, texels }
    }

    /// The table at texture coordinate uv (lut_bilinear).
    pub fn sample(&self, uv: DVec2) -> DVec3 {
        lut_bilinear(&|x, y| self.texels[(y * self.size.0 + x) as usize], uv, self.size)
    }
}

pub const MULTIPLE_SCATTERING_LUT_SIZE: (u32, u32) = (MULTIPLE_SCATTERING_LUT_WIDTH, MULTIPLE_SCATTERING_LUT_HEIGHT);
pub const SKY_IRRADIANCE_LUT_SIZE: (u32, u32) = (SKY_IRRADIANCE_LUT_WIDTH, SKY_IRRADIANCE_LUT_HEIGHT);

/// Twin of the multiple_scattering_lut pass's sphere_direction.
pub fn sphere_direction(i: u32) -> DVec3 {
    let n = MULTIPLE_SCATTERING_RINGS;
    let cos_theta = 1.0 - 2.0 * ((i / n) as f64 + 0.5) / n as f64;
    let phi = 2.0 * PI * ((i % n) as f64 + 0.5) / n as f64;
    let sin_theta = safe_sqrt(1.0 - cos_theta * cos_theta);
    DVec3::new(sin_theta * phi.cos(), sin_theta * phi.sin(), cos_theta)
}

/// Twin of the pass's multiple_scattering_ray: (L', f') per unit solar irradiance.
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
    let isotropic = 1.0 / (4.0 * PI);
    let (beta_r, beta_m) = (rgb(atm.rayleigh_scattering), rgb(atm.mie_scattering));
    let (mut l, mut f, mut t) = (DVec3::ZERO, DVec3::ZERO, DVec3::ONE);
    for i in 0..MULTIPLE_SCATTERING_STEPS {
        let p = DVec3::new(0.0, 0.0, r) + dir * ((i as f64 + 0.5) * dt);
        let r_p = p.length();
        let densities = get_layer_densities(atm, r_p - atm.bottom_radius_m);
        let sigma_t = get_extinction(atm, densities);
        let sigma_s = beta_r * densities.x + beta_m * densities.y;
        let w = t * sigma_s * segment_integral(sigma_t, dt);
        l += w * isotropic * lut.get_transmittance_to_sun(atm, r_p, p.dot(sun) / r_p);
        f += w;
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

/// Twin of the multiple_scattering_lut pass: Psi_ms per unit solar irradiance.
pub fn build_multiple_scattering_table(atm: &Atmosphere, lut: &dyn SunTransmittance) -> SkyTable {
    SkyTable::build(atm, MULTIPLE_SCATTERING_LUT_SIZE, |r, mu_s| {
        let sun = DVec3::new(safe_sqrt(1.0 - mu_s * mu_s), 0.0, mu_s);
        let n = MULTIPLE_SCATTERING_RINGS * MULTIPLE_SCATTERING_RINGS;
        let (mut l2, mut f_ms) = (DVec3::ZERO, DVec3::ZERO);
        for i in 0..n {
            let (l, f) = multiple_scattering_ray(atm, lut, r, sphere_direction(i), sun);
            l2 += l / n as f64;
            f_ms += f / n as f64;
        }
        l2 / (DVec3::ONE - f_ms).max(DVec3::splat(1e-3))
    })
}

/// The sun's transmittance from one table and multiple scattering from
/// another: what the sky irradiance pass binds while it builds its table.
struct SunAndMultipleScattering<'a> {
    lut: &'a dyn SunTransmittance,
    ms: &'a SkyTable,
}

impl SunTransmittance for SunAndMultipleScattering<'_> {
    fn get_transmittance_to_sun(&self, atm: &Atmosphere, r: f64, mu_s: f64) -> DVec3 {
        self.lut.get_transmittance_to_sun(atm, r, mu_s)
    }

    fn get_multiple_scattering(&self, atm: &Atmosphere, r: f64, mu_s: f64) -> DVec3 {
        get_multiple_scattering(atm, self.ms, r, mu_s)
    }

    fn get_sky_irradiance(&self, _: &Atmosphere, _: f64, _: f64) -> DVec3 {
        DVec3::ZERO
    }
}

/// Twin of the sky_irradiance_lut pass: horizontal sky irradiance, W m^-2
/// nm^-1, the sky along each ray from integrate_single_scattering.
pub fn build_sky_irradiance_table(atm: &Atmosphere, lut: &dyn SunTransmittance, ms: &SkyTable) -> SkyTable {
    let sources = SunAndMultipleScattering { lut, ms };
    SkyTable::build(atm, SKY_IRRADIANCE_LUT_SIZE, |r, mu_s| {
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
    })
}

/// The optical depth table with the two tables built from it: what the GPU
/// frame binds, on the CPU. As a SunTransmittance it gives the CPU twins
/// multiple scattering and sky light.
#[derive(Debug, Clone)]
pub struct AtmosphereTables {
    pub optical_depth: OpticalDepthTable,
    pub multiple_scattering: SkyTable,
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
            multiple_scattering: SkyTable::from_gpu(MULTIPLE_SCATTERING_LUT_SIZE, multiple_scattering),
            sky_irradiance: SkyTable::from_gpu(SKY_IRRADIANCE_LUT_SIZE, sky_irradiance),
        }
    }
}

impl SunTransmittance for AtmosphereTables {
    fn get_transmittance_to_sun(&self, atm: &Atmosphere, r: f64, mu_s: f64) -> DVec3 {
        get_transmittance_to_sun(atm, &self.optical_depth, r, mu_s)
    }

    fn get_multiple_scattering(&self, atm: &Atmosphere, r: f64, mu_s: f64) -> DVec3 {
        get_multiple_scattering(atm, &self.multiple_scattering, r, mu_s)
    }

    fn get_sky_irradiance(&self, atm: &Atmosphere, r: f64, mu_s: f64) -> DVec3 {
        get_sky_irradiance(atm, &self.sky_irradiance, r, mu_s)
    }
}

/// Twin of WGSL get_multiple_scattering: E_sun Psi_ms, zero with multiple
/// scattering off.
pub fn get_multiple_scattering(atm: &Atmosphere, table: &SkyTable, r: f64, mu_s: f64) -> DVec3 {
    if !atm.multiple_scattering {
        return DVec3::ZERO;
    }
    rgb(atm.solar_irradiance) * table.sample(sky_lut_uv(atm, r, mu_s, table.size))
}

/// Twin of WGSL multiple_scattering_in_scattering.
pub fn multiple_scattering_in_scattering(
    atm: &Atmosphere,
    lut: &dyn SunTransmittance,
    to_p: DVec3,
    densities: DVec3,
    sun_direction: DVec3,
) -> DVec3 {
    let r = to_p.length();
    let sigma_s = rgb(atm.rayleigh_scattering) * densities.x + rgb(atm.mie_scattering) * densities.y;
    sigma_s * lut.get_multiple_scattering(atm, r, to_p.dot(sun_direction) / r)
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

//! Twins of shaders/common/sky_view.wgsl and far/sky_view_lut.wgsl: the
//! per-frame sky-view table (Hillaire 2020, section 5.3) that serves the
//! sky rays no terrain shadow can reach (`FarSetup::sky_view`).

pub use crate::constants::{SKY_VIEW_HORIZON_MARGIN, SKY_VIEW_LUT_HEIGHT, SKY_VIEW_LUT_WIDTH, SKY_VIEW_STEPS};
use crate::params::Atmosphere;
use crate::reference::atmosphere::SunTransmittance;
use crate::reference::math::{get_texture_coord_from_unit_range, get_unit_range_from_texture_coord};
use crate::reference::single_scattering::integrate_sky_ray;
use glam::{DVec2, DVec3};
use std::f64::consts::PI;

/// The camera's local frame (WGSL SkyViewFrame, which gets it through
/// FarParams).
#[derive(Debug, Clone, Copy)]
pub struct SkyViewFrame {
    pub up: DVec3,
    pub towards_sun: DVec3,
    pub side: DVec3,
    /// Zenith angle of the table's lowest row, SKY_VIEW_HORIZON_MARGIN above
    /// the planet's horizon. units: rad
    pub horizon_zenith: f64,
}

/// The frame at the camera (camera-relative planet centre): a sun at the
/// zenith has no azimuth, and any horizontal will do.
pub fn sky_view_frame(atm: &Atmosphere, planet_center: DVec3, sun_direction: DVec3) -> SkyViewFrame {
    let r = planet_center.length();
    let up = -planet_center / r;
    let flat_sun = sun_direction - up * sun_direction.dot(up);
    let fallback = if up.x.abs() > 0.9 { DVec3::Y } else { DVec3::X };
    let horizontal = if flat_sun.length_squared() < 1e-10 { fallback - up * fallback.dot(up) } else { flat_sun };
    let towards_sun = horizontal.normalize();
    SkyViewFrame {
        up,
        towards_sun,
        side: up.cross(towards_sun),
        horizon_zenith: PI - (atm.bottom_radius_m / r).min(1.0).asin() - SKY_VIEW_HORIZON_MARGIN,
    }
}

/// Twin: WGSL sky_view_uv.
pub fn sky_view_uv(f: &SkyViewFrame, dir: DVec3) -> DVec2 {
    let theta = dir.dot(f.up).clamp(-1.0, 1.0).acos();
    let phi = dir.dot(f.side).abs().atan2(dir.dot(f.towards_sun));
    let x_phi = (phi / PI).clamp(0.0, 1.0);
    let x_elevation = ((f.horizon_zenith - theta) / f.horizon_zenith).clamp(0.0, 1.0).sqrt();
    DVec2::new(
        get_texture_coord_from_unit_range(x_phi, SKY_VIEW_LUT_WIDTH),
        get_texture_coord_from_unit_range(x_elevation, SKY_VIEW_LUT_HEIGHT),
    )
}

/// Twin: WGSL get_direction_from_sky_view_uv.
pub fn get_direction_from_sky_view_uv(f: &SkyViewFrame, uv: DVec2) -> DVec3 {
    let phi = PI * get_unit_range_from_texture_coord(uv.x, SKY_VIEW_LUT_WIDTH);
    let x_elevation = get_unit_range_from_texture_coord(uv.y, SKY_VIEW_LUT_HEIGHT);
    let theta = f.horizon_zenith * (1.0 - x_elevation * x_elevation);
    let horizontal = f.towards_sun * phi.cos() + f.side * phi.sin();
    (f.up * theta.cos() + horizontal * theta.sin()).normalize()
}

/// Texture coordinates of texel (i, j)'s centre.
pub fn sky_view_texel_uv(i: u32, j: u32) -> DVec2 {
    DVec2::new((i as f64 + 0.5) / SKY_VIEW_LUT_WIDTH as f64, (j as f64 + 0.5) / SKY_VIEW_LUT_HEIGHT as f64)
}

/// The table's texel (i, j): the unshadowed sky along its direction from
/// the camera (camera-relative planet centre), SKY_VIEW_STEPS equal steps.
/// Twin of far/sky_view_lut.wgsl (start distance 0).
/// units: W m^-2 sr^-1 nm^-1
pub fn sky_view_texel(
    atm: &Atmosphere,
    tables: &dyn SunTransmittance,
    planet_center: DVec3,
    sun_direction: DVec3,
    (i, j): (u32, u32),
) -> DVec3 {
    let steps = SKY_VIEW_STEPS;
    let f = sky_view_frame(atm, planet_center, sun_direction);
    let dir = get_direction_from_sky_view_uv(&f, sky_view_texel_uv(i, j));
    integrate_sky_ray(atm, tables, planet_center, sun_direction, dir, steps).inscatter
}

#[cfg(test)]
mod tests {
    use super::*;

    /// uv and direction invert each other over the sky above the horizon;
    /// the horizon is row 0's centre, the zenith the last row's, the sun's
    /// azimuth column 0's; the sky is symmetric about the sun's plane.
    #[test]
    fn sky_view_mapping_inverts_and_keeps_the_horizon() {
        let atm = Atmosphere::default();
        let planet_center = DVec3::new(0.0, 0.0, -(atm.bottom_radius_m + 9_000.0));
        let sun = DVec3::new(0.3, 0.5, 0.2).normalize();
        let f = sky_view_frame(&atm, planet_center, sun);
        for i in 0..SKY_VIEW_LUT_WIDTH {
            for j in 0..SKY_VIEW_LUT_HEIGHT {
                let uv = sky_view_texel_uv(i, j);
                let dir = get_direction_from_sky_view_uv(&f, uv);
                let back = sky_view_uv(&f, dir);
                // The last row is the zenith, where the azimuth is undefined.
                let error = if j + 1 == SKY_VIEW_LUT_HEIGHT { (back.y - uv.y).abs() } else { (back - uv).length() };
                assert!(error < 1e-9, "texel {i} {j}: {back:?} vs {uv:?}");
            }
        }
        let horizon = get_direction_from_sky_view_uv(&f, sky_view_texel_uv(SKY_VIEW_LUT_WIDTH / 2, 0));
        assert!((horizon.dot(f.up).acos() - f.horizon_zenith).abs() < 1e-12);
        let zenith =
            get_direction_from_sky_view_uv(&f, sky_view_texel_uv(SKY_VIEW_LUT_WIDTH / 2, SKY_VIEW_LUT_HEIGHT - 1));
        assert!((zenith.dot(f.up) - 1.0).abs() < 1e-12);
        let toward = get_direction_from_sky_view_uv(&f, sky_view_texel_uv(0, 90));
        assert!(toward.dot(f.side).abs() < 1e-12 && toward.dot(f.towards_sun) > 0.0);
        let d = DVec3::new(0.2, -0.7, 0.4).normalize();
        let mirrored = d - 2.0 * d.dot(f.side) * f.side;
        assert!((sky_view_uv(&f, d) - sky_view_uv(&f, mirrored)).length() < 1e-12);
    }
}

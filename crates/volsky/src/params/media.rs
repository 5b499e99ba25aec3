//! Tier 1, the near level's physical data: fog (the paper's IPMDE media) and
//! local lights. world::media turns these into the frame's media: the
//! clusters' spheroids drawn from their seeds, lights in radiant intensity.
//!
//! Fog is grey: every component has one extinction coefficient for the
//! three channels, an albedo (sigma_s = albedo sigma_t) and a
//! Henyey-Greenstein g. Where components overlap, their extinctions and
//! scatterings add, and the fog's phase function is one Henyey-Greenstein
//! lobe with the scattering-weighted mean g (as froxel renderers store it,
//! Hillaire 2015); brute force and the near level both use that model. The
//! atmosphere's Rayleigh, Mie and ozone are added on top.

use super::{check_range, check_range_u32, check_rgb, err};
use crate::error::ParamError;
use serde::{Deserialize, Serialize};

/// Most fog clusters in a scene.
pub const MAX_FOG_CLUSTERS: usize = 64;
/// Most spheroids in one cluster.
pub const MAX_SPHEROIDS_PER_CLUSTER: u32 = 256;
/// Most fog volumes in a scene.
pub const MAX_FOG_VOLUMES: usize = 64;
/// Most local lights in a scene.
pub const MAX_LIGHTS: usize = 1024;
/// Spot lights with a shadow map at most (one tile each of the frame's
/// spot shadow atlas).
pub const MAX_SHADOWED_SPOTS: usize = 8;
/// A shadowed spot's outer cone at most: its shadow map is a perspective
/// view of twice that angle. units: deg
pub const MAX_SHADOWED_CONE_DEG: f64 = 75.0;

/// Fog: exponential height fog, pseudo-spheroid clusters and volumes, with
/// one noise field (improved Perlin noise, drifting with the wind) shared by
/// the clusters and volumes that ask for it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Fog {
    /// Height fog's extinction at base_height_m and below; 0 = no height
    /// fog. units: m^-1
    pub density_per_m: f64,
    /// Altitude above the planet's sphere (sea level) under which height
    /// fog is uniform. units: m
    pub base_height_m: f64,
    /// Height over which height fog's density falls by e above the base. units: m
    pub scale_height_m: f64,
    /// Height fog's single-scattering albedo. units: 1
    pub albedo: f64,
    /// Height fog's Henyey-Greenstein asymmetry. units: 1
    pub phase_g: f64,
    /// Size of the noise field's largest features (its first octave's
    /// period). units: m
    pub noise_scale_m: f64,
    /// Octaves of the noise field, each twice the frequency and half the
    /// amplitude of the one before.
    pub noise_octaves: u32,
    /// Seed of the noise field's permutation.
    pub noise_seed: u32,
    /// Wind: the noise field moves with it, so fog drifts with time_s. units: m s^-1
    pub wind_m_per_s: [f64; 3],
    /// Time at which the frame is rendered (the CLI's --time-s). units: s
    pub time_s: f64,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub clusters: Vec<FogCluster>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub volumes: Vec<FogVolume>,
}

impl Default for Fog {
    fn default() -> Self {
        Self {
            density_per_m: 0.0,
            base_height_m: 0.0,
            scale_height_m: 100.0,
            albedo: 0.9,
            phase_g: 0.3,
            noise_scale_m: 400.0,
            noise_octaves: 4,
            noise_seed: 1,
            wind_m_per_s: [0.0; 3],
            time_s: 0.0,
            clusters: Vec::new(),
            volumes: Vec::new(),
        }
    }
}

/// A cluster of pseudo-spheroids (the paper's eq. 2): spheroid i sits at
/// M + alpha + beta u_i with u_i standard normal per axis, has radius
/// R_i = epsilon / (|u_x| + |u_y| + 1), so that the spheroids near the
/// centre are large and those at the edge small (detail at the fog's
/// boundary), and density_per_m phi_i(p) with phi_i eq. 1's falloff.
/// The paper writes the radius with the position's x and y; taken in
/// metres that would shrink every cluster with its distance from the
/// origin, so volsky reads them as the standardised offsets u.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FogCluster {
    /// M, the cluster's centre. units: m (world)
    pub center_m: [f64; 3],
    /// alpha, the mean of the spheroids' offsets from the centre, per axis. units: m
    pub offset_mean_m: [f64; 3],
    /// beta, the standard deviation of the offsets, per axis. units: m
    pub offset_std_m: [f64; 3],
    /// Number of spheroids.
    pub spheroids: u32,
    /// epsilon, the largest spheroid's radius (eq. 1's r at the centre). units: m
    pub radius_m: f64,
    /// Extinction at a spheroid's centre. units: m^-1
    pub density_per_m: f64,
    /// Eq. 1's ratio: how much the noise field shapes the falloff (0 = smooth spheres). units: 1
    pub noise: f64,
    /// Seed of the spheroids' offsets.
    pub seed: u32,
    pub albedo: f64,
    pub phase_g: f64,
}

impl Default for FogCluster {
    fn default() -> Self {
        Self {
            center_m: [0.0; 3],
            offset_mean_m: [0.0; 3],
            offset_std_m: [300.0, 300.0, 40.0],
            spheroids: 16,
            radius_m: 150.0,
            density_per_m: 0.005,
            noise: 0.5,
            seed: 1,
            albedo: 0.9,
            phase_g: 0.3,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum VolumeShape {
    Box,
    Ellipsoid,
}

/// An axis-aligned box or ellipsoid of fog.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FogVolume {
    pub shape: VolumeShape,
    /// units: m (world)
    pub center_m: [f64; 3],
    /// Half the box's sides, or the ellipsoid's semi-axes. units: m
    pub half_extent_m: [f64; 3],
    /// Extinction inside, away from the edge. units: m^-1
    pub density_per_m: f64,
    /// Depth inside the surface over which density rises from 0 (a
    /// smoothstep); 0 = a hard edge, uniform inside. units: m
    pub edge_falloff_m: f64,
    /// Noise amount: density times (1 - noise) + 2 noise f, f the noise
    /// field in [0, 1]; 0 = no noise. units: 1
    pub noise: f64,
    pub albedo: f64,
    pub phase_g: f64,
}

impl Default for FogVolume {
    fn default() -> Self {
        Self {
            shape: VolumeShape::Box,
            center_m: [0.0; 3],
            half_extent_m: [500.0, 500.0, 100.0],
            density_per_m: 0.002,
            edge_falloff_m: 0.0,
            noise: 0.0,
            albedo: 0.9,
            phase_g: 0.5,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LightKind {
    Point,
    Spot,
}

/// A local light: a point, or a spot with a cone. Its intensity is either
/// `radiant_intensity` per channel, or `intensity_cd` with a linear sRGB
/// `color` (world::media::radiant_intensity_from_candela converts). Its
/// irradiance falls with the inverse square of distance, times a window
/// (1 - (d / range)^4)^2 that reaches 0 at range_m.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Light {
    pub kind: LightKind,
    /// units: m (world)
    pub position_m: [f64; 3],
    /// Spots: the cone's axis (normalised here). units: 1
    pub direction: [f64; 3],
    /// Per channel (the 680, 550 and 440 nm bands). units: W sr^-1 nm^-1
    #[serde(skip_serializing_if = "Option::is_none")]
    pub radiant_intensity: Option<[f64; 3]>,
    /// Luminous intensity, with `color`. units: cd
    #[serde(skip_serializing_if = "Option::is_none")]
    pub intensity_cd: Option<f64>,
    /// Linear sRGB colour of intensity_cd (its luminance is normalised away). units: 1
    #[serde(skip_serializing_if = "Option::is_none")]
    pub color: Option<[f64; 3]>,
    /// Distance at which the light's contribution reaches 0. units: m
    pub range_m: f64,
    /// Spots: full intensity inside this angle from the axis. units: deg
    pub inner_cone_deg: f64,
    /// Spots: no light outside this angle from the axis. units: deg
    pub outer_cone_deg: f64,
    /// Spots: the terrain shadows the light, through a shadow map of the
    /// terrain seen from the light (quality.spot_shadow_map_size).
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub shadow: bool,
}

impl Default for Light {
    fn default() -> Self {
        Self {
            kind: LightKind::Point,
            position_m: [0.0; 3],
            direction: [0.0, 0.0, -1.0],
            radiant_intensity: None,
            intensity_cd: None,
            color: None,
            range_m: 1000.0,
            inner_cone_deg: 20.0,
            outer_cone_deg: 30.0,
            shadow: false,
        }
    }
}

fn check_vec3(field: &str, value: [f64; 3], lo: f64, hi: f64) -> Result<(), ParamError> {
    for (axis, v) in ["x", "y", "z"].iter().zip(value) {
        check_range(&format!("{field}.{axis}"), v, lo, hi)?;
    }
    Ok(())
}

/// Farthest a fog component or light may be from the scene origin. units: m
pub const MAX_MEDIA_COORDINATE_M: f64 = 1.0e6;

fn check_albedo_g(prefix: &str, albedo: f64, g: f64) -> Result<(), ParamError> {
    check_range(&format!("{prefix}.albedo"), albedo, 0.0, 1.0)?;
    check_range(&format!("{prefix}.phase_g"), g, -0.99, 0.99)
}

impl Fog {
    /// True when the scene has any fog.
    pub fn is_present(&self) -> bool {
        self.density_per_m > 0.0 || !self.clusters.is_empty() || !self.volumes.is_empty()
    }

    pub fn validate(&self) -> Result<(), ParamError> {
        let c = MAX_MEDIA_COORDINATE_M;
        check_range("fog.density_per_m", self.density_per_m, 0.0, 1.0)?;
        check_range("fog.base_height_m", self.base_height_m, -1.0e4, 1.0e5)?;
        check_range("fog.scale_height_m", self.scale_height_m, 1.0, 1.0e5)?;
        check_albedo_g("fog", self.albedo, self.phase_g)?;
        check_range("fog.noise_scale_m", self.noise_scale_m, 1.0, 1.0e6)?;
        check_range_u32("fog.noise_octaves", self.noise_octaves, 1, 8)?;
        check_vec3("fog.wind_m_per_s", self.wind_m_per_s, -500.0, 500.0)?;
        check_range("fog.time_s", self.time_s, -1.0e6, 1.0e6)?;
        if self.clusters.len() > MAX_FOG_CLUSTERS {
            return Err(err("fog.clusters", self.clusters.len(), &format!("at most {MAX_FOG_CLUSTERS} clusters")));
        }
        for (i, k) in self.clusters.iter().enumerate() {
            let p = format!("fog.clusters[{i}]");
            check_vec3(&format!("{p}.center_m"), k.center_m, -c, c)?;
            check_vec3(&format!("{p}.offset_mean_m"), k.offset_mean_m, -1.0e5, 1.0e5)?;
            check_vec3(&format!("{p}.offset_std_m"), k.offset_std_m, 0.0, 1.0e5)?;
            check_range_u32(&format!("{p}.spheroids"), k.spheroids, 1, MAX_SPHEROIDS_PER_CLUSTER)?;
            check_range(&format!("{p}.radius_m"), k.radius_m, 0.1, 1.0e5)?;
            check_range(&format!("{p}.density_per_m"), k.density_per_m, 0.0, 1.0)?;
            check_range(&format!("{p}.noise"), k.noise, 0.0, 1.0)?;
            check_albedo_g(&p, k.albedo, k.phase_g)?;
        }
        if self.volumes.len() > MAX_FOG_VOLUMES {
            return Err(err("fog.volumes", self.volumes.len(), &format!("at most {MAX_FOG_VOLUMES} volumes")));
        }
        for (i, v) in self.volumes.iter().enumerate() {
            let p = format!("fog.volumes[{i}]");
            check_vec3(&format!("{p}.center_m"), v.center_m, -c, c)?;
            check_vec3(&format!("{p}.half_extent_m"), v.half_extent_m, 0.1, 1.0e5)?;
            check_range(&format!("{p}.density_per_m"), v.density_per_m, 0.0, 1.0)?;
            let smallest = v.half_extent_m.iter().copied().fold(f64::INFINITY, f64::min);
            check_range(&format!("{p}.edge_falloff_m"), v.edge_falloff_m, 0.0, smallest.max(0.0))
                .map_err(|e| ParamError { allowed: format!("{} (the smallest half extent)", e.allowed), ..e })?;
            check_range(&format!("{p}.noise"), v.noise, 0.0, 1.0)?;
            check_albedo_g(&p, v.albedo, v.phase_g)?;
        }
        Ok(())
    }
}

impl Light {
    pub fn validate(&self, field: &str) -> Result<(), ParamError> {
        let c = MAX_MEDIA_COORDINATE_M;
        check_vec3(&format!("{field}.position_m"), self.position_m, -c, c)?;
        match (self.radiant_intensity, self.intensity_cd) {
            (Some(_), Some(cd)) => {
                return Err(err(
                    &format!("{field}.intensity_cd"),
                    cd,
                    "unset while radiant_intensity is set (give one of them)",
                ))
            }
            (None, None) => {
                return Err(err(
                    &format!("{field}.radiant_intensity"),
                    "unset",
                    "[r, g, b] in W sr^-1 nm^-1, or intensity_cd (with color)",
                ))
            }
            (Some(i), None) => {
                check_rgb(&format!("{field}.radiant_intensity"), i, 0.0, 1.0e9)?;
                if let Some(col) = self.color {
                    return Err(err(
                        &format!("{field}.color"),
                        format!("{col:?}"),
                        "unset with radiant_intensity (color goes with intensity_cd)",
                    ));
                }
            }
            (None, Some(cd)) => check_range(&format!("{field}.intensity_cd"), cd, 0.0, 1.0e10)?,
        }
        if let Some(col) = self.color {
            check_rgb(&format!("{field}.color"), col, 0.0, 1.0e3)?;
            if col.iter().all(|&v| v == 0.0) {
                return Err(err(&format!("{field}.color"), format!("{col:?}"), "a colour with some luminance"));
            }
        }
        check_range(&format!("{field}.range_m"), self.range_m, 0.1, 1.0e5)?;
        if self.kind == LightKind::Spot {
            check_vec3(&format!("{field}.direction"), self.direction, -1.0e6, 1.0e6)?;
            let [x, y, z] = self.direction;
            if (x * x + y * y + z * z).sqrt() < 1e-9 {
                return Err(err(&format!("{field}.direction"), format!("{:?}", self.direction), "a non-zero vector"));
            }
            check_range(&format!("{field}.outer_cone_deg"), self.outer_cone_deg, 0.1, 90.0)?;
            check_range(&format!("{field}.inner_cone_deg"), self.inner_cone_deg, 0.0, self.outer_cone_deg)
                .map_err(|e| ParamError { allowed: format!("{} (up to outer_cone_deg)", e.allowed), ..e })?;
            if self.shadow && self.outer_cone_deg > MAX_SHADOWED_CONE_DEG {
                return Err(err(
                    &format!("{field}.outer_cone_deg"),
                    self.outer_cone_deg,
                    &format!("at most {MAX_SHADOWED_CONE_DEG} with shadow = true"),
                ));
            }
        } else if self.shadow {
            return Err(err(&format!("{field}.shadow"), "true", "false for point lights (spots cast shadows)"));
        }
        Ok(())
    }
}

/// Checks every light, and their number.
pub fn validate_lights(lights: &[Light]) -> Result<(), ParamError> {
    if lights.len() > MAX_LIGHTS {
        return Err(err("lights", format!("{} lights", lights.len()), &format!("at most {MAX_LIGHTS} lights")));
    }
    for (i, l) in lights.iter().enumerate() {
        l.validate(&format!("lights[{i}]"))?;
    }
    let shadowed = lights.iter().filter(|l| l.shadow).count();
    if shadowed > MAX_SHADOWED_SPOTS {
        let i =
            lights.iter().enumerate().filter(|(_, l)| l.shadow).nth(MAX_SHADOWED_SPOTS).map(|(i, _)| i).unwrap_or(0);
        return Err(err(
            &format!("lights[{i}].shadow"),
            format!("true ({shadowed} shadowed spots)"),
            &format!("at most {MAX_SHADOWED_SPOTS} spots with shadow = true"),
        ));
    }
    Ok(())
}

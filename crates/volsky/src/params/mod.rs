//! The three tiers of parameters (DESIGN.md): physical data, quality, and the
//! GPU structs built from them. This module holds tiers 1 and 2 and the scene
//! file; `gpu` holds tier 3.
//!
//! Conventions: SI units (m, s, rad) except where a field name ends in `_deg`.
//! World frame: east-north-up tangent frame at the scene origin, +z up, planet
//! centre at (0, 0, -R). Headings (camera yaw, sun azimuth) are compass
//! bearings: clockwise from north (+y) towards east (+x).

use crate::error::{Error, ParamError, Result};
use serde::{Deserialize, Serialize};

pub mod media;
pub use media::{Fog, FogCluster, FogVolume, Light, LightKind, VolumeShape};

/// The embedded default scene, so `volsky render` needs no file.
pub const DEFAULT_SCENE_TOML: &str = include_str!("default_scene.toml");

/// The scenes of the repository's scenes/ folder, embedded so that
/// `--scene NAME` and `bench --scenes` need no file: (name, TOML). The
/// first six are the far level's bench scenes; fog-valley and
/// airport-dusk have fog and local lights.
pub const EMBEDDED_SCENES: &[(&str, &str)] = &[
    ("default", DEFAULT_SCENE_TOML),
    ("side-lit", include_str!("../../../../scenes/side-lit.toml")),
    ("sun-behind", include_str!("../../../../scenes/sun-behind.toml")),
    ("horizon", include_str!("../../../../scenes/horizon.toml")),
    ("high-altitude", include_str!("../../../../scenes/high-altitude.toml")),
    ("high-sun", include_str!("../../../../scenes/high-sun.toml")),
    ("fog-valley", include_str!("../../../../scenes/fog-valley.toml")),
    ("airport-dusk", include_str!("../../../../scenes/airport-dusk.toml")),
];

/// Physical description of the atmosphere. Defaults: Bruneton 2017 Earth.
/// RGB channels are spectral bands centred on 680, 550 and 440 nm
/// (reference::spectral); the defaults are Bruneton 2017's Earth in those bands.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Atmosphere {
    /// Planet radius. units: m
    pub bottom_radius_m: f64,
    /// Radius of the top of the atmosphere. units: m
    pub top_radius_m: f64,
    /// Rayleigh scattering coefficient at sea level. units: m^-1
    pub rayleigh_scattering: [f64; 3],
    /// Rayleigh density scale height. units: m
    pub rayleigh_scale_height_m: f64,
    /// Mie scattering coefficient at sea level. units: m^-1
    pub mie_scattering: [f64; 3],
    /// Mie extinction coefficient at sea level (scattering + absorption). units: m^-1
    pub mie_extinction: [f64; 3],
    /// Mie density scale height. units: m
    pub mie_scale_height_m: f64,
    /// Cornette-Shanks asymmetry parameter. units: 1
    pub mie_g: f64,
    /// Ozone absorption coefficient at the peak of the tent layer. units: m^-1
    pub ozone_absorption: [f64; 3],
    /// Altitude of the ozone tent's peak. units: m
    pub ozone_center_altitude_m: f64,
    /// Half width of the ozone tent (density reaches 0 this far from the peak). units: m
    pub ozone_half_width_m: f64,
    /// Solar irradiance at the top of the atmosphere. units: W m^-2 nm^-1
    pub solar_irradiance: [f64; 3],
    /// Angular radius of the sun disk. units: deg
    pub sun_angular_radius_deg: f64,
    /// Lambertian albedo of the ground (the planet's sphere) for light that
    /// the multiple-scattering table bounces off it. units: 1
    pub ground_albedo: f64,
    /// Light scattered twice or more (Hillaire 2020's table) on top of
    /// single scattering; false gives single scattering alone.
    pub multiple_scattering: bool,
}

/// Bruneton 2017's solar irradiance above the atmosphere in the three bands
/// (reference::spectral::band_radiance of his table, to four digits): the
/// default solar_irradiance, and the white the display is balanced to.
/// units: W m^-2 nm^-1
pub const SOLAR_IRRADIANCE_BANDS: [f64; 3] = [1.694, 1.826, 1.892];

impl Atmosphere {
    /// sun_angular_radius_deg in radians. units: rad
    pub fn sun_angular_radius_rad(&self) -> f64 {
        self.sun_angular_radius_deg.to_radians()
    }
}

impl Default for Atmosphere {
    fn default() -> Self {
        Self {
            bottom_radius_m: 6_360_000.0,
            top_radius_m: 6_420_000.0,
            rayleigh_scattering: [9.007e-6, 13.97e-6, 29.77e-6],
            rayleigh_scale_height_m: 8_000.0,
            mie_scattering: [3.996e-6; 3],
            mie_extinction: [4.44e-6; 3],
            mie_scale_height_m: 1_200.0,
            mie_g: 0.8,
            ozone_absorption: [2.060e-6, 1.821e-6, 0.2442e-6],
            ozone_center_altitude_m: 25_000.0,
            ozone_half_width_m: 15_000.0,
            solar_irradiance: SOLAR_IRRADIANCE_BANDS,
            // Bruneton 2017's 0.004675 rad.
            sun_angular_radius_deg: 0.004675_f64.to_degrees(),
            ground_albedo: 0.1,
            multiple_scattering: true,
        }
    }
}

/// Camera pose and lens.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Camera {
    /// Position in the world frame. units: m
    pub position_m: [f64; 3],
    /// Heading of the view direction, clockwise from north. units: deg
    pub yaw_deg: f64,
    /// Elevation of the view direction above the local horizontal. units: deg
    pub pitch_deg: f64,
    /// Roll about the view direction, positive clockwise as seen by the camera. units: deg
    pub roll_deg: f64,
    /// Vertical field of view. units: deg
    pub fov_y_deg: f64,
    /// Height above the ground (the terrain, or the planet's sphere past the
    /// terrain's edge) at the camera's x, y. When set, it replaces
    /// position_m's z. units: m
    #[serde(skip_serializing_if = "Option::is_none")]
    pub agl_m: Option<f64>,
}

impl Default for Camera {
    fn default() -> Self {
        Self {
            position_m: [0.0, -17_000.0, 1_200.0],
            yaw_deg: 0.0,
            pitch_deg: 3.0,
            roll_deg: 0.0,
            fov_y_deg: 60.0,
            agl_m: None,
        }
    }
}

/// Sun direction, given as the sun's position in the sky at the scene origin.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Sun {
    /// Elevation above the horizon; negative is below it. units: deg
    pub elevation_deg: f64,
    /// Compass bearing of the sun, clockwise from north. units: deg
    pub azimuth_deg: f64,
}

impl Default for Sun {
    fn default() -> Self {
        Self { elevation_deg: 6.0, azimuth_deg: 10.0 }
    }
}

/// Seeded procedural heightfield centred on the scene origin.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Terrain {
    pub seed: u32,
    /// Side of the square tile. units: m
    pub size_m: f64,
    /// Vertices per side of the heightfield grid.
    pub resolution: u32,
    /// Height of the highest peak above sea level. units: m
    pub max_height_m: f64,
}

impl Default for Terrain {
    fn default() -> Self {
        Self { seed: 7, size_m: 40_960.0, resolution: 512, max_height_m: 2_600.0 }
    }
}

/// Tier 2: quality knobs with tuned defaults.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Quality {
    /// Ray-march steps per pixel of the brute-force volumetric pass.
    pub steps: u32,
    /// Side of the square sun shadow map. units: texels
    pub shadow_map_size: u32,
    /// Farthest view distance the shadow map is fitted to. units: m
    pub shadow_distance_m: f64,
    /// Epipolar slices of the far level; 0 picks 1024 at 1080p, scaled with
    /// the square root of the screen diagonal (epipolar_resolution).
    pub slices: u32,
    /// Samples per epipolar slice; 0 picks 256 at 1080p, scaled with the
    /// square root of the screen diagonal (epipolar_resolution).
    pub samples_per_slice: u32,
    /// Samples between the initially ray-marched ones along a slice.
    pub initial_sample_step: u32,
    /// Relative difference of neighbours' end distances that counts as a
    /// depth break and gets both ray-marched. units: 1
    pub refinement_threshold: f64,
    /// Ray-march steps of the far level (T2 of Algorithm 1), growing linearly.
    /// Measured at 1080p (lavapipe, default view), mean FLIP against 512-step
    /// brute force: 64 steps 0.0041, 80 0.0037, 96 0.0034, 128 0.0032; at 96
    /// the march took about 24 % longer than at 64, the frame a few per cent.
    pub far_steps: u32,
    /// Refinement on in-scattering: after the first march, the interpolated
    /// samples between two marched neighbours whose in-scattered luminance
    /// differs by more than this (relative) are marched too, in a second
    /// batch (light shaft edges along the slices, the bright band along the
    /// horizon seen from altitude); 0 turns it off. Measured over the
    /// 24-view sweep at 320x180 (seed 1, lavapipe), median mean FLIP
    /// against 512-step brute force: off 0.0041, 0.05 0.0026 (twice the
    /// marched samples), 0.02 0.0023 (2.9 times). units: 1
    pub inscatter_refinement_threshold: f64,
    /// Refinement at the pixels: a pixel whose neighbouring samples'
    /// in-scattered luminance, each carried to the pixel's ray, differs by
    /// more than this (relative) lies across an edge that the samples do not
    /// resolve (a shaft's edge running along the slices, the planet's limb)
    /// and marches its own ray; 0 turns it off. Same sweep as above, with
    /// in-scattering refinement at 0.05: off: median 0.0025, worst view
    /// 0.0070 and worst p99 0.108; 0.1: 0.0022, 0.0060 and 0.042, for
    /// 2 to 11 % of the pixels. units: 1
    pub pixel_refinement_threshold: f64,
    /// Serve the sky rays that no terrain shadow can reach from a per-frame
    /// sky-view table instead of marching them (method volsky): those that
    /// do not descend, from a camera above the highest terrain, with the
    /// sun above the horizon.
    pub sky_view_table: bool,
    /// Midpoint steps of the fog marches towards the sun (fog
    /// self-shadowing) and towards each local light, through the fog
    /// clusters and volumes (height fog has a closed form).
    pub media_shadow_steps: u32,
    /// The near level's far end: froxels cover 0 .. split along each ray,
    /// the far level split .. end (Algorithm 1). The near level runs where
    /// the scene has fog or local lights; without them the far level
    /// covers the whole ray. units: m
    pub split_m: f64,
    /// The blend zone before the split, as a fraction of split_m: over
    /// [split (1 - b), split] the near level's share of the medium falls
    /// smoothly from 1 to 0 and the far level's rises from 0 to 1, so that
    /// the change of level leaves no seam (0: a hard split). units: 1
    pub split_blend: f64,
    /// Local lights' halos: within this many froxels' widths of each light
    /// the peak of its inverse square is integrated per pixel
    /// (near_halos), and the froxels hold the smooth rest, averaged along
    /// their depth slices; 0 leaves the whole inverse square to the
    /// froxels, whose lights then glow in froxel-wide blocks. units: froxels
    pub halo_froxels: f64,
    /// Texels along each side of a shadowed spot's shadow map (its tile of
    /// the spot shadow atlas).
    pub spot_shadow_map_size: u32,
    /// The froxel grid (x, y, depth slices; the depth count is T1 of
    /// Algorithm 1); a 0 in x or y picks 160 x 90 at 1920 x 1080, scaled
    /// with the output size.
    pub froxels: [u32; 3],
    /// Froxels per light cluster along x, y and depth: each cluster keeps
    /// the list of lights whose range reaches it, and its froxels light
    /// only those.
    pub light_cluster_froxels: [u32; 3],
    /// The ali2016 baseline's march resolution: one ray per subsample x
    /// subsample block of pixels, joint-bilaterally upsampled (Ali et al.
    /// 2016 march at a quarter of the resolution per axis). units: pixels
    pub subsample: u32,
}

impl Default for Quality {
    fn default() -> Self {
        Self {
            steps: 128,
            shadow_map_size: 2048,
            shadow_distance_m: 60_000.0,
            slices: 0,
            samples_per_slice: 0,
            initial_sample_step: 4,
            refinement_threshold: 0.1,
            far_steps: 96,
            inscatter_refinement_threshold: 0.05,
            pixel_refinement_threshold: 0.1,
            sky_view_table: true,
            media_shadow_steps: 16,
            split_m: 1500.0,
            split_blend: 0.2,
            halo_froxels: crate::constants::HALO_FROXELS,
            spot_shadow_map_size: 512,
            froxels: [0, 0, 64],
            light_cluster_froxels: [8, 8, 2],
            subsample: crate::constants::ALI_SUBSAMPLE,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Tonemap {
    /// Narkowicz's fit of the ACES filmic curve.
    Aces,
    /// Exposure and clamp only.
    Clamp,
}

/// The output image. Exposure: a fixed factor (`exposure`), a physical
/// camera (`exposure_ev100`), or, with neither set, auto exposure from the
/// frame's log-average luminance (composite::exposure).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Output {
    pub width: u32,
    pub height: u32,
    /// Fixed exposure: multiplies radiance (W m^-2 sr^-1 nm^-1) before the
    /// tone curve, so that images compare at one exposure (the tests and
    /// benchmarks use 12). units: sr nm m^2 W^-1
    #[serde(skip_serializing_if = "Option::is_none")]
    pub exposure: Option<f64>,
    /// A physical camera's exposure value at ISO 100: the luminance that
    /// saturates it is 1.2 * 2^EV100 cd m^-2 (Lagarde and de Rousiers 2014).
    /// Sunny 16 is about 15. units: EV
    #[serde(skip_serializing_if = "Option::is_none")]
    pub exposure_ev100: Option<f64>,
    /// Auto exposure's compensation: positive brightens. units: EV
    pub exposure_compensation_ev: f64,
    /// Auto exposure's clamp on the metered EV100: below the minimum (about
    /// the sky's when the sun is 8 degrees under the horizon) the image
    /// darkens as night falls instead of being lifted to a grey day.
    /// units: EV
    pub auto_exposure_min_ev100: f64,
    /// units: EV
    pub auto_exposure_max_ev100: f64,
    pub tonemap: Tonemap,
}

impl Default for Output {
    fn default() -> Self {
        Self {
            width: 1280,
            height: 720,
            exposure: None,
            exposure_ev100: None,
            exposure_compensation_ev: 0.0,
            auto_exposure_min_ev100: 0.0,
            auto_exposure_max_ev100: 18.0,
            tonemap: Tonemap::Aces,
        }
    }
}

/// How the display image is exposed, from `Output`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Exposure {
    /// Radiance times this factor. units: sr nm m^2 W^-1
    Fixed(f64),
    /// A physical camera at this EV100. units: EV
    Ev100(f64),
    /// Metered from the frame: EV100 = log2(L_avg S / K) - compensation,
    /// clamped to [min, max]. units: EV
    Auto { compensation_ev: f64, min_ev100: f64, max_ev100: f64 },
}

impl Output {
    pub fn exposure_mode(&self) -> Exposure {
        match (self.exposure, self.exposure_ev100) {
            (Some(k), _) => Exposure::Fixed(k),
            (None, Some(ev)) => Exposure::Ev100(ev),
            (None, None) => Exposure::Auto {
                compensation_ev: self.exposure_compensation_ev,
                min_ev100: self.auto_exposure_min_ev100,
                max_ev100: self.auto_exposure_max_ev100,
            },
        }
    }

    /// Sets a fixed exposure (and clears the physical camera's).
    pub fn set_fixed_exposure(&mut self, exposure: f64) {
        self.exposure = Some(exposure);
        self.exposure_ev100 = None;
    }
}

/// A whole scene file: tiers 1 and 2 plus camera, sun and terrain.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Scene {
    pub atmosphere: Atmosphere,
    pub camera: Camera,
    pub sun: Sun,
    pub terrain: Terrain,
    pub quality: Quality,
    pub output: Output,
    /// The near level's fog (params::media).
    pub fog: Fog,
    /// Local lights (params::media).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub lights: Vec<Light>,
    /// Named camera views (the viewer's bookmarks; `volsky render
    /// --bookmark NAME` renders one).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub bookmarks: Vec<Bookmark>,
}

/// A named camera view.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bookmark {
    pub name: String,
    /// units: m (world)
    pub position_m: [f64; 3],
    /// units: deg
    pub yaw_deg: f64,
    /// units: deg
    pub pitch_deg: f64,
    /// units: deg
    #[serde(default)]
    pub roll_deg: f64,
}

fn err(field: &str, value: impl std::fmt::Display, allowed: &str) -> ParamError {
    ParamError { field: field.to_string(), value: value.to_string(), allowed: allowed.to_string() }
}

/// Checks `lo <= value <= hi` and finiteness.
pub fn check_range(field: &str, value: f64, lo: f64, hi: f64) -> std::result::Result<(), ParamError> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(err(field, value, &format!("{lo} ..= {hi}")))
    }
}

fn check_range_u32(field: &str, value: u32, lo: u32, hi: u32) -> std::result::Result<(), ParamError> {
    if (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(err(field, value, &format!("{lo} ..= {hi}")))
    }
}

fn check_rgb(field: &str, value: [f64; 3], lo: f64, hi: f64) -> std::result::Result<(), ParamError> {
    for (c, v) in ["r", "g", "b"].iter().zip(value) {
        check_range(&format!("{field}.{c}"), v, lo, hi)?;
    }
    Ok(())
}

impl Atmosphere {
    pub fn validate(&self) -> std::result::Result<(), ParamError> {
        check_range("atmosphere.bottom_radius_m", self.bottom_radius_m, 1.0e5, 1.0e10)?;
        let thickness = self.top_radius_m - self.bottom_radius_m;
        if !(thickness.is_finite() && (1.0e3..=1.0e6).contains(&thickness)) {
            return Err(err(
                "atmosphere.top_radius_m",
                self.top_radius_m,
                &format!(
                    "bottom_radius_m + 1000 ..= bottom_radius_m + 1e6 (that is {} ..= {})",
                    self.bottom_radius_m + 1.0e3,
                    self.bottom_radius_m + 1.0e6
                ),
            ));
        }
        check_rgb("atmosphere.rayleigh_scattering", self.rayleigh_scattering, 0.0, 1.0e-2)?;
        check_range("atmosphere.rayleigh_scale_height_m", self.rayleigh_scale_height_m, 10.0, 1.0e5)?;
        check_rgb("atmosphere.mie_scattering", self.mie_scattering, 0.0, 1.0e-2)?;
        check_rgb("atmosphere.mie_extinction", self.mie_extinction, 0.0, 1.0e-2)?;
        for (c, (s, e)) in ["r", "g", "b"].iter().zip(self.mie_scattering.iter().zip(self.mie_extinction)) {
            if e < *s {
                return Err(err(
                    &format!("atmosphere.mie_extinction.{c}"),
                    e,
                    &format!(">= atmosphere.mie_scattering.{c} ({s}); extinction includes scattering"),
                ));
            }
        }
        check_range("atmosphere.mie_scale_height_m", self.mie_scale_height_m, 10.0, 1.0e5)?;
        check_range("atmosphere.mie_g", self.mie_g, -0.999, 0.999)?;
        check_rgb("atmosphere.ozone_absorption", self.ozone_absorption, 0.0, 1.0e-2)?;
        check_range("atmosphere.ozone_center_altitude_m", self.ozone_center_altitude_m, 0.0, thickness)?;
        check_range("atmosphere.ozone_half_width_m", self.ozone_half_width_m, 1.0, 1.0e5)?;
        check_rgb("atmosphere.solar_irradiance", self.solar_irradiance, 0.0, 1.0e3)?;
        check_range("atmosphere.sun_angular_radius_deg", self.sun_angular_radius_deg, 0.005, 5.0)?;
        check_range("atmosphere.ground_albedo", self.ground_albedo, 0.0, 1.0)?;
        Ok(())
    }
}

/// Most samples one epipolar slice may hold (workgroup memory of refinement).
pub const MAX_SAMPLES_PER_SLICE: u32 = 1024;

/// Algorithm 1's sample distributions of the paper's Table 3: (name, T1,
/// T2), T1 the near level's froxel depth slices and T2 the far level's
/// steps (TN = T1 + T2; RatioL1 = T1 / TN).
pub const PRESETS: &[(&str, u32, u32)] = &[("config1", 43, 43), ("config2", 30, 60), ("config3", 26, 70)];

impl Quality {
    /// Applies a PRESETS entry by name.
    pub fn apply_preset(&mut self, name: &str) -> std::result::Result<(), ParamError> {
        let Some(&(_, t1, t2)) = PRESETS.iter().find(|(n, _, _)| *n == name) else {
            let names: Vec<&str> = PRESETS.iter().map(|(n, _, _)| *n).collect();
            return Err(err("--preset", name, &names.join(", ")));
        };
        self.froxels[2] = t1;
        self.far_steps = t2;
        Ok(())
    }

    /// The froxel grid for an output size: `froxels`, or where x or y is 0,
    /// 160 x 90 at 1920 x 1080 scaled with the width and height (at least 4).
    pub fn froxel_grid(&self, width: u32, height: u32) -> [u32; 3] {
        let auto = |n: u32, base: f64, px: u32, full: f64| {
            if n != 0 {
                n
            } else {
                ((base * px as f64 / full).round() as u32).max(4)
            }
        };
        [auto(self.froxels[0], 160.0, width, 1920.0), auto(self.froxels[1], 90.0, height, 1080.0), self.froxels[2]]
    }

    /// Froxels per light cluster for an output size: `light_cluster_froxels`,
    /// each at most the froxel grid.
    pub fn light_cluster_block(&self, width: u32, height: u32) -> [u32; 3] {
        let froxels = self.froxel_grid(width, height);
        std::array::from_fn(|a| self.light_cluster_froxels[a].min(froxels[a]))
    }

    /// The near level's light clusters for an output size: the froxel grid
    /// in blocks of light_cluster_block, the last block of each axis cut
    /// short.
    pub fn light_clusters(&self, width: u32, height: u32) -> [u32; 3] {
        let (froxels, block) = (self.froxel_grid(width, height), self.light_cluster_block(width, height));
        std::array::from_fn(|a| froxels[a].div_ceil(block[a]))
    }

    /// (slices, samples per slice) for a screen: the fields, or where 0, 1024
    /// and 256 at 1920x1080 scaled with the screen diagonal.
    pub fn epipolar_resolution(&self, width: u32, height: u32) -> (u32, u32) {
        // The square root of the diagonal's ratio to 1080p's, for both
        // counts: the samples, and with them the rays marched and the tree
        // nodes walked, grow with the diagonal (twice the work at 4K as at
        // 1080p, for four times the pixels), while small images get samples
        // closer together in pixels (416 x 104 at 320x180, where linear
        // scaling gave 168 x 64 and a sweep median FLIP of 0.0062).
        let scale = (((width as f64).hypot(height as f64)) / 1920f64.hypot(1080.0)).sqrt();
        let auto = |base: f64, multiple: f64, lo: u32, hi: u32| {
            (((base * scale / multiple).round() * multiple) as u32).clamp(lo, hi)
        };
        let slices = if self.slices == 0 { auto(1024.0, 8.0, 64, 4096) } else { self.slices };
        let samples = if self.samples_per_slice == 0 {
            auto(256.0, 8.0, 64, MAX_SAMPLES_PER_SLICE)
        } else {
            self.samples_per_slice
        };
        (slices, samples)
    }
}

/// Highest camera altitude accepted. units: m
pub const MAX_CAMERA_ALTITUDE_M: f64 = 1.0e6;
/// Lowest camera altitude above the planet's sphere, and above the
/// terrain, accepted. units: m
pub const MIN_CAMERA_ALTITUDE_M: f64 = 0.5;

impl Scene {
    /// True with fog or a local light: `--method volsky` runs its near level.
    pub fn has_media(&self) -> bool {
        self.fog.is_present() || !self.lights.is_empty()
    }

    /// Parses a scene file's text; `path` only labels errors.
    pub fn from_toml(text: &str, path: &str) -> Result<Scene> {
        let scene: Scene =
            toml::from_str(text).map_err(|e| Error::SceneParse { path: path.to_string(), message: e.to_string() })?;
        Ok(scene)
    }

    pub fn load(path: &std::path::Path) -> Result<Scene> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| Error::Input { path: path.display().to_string(), message: e.to_string() })?;
        Self::from_toml(&text, &path.display().to_string())
    }

    /// An embedded scene by name (EMBEDDED_SCENES), else the scene file at
    /// that path.
    pub fn named_or_file(name: &str) -> Result<Scene> {
        if let Some((_, text)) = EMBEDDED_SCENES.iter().find(|(n, _)| *n == name) {
            return Self::from_toml(text, &format!("<embedded scene {name}>"));
        }
        let path = std::path::Path::new(name);
        if !path.exists() {
            let names: Vec<&str> = EMBEDDED_SCENES.iter().map(|(n, _)| *n).collect();
            return Err(Error::Input {
                path: name.to_string(),
                message: format!("no such file, nor an embedded scene ({})", names.join(", ")),
            });
        }
        Self::load(path)
    }

    /// The scene as a complete TOML scene file (every field written).
    /// Puts the camera at bookmark `name`.
    pub fn apply_bookmark(&mut self, name: &str) -> std::result::Result<(), ParamError> {
        let Some(b) = self.bookmarks.iter().find(|b| b.name == name) else {
            let names: Vec<&str> = self.bookmarks.iter().map(|b| b.name.as_str()).collect();
            let allowed = if names.is_empty() { "(the scene has no bookmarks)".to_string() } else { names.join(", ") };
            return Err(err("--bookmark", name, &allowed));
        };
        let c = &mut self.camera;
        (c.position_m, c.yaw_deg, c.pitch_deg, c.roll_deg, c.agl_m) =
            (b.position_m, b.yaw_deg, b.pitch_deg, b.roll_deg, None);
        Ok(())
    }

    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a scene serialises as TOML")
    }

    pub fn default_scene() -> Scene {
        Self::from_toml(DEFAULT_SCENE_TOML, "<embedded default scene>").expect("the embedded default scene parses")
    }

    /// Altitude of the camera above the planet's sphere. units: m
    pub fn camera_altitude_m(&self) -> f64 {
        let [x, y, z] = self.camera.position_m;
        let r = self.atmosphere.bottom_radius_m;
        (x * x + y * y + (z + r) * (z + r)).sqrt() - r
    }

    pub fn validate(&self) -> std::result::Result<(), ParamError> {
        self.atmosphere.validate()?;
        let c = &self.camera;
        for (axis, v) in ["x", "y", "z"].iter().zip(c.position_m) {
            check_range(&format!("camera.position_m.{axis}"), v, -1.0e7, 1.0e7)?;
        }
        if let Some(agl) = c.agl_m {
            check_range("camera.agl_m", agl, MIN_CAMERA_ALTITUDE_M, MAX_CAMERA_ALTITUDE_M)?;
        }
        let alt = self.camera_altitude_m();
        if c.agl_m.is_none() && !(MIN_CAMERA_ALTITUDE_M..=MAX_CAMERA_ALTITUDE_M).contains(&alt) {
            return Err(err(
                "camera.position_m",
                format!("{:?} (altitude {alt:.1} m)", c.position_m),
                &format!(
                    "positions whose altitude above the planet is {MIN_CAMERA_ALTITUDE_M} ..= {MAX_CAMERA_ALTITUDE_M} m"
                ),
            ));
        }
        check_range("camera.yaw_deg", c.yaw_deg, -360.0, 360.0)?;
        check_range("camera.pitch_deg", c.pitch_deg, -90.0, 90.0)?;
        check_range("camera.roll_deg", c.roll_deg, -180.0, 180.0)?;
        check_range("camera.fov_y_deg", c.fov_y_deg, 1.0, 170.0)?;
        for (i, b) in self.bookmarks.iter().enumerate() {
            let f = |name: &str| format!("bookmarks.{i}.{name}");
            if b.name.trim().is_empty() {
                return Err(err(&f("name"), "\"\"", "a name that is not empty"));
            }
            for (axis, v) in ["x", "y", "z"].iter().zip(b.position_m) {
                check_range(&f(&format!("position_m.{axis}")), v, -1.0e7, 1.0e7)?;
            }
            check_range(&f("yaw_deg"), b.yaw_deg, -360.0, 360.0)?;
            check_range(&f("pitch_deg"), b.pitch_deg, -90.0, 90.0)?;
            check_range(&f("roll_deg"), b.roll_deg, -180.0, 180.0)?;
        }
        check_range("sun.elevation_deg", self.sun.elevation_deg, -90.0, 90.0)?;
        check_range("sun.azimuth_deg", self.sun.azimuth_deg, -360.0, 360.0)?;
        let t = &self.terrain;
        check_range("terrain.size_m", t.size_m, 1.0e3, 2.0e5)?;
        check_range_u32("terrain.resolution", t.resolution, 16, 2048)?;
        check_range("terrain.max_height_m", t.max_height_m, 0.0, 9_000.0)?;
        let q = &self.quality;
        check_range_u32("quality.steps", q.steps, 1, 4096)?;
        check_range_u32("quality.shadow_map_size", q.shadow_map_size, 64, 8192)?;
        check_range("quality.shadow_distance_m", q.shadow_distance_m, 100.0, 1.0e6)?;
        let auto_or = |e: ParamError| ParamError { allowed: format!("0 (auto) or {}", e.allowed), ..e };
        if q.slices != 0 {
            check_range_u32("quality.slices", q.slices, 8, 4096).map_err(auto_or)?;
        }
        if q.samples_per_slice != 0 {
            check_range_u32("quality.samples_per_slice", q.samples_per_slice, 16, MAX_SAMPLES_PER_SLICE)
                .map_err(auto_or)?;
        }
        check_range_u32("quality.initial_sample_step", q.initial_sample_step, 1, 256)?;
        check_range("quality.refinement_threshold", q.refinement_threshold, 1e-3, 10.0)?;
        check_range_u32("quality.far_steps", q.far_steps, 1, 1024)?;
        check_range_u32("quality.subsample", q.subsample, 1, 16)?;
        check_range("quality.inscatter_refinement_threshold", q.inscatter_refinement_threshold, 0.0, 10.0)?;
        check_range("quality.pixel_refinement_threshold", q.pixel_refinement_threshold, 0.0, 10.0)?;
        check_range_u32("quality.media_shadow_steps", q.media_shadow_steps, 1, 256)?;
        check_range("quality.split_m", q.split_m, 10.0, 1.0e5)?;
        check_range("quality.split_blend", q.split_blend, 0.0, 0.9)?;
        check_range("quality.halo_froxels", q.halo_froxels, 0.0, 8.0)?;
        check_range_u32("quality.spot_shadow_map_size", q.spot_shadow_map_size, 64, 2048)?;
        for (axis, v, hi) in [("x", q.froxels[0], 1024), ("y", q.froxels[1], 1024)] {
            if v != 0 {
                check_range_u32(&format!("quality.froxels.{axis}"), v, 4, hi).map_err(auto_or)?;
            }
        }
        check_range_u32("quality.froxels.depth", q.froxels[2], 4, 512)?;
        for (axis, v) in ["x", "y", "depth"].iter().zip(q.light_cluster_froxels) {
            check_range_u32(&format!("quality.light_cluster_froxels.{axis}"), v, 1, 64)?;
        }
        self.fog.validate()?;
        media::validate_lights(&self.lights)?;
        let o = &self.output;
        check_range_u32("output.width", o.width, 16, 8192)?;
        check_range_u32("output.height", o.height, 16, 8192)?;
        if let Some(k) = o.exposure {
            check_range("output.exposure", k, 1.0e-6, 1.0e6)?;
            if let Some(ev) = o.exposure_ev100 {
                return Err(err(
                    "output.exposure_ev100",
                    ev,
                    "unset while output.exposure is set (set one of them, or neither for auto exposure)",
                ));
            }
        }
        if let Some(ev) = o.exposure_ev100 {
            check_range("output.exposure_ev100", ev, -10.0, 25.0)?;
        }
        check_range("output.exposure_compensation_ev", o.exposure_compensation_ev, -10.0, 10.0)?;
        check_range("output.auto_exposure_min_ev100", o.auto_exposure_min_ev100, -10.0, 25.0)?;
        check_range("output.auto_exposure_max_ev100", o.auto_exposure_max_ev100, -10.0, 25.0)?;
        if o.auto_exposure_max_ev100 < o.auto_exposure_min_ev100 {
            return Err(err(
                "output.auto_exposure_max_ev100",
                o.auto_exposure_max_ev100,
                &format!("at least output.auto_exposure_min_ev100 ({})", o.auto_exposure_min_ev100),
            ));
        }
        // Each light cluster has a slot for every light (near::Lists): the
        // list buffer has to fit in one storage binding.
        if !self.lights.is_empty() {
            let c = q.light_clusters(o.width, o.height);
            let bytes = c.iter().map(|&n| n as u64).product::<u64>() * self.lights.len() as u64 * 4;
            if bytes > MAX_LIGHT_LIST_BYTES {
                return Err(err(
                    "quality.light_cluster_froxels",
                    format!(
                        "{:?} ({} x {} x {} clusters at {}x{} with {} lights: {} MiB of light lists)",
                        q.light_cluster_froxels,
                        c[0],
                        c[1],
                        c[2],
                        o.width,
                        o.height,
                        self.lights.len(),
                        bytes >> 20
                    ),
                    &format!(
                        "clusters of more froxels (or fewer lights), so that clusters x lights x 4 bytes is at most {} MiB",
                        MAX_LIGHT_LIST_BYTES >> 20
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// The most bytes of light lists a frame holds: WebGPU's default largest
/// storage binding (128 MiB), which every adapter grants.
pub const MAX_LIGHT_LIST_BYTES: u64 = 128 << 20;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_scene_is_valid_and_matches_defaults() {
        let s = Scene::default_scene();
        s.validate().unwrap();
        assert_eq!(s.atmosphere, Atmosphere::default());
    }

    /// As docs/SCENE.md says: a float field takes an integer, an integer
    /// field refuses a float.
    #[test]
    fn toml_numbers_keep_their_types() {
        let s = Scene::from_toml("[sun]\nelevation_deg = 60\n", "<test>").unwrap();
        assert_eq!(s.sun.elevation_deg, 60.0);
        assert!(Scene::from_toml("[quality]\nsteps = 512.0\n", "<test>").is_err());
    }

    /// to_toml writes a file that reads back as the same scene.
    #[test]
    fn scenes_round_trip_through_toml() {
        for s in [Scene::default_scene(), Scene::named_or_file("high-altitude").unwrap()] {
            let text = s.to_toml();
            assert_eq!(Scene::from_toml(&text, "<round trip>").unwrap(), s, "{text}");
        }
    }

    /// Every example scene in the repository's scenes/ loads and validates.
    #[test]
    fn example_scenes_are_valid() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
        let mut n = 0;
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "toml") {
                let scene = Scene::load(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
                scene.validate().unwrap_or_else(|e| panic!("{}: {e}", path.display()));
                n += 1;
            }
        }
        assert!(n >= 6, "only {n} scenes in {}", dir.display());
        // Each embedded scene is its file in scenes/, and "default" is the
        // default scene, which an empty file also gives.
        for (name, _) in EMBEDDED_SCENES {
            let embedded = Scene::named_or_file(name).unwrap();
            embedded.validate().unwrap();
            let file = Scene::load(&dir.join(format!("{name}.toml"))).unwrap();
            assert_eq!(embedded, file, "{name}");
        }
        assert_eq!(Scene::named_or_file("default").unwrap(), Scene::default_scene());
        assert_eq!(Scene::from_toml("", "empty").unwrap(), Scene::default_scene());
        assert!(Scene::named_or_file("no-such-scene").unwrap_err().to_string().contains("side-lit"));
    }

    #[test]
    fn unknown_field_is_rejected_with_its_name() {
        let e = Scene::from_toml("[camera]\nfov = 3\n", "t.toml").unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("fov"), "{msg}");
        assert!(e.is_user_input());
    }

    #[test]
    fn malformed_toml_is_a_parse_error() {
        let e = Scene::from_toml("[camera\n", "bad.toml").unwrap_err();
        assert!(matches!(e, Error::SceneParse { .. }), "{e}");
        assert!(e.to_string().contains("bad.toml"));
    }

    #[test]
    fn wrong_type_is_a_parse_error() {
        let e = Scene::from_toml("[quality]\nsteps = \"many\"\n", "t.toml").unwrap_err();
        assert!(e.to_string().contains("steps"), "{e}");
    }

    /// Every validation path: each case breaks exactly one field and expects
    /// that field in the error.
    #[test]
    fn every_out_of_range_field_is_named() {
        type Breaker = Box<dyn Fn(&mut Scene)>;
        let cases: Vec<(&str, Breaker)> = vec![
            ("atmosphere.bottom_radius_m", Box::new(|s| s.atmosphere.bottom_radius_m = 10.0)),
            ("atmosphere.top_radius_m", Box::new(|s| s.atmosphere.top_radius_m = s.atmosphere.bottom_radius_m)),
            ("atmosphere.rayleigh_scattering.g", Box::new(|s| s.atmosphere.rayleigh_scattering[1] = -1.0)),
            ("atmosphere.rayleigh_scale_height_m", Box::new(|s| s.atmosphere.rayleigh_scale_height_m = 0.0)),
            ("atmosphere.mie_scattering.b", Box::new(|s| s.atmosphere.mie_scattering[2] = f64::NAN)),
            ("atmosphere.mie_extinction.r", Box::new(|s| s.atmosphere.mie_extinction[0] = 1.0)),
            ("atmosphere.mie_extinction.g", Box::new(|s| s.atmosphere.mie_extinction[1] = 1.0e-6)),
            ("atmosphere.mie_scale_height_m", Box::new(|s| s.atmosphere.mie_scale_height_m = 1.0e9)),
            ("atmosphere.mie_g", Box::new(|s| s.atmosphere.mie_g = 1.0)),
            ("atmosphere.ozone_absorption.r", Box::new(|s| s.atmosphere.ozone_absorption[0] = f64::INFINITY)),
            ("atmosphere.ozone_center_altitude_m", Box::new(|s| s.atmosphere.ozone_center_altitude_m = 1.0e6)),
            ("atmosphere.ozone_half_width_m", Box::new(|s| s.atmosphere.ozone_half_width_m = 0.0)),
            ("atmosphere.solar_irradiance.b", Box::new(|s| s.atmosphere.solar_irradiance[2] = -2.0)),
            ("atmosphere.sun_angular_radius_deg", Box::new(|s| s.atmosphere.sun_angular_radius_deg = 10.0)),
            ("atmosphere.ground_albedo", Box::new(|s| s.atmosphere.ground_albedo = 1.5)),
            ("camera.position_m.x", Box::new(|s| s.camera.position_m[0] = f64::NAN)),
            ("camera.position_m", Box::new(|s| s.camera.position_m[2] = -100.0)),
            ("camera.agl_m", Box::new(|s| s.camera.agl_m = Some(0.1))),
            ("camera.agl_m", Box::new(|s| s.camera.agl_m = Some(f64::NAN))),
            ("camera.position_m", Box::new(|s| s.camera.position_m[2] = 2.0e6)),
            ("camera.yaw_deg", Box::new(|s| s.camera.yaw_deg = 400.0)),
            ("camera.pitch_deg", Box::new(|s| s.camera.pitch_deg = 91.0)),
            ("camera.roll_deg", Box::new(|s| s.camera.roll_deg = -181.0)),
            ("camera.fov_y_deg", Box::new(|s| s.camera.fov_y_deg = 0.0)),
            ("sun.elevation_deg", Box::new(|s| s.sun.elevation_deg = 95.0)),
            ("sun.azimuth_deg", Box::new(|s| s.sun.azimuth_deg = f64::NAN)),
            ("terrain.size_m", Box::new(|s| s.terrain.size_m = 10.0)),
            ("terrain.resolution", Box::new(|s| s.terrain.resolution = 4)),
            ("terrain.max_height_m", Box::new(|s| s.terrain.max_height_m = 20_000.0)),
            ("quality.steps", Box::new(|s| s.quality.steps = 0)),
            ("quality.shadow_map_size", Box::new(|s| s.quality.shadow_map_size = 100_000)),
            ("quality.shadow_distance_m", Box::new(|s| s.quality.shadow_distance_m = 1.0)),
            ("quality.slices", Box::new(|s| s.quality.slices = 3)),
            ("quality.samples_per_slice", Box::new(|s| s.quality.samples_per_slice = 5000)),
            ("quality.initial_sample_step", Box::new(|s| s.quality.initial_sample_step = 0)),
            ("quality.refinement_threshold", Box::new(|s| s.quality.refinement_threshold = -1.0)),
            ("quality.far_steps", Box::new(|s| s.quality.far_steps = 0)),
            ("quality.subsample", Box::new(|s| s.quality.subsample = 17)),
            ("quality.inscatter_refinement_threshold", Box::new(|s| s.quality.inscatter_refinement_threshold = -0.1)),
            ("output.width", Box::new(|s| s.output.width = 1)),
            ("output.height", Box::new(|s| s.output.height = 9000)),
            ("output.exposure", Box::new(|s| s.output.exposure = Some(0.0))),
            (
                "output.exposure_ev100",
                Box::new(|s| {
                    s.output.exposure = Some(12.0);
                    s.output.exposure_ev100 = Some(14.0)
                }),
            ),
            ("output.exposure_ev100", Box::new(|s| s.output.exposure_ev100 = Some(40.0))),
            ("output.exposure_compensation_ev", Box::new(|s| s.output.exposure_compensation_ev = f64::NAN)),
            ("output.auto_exposure_min_ev100", Box::new(|s| s.output.auto_exposure_min_ev100 = -20.0)),
            ("output.auto_exposure_max_ev100", Box::new(|s| s.output.auto_exposure_max_ev100 = -1.0)),
        ];
        for (field, break_it) in cases {
            let mut s = Scene::default_scene();
            break_it(&mut s);
            let e = s.validate().expect_err(field);
            assert_eq!(e.field, field, "{e}");
            let msg = e.to_string();
            assert!(msg.contains("allowed"), "{msg}");
        }
    }

    /// A light cluster grid whose lists would not fit in a storage binding
    /// is refused, naming the field, the clusters and the lights; the
    /// default grid takes the most lights at 4K.
    #[test]
    fn light_lists_that_would_not_fit_are_refused() {
        let mut s = Scene::default_scene();
        let light =
            media::Light { position_m: [0.0, 0.0, 2000.0], intensity_cd: Some(1000.0), ..media::Light::default() };
        s.lights = vec![light; media::MAX_LIGHTS];
        (s.output.width, s.output.height) = (3840, 2160);
        s.validate().unwrap();
        assert_eq!(s.quality.light_clusters(1920, 1080), [20, 12, 32]);
        s.quality.light_cluster_froxels = [2, 2, 1];
        let e = s.validate().unwrap_err();
        assert_eq!(e.field, "quality.light_cluster_froxels", "{e}");
        let msg = e.to_string();
        assert!(
            msg.contains("160 x 90 x 64 clusters at 3840x2160 with 1024 lights") && msg.contains("128 MiB"),
            "{msg}"
        );
    }

    /// Auto epipolar resolution: 1024 x 256 at 1080p, scaled with the diagonal.
    #[test]
    fn epipolar_resolution_scales_with_the_screen() {
        let q = Quality::default();
        assert_eq!(q.epipolar_resolution(1920, 1080), (1024, 256));
        // Twice the samples at 4K: 1024 sqrt(2) = 1448.2, 256 sqrt(2) = 362.
        assert_eq!(q.epipolar_resolution(3840, 2160), (1448, 360));
        let (s4, n4) = q.epipolar_resolution(3840, 2160);
        assert!(s4 * n4 <= 2 * 1024 * 256, "{s4} x {n4}");
        assert_eq!(q.epipolar_resolution(320, 180), (416, 104));
        let fixed = Quality { slices: 300, samples_per_slice: 100, ..Quality::default() };
        assert_eq!(fixed.epipolar_resolution(1920, 1080), (300, 100));
    }

    /// Neither exposure set: auto; either set: that one.
    #[test]
    fn exposure_modes_follow_the_fields_set() {
        let auto = Scene::default_scene().output.exposure_mode();
        assert_eq!(auto, Exposure::Auto { compensation_ev: 0.0, min_ev100: 0.0, max_ev100: 18.0 });
        let fixed = Scene::from_toml("[output]\nexposure = 12.0\n", "t").unwrap();
        assert_eq!(fixed.output.exposure_mode(), Exposure::Fixed(12.0));
        let camera = Scene::from_toml("[output]\nexposure_ev100 = 14.5\n", "t").unwrap();
        assert_eq!(camera.output.exposure_mode(), Exposure::Ev100(14.5));
    }

    #[test]
    fn tonemap_names_parse() {
        let s = Scene::from_toml("[output]\ntonemap = \"clamp\"\n", "t").unwrap();
        assert_eq!(s.output.tonemap, Tonemap::Clamp);
        assert!(Scene::from_toml("[output]\ntonemap = \"filmic\"\n", "t").is_err());
    }
}

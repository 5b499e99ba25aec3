//! The sizes, counts and thresholds that WGSL shares with Rust. shaders.rs
//! injects each into every shader's prelude; the stages and their CPU twins
//! re-export the ones they own, so that each reads where it is used. They
//! live here, below every stage, because every shader's prelude needs them.

// The atmosphere's tables (atmosphere/, twinned in reference/).
/// Texels along x_mu (the view direction) of the optical depth table.
pub const OPTICAL_DEPTH_LUT_WIDTH: u32 = 512;

/// Texels along x_r (the altitude) of the optical depth table.
pub const OPTICAL_DEPTH_LUT_HEIGHT: u32 = 128;

/// Trapezoidal intervals per texel when the table is built.
pub const OPTICAL_DEPTH_LUT_STEPS: u32 = 500;

/// Texels along mu_s (cos of the sun's zenith) of the multiple-scattering table.
pub const MULTIPLE_SCATTERING_LUT_WIDTH: u32 = 64;

/// Texels along the altitude of the multiple-scattering table.
pub const MULTIPLE_SCATTERING_LUT_HEIGHT: u32 = 32;

/// rgba tiles per multiple-scattering texel, side by side along x in its
/// texture (reference::multiple_scattering::MultipleScatteringTexel).
pub const MULTIPLE_SCATTERING_LUT_TILES: u32 = 3;

/// Rings of equal solid angle (and azimuths per ring) over which each
/// multiple-scattering texel integrates.
pub const MULTIPLE_SCATTERING_RINGS: u32 = 16;

/// Midpoint steps along each of those rays (Hillaire 2020 uses 20).
pub const MULTIPLE_SCATTERING_STEPS: u32 = 20;

/// Texels along mu_s of the sky irradiance table (Bruneton 2017's 64 x 16).
pub const SKY_IRRADIANCE_LUT_WIDTH: u32 = 64;

/// Texels along the altitude of the sky irradiance table.
pub const SKY_IRRADIANCE_LUT_HEIGHT: u32 = 16;

/// Rings (and azimuths per ring) of the upper hemisphere per irradiance texel.
pub const SKY_IRRADIANCE_RINGS: u32 = 8;

/// Midpoint steps along each sky ray of the irradiance table.
pub const SKY_IRRADIANCE_STEPS: u32 = 24;

// The far level's passes and buffers (far/).
pub const REFINE_WORKGROUP_SIZE: u32 = 256;

pub const MINMAX_WORKGROUP_SIZE: u32 = 256;

/// Most leaves of a slice's tree: its texture row holds 2 x leaves nodes,
/// within WebGPU's guaranteed 8192 texels.
pub const MAX_TREE_LEAVES: u32 = 4096;

pub const MARCH_WORKGROUP_SIZE: u32 = 64;

/// Threads per workgroup of slice_ends.wgsl (one slice each).
pub const SLICE_ENDS_WORKGROUP_SIZE: u32 = 64;

/// Texels of the largest box of texels that one leaf's PCF footprints
/// touch: a leaf is at most 2 sqrt(2) texels long (tree_leaves), so its box
/// spans at most 5 texels a side.
pub const LEAF_BOX_TEXELS: u32 = 25;

/// WebGPU's guaranteed limit on workgroups per dispatch dimension; the
/// fallback pass spreads larger counts over y.
pub const MAX_WORKGROUPS_PER_DIMENSION: u32 = 65_535;

/// Slots of the far level's counter buffer.
pub const FAR_COUNTERS: u32 = 12;

/// The far level's GPU counters, by slot.
#[derive(Debug, Clone, Copy)]
pub enum Counter {
    RayMarched = 0,
    Interpolated = 1,
    FallbackPixels = 2,
    TreeNodesVisited = 3,
    ShadowMapFetches = 4,
    /// Where the march batch in flight starts in the march list.
    MarchBase = 5,
    /// Where the next batch will start (march_args.wgsl).
    NextMarchBase = 6,
    /// Of ShadowMapFetches, those of the tree build.
    TreeBuildFetches = 7,
    /// Of ShadowMapFetches, those of the fallback pixels' marches.
    FallbackFetches = 8,
    /// Of RayMarched (the march list), those the sky-view table served.
    SkyViewSamples = 9,
    /// Pixels the sky-view table served (neither interpolated nor marched).
    SkyViewPixels = 10,
    /// Of TreeNodesVisited, those of the fallback pixels' marches.
    FallbackTreeNodes = 11,
}

// The far level's epipolar geometry (far/epipolar.rs).
/// Gain `a` of the sample distribution u = x (1 - a + a x): samples are
/// (1 - a) times the uniform spacing apart at the epipole and (1 + a) times
/// at the far end. WGSL gets it from the shader prelude.
pub const EPIPOLAR_DENSITY_GAIN: f64 = 0.5;

/// Below this w the epipole counts as infinitely far (it would lie more than
/// about 1e30 pixels away).
pub const EPIPOLE_MIN_W: f64 = 1e-30;

// The far level's min-max trees (far/minmax.rs).
/// Slack (texels) added around each leaf's stretch of line. WGSL gets this
/// and the two constants below from the shader prelude (volsky::shaders).
pub const LEAF_MARGIN_TEXELS: f64 = 0.01;

/// How far (texels) a slice's line reaches back before the camera's
/// projection, where the map does. In theory every ray of the slice projects
/// ahead of the camera, but a ray within a hair of the sun's direction
/// projects to nearly one point, on either side by rounding; without this
/// its whole march would fall off the tree and count as lit (measured on the
/// 320x180 horizon view: mean FLIP 0.0093 with it, 0.0097 without).
pub const LINE_BACK_TEXELS: f64 = 2.0;

/// The shortest section (in leaves) along the line; see LineSection::new.
pub const SECTION_POINT_LEAVES: f64 = 1e-3;

// The far level's march (far/march.rs).
/// Below this transmittance in every channel the march stops (WGSL gets it
/// from the shader prelude).
pub const FAR_MIN_TRANSMITTANCE: f64 = 1e-4;
/// The march reads the multiple-scattering table at the ends and middle of
/// every this many steps and interpolates it between (WGSL gets it from
/// the shader prelude).
pub const FAR_MS_STRIDE: u32 = 4;

// Sample refinement (far/refinement.rs).
/// The log length that stands for an invalid sample in refinement's tests.
pub const REFINE_INVALID_LOG_LENGTH: f64 = -1.0e30;

// The unwarp (far/unwarp.rs).
/// A pixel whose neighbours give it less bilateral support than a quarter of
/// one matching sample marches its own ray. Measured: from orbit, mean FLIP
/// against brute force 0.0157 at 1e-3, 0.0127 here (3 % of the pixels
/// marched), 0.0097 at 0.5; on the default scene at 1080p 63, 568 and 4036
/// fallback pixels.
pub const UNWARP_MIN_TOTAL_WEIGHT: f64 = 0.25;

// The sky-view table (far/sky_view.rs).
/// Texels over the azimuth from the sun, 0 .. pi: 0.95 degrees each.
pub const SKY_VIEW_LUT_WIDTH: u32 = 192;

/// Texels over the angle above the horizon (square-root spaced: from the
/// ground, the first row above the horizon is 0.006 degrees up, the last
/// row spacing 1.4 degrees).
pub const SKY_VIEW_LUT_HEIGHT: u32 = 128;

/// Equal steps per texel's ray. Against 512-step brute force at 640x360,
/// a view from 6 km with three fifths of the frame served by the table
/// (lavapipe): mean FLIP 0.00363 at 128 steps, 0.00341 at 256, 0.00337 at
/// 512, 0.00338 at 1024; the march without the table 0.00328. 256 steps
/// of 24 576 rays is a fifth of the far level's march at 1080p.
pub const SKY_VIEW_STEPS: u32 = 256;

/// The table's lowest row lies this far above the planet's horizon: the
/// ray tangent to the sphere is where f32 and f64 disagree on whether it
/// meets the ground (at 12 km, 23 % apart in red). At 1 m altitude the
/// lowest row's ray still clears the ground by 3.6 m. units: rad
pub const SKY_VIEW_HORIZON_MARGIN: f64 = 1.0e-3;

// The probes (probe/).
/// Floats per input of probe_functions.wgsl, in this order:
/// 0..3 layer densities (Rayleigh, Mie, ozone), 3 Rayleigh phase, 4 Mie phase,
/// 5..7 table uv, 7..9 (r, mu) back from uv, 9..12 table columns,
/// 12..15 transmittance to the sun, 15..18 transmittance to the top,
/// 18 distance to top, 19 distance to bottom, 20 ray hits ground (0/1),
/// 21..24 transmittance along the ray over half its length in the atmosphere,
/// 24 chen2011's rectified lit fraction, 25..28 the air's source at
/// (0, 0, r) towards -dir (dir and the sun in the xz plane at mu and mu_s,
/// the sun's visibility (1 + mu) / 2), 28..31 carry_by_source of that
/// source from the transmittance to the top to the half ray's over a
/// stretch of 1 km (taken away for mu_s <= 0.3), 31..34 the far march's
/// interpolated multiple-scattering source (quadratic_multiple_scattering
/// of the per-unit terms 2 km behind, at and ahead of the point, at 0.3).
pub const PROBE_OUTPUTS: usize = 34;

/// Threads per workgroup of the probe shaders (one input row each).
pub const PROBE_WORKGROUP_SIZE: u32 = 64;

/// Rows of four floats per case of probe_unwarp.wgsl (probe::Probe::unwarp).
pub const PROBE_UNWARP_ROWS: u32 = 16;

/// Floats per case that probe_unwarp.wgsl writes.
pub const PROBE_UNWARP_OUTPUTS: u32 = 8;

/// Rows of four floats per case of probe_refinement.wgsl.
pub const PROBE_REFINEMENT_ROWS: u32 = 3;

/// Floats per case that probe_refinement.wgsl writes.
pub const PROBE_REFINEMENT_OUTPUTS: u32 = 4;

/// Input rows (of four floats) per case of probe_media.wgsl.
pub const PROBE_MEDIA_ROWS: u32 = 3;

/// Floats out per case of probe_media.wgsl.
pub const PROBE_MEDIA_OUTPUTS: u32 = 8;

// The composite (composite/).
/// Threads of the exposure pass's single workgroup.
pub const EXPOSURE_WORKGROUP_SIZE: u32 = 256;

// The near level's media (params::media, world::media, common::media).
/// A fog spheroid's density reaches 0 at this many of its falloff lengths
/// (eq. 1's r ((1 - ratio) + 2 ratio f)) from its centre: eq. 1's
/// exp(-d / l) less exp(-SPHEROID_SUPPORT), rescaled to 1 at the centre,
/// so that it is continuous and has bounded support. units: 1
pub const SPHEROID_SUPPORT: f64 = 4.0;

/// Contrast of the fog's noise field: f = 1/2 + this times the octaves'
/// normalised sum, clamped to [0, 1]. Improved noise rarely leaves
/// [-0.5, 0.5], so 1 spreads f over most of [0, 1]. units: 1
pub const NOISE_CONTRAST: f64 = 1.0;

/// Shift of each noise octave's lattice off the previous one's, so that
/// their zeros (at every lattice point) do not line up. units: noise cells
pub const NOISE_OCTAVE_SHIFT: f64 = 19.19;

/// Height fog towards the sun at or below the local horizontal: mu at
/// least this times sqrt(H / R), where a flat planet's optical depth
/// H rho / mu equals a sphere's sqrt(pi R H / 2) rho along the horizon
/// (the Chapman function's limit): sqrt(2 / pi). units: 1
pub const HEIGHT_FOG_GRAZING_MU_FACTOR: f64 = 0.797_884_560_802_865_4;

/// Local lights' irradiance is I / max(d, this)^2: a lamp has a size, and
/// a ray through the point itself would otherwise see infinite radiance.
/// units: m
pub const LIGHT_MIN_DISTANCE_M: f64 = 0.25;

/// A shadowed spot's shadow map starts this far from the light. units: m
pub const SPOT_SHADOW_NEAR_M: f64 = 0.5;
/// A point is lit by a shadowed spot while its distance along the spot's
/// axis, less SPOT_SHADOW_BIAS_M plus SPOT_SHADOW_BIAS_SLOPE times that
/// distance, is at most the map's (the terrain's own triangles and the
/// texels' footprint on slopes would otherwise shadow the ground that they
/// are). units: m, 1
pub const SPOT_SHADOW_BIAS_M: f64 = 1.0;
pub const SPOT_SHADOW_BIAS_SLOPE: f64 = 0.01;

/// FogVolume.shape on the GPU.
pub const FOG_VOLUME_BOX: u32 = 0;
pub const FOG_VOLUME_ELLIPSOID: u32 = 1;

/// Flags of integrate_media_scattering: the air takes part; the ambient
/// terms (the air's multiple scattering, the sky's light on the fog) are
/// added.
pub const MEDIA_AIR: u32 = 1;
pub const MEDIA_AMBIENT: u32 = 2;

/// Most loop iterations (back-edges, all loops together) that one
/// invocation of a brute-force chunk may take. Mesa's llvmpipe, the tests'
/// adapter, ends every loop of an invocation silently once they have
/// taken 65 535 iterations between them (LP_MAX_TGSI_LOOP_ITERATIONS), and
/// long invocations risk a GPU's watchdog elsewhere; brute force through
/// fog splits each pixel's march into chunks that stay under this
/// (world::media::Media::loop_iterations_per_step). units: iterations
pub const BRUTE_CHUNK_LOOP_BUDGET: u32 = 60_000;

// The near level's froxels (near/, common::froxel).
/// d0 of the froxels' depth slices: slice boundary u in [0, 1] lies at
/// d0 ((1 + split / d0)^u - 1), so slices start about d0 ln(1 + split /
/// d0) / depth thick (0.7 m with 64 slices to 1.5 km) and grow
/// exponentially to the split. units: m
pub const FROXEL_DEPTH_SCALE_M: f64 = 8.0;

/// Threads per workgroup of light_lists.wgsl (one light cluster each).
pub const LIGHT_LIST_WORKGROUP_SIZE: u32 = 64;

/// Workgroup of froxel_lighting.wgsl (one froxel per thread).
pub const FROXEL_WORKGROUP_SIZE: (u32, u32, u32) = (4, 4, 4);

/// How far, in depth slices, a pixel's lookup into the froxel volume is
/// dithered (a hash of the pixel, centred on 0): it trades the slices'
/// banding for noise finer than a froxel. units: slices
pub const NEAR_LOOKUP_DITHER: f64 = 0.5;
/// A pixel's own height-fog optical depth to the near level's end
/// (composite.wgsl's pixel_height_fog_depth) is a sum of this many chords
/// before the split's blend zone and as many in it: each exact for an
/// altitude linear along it, and the sphere bends a chord of length l by
/// l^2 / 8R at most (0.05 m for 1.6 km chords, against scale heights of
/// tens of metres). units: 1
pub const NEAR_HEIGHT_FOG_CHORDS: u32 = 4;
/// The least opacity (1 - T, per channel) that the near level's lookup
/// divides by when it takes a source from the froxels' in-scattered light
/// (common::froxel::near_lookup): below it the ratio is rounding. units: 1
pub const NEAR_OPACITY_FLOOR: f64 = 1.0e-4;
/// The height fog's optical depth at which the froxels' T e^tau stops
/// growing (T has underflowed towards 0 in f32 by e^-87). units: 1
pub const NEAR_HEIGHT_FOG_DEPTH_MAX: f64 = 60.0;
/// How much the whole ray's mean source weighs against the source of the
/// slice that a pixel's ray ends in, where the pixel's own height fog
/// changes the near level's opacity (common::froxel::near_lookup): the
/// ray's opacity enters times this, the slice's whole. units: 1
pub const NEAR_SOURCE_MEAN_WEIGHT: f64 = 0.01;

/// quality.halo_froxels' default: a local light's halo (the peak of its
/// inverse square, which a froxel grid cannot hold across the screen) is
/// integrated per pixel within this many froxels' widths of the light
/// (near::froxel::light_halo_radius), and the froxels hold the smooth
/// rest (common::media_scattering::light_falloff_smooth), averaged along
/// each slice's segment (froxel_lighting.wgsl). units: froxels
pub const HALO_FROXELS: f64 = 2.0;
/// A lamp seen directly (composite.wgsl's lamp_radiance) is hidden by
/// terrain nearer than its distance less this: lamps stand on the ground.
/// units: m
pub const LAMP_DEPTH_MARGIN_M: f64 = 1.0;
/// Pixels along each side of a lamp list's screen tile (composite::lamps).
pub const LAMP_TILE_PIXELS: u32 = 16;
/// Threads per workgroup of lamp_lists.wgsl (one screen tile each).
pub const LAMP_LIST_WORKGROUP_SIZE: u32 = 64;
/// The halo's radius is at least this: twice LIGHT_MIN_DISTANCE_M keeps
/// the smooth part under the inverse square everywhere. units: m
pub const HALO_MIN_RADIUS_M: f64 = 1.0;
/// Samples of near_halos' quadrature along a pixel's chord through each
/// halo, equiangular about the light (the inverse square cancels). units: 1
pub const HALO_SAMPLES: u32 = 6;

/// froxel_lighting's quadrature of a local light over a froxel's segment
/// samples equiangular about the light as if the segment passed it at
/// least this many halo radii away, where the smooth part
/// (light_falloff_smooth, flat at 2 / r^2 within r) stops growing: the
/// integrand, the smooth part times (h_s^2 + u^2), then stays within
/// [1, 1.5]. units: halo radii
pub const FROXEL_LIGHT_SAMPLING_RADIUS: f64 = std::f64::consts::FRAC_1_SQRT_2;
/// Its strata are at most this wide in angle about the light: the angle
/// over which the phase function and the spot's cone change little for
/// the fog's forward lobes (Henyey-Greenstein g up to about 0.8 is some
/// 0.2 rad wide). units: rad
pub const FROXEL_LIGHT_STRATUM_RAD: f64 = 0.25;
/// And at most this many strata (a segment through the light spans pi):
/// only the froxels that a light's segment passes within a slice's
/// length of it take more than one. units: 1
pub const FROXEL_LIGHT_STRATA: u32 = 12;

/// Texels of the fog's light-space shadow volume along u, v (across the
/// sun's rays) and w (along them): the clusters' and volumes' optical
/// depth towards the sun, built once a frame (near::FogShadow) for the
/// near and far levels' fog self-shadowing; brute force marches instead.
pub const FOG_SHADOW_TEXELS: [u32; 3] = [128, 128, 128];

/// integrate_media_scattering / get_media_source flag: the fog's
/// self-shadowing from the light-space shadow volume (near and far
/// levels) instead of a march towards the sun (brute force).
pub const MEDIA_SHADOW_VOLUME: u32 = 4;

/// Texels of the fog's density volume (the clusters' and volumes'
/// extinction, scattering and phase over their box, which the far level
/// samples): at most this many across the longer horizontal side, and
/// this many in height.
pub const FOG_DENSITY_TEXELS: [u32; 3] = [128, 128, 64];

/// Midpoint steps through the fog's density volume of a pixel's own
/// transmittance in the far level's unwarp.
pub const FAR_FOG_TRANSMITTANCE_STEPS: u32 = 16;

/// Midpoint steps over the split's blend zone of the far level's
/// transmittance (common::far_march::far_transmittance): the zone is a
/// fraction of the split, where air and fog vary little.
pub const FAR_BLEND_STEPS: u32 = 8;

// The ali2016 baseline (baselines/ali.rs).
/// Offset in texels of the four PCF lookups of its soft shadow
/// (common::soft_shadow): a tent filter 4 texels wide, twice brute force's.
pub const ALI_SOFT_SHADOW_OFFSET_TEXELS: f64 = 1.0;
/// Range (depth) weight of its joint bilateral upsampling: a texel whose
/// ray is e^sigma times longer or shorter than the pixel's weighs e^-1 of
/// one of equal length. Measured on the default view at 320x180 against
/// the full-resolution march (tests/baselines.rs, lavapipe), mean FLIP on
/// depth-edge pixels / whole image: 0.03: 0.0536 / 0.0183, 0.1: 0.0534 /
/// 0.0135, 0.3: 0.0510 / 0.0120, 0.5: 0.0566 / 0.0125, 1.0: 0.0612 /
/// 0.0129, plain bilinear (100): 0.1660 / 0.0199.
pub const ALI_BILATERAL_SIGMA: f64 = 0.3;
/// Below this total weight (bilinear times range) a pixel takes the texel
/// of the nearest length alone.
pub const ALI_MIN_TOTAL_WEIGHT: f64 = 1e-4;
/// Its default march resolution divisor per axis (quality.subsample): the
/// paper's quarter resolution.
pub const ALI_SUBSAMPLE: u32 = 4;

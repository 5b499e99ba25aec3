//! One frame, top to bottom: tables, shadow map, scene, volumetric light,
//! composite, readback. `Renderer` keeps the state that survives frames
//! (pipelines, the optical depth table, terrain, targets).

use crate::atmosphere::{OpticalDepthLut, SkyLuts};
use crate::baselines::ali::Ali;
use crate::baselines::brute::Brute;
use crate::composite::Composite;
use crate::error::{Error, ParamError, Result};
use crate::far::{DebugView, Far, FarSetup, SampleStats};
use crate::gpu::FrameBindings;
use crate::gpu::{Context, Readback, Timer};
use crate::near::{Near, NearSetup};
use crate::params::{Atmosphere, Scene, Terrain};
use crate::reference::media::{MediaFrame, SpotShadowView};
use crate::reference::tonemap::ExposureReading;
use crate::resources::media::MediaBuffers;
use crate::resources::uniforms::{GpuAtmosphere, GpuFrame};
use crate::resources::{OutputTargets, VolumeTargets};
use crate::scene::{ScenePass, SceneTargets, ShadowMap, ShadowMapPass, SpotShadowPass, TerrainBuffer};
use crate::world::media::Media;
use crate::world::{FrameSetup, Heightfield};

/// The volumetric method that fills in-scattering and transmittance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Per-pixel ray march with a shadow-map test at every step.
    Brute,
    /// The far level: epipolar sampling with 1D min-max trees (ES + VFC).
    Volsky,
    /// Engelhardt and Dachsbacher 2010: volsky's epipolar sampling,
    /// refinement and interpolation, with every marched ray taking
    /// quality.steps equal steps and a shadow-map test at each (no tree).
    Engelhardt2010,
    /// Ali, Kolivand and Sunar 2016: brute force's equal-step march at one
    /// ray per quality.subsample^2 pixels with soft shadows, then joint
    /// bilateral upsampling guided by depth.
    Ali2016,
    /// Chen, Baran, Durand and Jarosz 2011: the shadow map rectified into
    /// epipolar space (resampled along each slice's line), a 1D min-max
    /// tree per row, and quality.steps equal steps, with volsky's epipolar
    /// sampling, refinement and interpolation.
    Chen2011,
}

impl Method {
    pub const ALL: &'static [Method] =
        &[Method::Brute, Method::Volsky, Method::Engelhardt2010, Method::Chen2011, Method::Ali2016];

    pub fn name(self) -> &'static str {
        match self {
            Method::Brute => "brute",
            Method::Volsky => "volsky",
            Method::Engelhardt2010 => "engelhardt2010",
            Method::Ali2016 => "ali2016",
            Method::Chen2011 => "chen2011",
        }
    }

    /// Whether the method draws the scene's fog and local lights with
    /// volsky's near level in front of its own far level: volsky, and the
    /// epipolar baselines, whose papers have no local lights or varying
    /// density (their nearest faithful extension: Algorithm 1's froxels up
    /// to the split, their own epipolar march behind it, with the fog).
    /// Brute force and ali2016 march the media per pixel.
    pub fn uses_near_level(self) -> bool {
        self.far_visibility().is_some()
    }

    /// The far level's visibility of an epipolar method (None for brute
    /// force and ali2016).
    pub fn far_visibility(self) -> Option<crate::far::FarVisibility> {
        use crate::far::FarVisibility;
        match self {
            Method::Volsky => Some(FarVisibility::Tree),
            Method::Engelhardt2010 => Some(FarVisibility::PerStep),
            Method::Chen2011 => Some(FarVisibility::Rectified),
            Method::Brute | Method::Ali2016 => None,
        }
    }

    /// The step count the method marches its rays with: quality.steps for
    /// equal steps, quality.far_steps for volsky's growing ones.
    pub fn steps(self, quality: &crate::params::Quality) -> u32 {
        match self {
            Method::Volsky => quality.far_steps,
            Method::Brute | Method::Engelhardt2010 | Method::Chen2011 | Method::Ali2016 => quality.steps,
        }
    }

    pub fn parse(s: &str) -> std::result::Result<Method, ParamError> {
        Method::parse_field("--method", s)
    }

    /// As parse, with the error naming `field` (a flag that takes a list, say).
    pub fn parse_field(field: &str, s: &str) -> std::result::Result<Method, ParamError> {
        Method::ALL.iter().copied().find(|m| m.name() == s).ok_or_else(|| ParamError {
            field: field.into(),
            value: s.into(),
            allowed: Method::ALL.iter().map(|m| m.name()).collect::<Vec<_>>().join(", "),
        })
    }
}

struct SizedTargets {
    scene: SceneTargets,
    volume: VolumeTargets,
    output: OutputTargets,
    hdr_readback: Readback,
    ldr_readback: Readback,
}

#[derive(Debug, Clone, Default)]
pub struct RenderOptions {
    /// Also read the shadow map back (for the CPU reference).
    pub read_shadow_map: bool,
    /// A far-level debug view painted over the display image (method volsky).
    pub debug: DebugView,
    /// The frame's number in a sequence: the near level's depth jitter
    /// moves with it (near::frame_jitter); 0 for a single render.
    pub frame_index: u32,
    /// `--debug froxels`: this depth slice of the near level's froxels
    /// (fog extinction and lights per cluster) over the image.
    pub debug_froxels: Option<u32>,
    /// Leave the images on the GPU: the frame's `hdr` and `ldr` come back
    /// empty, and a viewer shows [`Renderer::display_texture`] instead of
    /// paying for two full-size copies and their reads every frame.
    pub keep_images_on_gpu: bool,
    /// Skip the passes whose inputs did not change since the last frame
    /// (an interactive viewer): the sun's shadow map when neither the sun
    /// nor the camera moved, and then the far level's trees when its slices
    /// are the same too. Off for benchmarks, whose every frame pays for
    /// every pass.
    pub reuse_unchanged: bool,
}

/// Per-frame measurements for `--stats-json` and benchmarks.
#[derive(Debug, Clone)]
pub struct FrameStats {
    pub adapter: String,
    pub width: u32,
    pub height: u32,
    pub method: String,
    /// (pass, GPU ms) from timestamp queries; empty if the adapter has none.
    pub passes: Vec<(String, f64)>,
    /// Sum of `passes`, or the CPU wall-clock time of the frame without timestamps.
    pub total_ms: f64,
    pub timing: &'static str,
    /// The far level's sample counts (method volsky only).
    pub samples: Option<SampleStats>,
    /// What the volumetric pass did, in counts that carry over from one
    /// adapter to another.
    pub work: WorkCounts,
    /// The near level's grid and light lists (frames that have one).
    pub near: Option<NearStats>,
}

/// The near level of a frame, for `--stats-json`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct NearStats {
    /// Froxels along x, y and depth.
    pub froxels: [u32; 3],
    /// Light clusters along x, y and depth.
    pub light_clusters: [u32; 3],
    /// units: m
    pub split_m: f64,
    pub lights: u32,
    /// Lights in a light cluster's list, mean and most.
    pub lights_per_cluster_mean: f64,
    pub lights_per_cluster_max: u32,
    /// Lights in a screen tile's halo list (near_halos: the lights whose
    /// halo each pixel integrates), mean and most.
    pub halos_per_tile_mean: f64,
    pub halos_per_tile_max: u32,
}

/// The volumetric pass's work in one frame: what a GPU pays for whatever
/// its speed, so that methods compare on any adapter (benchmarks report it
/// beside times).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct WorkCounts {
    /// Rays marched: every pixel for brute force; epipolar samples and
    /// fallback pixels for volsky.
    pub rays_marched: u64,
    /// Shadow-map texels read (4 per PCF lookup; volsky's tree builds too).
    pub shadow_map_fetches: u64,
    /// Min-max tree nodes read (volsky).
    pub tree_nodes_visited: u64,
    /// Texels of the atmosphere's tables (optical depth, multiple
    /// scattering, sky irradiance, sky view) that the volumetric passes
    /// read: 4 per bilinear lookup, each TABLE_TEXEL_BYTES (common::table_count).
    /// The per-frame sky-view table's build counts; the scene, the composite
    /// and the tables built once per atmosphere do not.
    pub table_texels: u64,
}

impl WorkCounts {
    /// Bytes of table texels read.
    pub fn table_bytes(&self) -> u64 {
        self.table_texels * TABLE_TEXEL_BYTES
    }
}

/// Bytes per texel of the atmosphere's tables and the sky view's
/// (gpu::TABLE_FORMAT, RGBA f32; tests/gpu.rs checks the two agree).
pub const TABLE_TEXEL_BYTES: u64 = 16;

/// The table_reads buffer: two u32 words.
const TABLE_READS_BYTES: u64 = 8;

/// A rendered frame, read back.
pub struct Frame {
    pub width: u32,
    pub height: u32,
    /// Linear radiance, RGBA f32 per pixel, row-major. units: W m^-2 sr^-1 nm^-1
    pub hdr: Vec<f32>,
    /// Display image, sRGB RGBA8, row-major.
    pub ldr: Vec<u8>,
    /// The exposure the display image was made at.
    pub exposure: ExposureReading,
    pub setup: FrameSetup,
    /// Shadow-map depths, row-major, if asked for.
    pub shadow_map: Option<Vec<f32>>,
    pub stats: FrameStats,
}

pub struct Renderer {
    ctx: Context,
    lut: OpticalDepthLut,
    sky_luts: SkyLuts,
    lut_atmosphere: Option<Atmosphere>,
    shadow_map_pass: ShadowMapPass,
    spot_shadow_pass: SpotShadowPass,
    scene_pass: ScenePass,
    brute: OnFirstUse<Brute>,
    ali: OnFirstUse<Ali>,
    far: OnFirstUse<Far>,
    near: Near,
    composite: Composite,
    terrain: Option<(Terrain, f64, TerrainBuffer)>,
    shadow_map: Option<ShadowMap>,
    targets: Option<((u32, u32), SizedTargets)>,
    timer: Timer,
    /// The frame's uniform buffers, written each frame.
    uniforms: Uniforms,
    /// The frame's fog and lights (group 0's media bindings).
    media: MediaBuffers,
    /// The last frame's method (the far resources and the uniforms are
    /// those of the last epipolar one), for checks that replay it; None
    /// before one.
    last_method: Option<Method>,
    /// The last frame's near level, if it had one.
    last_near: Option<NearSetup>,
    /// What the sun's shadow map holds: the view it was drawn for (None
    /// after the terrain or the map was rebuilt). A frame whose sun and
    /// camera have not moved keeps it and skips the pass.
    shadow_map_view: Option<ShadowMapView>,
}

/// A method's passes, made by the first frame that uses them: their
/// pipelines are most of a renderer's start-up (on lavapipe, 0.4 to 0.5 s
/// each for brute force, ali2016 and the far level, of 2 s in all), and
/// most renderers draw one or two of the methods. The passes every frame
/// runs (shadow map, scene, near level, composite) are made at once.
struct OnFirstUse<T>(Option<T>);

impl<T> OnFirstUse<T> {
    fn get(&mut self, ctx: &Context, make: fn(&Context) -> T) -> &mut T {
        self.0.get_or_insert_with(|| make(ctx))
    }

    /// The passes, once a frame has made them; else an error naming what
    /// needed them.
    fn made(&self, what: &str) -> Result<&T> {
        self.0.as_ref().ok_or_else(|| Error::Gpu(format!("{what} needs a frame of a method that uses it first")))
    }
}

/// The inputs of the sun's shadow map beyond the terrain: its projection
/// and the camera position its vertices are relative to.
#[derive(Debug, Clone, Copy, PartialEq)]
struct ShadowMapView {
    light_from_camera: glam::DMat4,
    camera_position: glam::DVec3,
}

/// The frame's uniform buffers (group 0's first two bindings), and its
/// count of table texel reads (group 0's table_reads), made once.
struct Uniforms {
    atmosphere: wgpu::Buffer,
    frame: wgpu::Buffer,
    table_reads: wgpu::Buffer,
    table_reads_readback: Readback,
}

impl Uniforms {
    fn new(ctx: &Context) -> Self {
        Self {
            atmosphere: ctx.uniform_buffer("atmosphere", &<GpuAtmosphere as bytemuck::Zeroable>::zeroed()),
            frame: ctx.uniform_buffer("frame", &<GpuFrame as bytemuck::Zeroable>::zeroed()),
            table_reads: ctx.create_buffer(
                "table_reads",
                TABLE_READS_BYTES,
                wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::COPY_SRC,
            ),
            table_reads_readback: Readback::new_buffer(ctx, "table_reads readback", TABLE_READS_BYTES),
        }
    }

    /// The table texels that the last submitted frame's volumetric passes
    /// read (common::table_count: a low and a high u32 word).
    fn read_table_texels(&self, ctx: &Context) -> Result<u64> {
        let bytes = ctx.read_buffer(&self.table_reads_readback.buffer)?;
        let words: &[u32] = bytemuck::cast_slice(&bytes);
        Ok(words[0] as u64 | (words[1] as u64) << 32)
    }

    fn write(&self, ctx: &Context, atmosphere: &GpuAtmosphere, frame: &GpuFrame) {
        ctx.queue.write_buffer(&self.atmosphere, 0, bytemuck::bytes_of(atmosphere));
        ctx.queue.write_buffer(&self.frame, 0, bytemuck::bytes_of(frame));
    }
}

/// The frame's group-0 bindings, from the pieces of the renderer that hold them.
fn frame_bindings<'a>(
    uniforms: &'a Uniforms,
    lut: &'a OpticalDepthLut,
    shadow_map: &'a ShadowMap,
    terrain: &'a TerrainBuffer,
    sky_luts: &'a SkyLuts,
    media: &'a MediaBuffers,
) -> FrameBindings<'a> {
    FrameBindings {
        atmosphere: &uniforms.atmosphere,
        frame: &uniforms.frame,
        optical_depth_lut: &lut.view,
        shadow_map: &shadow_map.view,
        terrain_heights: &terrain.buffer,
        multiple_scattering_lut: &sky_luts.multiple_scattering_view,
        sky_irradiance_lut: &sky_luts.sky_irradiance_view,
        media: &media.uniform,
        fog_spheroids: media.spheroids(),
        fog_clusters: media.clusters(),
        fog_volumes: media.volumes(),
        lights: media.lights(),
        fog_shadow: &media.fog_shadow,
        fog_density: &media.fog_density,
        spot_shadow_matrices: media.spot_shadow_matrices(),
        spot_shadow_atlas: &media.spot_shadow_atlas.view,
        table_reads: &uniforms.table_reads,
    }
}

/// The far level's setup for an epipolar method's visibility (the
/// sky-view table is volsky's alone), and behind a near level a far level
/// that starts at the blend zone (the sky-view table has neither the zone
/// nor the fog).
fn far_setup(
    scene: &Scene,
    visibility: crate::far::FarVisibility,
    setup: &FrameSetup,
    terrain_top_z: f64,
    debug: DebugView,
    near_setup: &NearSetup,
) -> FarSetup {
    let mut f = FarSetup::new(scene, setup, terrain_top_z, debug);
    f.visibility = visibility;
    if visibility != crate::far::FarVisibility::Tree {
        f.sky_view = false;
    }
    if near_setup.enabled {
        f.start_distance = near_setup.blend_start;
        f.sky_view = false;
    }
    f
}

impl Renderer {
    pub fn new(ctx: &Context) -> Self {
        Self {
            ctx: ctx.clone(),
            lut: OpticalDepthLut::new(ctx),
            sky_luts: SkyLuts::new(ctx),
            lut_atmosphere: None,
            shadow_map_pass: ShadowMapPass::new(ctx),
            spot_shadow_pass: SpotShadowPass::new(ctx),
            scene_pass: ScenePass::new(ctx),
            brute: OnFirstUse(None),
            ali: OnFirstUse(None),
            far: OnFirstUse(None),
            near: Near::new(ctx),
            composite: Composite::new(ctx),
            terrain: None,
            shadow_map: None,
            targets: None,
            timer: Timer::new(ctx, 32),
            uniforms: Uniforms::new(ctx),
            media: MediaBuffers::new(ctx),
            last_method: None,
            last_near: None,
            shadow_map_view: None,
        }
    }

    pub fn context(&self) -> &Context {
        &self.ctx
    }

    /// The last frame's display image (sRGB-encoded RGBA8 in an
    /// `Rgba8Unorm` texture, usable as a texture binding), None before the
    /// first frame. It is rewritten by the next frame and replaced when
    /// the output size changes.
    pub fn display_texture(&self) -> Option<&wgpu::Texture> {
        self.targets.as_ref().map(|(_, t)| &t.output.ldr)
    }

    /// The terrain of the last frame (for the CPU reference).
    pub fn heightfield(&self) -> Option<&Heightfield> {
        self.terrain.as_ref().map(|(_, _, t)| &t.heightfield)
    }

    /// The last frame's near level and its light lists (per light cluster,
    /// the indices of the lights that reach it), if it had a near level.
    pub fn read_near_light_lists(&self) -> Result<Option<(NearSetup, Vec<Vec<u32>>)>> {
        match self.last_near {
            Some(n) => Ok(Some((n, self.near.read_light_lists(&self.ctx)?))),
            None => Ok(None),
        }
    }

    /// The last frame's halo lists (per screen tile, the indices of the
    /// lights whose halo reaches its column), if it had a near level.
    pub fn read_near_halo_lists(&self) -> Result<Option<Vec<Vec<u32>>>> {
        match self.last_near {
            Some(_) => Ok(Some(self.near.read_halo_lists(&self.ctx)?)),
            None => Ok(None),
        }
    }

    /// The last frame's spot shadow atlas (its depths, row-major; a 1 x 1
    /// placeholder without shadowed spots), and the size of its tiles.
    pub fn read_spot_shadow_atlas(&self) -> Result<(Vec<f32>, u32)> {
        let atlas = &self.media.spot_shadow_atlas;
        let (w, h) = (atlas.texture.width(), atlas.texture.height());
        let r = Readback::new(&self.ctx, "spot_shadow_atlas readback", w, h, 4);
        let mut encoder = self.ctx.device.create_command_encoder(&Default::default());
        r.copy_from(&mut encoder, &atlas.texture, wgpu::TextureAspect::DepthOnly);
        self.ctx.queue.submit([encoder.finish()]);
        Ok((bytemuck::cast_slice(&r.read(&self.ctx)?).to_vec(), atlas.size))
    }

    /// The sky-view table of the last volsky frame that used it.
    pub fn read_sky_view_lut(&self) -> Result<Vec<f32>> {
        self.far.made("read_sky_view_lut")?.read_sky_view_lut(&self.ctx)
    }

    /// Compares, at every march step of the last frame (method volsky or
    /// chen2011), the min-max tree's visibility with the per-step
    /// shadow-map test (chen2011: against its rectified map).
    pub fn check_far_tree(&self) -> Result<crate::far::TreeCheck> {
        let method = self.last_method.ok_or_else(|| Error::Gpu("check_far_tree needs a rendered frame".into()))?;
        let visibility = method
            .far_visibility()
            .filter(|&v| v != crate::far::FarVisibility::PerStep)
            .ok_or_else(|| Error::Gpu("the last frame did not use method volsky or chen2011".into()))?;
        let (_, _, terrain) = self.terrain.as_ref().expect("a frame was rendered");
        let shadow_map = self.shadow_map.as_ref().expect("a frame was rendered");
        let bindings = frame_bindings(&self.uniforms, &self.lut, shadow_map, terrain, &self.sky_luts, &self.media);
        self.far.made("check_far_tree")?.check_tree(&self.ctx, &bindings, visibility)
    }

    fn check_limits(&self, scene: &Scene) -> Result<()> {
        let limits = self.ctx.device.limits();
        let (slices, _) = scene.quality.epipolar_resolution(scene.output.width, scene.output.height);
        // The min-max trees' texture: a row per slice.
        if slices > limits.max_texture_dimension_2d {
            return Err(Error::Param(ParamError {
                field: "quality.slices".into(),
                value: slices.to_string(),
                allowed: format!(
                    "at most {} (one min-max tree texture row each) on adapter {}",
                    limits.max_texture_dimension_2d, self.ctx.info.name
                ),
            }));
        }
        // The spot shadow atlas: a row of tiles.
        let tiles = scene.lights.iter().filter(|l| l.shadow).count() as u32;
        if tiles * scene.quality.spot_shadow_map_size > limits.max_texture_dimension_2d {
            return Err(Error::Param(ParamError {
                field: "quality.spot_shadow_map_size".into(),
                value: scene.quality.spot_shadow_map_size.to_string(),
                allowed: format!(
                    "at most {} with {tiles} shadowed spots (one atlas row) on adapter {}",
                    limits.max_texture_dimension_2d / tiles.max(1),
                    self.ctx.info.name
                ),
            }));
        }
        let tree_width = 2 * crate::far::tree_leaves(scene.quality.shadow_map_size);
        if tree_width > limits.max_texture_dimension_2d {
            return Err(Error::Param(ParamError {
                field: "quality.shadow_map_size".into(),
                value: scene.quality.shadow_map_size.to_string(),
                allowed: format!(
                    "at most {} (min-max tree rows of 2 nodes per texel) on adapter {}",
                    limits.max_texture_dimension_2d / 2,
                    self.ctx.info.name
                ),
            }));
        }
        let max = limits.max_texture_dimension_2d;
        for (field, v) in [
            ("output.width", scene.output.width),
            ("output.height", scene.output.height),
            ("quality.shadow_map_size", scene.quality.shadow_map_size),
        ] {
            if v > max {
                return Err(Error::Param(ParamError {
                    field: field.into(),
                    value: v.to_string(),
                    allowed: format!("at most {max} on adapter {}", self.ctx.info.name),
                }));
            }
        }
        Ok(())
    }

    /// One frame: check the request, prepare what survives frames, encode
    /// every stage and submit, read the results back.
    pub fn render(&mut self, scene: &Scene, method: Method, options: &RenderOptions) -> Result<Frame> {
        self.check_request(scene, method, options)?;
        let started = std::time::Instant::now();
        self.prepare(scene)?;
        let (_, _, terrain) = self.terrain.as_ref().expect("prepare built the terrain");
        let setup = FrameSetup::new(scene, &terrain.heightfield);
        let mut near_setup = NearSetup::new(scene, &setup, options.frame_index);
        near_setup.debug_slice = options.debug_froxels;
        near_setup.enabled &= method.uses_near_level();
        let mut far_setup = method
            .far_visibility()
            .map(|v| far_setup(scene, v, &setup, terrain.heightfield.z_max, options.debug, &near_setup));
        self.uniforms.write(&self.ctx, &GpuAtmosphere::from(&scene.atmosphere), &GpuFrame::from(&setup));
        let media = MediaFrame::new(
            &Media::new(&scene.fog, &scene.lights),
            setup.camera_position,
            (setup.planet_center.length() - scene.atmosphere.bottom_radius_m, scene.atmosphere.bottom_radius_m),
            scene.quality.media_shadow_steps,
            setup.sun_direction,
        );
        self.media.write(&self.ctx, &media);
        let spot_views: Vec<SpotShadowView> = media.lights.iter().filter_map(|l| l.shadow_view()).collect();
        self.media.prepare_spot_shadows(&self.ctx, scene.quality.spot_shadow_map_size, spot_views.len() as u32);
        if let Some(f) = far_setup.as_mut().filter(|_| near_setup.enabled) {
            f.fog = crate::far::FarFog::new(&media, (near_setup.blend_start, near_setup.split));
        }
        let shadow_readback = self.encode(scene, method, options, &setup, far_setup.as_ref(), &near_setup, &spot_views);
        let passes = self.timer.read(&self.ctx)?;
        let images = !options.keep_images_on_gpu;
        let mut frame =
            self.read_back(scene, method, setup, far_setup.as_ref(), shadow_readback, images, passes, started)?;
        if near_setup.enabled {
            let (mean, max) = self.near.read_lights_per_cluster(&self.ctx)?;
            let (halos_mean, halos_max) = self.near.read_halos_per_tile(&self.ctx)?;
            frame.stats.near = Some(NearStats {
                froxels: near_setup.froxels.to_array(),
                light_clusters: near_setup.clusters.to_array(),
                split_m: near_setup.split,
                lights: scene.lights.len() as u32,
                lights_per_cluster_mean: mean,
                lights_per_cluster_max: max,
                halos_per_tile_mean: halos_mean,
                halos_per_tile_max: halos_max,
            });
        }
        self.last_near = near_setup.enabled.then_some(near_setup);
        self.last_method = Some(method);
        Ok(frame)
    }

    /// Refuses what the frame cannot render, before any GPU work.
    fn check_request(&self, scene: &Scene, method: Method, options: &RenderOptions) -> Result<()> {
        scene.validate()?;
        self.check_limits(scene)?;
        if let Some(slice) = options.debug_froxels {
            let near = scene.has_media();
            if method != Method::Volsky || !near {
                return Err(Error::Param(ParamError {
                    field: "--debug".into(),
                    value: format!(
                        "froxels with --method {}{}",
                        method.name(),
                        if near { "" } else { " and no fog or lights" }
                    ),
                    allowed: "froxels with --method volsky on a scene with fog or local lights".into(),
                }));
            }
            let slices = scene.quality.froxel_grid(scene.output.width, scene.output.height)[2];
            if slice >= slices {
                return Err(Error::Param(ParamError {
                    field: "--debug".into(),
                    value: format!("froxels:{slice}"),
                    allowed: format!("froxels:0 ..= froxels:{} (quality.froxels' depth slices)", slices - 1),
                }));
            }
        }
        if options.debug != DebugView::None && method != Method::Volsky {
            return Err(Error::Param(ParamError {
                field: "--debug".into(),
                value: format!("{} with --method {}", options.debug.name(), method.name()),
                allowed: "debug views with --method volsky".into(),
            }));
        }
        Ok(())
    }

    /// The state that survives frames, rebuilt where the scene changed it:
    /// terrain, shadow map, the targets of the frame's size.
    fn prepare(&mut self, scene: &Scene) -> Result<()> {
        let ctx = &self.ctx;
        let (width, height) = (scene.output.width, scene.output.height);
        let bottom = scene.atmosphere.bottom_radius_m;
        if !matches!(&self.terrain, Some((t, r, _)) if *t == scene.terrain && *r == bottom) {
            let hf = Heightfield::generate(&scene.terrain, bottom);
            self.terrain = Some((scene.terrain.clone(), bottom, TerrainBuffer::new(ctx, hf)));
            self.shadow_map_view = None;
        }
        if self.shadow_map.as_ref().map(|s| s.size) != Some(scene.quality.shadow_map_size) {
            self.shadow_map = Some(ShadowMap::new(ctx, scene.quality.shadow_map_size));
            self.shadow_map_view = None;
        }
        if self.targets.as_ref().map(|(s, _)| *s) != Some((width, height)) {
            let t = SizedTargets {
                scene: SceneTargets::new(ctx, width, height),
                volume: VolumeTargets::new(ctx, width, height),
                output: OutputTargets::new(ctx, width, height),
                hdr_readback: Readback::new(ctx, "hdr readback", width, height, 16),
                ldr_readback: Readback::new(ctx, "ldr readback", width, height, 4),
            };
            self.targets = Some(((width, height), t));
        }
        let (_, _, terrain) = self.terrain.as_ref().expect("terrain was just built");
        Ok(crate::world::check_camera_above_ground(scene, &terrain.heightfield)?)
    }

    /// Records the frame's stages in order, each opening its own timer, and
    /// submits them; returns the shadow map's readback if asked for.
    #[allow(clippy::too_many_arguments)]
    fn encode(
        &mut self,
        scene: &Scene,
        method: Method,
        options: &RenderOptions,
        setup: &FrameSetup,
        far_setup: Option<&FarSetup>,
        near_setup: &NearSetup,
        spot_views: &[SpotShadowView],
    ) -> Option<Readback> {
        let ctx = self.ctx.clone();
        let uniforms = &self.uniforms;
        let mut encoder = ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("frame") });
        let enc = &mut encoder;
        self.timer.begin_frame(enc);
        enc.clear_buffer(&uniforms.table_reads, 0, None);
        // 1. Tables, when the atmosphere changed.
        if self.lut_atmosphere.as_ref() != Some(&scene.atmosphere) {
            self.lut.encode(&ctx, enc, &uniforms.atmosphere, self.timer.compute("optical_depth_lut"));
            self.sky_luts.encode(&ctx, enc, &uniforms.atmosphere, &self.lut.view, Some(&mut self.timer));
            self.lut_atmosphere = Some(scene.atmosphere.clone());
        }
        let (_, _, terrain) = self.terrain.as_ref().expect("prepare built the terrain");
        let shadow_map = self.shadow_map.as_ref().expect("prepare built the shadow map");
        let (_, targets) = self.targets.as_ref().expect("prepare built the targets");
        let bindings = frame_bindings(uniforms, &self.lut, shadow_map, terrain, &self.sky_luts, &self.media);
        // 2. Sun shadow map, and 3. the scene's colour and distance: only the
        // terrain chunks that each view may see are drawn.
        let shadow_ranges = terrain.visible_ranges(&setup.light_from_camera, setup.camera_position);
        let scene_ranges = terrain.visible_ranges(&setup.clip_from_camera, setup.camera_position);
        let view = ShadowMapView { light_from_camera: setup.light_from_camera, camera_position: setup.camera_position };
        let shadow_map_unchanged = options.reuse_unchanged && self.shadow_map_view == Some(view);
        if !shadow_map_unchanged {
            let timer = self.timer.render("shadow_map");
            self.shadow_map_pass.encode(&ctx, enc, shadow_map, &bindings, terrain, &shadow_ranges, timer);
            self.shadow_map_view = Some(view);
        }
        // The shadowed spots' maps, one tile each.
        if !spot_views.is_empty() {
            let tile_ranges: Vec<_> =
                spot_views.iter().map(|v| terrain.visible_ranges(&v.clip_from_camera, setup.camera_position)).collect();
            let atlas = &self.media.spot_shadow_atlas;
            let timer = self.timer.render("spot_shadow_maps");
            self.spot_shadow_pass.encode(&ctx, enc, atlas, &bindings, terrain, &tile_ranges, timer);
        }
        let scissor = setup.ground_scissor(scene.atmosphere.bottom_radius_m);
        let timer = self.timer.render("scene");
        self.scene_pass.encode(&ctx, enc, &bindings, terrain, &scene_ranges, scissor, &targets.scene, timer);
        // 4. Volumetric light: the fog's volumes where the frame has them
        // (the far level reads them), then the far level or brute force.
        self.near.encode_fog_volumes(&ctx, enc, &bindings, near_setup, &self.media, &mut self.timer);
        match (method, far_setup) {
            (_, Some(f)) => {
                let (scene_targets, volume) = (&targets.scene, &targets.volume);
                let far = self.far.get(&ctx, Far::new);
                far.encode(&ctx, enc, &bindings, f, scene_targets, volume, shadow_map_unchanged, &mut self.timer)
            }
            (Method::Ali2016, _) => {
                let (distance, subsample) = (&targets.scene.distance_view, scene.quality.subsample);
                let chunks = setup.steps.div_ceil(setup.brute_chunk_steps);
                let (volume, timer) = (&targets.volume, &mut self.timer);
                self.ali.get(&ctx, Ali::new).encode(&ctx, enc, &bindings, distance, volume, subsample, chunks, timer)
            }
            _ => {
                let timer = self.timer.compute("brute");
                let chunks = setup.steps.div_ceil(setup.brute_chunk_steps);
                let distance = &targets.scene.distance_view;
                self.brute.get(&ctx, Brute::new).encode(&ctx, enc, &bindings, distance, &targets.volume, chunks, timer)
            }
        }
        let t = targets;
        // 5. The near level in front of it (where the frame has one), then
        // composite, exposure and tone map (and the debug views on top).
        let (distance, size) = (&t.scene.distance_view, (t.volume.width, t.volume.height));
        self.near.encode(&ctx, enc, &bindings, near_setup, distance, size, &mut self.timer);
        let near = self.near.composite_bindings();
        let with_near = near_setup.enabled;
        let lights = scene.lights.len() as u32;
        let (c, timer) = (&mut self.composite, &mut self.timer);
        c.encode(&ctx, enc, &bindings, &t.scene, &t.volume, &t.output, near, with_near, lights, timer);
        if let Some(f) = far_setup {
            self.far.get(&ctx, Far::new).encode_debug(&ctx, enc, &bindings, f, &t.volume, &t.output);
        }
        self.near.encode_debug(&ctx, enc, &bindings, near_setup, &t.output);
        // 6. Readback.
        if !options.keep_images_on_gpu {
            t.hdr_readback.copy_from(enc, &t.output.hdr, wgpu::TextureAspect::All);
            t.ldr_readback.copy_from(enc, &t.output.ldr, wgpu::TextureAspect::All);
        }
        let shadow_readback = options.read_shadow_map.then(|| {
            let r = Readback::new(&ctx, "shadow_map readback", shadow_map.size, shadow_map.size, 4);
            r.copy_from(enc, &shadow_map.texture, wgpu::TextureAspect::DepthOnly);
            r
        });
        uniforms.table_reads_readback.copy_buffer(enc, &uniforms.table_reads);
        self.timer.resolve(enc);
        ctx.queue.submit([encoder.finish()]);
        shadow_readback
    }

    /// The submitted frame's images, exposure, counters and timings.
    #[allow(clippy::too_many_arguments)]
    fn read_back(
        &self,
        scene: &Scene,
        method: Method,
        setup: FrameSetup,
        far_setup: Option<&FarSetup>,
        shadow_readback: Option<Readback>,
        images: bool,
        passes: Vec<(String, f64)>,
        started: std::time::Instant,
    ) -> Result<Frame> {
        let ctx = &self.ctx;
        let (width, height) = (scene.output.width, scene.output.height);
        let (_, targets) = self.targets.as_ref().expect("prepare built the targets");
        let (hdr, ldr) = if images {
            (bytemuck::cast_slice(&targets.hdr_readback.read(ctx)?).to_vec(), targets.ldr_readback.read(ctx)?)
        } else {
            (Vec::new(), Vec::new())
        };
        let exposure = targets.output.read_exposure(ctx)?;
        let shadow_map = match shadow_readback {
            Some(r) => Some(bytemuck::cast_slice(&r.read(ctx)?).to_vec()),
            None => None,
        };
        let samples = match far_setup {
            Some(f) => Some(self.far.made("sample stats")?.read_stats(ctx, f, scene.quality.steps)?),
            None => None,
        };
        let table_texels = self.uniforms.read_table_texels(ctx)?;
        let work = match (&samples, method) {
            (Some(s), _) => WorkCounts {
                rays_marched: s.ray_marched + s.fallback_pixels,
                shadow_map_fetches: s.shadow_map_fetches,
                tree_nodes_visited: s.tree_nodes_visited,
                table_texels,
            },
            (None, Method::Brute) => WorkCounts {
                rays_marched: width as u64 * height as u64,
                shadow_map_fetches: self.brute.made("brute force's fetch count")?.read_shadow_map_fetches(ctx)?,
                tree_nodes_visited: 0,
                table_texels,
            },
            (None, Method::Ali2016) => {
                let ali = self.ali.made("ali2016's work counts")?;
                WorkCounts {
                    rays_marched: ali.rays_marched(),
                    shadow_map_fetches: ali.read_shadow_map_fetches(ctx)?,
                    tree_nodes_visited: 0,
                    table_texels,
                }
            }
            (None, _) => WorkCounts { table_texels, ..WorkCounts::default() },
        };
        let (total_ms, timing) = if passes.is_empty() {
            (started.elapsed().as_secs_f64() * 1e3, "cpu_wall_clock")
        } else {
            (passes.iter().map(|(_, ms)| ms).sum(), "gpu_timestamps")
        };
        let method = method.name().to_string();
        let stats = FrameStats {
            adapter: ctx.adapter_name(),
            width,
            height,
            method,
            passes,
            total_ms,
            timing,
            samples,
            work,
            near: None,
        };
        Ok(Frame { width, height, hdr, ldr, exposure, setup, shadow_map, stats })
    }
}

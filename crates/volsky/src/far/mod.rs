//! The far level (the paper's low-level pipeline, ES + VFC): epipolar
//! sampling around the sun, refinement at depth breaks, per-slice 1D min-max
//! trees over the shadow map (no rectification), a growing-step ray march at
//! the marked samples with each step weighted by its lit fraction from the
//! tree, optionally a second batch at in-scattering breaks between marched
//! neighbours, interpolation along slices and unwarping to pixels with
//! bilateral weights, with a per-pixel fallback march in a pass of its own.

pub mod epipolar;
pub mod march;
pub mod minmax;
pub mod sky_view;

use crate::frame::{FrameBindings, VolumeTargets};
use crate::gpu::{bind_group, texture_2d, workgroups, Context, FramePipeline, Readback, Timer};
use crate::params::gpu::GpuFar;
use crate::params::Scene;
use crate::scene::{FrameSetup, SceneTargets};
use epipolar::Epipolar;
use glam::DVec2;
use sky_view::{SKY_VIEW_LUT_HEIGHT, SKY_VIEW_LUT_WIDTH};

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

/// Debug views of the far level (`--debug`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DebugView {
    #[default]
    None = 0,
    /// Slices and samples coloured by kind, fallback pixels yellow.
    Epipolar = 1,
    /// The tree level that decided visibility, per pixel.
    Tree = 2,
}

impl DebugView {
    pub fn name(self) -> &'static str {
        match self {
            DebugView::None => "none",
            DebugView::Epipolar => "epipolar",
            DebugView::Tree => "tree",
        }
    }

    pub fn parse(s: &str) -> Result<DebugView, crate::ParamError> {
        match s {
            "epipolar" => Ok(DebugView::Epipolar),
            "tree" => Ok(DebugView::Tree),
            _ => Err(crate::ParamError { field: "--debug".into(), value: s.into(), allowed: "epipolar, tree".into() }),
        }
    }
}

/// The far level's per-frame setup (f64), from which `GpuFar` is built.
#[derive(Debug, Clone, Copy)]
pub struct FarSetup {
    pub epipolar: Epipolar,
    pub initial_sample_step: u32,
    pub far_steps: u32,
    pub refinement_threshold: f64,
    /// Where the far level starts along each ray (0 until the near level). units: m
    pub start_distance: f64,
    pub tree_leaves: u32,
    /// Distance along a slice's exit ray of the point that fixes D_uv. units: m
    pub far_point_distance: f64,
    pub debug_view: DebugView,
    pub inscatter_refinement_threshold: f64,
    pub pixel_refinement_threshold: f64,
    /// (min, max) cosine of the view zenith angle of the band along the
    /// planet's horizon, HORIZON_BAND_PIXELS pixels either side, whose
    /// pixels march their own rays.
    pub horizon_mu: (f64, f64),
    /// Whether the sky-view table serves the rays that do not descend: the
    /// camera is above the terrain's highest point and the sun above the
    /// horizon, so every terrain shadow (points q - s L_sun, s >= 0, of a
    /// terrain point q) lies below the camera, where such rays never go.
    pub sky_view: bool,
    /// The frame the sky-view table is laid out in.
    pub sky_view_frame: sky_view::SkyViewFrame,
}

/// The camera must be this far above the terrain's highest point for the
/// sky-view table to serve (f32 positions and the shadow map's bias). units: m
pub const SKY_VIEW_MIN_CLEARANCE_M: f64 = 10.0;

/// Pixels within this many pixels of the planet's horizon march their own
/// rays: the sky's radiance and the ground's meet there in a step that no
/// blend of neighbouring samples reproduces.
pub const HORIZON_BAND_PIXELS: f64 = 1.5;

impl FarSetup {
    /// `terrain_top_z`: the world z of the terrain's highest vertex (m).
    pub fn new(scene: &Scene, frame: &FrameSetup, terrain_top_z: f64, debug_view: DebugView) -> Self {
        let q = &scene.quality;
        let (slices, samples) = q.epipolar_resolution(frame.width, frame.height);
        let screen = DVec2::new(frame.width as f64, frame.height as f64);
        Self {
            epipolar: Epipolar::new(&frame.clip_from_camera, frame.sun_direction, screen, slices, samples),
            initial_sample_step: q.initial_sample_step,
            far_steps: q.far_steps,
            refinement_threshold: q.refinement_threshold,
            start_distance: 0.0,
            tree_leaves: tree_leaves(q.shadow_map_size),
            far_point_distance: q.shadow_distance_m,
            debug_view,
            inscatter_refinement_threshold: q.inscatter_refinement_threshold,
            pixel_refinement_threshold: q.pixel_refinement_threshold,
            horizon_mu: horizon_band_mu(scene, frame),
            sky_view: q.sky_view_table
                && frame.camera_position.z > terrain_top_z + SKY_VIEW_MIN_CLEARANCE_M
                && frame.sun_direction.z > 0.0,
            sky_view_frame: sky_view::sky_view_frame(&scene.atmosphere, frame.planet_center, frame.sun_direction),
        }
    }
}

/// The band of view zenith cosines within HORIZON_BAND_PIXELS pixels (at
/// the screen's centre) of the planet's horizon seen from the camera.
fn horizon_band_mu(scene: &Scene, frame: &FrameSetup) -> (f64, f64) {
    let band = HORIZON_BAND_PIXELS * scene.camera.fov_y_deg.to_radians() / frame.height as f64;
    let r = frame.planet_center.length();
    let horizon = std::f64::consts::PI - (scene.atmosphere.bottom_radius_m / r).min(1.0).asin();
    ((horizon + band).min(std::f64::consts::PI).cos(), (horizon - band).cos())
}

/// Leaves per slice's tree: one per shadow-map texel along the line (the
/// map size rounded down to a power of two), at most MAX_TREE_LEAVES (an
/// 8192-texel map then has leaves two texels long; they stay conservative).
pub fn tree_leaves(shadow_map_size: u32) -> u32 {
    (1 << (31 - shadow_map_size.leading_zeros())).min(MAX_TREE_LEAVES)
}

/// What the far level did in one frame (the stats JSON's `samples`).
#[derive(Debug, Clone, Copy, Default, serde::Serialize)]
pub struct SampleStats {
    pub slices: u32,
    pub samples_per_slice: u32,
    pub ray_marched: u64,
    pub interpolated: u64,
    pub fallback_pixels: u64,
    pub tree_nodes_visited: u64,
    /// Shadow-map texels read: tree leaves, undecided march steps, fallbacks.
    pub shadow_map_fetches: u64,
    /// Of those, the tree build's (every texel a leaf's PCF footprints touch).
    pub tree_build_fetches: u64,
    /// Of those, the fallback pixels' (4 per step inside the map).
    pub fallback_fetches: u64,
    /// Of tree_nodes_visited, the fallback pixels'.
    pub fallback_tree_nodes: u64,
    /// What brute force reads: pixels x steps x 4 PCF taps.
    pub brute_force_shadow_map_fetches: u64,
    /// Marked samples that the sky-view table served instead of a march
    /// (not in ray_marched).
    pub sky_view_samples: u64,
    /// Pixels that the sky-view table served.
    pub sky_view_pixels: u64,
    /// Rays marched to build the sky-view table (0 when it was not used).
    pub sky_view_texels: u64,
}

struct Resources {
    /// (slices, samples per slice, tree leaves, pixels)
    key: (u32, u32, u32, u32),
    epipolar_coordinates: wgpu::TextureView,
    /// 1 for samples that refinement on in-scattering marched.
    inscatter_marks: wgpu::TextureView,
    interpolation_source: wgpu::TextureView,
    marched_inscatter: wgpu::TextureView,
    marched_transmittance: wgpu::TextureView,
    epipolar_inscatter: wgpu::TextureView,
    epipolar_transmittance: wgpu::TextureView,
    march_list: wgpu::Buffer,
    counters: wgpu::Buffer,
    counters_readback: Readback,
    march_args: wgpu::Buffer,
    /// Pixels (y * width + x) that the unwarp left to the fallback pass.
    fallback_list: wgpu::Buffer,
    fallback_args: wgpu::Buffer,
    shadow_lines: wgpu::Buffer,
    /// All levels of every slice's tree: row `slice`, (min, max) per node.
    minmax_tree: wgpu::TextureView,
    slice_records: wgpu::Buffer,
    /// The frame's GpuFar, written by `encode` and read by every far pass
    /// (and by the debug view and tree check of the same frame).
    far_uniform: wgpu::Buffer,
}

impl Resources {
    fn new(ctx: &Context, slices: u32, samples: u32, leaves: u32, pixels: u32) -> Self {
        let d = &ctx.device;
        let tex = |label: &str, format| {
            texture_2d(
                d,
                label,
                (samples, slices),
                format,
                wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::TEXTURE_BINDING,
            )
            .create_view(&Default::default())
        };
        let buf = |label: &str, size: u64, usage: wgpu::BufferUsages| {
            d.create_buffer(&wgpu::BufferDescriptor { label: Some(label), size, usage, mapped_at_creation: false })
        };
        let storage = wgpu::BufferUsages::STORAGE;
        let f32x4 = wgpu::TextureFormat::Rgba32Float;
        Self {
            key: (slices, samples, leaves, pixels),
            epipolar_coordinates: tex("epipolar_coordinates", f32x4),
            inscatter_marks: tex("inscatter_marks", wgpu::TextureFormat::R32Uint),
            interpolation_source: tex("interpolation_source", wgpu::TextureFormat::Rgba32Uint),
            marched_inscatter: tex("marched_inscatter", f32x4),
            marched_transmittance: tex("marched_transmittance", f32x4),
            epipolar_inscatter: tex("epipolar_inscatter", f32x4),
            epipolar_transmittance: tex("epipolar_transmittance", f32x4),
            march_list: buf("march_list", (slices * samples * 4) as u64, storage),
            counters: buf(
                "far counters",
                (FAR_COUNTERS * 4) as u64,
                storage | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
            ),
            counters_readback: Readback::new_buffer(d, "far counters readback", (FAR_COUNTERS * 4) as u64),
            march_args: buf("march_args", 12, storage | wgpu::BufferUsages::INDIRECT),
            fallback_list: buf("fallback_list", pixels as u64 * 4, storage),
            fallback_args: buf("fallback_args", 12, storage | wgpu::BufferUsages::INDIRECT),
            shadow_lines: buf("shadow_lines", slices as u64 * 32, storage),
            slice_records: buf("slice_records", slices as u64 * 32, storage),
            far_uniform: buf(
                "far",
                std::mem::size_of::<GpuFar>() as u64,
                wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            ),
            minmax_tree: texture_2d(
                d,
                "minmax_tree",
                (2 * leaves, slices),
                wgpu::TextureFormat::Rg32Float,
                wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::TEXTURE_BINDING,
            )
            .create_view(&Default::default()),
        }
    }
}

/// The far level's pipelines and per-size resources.
pub struct Far {
    debug_pixels: FramePipeline,
    debug_samples: FramePipeline,
    slice_ends: FramePipeline,
    epipolar_coords: FramePipeline,
    refine: FramePipeline,
    refine_inscatter: FramePipeline,
    march_args: FramePipeline,
    minmax_tree: FramePipeline,
    march: FramePipeline,
    interpolate: FramePipeline,
    unwarp: FramePipeline,
    fallback_args: FramePipeline,
    fallback: FramePipeline,
    sky_view_pipeline: FramePipeline,
    /// The sky-view table of the last frame that used it.
    pub sky_view_lut: wgpu::Texture,
    sky_view_lut_view: wgpu::TextureView,
    resources: Option<Resources>,
}

fn tv(view: &wgpu::TextureView) -> wgpu::BindingResource<'_> {
    wgpu::BindingResource::TextureView(view)
}

impl Far {
    pub fn new(ctx: &Context) -> Self {
        let p = |label| FramePipeline::new(&ctx.device, label);
        let sky_view_lut = texture_2d(
            &ctx.device,
            "sky_view_lut",
            (SKY_VIEW_LUT_WIDTH, SKY_VIEW_LUT_HEIGHT),
            wgpu::TextureFormat::Rgba32Float,
            wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_SRC,
        );
        Self {
            debug_pixels: p("debug_pixels"),
            debug_samples: p("debug_samples"),
            slice_ends: p("slice_ends"),
            epipolar_coords: p("epipolar_coords"),
            refine: p("refine"),
            refine_inscatter: p("refine_inscatter"),
            march_args: p("march_args"),
            minmax_tree: p("minmax_tree"),
            march: p("march"),
            interpolate: p("interpolate"),
            unwarp: p("unwarp"),
            fallback_args: p("fallback_args"),
            fallback: p("fallback"),
            sky_view_pipeline: p("sky_view_lut"),
            sky_view_lut_view: sky_view_lut.create_view(&Default::default()),
            sky_view_lut,
            resources: None,
        }
    }

    #[allow(clippy::too_many_arguments)]
    pub fn encode(
        &mut self,
        ctx: &Context,
        encoder: &mut wgpu::CommandEncoder,
        frame_bindings: &FrameBindings<'_>,
        setup: &FarSetup,
        scene: &SceneTargets,
        volume: &VolumeTargets,
        timer: &mut Timer,
    ) {
        let (s, n) = (setup.epipolar.slices, setup.epipolar.samples_per_slice);
        let key = (s, n, setup.tree_leaves, volume.width * volume.height);
        if self.resources.as_ref().map(|r| r.key) != Some(key) {
            self.resources = Some(Resources::new(ctx, key.0, key.1, key.2, key.3));
        }
        let r = self.resources.as_ref().expect("resources were just made");
        ctx.queue.write_buffer(&r.far_uniform, 0, bytemuck::bytes_of(&GpuFar::from(setup)));
        let far = &r.far_uniform;
        encoder.clear_buffer(&r.counters, 0, None);

        let (sx, sy) = workgroups(n, s);
        if setup.sky_view {
            let (lx, ly) = workgroups(SKY_VIEW_LUT_WIDTH, SKY_VIEW_LUT_HEIGHT);
            far_pass(
                ctx,
                encoder,
                frame_bindings,
                "sky_view_lut",
                &self.sky_view_pipeline,
                &[(0, far.as_entire_binding()), (1, tv(&self.sky_view_lut_view))],
                Dispatch::Direct(lx, ly),
                timer.compute("sky_view_lut"),
            );
        }
        far_pass(
            ctx,
            encoder,
            frame_bindings,
            "slice_ends",
            &self.slice_ends,
            &[(0, far.as_entire_binding()), (1, r.slice_records.as_entire_binding())],
            Dispatch::Direct(s.div_ceil(SLICE_ENDS_WORKGROUP_SIZE), 1),
            None,
        );
        far_pass(
            ctx,
            encoder,
            frame_bindings,
            "epipolar_coords",
            &self.epipolar_coords,
            &[
                (0, far.as_entire_binding()),
                (1, tv(&scene.distance_view)),
                (2, tv(&r.epipolar_coordinates)),
                (6, r.slice_records.as_entire_binding()),
            ],
            Dispatch::Direct(sx, sy),
            timer.compute("epipolar_coords"),
        );
        far_pass(
            ctx,
            encoder,
            frame_bindings,
            "refine",
            &self.refine,
            &[
                (0, far.as_entire_binding()),
                (1, tv(&r.epipolar_coordinates)),
                (2, tv(&r.interpolation_source)),
                (3, r.march_list.as_entire_binding()),
                (4, r.counters.as_entire_binding()),
            ],
            Dispatch::Direct(s, 1),
            timer.compute("refine"),
        );
        far_pass(
            ctx,
            encoder,
            frame_bindings,
            "minmax_tree",
            &self.minmax_tree,
            &[
                (0, far.as_entire_binding()),
                (1, r.shadow_lines.as_entire_binding()),
                (2, tv(&r.minmax_tree)),
                (3, r.counters.as_entire_binding()),
                (4, r.slice_records.as_entire_binding()),
            ],
            Dispatch::Direct(s, 1),
            timer.compute("minmax_tree"),
        );
        // Two batches of the march list: refinement's samples, then those of
        // refinement on in-scattering (none at threshold 0), which compares
        // the first batch's results between marched neighbours.
        for batch in ["march", "march_refined"] {
            if batch == "march_refined" {
                far_pass(
                    ctx,
                    encoder,
                    frame_bindings,
                    "refine_inscatter",
                    &self.refine_inscatter,
                    &[
                        (0, far.as_entire_binding()),
                        (1, tv(&r.interpolation_source)),
                        (2, tv(&r.marched_inscatter)),
                        (3, tv(&r.inscatter_marks)),
                        (4, r.march_list.as_entire_binding()),
                        (5, r.counters.as_entire_binding()),
                    ],
                    Dispatch::Direct(sx, sy),
                    timer.compute("refine_inscatter"),
                );
            }
            indirect_args_pass(
                ctx,
                encoder,
                frame_bindings,
                "march_args",
                &self.march_args,
                &r.counters,
                &r.march_args,
            );
            far_pass(
                ctx,
                encoder,
                frame_bindings,
                batch,
                &self.march,
                &[
                    (0, far.as_entire_binding()),
                    (1, tv(&r.epipolar_coordinates)),
                    (2, r.march_list.as_entire_binding()),
                    (3, r.shadow_lines.as_entire_binding()),
                    (4, tv(&r.minmax_tree)),
                    (5, tv(&r.marched_inscatter)),
                    (6, tv(&r.marched_transmittance)),
                    (7, r.counters.as_entire_binding()),
                    (8, tv(&self.sky_view_lut_view)),
                ],
                Dispatch::Indirect(&r.march_args),
                timer.compute(batch),
            );
        }
        far_pass(
            ctx,
            encoder,
            frame_bindings,
            "interpolate",
            &self.interpolate,
            &[
                (0, far.as_entire_binding()),
                (1, tv(&r.interpolation_source)),
                (2, tv(&r.marched_inscatter)),
                (3, tv(&r.marched_transmittance)),
                (4, tv(&r.epipolar_inscatter)),
                (5, tv(&r.epipolar_transmittance)),
                (6, tv(&r.epipolar_coordinates)),
                (7, tv(&r.inscatter_marks)),
            ],
            Dispatch::Direct(sx, sy),
            timer.compute("interpolate"),
        );
        let (px, py) = workgroups(volume.width, volume.height);
        far_pass(
            ctx,
            encoder,
            frame_bindings,
            "unwarp",
            &self.unwarp,
            &[
                (0, far.as_entire_binding()),
                (1, tv(&scene.distance_view)),
                (2, tv(&r.epipolar_coordinates)),
                (3, tv(&r.epipolar_inscatter)),
                (4, tv(&r.epipolar_transmittance)),
                (5, tv(&volume.inscatter_view)),
                (6, tv(&volume.transmittance_view)),
                (7, r.counters.as_entire_binding()),
                (8, r.fallback_list.as_entire_binding()),
                (10, r.slice_records.as_entire_binding()),
                (11, tv(&self.sky_view_lut_view)),
            ],
            Dispatch::Direct(px, py),
            timer.compute("unwarp"),
        );
        indirect_args_pass(
            ctx,
            encoder,
            frame_bindings,
            "fallback_args",
            &self.fallback_args,
            &r.counters,
            &r.fallback_args,
        );
        far_pass(
            ctx,
            encoder,
            frame_bindings,
            "fallback",
            &self.fallback,
            &[
                (0, far.as_entire_binding()),
                (1, tv(&scene.distance_view)),
                (2, r.fallback_list.as_entire_binding()),
                (3, tv(&volume.inscatter_view)),
                (4, tv(&volume.transmittance_view)),
                (5, r.counters.as_entire_binding()),
                (6, r.shadow_lines.as_entire_binding()),
                (7, tv(&r.minmax_tree)),
                (8, r.slice_records.as_entire_binding()),
            ],
            Dispatch::Indirect(&r.fallback_args),
            timer.compute("fallback"),
        );
        r.counters_readback.copy_buffer(encoder, &r.counters);
    }

    /// The sky-view table of the last frame that built it, RGBA f32 per
    /// texel, row-major (SKY_VIEW_LUT_WIDTH x SKY_VIEW_LUT_HEIGHT).
    pub fn read_sky_view_lut(&self, ctx: &Context) -> crate::Result<Vec<f32>> {
        let readback = Readback::new(&ctx.device, "sky_view_lut readback", SKY_VIEW_LUT_WIDTH, SKY_VIEW_LUT_HEIGHT, 16);
        let mut encoder =
            ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("sky_view_lut") });
        readback.copy_from(&mut encoder, &self.sky_view_lut, wgpu::TextureAspect::All);
        ctx.queue.submit([encoder.finish()]);
        Ok(bytemuck::cast_slice(&readback.read(ctx)?).to_vec())
    }

    /// Paints the debug view over the display image (after the composite).
    pub fn encode_debug(
        &self,
        ctx: &Context,
        encoder: &mut wgpu::CommandEncoder,
        frame_bindings: &FrameBindings<'_>,
        setup: &FarSetup,
        volume: &VolumeTargets,
        output: &crate::composite::OutputTargets,
    ) {
        if setup.debug_view == DebugView::None {
            return;
        }
        let r = self.resources.as_ref().expect("a frame was encoded");
        let far = &r.far_uniform;
        let (px, py) = workgroups(volume.width, volume.height);
        far_pass(
            ctx,
            encoder,
            frame_bindings,
            "debug_pixels",
            &self.debug_pixels,
            &[
                (0, far.as_entire_binding()),
                (1, tv(&output.hdr_view)),
                (2, tv(&volume.inscatter_view)),
                (3, tv(&volume.transmittance_view)),
                (4, tv(&output.ldr_view)),
                (5, output.exposure.as_entire_binding()),
            ],
            Dispatch::Direct(px, py),
            None,
        );
        if setup.debug_view == DebugView::Epipolar {
            let (sx, sy) = workgroups(setup.epipolar.samples_per_slice, setup.epipolar.slices);
            far_pass(
                ctx,
                encoder,
                frame_bindings,
                "debug_samples",
                &self.debug_samples,
                &[
                    (0, far.as_entire_binding()),
                    (1, tv(&r.epipolar_coordinates)),
                    (2, tv(&r.interpolation_source)),
                    (3, tv(&output.ldr_view)),
                    (4, tv(&r.inscatter_marks)),
                ],
                Dispatch::Direct(sx, sy),
                None,
            );
        }
    }

    /// Replays the march steps of the last frame's marked samples and
    /// compares, at each, the tree's lit fraction with the PCF fetched at
    /// every leaf the step crosses.
    /// Call after `Renderer::render` with method volsky, with that frame's
    /// bindings.
    pub fn check_tree(&self, ctx: &Context, frame_bindings: &FrameBindings<'_>) -> crate::Result<TreeCheck> {
        let r = self.resources.as_ref().expect("a frame was encoded");
        let pipeline = FramePipeline::new(&ctx.device, "tree_check");
        let far = &r.far_uniform;
        let check = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("tree_check counters"),
            size: 16,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let readback = Readback::new_buffer(&ctx.device, "tree_check readback", 16);
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        encoder.clear_buffer(&check, 0, None);
        far_pass(
            ctx,
            &mut encoder,
            frame_bindings,
            "tree_check",
            &pipeline,
            &[
                (0, far.as_entire_binding()),
                (1, tv(&r.epipolar_coordinates)),
                (2, r.march_list.as_entire_binding()),
                (3, r.shadow_lines.as_entire_binding()),
                (4, tv(&r.minmax_tree)),
                (5, r.counters.as_entire_binding()),
                (6, check.as_entire_binding()),
            ],
            Dispatch::Direct((r.key.0 * r.key.1).div_ceil(MARCH_WORKGROUP_SIZE), 1),
            None,
        );
        readback.copy_buffer(&mut encoder, &check);
        ctx.queue.submit([encoder.finish()]);
        let bytes = ctx.read_buffer(&readback.buffer)?;
        let c: &[u32] = bytemuck::cast_slice(&bytes);
        Ok(TreeCheck { checked: c[0] as u64, mismatched: c[1] as u64, decided_by_tree: c[2] as u64 })
    }

    /// The counters of the last encoded frame (after its submission).
    pub fn read_stats(&self, ctx: &Context, setup: &FarSetup, brute_steps: u32) -> crate::Result<SampleStats> {
        let r = self.resources.as_ref().expect("a frame was encoded");
        let bytes = ctx.read_buffer(&r.counters_readback.buffer)?;
        let c: &[u32] = bytemuck::cast_slice(&bytes);
        let e = &setup.epipolar;
        Ok(SampleStats {
            slices: e.slices,
            samples_per_slice: e.samples_per_slice,
            ray_marched: (c[Counter::RayMarched as usize] - c[Counter::SkyViewSamples as usize]) as u64,
            interpolated: c[Counter::Interpolated as usize] as u64,
            fallback_pixels: c[Counter::FallbackPixels as usize] as u64,
            tree_nodes_visited: c[Counter::TreeNodesVisited as usize] as u64,
            shadow_map_fetches: c[Counter::ShadowMapFetches as usize] as u64,
            tree_build_fetches: c[Counter::TreeBuildFetches as usize] as u64,
            fallback_fetches: c[Counter::FallbackFetches as usize] as u64,
            fallback_tree_nodes: c[Counter::FallbackTreeNodes as usize] as u64,
            brute_force_shadow_map_fetches: (e.screen.x * e.screen.y) as u64 * brute_steps as u64 * 4,
            sky_view_samples: c[Counter::SkyViewSamples as usize] as u64,
            sky_view_pixels: c[Counter::SkyViewPixels as usize] as u64,
            sky_view_texels: if setup.sky_view { (SKY_VIEW_LUT_WIDTH * SKY_VIEW_LUT_HEIGHT) as u64 } else { 0 },
        })
    }
}

/// What `Far::check_tree` found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TreeCheck {
    /// March steps touching the shadow map that were compared.
    pub checked: u64,
    /// Steps where the tree's lit fraction differs from the per-leaf PCF's.
    pub mismatched: u64,
    /// Steps that tree nodes decided without fetching the shadow map.
    pub decided_by_tree: u64,
}

/// A one-thread pass that writes an indirect dispatch's size (`args`) from
/// the counters.
fn indirect_args_pass(
    ctx: &Context,
    encoder: &mut wgpu::CommandEncoder,
    frame_bindings: &FrameBindings<'_>,
    label: &str,
    pipeline: &FramePipeline,
    counters: &wgpu::Buffer,
    args: &wgpu::Buffer,
) {
    far_pass(
        ctx,
        encoder,
        frame_bindings,
        label,
        pipeline,
        &[(0, counters.as_entire_binding()), (1, args.as_entire_binding())],
        Dispatch::Direct(1, 1),
        None,
    );
}

enum Dispatch<'a> {
    Direct(u32, u32),
    Indirect(&'a wgpu::Buffer),
}

/// One compute pass of the far level: group 0 from the frame's bindings (the
/// listed slots, none if empty), group 1 from `entries`.
#[allow(clippy::too_many_arguments)]
fn far_pass(
    ctx: &Context,
    encoder: &mut wgpu::CommandEncoder,
    frame_bindings: &FrameBindings<'_>,
    label: &str,
    pipeline: &FramePipeline,
    entries: &[(u32, wgpu::BindingResource<'_>)],
    dispatch: Dispatch<'_>,
    timestamp_writes: Option<wgpu::ComputePassTimestampWrites<'_>>,
) {
    // Group 0 holds what the shader's entry point uses; none at all for
    // passes that use none.
    let layout = |i| pipeline.pipeline.get_bind_group_layout(i);
    let g0 = (!pipeline.group0.is_empty()).then(|| frame_bindings.group(ctx, label, &layout(0), &pipeline.group0));
    let g1 = bind_group(&ctx.device, label, &layout(1), entries);
    let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some(label), timestamp_writes });
    pass.set_pipeline(&pipeline.pipeline);
    if let Some(g0) = &g0 {
        pass.set_bind_group(0, g0, &[]);
    }
    pass.set_bind_group(1, &g1, &[]);
    match dispatch {
        Dispatch::Direct(x, y) => pass.dispatch_workgroups(x, y, 1),
        Dispatch::Indirect(buffer) => pass.dispatch_workgroups_indirect(buffer, 0),
    }
}

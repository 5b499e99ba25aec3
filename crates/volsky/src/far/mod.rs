//! The far level (the paper's low-level pipeline, ES + VFC): epipolar
//! sampling around the sun, refinement at depth breaks, per-slice 1D min-max
//! trees over the shadow map (no rectification), a growing-step ray march at
//! the marked samples with each step weighted by its lit fraction from the
//! tree, optionally a second batch at in-scattering breaks between marched
//! neighbours, interpolation along slices and unwarping to pixels with
//! bilateral weights, with a per-pixel fallback march in a pass of its own.

pub mod epipolar;
pub mod groups;
pub mod march;
pub mod minmax;
pub mod refinement;
pub mod sky_view;
pub mod uniforms;
pub mod unwarp;

pub use crate::constants::{
    Counter, FAR_COUNTERS, LEAF_BOX_TEXELS, MARCH_WORKGROUP_SIZE, MAX_TREE_LEAVES, MAX_WORKGROUPS_PER_DIMENSION,
    MINMAX_WORKGROUP_SIZE, REFINE_WORKGROUP_SIZE, SLICE_ENDS_WORKGROUP_SIZE,
};
use crate::far::uniforms::GpuFar;
use crate::gpu::pass::SwitchedPass;
use crate::gpu::{texture_2d, workgroups, ComputePass, Context, Dispatch, FrameBindings, Readback, Timer};
use crate::params::Scene;
use crate::resources::VolumeTargets;
use crate::scene::SceneTargets;
use crate::world::FrameSetup;
use epipolar::Epipolar;
use glam::DVec2;
use sky_view::{SKY_VIEW_LUT_HEIGHT, SKY_VIEW_LUT_WIDTH};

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
            _ => Err(crate::ParamError {
                field: "--debug".into(),
                value: s.into(),
                allowed: "epipolar, tree, froxels or froxels:K (a depth slice)".into(),
            }),
        }
    }
}

/// How the far level finds the sun's visibility along the rays it marches.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FarVisibility {
    /// volsky: growing steps (Algorithm 1), each weighted by its lit
    /// fraction from the slice's 1D min-max tree.
    #[default]
    Tree,
    /// The engelhardt2010 baseline: quality.steps equal steps, a PCF test of
    /// the shadow map at each, and no tree (brute force's integrator at the
    /// epipolar samples and the fallback pixels).
    PerStep,
    /// The chen2011 baseline: quality.steps equal steps, each weighted by
    /// its lit fraction from a min-max tree over the slice's line of the
    /// rectified shadow map (one bilinear sample per leaf, Chen et al.
    /// 2011's resampling into epipolar space), decided at the leaves
    /// against those depths without fetching the map.
    Rectified,
}

impl FarVisibility {
    /// The pipeline switches (FAR_PER_STEP, FAR_RECTIFIED).
    fn switches(self) -> (bool, bool) {
        (self == FarVisibility::PerStep, self == FarVisibility::Rectified)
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
    /// planet's horizon, HORIZON_BAND_PIXELS pixels below it and
    /// HORIZON_BAND_SKY_PIXELS above, whose pixels march their own rays.
    pub horizon_mu: (f64, f64),
    /// Whether the sky-view table serves the rays that do not descend: the
    /// camera is above the terrain's highest point and the sun above the
    /// horizon, so every terrain shadow (points q - s L_sun, s >= 0, of a
    /// terrain point q) lies below the camera, where such rays never go.
    pub sky_view: bool,
    /// The frame the sky-view table is laid out in.
    pub sky_view_frame: sky_view::SkyViewFrame,
    /// The scene's fog as the far level marches it.
    pub fog: FarFog,
    pub visibility: FarVisibility,
}

/// The fog for the far level: height fog in closed form, the clusters and
/// volumes from the light-space shadow volume and the density volume
/// (near::Near builds both), and the split's blend zone.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FarFog {
    /// Whether a near level lies in front (the scene has fog or lights):
    /// the far level's march adds the fog and the blend zone.
    pub present: bool,
    /// The blend zone before the split (start, end = the split): the far
    /// level's share of the medium rises from 0 to 1 over it. units: m
    pub blend: (f64, f64),
    pub height_fog: crate::reference::media::HeightFog,
    pub shadow: Option<crate::reference::media::FogGrid>,
    pub density: Option<crate::reference::media::FogGrid>,
}

impl FarFog {
    /// The fog of a frame's media behind a near level whose blend zone is
    /// `blend` (start, split).
    pub fn new(media: &crate::reference::media::MediaFrame, blend: (f64, f64)) -> Self {
        Self {
            present: true,
            blend,
            height_fog: media.height_fog,
            shadow: media.fog_shadow,
            density: media.fog_density,
        }
    }
}

/// The camera must be this far above the terrain's highest point for the
/// sky-view table to serve (f32 positions and the shadow map's bias). units: m
pub const SKY_VIEW_MIN_CLEARANCE_M: f64 = 10.0;

/// Pixels within this many pixels of the planet's horizon march their own
/// rays: the sky's radiance and the ground's meet there in a step that no
/// blend of neighbouring samples reproduces.
pub const HORIZON_BAND_PIXELS: f64 = 1.5;
/// And this many above it, on the sky's side: seen from orbit the limb's
/// in-scattering still changes by 40 to 100 sRGB levels per pixel (at the
/// sweep's exposure) in the row above a 1.5-pixel band, where a blend of
/// samples off the pixels' centres missed by up to 50 (sweep seed 43, view
/// 8: p99 FLIP 0.0821 with 1.5 pixels, 0.0334 with 2.5). units: pixels
pub const HORIZON_BAND_SKY_PIXELS: f64 = 2.5;

/// Pixel-centre rays per image side that view_has_upward_pixels tests.
const UPWARD_TEST_RAYS: u32 = 33;

/// Whether any pixel's ray points up (dir.z >= 0), the rays that the
/// sky-view table serves (sky_view_serves), tested on a grid of pixel
/// centres that includes the image's outer rows and columns. Without such
/// pixels the table would serve only the epipolar samples on the image's
/// border: looking down from 12 km at 1080p (the high-altitude bench
/// scene) its build, 192 x 128 texels of SKY_VIEW_STEPS steps (6.3 million
/// steps, 100.7 million table texels, 48 % of the frame's table reads),
/// served 290 samples and no pixel. A view whose only upward pixels fall
/// between the grid's marches them as any other sky, without the table.
fn view_has_upward_pixels(frame: &FrameSetup) -> bool {
    let n = UPWARD_TEST_RAYS - 1;
    let at = |i: u32, size: u32| 0.5 + (size as f64 - 1.0) * i as f64 / n as f64;
    (0..=n).any(|i| {
        (0..=n).any(|j| frame.camera_ray_direction(DVec2::new(at(i, frame.width), at(j, frame.height))).z >= 0.0)
    })
}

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
                && frame.sun_direction.z > 0.0
                && view_has_upward_pixels(frame),
            sky_view_frame: sky_view::sky_view_frame(&scene.atmosphere, frame.planet_center, frame.sun_direction),
            fog: FarFog {
                present: false,
                blend: (0.0, 0.0),
                height_fog: crate::reference::media::HeightFog {
                    density: 0.0,
                    base: 0.0,
                    scale_height: 1.0,
                    albedo: 0.0,
                    phase_g: 0.0,
                    camera_altitude: 0.0,
                    bottom_radius: scene.atmosphere.bottom_radius_m,
                },
                shadow: None,
                density: None,
            },
            visibility: FarVisibility::Tree,
        }
    }
}

/// The band of view zenith cosines from HORIZON_BAND_PIXELS pixels below
/// the planet's horizon seen from the camera to HORIZON_BAND_SKY_PIXELS
/// above it (pixels at the screen's centre).
fn horizon_band_mu(scene: &Scene, frame: &FrameSetup) -> (f64, f64) {
    let pixel = scene.camera.fov_y_deg.to_radians() / frame.height as f64;
    let r = frame.planet_center.length();
    let horizon = std::f64::consts::PI - (scene.atmosphere.bottom_radius_m / r).min(1.0).asin();
    (
        (horizon + HORIZON_BAND_PIXELS * pixel).min(std::f64::consts::PI).cos(),
        (horizon - HORIZON_BAND_SKY_PIXELS * pixel).cos(),
    )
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
        let tex = |label: &str, format| {
            texture_2d(
                ctx,
                label,
                (samples, slices),
                format,
                wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::TEXTURE_BINDING,
            )
            .create_view(&Default::default())
        };
        let buf = |label: &str, size: u64, usage: wgpu::BufferUsages| ctx.create_buffer(label, size, usage);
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
            counters_readback: Readback::new_buffer(ctx, "far counters readback", (FAR_COUNTERS * 4) as u64),
            march_args: buf("march_args", 12, storage | wgpu::BufferUsages::INDIRECT),
            fallback_list: buf("fallback_list", pixels as u64 * 4, storage),
            fallback_args: buf("fallback_args", 12, storage | wgpu::BufferUsages::INDIRECT),
            shadow_lines: buf("shadow_lines", slices as u64 * 32, storage),
            slice_records: buf("slice_records", slices as u64 * 32, storage),
            far_uniform: buf("far", std::mem::size_of::<GpuFar>() as u64, crate::gpu::PARAMETER_BLOCK_USAGE),
            minmax_tree: texture_2d(
                ctx,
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
    debug_pixels: ComputePass,
    debug_samples: ComputePass,
    slice_ends: ComputePass,
    epipolar_coords: ComputePass,
    refine: ComputePass,
    refine_inscatter: ComputePass,
    march_args: ComputePass,
    minmax_tree: SwitchedPass,
    // With and without the near level's code (FAR_BEHIND_NEAR,
    // common::far_march); march, interpolate and fallback also with the
    // baselines' visibility: engelhardt2010's per-step tests (FAR_PER_STEP) and
    // chen2011's rectified trees (FAR_RECTIFIED, common::tree_walk).
    march: SwitchedPass,
    interpolate: SwitchedPass,
    unwarp: SwitchedPass,
    fallback_args: ComputePass,
    fallback: SwitchedPass,
    sky_view_pipeline: ComputePass,
    /// The sky-view table of the last frame that used it.
    pub sky_view_lut: wgpu::Texture,
    sky_view_lut_view: wgpu::TextureView,
    resources: Option<Resources>,
    /// What the trees in `resources` were built from: the far uniform's
    /// bytes and the visibility (None before a build, and after the
    /// resources were made anew).
    tree_inputs: Option<(Vec<u8>, FarVisibility)>,
}

impl Far {
    pub fn new(ctx: &Context) -> Self {
        let p = |label| ComputePass::new(ctx, label);
        let sky_view_lut = texture_2d(
            ctx,
            "sky_view_lut",
            (SKY_VIEW_LUT_WIDTH, SKY_VIEW_LUT_HEIGHT),
            crate::gpu::TABLE_FORMAT,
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
            minmax_tree: SwitchedPass::new(ctx, "minmax_tree", &["FAR_RECTIFIED"]),
            march: SwitchedPass::new(ctx, "march", &["FAR_BEHIND_NEAR", "FAR_PER_STEP", "FAR_RECTIFIED"]),
            interpolate: SwitchedPass::new(ctx, "interpolate", &["FAR_BEHIND_NEAR", "FAR_PER_STEP", "FAR_RECTIFIED"]),
            unwarp: SwitchedPass::new(ctx, "unwarp", &["FAR_BEHIND_NEAR"]),
            fallback_args: p("fallback_args"),
            fallback: SwitchedPass::new(ctx, "fallback", &["FAR_BEHIND_NEAR", "FAR_PER_STEP", "FAR_RECTIFIED"]),
            sky_view_pipeline: p("sky_view_lut"),
            sky_view_lut_view: sky_view_lut.create_view(&Default::default()),
            sky_view_lut,
            resources: None,
            tree_inputs: None,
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
        shadow_map_unchanged: bool,
        timer: &mut Timer,
    ) {
        let (s, n) = (setup.epipolar.slices, setup.epipolar.samples_per_slice);
        let key = (s, n, setup.tree_leaves, volume.width * volume.height);
        if self.resources.as_ref().map(|r| r.key) != Some(key) {
            self.resources = Some(Resources::new(ctx, key.0, key.1, key.2, key.3));
            self.tree_inputs = None;
        }
        let r = self.resources.as_ref().expect("resources were just made");
        let gpu_far = GpuFar::from(setup);
        ctx.queue.write_buffer(&r.far_uniform, 0, bytemuck::bytes_of(&gpu_far));
        // The trees depend on the slices (the far uniform) and the shadow
        // map alone: with both unchanged they are still in their texture.
        let tree_inputs = (bytemuck::bytes_of(&gpu_far).to_vec(), setup.visibility);
        let trees_current = shadow_map_unchanged && self.tree_inputs.as_ref() == Some(&tree_inputs);
        let far = &r.far_uniform;
        encoder.clear_buffer(&r.counters, 0, None);

        let (sx, sy) = workgroups(n, s);
        if setup.sky_view {
            let (lx, ly) = workgroups(SKY_VIEW_LUT_WIDTH, SKY_VIEW_LUT_HEIGHT);
            self.sky_view_pipeline.encode(
                ctx,
                encoder,
                frame_bindings,
                &groups::SkyViewLutGroup { far, sky_view_lut: &self.sky_view_lut_view },
                Dispatch::Direct(lx, ly),
                timer.compute("sky_view_lut"),
            );
        }
        self.slice_ends.encode(
            ctx,
            encoder,
            frame_bindings,
            &groups::SliceEndsGroup { far, slice_records: &r.slice_records },
            Dispatch::Direct(s.div_ceil(SLICE_ENDS_WORKGROUP_SIZE), 1),
            None,
        );
        self.epipolar_coords.encode(
            ctx,
            encoder,
            frame_bindings,
            &groups::EpipolarCoordsGroup {
                far,
                scene_distance: &scene.distance_view,
                epipolar_coordinates: &r.epipolar_coordinates,
                slice_records: &r.slice_records,
            },
            Dispatch::Direct(sx, sy),
            timer.compute("epipolar_coords"),
        );
        self.refine.encode(
            ctx,
            encoder,
            frame_bindings,
            &groups::RefineGroup {
                far,
                epipolar_coordinates: &r.epipolar_coordinates,
                interpolation_source: &r.interpolation_source,
                march_list: &r.march_list,
                counters: &r.counters,
            },
            Dispatch::Direct(s, 1),
            timer.compute("refine"),
        );
        let (per_step, rectified) = setup.visibility.switches();
        // The trees, which the per-step march does without.
        if !per_step && !trees_current {
            self.tree_inputs = Some(tree_inputs);
            self.minmax_tree.get(ctx, &[rectified]).encode(
                ctx,
                encoder,
                frame_bindings,
                &groups::MinmaxTreeGroup {
                    far,
                    shadow_lines: &r.shadow_lines,
                    minmax_tree: &r.minmax_tree,
                    counters: &r.counters,
                    slice_records: &r.slice_records,
                },
                Dispatch::Direct(s, 1),
                timer.compute("minmax_tree"),
            );
        }
        // Two batches of the march list: refinement's samples, then those of
        // refinement on in-scattering (none at threshold 0), which compares
        // the first batch's results between marched neighbours.
        for batch in ["march", "march_refined"] {
            if batch == "march_refined" {
                self.refine_inscatter.encode(
                    ctx,
                    encoder,
                    frame_bindings,
                    &groups::RefineInscatterGroup {
                        far,
                        interpolation_source: &r.interpolation_source,
                        marched_inscatter: &r.marched_inscatter,
                        inscatter_marks: &r.inscatter_marks,
                        march_list: &r.march_list,
                        counters: &r.counters,
                    },
                    Dispatch::Direct(sx, sy),
                    timer.compute("refine_inscatter"),
                );
            }
            self.march_args.encode(
                ctx,
                encoder,
                frame_bindings,
                &groups::MarchArgsGroup { counters: &r.counters, march_args: &r.march_args },
                Dispatch::Direct(1, 1),
                None,
            );
            self.march.get(ctx, &[setup.fog.present, per_step, rectified]).encode(
                ctx,
                encoder,
                frame_bindings,
                &groups::MarchGroup {
                    far,
                    epipolar_coordinates: &r.epipolar_coordinates,
                    march_list: &r.march_list,
                    shadow_lines: &r.shadow_lines,
                    minmax_tree: &r.minmax_tree,
                    marched_inscatter: &r.marched_inscatter,
                    marched_transmittance: &r.marched_transmittance,
                    counters: &r.counters,
                    sky_view_lut: &self.sky_view_lut_view,
                },
                Dispatch::Indirect(&r.march_args),
                timer.compute(batch),
            );
        }
        self.interpolate.get(ctx, &[setup.fog.present, per_step, rectified]).encode(
            ctx,
            encoder,
            frame_bindings,
            &groups::InterpolateGroup {
                far,
                interpolation_source: &r.interpolation_source,
                marched_inscatter: &r.marched_inscatter,
                marched_transmittance: &r.marched_transmittance,
                epipolar_inscatter: &r.epipolar_inscatter,
                epipolar_transmittance: &r.epipolar_transmittance,
                epipolar_coordinates: &r.epipolar_coordinates,
                inscatter_marks: &r.inscatter_marks,
                shadow_lines: &r.shadow_lines,
                minmax_tree: &r.minmax_tree,
                counters: &r.counters,
            },
            Dispatch::Direct(sx, sy),
            timer.compute("interpolate"),
        );
        let (px, py) = workgroups(volume.width, volume.height);
        self.unwarp.get(ctx, &[setup.fog.present]).encode(
            ctx,
            encoder,
            frame_bindings,
            &groups::UnwarpGroup {
                far,
                scene_distance: &scene.distance_view,
                epipolar_coordinates: &r.epipolar_coordinates,
                epipolar_inscatter: &r.epipolar_inscatter,
                epipolar_transmittance: &r.epipolar_transmittance,
                inscatter: &volume.inscatter_view,
                transmittance: &volume.transmittance_view,
                counters: &r.counters,
                fallback_list: &r.fallback_list,
                slice_records: &r.slice_records,
                sky_view_lut: &self.sky_view_lut_view,
            },
            Dispatch::Direct(px, py),
            timer.compute("unwarp"),
        );
        self.fallback_args.encode(
            ctx,
            encoder,
            frame_bindings,
            &groups::FallbackArgsGroup { counters: &r.counters, fallback_args: &r.fallback_args },
            Dispatch::Direct(1, 1),
            None,
        );
        self.fallback.get(ctx, &[setup.fog.present, per_step, rectified]).encode(
            ctx,
            encoder,
            frame_bindings,
            &groups::FallbackGroup {
                far,
                scene_distance: &scene.distance_view,
                fallback_list: &r.fallback_list,
                inscatter: &volume.inscatter_view,
                transmittance: &volume.transmittance_view,
                counters: &r.counters,
                shadow_lines: &r.shadow_lines,
                minmax_tree: &r.minmax_tree,
                slice_records: &r.slice_records,
            },
            Dispatch::Indirect(&r.fallback_args),
            timer.compute("fallback"),
        );
        r.counters_readback.copy_buffer(encoder, &r.counters);
    }

    /// The sky-view table of the last frame that built it, RGBA f32 per
    /// texel, row-major (SKY_VIEW_LUT_WIDTH x SKY_VIEW_LUT_HEIGHT).
    pub fn read_sky_view_lut(&self, ctx: &Context) -> crate::Result<Vec<f32>> {
        let readback = Readback::new(ctx, "sky_view_lut readback", SKY_VIEW_LUT_WIDTH, SKY_VIEW_LUT_HEIGHT, 16);
        let mut encoder =
            ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("sky_view_lut") });
        readback.copy_from(&mut encoder, &self.sky_view_lut, wgpu::TextureAspect::All);
        ctx.queue.submit([encoder.finish()]);
        Ok(bytemuck::cast_slice(&readback.read(ctx)?).to_vec())
    }

    /// Paints the debug view over the display image (after the composite).
    pub fn encode_debug(
        &mut self,
        ctx: &Context,
        encoder: &mut wgpu::CommandEncoder,
        frame_bindings: &FrameBindings<'_>,
        setup: &FarSetup,
        volume: &VolumeTargets,
        output: &crate::resources::OutputTargets,
    ) {
        if setup.debug_view == DebugView::None {
            return;
        }
        let r = self.resources.as_ref().expect("a frame was encoded");
        let far = &r.far_uniform;
        let (px, py) = workgroups(volume.width, volume.height);
        self.debug_pixels.encode(
            ctx,
            encoder,
            frame_bindings,
            &groups::DebugPixelsGroup {
                far,
                hdr: &output.hdr_view,
                inscatter: &volume.inscatter_view,
                transmittance: &volume.transmittance_view,
                ldr: &output.ldr_view,
                exposure_result: &output.exposure,
            },
            Dispatch::Direct(px, py),
            None,
        );
        if setup.debug_view == DebugView::Epipolar {
            let (sx, sy) = workgroups(setup.epipolar.samples_per_slice, setup.epipolar.slices);
            self.debug_samples.encode(
                ctx,
                encoder,
                frame_bindings,
                &groups::DebugSamplesGroup {
                    far,
                    epipolar_coordinates: &r.epipolar_coordinates,
                    interpolation_source: &r.interpolation_source,
                    ldr: &output.ldr_view,
                    inscatter_marks: &r.inscatter_marks,
                },
                Dispatch::Direct(sx, sy),
                None,
            );
        }
    }

    /// Replays the march steps of the last frame's marked samples and
    /// compares, at each, the tree's lit fraction with the PCF fetched at
    /// every leaf the step crosses (chen2011: with the rectified map's test
    /// at every leaf).
    /// Call after `Renderer::render` with method volsky or chen2011, with
    /// that frame's bindings and visibility.
    pub fn check_tree(
        &self,
        ctx: &Context,
        frame_bindings: &FrameBindings<'_>,
        visibility: FarVisibility,
    ) -> crate::Result<TreeCheck> {
        let r = self.resources.as_ref().expect("a frame was encoded");
        let (per_step, rectified) = visibility.switches();
        if per_step {
            return Err(crate::Error::Gpu("check_tree: the last frame walked no trees (engelhardt2010)".into()));
        }
        let constants: &[(&str, f64)] = if rectified { &[("FAR_RECTIFIED", 1.0)] } else { &[] };
        let mut pipeline = ComputePass::with_constants(ctx, "tree_check", constants);
        let far = &r.far_uniform;
        let usage = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST;
        let check = ctx.create_buffer("tree_check counters", 16, usage);
        let readback = Readback::new_buffer(ctx, "tree_check readback", 16);
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        encoder.clear_buffer(&check, 0, None);
        pipeline.encode(
            ctx,
            &mut encoder,
            frame_bindings,
            &groups::TreeCheckGroup {
                far,
                epipolar_coordinates: &r.epipolar_coordinates,
                march_list: &r.march_list,
                shadow_lines: &r.shadow_lines,
                minmax_tree: &r.minmax_tree,
                counters: &r.counters,
                check: &check,
            },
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::Heightfield;

    /// Looking down from 12 km (the high-altitude bench scene) no pixel's ray
    /// points up, so the sky-view table is not built; pitched up, it is.
    #[test]
    fn the_sky_view_table_is_built_only_for_views_with_upward_pixels() {
        let mut scene = Scene::named_or_file("high-altitude").unwrap();
        scene.terrain.resolution = 32;
        (scene.output.width, scene.output.height) = (160, 90);
        let hf = Heightfield::generate(&scene.terrain, scene.atmosphere.bottom_radius_m);
        assert!(!view_has_upward_pixels(&FrameSetup::new(&scene, &hf)));
        scene.camera.pitch_deg = -20.0;
        assert!(view_has_upward_pixels(&FrameSetup::new(&scene, &hf)));
    }
}

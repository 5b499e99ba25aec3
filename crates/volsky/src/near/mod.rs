//! The near level (the paper's high-level pipeline, IPMDE): a
//! camera-aligned froxel volume from the camera to the split, whose
//! depth slices grow exponentially (T1 of Algorithm 1). Three passes: the
//! light lists of blocks of froxels (light clusters), the lighting and
//! density at one jittered point per froxel (sun with shadow map and fog
//! self-shadowing, ambient, the cluster's local lights), and the front-to-
//! back integration of Fig. 7 into volumes of in-scattered light and
//! transmittance that the composite reads at min(depth, split), in front
//! of the far level (L = L_near + T_near L_far, T = T_near T_far). The
//! froxels hold each local light's inverse square in its smooth part,
//! averaged along each froxel's depth slice by a quadrature equiangular
//! about the light; a fourth pass integrates the peak within a couple of
//! froxels' widths of each light (its halo) per pixel,
//! for the lights of the screen tile's halo list, and the composite adds
//! it to L_near.

pub mod froxel;
pub mod uniforms;

pub use crate::constants::{FROXEL_DEPTH_SCALE_M, FROXEL_WORKGROUP_SIZE, LIGHT_LIST_WORKGROUP_SIZE};
use crate::gpu::pass::pass_group;
use crate::gpu::{workgroups, ComputePass, Context, Dispatch, FrameBindings, Readback, Timer};
use crate::params::Scene;
use crate::resources::media::MediaBuffers;
use crate::world::FrameSetup;
use glam::UVec3;
use uniforms::GpuNear;

/// The near level's per-frame setup (f64), from which `GpuNear` is built.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NearSetup {
    /// Whether the frame has a near level (the scene has fog or lights).
    pub enabled: bool,
    pub froxels: UVec3,
    pub cluster_froxels: UVec3,
    pub clusters: UVec3,
    /// List slots per light cluster: every light fits.
    pub light_capacity: u32,
    /// Where in its depth slice each froxel is lit, 0 .. 1. units: 1
    pub jitter: f64,
    /// units: m
    pub split: f64,
    /// Where the blend zone before the split starts (quality.split_blend):
    /// the far level starts here. units: m
    pub blend_start: f64,
    /// units: m
    pub depth_scale: f64,
    /// A froxel's width at the screen's centre, 2 tan(fov_y / 2) / froxels.y
    /// (the halos' radius: froxel::light_halo_radius). units: rad
    pub froxel_angle: f64,
    /// The fog's shadow volume's texels, where the scene has clusters or volumes.
    pub fog_shadow_size: Option<UVec3>,
    /// quality.halo_froxels: the lights' halos' radius in froxels, 0 = no
    /// halos. units: froxels
    pub halo_froxels: f64,
    /// The depth slice that --debug froxels shows (RenderOptions::debug_froxels).
    pub debug_slice: Option<u32>,
}

/// The depth-slice jitter of frame `index`: the golden ratio's sequence
/// from the slices' centres, so that successive frames light every part
/// of each slice (frame 0, a single render, lights the centres).
pub fn frame_jitter(index: u32) -> f64 {
    (0.5 + index as f64 * 0.618_033_988_749_895).fract()
}

impl NearSetup {
    pub fn new(scene: &Scene, frame: &FrameSetup, frame_index: u32) -> Self {
        let q = &scene.quality;
        let froxels = UVec3::from(q.froxel_grid(frame.width, frame.height));
        let cluster_froxels = UVec3::from(q.light_cluster_block(frame.width, frame.height));
        Self {
            enabled: scene.has_media(),
            froxels,
            cluster_froxels,
            clusters: UVec3::from(q.light_clusters(frame.width, frame.height)),
            light_capacity: (scene.lights.len() as u32).max(1),
            jitter: frame_jitter(frame_index),
            split: q.split_m,
            blend_start: q.split_m * (1.0 - q.split_blend),
            depth_scale: FROXEL_DEPTH_SCALE_M,
            froxel_angle: 2.0 * (0.5 * scene.camera.fov_y_deg.to_radians()).tan() / froxels.y as f64,
            fog_shadow_size: (!scene.fog.clusters.is_empty() || !scene.fog.volumes.is_empty())
                .then(|| UVec3::from(crate::constants::FOG_SHADOW_TEXELS)),
            halo_froxels: q.halo_froxels,
            debug_slice: None,
        }
    }

    pub fn cluster_count(&self) -> u32 {
        self.clusters.x * self.clusters.y * self.clusters.z
    }

    /// Screen tiles of the halo lists: the clusters' x, y.
    pub fn tile_count(&self) -> u32 {
        self.clusters.x * self.clusters.y
    }
}

pass_group!(
    /// Group 1 of fog_shadow.wgsl.
    FogShadowGroup for "fog_shadow" {
        0 fog_shadow_out: view,
    }
);

pass_group!(
    /// Group 1 of fog_density.wgsl.
    FogDensityGroup for "fog_density" {
        0 fog_density_out: view,
    }
);

pass_group!(
    /// Group 1 of light_lists.wgsl.
    LightListsGroup for "light_lists" {
        0 near: buffer,
        1 light_list_counts: buffer,
        2 light_lists: buffer,
        3 halo_list_counts: buffer,
        4 halo_lists: buffer,
    }
);

pass_group!(
    /// Group 1 of near_halos.wgsl.
    NearHalosGroup for "near_halos" {
        0 near: buffer,
        1 halo_list_counts: buffer,
        2 halo_lists: buffer,
        3 scene_distance: view,
        4 near_transmittance: view,
        5 near_halos: view,
    }
);

pass_group!(
    /// Group 1 of froxel_lighting.wgsl.
    FroxelLightingGroup for "froxel_lighting" {
        0 near: buffer,
        1 light_list_counts: buffer,
        2 light_lists: buffer,
        3 froxel_source: view,
    }
);

pass_group!(
    /// Group 1 of debug_froxels.wgsl.
    DebugFroxelsGroup for "debug_froxels" {
        0 near: buffer,
        1 froxel_source: view,
        2 light_list_counts: buffer,
        3 hdr: view,
        4 ldr: view,
        5 exposure_result: buffer,
    }
);

pass_group!(
    /// Group 1 of froxel_integrate.wgsl.
    FroxelIntegrateGroup for "froxel_integrate" {
        0 near: buffer,
        1 froxel_source: view,
        2 near_inscatter: view,
        3 near_transmittance: view,
    }
);

/// The froxel volumes of one grid size.
struct Volumes {
    froxels: UVec3,
    source: wgpu::TextureView,
    inscatter: wgpu::TextureView,
    transmittance: wgpu::TextureView,
}

impl Volumes {
    fn new(ctx: &Context, froxels: UVec3) -> Self {
        let make = |label: &str| {
            ctx.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d { width: froxels.x, height: froxels.y, depth_or_array_layers: froxels.z },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D3,
                format: wgpu::TextureFormat::Rgba32Float,
                usage: wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[],
            })
            .create_view(&Default::default())
        };
        Self {
            froxels,
            source: make("froxel_source"),
            inscatter: make("near_inscatter"),
            transmittance: make("near_transmittance"),
        }
    }
}

/// The light lists of one cluster count, tile count and capacity, and
/// the readbacks of the counts (copied every frame, for the stats).
struct Lists {
    shape: (u32, u32, u32),
    counts: wgpu::Buffer,
    lists: wgpu::Buffer,
    counts_readback: Readback,
    halo_counts: wgpu::Buffer,
    halo_lists: wgpu::Buffer,
    halo_counts_readback: Readback,
}

impl Lists {
    fn new(ctx: &Context, (clusters, tiles, capacity): (u32, u32, u32)) -> Self {
        let (c, t, n) = (clusters as u64, tiles as u64, capacity as u64);
        Self {
            shape: (clusters, tiles, capacity),
            counts: ctx.create_buffer("light_list_counts", c * 4, STORAGE_READBACK),
            lists: ctx.create_buffer("light_lists", c * n * 4, STORAGE_READBACK),
            counts_readback: Readback::new_buffer(ctx, "light_list_counts readback", c * 4),
            halo_counts: ctx.create_buffer("halo_list_counts", t * 4, STORAGE_READBACK),
            halo_lists: ctx.create_buffer("halo_lists", t * n * 4, STORAGE_READBACK),
            halo_counts_readback: Readback::new_buffer(ctx, "halo_list_counts readback", t * 4),
        }
    }
}

/// The halos' image (near_halos), of the frame's size.
struct Halos {
    size: (u32, u32),
    view: wgpu::TextureView,
}

impl Halos {
    fn new(ctx: &Context, (width, height): (u32, u32)) -> Self {
        let texture = ctx.create_texture(&wgpu::TextureDescriptor {
            label: Some("near_halos"),
            size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba32Float,
            usage: wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        let view = texture.create_view(&Default::default());
        Self { size: (width, height), view }
    }
}

/// What the composite reads of the near level.
pub struct NearBindings<'a> {
    pub uniform: &'a wgpu::Buffer,
    pub inscatter: &'a wgpu::TextureView,
    pub transmittance: &'a wgpu::TextureView,
    pub halos: &'a wgpu::TextureView,
}

pub struct Near {
    uniform: wgpu::Buffer,
    volumes: Volumes,
    lists: Lists,
    halos: Halos,
    fog_shadow: ComputePass,
    fog_density: ComputePass,
    light_lists: ComputePass,
    lighting: ComputePass,
    integrate: ComputePass,
    halo_pass: ComputePass,
    debug: ComputePass,
}

const STORAGE_READBACK: wgpu::BufferUsages = wgpu::BufferUsages::STORAGE.union(wgpu::BufferUsages::COPY_SRC);

impl Near {
    /// Made with 1 x 1 x 1 volumes, which the composite binds (and ignores)
    /// until a frame has a near level.
    pub fn new(ctx: &Context) -> Self {
        Self {
            uniform: ctx.uniform_buffer("near", &<GpuNear as bytemuck::Zeroable>::zeroed()),
            volumes: Volumes::new(ctx, UVec3::ONE),
            lists: Lists::new(ctx, (1, 1, 1)),
            halos: Halos::new(ctx, (1, 1)),
            fog_shadow: ComputePass::new(ctx, "fog_shadow"),
            fog_density: ComputePass::new(ctx, "fog_density"),
            light_lists: ComputePass::new(ctx, "light_lists"),
            lighting: ComputePass::new(ctx, "froxel_lighting"),
            integrate: ComputePass::new(ctx, "froxel_integrate"),
            halo_pass: ComputePass::new(ctx, "near_halos"),
            debug: ComputePass::new(ctx, "debug_froxels"),
        }
    }

    /// The near uniform, the integrated volumes and the halos, for the
    /// composite.
    pub fn composite_bindings(&self) -> NearBindings<'_> {
        NearBindings {
            uniform: &self.uniform,
            inscatter: &self.volumes.inscatter,
            transmittance: &self.volumes.transmittance,
            halos: &self.halos.view,
        }
    }

    /// With a near level, where the scene has clusters or volumes, records
    /// the passes that build the fog's shadow and density volumes, which
    /// both levels read: before the far level.
    pub fn encode_fog_volumes(
        &mut self,
        ctx: &Context,
        encoder: &mut wgpu::CommandEncoder,
        frame_bindings: &FrameBindings<'_>,
        setup: &NearSetup,
        media: &MediaBuffers,
        timer: &mut Timer,
    ) {
        let Some(size) = setup.fog_shadow_size.filter(|_| setup.enabled) else {
            return;
        };
        let group = FogShadowGroup { fog_shadow_out: &media.fog_shadow };
        let (x, y) = workgroups(size.x, size.y);
        self.fog_shadow.encode(
            ctx,
            encoder,
            frame_bindings,
            &group,
            Dispatch::Direct(x, y),
            timer.compute("fog_shadow"),
        );
        let group = FogDensityGroup { fog_density_out: &media.fog_density };
        let n = media.fog_density_size();
        let (wx, wy, wz) = FROXEL_WORKGROUP_SIZE;
        let dispatch = Dispatch::Volume(n[0].div_ceil(wx), n[1].div_ceil(wy), n[2].div_ceil(wz));
        self.fog_density.encode(ctx, encoder, frame_bindings, &group, dispatch, timer.compute("fog_density"));
    }

    /// Writes the frame's uniform (every frame) and, with a near level,
    /// records its passes: the light lists, the lighting, the integration
    /// and the halos (which read the scene's distances).
    pub fn encode(
        &mut self,
        ctx: &Context,
        encoder: &mut wgpu::CommandEncoder,
        frame_bindings: &FrameBindings<'_>,
        setup: &NearSetup,
        scene_distance: &wgpu::TextureView,
        size: (u32, u32),
        timer: &mut Timer,
    ) {
        ctx.queue.write_buffer(&self.uniform, 0, bytemuck::bytes_of(&GpuNear::from(setup)));
        if !setup.enabled {
            return;
        }
        if self.volumes.froxels != setup.froxels {
            self.volumes = Volumes::new(ctx, setup.froxels);
        }
        let shape = (setup.cluster_count(), setup.tile_count(), setup.light_capacity);
        if self.lists.shape != shape {
            self.lists = Lists::new(ctx, shape);
        }
        if self.halos.size != size {
            self.halos = Halos::new(ctx, size);
        }
        let (v, l) = (&self.volumes, &self.lists);
        let group = LightListsGroup {
            near: &self.uniform,
            light_list_counts: &l.counts,
            light_lists: &l.lists,
            halo_list_counts: &l.halo_counts,
            halo_lists: &l.halo_lists,
        };
        let dispatch = Dispatch::Direct(setup.cluster_count().div_ceil(LIGHT_LIST_WORKGROUP_SIZE), 1);
        self.light_lists.encode(ctx, encoder, frame_bindings, &group, dispatch, timer.compute("light_lists"));
        let group = FroxelLightingGroup {
            near: &self.uniform,
            light_list_counts: &l.counts,
            light_lists: &l.lists,
            froxel_source: &v.source,
        };
        let (wx, wy, wz) = FROXEL_WORKGROUP_SIZE;
        let n = setup.froxels;
        let dispatch = Dispatch::Volume(n.x.div_ceil(wx), n.y.div_ceil(wy), n.z.div_ceil(wz));
        self.lighting.encode(ctx, encoder, frame_bindings, &group, dispatch, timer.compute("froxel_lighting"));
        let group = FroxelIntegrateGroup {
            near: &self.uniform,
            froxel_source: &v.source,
            near_inscatter: &v.inscatter,
            near_transmittance: &v.transmittance,
        };
        let (x, y) = workgroups(n.x, n.y);
        self.integrate.encode(
            ctx,
            encoder,
            frame_bindings,
            &group,
            Dispatch::Direct(x, y),
            timer.compute("froxel_integrate"),
        );
        let group = NearHalosGroup {
            near: &self.uniform,
            halo_list_counts: &l.halo_counts,
            halo_lists: &l.halo_lists,
            scene_distance,
            near_transmittance: &v.transmittance,
            near_halos: &self.halos.view,
        };
        let (x, y) = workgroups(size.0, size.1);
        self.halo_pass.encode(
            ctx,
            encoder,
            frame_bindings,
            &group,
            Dispatch::Direct(x, y),
            timer.compute("near_halos"),
        );
        self.lists.counts_readback.copy_buffer(encoder, &self.lists.counts);
        self.lists.halo_counts_readback.copy_buffer(encoder, &self.lists.halo_counts);
    }

    /// Paints --debug froxels over the display image (after the tone map),
    /// where the frame has a near level and asks for it.
    pub fn encode_debug(
        &mut self,
        ctx: &Context,
        encoder: &mut wgpu::CommandEncoder,
        frame_bindings: &FrameBindings<'_>,
        setup: &NearSetup,
        output: &crate::resources::OutputTargets,
    ) {
        if !setup.enabled || setup.debug_slice.is_none() {
            return;
        }
        let group = DebugFroxelsGroup {
            near: &self.uniform,
            froxel_source: &self.volumes.source,
            light_list_counts: &self.lists.counts,
            hdr: &output.hdr_view,
            ldr: &output.ldr_view,
            exposure_result: &output.exposure,
        };
        let (x, y) = workgroups(output.hdr.width(), output.hdr.height());
        self.debug.encode(ctx, encoder, frame_bindings, &group, Dispatch::Direct(x, y), None);
    }

    /// The last frame's light lists (after its submission): per cluster,
    /// the indices of the lights that reach it. For tests: it makes two
    /// staging buffers.
    pub fn read_light_lists(&self, ctx: &Context) -> crate::Result<Vec<Vec<u32>>> {
        let (clusters, _, capacity) = self.lists.shape;
        read_lists(ctx, &self.lists.counts, &self.lists.lists, clusters, capacity)
    }

    /// The last frame's halo lists (after its submission): per screen
    /// tile, the indices of the lights whose halo reaches its column. For
    /// tests: it makes two staging buffers.
    pub fn read_halo_lists(&self, ctx: &Context) -> crate::Result<Vec<Vec<u32>>> {
        let (_, tiles, capacity) = self.lists.shape;
        read_lists(ctx, &self.lists.halo_counts, &self.lists.halo_lists, tiles, capacity)
    }

    /// (mean, max) halos per screen tile of the last frame (after its
    /// submission; creates nothing).
    pub fn read_halos_per_tile(&self, ctx: &Context) -> crate::Result<(f64, u32)> {
        mean_and_max(ctx, &self.lists.halo_counts_readback)
    }

    /// (mean, max) lights per light cluster of the last frame (after its
    /// submission; creates nothing).
    pub fn read_lights_per_cluster(&self, ctx: &Context) -> crate::Result<(f64, u32)> {
        mean_and_max(ctx, &self.lists.counts_readback)
    }
}

/// `n` lists of `capacity` slots each, of which `counts` says how many
/// hold a light, read back.
fn read_lists(
    ctx: &Context,
    counts: &wgpu::Buffer,
    lists: &wgpu::Buffer,
    n: u32,
    capacity: u32,
) -> crate::Result<Vec<Vec<u32>>> {
    let (counts, lists) = (read(ctx, counts)?, read(ctx, lists)?);
    Ok((0..n as usize).map(|c| lists[c * capacity as usize..][..counts[c] as usize].to_vec()).collect())
}

/// (mean, max) of the list counts in a readback.
fn mean_and_max(ctx: &Context, readback: &Readback) -> crate::Result<(f64, u32)> {
    let bytes = ctx.read_buffer(&readback.buffer)?;
    let counts: &[u32] = bytemuck::cast_slice(&bytes);
    let max = counts.iter().copied().max().unwrap_or(0);
    Ok((counts.iter().map(|&c| c as f64).sum::<f64>() / counts.len().max(1) as f64, max))
}

/// A storage buffer's u32s, copied to a staging buffer and read.
fn read(ctx: &Context, buffer: &wgpu::Buffer) -> crate::Result<Vec<u32>> {
    let staging =
        ctx.create_buffer("near readback", buffer.size(), wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ);
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    encoder.copy_buffer_to_buffer(buffer, 0, &staging, 0, buffer.size());
    ctx.queue.submit([encoder.finish()]);
    Ok(bytemuck::cast_slice(&ctx.read_buffer(&staging)?).to_vec())
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_groups_name_their_shaders_globals() {
        crate::gpu::pass::check_group::<super::FogShadowGroup>();
        crate::gpu::pass::check_group::<super::FogDensityGroup>();
        crate::gpu::pass::check_group::<super::LightListsGroup>();
        crate::gpu::pass::check_group::<super::FroxelLightingGroup>();
        crate::gpu::pass::check_group::<super::FroxelIntegrateGroup>();
        crate::gpu::pass::check_group::<super::NearHalosGroup>();
        crate::gpu::pass::check_group::<super::DebugFroxelsGroup>();
    }
}

//! The scene on the GPU: terrain buffers, the sun shadow map, and the raster
//! pass that turns them into camera colour + distance. Its CPU side (camera,
//! sun, heightfield, FrameSetup) is `crate::world`.

use crate::gpu::{texture_2d, Cached, Context, FrameBindings};
use crate::world::terrain::TerrainChunk;
use crate::world::Heightfield;
use glam::{DMat4, DVec3};
use std::ops::Range;

pub const SCENE_COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
pub const SCENE_DISTANCE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Float;
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// Terrain heights and the mesh's index list on the GPU, rebuilt when the
/// terrain parameters change.
pub struct TerrainBuffer {
    pub heightfield: Heightfield,
    pub buffer: wgpu::Buffer,
    indices: wgpu::Buffer,
    chunks: Vec<TerrainChunk>,
}

impl TerrainBuffer {
    pub fn new(ctx: &Context, heightfield: Heightfield) -> Self {
        let buffer = ctx.create_buffer_init(
            "terrain_heights",
            bytemuck::cast_slice(&heightfield.z),
            wgpu::BufferUsages::STORAGE,
        );
        let mesh = heightfield.mesh();
        let indices =
            ctx.create_buffer_init("terrain_indices", bytemuck::cast_slice(&mesh.indices), wgpu::BufferUsages::INDEX);
        Self { heightfield, buffer, indices, chunks: mesh.chunks }
    }

    /// The index ranges to draw for a view (`clip_from_camera`): the chunks
    /// that may be inside its clip volume, neighbours merged into one range.
    pub fn visible_ranges(&self, clip_from_camera: &DMat4, camera_position: DVec3) -> Vec<Range<u32>> {
        let mut ranges: Vec<Range<u32>> = Vec::new();
        for chunk in self.chunks.iter().filter(|c| c.may_be_visible(clip_from_camera, camera_position)) {
            match ranges.last_mut() {
                Some(last) if last.end == chunk.indices.start => last.end = chunk.indices.end,
                _ => ranges.push(chunk.indices.clone()),
            }
        }
        ranges
    }

    /// Draws these index ranges of the mesh (the pass's pipeline and bind
    /// groups already set).
    fn draw(&self, pass: &mut wgpu::RenderPass<'_>, ranges: &[Range<u32>]) {
        self.draw_instance(pass, ranges, 0);
    }

    /// Draws these index ranges as instance `instance` (the shader's
    /// instance_index).
    fn draw_instance(&self, pass: &mut wgpu::RenderPass<'_>, ranges: &[Range<u32>], instance: u32) {
        pass.set_index_buffer(self.indices.slice(..), wgpu::IndexFormat::Uint32);
        for r in ranges {
            pass.draw_indexed(r.clone(), 0, instance..instance + 1);
        }
    }
}

fn render_pipeline(
    device: &wgpu::Device,
    module: &wgpu::ShaderModule,
    label: &str,
    vs: &str,
    fs: Option<&str>,
    targets: &[Option<wgpu::ColorTargetState>],
    depth_compare: wgpu::CompareFunction,
    depth_write: bool,
) -> wgpu::RenderPipeline {
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(label),
        layout: None,
        vertex: wgpu::VertexState {
            module,
            entry_point: Some(vs),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(depth_write),
            depth_compare: Some(depth_compare),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: Default::default(),
        fragment: fs.map(|fs| wgpu::FragmentState {
            module,
            entry_point: Some(fs),
            compilation_options: Default::default(),
            targets,
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// A depth-only render pass into `view` (cleared to 1) with `pipeline` and
/// its group 0 (from the frame's bindings, cached) set.
fn begin_depth_pass<'e>(
    ctx: &Context,
    encoder: &'e mut wgpu::CommandEncoder,
    (label, pipeline, group0, group): (&str, &wgpu::RenderPipeline, &[u32], &mut Cached<wgpu::BindGroup>),
    frame_bindings: &FrameBindings<'_>,
    view: &wgpu::TextureView,
    timestamp_writes: Option<wgpu::RenderPassTimestampWrites<'_>>,
) -> wgpu::RenderPass<'e> {
    let entries = frame_bindings.entries(group0);
    let group =
        group.get(&[&entries], || crate::gpu::bind_group(ctx, label, &pipeline.get_bind_group_layout(0), &entries));
    let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(label),
        color_attachments: &[],
        depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
            view,
            depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Store }),
            stencil_ops: None,
        }),
        timestamp_writes,
        occlusion_query_set: None,
        multiview_mask: None,
    });
    pass.set_pipeline(pipeline);
    pass.set_bind_group(0, group, &[]);
    pass
}

/// The sun's shadow map: the terrain's depth seen from the sun, rebuilt
/// when `quality.shadow_map_size` changes.
pub struct ShadowMap {
    pub texture: wgpu::Texture,
    pub view: wgpu::TextureView,
    pub size: u32,
}

impl ShadowMap {
    pub fn new(ctx: &Context, size: u32) -> Self {
        let texture = texture_2d(
            ctx,
            "shadow_map",
            (size, size),
            DEPTH_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
        );
        let view = texture.create_view(&Default::default());
        Self { texture, view, size }
    }
}

/// The depth-only pass that draws the terrain into the shadow map.
pub struct ShadowMapPass {
    pipeline: wgpu::RenderPipeline,
    /// The group-0 slots its vertex shader uses.
    group0: Vec<u32>,
    group: Cached<wgpu::BindGroup>,
}

impl ShadowMapPass {
    pub fn new(ctx: &Context) -> Self {
        let module = crate::shaders::module(&ctx.device, "shadow_map", ctx.parameter_binding);
        let pipeline = render_pipeline(
            &ctx.device,
            &module,
            "shadow_map",
            "vs_main",
            None,
            &[],
            wgpu::CompareFunction::Less,
            true,
        );
        Self { pipeline, group0: crate::gpu::group0_slots("shadow_map", &["vs_main"]), group: Cached::default() }
    }

    #[allow(clippy::too_many_arguments)]
    pub fn encode(
        &mut self,
        ctx: &Context,
        encoder: &mut wgpu::CommandEncoder,
        target: &ShadowMap,
        frame_bindings: &FrameBindings<'_>,
        terrain: &TerrainBuffer,
        terrain_ranges: &[Range<u32>],
        timestamp_writes: Option<wgpu::RenderPassTimestampWrites<'_>>,
    ) {
        let mut pass = begin_depth_pass(
            ctx,
            encoder,
            ("shadow_map", &self.pipeline, &self.group0, &mut self.group),
            frame_bindings,
            &target.view,
            timestamp_writes,
        );
        terrain.draw(&mut pass, terrain_ranges);
    }
}

/// Camera-resolution targets of the scene pass.
/// The depth-only pass that draws the terrain from every shadowed spot into
/// its tile of the spot shadow atlas (resources::media::SpotShadowAtlas),
/// all tiles in one render pass.
pub struct SpotShadowPass {
    pipeline: wgpu::RenderPipeline,
    group0: Vec<u32>,
    group: Cached<wgpu::BindGroup>,
}

impl SpotShadowPass {
    pub fn new(ctx: &Context) -> Self {
        let module = crate::shaders::module(&ctx.device, "spot_shadow_map", ctx.parameter_binding);
        let pipeline = render_pipeline(
            &ctx.device,
            &module,
            "spot_shadow_map",
            "vs_main",
            None,
            &[],
            wgpu::CompareFunction::Less,
            true,
        );
        Self { pipeline, group0: crate::gpu::group0_slots("spot_shadow_map", &["vs_main"]), group: Cached::default() }
    }

    /// `tile_ranges`: per tile, the terrain's index ranges that its view may see.
    pub fn encode(
        &mut self,
        ctx: &Context,
        encoder: &mut wgpu::CommandEncoder,
        atlas: &crate::resources::media::SpotShadowAtlas,
        frame_bindings: &FrameBindings<'_>,
        terrain: &TerrainBuffer,
        tile_ranges: &[Vec<Range<u32>>],
        timestamp_writes: Option<wgpu::RenderPassTimestampWrites<'_>>,
    ) {
        let mut pass = begin_depth_pass(
            ctx,
            encoder,
            ("spot_shadow_map", &self.pipeline, &self.group0, &mut self.group),
            frame_bindings,
            &atlas.view,
            timestamp_writes,
        );
        let size = atlas.size as f32;
        for (tile, ranges) in tile_ranges.iter().enumerate() {
            let x = tile as u32 * atlas.size;
            pass.set_viewport(x as f32, 0.0, size, size, 0.0, 1.0);
            pass.set_scissor_rect(x, 0, atlas.size, atlas.size);
            terrain.draw_instance(&mut pass, ranges, tile as u32);
        }
    }
}

pub struct SceneTargets {
    pub color: wgpu::Texture,
    pub color_view: wgpu::TextureView,
    pub distance: wgpu::Texture,
    pub distance_view: wgpu::TextureView,
    pub depth_view: wgpu::TextureView,
}

impl SceneTargets {
    pub fn new(ctx: &Context, width: u32, height: u32) -> Self {
        let usage = wgpu::TextureUsages::RENDER_ATTACHMENT
            | wgpu::TextureUsages::TEXTURE_BINDING
            | wgpu::TextureUsages::COPY_SRC;
        let make = |label: &str, format| texture_2d(ctx, label, (width, height), format, usage);
        let color = make("scene_color", SCENE_COLOR_FORMAT);
        let distance = make("scene_distance", SCENE_DISTANCE_FORMAT);
        let depth = make("scene_depth", DEPTH_FORMAT);
        Self {
            color_view: color.create_view(&Default::default()),
            distance_view: distance.create_view(&Default::default()),
            depth_view: depth.create_view(&Default::default()),
            color,
            distance,
        }
    }
}

/// Raster pass: terrain, then the planet's sphere where the terrain left sky.
pub struct ScenePass {
    terrain: wgpu::RenderPipeline,
    ground: wgpu::RenderPipeline,
    /// The group-0 slots each pipeline's entry points use.
    terrain_group0: Vec<u32>,
    ground_group0: Vec<u32>,
    /// The two pipelines' group 0, kept between frames.
    groups: Cached<(wgpu::BindGroup, wgpu::BindGroup)>,
}

impl ScenePass {
    pub fn new(ctx: &Context) -> Self {
        let module = crate::shaders::module(&ctx.device, "scene_pass", ctx.parameter_binding);
        let targets = [Some(SCENE_COLOR_FORMAT.into()), Some(SCENE_DISTANCE_FORMAT.into())];
        // Reverse Z: nearer is greater. The ground triangle sits at depth 0 and
        // passes only where nothing was drawn (depth still at its clear value 0).
        let terrain = render_pipeline(
            &ctx.device,
            &module,
            "scene_pass terrain",
            "vs_terrain",
            Some("fs_terrain"),
            &targets,
            wgpu::CompareFunction::Greater,
            true,
        );
        let ground = render_pipeline(
            &ctx.device,
            &module,
            "scene_pass ground",
            "vs_ground",
            Some("fs_ground"),
            &targets,
            wgpu::CompareFunction::GreaterEqual,
            false,
        );
        let terrain_group0 = crate::gpu::group0_slots("scene_pass", &["vs_terrain", "fs_terrain"]);
        let ground_group0 = crate::gpu::group0_slots("scene_pass", &["vs_ground", "fs_ground"]);
        Self { terrain, ground, terrain_group0, ground_group0, groups: Cached::default() }
    }

    pub fn encode(
        &mut self,
        ctx: &Context,
        encoder: &mut wgpu::CommandEncoder,
        frame_bindings: &FrameBindings<'_>,
        terrain: &TerrainBuffer,
        terrain_ranges: &[Range<u32>],
        ground_scissor: Option<(u32, u32, u32, u32)>,
        targets: &SceneTargets,
        timestamp_writes: Option<wgpu::RenderPassTimestampWrites<'_>>,
    ) {
        let (terrain_pipeline, ground_pipeline) = (&self.terrain, &self.ground);
        let (terrain_slots, ground_slots) = (&self.terrain_group0, &self.ground_group0);
        let (terrain_entries, ground_entries) =
            (frame_bindings.entries(terrain_slots), frame_bindings.entries(ground_slots));
        let (terrain_group, ground_group) = self.groups.get(&[&terrain_entries, &ground_entries], || {
            let bind = |label, pipeline: &wgpu::RenderPipeline, entries| {
                crate::gpu::bind_group(ctx, label, &pipeline.get_bind_group_layout(0), entries)
            };
            (
                bind("scene_pass terrain", terrain_pipeline, &terrain_entries),
                bind("scene_pass ground", ground_pipeline, &ground_entries),
            )
        });
        let clear =
            wgpu::Operations { load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT), store: wgpu::StoreOp::Store };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("scene_pass"),
            color_attachments: &[
                Some(wgpu::RenderPassColorAttachment {
                    view: &targets.color_view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: clear,
                }),
                Some(wgpu::RenderPassColorAttachment {
                    view: &targets.distance_view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: clear,
                }),
            ],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &targets.depth_view,
                depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(0.0), store: wgpu::StoreOp::Store }),
                stencil_ops: None,
            }),
            timestamp_writes,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&self.terrain);
        pass.set_bind_group(0, terrain_group, &[]);
        terrain.draw(&mut pass, terrain_ranges);
        // The planet's sphere, only where it may be on screen.
        if let Some((x, y, w, h)) = ground_scissor {
            pass.set_scissor_rect(x, y, w, h);
            pass.set_pipeline(&self.ground);
            pass.set_bind_group(0, ground_group, &[]);
            pass.draw(0..3, 0..1);
        }
    }
}

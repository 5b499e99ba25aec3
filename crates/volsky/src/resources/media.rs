//! The frame's media on the GPU: group 0's media uniform and its arrays
//! (shaders/common/bindings.wgsl, bindings 7 to 11), built from the CPU's
//! reference::media::MediaFrame. Each struct mirrors its WGSL twin in
//! shaders/common/types.wgsl field by field (the tests check with naga).

use crate::constants::{FOG_VOLUME_BOX, FOG_VOLUME_ELLIPSOID};
use crate::gpu::Context;
use crate::params::media::VolumeShape;
use crate::reference::media::{FogGrid, HeightFog, MediaFrame};
use bytemuck::{Pod, Zeroable};

fn f3(v: glam::DVec3) -> [f32; 3] {
    v.as_vec3().to_array()
}

/// Twin: WGSL `HeightFog`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct GpuHeightFog {
    pub density: f32,
    pub base: f32,
    pub scale_height: f32,
    pub albedo: f32,
    pub phase_g: f32,
    pub camera_altitude: f32,
    pub bottom_radius: f32,
    pub _pad0: f32,
}

impl From<&HeightFog> for GpuHeightFog {
    fn from(h: &HeightFog) -> Self {
        Self {
            density: h.density as f32,
            base: h.base as f32,
            scale_height: h.scale_height as f32,
            albedo: h.albedo as f32,
            phase_g: h.phase_g as f32,
            camera_altitude: h.camera_altitude as f32,
            bottom_radius: h.bottom_radius as f32,
            _pad0: 0.0,
        }
    }
}

/// Twin: WGSL `FogGrid`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct GpuFogGrid {
    pub origin: [f32; 3],
    pub enabled: u32,
    pub u: [f32; 3],
    pub _pad0: f32,
    pub v: [f32; 3],
    pub _pad1: f32,
    pub w: [f32; 3],
    pub step: f32,
    pub size: [u32; 3],
    pub _pad2: u32,
}

impl From<Option<&FogGrid>> for GpuFogGrid {
    /// None: a disabled 1 x 1 x 1 grid.
    fn from(g: Option<&FogGrid>) -> Self {
        match g {
            None => Self { size: [1; 3], ..Zeroable::zeroed() },
            Some(g) => Self {
                origin: f3(g.origin),
                enabled: 1,
                u: f3(g.texels_per_m(0)),
                _pad0: 0.0,
                v: f3(g.texels_per_m(1)),
                _pad1: 0.0,
                w: f3(g.texels_per_m(2)),
                step: g.texel_step() as f32,
                size: g.size.to_array(),
                _pad2: 0,
            },
        }
    }
}

/// Twin: WGSL `MediaParams`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct GpuMedia {
    pub noise_offset: [f32; 3],
    pub noise_frequency: f32,
    pub fog_bounds_min: [f32; 3],
    pub noise_octaves: u32,
    pub fog_bounds_max: [f32; 3],
    pub cluster_count: u32,
    pub volume_count: u32,
    pub light_count: u32,
    pub shadow_steps: u32,
    /// 1 with any fog or light.
    pub present: u32,
    pub height_fog: GpuHeightFog,
    pub fog_shadow: GpuFogGrid,
    pub fog_density: GpuFogGrid,
    pub permutation: [[u32; 4]; 64],
}

/// Twin: WGSL `FogSpheroid`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct GpuFogSpheroid {
    pub center: [f32; 3],
    pub radius: f32,
    pub density: f32,
    pub noise: f32,
    pub albedo: f32,
    pub phase_g: f32,
}

/// Twin: WGSL `FogCluster`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct GpuFogCluster {
    pub center: [f32; 3],
    pub radius: f32,
    pub first: u32,
    pub count: u32,
    pub _pad0: u32,
    pub _pad1: u32,
}

/// Twin: WGSL `FogVolume`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct GpuFogVolume {
    pub center: [f32; 3],
    pub shape: u32,
    pub half_extent: [f32; 3],
    pub density: f32,
    pub edge_falloff: f32,
    pub noise: f32,
    pub albedo: f32,
    pub phase_g: f32,
}

/// Twin: WGSL `LightParams`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct GpuLight {
    pub position: [f32; 3],
    pub range: f32,
    pub radiant_intensity: [f32; 3],
    pub cos_inner: f32,
    pub direction: [f32; 3],
    pub cos_outer: f32,
    /// Shadowed spots: the tile of the spot shadow atlas; -1 none.
    pub shadow_tile: i32,
    /// units: m
    pub shadow_near: f32,
    pub shadow_far: f32,
    pub _pad0: u32,
}

impl From<&MediaFrame> for GpuMedia {
    fn from(m: &MediaFrame) -> Self {
        let (lo, hi) = if m.fog_bounds.is_empty() {
            ([1.0f32; 3], [-1.0f32; 3])
        } else {
            (f3(m.fog_bounds.min), f3(m.fog_bounds.max))
        };
        let mut permutation = [[0u32; 4]; 64];
        for (i, &p) in m.permutation.iter().enumerate() {
            permutation[i / 4][i % 4] = p;
        }
        Self {
            noise_offset: f3(m.noise_offset),
            noise_frequency: m.noise_frequency as f32,
            fog_bounds_min: lo,
            noise_octaves: m.noise_octaves,
            fog_bounds_max: hi,
            cluster_count: m.clusters.len() as u32,
            volume_count: m.volumes.len() as u32,
            light_count: m.lights.len() as u32,
            shadow_steps: m.shadow_steps,
            present: m.is_present() as u32,
            height_fog: GpuHeightFog::from(&m.height_fog),
            fog_shadow: GpuFogGrid::from(m.fog_shadow.as_ref()),
            fog_density: GpuFogGrid::from(m.fog_density.as_ref()),
            permutation,
        }
    }
}

/// The GPU copies of one frame's media arrays.
pub struct GpuMediaArrays {
    pub spheroids: Vec<GpuFogSpheroid>,
    pub clusters: Vec<GpuFogCluster>,
    pub volumes: Vec<GpuFogVolume>,
    pub lights: Vec<GpuLight>,
    /// Per shadowed spot (in tile order), clip space from the camera's frame.
    pub spot_shadow_matrices: Vec<[f32; 16]>,
}

impl From<&MediaFrame> for GpuMediaArrays {
    fn from(m: &MediaFrame) -> Self {
        Self {
            spheroids: m
                .spheroids
                .iter()
                .map(|s| GpuFogSpheroid {
                    center: f3(s.center),
                    radius: s.radius as f32,
                    density: s.density as f32,
                    noise: s.noise as f32,
                    albedo: s.albedo as f32,
                    phase_g: s.phase_g as f32,
                })
                .collect(),
            clusters: m
                .clusters
                .iter()
                .map(|c| GpuFogCluster {
                    center: f3(c.center),
                    radius: c.radius as f32,
                    first: c.first,
                    count: c.count,
                    _pad0: 0,
                    _pad1: 0,
                })
                .collect(),
            volumes: m
                .volumes
                .iter()
                .map(|v| GpuFogVolume {
                    center: f3(v.center),
                    shape: match v.shape {
                        VolumeShape::Box => FOG_VOLUME_BOX,
                        VolumeShape::Ellipsoid => FOG_VOLUME_ELLIPSOID,
                    },
                    half_extent: f3(v.half_extent),
                    density: v.density as f32,
                    edge_falloff: v.edge_falloff as f32,
                    noise: v.noise as f32,
                    albedo: v.albedo as f32,
                    phase_g: v.phase_g as f32,
                })
                .collect(),
            lights: m
                .lights
                .iter()
                .map(|l| {
                    let view = l.shadow_view();
                    GpuLight {
                        position: f3(l.position),
                        range: l.range as f32,
                        radiant_intensity: f3(l.radiant_intensity),
                        cos_inner: l.cos_inner as f32,
                        direction: f3(l.direction),
                        cos_outer: l.cos_outer as f32,
                        shadow_tile: l.shadow_tile.map_or(-1, |t| t as i32),
                        shadow_near: view.map_or(0.0, |v| v.near as f32),
                        shadow_far: view.map_or(0.0, |v| v.far as f32),
                        _pad0: 0,
                    }
                })
                .collect(),
            spot_shadow_matrices: m
                .lights
                .iter()
                .filter_map(|l| l.shadow_view())
                .map(|v| v.clip_from_camera.as_mat4().to_cols_array())
                .collect(),
        }
    }
}

/// A storage buffer that grows to hold its array (never empty: WebGPU
/// binds no zero-sized buffer), made again only when it must grow.
struct GrowingBuffer {
    label: &'static str,
    buffer: wgpu::Buffer,
    capacity: u64,
}

impl GrowingBuffer {
    fn new(ctx: &Context, label: &'static str, element: u64) -> Self {
        Self { label, buffer: Self::make(ctx, label, element), capacity: element }
    }

    fn make(ctx: &Context, label: &str, size: u64) -> wgpu::Buffer {
        ctx.create_buffer(label, size, wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST)
    }

    fn write(&mut self, ctx: &Context, bytes: &[u8]) {
        let size = bytes.len() as u64;
        if size > self.capacity {
            let capacity = size.next_power_of_two();
            self.buffer = Self::make(ctx, self.label, capacity);
            self.capacity = capacity;
        }
        if size > 0 {
            ctx.queue.write_buffer(&self.buffer, 0, bytes);
        }
    }
}

fn fog_volume(ctx: &Context, label: &str, format: wgpu::TextureFormat, [x, y, z]: [u32; 3]) -> wgpu::TextureView {
    ctx.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d { width: x, height: y, depth_or_array_layers: z },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D3,
        format,
        usage: wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::TEXTURE_BINDING,
        view_formats: &[],
    })
    .create_view(&Default::default())
}

/// Group 0's media bindings, made once and written each frame.
pub struct MediaBuffers {
    pub uniform: wgpu::Buffer,
    /// The fog's light-space shadow volume (near::FogShadow writes it):
    /// 1 x 1 x 1 while the frame has no clusters or volumes.
    pub fog_shadow: wgpu::TextureView,
    fog_shadow_size: [u32; 3],
    /// The fog's density volume (near::Near's fog_density pass writes it).
    pub fog_density: wgpu::TextureView,
    fog_density_size: [u32; 3],
    spheroids: GrowingBuffer,
    clusters: GrowingBuffer,
    volumes: GrowingBuffer,
    lights: GrowingBuffer,
    spot_shadow_matrices: GrowingBuffer,
    /// The shadowed spots' shadow maps, a row of square tiles (a 1 x 1
    /// placeholder while the frame has none; scene::SpotShadowPass draws it).
    pub spot_shadow_atlas: SpotShadowAtlas,
}

/// The depth atlas of the shadowed spots: `tiles` square tiles of `size`
/// texels side by side.
pub struct SpotShadowAtlas {
    pub texture: wgpu::Texture,
    pub view: wgpu::TextureView,
    pub size: u32,
    pub tiles: u32,
}

impl SpotShadowAtlas {
    fn new(ctx: &Context, size: u32, tiles: u32) -> Self {
        let texture = ctx.create_texture(&wgpu::TextureDescriptor {
            label: Some("spot_shadow_atlas"),
            size: wgpu::Extent3d { width: size * tiles.max(1), height: size, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Depth32Float,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = texture.create_view(&Default::default());
        Self { texture, view, size, tiles }
    }
}

impl MediaBuffers {
    pub fn new(ctx: &Context) -> Self {
        let size = |n: usize| n as u64;
        Self {
            uniform: ctx.uniform_buffer("media", &<GpuMedia as Zeroable>::zeroed()),
            fog_shadow: fog_volume(ctx, "fog_shadow", wgpu::TextureFormat::R32Float, [1; 3]),
            fog_shadow_size: [1; 3],
            fog_density: fog_volume(ctx, "fog_density", wgpu::TextureFormat::Rgba32Float, [1; 3]),
            fog_density_size: [1; 3],
            spheroids: GrowingBuffer::new(ctx, "fog_spheroids", size(std::mem::size_of::<GpuFogSpheroid>())),
            clusters: GrowingBuffer::new(ctx, "fog_clusters", size(std::mem::size_of::<GpuFogCluster>())),
            volumes: GrowingBuffer::new(ctx, "fog_volumes", size(std::mem::size_of::<GpuFogVolume>())),
            lights: GrowingBuffer::new(ctx, "lights", size(std::mem::size_of::<GpuLight>())),
            spot_shadow_matrices: GrowingBuffer::new(ctx, "spot_shadow_matrices", 64),
            spot_shadow_atlas: SpotShadowAtlas::new(ctx, 1, 1),
        }
    }

    /// Uploads the frame's media (and makes the shadow volume its size).
    pub fn write(&mut self, ctx: &Context, media: &MediaFrame) {
        let size = media.fog_shadow.map_or([1; 3], |g| g.size.to_array());
        if size != self.fog_shadow_size {
            self.fog_shadow = fog_volume(ctx, "fog_shadow", wgpu::TextureFormat::R32Float, size);
            self.fog_shadow_size = size;
        }
        let size = media.fog_density.map_or([1; 3], |g| g.size.to_array());
        if size != self.fog_density_size {
            self.fog_density = fog_volume(ctx, "fog_density", wgpu::TextureFormat::Rgba32Float, size);
            self.fog_density_size = size;
        }
        ctx.queue.write_buffer(&self.uniform, 0, bytemuck::bytes_of(&GpuMedia::from(media)));
        let a = GpuMediaArrays::from(media);
        self.spheroids.write(ctx, bytemuck::cast_slice(&a.spheroids));
        self.clusters.write(ctx, bytemuck::cast_slice(&a.clusters));
        self.volumes.write(ctx, bytemuck::cast_slice(&a.volumes));
        self.lights.write(ctx, bytemuck::cast_slice(&a.lights));
        self.spot_shadow_matrices.write(ctx, bytemuck::cast_slice(&a.spot_shadow_matrices));
    }

    /// Makes the spot shadow atlas `tiles` tiles of `size` texels (kept while
    /// that does not change; 1 x 1 without tiles).
    pub fn prepare_spot_shadows(&mut self, ctx: &Context, size: u32, tiles: u32) {
        let size = if tiles == 0 { 1 } else { size };
        let a = &self.spot_shadow_atlas;
        if (a.size, a.tiles) != (size, tiles) {
            self.spot_shadow_atlas = SpotShadowAtlas::new(ctx, size, tiles);
        }
    }

    pub fn spot_shadow_matrices(&self) -> &wgpu::Buffer {
        &self.spot_shadow_matrices.buffer
    }

    /// Texels of the density volume.
    pub fn fog_density_size(&self) -> [u32; 3] {
        self.fog_density_size
    }

    pub fn spheroids(&self) -> &wgpu::Buffer {
        &self.spheroids.buffer
    }

    pub fn clusters(&self) -> &wgpu::Buffer {
        &self.clusters.buffer
    }

    pub fn volumes(&self) -> &wgpu::Buffer {
        &self.volumes.buffer
    }

    pub fn lights(&self) -> &wgpu::Buffer {
        &self.lights.buffer
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shaders::{assert_layout, field_offsets as fields};
    use std::mem::size_of;

    #[test]
    fn gpu_media_matches_wgsl() {
        let rust = fields!(GpuMedia; noise_offset, noise_frequency, fog_bounds_min, noise_octaves, fog_bounds_max,
            cluster_count, volume_count, light_count, shadow_steps, present, height_fog, fog_shadow, fog_density,
            permutation);
        assert_layout("brute", "MediaParams", rust, size_of::<GpuMedia>());
        let rust = fields!(GpuHeightFog; density, base, scale_height, albedo, phase_g, camera_altitude,
            bottom_radius, _pad0);
        assert_layout("brute", "HeightFog", rust, size_of::<GpuHeightFog>());
        let rust = fields!(GpuFogGrid; origin, enabled, u, _pad0, v, _pad1, w, step, size, _pad2);
        assert_layout("brute", "FogGrid", rust, size_of::<GpuFogGrid>());
    }

    #[test]
    fn gpu_media_arrays_match_wgsl() {
        let rust = fields!(GpuFogSpheroid; center, radius, density, noise, albedo, phase_g);
        assert_layout("brute", "FogSpheroid", rust, size_of::<GpuFogSpheroid>());
        let rust = fields!(GpuFogCluster; center, radius, first, count, _pad0, _pad1);
        assert_layout("brute", "FogCluster", rust, size_of::<GpuFogCluster>());
        let rust = fields!(GpuFogVolume; center, shape, half_extent, density, edge_falloff, noise, albedo, phase_g);
        assert_layout("brute", "FogVolume", rust, size_of::<GpuFogVolume>());
        let rust = fields!(GpuLight; position, range, radiant_intensity, cos_inner, direction, cos_outer,
            shadow_tile, shadow_near, shadow_far, _pad0);
        assert_layout("brute", "LightParams", rust, size_of::<GpuLight>());
    }
}

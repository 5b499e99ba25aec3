//! GPU context: headless adapter selection, capability checks up front,
//! timestamp queries and texture readback.

pub mod pass;

use crate::error::{Error, Result};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

pub use crate::shaders::ParameterBinding;
pub use pass::{Cached, ComputePass, Dispatch, FrameBindings, PassGroup};

/// The texel format of the tables that passes read through common::atmosphere's
/// lut_bilinear (the optical depth, multiple-scattering, sky-irradiance and
/// sky-view tables): RGBA f32, read by hand so that no filterable-float
/// feature is needed and the CPU twins are exact.
pub const TABLE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;

/// Set to a substring of an adapter's name to pick it (case-insensitive).
pub const ADAPTER_ENV: &str = "VOLSKY_ADAPTER";

/// Set to `storage` (or `uniform`) to choose how shaders read their
/// parameter blocks (ParameterBinding) in every context that
/// `Context::new` or `from_adapter` opens.
pub const PARAMETER_BLOCKS_ENV: &str = "VOLSKY_PARAMETER_BLOCKS";

/// The fix printed with every "no adapter" error.
pub const NO_ADAPTER_HELP: &str =
    "volsky needs a Vulkan (or GL/Metal/DX12) adapter. On Debian or Ubuntu without a GPU, \
install Mesa's software Vulkan driver: `sudo apt-get install -y mesa-vulkan-drivers libvulkan1` \
(scripts/setup does this when run as root).";

/// Parameter-block buffers serve both bindings.
pub const PARAMETER_BLOCK_USAGE: wgpu::BufferUsages =
    wgpu::BufferUsages::UNIFORM.union(wgpu::BufferUsages::STORAGE).union(wgpu::BufferUsages::COPY_DST);

#[derive(Clone)]
pub struct Context {
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub info: wgpu::AdapterInfo,
    /// Whether per-pass GPU timing through timestamp queries is available.
    pub timestamps: bool,
    /// How the shaders of renderers made on this context read their
    /// parameter blocks (ParameterBinding): Uniform unless
    /// VOLSKY_PARAMETER_BLOCKS says otherwise or it is changed before
    /// `Renderer::new`.
    pub parameter_binding: ParameterBinding,
    /// What this context (and its clones) created: every buffer, texture
    /// and bind group of volsky goes through `create_buffer`,
    /// `create_texture` and `create_bind_group` below.
    created: Arc<CreatedCounters>,
}

#[derive(Default)]
struct CreatedCounters {
    buffers: AtomicU64,
    textures: AtomicU64,
    bind_groups: AtomicU64,
}

/// How many buffers, textures and bind groups a context has created.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Allocations {
    pub buffers: u64,
    pub textures: u64,
    pub bind_groups: u64,
}

fn device_type_rank(t: wgpu::DeviceType) -> u32 {
    match t {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Cpu => 3,
        wgpu::DeviceType::Other => 4,
    }
}

/// Of `adapters`: the first one named by VOLSKY_ADAPTER, else a discrete
/// GPU, else the best other kind, Vulkan first among equals. `scope` says
/// which adapters were offered, for the errors (" that can present to the
/// window"; empty for all of them).
pub fn choose_adapter(adapters: Vec<wgpu::Adapter>, scope: &str) -> Result<wgpu::Adapter> {
    if adapters.is_empty() {
        return Err(Error::Gpu(format!("no GPU adapter{scope} found. {NO_ADAPTER_HELP}")));
    }
    let names: Vec<String> = adapters
        .iter()
        .map(|a| {
            let i = a.get_info();
            format!("{} ({:?}, {:?})", i.name, i.device_type, i.backend)
        })
        .collect();
    let wanted = std::env::var(ADAPTER_ENV).ok().filter(|s| !s.is_empty());
    match &wanted {
        Some(w) => {
            let lower = w.to_lowercase();
            adapters.into_iter().find(|a| a.get_info().name.to_lowercase().contains(&lower)).ok_or_else(|| {
                Error::Gpu(format!("{ADAPTER_ENV}={w} matches no adapter{scope}; available: {}", names.join("; ")))
            })
        }
        None => Ok(adapters
            .into_iter()
            .min_by_key(|a| {
                let i = a.get_info();
                // Prefer Vulkan among equals: it is what CI tests.
                (device_type_rank(i.device_type), (i.backend != wgpu::Backend::Vulkan) as u32)
            })
            .expect("non-empty")),
    }
}

impl Context {
    /// Picks an adapter (choose_adapter), then checks what volsky needs.
    pub fn new() -> Result<Context> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
        Self::from_adapter(choose_adapter(adapters, "")?)
    }

    pub fn from_adapter(adapter: wgpu::Adapter) -> Result<Context> {
        let info = adapter.get_info();
        let limits = adapter.limits();
        let needed: &[(&str, u32, u32)] = &[
            ("max_texture_dimension_2d", limits.max_texture_dimension_2d, 4096),
            ("max_storage_textures_per_shader_stage", limits.max_storage_textures_per_shader_stage, 4),
            ("max_color_attachments", limits.max_color_attachments, 2),
            ("max_compute_invocations_per_workgroup", limits.max_compute_invocations_per_workgroup, 64),
        ];
        for (name, have, need) in needed {
            if have < need {
                return Err(Error::Gpu(format!(
                    "adapter {} has {name} = {have}, volsky needs at least {need}",
                    info.name
                )));
            }
        }
        let timestamps = adapter.features().contains(wgpu::Features::TIMESTAMP_QUERY);
        let required_features = if timestamps { wgpu::Features::TIMESTAMP_QUERY } else { wgpu::Features::empty() };
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("volsky"),
            required_features,
            required_limits: limits,
            ..Default::default()
        }))
        .map_err(|e| Error::Gpu(format!("cannot open a device on adapter {}: {e}", info.name)))?;
        let parameter_binding = match std::env::var(PARAMETER_BLOCKS_ENV).ok().as_deref() {
            None | Some("") | Some("uniform") => ParameterBinding::Uniform,
            Some("storage") => ParameterBinding::Storage,
            Some(other) => {
                return Err(Error::Param(crate::error::ParamError {
                    field: PARAMETER_BLOCKS_ENV.into(),
                    value: other.into(),
                    allowed: "uniform or storage".into(),
                }))
            }
        };
        Ok(Context { adapter, device, queue, info, timestamps, parameter_binding, created: Arc::default() })
    }

    /// For a process that renders frame after frame (the viewer): the
    /// binding `ParameterBinding::for_many_frames` gives this adapter,
    /// unless VOLSKY_PARAMETER_BLOCKS chose one.
    pub fn bind_for_many_frames(&mut self) {
        if std::env::var_os(PARAMETER_BLOCKS_ENV).is_none() {
            self.parameter_binding = ParameterBinding::for_many_frames(&self.info);
        }
    }

    /// What the context has created so far (tests hold frames at an
    /// unchanged size to creating nothing).
    pub fn allocations(&self) -> Allocations {
        Allocations {
            buffers: self.created.buffers.load(Ordering::Relaxed),
            textures: self.created.textures.load(Ordering::Relaxed),
            bind_groups: self.created.bind_groups.load(Ordering::Relaxed),
        }
    }

    pub fn create_buffer(&self, label: &str, size: u64, usage: wgpu::BufferUsages) -> wgpu::Buffer {
        self.created.buffers.fetch_add(1, Ordering::Relaxed);
        self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size,
            usage,
            mapped_at_creation: false,
        })
    }

    pub fn create_buffer_init(&self, label: &str, contents: &[u8], usage: wgpu::BufferUsages) -> wgpu::Buffer {
        use wgpu::util::DeviceExt;
        self.created.buffers.fetch_add(1, Ordering::Relaxed);
        self.device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some(label), contents, usage })
    }

    pub fn create_texture(&self, desc: &wgpu::TextureDescriptor<'_>) -> wgpu::Texture {
        self.created.textures.fetch_add(1, Ordering::Relaxed);
        self.device.create_texture(desc)
    }

    pub fn create_bind_group(&self, desc: &wgpu::BindGroupDescriptor<'_>) -> wgpu::BindGroup {
        self.created.bind_groups.fetch_add(1, Ordering::Relaxed);
        self.device.create_bind_group(desc)
    }

    /// "name (backend)" for reports.
    pub fn adapter_name(&self) -> String {
        format!("{} ({:?})", self.info.name, self.info.backend)
    }

    pub fn uniform_buffer<T: bytemuck::Pod>(&self, label: &str, value: &T) -> wgpu::Buffer {
        self.create_buffer_init(label, bytemuck::bytes_of(value), PARAMETER_BLOCK_USAGE)
    }

    /// Blocks until `buffer` is mapped and returns a copy of its contents.
    pub fn read_buffer(&self, buffer: &wgpu::Buffer) -> Result<Vec<u8>> {
        let slice = buffer.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.device
            .poll(wgpu::PollType::Wait { submission_index: None, timeout: None })
            .map_err(|e| Error::Gpu(format!("waiting for the GPU failed: {e}")))?;
        rx.recv()
            .map_err(|e| Error::Gpu(format!("readback channel closed: {e}")))?
            .map_err(|e| Error::Gpu(format!("mapping a readback buffer failed: {e}")))?;
        let data = slice
            .get_mapped_range()
            .map_err(|e| Error::Gpu(format!("reading a mapped buffer failed: {e:?}")))?
            .to_vec();
        buffer.unmap();
        Ok(data)
    }
}

/// Creates a bind group for `layout` from (binding, resource) pairs.
pub fn bind_group(
    ctx: &Context,
    label: &str,
    layout: &wgpu::BindGroupLayout,
    entries: &[(u32, wgpu::BindingResource<'_>)],
) -> wgpu::BindGroup {
    let entries: Vec<wgpu::BindGroupEntry> = entries
        .iter()
        .map(|(binding, resource)| wgpu::BindGroupEntry { binding: *binding, resource: resource.clone() })
        .collect();
    ctx.create_bind_group(&wgpu::BindGroupDescriptor { label: Some(label), layout, entries: &entries })
}

/// The group-0 bindings (common::bindings) that the entry points of entry
/// file `label` use, in binding order: what wgpu puts in the layout it
/// derives for a pipeline of those entry points, so what the pipeline's
/// frame bind group must hold. naga reads them from the composed WGSL; call
/// it when the pipeline is built, not per frame.
pub fn group0_slots(label: &str, entry_points: &[&str]) -> Vec<u32> {
    let src = crate::shaders::compose(label);
    let module = naga::front::wgsl::parse_str(&src).unwrap_or_else(|e| panic!("{label}: {}", e.emit_to_string(&src)));
    let info = naga::valid::Validator::new(naga::valid::ValidationFlags::all(), naga::valid::Capabilities::all())
        .validate(&module)
        .unwrap_or_else(|e| panic!("{label}: {}", e.emit_to_string(&src)));
    assert!(
        module.entry_points.iter().any(|ep| entry_points.contains(&ep.name.as_str())),
        "{label} has none of the entry points {entry_points:?}"
    );
    let mut slots = Vec::new();
    for (index, ep) in module.entry_points.iter().enumerate() {
        if !entry_points.contains(&ep.name.as_str()) {
            continue;
        }
        let uses = info.get_entry_point(index);
        for (handle, global) in module.global_variables.iter() {
            if let Some(b) = &global.binding {
                if b.group == 0 && !uses[handle].is_empty() && !slots.contains(&b.binding) {
                    slots.push(b.binding);
                }
            }
        }
    }
    slots.sort_unstable();
    slots
}

/// A compute pipeline (entry point `main`) and the group-0 slots of the
/// frame's bindings that its shader uses, both from its entry file.
pub struct FramePipeline {
    pub pipeline: wgpu::ComputePipeline,
    pub group0: Vec<u32>,
}

impl FramePipeline {
    pub fn new(ctx: &Context, label: &str) -> Self {
        Self::with_constants(ctx, label, &[])
    }

    /// With values for the shader's `override` constants.
    pub fn with_constants(ctx: &Context, label: &str, constants: &[(&str, f64)]) -> Self {
        Self { pipeline: compute_pipeline_with(ctx, label, constants), group0: group0_slots(label, &["main"]) }
    }
}

/// A compute pipeline with the layout derived from the shader.
pub fn compute_pipeline(ctx: &Context, label: &str) -> wgpu::ComputePipeline {
    compute_pipeline_with(ctx, label, &[])
}

/// A compute pipeline with values for the entry file's `override` constants.
pub fn compute_pipeline_with(ctx: &Context, label: &str, constants: &[(&str, f64)]) -> wgpu::ComputePipeline {
    let module = crate::shaders::module(&ctx.device, label, ctx.parameter_binding);
    ctx.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(label),
        layout: None,
        module: &module,
        entry_point: Some("main"),
        compilation_options: wgpu::PipelineCompilationOptions { constants, ..Default::default() },
        cache: None,
    })
}

pub fn workgroups(width: u32, height: u32) -> (u32, u32) {
    let (x, y) = crate::shaders::WORKGROUP_SIZE;
    (width.div_ceil(x), height.div_ceil(y))
}

/// A 2D texture readable back to the CPU: the staging buffer with rows padded
/// to wgpu's 256-byte alignment.
pub struct Readback {
    pub buffer: wgpu::Buffer,
    pub width: u32,
    pub height: u32,
    pub bytes_per_pixel: u32,
    pub padded_row: u32,
}

impl Readback {
    pub fn new(ctx: &Context, label: &str, width: u32, height: u32, bytes_per_pixel: u32) -> Self {
        let padded_row =
            (width * bytes_per_pixel).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let usage = wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ;
        let buffer = ctx.create_buffer(label, (padded_row * height) as u64, usage);
        Self { buffer, width, height, bytes_per_pixel, padded_row }
    }

    pub fn copy_from(&self, encoder: &mut wgpu::CommandEncoder, texture: &wgpu::Texture, aspect: wgpu::TextureAspect) {
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo { texture, mip_level: 0, origin: wgpu::Origin3d::ZERO, aspect },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.padded_row),
                    rows_per_image: Some(self.height),
                },
            },
            wgpu::Extent3d { width: self.width, height: self.height, depth_or_array_layers: 1 },
        );
    }

    /// A plain buffer readback of `size` bytes (read with Context::read_buffer).
    pub fn new_buffer(ctx: &Context, label: &str, size: u64) -> Self {
        let buffer = ctx.create_buffer(label, size, wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ);
        Self { buffer, width: size as u32, height: 1, bytes_per_pixel: 1, padded_row: size as u32 }
    }

    pub fn copy_buffer(&self, encoder: &mut wgpu::CommandEncoder, source: &wgpu::Buffer) {
        encoder.copy_buffer_to_buffer(source, 0, &self.buffer, 0, self.buffer.size());
    }

    /// Tightly packed rows.
    pub fn read(&self, ctx: &Context) -> Result<Vec<u8>> {
        let data = ctx.read_buffer(&self.buffer)?;
        let row = (self.width * self.bytes_per_pixel) as usize;
        let mut out = Vec::with_capacity(row * self.height as usize);
        for y in 0..self.height as usize {
            let start = y * self.padded_row as usize;
            out.extend_from_slice(&data[start..start + row]);
        }
        Ok(out)
    }
}

/// Per-pass GPU timing. A frame opens with a marker (an empty compute
/// pass that writes one timestamp), and each pass writes a timestamp at its
/// beginning and its end. A pass's time runs from the end of the one
/// before it (or the marker) to its own end, so the passes' times add up
/// to the frame's span, the gaps between passes included.
///
/// Not from each pass's own two timestamps: lavapipe (Mesa 22.3) records a
/// timestamp at the flush that the next timestamp write makes, once any
/// render pass has bound a framebuffer. A compute pass's begin timestamp
/// then lands at its end, and its work falls between the previous pass's
/// end and its own begin. Measured: after a render pass, a 1.8 s dispatch
/// read 0.2 ms between its own timestamps and 1.78 s from the previous
/// end (`pass_durations`; BENCHMARKS.md, sixteenth round). A GPU that
/// records each timestamp where it stands gives the pass's time plus the
/// gap before it. The begin timestamps are read by no sum, but they stay:
/// on lavapipe the flush that each one makes is what records the previous
/// pass's end at that pass's end, not at the end of the next pass.
pub struct Timer {
    query_set: Option<wgpu::QuerySet>,
    resolve: Option<wgpu::Buffer>,
    staging: Option<wgpu::Buffer>,
    names: Vec<&'static str>,
    capacity: u32,
}

impl Timer {
    pub fn new(ctx: &Context, capacity: u32) -> Self {
        if !ctx.timestamps {
            return Self { query_set: None, resolve: None, staging: None, names: Vec::new(), capacity };
        }
        let count = capacity * 2 + 1;
        let query_set = ctx.device.create_query_set(&wgpu::QuerySetDescriptor {
            label: Some("pass timestamps"),
            ty: wgpu::QueryType::Timestamp,
            count,
        });
        let size = count as u64 * 8;
        let resolve = ctx.create_buffer(
            "timestamp resolve",
            size,
            wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
        );
        let staging =
            ctx.create_buffer("timestamp staging", size, wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ);
        Self { query_set: Some(query_set), resolve: Some(resolve), staging: Some(staging), names: Vec::new(), capacity }
    }

    /// Starts a frame's timing: the marker that the first pass's time
    /// runs from.
    pub fn begin_frame(&mut self, encoder: &mut wgpu::CommandEncoder) {
        self.names.clear();
        if let Some(query_set) = &self.query_set {
            let timestamp_writes = wgpu::ComputePassTimestampWrites {
                query_set,
                beginning_of_pass_write_index: None,
                end_of_pass_write_index: Some(0),
            };
            encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("frame start"),
                timestamp_writes: Some(timestamp_writes),
            });
        }
    }

    fn next(&mut self, name: &'static str) -> Option<(&wgpu::QuerySet, u32)> {
        let qs = self.query_set.as_ref()?;
        let i = self.names.len() as u32;
        assert!(i < self.capacity, "Timer capacity {} exceeded", self.capacity);
        self.names.push(name);
        Some((qs, 1 + i * 2))
    }

    pub fn compute(&mut self, name: &'static str) -> Option<wgpu::ComputePassTimestampWrites<'_>> {
        self.next(name).map(|(query_set, i)| wgpu::ComputePassTimestampWrites {
            query_set,
            beginning_of_pass_write_index: Some(i),
            end_of_pass_write_index: Some(i + 1),
        })
    }

    pub fn render(&mut self, name: &'static str) -> Option<wgpu::RenderPassTimestampWrites<'_>> {
        self.next(name).map(|(query_set, i)| wgpu::RenderPassTimestampWrites {
            query_set,
            beginning_of_pass_write_index: Some(i),
            end_of_pass_write_index: Some(i + 1),
        })
    }

    pub fn resolve(&self, encoder: &mut wgpu::CommandEncoder) {
        if let (Some(qs), Some(resolve), Some(staging)) = (&self.query_set, &self.resolve, &self.staging) {
            let n = self.names.len() as u32 * 2 + 1;
            if n > 1 {
                encoder.resolve_query_set(qs, 0..n, resolve, 0);
                encoder.copy_buffer_to_buffer(resolve, 0, staging, 0, n as u64 * 8);
            }
        }
    }

    /// (pass name, GPU milliseconds) in submission order; empty without timestamps.
    pub fn read(&self, ctx: &Context) -> Result<Vec<(String, f64)>> {
        let Some(staging) = &self.staging else {
            return Ok(Vec::new());
        };
        if self.names.is_empty() {
            return Ok(Vec::new());
        }
        let data = ctx.read_buffer(staging)?;
        let ticks: &[u64] = bytemuck::cast_slice(&data);
        let period_ns = ctx.queue.get_timestamp_period() as f64;
        let durations = pass_durations(&ticks[..2 * self.names.len() + 1]);
        Ok(self
            .names
            .iter()
            .zip(durations)
            .map(|(name, dt)| (name.to_string(), dt as f64 * period_ns * 1e-6))
            .collect())
    }
}

/// Each pass's time in ticks from a frame's timestamps: the marker, then
/// each pass's begin and end. From the previous pass's end (the marker for
/// the first) to the pass's own end (see Timer).
pub fn pass_durations(ticks: &[u64]) -> Vec<u64> {
    // The marker and the passes' ends: the even indices.
    let ends: Vec<u64> = ticks.iter().step_by(2).copied().collect();
    ends.windows(2).map(|w| w[1].saturating_sub(w[0])).collect()
}

/// A single-mip 2D texture.
pub fn texture_2d(
    ctx: &Context,
    label: &str,
    (width, height): (u32, u32),
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
) -> wgpu::Texture {
    ctx.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d { width, height, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}

#[cfg(test)]
mod tests {
    use super::pass_durations;

    #[test]
    fn a_pass_runs_from_the_previous_end_to_its_own() {
        // Timestamps recorded where they stand: marker, then (begin, end)
        // of two passes with a gap of 1 between them.
        assert_eq!(pass_durations(&[0, 1, 11, 12, 15]), vec![11, 4]);
        // lavapipe after a render pass (the sixteenth round's probe, in
        // tenths of a millisecond): a clear, then compute passes whose
        // begin lands at their end. Their own pairs read 2, 0 and 1; their
        // work lies between the previous end and their begin.
        let ticks = [0, 0, 60, 17896, 17898, 17910, 17910, 33877, 33878];
        assert_eq!(pass_durations(&ticks), vec![60, 17838, 12, 15968]);
        assert_eq!(pass_durations(&[7]), Vec::<u64>::new());
    }
}

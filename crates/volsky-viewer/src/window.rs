//! The window: winit 0.30 with a wgpu surface, egui-winit for input and
//! HiDPI, vsync on or off. The viewer (app.rs) does the rest.

use crate::app::{ScreenshotRequest, ViewOptions, Viewer};
use std::sync::Arc;
use std::time::Instant;
use volsky::{Context, Error};
use winit::application::ApplicationHandler;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::window::{Window, WindowId};

struct Open {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    egui_state: egui_winit::State,
    viewer: Viewer,
}

struct App {
    opts: ViewOptions,
    open: Option<Open>,
    result: Result<(), Error>,
    last: Instant,
}

pub fn run(opts: ViewOptions) -> Result<(), Error> {
    let event_loop = EventLoop::new()
        .map_err(|e| Error::Gpu(format!("cannot open a window (no display?): {e}; try --offscreen")))?;
    let mut app = App { opts, open: None, result: Ok(()), last: Instant::now() };
    event_loop.run_app(&mut app).map_err(|e| Error::Gpu(format!("the window's event loop failed: {e}")))?;
    app.result
}

/// An adapter that can present to the surface, chosen as Context::new
/// chooses among all (volsky::gpu::choose_adapter).
fn adapter_for(instance: &wgpu::Instance, surface: &wgpu::Surface<'_>) -> Result<wgpu::Adapter, Error> {
    let adapters: Vec<wgpu::Adapter> = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()))
        .into_iter()
        .filter(|a| a.is_surface_supported(surface))
        .collect();
    volsky::gpu::choose_adapter(adapters, " that can present to the window")
}

impl App {
    fn open(&mut self, event_loop: &ActiveEventLoop) -> Result<Open, Error> {
        let (w, h) = self.opts.window_size;
        let attributes = Window::default_attributes()
            .with_title("volsky")
            .with_inner_size(winit::dpi::LogicalSize::new(w, h))
            .with_resizable(true);
        let window = Arc::new(
            event_loop.create_window(attributes).map_err(|e| Error::Gpu(format!("cannot create the window: {e}")))?,
        );
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let surface = instance
            .create_surface(window.clone())
            .map_err(|e| Error::Gpu(format!("cannot make a surface for the window: {e}")))?;
        let adapter = adapter_for(&instance, &surface)?;
        let ctx = Context::from_adapter(adapter)?;
        let caps = surface.get_capabilities(&ctx.adapter);
        // egui paints in gamma space: a non-sRGB format keeps its colours.
        let format = caps.formats.iter().copied().find(|f| !f.is_srgb()).unwrap_or(caps.formats[0]);
        let size = window.inner_size();
        let present_mode = if self.opts.vsync { wgpu::PresentMode::AutoVsync } else { wgpu::PresentMode::AutoNoVsync };
        let mut config = surface
            .get_default_config(&ctx.adapter, size.width.max(1), size.height.max(1))
            .ok_or_else(|| Error::Gpu(format!("adapter {} cannot present to this window", ctx.info.name)))?;
        config.format = format;
        config.present_mode = present_mode;
        config.desired_maximum_frame_latency = 2;
        surface.configure(&ctx.device, &config);
        let max_side = ctx.device.limits().max_texture_dimension_2d as usize;
        let viewer = Viewer::new(ctx, format, &self.opts)?;
        let egui_state = egui_winit::State::new(
            viewer.egui_ctx.clone(),
            egui::ViewportId::ROOT,
            &window,
            Some(window.scale_factor() as f32),
            None,
            Some(max_side),
        );
        Ok(Open { window, surface, config, egui_state, viewer })
    }

    fn fail(&mut self, event_loop: &ActiveEventLoop, e: Error) {
        eprintln!("volsky view: {e}");
        self.result = Err(e);
        event_loop.exit();
    }

    fn redraw(&mut self, event_loop: &ActiveEventLoop) {
        let Some(o) = self.open.as_mut() else { return };
        let dt = if self.opts.frames.is_some() { crate::FIXED_DT_S } else { self.last.elapsed().as_secs_f64() };
        self.last = Instant::now();
        let last_frame = self.opts.frames.is_some_and(|n| o.viewer.frame + 1 >= n);
        if last_frame {
            if let Some(path) = &self.opts.screenshot {
                o.viewer.screenshots.push(ScreenshotRequest { path: path.clone() });
            }
        }
        let raw = o.egui_state.take_egui_input(&o.window);
        let mut out = o.viewer.run_frame(raw, dt);
        if let Some([w, h]) = o.viewer.window_request.take() {
            // Resized follows from the window system, and reconfigures.
            let _ = o.window.request_inner_size(winit::dpi::LogicalSize::new(w, h));
        }
        o.egui_state.handle_platform_output(&o.window, std::mem::take(&mut out.platform_output));
        let texture = match o.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t) | wgpu::CurrentSurfaceTexture::Suboptimal(t) => t,
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                o.surface.configure(&o.viewer.ctx.device, &o.config);
                return;
            }
            _ => return,
        };
        let view = texture.texture.create_view(&Default::default());
        let size = [o.config.width, o.config.height];
        let painted = o.viewer.paint(out, &view, o.config.format, size);
        o.viewer.ctx.queue.present(texture);
        if let Err(e) = painted {
            o.viewer.report(&e);
            if self.opts.frames.is_some() {
                return self.fail(event_loop, e);
            }
        }
        if last_frame {
            let r = crate::finish(&o.viewer, &self.opts);
            if let Err(e) = r {
                return self.fail(event_loop, e);
            }
            event_loop.exit();
        }
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.open.is_some() {
            return;
        }
        match self.open(event_loop) {
            Ok(o) => {
                o.window.request_redraw();
                self.open = Some(o);
            }
            Err(e) => self.fail(event_loop, e),
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let Some(o) = self.open.as_mut() else { return };
        let response = o.egui_state.on_window_event(&o.window, &event);
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) if size.width > 0 && size.height > 0 => {
                o.config.width = size.width;
                o.config.height = size.height;
                o.surface.configure(&o.viewer.ctx.device, &o.config);
                o.window.request_redraw();
            }
            WindowEvent::RedrawRequested => self.redraw(event_loop),
            _ if response.repaint => o.window.request_redraw(),
            _ => {}
        }
    }

    fn about_to_wait(&mut self, _event_loop: &ActiveEventLoop) {
        // Frames run continuously: a camera in motion, the clock's
        // animation and drifting fog need them; a still view paints the
        // UI only (render_if_changed renders nothing).
        if let Some(o) = &self.open {
            o.window.request_redraw();
        }
    }
}

//! The viewer without a window: the same frames, panels included, painted
//! into an offscreen image (for tests and machines without a display).

use crate::app::{ScreenshotRequest, ViewOptions, Viewer};
use volsky::{Context, Error};

pub fn run(opts: &ViewOptions) -> Result<(), Error> {
    let ctx = Context::new()?;
    let format = wgpu::TextureFormat::Rgba8Unorm;
    let mut viewer = Viewer::new(ctx.clone(), format, opts)?;
    let (mut w, mut h) = opts.window_size;
    let mut view = crate::app::ui_target(&ctx, "viewer offscreen", (w, h), format).create_view(&Default::default());
    let frames = opts.frames.expect("run checks --frames");
    for i in 0..frames {
        let raw = egui::RawInput {
            screen_rect: Some(egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(w as f32, h as f32))),
            ..Default::default()
        };
        if i + 1 == frames {
            if let Some(path) = &opts.screenshot {
                viewer.screenshots.push(ScreenshotRequest { path: path.clone() });
            }
        }
        let out = viewer.run_frame(raw, crate::FIXED_DT_S);
        viewer.paint(out, &view, format, [w, h])?;
        if let Some([nw, nh]) = viewer.window_request.take() {
            // The next frame lays the panels out at the new size.
            (w, h) = (nw, nh);
            view = crate::app::ui_target(&ctx, "viewer offscreen", (w, h), format).create_view(&Default::default());
        }
    }
    crate::finish(&viewer, opts)
}

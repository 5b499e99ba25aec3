//! `volsky bench --report`'s output: `results.json`, `report.md` with the
//! paper's tables in its layout, and three PNG charts (plotters, with
//! egui's default font for text so that no system font is needed).

use plotters::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use volsky::bench::paper::{PaperReport, PAPER_COLUMNS};
use volsky::Error;

/// The paper's own figures (Tan et al. 2020), beside the goals.
const PAPER_EQUAL_QUALITY_SPEEDUP: f64 = 18.4;
const PAPER_COST_RATIO: f64 = 2.05;

/// The chart files, in the order report.md shows them.
pub const CHARTS: &[&str] = &["stages.png", "flip_vs_time.png", "resolution.png"];

const COLOURS: &[RGBColor] = &[
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

/// `bench-results/<adapter>/<date>` under `root`: the adapter's name with
/// anything but letters, digits, '.' and '-' as '_', and today's UTC date.
pub fn report_dir(root: &Path, adapter: &str) -> PathBuf {
    let name: String =
        adapter.chars().map(|c| if c.is_ascii_alphanumeric() || c == '.' || c == '-' { c } else { '_' }).collect();
    root.join(name).join(today())
}

/// Today's UTC date as YYYY-MM-DD (days since 1970 to the civil calendar,
/// Hinnant's algorithm).
fn today() -> String {
    let secs = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs()).unwrap_or(0);
    let z = (secs / 86_400) as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!("{y:04}-{m:02}-{d:02}")
}

fn io(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Output { path: path.display().to_string(), message: e.to_string() }
}

/// Writes the report's files into `dir` (made if missing).
pub fn write(dir: &Path, r: &PaperReport) -> Result<(), Error> {
    std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
    let json = dir.join("results.json");
    std::fs::write(&json, serde_json::to_string_pretty(r).expect("the report serialises")).map_err(|e| io(&json, e))?;
    let md = dir.join("report.md");
    std::fs::write(&md, markdown(r)).map_err(|e| io(&md, e))?;
    // Text in the charts: egui's default proportional font.
    let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, epaint_default_fonts::UBUNTU_LIGHT);
    let chart = |name: &str, draw: &dyn Fn(&Path) -> Draw| {
        let p = dir.join(name);
        draw(&p).map_err(|e| io(&p, e))
    };
    chart(CHARTS[0], &|p| stages_chart(p, r))?;
    chart(CHARTS[1], &|p| flip_time_chart(p, r))?;
    chart(CHARTS[2], &|p| resolution_chart(p, r))?;
    Ok(())
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map(|x| format!("{x:.digits$}")).unwrap_or_else(|| "-".into())
}

/// report.md: the paper's Tables 1 to 3 and Figs. 11 and 12 as tables.
pub fn markdown(r: &PaperReport) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# volsky bench report\n");
    let _ = writeln!(
        s,
        "Adapter: **{}** ({}). volsky {}. {}x{}, median of {} interleaved frames; FLIP against brute force with {} steps.\n",
        r.adapter, r.timing, r.version, r.width, r.height, r.frames, r.reference_steps
    );
    let _ = writeln!(
        s,
        "Where a method's paper has no fog or local lights, it takes its nearest faithful extension: \
         engelhardt2010 and chen2011 draw them with volsky's near level up to the split and their own \
         far level behind it (with the fog); ali2016 marches brute force's media at its low resolution.\n"
    );
    let _ = writeln!(s, "## Goals\n");
    let _ = writeln!(
        s,
        "The evaluation's goals, checked against this report's numbers (the paper measured {}x brute force at equal \
         quality and a cost ratio of {} from 1080p to 4K).\n",
        PAPER_EQUAL_QUALITY_SPEEDUP, PAPER_COST_RATIO
    );
    let _ = writeln!(s, "| goal | verdict | measured |");
    let _ = writeln!(s, "|---|---|---|");
    for g in &r.goals {
        let _ = writeln!(s, "| {} | {} | {} |", g.goal, g.verdict.name(), g.measured);
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "## Table 1: time per stage (ms), first scene\n");
    let _ = writeln!(
        s,
        "| method | {} | total | frame (fastest - slowest) | rays/pixel | fetches/pixel | table bytes/pixel |",
        PAPER_COLUMNS.join(" | ")
    );
    let _ = writeln!(s, "|---|{}---:|---:|---:|---:|---:|", "---:|".repeat(PAPER_COLUMNS.len()));
    for row in &r.table1 {
        let stages: Vec<String> = row.stages.iter().map(|(_, ms)| format!("{ms:.2}")).collect();
        let _ = writeln!(
            s,
            "| {} | {} | {:.2} | {:.2} ({:.2} - {:.2}) | {:.4} | {:.2} | {:.0} |",
            row.method,
            stages.join(" | "),
            row.total_ms,
            row.frame_ms,
            row.frame_ms_range.0,
            row.frame_ms_range.1,
            row.rays_per_pixel,
            row.fetches_per_pixel,
            row.table_bytes_per_pixel
        );
    }
    let tables: Vec<String> = r.tables_built_once.iter().map(|(p, ms)| format!("{p} {ms:.2} ms")).collect();
    let _ = writeln!(
        s,
        "\nBuilt once per atmosphere, not per frame: {}. \"optical depth\" above is the per-frame part (volsky's sky-view table).\n",
        tables.join(", ")
    );
    let _ = writeln!(s, "## Table 2: frame time and FPS per size\n");
    let sizes: Vec<(u32, u32)> = {
        let mut v: Vec<(u32, u32)> = r.table2.iter().map(|x| (x.width, x.height)).collect();
        v.dedup();
        v
    };
    let header: Vec<String> = sizes.iter().map(|(w, h)| format!("{w}x{h} ms | FPS")).collect();
    let _ = writeln!(s, "| method | {} | cost ratio, last / first |", header.join(" | "));
    let _ = writeln!(s, "|---|{}---:|", "---:|---:|".repeat(sizes.len()));
    for (method, ratio) in &r.table2_cost_ratio {
        let cells: Vec<String> = r
            .table2
            .iter()
            .filter(|x| x.method == *method)
            .map(|x| format!("{:.2} | {:.2}", x.frame_ms, x.fps))
            .collect();
        let _ = writeln!(s, "| {method} | {} | {ratio:.2} |", cells.join(" | "));
    }
    let _ = writeln!(s, "\n## Table 3 and Fig. 11: equal time (the most steps within volsky's frame time)\n");
    let _ = writeln!(
        s,
        "Each step count is timed interleaved with volsky at its defaults and fits where its frame is no slower than \
         volsky's in that run; \"N+\" where the largest count tried still fit.\n"
    );
    let _ = writeln!(
        s,
        "| scene | volsky ms (alone) | method | steps | frame ms | volsky ms (same run) | FLIP mean | FLIP p99 |"
    );
    let _ = writeln!(s, "|---|---:|---|---:|---:|---:|---:|---:|");
    for scene in &r.table3 {
        for m in &scene.methods {
            let steps = match m.steps {
                Some(n) if m.limit_found => n.to_string(),
                Some(n) => format!("{n}+"),
                None => "none fits".into(),
            };
            let same_run = m.tried.iter().find(|t| Some(t.0) == m.steps).map(|t| t.2);
            let _ = writeln!(
                s,
                "| {} | {:.2} | {} | {steps} | {} | {} | {} | {} |",
                scene.scene,
                scene.budget_ms,
                m.method,
                opt(m.frame_ms, 2),
                opt(same_run, 2),
                opt(m.flip.map(|f| f.mean), 4),
                opt(m.flip.map(|f| f.p99), 4)
            );
        }
    }
    let _ = writeln!(s, "\n## Fig. 12: equal quality (each method's cheapest step count at volsky's FLIP)\n");
    let _ = writeln!(
        s,
        "Where a method did not reach volsky's FLIP (\"> N\" steps), its volumetric speed-up is \"> x\": its time at \
         the most steps tried, timed beside volsky, over volsky's; equal quality takes more steps.\n"
    );
    let eq = &r.equal_quality;
    let _ = writeln!(
        s,
        "| scene | volsky FLIP | method | steps | its FLIP | volumetric speed-up | frame speed-up | fewer fetches |"
    );
    let _ = writeln!(s, "|---|---:|---|---:|---:|---:|---:|---:|");
    for scene in &eq.scenes {
        for e in &scene.equal_quality {
            let (steps, flip) = match &e.chosen {
                Some(c) => (c.steps.to_string(), format!("{:.4}", c.flip.mean)),
                None => (format!("> {}", e.tried.last().map(|t| t.0).unwrap_or(0)), "-".into()),
            };
            let _ = writeln!(
                s,
                "| {} | {:.4} | {} | {steps} | {flip} | {} | {} | {} |",
                scene.scene,
                e.target_flip_mean,
                e.method,
                match (e.volumetric_speedup, e.volumetric_speedup_lower_bound) {
                    (None, Some(b)) => format!("> {b:.2}"),
                    (v, _) => opt(v, 2),
                },
                opt(e.frame_speedup, 2),
                opt(e.fetch_ratio, 1)
            );
        }
    }
    let _ = writeln!(s, "\nGeometric means over the scenes where the method reached volsky's FLIP:\n");
    let _ = writeln!(s, "| method | volumetric speed-up | frame speed-up | fewer fetches | scenes not reached |");
    let _ = writeln!(s, "|---|---:|---:|---:|---|");
    for m in &eq.equal_quality_means {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} |",
            m.method,
            opt(m.volumetric_speedup, 2),
            opt(m.frame_speedup, 2),
            opt(m.fetch_ratio, 1),
            if m.scenes_without_equal_quality.is_empty() {
                "-".into()
            } else {
                m.scenes_without_equal_quality.join(", ")
            }
        );
    }
    let _ = writeln!(s, "\n## Work per pixel (adapter-independent), first scene\n");
    let _ = writeln!(
        s,
        "Table bytes: texels of the atmosphere's tables (optical depth, multiple scattering, sky irradiance, \
         sky view) that the volumetric passes read, {} bytes each; the per-frame sky-view table's build counts, \
         the scene and the composite (the same for every method) do not.\n",
        volsky::frame::TABLE_TEXEL_BYTES
    );
    let _ = writeln!(s, "| method | rays marched | shadow-map texels | tree nodes | table bytes |");
    let _ = writeln!(s, "|---|---:|---:|---:|---:|");
    let pixels = (r.width as f64) * (r.height as f64);
    for row in &r.table1 {
        let w = row.work;
        let _ = writeln!(
            s,
            "| {} | {:.4} | {:.2} | {:.2} | {:.0} |",
            row.method,
            w.rays_marched as f64 / pixels,
            w.shadow_map_fetches as f64 / pixels,
            w.tree_nodes_visited as f64 / pixels,
            w.table_bytes() as f64 / pixels
        );
    }
    let _ = writeln!(s, "\n## Charts\n");
    for c in CHARTS {
        let _ = writeln!(s, "![{c}]({c})");
    }
    s
}

type Draw = Result<(), Box<dyn std::error::Error>>;

/// Table 1 as stacked bars: ms per paper column, one bar per method.
fn stages_chart(path: &Path, r: &PaperReport) -> Draw {
    let root = BitMapBackend::new(path, (900, 500)).into_drawing_area();
    root.fill(&WHITE)?;
    let n = r.table1.len().max(1);
    let top = r.table1.iter().map(|x| x.total_ms).fold(0.0, f64::max).max(1e-3) * 1.1;
    let mut chart = ChartBuilder::on(&root)
        .caption("Time per stage (Table 1)", ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        // 0 ..= n - 1 as segments: one per method.
        .build_cartesian_2d((0..(n as u32).saturating_sub(1)).into_segmented(), 0.0..top)?;
    let names: Vec<&str> = r.table1.iter().map(|x| x.method).collect();
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(n)
        .x_label_formatter(&|v| {
            match v {
                SegmentValue::CenterOf(i) | SegmentValue::Exact(i) => names.get(*i as usize).map(|s| s.to_string()),
                SegmentValue::Last => None,
            }
            .unwrap_or_default()
        })
        .y_desc("ms")
        .draw()?;
    for (c, column) in PAPER_COLUMNS.iter().enumerate() {
        let colour = COLOURS[c % COLOURS.len()];
        let bars = r.table1.iter().enumerate().map(|(i, row)| {
            let below: f64 = row.stages[..c].iter().map(|(_, ms)| ms).sum();
            let ms = row.stages[c].1;
            let i = i as u32;
            let mut bar = Rectangle::new(
                [(SegmentValue::Exact(i), below), (SegmentValue::Exact(i + 1), below + ms)],
                colour.filled(),
            );
            bar.set_margin(0, 0, 20, 20);
            bar
        });
        chart
            .draw_series(bars)?
            .label(*column)
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 10, y + 5)], colour.filled()));
    }
    chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw()?;
    root.present()?;
    Ok(())
}

/// Fig. 11's search on the first scene: FLIP against frame time, one line
/// per method through the step counts it tried, volsky a point.
fn flip_time_chart(path: &Path, r: &PaperReport) -> Draw {
    let root = BitMapBackend::new(path, (900, 500)).into_drawing_area();
    root.fill(&WHITE)?;
    let Some(scene) = r.table3.first() else { return Ok(()) };
    let mut points: Vec<(&str, Vec<(f64, f64)>)> = Vec::new();
    for m in &scene.methods {
        let mut v: Vec<(f64, f64)> = m.tried.iter().map(|&(_, ms, _, flip)| (ms, flip)).collect();
        if v.is_empty() {
            if let (Some(ms), Some(f)) = (m.frame_ms, m.flip) {
                v.push((ms, f.mean));
            }
        }
        points.push((m.method, v));
    }
    let all: Vec<(f64, f64)> = points.iter().flat_map(|(_, v)| v.iter().copied()).collect();
    let x_max = all.iter().map(|p| p.0).fold(0.0, f64::max).max(1e-3) * 1.1;
    let y_max = all.iter().map(|p| p.1).fold(0.0, f64::max).max(1e-4) * 1.1;
    let mut chart = ChartBuilder::on(&root)
        .caption(format!("FLIP against frame time, {} (Fig. 11)", scene.scene), ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..x_max, 0.0..y_max)?;
    chart.configure_mesh().x_desc("frame ms").y_desc("mean FLIP").draw()?;
    for (i, (name, v)) in points.iter().enumerate() {
        let colour = COLOURS[i % COLOURS.len()];
        chart
            .draw_series(LineSeries::new(v.clone(), colour.stroke_width(2)))?
            .label(*name)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], colour.stroke_width(2)));
        chart.draw_series(v.iter().map(|&p| Circle::new(p, 4, colour.filled())))?;
    }
    chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw()?;
    root.present()?;
    Ok(())
}

/// Table 2: frame time against megapixels, one line per method.
fn resolution_chart(path: &Path, r: &PaperReport) -> Draw {
    let root = BitMapBackend::new(path, (900, 500)).into_drawing_area();
    root.fill(&WHITE)?;
    let mp = |w: u32, h: u32| w as f64 * h as f64 / 1e6;
    let x_max = r.table2.iter().map(|x| mp(x.width, x.height)).fold(0.0, f64::max).max(1e-3) * 1.1;
    let y_max = r.table2.iter().map(|x| x.frame_ms).fold(0.0, f64::max).max(1e-3) * 1.1;
    let mut chart = ChartBuilder::on(&root)
        .caption("Cost against resolution (Table 2)", ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..x_max, 0.0..y_max)?;
    chart.configure_mesh().x_desc("megapixels").y_desc("frame ms").draw()?;
    for (i, (method, _)) in r.table2_cost_ratio.iter().enumerate() {
        let colour = COLOURS[i % COLOURS.len()];
        let v: Vec<(f64, f64)> =
            r.table2.iter().filter(|x| x.method == *method).map(|x| (mp(x.width, x.height), x.frame_ms)).collect();
        chart
            .draw_series(LineSeries::new(v.clone(), colour.stroke_width(2)))?
            .label(*method)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], colour.stroke_width(2)));
        chart.draw_series(v.iter().map(|&p| Circle::new(p, 4, colour.filled())))?;
    }
    chart.configure_series_labels().background_style(WHITE.mix(0.8)).border_style(BLACK).draw()?;
    root.present()?;
    Ok(())
}

//! The performance overlay's history: frame times, per-pass GPU times of
//! each render, and the process's resident memory, for the rolling graph
//! and for the stability figures of a long run (--stats-json).

use std::collections::VecDeque;

/// Frames kept for the graph.
pub const HISTORY: usize = 240;

#[derive(Default)]
pub struct PerfHistory {
    /// Wall-clock seconds between frames, the last HISTORY of them. units: s
    pub frame_s: VecDeque<f64>,
    /// Per render: (GPU or wall ms in total, the passes), the last HISTORY.
    pub renders: VecDeque<(f64, Vec<(String, f64)>)>,
    /// Every frame's time and resident memory, for the run's summary:
    /// the frame step (fixed with --frames) and the wall-clock time between
    /// frames.
    all_frame_s: Vec<f64>,
    all_wall_s: Vec<f64>,
    all_render_ms: Vec<f64>,
    resident: Vec<u64>,
    anonymous: Vec<u64>,
}

/// The process's memory at one frame. units: bytes
#[derive(Clone, Copy, Debug)]
pub struct Memory {
    /// All resident pages, the mapped libraries' included.
    pub resident: u64,
    /// Resident anonymous pages only: the heap and the driver's buffers,
    /// where a leak grows. The mapped libraries' pages (libLLVM's alone
    /// are some 100 MB) leave and return under the machine's memory
    /// pressure, which moves `resident` by tens of MB without a leak.
    pub anonymous: u64,
}

impl PerfHistory {
    /// One frame: its step `dt` and the wall-clock time since the last
    /// one. units: s
    pub fn push_frame(&mut self, dt: f64, wall: f64, memory: Option<Memory>) {
        self.frame_s.push_back(wall);
        if self.frame_s.len() > HISTORY {
            self.frame_s.pop_front();
        }
        self.all_frame_s.push(dt);
        self.all_wall_s.push(wall);
        if let Some(m) = memory {
            self.resident.push(m.resident);
            self.anonymous.push(m.anonymous);
        }
    }

    pub fn push_render(&mut self, total_ms: f64, passes: &[(String, f64)]) {
        self.renders.push_back((total_ms, passes.to_vec()));
        if self.renders.len() > HISTORY {
            self.renders.pop_front();
        }
        self.all_render_ms.push(total_ms);
    }

    /// Frames per second over the graph's window (wall clock).
    pub fn fps(&self) -> f64 {
        let total: f64 = self.frame_s.iter().sum();
        if total > 0.0 {
            self.frame_s.len() as f64 / total
        } else {
            0.0
        }
    }

    /// A run's frame times and memory: medians of its first and last
    /// tenths, and resident memory after the first tenth and at the end.
    pub fn summary(&self, frames: u32, renders: u32, adapter: &str) -> serde_json::Value {
        let tenth = |v: &[f64], last: bool| -> Option<f64> {
            let n = (v.len() / 10).max(1);
            if v.is_empty() {
                return None;
            }
            let part = if last { &v[v.len().saturating_sub(n)..] } else { &v[..n.min(v.len())] };
            let mut s = part.to_vec();
            s.sort_by(|a, b| a.total_cmp(b));
            Some(s[s.len() / 2])
        };
        let mb = |b: Option<&u64>| b.map(|b| *b as f64 / (1024.0 * 1024.0));
        let r = &self.resident;
        let a = &self.anonymous;
        serde_json::json!({
            "adapter": adapter,
            "frames": frames,
            "renders": renders,
            "render_ms_median_first_tenth": tenth(&self.all_render_ms, false),
            "render_ms_median_last_tenth": tenth(&self.all_render_ms, true),
            "frame_step_ms": self.all_frame_s.last().map(|s| s * 1e3),
            "wall_frame_ms_median_first_tenth": tenth(&self.all_wall_s, false).map(|s| s * 1e3),
            "wall_frame_ms_median_last_tenth": tenth(&self.all_wall_s, true).map(|s| s * 1e3),
            "resident_mb_after_first_tenth": mb(r.get(r.len() / 10)),
            "resident_mb_at_end": mb(r.last()),
            "anonymous_mb_after_first_tenth": mb(a.get(a.len() / 10)),
            "anonymous_mb_at_end": mb(a.last()),
            "anonymous_mb_per_frame": a.iter().map(|b| mb(Some(b))).collect::<Vec<_>>(),
        })
    }
}

/// The process's resident memory (Linux: /proc/self/status), or None
/// where the system does not say.
pub fn memory() -> Option<Memory> {
    parse_status(&std::fs::read_to_string("/proc/self/status").ok()?)
}

/// VmRSS and RssAnon of a /proc/<pid>/status text, given in kB.
fn parse_status(text: &str) -> Option<Memory> {
    let field = |name: &str| -> Option<u64> {
        let line = text.lines().find(|l| l.starts_with(name))?;
        let kb: u64 = line[name.len()..].trim().trim_end_matches("kB").trim().parse().ok()?;
        Some(kb * 1024)
    };
    Some(Memory { resident: field("VmRSS:")?, anonymous: field("RssAnon:")? })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_summary_compares_the_first_and_last_tenths() {
        let mut p = PerfHistory::default();
        for i in 0..100 {
            let mb = 1024 * 1024;
            let memory = Memory { resident: mb * (10 + i / 50), anonymous: mb * (4 + i / 50) };
            p.push_frame(0.5, if i < 50 { 0.010 } else { 0.020 }, Some(memory));
            p.push_render(5.0, &[("march".into(), 5.0)]);
        }
        let s = p.summary(100, 100, "test");
        assert_eq!(s["wall_frame_ms_median_first_tenth"].as_f64(), Some(10.0));
        assert_eq!(s["wall_frame_ms_median_last_tenth"].as_f64(), Some(20.0));
        assert_eq!(s["frame_step_ms"].as_f64(), Some(500.0));
        assert_eq!(s["resident_mb_after_first_tenth"].as_f64(), Some(10.0));
        assert_eq!(s["resident_mb_at_end"].as_f64(), Some(11.0));
        assert_eq!(s["anonymous_mb_after_first_tenth"].as_f64(), Some(4.0));
        assert_eq!(s["anonymous_mb_at_end"].as_f64(), Some(5.0));
        assert_eq!(s["anonymous_mb_per_frame"].as_array().map(|a| a.len()), Some(100));
        assert_eq!(p.frame_s.len(), 100);
        assert!((p.fps() - 100.0 / 1.5).abs() < 1e-9);
    }

    #[test]
    fn memory_is_read_from_the_status_text() {
        let text = "Name:\tvolsky\nVmRSS:\t  345600 kB\nRssAnon:\t  102400 kB\nRssFile:\t  243200 kB\n";
        let m = parse_status(text).unwrap();
        assert_eq!((m.resident, m.anonymous), (345600 * 1024, 102400 * 1024));
        assert!(parse_status("Name:\tvolsky\n").is_none());
    }
}

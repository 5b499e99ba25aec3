//! The crate's module layers, read from its `crate::` paths.
//!
//! A module may use modules in its own layer or below; two modules may not
//! use each other. The layers are declared once, here, and there are no
//! exceptions: shared types live below the stages that share them
//! (`world`, `resources`, `constants`).

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Top-level modules of `crates/volsky/src`, lowest layer first.
const LAYERS: &[&[&str]] = &[
    &["error", "rng"],
    &["params", "constants"],
    &["world"],
    &["reference"],
    &["gpu", "shaders", "resources"],
    &["atmosphere", "scene"],
    &["far", "near", "baselines", "probe"],
    &["composite"],
    &["frame"],
    &["bench", "sweep"],
];

fn rust_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// (importer, imported) -> files, from every `crate::name` outside the
/// files' test modules (everything from the first `#[cfg(test)]` on).
fn imports(src: &Path) -> BTreeMap<(String, String), BTreeSet<String>> {
    let mut files = Vec::new();
    rust_files(src, &mut files);
    let mut edges: BTreeMap<(String, String), BTreeSet<String>> = BTreeMap::new();
    for file in files {
        let rel = file.strip_prefix(src).unwrap();
        let first = rel.components().next().unwrap().as_os_str().to_string_lossy().into_owned();
        let module = first.trim_end_matches(".rs").to_string();
        if module == "lib" {
            continue;
        }
        let text = std::fs::read_to_string(&file).unwrap();
        let code = text.split("#[cfg(test)]").next().unwrap();
        for (i, _) in code.match_indices("crate::") {
            let name: String = code[i + 7..]
                .chars()
                .take_while(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || *c == '_')
                .collect();
            if !name.is_empty() && name != module {
                edges.entry((module.clone(), name)).or_default().insert(rel.display().to_string());
            }
        }
    }
    edges
}

#[test]
fn modules_import_only_their_own_layer_and_below() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let edges = imports(&src);
    let layer = |m: &str| LAYERS.iter().position(|l| l.contains(&m));
    let mut violations = BTreeSet::new();
    for ((from, to), files) in &edges {
        let (Some(a), Some(b)) = (layer(from), layer(to)) else {
            panic!("module {from} or {to} (in {files:?}) is in no layer: add it to LAYERS");
        };
        if b > a || edges.contains_key(&(to.clone(), from.clone())) {
            violations.insert((from.as_str(), to.as_str()));
        }
    }
    let found: Vec<_> =
        violations.iter().map(|(a, b)| format!("{a} -> {b} in {:?}", edges[&(a.to_string(), b.to_string())])).collect();
    assert!(found.is_empty(), "imports that break the layers (upward or mutual):\n{}", found.join("\n"));
}

/// The scan sees imports at all: frame uses far, and far uses gpu.
#[test]
fn the_scan_finds_imports() {
    let edges = imports(&Path::new(env!("CARGO_MANIFEST_DIR")).join("src"));
    for (a, b) in [("frame", "far"), ("far", "gpu"), ("reference", "params")] {
        assert!(edges.contains_key(&(a.to_string(), b.to_string())), "{a} -> {b} not found");
    }
}

/// The frame reads as its stages: Renderer::render stays at most 60 lines
/// (prepare, encode, read back are functions of their own).
#[test]
fn the_frame_function_stays_short() {
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("src/frame.rs")).unwrap();
    let start = text.find("    pub fn render(").expect("Renderer::render is in frame.rs");
    let end = text[start..].find("\n    }\n").expect("render ends") + start;
    let lines = text[start..end].lines().count() + 1;
    assert!(lines <= 60, "Renderer::render is {lines} lines");
}

/// Every buffer, texture and bind group is created through `gpu::Context`,
/// whose counts the allocation test (tests/gpu.rs,
/// frames_after_warm_up_create_nothing) reads: no `X.create_buffer(`,
/// `create_buffer_init`, `create_texture` or `create_bind_group` on anything
/// but a `ctx` outside gpu/mod.rs, and no wgpu `DeviceExt`.
#[test]
fn resources_are_created_through_the_context() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut found = Vec::new();
    for file in files {
        let rel = file.strip_prefix(&src).unwrap().display().to_string();
        if rel == "gpu/mod.rs" {
            continue;
        }
        let text = std::fs::read_to_string(&file).unwrap();
        if text.contains("DeviceExt") {
            found.push(format!("{rel}: DeviceExt"));
        }
        for (i, _) in text.match_indices(".create_") {
            let call: String = text[i + 8..].chars().take_while(|c| c.is_ascii_lowercase() || *c == '_').collect();
            if !["buffer", "buffer_init", "texture", "bind_group"].contains(&call.as_str()) {
                continue;
            }
            let reversed: String =
                text[..i].chars().rev().take_while(|c| c.is_ascii_alphanumeric() || *c == '_').collect();
            let receiver: String = reversed.chars().rev().collect();
            if receiver != "ctx" {
                found.push(format!("{rel}: {receiver}.create_{call}"));
            }
        }
    }
    assert!(found.is_empty(), "created outside gpu::Context's counted methods:\n{}", found.join("\n"));
}

/// The CLI parses flags and prints: its main.rs stays at most 350 lines
/// (each command's flags and printing live in a module of their own, and
/// what they compute in the library).
#[test]
fn the_cli_main_stays_short() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../volsky-cli/src/main.rs");
    let lines = std::fs::read_to_string(&path).unwrap().lines().count();
    assert!(lines <= 350, "volsky-cli/src/main.rs is {lines} lines");
}

/// The library and the CLI know nothing about windows: only the viewer's
/// crate depends on winit and egui (the CLI's `view` calls it), and no
/// source file outside it names their types.
#[test]
fn only_the_viewer_depends_on_winit_and_egui() {
    let crates = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let window_crates = ["winit", "egui", "egui-wgpu", "egui-winit", "egui_wgpu", "egui_winit"];
    for name in ["volsky", "volsky-cli"] {
        let manifest = std::fs::read_to_string(crates.join(name).join("Cargo.toml")).unwrap();
        let table: toml::Table = toml::from_str(&manifest).unwrap();
        for section in ["dependencies", "dev-dependencies"] {
            let deps = table.get(section).and_then(|d| d.as_table()).cloned().unwrap_or_default();
            for dep in deps.keys() {
                assert!(!window_crates.contains(&dep.as_str()), "{name}'s {section} list {dep}");
            }
        }
        let mut files = Vec::new();
        rust_files(&crates.join(name).join("src"), &mut files);
        for f in files {
            let text = std::fs::read_to_string(&f).unwrap();
            for needle in ["winit::", "egui::", "egui_wgpu::", "egui_winit::"] {
                assert!(!text.contains(needle), "{} names {needle}", f.display());
            }
        }
    }
    let viewer = std::fs::read_to_string(crates.join("volsky-viewer/Cargo.toml")).unwrap();
    assert!(viewer.contains("winit") && viewer.contains("egui"), "the scan looks at the right files");
}

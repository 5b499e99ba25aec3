//! The crate's module layers, read from its `crate::` paths.
//!
//! A module may use modules in its own layer or below; two modules may not
//! use each other. The layers are declared once, here. The structure issue
//! asks for no exceptions; until its restructuring lands, KNOWN_DEBT lists
//! the imports that break the rule today. The test fails on any other
//! (a new upward or mutual import) and on a listed one that is gone (so the
//! list only shrinks, and ends empty).

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Top-level modules of `crates/volsky/src`, lowest layer first.
const LAYERS: &[&[&str]] = &[
    &["error", "rng"],
    &["params"],
    &["gpu", "shaders"],
    &["atmosphere", "scene", "reference"],
    &["far", "baselines", "probe"],
    &["composite"],
    &["frame"],
    &["bench", "sweep"],
];

/// Imports that break the layering today (importer, imported), each to be
/// removed by the restructuring: stages take FrameBindings and
/// VolumeTargets from frame, params/gpu.rs builds uniforms from stage
/// types, shaders.rs reads the stages' constants, and reference and
/// params use each other.
const KNOWN_DEBT: &[(&str, &str)] = &[
    ("baselines", "frame"),
    ("composite", "frame"),
    ("far", "composite"),
    ("far", "frame"),
    ("far", "params"),
    ("frame", "baselines"),
    ("frame", "composite"),
    ("frame", "far"),
    ("frame", "scene"),
    ("params", "far"),
    ("params", "reference"),
    ("params", "scene"),
    ("reference", "params"),
    ("scene", "frame"),
    ("scene", "params"),
    ("shaders", "atmosphere"),
    ("shaders", "composite"),
    ("shaders", "far"),
    ("shaders", "probe"),
    ("shaders", "reference"),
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
    let known: BTreeSet<(&str, &str)> = KNOWN_DEBT.iter().copied().collect();
    let new: Vec<_> = violations
        .difference(&known)
        .map(|(a, b)| format!("{a} -> {b} in {:?}", edges[&(a.to_string(), b.to_string())]))
        .collect();
    assert!(new.is_empty(), "imports that break the layers (upward or mutual):\n{}", new.join("\n"));
    let gone: Vec<_> = known.difference(&violations).collect();
    assert!(gone.is_empty(), "fixed, so remove from KNOWN_DEBT: {gone:?}");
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

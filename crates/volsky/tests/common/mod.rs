//! What the GPU test files share.

use volsky::Context;

/// The adapter `Context::new` picks (lavapipe in CI). Without one: a panic
/// when CI or VOLSKY_REQUIRE_GPU is set (scripts/test sets it), else a
/// loud skip (None) on a developer's machine.
pub fn gpu() -> Option<Context> {
    match Context::new() {
        Ok(ctx) => Some(ctx),
        Err(e) => {
            if std::env::var_os("CI").is_some() || std::env::var_os("VOLSKY_REQUIRE_GPU").is_some() {
                panic!("no GPU adapter, and CI/VOLSKY_REQUIRE_GPU forbids skipping: {e}");
            }
            eprintln!("SKIPPED: no GPU adapter ({e})");
            None
        }
    }
}

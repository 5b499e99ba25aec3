//! Twin of shaders/common/refinement.wgsl: sample refinement's tests, which
//! epipolar samples are ray-marched (the WGSL header gives the rules).

use crate::reference::math::luminance;
use glam::DVec3;

pub use crate::constants::REFINE_INVALID_LOG_LENGTH;

pub fn is_valid_log_length(log_length: f64) -> bool {
    log_length > 0.5 * REFINE_INVALID_LOG_LENGTH
}

pub fn is_depth_break(a: f64, b: f64, log_threshold: f64) -> bool {
    if is_valid_log_length(a) != is_valid_log_length(b) {
        return true;
    }
    is_valid_log_length(a) && (a - b).abs() > log_threshold
}

pub fn is_initial_sample(k: u32, n: u32, step: u32) -> bool {
    k.is_multiple_of(step) || k == n - 1
}

pub fn is_inscatter_break(a: DVec3, b: DVec3, log_threshold: f64) -> bool {
    let (la, lb) = (luminance(a).max(1e-12), luminance(b).max(1e-12));
    (la.ln() - lb.ln()).abs() > log_threshold
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn breaks_follow_the_threshold_and_validity() {
        let t = 1.1f64.ln();
        assert!(!is_depth_break(5.0, 5.05, t));
        assert!(is_depth_break(5.0, 5.2, t));
        assert!(is_depth_break(5.0, REFINE_INVALID_LOG_LENGTH, t));
        assert!(!is_depth_break(REFINE_INVALID_LOG_LENGTH, REFINE_INVALID_LOG_LENGTH, t));
        assert!(is_initial_sample(0, 10, 4) && is_initial_sample(8, 10, 4) && is_initial_sample(9, 10, 4));
        assert!(!is_initial_sample(5, 10, 4));
        assert!(!is_inscatter_break(DVec3::splat(1.0), DVec3::splat(1.05), t));
        assert!(is_inscatter_break(DVec3::splat(1.0), DVec3::splat(1.2), t));
        assert!(!is_inscatter_break(DVec3::ZERO, DVec3::ZERO, t));
    }
}

//! The tests' random numbers: a xorshift generator, so that randomized tests need no crate and
//! draw the same inputs on every run.

/// Uniform numbers in [0, 1) from `seed` (nonzero).
pub fn uniform(mut seed: u64) -> impl FnMut() -> f64 {
    move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64
    }
}

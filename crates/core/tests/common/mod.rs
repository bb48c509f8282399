//! What the property and fuzz tests share: one way to seed them.
//!
//! Every property test draws from a fixed seed ([`FIXED_SEED`]), so a run of the suite is
//! reproducible and CI cannot fail by chance. `SINEW_FRESH_SEEDS=1` draws fresh ones to hunt
//! for new failures, and `PROPTEST_RNG_SEED=N` (read by proptest itself) replays one. A failure
//! is written to `NAME.proptest-regressions` beside the test file; commit it, and the failing
//! case is replayed first on every later run, fixed seed or not.

use proptest::prelude::ProptestConfig;
use proptest::test_runner::{FileFailurePersistence, RngSeed};

/// The seed every property test draws from unless `SINEW_FRESH_SEEDS` or `PROPTEST_RNG_SEED` is set.
pub const FIXED_SEED: u64 = 0x05EE_D0FF_1E1D;

/// `cases` cases from the fixed seed, or from a fresh one when `SINEW_FRESH_SEEDS` is set
/// (`PROPTEST_RNG_SEED`, read by proptest itself, wins over both).
pub fn config(cases: u32) -> ProptestConfig {
    let mut config = ProptestConfig {
        cases,
        // Beside the test file: proptest's default looks for a `lib.rs` above it, finds none
        // and says so on every run.
        failure_persistence: Some(Box::new(FileFailurePersistence::WithSource(
            "proptest-regressions",
        ))),
        ..ProptestConfig::default()
    };
    let fresh = std::env::var_os("SINEW_FRESH_SEEDS").is_some();
    if !fresh && std::env::var_os("PROPTEST_RNG_SEED").is_none() {
        config.rng_seed = RngSeed::Fixed(FIXED_SEED);
    }
    config
}

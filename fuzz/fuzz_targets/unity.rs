//! Fuzz target `unity`: see `penumbra_fuzz_harness::unity` for what it does and what a finding is.
#![no_main]

libfuzzer_sys::fuzz_target!(
    init: penumbra_fuzz_harness::fuzz_init(),
    |data: &[u8]| penumbra_fuzz_harness::unity(data)
);

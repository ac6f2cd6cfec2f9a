#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| satcons_core::fuzzing::scenario(data));

#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| satcons_core::fuzzing::graph_and_run(data));

//! Integration tests for satcons-core (one binary, several modules).

mod fuzz_corpus;
mod integrator;
mod problems;
mod properties;

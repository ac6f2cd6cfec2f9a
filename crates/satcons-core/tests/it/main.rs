//! Integration tests for satcons-core (one binary, several modules).

mod problems;
mod integrator;
mod properties;

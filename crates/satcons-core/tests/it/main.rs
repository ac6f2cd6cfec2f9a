//! Integration tests for satcons-core (one binary, several modules).

mod integrator;
mod problems;
mod properties;

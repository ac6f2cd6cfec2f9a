//! Integration tests for satcons-core (one binary, several modules).

mod convergence;
mod directed_schedule;
mod fuzz_corpus;
mod integrator;
mod linear_tail;
mod no_panics;
mod problems;
mod properties;
mod rkc;
mod rosenbrock;

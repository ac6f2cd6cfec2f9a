//! `cargo run --example validate -- FILE`: checks a scenario file and prints
//! every problem in it.
fn main() {
    let Some(path) = std::env::args().nth(1) else {
        eprintln!("usage: validate SCENARIO.toml");
        std::process::exit(2);
    };
    match satcons_core::scenario::Scenario::load(std::path::Path::new(&path)) {
        Ok(s) => println!(
            "{}: ok ({} states, t in [{}, {}])",
            s.name,
            s.x0.len(),
            s.t_span.0,
            s.t_span.1
        ),
        Err(e) => {
            eprintln!("{path}: {e}");
            std::process::exit(1);
        }
    }
}

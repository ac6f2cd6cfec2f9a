//! The README's Rust example, verbatim between the markers (a Python test,
//! `python/tests/test_docs_blocks.py`, holds the README's block to it; the
//! function is left unformatted so that the lines stay the README's).

#[rustfmt::skip]
#[test]
fn the_readme_example_runs_and_says_what_the_readme_says() -> satcons_core::Result<()> {
    // --8<-- [start:readme]
    use satcons_core::{graph::Graph, model::SingleIntegrator, ode, saturation::Saturation, theory};
    let m = SingleIntegrator::fixed(Graph::ring(6, 1)?, Saturation::symmetric(1.0)?)?;
    let x0 = [3.0, -2.0, 0.5, 1.0, -1.5, 0.2];
    let p = theory::predict(&m.clone().into(), &x0)?; // Theorem 3.1: consensus on mean x0 = 0.2
    let sol = ode::solve(&m, (0.0, 60.0), &x0, &ode::Options::default())?;
    println!("{:?} {:?} after {} evaluations", p.decision_value, sol.last(), sol.stats.nfev);
    // --8<-- [end:readme]
    assert_eq!(p.consensus, Some(true));
    let c = p.decision_value.expect("Theorem 3.1 gives the decision value");
    assert!((c - 0.2).abs() < 1e-15, "{c}");
    assert!(sol.last().iter().all(|x| (x - 0.2).abs() < 1e-4), "{:?}", sol.last());
    Ok(())
}

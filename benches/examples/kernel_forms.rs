//! Times the right-hand side's product form against the difference form.
use satcons_core::graph::Graph;
use satcons_core::kernel::Kernel;
use satcons_core::saturation::Saturation;
use std::time::Instant;
fn main() {
    let g = Graph::grid(&[100, 100]).unwrap();
    let k = Kernel::new(&g);
    let x: Vec<f64> = (0..g.n()).map(|i| (i as f64 * 0.37).sin()).collect();
    let mut out = vec![0.0; g.n()];
    for _ in 0..3 {
        let s = Instant::now();
        for _ in 0..1000 {
            k.apply_saturated(&Saturation::Identity, &x, &mut out);
        }
        let a = s.elapsed().as_secs_f64();
        let s = Instant::now();
        for _ in 0..1000 {
            k.apply_differences(&x, &mut out);
        }
        let b = s.elapsed().as_secs_f64();
        println!("product {:.1} us, differences {:.1} us", a * 1e3, b * 1e3);
    }
}

//! Reference problems with known answers, shared by the tests.

use satcons_core::graph::Graph;
use satcons_core::ode::OdeSystem;
use satcons_core::rng::Draw;

/// The restricted three-body Arenstorf orbit (Hairer, Nørsett & Wanner,
/// vol. I, §II.0): periodic with the period below.
pub struct Arenstorf;

#[allow(clippy::excessive_precision)]
pub const ARENSTORF_PERIOD: f64 = 17.065_216_560_157_962_558_891_720_624_9;
#[allow(clippy::excessive_precision)] // the value as Hairer prints it
pub const ARENSTORF_X0: [f64; 4] = [0.994, 0.0, 0.0, -2.001_585_106_379_082_522_405_378_622_23];

impl OdeSystem for Arenstorf {
    fn dim(&self) -> usize {
        4
    }
    fn rhs(&self, _t: f64, y: &[f64], f: &mut [f64]) {
        let mu = 0.012_277_471;
        let mup = 1.0 - mu;
        let r1 = ((y[0] + mu).powi(2) + y[1] * y[1]).powf(1.5);
        let r2 = ((y[0] - mup).powi(2) + y[1] * y[1]).powf(1.5);
        f[0] = y[2];
        f[1] = y[3];
        f[2] = y[0] + 2.0 * y[3] - mup * (y[0] + mu) / r1 - mu * (y[0] - mup) / r2;
        f[3] = y[1] - 2.0 * y[2] - mup * y[1] / r1 - mu * y[1] / r2;
    }
}

/// A smooth problem with a closed form: `x' = cos(t) x` (so `x = exp(sin t)`)
/// and a harmonic oscillator.
pub struct Smooth;

impl OdeSystem for Smooth {
    fn dim(&self) -> usize {
        3
    }
    fn rhs(&self, t: f64, x: &[f64], dx: &mut [f64]) {
        dx[0] = t.cos() * x[0];
        dx[1] = x[2];
        dx[2] = -x[1];
    }
}

impl Smooth {
    pub const X0: [f64; 3] = [1.0, 0.0, 1.0];
    pub fn exact(t: f64) -> [f64; 3] {
        [t.sin().exp(), t.sin(), t.cos()]
    }
}

/// Largest absolute difference.
pub fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Uniform draws on `[lo, hi)` shifted so their mean is `mean`.
pub fn states_with_mean(n: usize, lo: f64, hi: f64, mean: f64, seed: u64) -> Vec<f64> {
    let mut d = Draw::new(seed);
    let mut x: Vec<f64> = (0..n).map(|_| d.uniform_in(lo, hi)).collect();
    let m = x.iter().sum::<f64>() / n as f64;
    for v in &mut x {
        *v += mean - m;
    }
    x
}

/// A connected G(n, p) graph: the first seed from `seed` on that is connected.
pub fn connected_er(n: usize, p: f64, seed: u64) -> Graph {
    (seed..)
        .map(|s| Graph::erdos_renyi(n, p, s).unwrap())
        .find(|g| g.is_connected())
        .unwrap()
}

/// Classical RK4 with a fixed step that lands on every multiple of `h`:
/// an independent reference for problems with breakpoints on that grid.
pub fn rk4<S: OdeSystem>(sys: &S, t0: f64, t1: f64, x0: &[f64], steps: usize) -> Vec<f64> {
    let n = x0.len();
    let h = (t1 - t0) / steps as f64;
    let mut x = x0.to_vec();
    let (mut k1, mut k2, mut k3, mut k4, mut tmp) = (
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
        vec![0.0; n],
    );
    for s in 0..steps {
        let t = t0 + s as f64 * h;
        // Right-continuous schedules: evaluate the step's end just before it.
        let t_end = (t + h).next_down();
        sys.rhs(t, &x, &mut k1);
        for i in 0..n {
            tmp[i] = x[i] + 0.5 * h * k1[i];
        }
        sys.rhs(t + 0.5 * h, &tmp, &mut k2);
        for i in 0..n {
            tmp[i] = x[i] + 0.5 * h * k2[i];
        }
        sys.rhs(t + 0.5 * h, &tmp, &mut k3);
        for i in 0..n {
            tmp[i] = x[i] + h * k3[i];
        }
        sys.rhs(t_end, &tmp, &mut k4);
        for i in 0..n {
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    x
}

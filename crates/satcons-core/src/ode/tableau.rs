//! Dormand–Prince 5(4) coefficients (Dormand & Prince 1980) and Shampine's
//! (1986) dense output, as in Hairer's `dopri5.f` (Hairer, Nørsett & Wanner,
//! *Solving ODEs I*, §II.5 and §II.6).

pub const C2: f64 = 0.2;
pub const C3: f64 = 0.3;
pub const C4: f64 = 0.8;
pub const C5: f64 = 8.0 / 9.0;

pub const A21: f64 = 0.2;
pub const A31: f64 = 3.0 / 40.0;
pub const A32: f64 = 9.0 / 40.0;
pub const A41: f64 = 44.0 / 45.0;
pub const A42: f64 = -56.0 / 15.0;
pub const A43: f64 = 32.0 / 9.0;
pub const A51: f64 = 19372.0 / 6561.0;
pub const A52: f64 = -25360.0 / 2187.0;
pub const A53: f64 = 64448.0 / 6561.0;
pub const A54: f64 = -212.0 / 729.0;
pub const A61: f64 = 9017.0 / 3168.0;
pub const A62: f64 = -355.0 / 33.0;
pub const A63: f64 = 46732.0 / 5247.0;
pub const A64: f64 = 49.0 / 176.0;
pub const A65: f64 = -5103.0 / 18656.0;
/// The 5th-order weights (also row 7 of `A`: the method is FSAL).
pub const A71: f64 = 35.0 / 384.0;
pub const A73: f64 = 500.0 / 1113.0;
pub const A74: f64 = 125.0 / 192.0;
pub const A75: f64 = -2187.0 / 6784.0;
pub const A76: f64 = 11.0 / 84.0;

/// Error weights: 5th-order minus 4th-order solution.
pub const E1: f64 = 71.0 / 57600.0;
pub const E3: f64 = -71.0 / 16695.0;
pub const E4: f64 = 71.0 / 1920.0;
pub const E5: f64 = -17253.0 / 339200.0;
pub const E6: f64 = 22.0 / 525.0;
pub const E7: f64 = -1.0 / 40.0;

/// Dense output (4th-order continuous extension).
pub const D1: f64 = -12715105075.0 / 11282082432.0;
pub const D3: f64 = 87487479700.0 / 32700410799.0;
pub const D4: f64 = -10690763975.0 / 1880347072.0;
pub const D5: f64 = 701980252875.0 / 199316789632.0;
pub const D6: f64 = -1453857185.0 / 822651844.0;
pub const D7: f64 = 69997945.0 / 29380423.0;

/// Evaluates the dense-output polynomial with coefficients `r` at `theta`.
#[inline(always)]
pub fn contd5(r: [f64; 5], theta: f64) -> f64 {
    let theta1 = 1.0 - theta;
    r[0] + theta * (r[1] + theta1 * (r[2] + theta * (r[3] + theta1 * r[4])))
}

/// The derivative in `theta` of [`contd5`] (divide by the step for the
/// slope in time).
#[inline]
pub fn contd5_slope(r: [f64; 5], theta: f64) -> f64 {
    let theta1 = 1.0 - theta;
    let q = r[2] + theta * (r[3] + theta1 * r[4]);
    let dq = r[3] + (theta1 - theta) * r[4];
    let s = r[1] + theta1 * q;
    let ds = theta1 * dq - q;
    s + theta * ds
}

/// The stages' nodes `c_1 .. c_7` and the 5th-order weights `b_1 .. b_7`.
const NODES: [f64; 7] = [0.0, C2, C3, C4, C5, 1.0, 1.0];
const WEIGHTS: [f64; 7] = [A71, 0.0, A73, A74, A75, A76, 0.0];

/// The error of the 5th-order solution over a unit step of `y' = g(t)`
/// with the ramp `g(t) = (t - theta)_+`, a right-hand side whose slope
/// jumps by 1 at `theta`: `sum_s b_s (c_s - theta)_+ - (1 - theta)^2 / 2`.
/// A step of `h` across a kink where the slope of `f` along the solution
/// jumps by `delta` errs by about `delta h^2` times this: up to 0.023, while
/// the embedded estimate's response to the same ramp is 10 to 85 times
/// smaller (it is the one combination of the stages that vanishes on
/// quartics, and a ramp is not seen by it).
pub fn ramp_error(theta: f64) -> f64 {
    let quadrature: f64 = NODES
        .iter()
        .zip(WEIGHTS)
        .map(|(&c, b)| b * (c - theta).max(0.0))
        .sum();
    quadrature - 0.5 * (1.0 - theta) * (1.0 - theta)
}

/// The embedded error estimate's response to the same ramp as
/// [`ramp_error`]: `sum_s e_s (c_s - theta)_+` over the seven stages with
/// the error weights `e_s` (`E1 .. E7`). A step across a kink adds about
/// `delta h^2` times this to the estimate.
pub fn embedded_ramp_response(theta: f64) -> f64 {
    const ERRORS: [f64; 7] = [E1, 0.0, E3, E4, E5, E6, E7];
    NODES
        .iter()
        .zip(ERRORS)
        .map(|(&c, e)| e * (c - theta).max(0.0))
        .sum()
}

/// The largest `|ramp_error|` within 0.05 of `theta` (in `[0, 1]`): each
/// stage meets the kink where its own state crosses it, near `theta` but
/// not at it, so the bound must not rely on a zero of [`ramp_error`].
pub fn ramp_error_bound(theta: f64) -> f64 {
    (0..=10)
        .map(|k| (theta - 0.05 + 0.01 * k as f64).clamp(0.0, 1.0))
        .map(|th| ramp_error(th).abs())
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_embedded_estimate_sees_a_ramp_far_more_weakly_than_it_errs() {
        // Both vanish for a kink at the step's end, and the estimate (the
        // combination of stages exact on quartics) is the weaker one
        // everywhere away from the error's zeros.
        assert_eq!(embedded_ramp_response(1.0), 0.0);
        assert!(ramp_error(1.0).abs() < 1e-15);
        for theta in [0.05, 0.15, 0.5, 0.75, 0.95] {
            let (e, est) = (ramp_error(theta).abs(), embedded_ramp_response(theta).abs());
            assert!(est < 0.5 * e, "theta {theta}: error {e}, estimate {est}");
        }
    }

    #[test]
    fn the_dense_slope_is_the_derivative_of_the_dense_output() {
        let r = [0.3, -1.2, 0.7, 2.5, -0.4];
        for theta in [0.0, 0.1, 0.45, 0.9, 1.0] {
            let d = 1e-6;
            let quotient = (contd5(r, theta + d) - contd5(r, theta - d)) / (2.0 * d);
            assert!(
                (contd5_slope(r, theta) - quotient).abs() < 1e-8,
                "theta {theta}"
            );
        }
    }
}

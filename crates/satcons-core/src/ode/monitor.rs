//! Monitors for what the exact flow preserves: linear first integrals, a
//! storage function that never rises, and order bounds (see `docs/theory.md`).
//!
//! The integrator feeds every accepted state to a [`Monitor`]; the report
//! says how far each property was from holding. Explicit Runge–Kutta methods
//! keep linear invariants exactly in exact arithmetic, so their drift is pure
//! round-off; the storage function may rise by at most the local error.

use super::system::{LinearInvariant, OdeSystem};
use crate::ode::linalg::sums::extremes;

/// Largest violations seen during a run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct InvariantReport {
    /// For each linear invariant: `(name, largest |c(t) - c(0)|, largest
    /// relative drift)`. The drift is relative to the largest scale
    /// `sum_i |w_i(t) x_i(t)|` seen so far: round-off enters at every step in
    /// proportion to the terms summed then, so a state that contracts towards
    /// zero (a consensus on a mean near 0) does not inflate it.
    pub linear: Vec<(String, f64, f64)>,
    /// Largest rise of the storage function above its running minimum.
    pub storage_increase: Option<f64>,
    /// Storage function at the start.
    pub storage_initial: Option<f64>,
    /// `W(t) - W(0) + int_0^t dissipation` at the end, when asked for.
    pub energy_residual: Option<f64>,
    /// Largest rise of `max x` plus largest fall of `min x` over the ordered
    /// components.
    pub order_violation: Option<f64>,
}

impl InvariantReport {
    /// `(name, amount)` pairs for reports: relative drift for linear
    /// invariants, absolute rise for the storage function and order bounds.
    pub fn summary(&self) -> Vec<(String, f64)> {
        let mut out: Vec<(String, f64)> = self
            .linear
            .iter()
            .map(|(n, _, rel)| (n.clone(), *rel))
            .collect();
        if let Some(s) = self.storage_increase {
            out.push(("storage increase".into(), s));
        }
        if let Some(e) = self.energy_residual {
            out.push(("energy residual".into(), e));
        }
        if let Some(o) = self.order_violation {
            out.push(("order bounds".into(), o));
        }
        out
    }
}

/// Which invariant a violation concerns (named without allocating per step).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Which {
    /// The linear invariant with this index.
    Linear(usize),
    /// Another monitored property.
    Named(&'static str),
}

/// Watches one run.
#[derive(Clone)]
pub struct Monitor {
    /// Each invariant with its initial value and the largest scale so far.
    linear: Vec<(LinearInvariant, f64, f64)>,
    order: Option<std::ops::Range<usize>>,
    order_max0: f64,
    order_min0: f64,
    storage_min: Option<f64>,
    dissipated: f64,
    last_dissipation: Option<f64>,
    /// Report under construction.
    pub report: InvariantReport,
}

impl Monitor {
    /// Starts watching at `(t0, x0)`.
    pub fn new<S: OdeSystem + ?Sized>(sys: &S, t0: f64, x0: &[f64], energy: bool) -> Self {
        let linear: Vec<_> = sys
            .linear_invariants()
            .into_iter()
            .map(|inv| {
                let (c0, scale0) = inv.eval(t0, x0);
                (inv, c0, scale0)
            })
            .collect();
        let order = sys.order_range();
        let (order_max0, order_min0) = order
            .clone()
            .and_then(|r| x0.get(r))
            .map_or((0.0, 0.0), extremes);
        let w0 = sys.storage(t0, x0);
        let report = InvariantReport {
            linear: linear
                .iter()
                .map(|(inv, _, _)| (inv.name.clone(), 0.0, 0.0))
                .collect(),
            storage_increase: w0.map(|_| 0.0),
            storage_initial: w0,
            energy_residual: if energy && w0.is_some() {
                Some(0.0)
            } else {
                None
            },
            order_violation: order.as_ref().map(|_| 0.0),
        };
        Monitor {
            linear,
            order,
            order_max0,
            order_min0,
            storage_min: w0,
            dissipated: 0.0,
            last_dissipation: if energy {
                sys.dissipation(t0, x0)
            } else {
                None
            },
            report,
        }
    }

    /// Records an accepted state. `mid` is the dense-output midpoint of the
    /// step, given only when the energy balance is tracked. Returns the name
    /// worst violation relative to its scale (see [`Monitor::name`]).
    pub fn observe<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &S,
        t: f64,
        x: &[f64],
        h: f64,
        mid: Option<&[f64]>,
    ) -> Option<(Which, f64)> {
        // The worst violation relative to its scale, named only at the end.
        let mut worst: Option<(&'static str, f64)> = None;
        let mut note = |name: &'static str, amount: f64| {
            if worst.is_none_or(|w| amount > w.1) {
                worst = Some((name, amount));
            }
        };
        let mut worst_linear: Option<(usize, f64)> = None;
        for (k, (inv, c0, scale_max)) in self.linear.iter_mut().enumerate() {
            let (c, scale) = inv.eval(t, x);
            *scale_max = scale_max.max(scale);
            let drift = (c - *c0).abs();
            let rel = drift / scale_max.max(f64::MIN_POSITIVE);
            // One report entry per invariant, made together in `new`.
            if let Some(entry) = self.report.linear.get_mut(k) {
                entry.1 = entry.1.max(drift);
                entry.2 = entry.2.max(rel);
            }
            if worst_linear.is_none_or(|w| rel > w.1) {
                worst_linear = Some((k, rel));
            }
        }
        if let (Some(w), Some(wmin)) = (sys.storage(t, x), self.storage_min) {
            let rise = (w - wmin).max(0.0);
            let inc = self.report.storage_increase.get_or_insert(0.0);
            *inc = inc.max(rise);
            self.storage_min = Some(wmin.min(w));
            let w0 = self.report.storage_initial.unwrap_or(1.0).abs().max(1e-300);
            note("storage", rise / w0);
            if let (Some(mid), Some(d0)) = (mid, self.last_dissipation) {
                let tm = t - 0.5 * h;
                let dm = sys.dissipation(tm, mid).unwrap_or(0.0);
                // A step that ends on a breakpoint integrates the law of
                // the segment it crossed; the next starts with the new one.
                let on_break = sys.next_breakpoint(t.next_down()) == Some(t);
                let t_left = if on_break { t.next_down() } else { t };
                let d1 = sys.dissipation(t_left, x).unwrap_or(0.0);
                self.dissipated += h / 6.0 * (d0 + 4.0 * dm + d1);
                self.last_dissipation = if on_break {
                    sys.dissipation(t, x)
                } else {
                    Some(d1)
                };
                let w_init = self.report.storage_initial.unwrap_or(0.0);
                self.report.energy_residual = Some(w - w_init + self.dissipated);
            }
        }
        // The system's order range lies within its dimension, the length of
        // every state the integrator passes.
        if let Some(xr) = self.order.clone().and_then(|r| x.get(r)) {
            let (mx, mn) = extremes(xr);
            let v = (mx - self.order_max0).max(0.0) + (self.order_min0 - mn).max(0.0);
            let o = self.report.order_violation.get_or_insert(0.0);
            *o = o.max(v);
        }
        match (worst_linear, worst) {
            (Some((k, rel)), w) if w.is_none_or(|w| rel >= w.1) => Some((Which::Linear(k), rel)),
            (_, Some((name, amount))) => Some((Which::Named(name), amount)),
            _ => None,
        }
    }

    /// The name of an invariant [`Monitor::observe`] pointed at.
    pub fn name(&self, which: Which) -> String {
        match which {
            Which::Linear(k) => self
                .linear
                .get(k)
                .map_or_else(|| format!("linear invariant {k}"), |l| l.0.name.clone()),
            Which::Named(name) => name.to_string(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::graph::Graph;
    use crate::model::SingleIntegrator;
    use crate::saturation::Saturation;

    #[test]
    fn a_name_past_the_monitored_invariants_is_a_name_not_a_panic() {
        let g = Graph::path(3).expect("valid");
        let m = SingleIntegrator::fixed(g, Saturation::symmetric(1.0).expect("valid"))
            .expect("valid model");
        let mon = Monitor::new(&m, 0.0, &[1.0, 0.0, -1.0], false);
        assert_eq!(mon.name(Which::Linear(99)), "linear invariant 99");
        assert_eq!(mon.name(Which::Named("storage")), "storage");
        assert!(!mon.name(Which::Linear(0)).is_empty());
    }
}

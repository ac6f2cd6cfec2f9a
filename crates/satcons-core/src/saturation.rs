//! Output nonlinearities `y_i = sigma_i(x_i)`.
//!
//! The paper's eq. (4) prints `sign(x) max{|x|, s}`; that is a typo for
//! `min` (its proofs use "`x_i >= s` implies `y_i = s`"). Here the symmetric
//! saturation is `clamp(x, -s_i, s_i)`. Remark 2.3 extends the results to any
//! bounded nonlinearity strictly increasing within its bounds, hence the
//! asymmetric and smooth variants.
//!
//! ```
//! use satcons_core::saturation::Saturation;
//! let sat = Saturation::symmetric(1.0).unwrap();
//! assert_eq!(sat.value(0, 3.0), 1.0);
//! assert_eq!(sat.value(0, -0.5), -0.5);
//! // Phi(x) = s|x| - s^2/2 outside the linear region.
//! assert_eq!(sat.antiderivative(0, 3.0), 2.5);
//! ```

use serde::{Deserialize, Serialize};

use crate::error::{check_len, Error, Result};
use crate::limits;
use crate::simd::wide;
use crate::sums::zip_sum;

/// Levels that are either one value for all agents or one per agent.
///
/// Deserialised as they come; the [`Saturation`] holding them checks them
/// (a bare `Levels` has no constraint of its own: its sign depends on use).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Levels {
    /// One level for every agent (homogeneous).
    Uniform(f64),
    /// One level per agent.
    PerAgent(Vec<f64>),
}

impl Levels {
    /// The level of agent `i`; NaN for an index past per-agent levels.
    ///
    /// Every caller in the crate passes an agent of a model, whose saturation
    /// was checked to fit it ([`Saturation::check_agents`]), and indices from
    /// users go through [`Saturation::check_agent`] first. For anyone else
    /// the NaN replaces a panic (a NaN bound clamps nothing), at the cost of
    /// the bounds check that indexing makes anyway.
    #[inline(always)]
    pub fn get(&self, i: usize) -> f64 {
        match self {
            Levels::Uniform(s) => *s,
            Levels::PerAgent(v) => v.get(i).copied().unwrap_or(f64::NAN),
        }
    }

    /// Per-agent lists count against the memory budget: each model and
    /// each run copies them.
    fn check_size(&self) -> Result<()> {
        match self {
            Levels::Uniform(_) => Ok(()),
            Levels::PerAgent(v) => {
                limits::check("saturation levels", limits::bytes::<f64>(v.len()))
            }
        }
    }

    fn len(&self) -> Option<usize> {
        match self {
            Levels::Uniform(_) => None,
            Levels::PerAgent(v) => Some(v.len()),
        }
    }

    fn values(&self) -> &[f64] {
        match self {
            Levels::Uniform(s) => std::slice::from_ref(s),
            Levels::PerAgent(v) => v,
        }
    }

    fn validate(&self) -> Result<()> {
        self.check_size()?;
        for (index, &value) in self.values().iter().enumerate() {
            if !(value.is_finite() && value > 0.0) {
                return Err(Error::BadLevel { index, value });
            }
        }
        if let Levels::PerAgent(v) = self {
            if v.is_empty() {
                return Err(Error::Ode(crate::ode::Error::BadParameter {
                    name: "levels",
                    value: "[]".into(),
                    why: "give one level or one per agent".into(),
                }));
            }
        }
        Ok(())
    }
}

/// An output nonlinearity, one per agent or shared.
///
/// Deserialisation goes through [`Saturation::validate`] (via
/// [`SaturationData`]), so a file or a pickle cannot build one that the
/// constructors would refuse.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(
    tag = "kind",
    rename_all = "snake_case",
    deny_unknown_fields,
    try_from = "SaturationData"
)]
pub enum Saturation {
    /// `y = x`: the unsaturated baseline.
    Identity,
    /// `y = clamp(x, -s_i, s_i)`.
    Symmetric {
        /// The levels `s_i > 0`.
        levels: Levels,
    },
    /// `y = clamp(x, lo_i, hi_i)`, `lo_i < hi_i`.
    Asymmetric {
        /// Lower bounds.
        lo: Levels,
        /// Upper bounds.
        hi: Levels,
    },
    /// `y = s_i tanh(x / s_i)`: bounded, smooth, strictly increasing.
    Smooth {
        /// The levels `s_i > 0`.
        levels: Levels,
    },
}

/// The serialised form of a [`Saturation`], unchecked: deserialisation reads
/// this, then [`Saturation::validate`] decides.
#[derive(Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
#[doc(hidden)]
pub enum SaturationData {
    /// As [`Saturation::Identity`].
    Identity,
    /// As [`Saturation::Symmetric`].
    Symmetric {
        /// The levels.
        levels: Levels,
    },
    /// As [`Saturation::Asymmetric`].
    Asymmetric {
        /// Lower bounds.
        lo: Levels,
        /// Upper bounds.
        hi: Levels,
    },
    /// As [`Saturation::Smooth`].
    Smooth {
        /// The levels.
        levels: Levels,
    },
}

impl TryFrom<SaturationData> for Saturation {
    type Error = Error;
    fn try_from(d: SaturationData) -> Result<Self> {
        Saturation::checked(match d {
            SaturationData::Identity => Saturation::Identity,
            SaturationData::Symmetric { levels } => Saturation::Symmetric { levels },
            SaturationData::Asymmetric { lo, hi } => Saturation::Asymmetric { lo, hi },
            SaturationData::Smooth { levels } => Saturation::Smooth { levels },
        })
    }
}

/// `x` limited to `[lo, hi]`, as `f64::clamp` but without its panic when
/// `lo > hi` or a bound is NaN (a `Saturation` built from its public
/// variants skips validation): the same result whenever the bounds are
/// valid, and NaN in `x` stays NaN.
#[inline(always)]
fn clamp(x: f64, lo: f64, hi: f64) -> f64 {
    let x = if x < lo { lo } else { x };
    if x > hi {
        hi
    } else {
        x
    }
}

/// `Phi(x) = F(x) - F(0)` for the clamp to `[lo, hi]`, where
/// `F(x) = c x - c^2 / 2` with `c = clamp(x, lo, hi)` is an antiderivative of
/// the clamp on the whole line (`x^2 / 2` inside, linear outside).
#[inline(always)]
fn clamp_antiderivative(x: f64, lo: f64, hi: f64) -> f64 {
    let c = clamp(x, lo, hi);
    let z = clamp(0.0, lo, hi);
    c * x - 0.5 * c * c + 0.5 * z * z
}

/// Where a nonlinearity is the identity: `lo <= x <= hi`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearRegion {
    /// Lower end (may be `-inf`).
    pub lo: f64,
    /// Upper end (may be `inf`).
    pub hi: f64,
}

impl Saturation {
    /// Homogeneous symmetric saturation with level `s`.
    ///
    /// # Errors
    /// `s` not positive and finite.
    pub fn symmetric(s: f64) -> Result<Self> {
        Self::checked(Saturation::Symmetric {
            levels: Levels::Uniform(s),
        })
    }

    /// Heterogeneous symmetric saturation, one level per agent.
    ///
    /// # Errors
    /// A level not positive and finite, or an empty list.
    pub fn heterogeneous(levels: Vec<f64>) -> Result<Self> {
        Self::checked(Saturation::Symmetric {
            levels: Levels::PerAgent(levels),
        })
    }

    /// Asymmetric saturation `clamp(x, lo_i, hi_i)`.
    ///
    /// # Errors
    /// Non-finite bounds, `lo_i >= hi_i`, or lengths that differ.
    pub fn asymmetric(lo: Levels, hi: Levels) -> Result<Self> {
        Self::checked(Saturation::Asymmetric { lo, hi })
    }

    /// Smooth saturation `s_i tanh(x / s_i)`.
    ///
    /// # Errors
    /// As [`Saturation::heterogeneous`].
    pub fn smooth(levels: Levels) -> Result<Self> {
        Self::checked(Saturation::Smooth { levels })
    }

    fn checked(self) -> Result<Self> {
        self.validate()?;
        Ok(self)
    }

    /// Checks the parameters (used after deserialisation too).
    ///
    /// # Errors
    /// As the constructors.
    pub fn validate(&self) -> Result<()> {
        match self {
            Saturation::Identity => Ok(()),
            Saturation::Symmetric { levels } | Saturation::Smooth { levels } => levels.validate(),
            Saturation::Asymmetric { lo, hi } => {
                lo.check_size()?;
                hi.check_size()?;
                for (name, l) in [("lo", lo), ("hi", hi)] {
                    if l.len() == Some(0) {
                        return Err(Error::Ode(crate::ode::Error::BadParameter {
                            name,
                            value: "[]".into(),
                            why: "give one bound or one per agent".into(),
                        }));
                    }
                }
                if let (Some(a), Some(b)) = (lo.len(), hi.len()) {
                    check_len("hi", b, a)?;
                }
                let n = lo.len().or(hi.len()).unwrap_or(1);
                for index in 0..n {
                    let (l, h) = (lo.get(index), hi.get(index));
                    if !(l.is_finite() && h.is_finite() && l < h) {
                        return Err(Error::BadBounds {
                            index,
                            lo: l,
                            hi: h,
                        });
                    }
                }
                Ok(())
            }
        }
    }

    /// The number of agents this nonlinearity is built for, if it fixes one.
    pub fn agents(&self) -> Option<usize> {
        match self {
            Saturation::Identity => None,
            Saturation::Symmetric { levels } | Saturation::Smooth { levels } => levels.len(),
            Saturation::Asymmetric { lo, hi } => lo.len().or(hi.len()),
        }
    }

    /// Checks that this nonlinearity fits `n` agents.
    ///
    /// # Errors
    /// A per-agent parameter list of another length.
    pub fn check_agents(&self, n: usize) -> Result<()> {
        match self.agents() {
            Some(m) => check_len("saturation levels", m, n),
            None => Ok(()),
        }
    }

    /// Checks an agent index from a caller: below the number of per-agent
    /// parameters (any index fits a shared nonlinearity).
    ///
    /// # Errors
    /// [`crate::ode::Error::BadParameter`] naming `agent` and the valid range.
    pub fn check_agent(&self, i: usize) -> Result<()> {
        match self.agents() {
            Some(n) if i >= n => Err(Error::Ode(crate::ode::Error::BadParameter {
                name: "agent",
                value: i.to_string(),
                why: format!("this saturation has agents 0..{n} (an index below {n})"),
            })),
            _ => Ok(()),
        }
    }

    /// Whether every agent has the same nonlinearity.
    pub fn is_homogeneous(&self) -> bool {
        let same = |l: &Levels| l.values().windows(2).all(|w| w[0] == w[1]);
        match self {
            Saturation::Identity => true,
            Saturation::Symmetric { levels } | Saturation::Smooth { levels } => same(levels),
            Saturation::Asymmetric { lo, hi } => same(lo) && same(hi),
        }
    }

    /// `sigma_i(x)`. `i` must be an agent of the saturation (see
    /// [`Saturation::check_agent`]; models check theirs at construction).
    #[inline(always)]
    pub fn value(&self, i: usize, x: f64) -> f64 {
        match self {
            Saturation::Identity => x,
            Saturation::Symmetric { levels } => {
                let s = levels.get(i);
                clamp(x, -s, s)
            }
            Saturation::Asymmetric { lo, hi } => clamp(x, lo.get(i), hi.get(i)),
            Saturation::Smooth { levels } => {
                let s = levels.get(i);
                s * (x / s).tanh()
            }
        }
    }

    /// `sigma_i'(x)`, the slope. At a clamp's kink (`x` exactly at a level)
    /// the slope from inside, 1: the Jacobian there is one of the two
    /// one-sided ones, and from inside is the one a flow that stays in the
    /// linear region sees. `i` as for [`Saturation::value`].
    pub fn slope(&self, i: usize, x: f64) -> f64 {
        let inside = |lo: f64, hi: f64| if x >= lo && x <= hi { 1.0 } else { 0.0 };
        match self {
            Saturation::Identity => 1.0,
            Saturation::Symmetric { levels } => {
                let s = levels.get(i);
                inside(-s, s)
            }
            Saturation::Asymmetric { lo, hi } => inside(lo.get(i), hi.get(i)),
            Saturation::Smooth { levels } => {
                let c = (x / levels.get(i)).cosh();
                1.0 / (c * c)
            }
        }
    }

    /// `y_i = sigma_i(x_i)` for every agent: one tight loop, no allocation.
    /// `x` and `y` must have the same length (extra entries are ignored).
    pub fn apply(&self, x: &[f64], y: &mut [f64]) {
        self.apply_from(0, x, y);
    }

    /// `y_k = sigma_{first + k}(x_k)`: [`Saturation::apply`] on the agents
    /// from `first` on (for a vector split over threads).
    pub fn apply_from(&self, first: usize, x: &[f64], y: &mut [f64]) {
        wide(
            #[inline(always)]
            || match self {
                Saturation::Identity => {
                    // Over the common length, as the other arms zip.
                    let n = x.len().min(y.len());
                    y[..n].copy_from_slice(&x[..n]);
                }
                Saturation::Symmetric {
                    levels: Levels::Uniform(s),
                } => {
                    let s = *s;
                    for (yi, &xi) in y.iter_mut().zip(x) {
                        *yi = clamp(xi, -s, s);
                    }
                }
                Saturation::Symmetric {
                    levels: Levels::PerAgent(s),
                } => {
                    for ((yi, &xi), &si) in
                        y.iter_mut().zip(x).zip(s.get(first..).unwrap_or_default())
                    {
                        *yi = clamp(xi, -si, si);
                    }
                }
                _ => {
                    for (k, (yi, &xi)) in y.iter_mut().zip(x).enumerate() {
                        *yi = self.value(first + k, xi);
                    }
                }
            },
        )
    }

    /// `Phi_i(x) = int_0^x sigma_i(w) dw`, in closed form; `i` as for
    /// [`Saturation::value`].
    pub fn antiderivative(&self, i: usize, x: f64) -> f64 {
        match self {
            Saturation::Identity => 0.5 * x * x,
            Saturation::Symmetric { levels } => {
                let s = levels.get(i);
                clamp_antiderivative(x, -s, s)
            }
            Saturation::Asymmetric { lo, hi } => clamp_antiderivative(x, lo.get(i), hi.get(i)),
            Saturation::Smooth { levels } => {
                // int s tanh(w/s) dw = s^2 ln cosh(x/s), written to avoid overflow.
                let s = levels.get(i);
                let u = (x / s).abs();
                s * s * (u + (-2.0 * u).exp().ln_1p() - std::f64::consts::LN_2)
            }
        }
    }

    /// `sum_i p_i Phi_i(x_i)` (`p_i = 1` when `p` is `None`): the storage
    /// function's sum, with a tight loop in four partial sums
    /// (`sums`) for the homogeneous clamp.
    pub fn weighted_antiderivative_sum(&self, p: Option<&[f64]>, x: &[f64]) -> f64 {
        match self {
            Saturation::Symmetric {
                levels: Levels::Uniform(s),
            } => {
                let s = *s;
                let phi = |x: f64| clamp_antiderivative(x, -s, s);
                match p {
                    Some(p) => zip_sum(p, x, |p, x| p * phi(x)),
                    None => zip_sum(x, x, |x, _| phi(x)),
                }
            }
            _ => {
                let phi = x
                    .iter()
                    .enumerate()
                    .map(|(i, &xi)| self.antiderivative(i, xi));
                match p {
                    Some(p) => phi.zip(p).map(|(f, &w)| w * f).sum(),
                    None => phi.sum(),
                }
            }
        }
    }

    /// The points where `sigma_i` is not differentiable.
    ///
    /// # Errors
    /// `i` not an agent of the saturation ([`Saturation::check_agent`]).
    pub fn kinks(&self, i: usize) -> Result<Vec<f64>> {
        self.check_agent(i)?;
        Ok(match self {
            Saturation::Identity | Saturation::Smooth { .. } => vec![],
            Saturation::Symmetric { levels } => vec![-levels.get(i), levels.get(i)],
            Saturation::Asymmetric { lo, hi } => vec![lo.get(i), hi.get(i)],
        })
    }

    /// Where `sigma_i` is the identity; `None` for the smooth saturation,
    /// which is the identity nowhere (its slope is 1 at 0 alone).
    ///
    /// # Errors
    /// As [`Saturation::kinks`].
    pub fn linear_region(&self, i: usize) -> Result<Option<LinearRegion>> {
        self.check_agent(i)?;
        Ok(Some(match self {
            Saturation::Identity => LinearRegion {
                lo: f64::NEG_INFINITY,
                hi: f64::INFINITY,
            },
            Saturation::Symmetric { levels } => LinearRegion {
                lo: -levels.get(i),
                hi: levels.get(i),
            },
            Saturation::Asymmetric { lo, hi } => LinearRegion {
                lo: lo.get(i),
                hi: hi.get(i),
            },
            Saturation::Smooth { .. } => return Ok(None),
        }))
    }

    /// The output bounds of agent `i`: `sigma_i` maps into `[lo, hi]`.
    ///
    /// # Errors
    /// As [`Saturation::kinks`].
    pub fn bounds(&self, i: usize) -> Result<(f64, f64)> {
        self.check_agent(i)?;
        Ok(self.bounds_of(i))
    }

    /// [`Saturation::bounds`] for an agent known to be in range (one of a
    /// model, whose saturation was checked to fit it).
    pub(crate) fn bounds_of(&self, i: usize) -> (f64, f64) {
        match self {
            Saturation::Identity => (f64::NEG_INFINITY, f64::INFINITY),
            Saturation::Symmetric { levels } | Saturation::Smooth { levels } => {
                (-levels.get(i), levels.get(i))
            }
            Saturation::Asymmetric { lo, hi } => (lo.get(i), hi.get(i)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn all() -> Vec<Saturation> {
        vec![
            Saturation::Identity,
            Saturation::symmetric(1.5).unwrap(),
            Saturation::heterogeneous(vec![1.0, 2.0, 0.5]).unwrap(),
            Saturation::asymmetric(
                Levels::PerAgent(vec![-1.0, 0.5, -3.0]),
                Levels::Uniform(2.0),
            )
            .unwrap(),
            Saturation::smooth(Levels::PerAgent(vec![1.0, 2.0, 0.3])).unwrap(),
        ]
    }

    #[test]
    fn phi_derivative_is_sigma() {
        for sat in all() {
            for i in 0..3 {
                for k in -80..=80 {
                    let x = k as f64 * 0.1 + 0.013;
                    let h = 1e-5;
                    let fd =
                        (sat.antiderivative(i, x + h) - sat.antiderivative(i, x - h)) / (2.0 * h);
                    assert!((fd - sat.value(i, x)).abs() < 1e-7, "{sat:?} i={i} x={x}");
                }
                assert_eq!(sat.antiderivative(i, 0.0), 0.0);
            }
        }
    }

    #[test]
    fn antiderivative_sum_matches_the_pointwise_one() {
        let x = [-3.0, 0.7, 2.5];
        let p = [0.2, 0.3, 0.5];
        for sat in all() {
            let want: f64 = (0..3).map(|i| p[i] * sat.antiderivative(i, x[i])).sum();
            let got = sat.weighted_antiderivative_sum(Some(&p), &x);
            assert!((got - want).abs() < 1e-14, "{sat:?}");
        }
    }

    #[test]
    fn closed_forms() {
        let s = Saturation::symmetric(2.0).unwrap();
        assert_eq!(s.antiderivative(0, 1.0), 0.5);
        assert_eq!(s.antiderivative(0, -5.0), 2.0 * 5.0 - 2.0);
        let t = Saturation::smooth(Levels::Uniform(2.0)).unwrap();
        let want = 4.0 * (1.5f64 / 2.0).cosh().ln();
        assert!((t.antiderivative(0, 1.5) - want).abs() < 1e-14);
        // Large arguments do not overflow.
        assert!(t.antiderivative(0, 1e4).is_finite());
    }

    #[test]
    fn apply_matches_value() {
        let x = [-3.0, 0.7, 2.5];
        for sat in all() {
            let mut y = [0.0; 3];
            sat.apply(&x, &mut y);
            for i in 0..3 {
                assert_eq!(y[i], sat.value(i, x[i]));
            }
            // Unequal lengths: the common prefix, for every kind alike.
            let mut short = [0.0; 2];
            sat.apply(&x, &mut short);
            assert_eq!(short, [y[0], y[1]], "{sat:?}");
        }
    }

    #[test]
    fn rejects_bad_parameters() {
        assert!(matches!(
            Saturation::symmetric(0.0),
            Err(Error::BadLevel { .. })
        ));
        assert!(matches!(
            Saturation::symmetric(f64::NAN),
            Err(Error::BadLevel { .. })
        ));
        assert!(matches!(
            Saturation::heterogeneous(vec![1.0, -2.0]),
            Err(Error::BadLevel { index: 1, .. })
        ));
        assert!(matches!(
            Saturation::asymmetric(Levels::Uniform(1.0), Levels::Uniform(1.0)),
            Err(Error::BadBounds { .. })
        ));
        assert!(matches!(
            Saturation::asymmetric(
                Levels::PerAgent(vec![0.0; 2]),
                Levels::PerAgent(vec![1.0; 3])
            ),
            Err(Error::Ode(crate::ode::Error::LengthMismatch { .. }))
        ));
    }
    #[test]
    fn agent_indices_are_checked() {
        let sat = Saturation::heterogeneous(vec![1.0, 2.0, 3.0]).unwrap();
        assert_eq!(sat.bounds(2).unwrap(), (-3.0, 3.0));
        for bad in [3, 5, usize::MAX] {
            let e = sat.bounds(bad).unwrap_err();
            assert!(
                matches!(
                    e,
                    Error::Ode(crate::ode::Error::BadParameter { name: "agent", .. })
                ),
                "{e}"
            );
            assert!(e.to_string().contains("0..3"), "{e}");
            assert!(sat.kinks(bad).is_err() && sat.linear_region(bad).is_err());
        }
        let asym = Saturation::asymmetric(Levels::PerAgent(vec![-1.0, 0.0]), Levels::Uniform(2.0))
            .unwrap();
        assert!(asym.bounds(2).is_err() && asym.bounds(1).is_ok());
        // A shared nonlinearity fits any agent.
        assert_eq!(
            Saturation::symmetric(1.0)
                .unwrap()
                .bounds(usize::MAX)
                .unwrap(),
            (-1.0, 1.0)
        );
        assert!(Saturation::Identity.kinks(7).unwrap().is_empty());
        // apply_from past the end writes nothing instead of panicking.
        let mut y = [9.0; 2];
        sat.apply_from(5, &[0.5, 0.5], &mut y);
        assert_eq!(y, [9.0; 2]);
    }

    #[test]
    fn unvalidated_variants_do_not_panic() {
        // Built from the public variants, past the constructors' checks.
        let bad = Saturation::Asymmetric {
            lo: Levels::Uniform(2.0),
            hi: Levels::PerAgent(vec![1.0]),
        };
        assert!(bad.validate().is_err());
        assert!(bad.value(0, 0.5).is_finite());
        assert!(bad.antiderivative(0, 0.5).is_finite());
        let mut y = [0.0; 3];
        bad.apply(&[0.0, 1.0, 3.0], &mut y);
        assert_eq!(y[0], 1.0, "{y:?}");
        let empty = Saturation::Symmetric {
            levels: Levels::PerAgent(vec![]),
        };
        assert_eq!(empty.value(4, 1.0), 1.0);
        assert!(empty.bounds(0).is_err());
        // NaN stays NaN, as with f64::clamp.
        assert!(Saturation::symmetric(1.0)
            .unwrap()
            .value(0, f64::NAN)
            .is_nan());
    }

    #[test]
    fn deserialisation_validates() {
        let de = |s: &str| toml::from_str::<Saturation>(s);
        let ok = de("kind = \"asymmetric\"\nlo = -1.0\nhi = [1.0, 2.0]").unwrap();
        assert_eq!(ok.agents(), Some(2));
        for (bad, says) in [
            ("kind = \"asymmetric\"\nlo = 2.0\nhi = 1.0", "needs lo < hi"),
            (
                "kind = \"asymmetric\"\nlo = [0.0, 0.0]\nhi = [1.0, 1.0, 1.0]",
                "hi has length 3, expected 2",
            ),
            ("kind = \"asymmetric\"\nlo = []\nhi = []", "lo = []"),
            ("kind = \"symmetric\"\nlevels = -1.0", "s[0] = -1"),
            ("kind = \"symmetric\"\nlevels = []", "levels = []"),
            ("kind = \"smooth\"\nlevels = [1.0, 0.0]", "s[1] = 0"),
        ] {
            let e = de(bad).expect_err(bad).to_string();
            assert!(e.contains(says), "{bad}: {e}");
        }
        // The same error as the constructor, word for word.
        let cases = [
            (
                "kind = \"asymmetric\"\nlo = 2.0\nhi = 1.0",
                Saturation::asymmetric(Levels::Uniform(2.0), Levels::Uniform(1.0)),
            ),
            (
                "kind = \"symmetric\"\nlevels = -1.0",
                Saturation::symmetric(-1.0),
            ),
            (
                "kind = \"symmetric\"\nlevels = nan",
                Saturation::symmetric(f64::NAN),
            ),
            (
                "kind = \"symmetric\"\nlevels = [1.0, nan]",
                Saturation::heterogeneous(vec![1.0, f64::NAN]),
            ),
            (
                "kind = \"smooth\"\nlevels = -0.5",
                Saturation::smooth(Levels::Uniform(-0.5)),
            ),
        ];
        for (text, built) in cases {
            let want = built.expect_err(text).to_string();
            let got = de(text).expect_err(text).to_string();
            assert!(got.contains(&want), "{text}: {got} vs {want}");
        }
        // The round trip keeps valid values as they are.
        for sat in all() {
            let text = toml::to_string(&sat).unwrap();
            assert_eq!(de(&text).unwrap(), sat, "{text}");
        }
    }
}

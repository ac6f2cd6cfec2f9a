//! Graph families by name and parameters: the one description of a
//! generated graph that scenario files (`[graph] kind = "generator"`), the
//! convergence study and `satcons rates` share, with one table of defaults.
//!
//! A generator is read as serde reads any table: the family under
//! `generator`, its size `n`, and the parameters that family takes (any
//! other is an unknown key). [`Generator::build`] checks the size against
//! the memory budget before anything is allocated.
//!
//! ```
//! use satcons_core::generator::Generator;
//! let g: Generator = toml::from_str("generator = \"grid\"\nn = 3").unwrap();
//! assert_eq!(g.build().unwrap().n(), 9);
//! let ring = Generator::Ring { n: 8, k: satcons_core::generator::RING_K };
//! assert_eq!(ring.build().unwrap().num_edges(), 8);
//! assert!(toml::from_str::<Generator>("generator = \"ring\"\nn = 8\np = 0.5").is_err());
//! ```

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::graph::Graph;

/// Neighbours per side of a `ring`.
pub const RING_K: usize = 1;
/// Degree of a `random_regular` graph.
pub const RANDOM_REGULAR_D: usize = 4;
/// Neighbours in all (`k / 2` per side) of a `watts_strogatz` graph.
pub const WATTS_STROGATZ_K: usize = 2;
/// Rewiring probability of a `watts_strogatz` graph.
pub const WATTS_STROGATZ_P: f64 = 0.2;

/// Edge probability of an `erdos_renyi` graph of `n` agents when none is
/// given: `min(1, 2 ln n / n)`, twice the threshold of connectivity, so
/// that most draws are connected.
pub fn erdos_renyi_p(n: usize) -> f64 {
    (2.0 * (n.max(2) as f64).ln() / n as f64).min(1.0)
}

/// A graph family and its parameters. `n` is the number of agents, except
/// for `grid`, whose `n` is the side of an `n x n` lattice.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "generator", rename_all = "snake_case", deny_unknown_fields)]
pub enum Generator {
    /// All pairs joined ([`Graph::complete`]).
    Complete {
        /// Agents.
        n: usize,
    },
    /// `0 - 1 - ... - (n-1)` ([`Graph::path`]).
    Path {
        /// Agents.
        n: usize,
    },
    /// Each agent joined to its `k` nearest neighbours on each side
    /// ([`Graph::ring`]).
    Ring {
        /// Agents.
        n: usize,
        /// Neighbours per side ([`RING_K`]).
        #[serde(default = "ring_k")]
        k: usize,
    },
    /// The `n x n` lattice ([`Graph::grid`]).
    Grid {
        /// The side: `n^2` agents.
        n: usize,
    },
    /// The hub `0` and `n - 1` leaves (networkx's `star_graph(n - 1)`).
    Star {
        /// Agents, the hub among them.
        n: usize,
    },
    /// `G(n, p)` ([`Graph::erdos_renyi`]).
    ErdosRenyi {
        /// Agents.
        n: usize,
        /// Edge probability ([`erdos_renyi_p`] when left out).
        p: Option<f64>,
        /// Seed of the draws.
        #[serde(default)]
        seed: u64,
    },
    /// A random simple `d`-regular graph ([`Graph::random_regular`]).
    RandomRegular {
        /// Agents.
        n: usize,
        /// Degree ([`RANDOM_REGULAR_D`]).
        #[serde(default = "random_regular_d")]
        d: usize,
        /// Seed of the draws.
        #[serde(default)]
        seed: u64,
    },
    /// The small world of networkx's `watts_strogatz_graph(n, k, p)`
    /// ([`Graph::watts_strogatz`]).
    WattsStrogatz {
        /// Agents.
        n: usize,
        /// Neighbours in all, `k / 2` on each side ([`WATTS_STROGATZ_K`]).
        #[serde(default = "watts_strogatz_k")]
        k: usize,
        /// Rewiring probability ([`WATTS_STROGATZ_P`]).
        #[serde(default = "watts_strogatz_p")]
        p: f64,
        /// Seed of the draws.
        #[serde(default)]
        seed: u64,
    },
}

fn ring_k() -> usize {
    RING_K
}
fn random_regular_d() -> usize {
    RANDOM_REGULAR_D
}
fn watts_strogatz_k() -> usize {
    WATTS_STROGATZ_K
}
fn watts_strogatz_p() -> f64 {
    WATTS_STROGATZ_P
}

/// One family of [`Generator`]: its name, the parameters it takes besides
/// `n`, and what it is, defaults included.
#[derive(Debug, Clone, PartialEq)]
pub struct Family {
    /// The name under `generator`.
    pub name: &'static str,
    /// The parameters it takes besides `n`.
    pub params: &'static [&'static str],
    /// What the family is and what its parameters default to.
    pub about: String,
}

/// Every family, in the order documentation lists them.
pub fn families() -> Vec<Family> {
    let f = |name, params, about: String| Family {
        name,
        params,
        about,
    };
    vec![
        f(
            "ring",
            &["k"],
            format!("n agents, each joined to its k nearest neighbours per side (k = {RING_K})"),
        ),
        f("path", &[], "n agents in a line".into()),
        f("grid", &[], "an n x n grid (n^2 agents)".into()),
        f("complete", &[], "n agents, all joined".into()),
        f(
            "star",
            &[],
            "n agents: one hub and n - 1 leaves (Graph.star(n - 1))".into(),
        ),
        f(
            "random_regular",
            &["d", "seed"],
            format!("n agents of degree d (d = {RANDOM_REGULAR_D}), seeded"),
        ),
        f(
            "erdos_renyi",
            &["p", "seed"],
            "G(n, p) (p = min(1, 2 ln(n) / n) unless given), seeded".into(),
        ),
        f(
            "watts_strogatz",
            &["k", "p", "seed"],
            format!(
                "n agents, each joined to k neighbours in all (k = {WATTS_STROGATZ_K}, as \
                 networkx's), rewired with probability p (p = {WATTS_STROGATZ_P}), seeded"
            ),
        ),
    ]
}

/// Parameters given by name, for [`Generator::from_parts`]; `None` is not
/// given (the family's default, or nothing for a family without it).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Params {
    /// Neighbours (`ring`, `watts_strogatz`).
    pub k: Option<usize>,
    /// Degree (`random_regular`).
    pub d: Option<usize>,
    /// Probability (`erdos_renyi`, `watts_strogatz`).
    pub p: Option<f64>,
    /// Seed (`erdos_renyi`, `random_regular`, `watts_strogatz`).
    pub seed: Option<u64>,
}

/// Bytes a graph of `n` agents and `entries` directed edges takes while it
/// is built: the edge list (24 bytes an edge) and the CSR arrays (16 an
/// entry, 16 an agent).
fn graph_bytes(n: usize, entries: usize) -> usize {
    entries
        .saturating_mul(40)
        .saturating_add(n.saturating_mul(16))
}

/// A size that does not fit an index.
fn too_many(name: &'static str, value: usize, why: &str) -> Error {
    Error::Ode(crate::ode::Error::BadParameter {
        name,
        value: value.to_string(),
        why: why.into(),
    })
}

impl Generator {
    /// A generator from the family's name, its size and the parameters
    /// given, read by the same rules as a scenario's table.
    ///
    /// # Errors
    /// [`crate::ode::Error::NotApplicable`] for an unknown family or a parameter the
    /// family does not take, naming it.
    pub fn from_parts(family: &str, n: usize, params: Params) -> Result<Self> {
        let int = |name: &str, v: usize| {
            i64::try_from(v).map(toml::Value::Integer).map_err(|_| {
                Error::Ode(crate::ode::Error::NotApplicable(format!(
                    "{name} = {v} is too large"
                )))
            })
        };
        let mut t = toml::Table::new();
        t.insert("generator".into(), toml::Value::String(family.into()));
        t.insert("n".into(), int("n", n)?);
        if let Some(k) = params.k {
            t.insert("k".into(), int("k", k)?);
        }
        if let Some(d) = params.d {
            t.insert("d".into(), int("d", d)?);
        }
        if let Some(p) = params.p {
            t.insert("p".into(), toml::Value::Float(p));
        }
        // Seeds use all 64 bits and TOML integers are signed: the key says
        // a seed is given, the value is set once the family is known.
        if params.seed.is_some() {
            t.insert("seed".into(), toml::Value::Integer(0));
        }
        let mut g = Generator::deserialize(toml::Value::Table(t)).map_err(|e| {
            Error::Ode(crate::ode::Error::NotApplicable(format!(
                "{family}: {}",
                e.message().trim()
            )))
        })?;
        if let (Some(s), Some(seed)) = (params.seed, g.seed_mut()) {
            *seed = s;
        }
        Ok(g)
    }

    /// The family's name.
    pub fn family(&self) -> &'static str {
        match self {
            Generator::Complete { .. } => "complete",
            Generator::Path { .. } => "path",
            Generator::Ring { .. } => "ring",
            Generator::Grid { .. } => "grid",
            Generator::Star { .. } => "star",
            Generator::ErdosRenyi { .. } => "erdos_renyi",
            Generator::RandomRegular { .. } => "random_regular",
            Generator::WattsStrogatz { .. } => "watts_strogatz",
        }
    }

    /// The seed of a family that draws at random.
    pub fn seed(&self) -> Option<u64> {
        match *self {
            Generator::ErdosRenyi { seed, .. }
            | Generator::RandomRegular { seed, .. }
            | Generator::WattsStrogatz { seed, .. } => Some(seed),
            _ => None,
        }
    }

    fn seed_mut(&mut self) -> Option<&mut u64> {
        match self {
            Generator::ErdosRenyi { seed, .. }
            | Generator::RandomRegular { seed, .. }
            | Generator::WattsStrogatz { seed, .. } => Some(seed),
            _ => None,
        }
    }

    /// The number of agents (`n`, or `n^2` for a grid).
    ///
    /// # Errors
    /// [`crate::ode::Error::BadParameter`] naming `n` when a grid's would overflow.
    pub fn agents(&self) -> Result<usize> {
        match *self {
            Generator::Grid { n } => n.checked_mul(n).ok_or_else(|| {
                too_many(
                    "n",
                    n,
                    "an n x n grid would have more agents than an index can hold",
                )
            }),
            Generator::Complete { n }
            | Generator::Path { n }
            | Generator::Ring { n, .. }
            | Generator::Star { n }
            | Generator::ErdosRenyi { n, .. }
            | Generator::RandomRegular { n, .. }
            | Generator::WattsStrogatz { n, .. } => Ok(n),
        }
    }

    /// The parameter whose size the graph's follows, and the directed
    /// entries it will hold (an upper bound, or the expected count for
    /// `erdos_renyi`).
    fn entries(&self, agents: usize) -> (&'static str, usize) {
        let pairs = agents.saturating_mul(agents.saturating_sub(1));
        match *self {
            Generator::Complete { .. } => ("n", pairs),
            Generator::ErdosRenyi { n, p, .. } => {
                let p = p.unwrap_or_else(|| erdos_renyi_p(n));
                let p = if p.is_finite() {
                    p.clamp(0.0, 1.0)
                } else {
                    0.0
                };
                ("p", (pairs as f64 * p).min(usize::MAX as f64) as usize)
            }
            Generator::Ring { n, k } => ("k", n.saturating_mul(k).saturating_mul(2)),
            Generator::WattsStrogatz { n, k, .. } => ("k", n.saturating_mul(k)),
            Generator::RandomRegular { n, d, .. } => ("d", n.saturating_mul(d)),
            // Two edges an agent at most, each stored both ways.
            Generator::Grid { .. } => ("n", agents.saturating_mul(4)),
            Generator::Path { .. } | Generator::Star { .. } => ("n", agents.saturating_mul(2)),
        }
    }

    /// Checks the graph's size against the memory budget, naming the
    /// parameter it follows from.
    ///
    /// # Errors
    /// [`crate::ode::Error::MemoryBudget`], or [`crate::ode::Error::BadParameter`] for a grid whose
    /// agents overflow.
    pub fn check_size(&self) -> Result<()> {
        let agents = self.agents()?;
        let (key, entries) = self.entries(agents);
        crate::limits::check(key, graph_bytes(agents, entries))
    }

    /// The graph, its size checked first.
    ///
    /// # Errors
    /// As [`Generator::check_size`], then the family's own (an empty
    /// graph, parameters outside their domain); [`Generator::blame`] names
    /// the parameter each is about.
    pub fn build(&self) -> Result<Graph> {
        self.check_size()?;
        match *self {
            Generator::Complete { n } => Graph::complete(n),
            Generator::Path { n } => Graph::path(n),
            Generator::Ring { n, k } => Graph::ring(n, k),
            Generator::Grid { n: 0 } | Generator::Star { n: 0 } => Err(Error::EmptyGraph),
            Generator::Grid { n } => Graph::grid(&[n, n]),
            Generator::Star { n } => Graph::star(n - 1),
            Generator::ErdosRenyi { n, p, seed } => {
                Graph::erdos_renyi(n, p.unwrap_or_else(|| erdos_renyi_p(n)), seed)
            }
            Generator::RandomRegular { n, d, seed } => Graph::random_regular(d, n, seed),
            Generator::WattsStrogatz { n, k, p, seed } => Graph::watts_strogatz(n, k, p, seed),
        }
    }

    /// The parameter an error of [`Generator::build`] is about: `n`, or
    /// the one the error names.
    pub fn blame(e: &Error) -> &'static str {
        let named = match e {
            Error::Ode(crate::ode::Error::BadParameter { name, .. }) => *name,
            Error::Ode(crate::ode::Error::MemoryBudget { what, .. }) => what.as_str(),
            _ => "n",
        };
        ["n", "p", "k", "d", "seed"]
            .into_iter()
            .find(|k| named == *k || named.ends_with(&format!(".{k}")))
            .unwrap_or("n")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str) -> std::result::Result<Generator, String> {
        toml::from_str(text).map_err(|e| e.message().to_string())
    }

    #[test]
    fn every_family_of_the_table_reads_and_builds_with_its_defaults() {
        for f in families() {
            let g = read(&format!("generator = \"{}\"\nn = 6", f.name)).unwrap();
            assert_eq!(g.family(), f.name);
            let graph = g.build().unwrap();
            let agents = if f.name == "grid" { 36 } else { 6 };
            assert_eq!(graph.n(), agents, "{}", f.name);
            assert_eq!(g.seed().is_some(), f.params.contains(&"seed"), "{}", f.name);
        }
    }

    #[test]
    fn the_defaults_are_the_table_s() {
        assert_eq!(
            read("generator = \"ring\"\nn = 8").unwrap(),
            Generator::Ring { n: 8, k: 1 }
        );
        assert_eq!(
            read("generator = \"random_regular\"\nn = 8").unwrap(),
            Generator::RandomRegular {
                n: 8,
                d: 4,
                seed: 0
            }
        );
        assert_eq!(
            read("generator = \"watts_strogatz\"\nn = 8").unwrap(),
            Generator::WattsStrogatz {
                n: 8,
                k: 2,
                p: 0.2,
                seed: 0
            }
        );
        assert_eq!(erdos_renyi_p(100), 2.0 * 100f64.ln() / 100.0);
        assert_eq!(erdos_renyi_p(1), 1.0);
        // Same draws as the graph's own constructor.
        let er = read("generator = \"erdos_renyi\"\nn = 40\nseed = 3").unwrap();
        let p = erdos_renyi_p(40);
        assert_eq!(er.build().unwrap(), Graph::erdos_renyi(40, p, 3).unwrap());
        assert_eq!(
            read("generator = \"star\"\nn = 7")
                .unwrap()
                .build()
                .unwrap(),
            Graph::star(6).unwrap()
        );
    }

    #[test]
    fn each_family_takes_only_its_own_parameters() {
        let e = read("generator = \"ring\"\nn = 8\np = 0.5").unwrap_err();
        assert!(e.contains("unknown field `p`") && e.contains("`k`"), "{e}");
        let e = read("generator = \"hypercube\"\nn = 8").unwrap_err();
        assert!(
            e.contains("hypercube") && e.contains("watts_strogatz"),
            "{e}"
        );
        let e = Generator::from_parts(
            "path",
            5,
            Params {
                d: Some(3),
                ..Params::default()
            },
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("path") && e.contains("`d`"), "{e}");
        let g = Generator::from_parts(
            "watts_strogatz",
            20,
            Params {
                seed: Some(u64::MAX),
                ..Params::default()
            },
        )
        .unwrap();
        assert_eq!(g.seed(), Some(u64::MAX));
    }

    #[test]
    fn sizes_are_checked_before_anything_is_allocated_and_name_their_key() {
        let big = |text: &str| {
            let e = read(text).unwrap().build().unwrap_err();
            (Generator::blame(&e), e.to_string())
        };
        let (key, e) = big("generator = \"ring\"\nn = 10000000\nk = 4000000");
        assert!(key == "k" && e.contains("memory budget"), "{e}");
        let (key, e) = big("generator = \"complete\"\nn = 9000000");
        assert!(key == "n" && e.contains("memory budget"), "{e}");
        let (key, e) = big("generator = \"grid\"\nn = 9223372036854775807");
        assert!(key == "n" && e.contains("index"), "{e}");
        let (key, _) = big("generator = \"random_regular\"\nn = 10\nd = 11");
        assert_eq!(key, "d");
        assert_eq!(
            read("generator = \"grid\"\nn = 0").unwrap().build(),
            Err(Error::EmptyGraph)
        );
    }
}

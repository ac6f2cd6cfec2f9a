//! Vector agents in scenario files: the top-level `dim = d` (agents in
//! `R^d`, single integrators on a fixed `[graph]`) and the saturation
//! `kind = "radial"` (`levels` are the radii), which needs `dim >= 2`.
//! Initial values are agent-major (`x[i * d + k]`).

use std::ops::Range;

use serde::Deserialize;
use toml::de::{DeTable, DeValue};

use super::{top_span, ModelKind, Problems};
use crate::model::vector::{VectorIntegrator, VectorOutput};
use crate::model::{Model, Topology};
use crate::saturation::{Levels, Saturation};

/// `[saturation]` with `kind = "radial"`.
#[derive(Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub(super) enum RadialData {
    /// Radial saturation with these radii.
    Radial {
        /// The radii `s_i > 0`.
        levels: Levels,
    },
}

/// Whether `[saturation]` says `kind = "radial"`.
pub(super) fn is_radial(table: &DeTable<'_>) -> bool {
    let Some((_, v)) = table
        .iter()
        .find(|(k, _)| k.get_ref().as_ref() == "saturation")
    else {
        return false;
    };
    let DeValue::Table(t) = v.get_ref() else {
        return false;
    };
    t.iter().any(|(k, v)| {
        k.get_ref().as_ref() == "kind" && matches!(v.get_ref(), DeValue::String(s) if s == "radial")
    })
}

/// The radii of a radial `[saturation]`, checked, as the symmetric clamp
/// with the same levels (what the scalar code paths read).
pub(super) fn read_radial(
    table: &DeTable<'_>,
    probs: &mut Problems<'_>,
) -> Option<(Saturation, Range<usize>)> {
    let (RadialData::Radial { levels }, span) =
        super::section::<RadialData>(table, "saturation", probs)?;
    match VectorOutput::radial(levels.clone()) {
        Ok(_) => Some((Saturation::Symmetric { levels }, span)),
        Err(e) => {
            let at = super::key_span(table, "saturation", "levels").unwrap_or(span);
            probs.add(Some(at), "saturation.levels", e);
            None
        }
    }
}

/// The vector model of `dim = d` (`d >= 2`, or a radial saturation), with
/// every problem reported at its key.
pub(super) fn build(
    dim: usize,
    radial: bool,
    kind: Option<(ModelKind, Range<usize>)>,
    topology: Option<Topology>,
    sat: Option<(Saturation, Range<usize>)>,
    table: &DeTable<'_>,
    probs: &mut Problems<'_>,
) -> Option<Model> {
    let dim_at = top_span(table, "dim");
    if radial && dim < 2 {
        probs.add(
            dim_at.or_else(|| top_span(table, "saturation")),
            "dim",
            "kind = \"radial\" needs dim >= 2 (in one dimension it is the symmetric clamp: use kind = \"symmetric\")",
        );
        return None;
    }
    let ((kind, kspan), top, (sat, sspan)) = (kind?, topology?, sat?);
    if kind != ModelKind::Single {
        probs.add(Some(kspan), "model", "dim > 1 needs model = \"single\"");
        return None;
    }
    let Topology::Fixed(g) = top else {
        probs.add(
            dim_at,
            "dim",
            "agents in R^d run on a fixed [graph], not a [schedule]",
        );
        return None;
    };
    let output = match (radial, sat) {
        (true, Saturation::Symmetric { levels }) => VectorOutput::Radial { levels },
        (_, sat) => VectorOutput::componentwise(sat),
    };
    // Levels for another number of agents are the saturation's problem,
    // reported at its key as for scalar agents; what is left is `dim`'s.
    if let Err(e) = output.check_agents(g.n()) {
        let (at, key) = match super::key_span(table, "saturation", "levels") {
            Some(at) => (at, "saturation.levels"),
            None => (sspan, "saturation"),
        };
        probs.add(Some(at), key, e);
        return None;
    }
    VectorIntegrator::new(g, dim, output)
        .map(Model::from)
        .map_err(|e| probs.add(dim_at.or(Some(sspan)), "dim", e))
        .ok()
}

/// A uniform draw shifted per component: `mean` sets each component's
/// mean, `weighted_mean` each component's `p`-weighted mean.
pub(super) fn shift_components(
    x: &mut [f64],
    m: &VectorIntegrator,
    mean: Option<f64>,
    weighted_mean: Option<f64>,
) -> crate::Result<()> {
    let d = m.components();
    let (target, p) = match (mean, weighted_mean) {
        (Some(t), _) => (t, None),
        (None, Some(t)) => (
            t,
            Some(m.invariant_weights().ok_or_else(|| {
                crate::Error::Ode(crate::ode::Error::NotApplicable(
                    "weighted_mean needs a strongly connected graph".into(),
                ))
            })?),
        ),
        (None, None) => return Ok(()),
    };
    for k in 0..d {
        let (mut num, mut den) = (0.0, 0.0);
        for (i, v) in x.iter().skip(k).step_by(d).enumerate() {
            let w = p.map_or(1.0, |p| p[i]);
            num += w * v;
            den += w;
        }
        let c = num / den;
        for v in x.iter_mut().skip(k).step_by(d) {
            *v += target - c;
        }
    }
    Ok(())
}

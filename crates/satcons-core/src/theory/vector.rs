//! The theory for agents in `R^d` ([`VectorIntegrator`]). With the
//! componentwise output the model is `d` copies of the scalar one on the
//! same graph, so the scalar theorems apply per component; the radial
//! output couples an agent's components and no theorem covers it.
//!
//! ```
//! use satcons_core::{graph::Graph, saturation::Saturation, theory::vector};
//! use satcons_core::model::vector::{VectorIntegrator, VectorOutput};
//! let sat = VectorOutput::componentwise(Saturation::symmetric(1.0).unwrap());
//! let m = VectorIntegrator::new(Graph::path(2).unwrap(), 2, sat).unwrap();
//! // Component 0 has mean 0.5, component 1 mean 2.
//! let parts = vector::predict_components(&m, &[1.0, 3.0, 0.0, 1.0]).unwrap().unwrap();
//! assert_eq!((parts[0].consensus, parts[1].consensus), (Some(true), Some(false)));
//! assert_eq!(vector::predict(&m, &[1.0, 3.0, 0.0, 1.0]).unwrap().consensus, Some(false));
//! ```

use super::{predict as predict_model, Prediction};
use crate::error::{check_finite, check_len, Result};
use crate::model::vector::VectorIntegrator;
use crate::model::Model;
use crate::ode::OdeSystem;

/// The theory per component, for the componentwise map: component `k`
/// gets the scalar prediction from `x0[., k]` (its decision value the
/// `p`-weighted mean of component `k`). `None` for the radial map, which
/// no theorem covers.
///
/// # Errors
/// As [`super::predict`].
pub fn predict_components(m: &VectorIntegrator, x0: &[f64]) -> Result<Option<Vec<Prediction>>> {
    check_len("x0", x0.len(), m.dim())?;
    check_finite("x0", x0)?;
    if m.output().is_radial() {
        return Ok(None);
    }
    let scalar = Model::Single(m.scalar().clone());
    (0..m.components())
        .map(|k| predict_model(&scalar, &m.component(x0, k)?))
        .collect::<Result<Vec<_>>>()
        .map(Some)
}

/// The prediction for the whole state: consensus (of every component)
/// when every component's theorem says so, none as soon as one says none,
/// `None` where any is open; the limit agent-major from the components'.
/// The decision value is per component ([`predict_components`]), so it is
/// `None` here.
///
/// # Errors
/// As [`super::predict`].
pub fn predict(m: &VectorIntegrator, x0: &[f64]) -> Result<Prediction> {
    let Some(parts) = predict_components(m, x0)? else {
        return Ok(Prediction::none(
            "no theorem applies: radial (norm) saturation couples an agent's \
             components, so the scalar theorems do not decompose onto it and the \
             paper has no result for it; only simulation answers",
        ));
    };
    let theorem = parts[0]
        .theorem
        .filter(|t| parts.iter().all(|p| p.theorem == Some(*t)));
    let consensus = if parts.iter().any(|p| p.consensus == Some(false)) {
        Some(false)
    } else if parts.iter().all(|p| p.consensus == Some(true)) {
        Some(true)
    } else {
        None
    };
    let limit = parts
        .iter()
        .map(|p| p.limit.clone())
        .collect::<Option<Vec<_>>>()
        .map(|cols| {
            (0..m.n())
                .flat_map(|i| cols.iter().map(move |c| c[i]))
                .collect::<Vec<f64>>()
        });
    let reason = parts
        .iter()
        .enumerate()
        .map(|(k, p)| format!("component {k}: {}", p.reason))
        .collect::<Vec<_>>()
        .join("; ");
    Ok(Prediction {
        theorem,
        consensus,
        decision_value: None,
        limit,
        reason: format!(
            "componentwise saturation: the {} components are independent copies of the \
             scalar model on the same graph, so the theorems apply per component; {reason}",
            m.components()
        ),
    })
}

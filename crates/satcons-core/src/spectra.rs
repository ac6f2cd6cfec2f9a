//! Sparse spectra and the directed left null vector for large graphs.
//!
//! The dense routines of [`Graph`] cost `O(n^3)` time and `O(n^2)` memory;
//! above [`SPARSE_FROM`] agents [`Graph::algebraic_connectivity`],
//! [`Graph::lambda_max`], [`Graph::smallest_eigenvalues`] and
//! [`Graph::left_null_vector`] come from here instead.
//!
//! * One eigenvalue (`lambda_max`, `lambda_2`): Lanczos without
//!   reorthogonalisation or restarts (`spectra/extreme.rs`), three vectors of
//!   memory, stopped when the residual bound `|beta_j s_j|` of the largest
//!   Ritz value is below [`TOL`] relative to the eigenvalue reported, so an
//!   eigenvalue of the Laplacian is within that relative distance of it
//!   (or within the rounding of `L` itself, a few `eps lambda_max`
//!   absolute, where that is larger: see `docs/spectra.md`).
//! * Several eigenvalues: a thick-restart Lanczos iteration with full
//!   reorthogonalisation (classical Gram-Schmidt, twice), stopped when the
//!   residual bound `|beta_m s_mi|` of every wanted Ritz pair is below
//!   [`TOL`] relative to its Ritz value, so each eigenvalue of the operator
//!   is within that relative distance of a computed one.
//! * The smallest nonzero eigenvalues use shift-invert, `(L + sigma I)^{-1}`
//!   by a sparse Cholesky factor (faer, AMD ordering), with the null space of
//!   `L` (the indicator of each connected component) projected out, so that
//!   the wanted values are the best separated ones. When the factor would
//!   fill in too much (expander-like graphs, whose `lambda_2` is well
//!   separated anyway) they come from Lanczos on `c I - L` instead; a lone
//!   `lambda_2` is first tried there with a short budget, which settles
//!   expanders before any factorisation is analysed.
//! * `lambda_max`: Lanczos on `L`; where the top of the spectrum is so
//!   clustered that a budget of steps does not settle it (rings, paths),
//!   shift-invert just above the estimate.
//! * Multiple eigenvalues: after the `k` largest Ritz pairs converge, one
//!   more run orthogonal to them looks for a value that a single Krylov
//!   sequence missed.
//! * The directed left null vector: a sparse LU solve of `L^T` with one agent's
//!   row and column removed (a nonsingular M-matrix for a strongly connected
//!   graph), power iteration when the LU would fill in too much or fails;
//!   either is accepted only with a small relative residual.
//!
//! The sparse factorisations are not interruptible; every iteration is.

use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, SymmetricOrdering};
use faer::sparse::{SparseColMat, SymbolicSparseColMat};
use faer::{MatMut, Side};
use nalgebra::{DMatrix, SymmetricEigen};

use crate::error::{Error, Result};
use crate::graph::Graph;
use crate::interrupt::{stoppable, Poll};
use crate::limits;
use crate::ode::linalg::axpy;
use crate::ode::linalg::cholesky::SparseCholesky;
use crate::rng::Draw;

pub(crate) mod dense;
mod extreme;

/// Smallest `n` for which the sparse routines replace the dense ones.
pub const SPARSE_FROM: usize = 400;

/// Relative residual bound at which a Ritz pair is accepted.
pub const TOL: f64 = 1e-11;

/// A Cholesky factor with more entries than this many times the Laplacian's
/// is not worth it: Lanczos on the unshifted operator is used instead.
const FILL_RATIO: usize = 40;

/// Seed of the Lanczos start vectors (the results are reproducible).
const SEED: u64 = 0x5eed_5bec;

/// Operator applications allowed to one eigenvalue computation, per agent
/// count: generous for the well-separated problems that each path gets.
const MAX_OPS: usize = 20_000;

/// Lanczos steps on `L` (or `c I - L`) before `lambda_max` (or `lambda_2`)
/// turns to shift-invert: a few times what a 10^5-agent grid or random
/// regular graph needs, a small cost next to a factorisation that fills in.
const PLAIN_OPS: usize = 2500;

/// The largest degrees the sparse routines take: their sums of squares, of
/// the order of a degree squared, overflow or underflow beyond these.
const DEGREE_RANGE: (f64, f64) = (1e-100, 1e100);

/// Shift-invert rounds for `lambda_max`, and the solves each may take but
/// the last (which has [`MAX_OPS`]).
const SHIFT_ROUNDS: usize = 6;
const ROUND_OPS: usize = 300;

/// Agent labels of the connected components, and their sizes.
fn components(g: &Graph, poll: &mut Poll) -> Result<(Vec<usize>, Vec<f64>)> {
    let n = g.n();
    let adj = g.adjacency();
    let mut label = limits::vec_of("n (component labels)", n, usize::MAX)?;
    let mut sizes = Vec::new();
    let mut stack = limits::with_capacity("n (component search)", n)?;
    for s in 0..n {
        if label[s] != usize::MAX {
            continue;
        }
        let c = sizes.len();
        label[s] = c;
        stack.push(s);
        let mut size = 0usize;
        while let Some(i) = stack.pop() {
            poll.check("the component search")?;
            size += 1;
            for &j in adj.row(i).col_indices() {
                if label[j] == usize::MAX {
                    label[j] = c;
                    stack.push(j);
                }
            }
        }
        sizes.push(size as f64);
    }
    Ok((label, sizes))
}

/// The subspace kept out of the iteration: component indicators (the null
/// space of an undirected Laplacian) and eigenvectors already found.
struct Deflation {
    labels: Option<(Vec<usize>, Vec<f64>)>,
    locked: Vec<Vec<f64>>,
}

impl Deflation {
    /// Projects `x` onto the orthogonal complement.
    fn apply(&self, x: &mut [f64]) {
        if let Some((label, sizes)) = &self.labels {
            let mut mean = vec![0.0; sizes.len()];
            for (xi, &c) in x.iter().zip(label) {
                mean[c] += xi;
            }
            mean.iter_mut().zip(sizes).for_each(|(m, s)| *m /= s);
            x.iter_mut().zip(label).for_each(|(xi, &c)| *xi -= mean[c]);
        }
        for z in &self.locked {
            let h = dot(z, x);
            axpy(-h, z, x);
        }
    }

    /// Dimension of the deflated subspace.
    fn dim(&self, n: usize) -> usize {
        let c = self.labels.as_ref().map_or(0, |(_, s)| s.len());
        n.saturating_sub(c + self.locked.len())
    }
}

/// Four partial sums, so that the loop vectorises (a single running sum
/// fixes the order of the additions and cannot).
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    let mut acc = [0.0; 4];
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

fn normalise(x: &mut [f64]) -> f64 {
    let r = dot(x, x).sqrt();
    if r > 0.0 {
        x.iter_mut().for_each(|v| *v /= r);
    }
    r
}

/// A symmetric linear operator `y = Op x`.
type Op<'a> = dyn FnMut(&[f64], &mut [f64]) -> Result<()> + 'a;

/// Eigenpairs of a symmetric operator, largest first.
struct Pairs {
    values: Vec<f64>,
    vectors: Vec<Vec<f64>>,
}

/// Orthogonalises column `j + 1` of `basis` (held in `w`) against columns
/// `0..=j` twice; returns the coefficients added up.
fn reorthogonalise(basis: &[f64], n: usize, j: usize, w: &mut [f64], h: &mut [f64]) {
    h[..=j].iter_mut().for_each(|v| *v = 0.0);
    for _ in 0..2 {
        for i in 0..=j {
            let vi = &basis[i * n..(i + 1) * n];
            let c = dot(vi, w);
            axpy(-c, vi, w);
            h[i] += c;
        }
    }
}

/// A random unit vector in the deflated subspace, orthogonal to the first
/// `cols` columns of `basis`.
fn fresh_vector(
    draw: &mut Draw,
    defl: &Deflation,
    basis: &[f64],
    n: usize,
    cols: usize,
    w: &mut [f64],
) {
    let mut h = vec![0.0; cols.max(1)];
    for _ in 0..3 {
        w.iter_mut().for_each(|v| *v = draw.uniform_in(-1.0, 1.0));
        defl.apply(w);
        if cols > 0 {
            reorthogonalise(basis, n, cols - 1, w, &mut h);
        }
        if normalise(w) > 1e-8 {
            return;
        }
    }
}

/// The `k` largest eigenpairs of `op` on the complement of `defl`, by
/// thick-restart Lanczos with full reorthogonalisation.
/// Stops after about `max_ops` applications of `op` with the best estimate
/// so far when `strict` is false, with an error when it is true.
fn lanczos(
    op: &mut Op<'_>,
    defl: &Deflation,
    n: usize,
    k: usize,
    what: &'static str,
    max_ops: usize,
    strict: bool,
) -> Result<Pairs> {
    let dim = defl.dim(n);
    let k = k.min(dim);
    if k == 0 {
        return Ok(Pairs {
            values: vec![],
            vectors: vec![],
        });
    }
    let m = (2 * k + 30).min(dim);
    let keep = (k + (m - k) / 3).min(m - 1);
    limits::check(
        "n (Lanczos basis)",
        limits::bytes::<f64>(n).saturating_mul(m + 1 + keep + k),
    )?;
    let mut basis = limits::vec_of("n (Lanczos basis)", n * (m + 1), 0.0)?;
    let mut ritz = limits::vec_of("n (Ritz vectors)", n * keep.max(k), 0.0)?;
    let mut kr = Krylov {
        t: DMatrix::<f64>::zeros(m, m),
        h: vec![0.0; m + 1],
        w: vec![0.0; n],
        draw: Draw::new(SEED),
        poll: Poll::new(),
    };
    fresh_vector(&mut kr.draw, defl, &basis, n, 0, &mut kr.w);
    basis[..n].copy_from_slice(&kr.w);
    let (mut start, mut ops) = (0, 0);
    loop {
        let beta = expand(op, defl, &mut basis, &mut kr, (start, m), what)?;
        ops += m - start;
        let eig = SymmetricEigen::new(kr.t.clone());
        let mut order: Vec<usize> = (0..m).collect();
        order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
        let resid = |i: usize| (beta * eig.eigenvectors[(m - 1, order[i])]).abs();
        let worst = (0..k)
            .map(|i| resid(i) / eig.eigenvalues[order[i]].abs().max(f64::MIN_POSITIVE))
            .fold(0.0, f64::max);
        let done = worst <= TOL || m == dim || (!strict && ops >= max_ops);
        let l = if done { k } else { keep };
        ritz_vectors(&basis, &eig.eigenvectors, &order[..l], &mut ritz);
        if done {
            let values = order[..k].iter().map(|&i| eig.eigenvalues[i]).collect();
            let vectors = (0..k).map(|c| ritz[c * n..(c + 1) * n].to_vec()).collect();
            return Ok(Pairs { values, vectors });
        }
        if ops >= max_ops {
            return Err(Error::Ode(crate::ode::Error::NotApplicable(format!(
                "{what} did not converge in {ops} Lanczos steps (relative residual {worst:e} above {TOL:e})"
            ))));
        }
        basis.copy_within(m * n..(m + 1) * n, l * n);
        basis[..l * n].copy_from_slice(&ritz[..l * n]);
        kr.t.fill(0.0);
        for (c, &i) in order[..l].iter().enumerate() {
            kr.t[(c, c)] = eig.eigenvalues[i];
        }
        start = l;
    }
}

/// The Ritz vectors `V s_i` of the eigenvector columns `cols` of `s`.
fn ritz_vectors(basis: &[f64], s: &DMatrix<f64>, cols: &[usize], out: &mut [f64]) {
    let m = s.nrows();
    let n = basis.len() / (m + 1);
    for (c, &i) in cols.iter().enumerate() {
        let x = &mut out[c * n..(c + 1) * n];
        x.iter_mut().for_each(|v| *v = 0.0);
        for j in 0..m {
            axpy(s[(j, i)], &basis[j * n..(j + 1) * n], x);
        }
    }
}

/// A Lanczos run's scratch: the tridiagonal matrix, the projections, the
/// new direction, and where fresh directions and interrupts come from.
struct Krylov {
    t: DMatrix<f64>,
    h: Vec<f64>,
    w: Vec<f64>,
    draw: Draw,
    poll: Poll,
}

/// Lanczos steps for columns `start..m`: applies `op`, reorthogonalises,
/// fills `t`, and returns the last coupling `beta_m` (column `m` of `basis`
/// holds the next direction).
fn expand(
    op: &mut Op<'_>,
    defl: &Deflation,
    basis: &mut [f64],
    kr: &mut Krylov,
    (start, m): (usize, usize),
    what: &'static str,
) -> Result<f64> {
    let Krylov {
        t,
        h,
        w,
        draw,
        poll,
    } = kr;
    let n = w.len();
    let mut beta = 0.0;
    for j in start..m {
        poll.check(what)?;
        op(&basis[j * n..(j + 1) * n], w)?;
        defl.apply(w);
        let scale = dot(w, w).sqrt();
        reorthogonalise(basis, n, j, w, h);
        for i in 0..=j {
            t[(i, j)] = h[i];
            t[(j, i)] = h[i];
        }
        beta = normalise(w);
        if !(beta > 1e-12 * scale) {
            // An invariant subspace: continue from a fresh direction.
            beta = 0.0;
            fresh_vector(draw, defl, basis, n, j + 1, w);
        }
        if j + 1 < m {
            t[(j + 1, j)] = beta;
            t[(j, j + 1)] = beta;
        }
        basis[(j + 1) * n..(j + 2) * n].copy_from_slice(w);
    }
    Ok(beta)
}

/// The `k` largest eigenvalues of `op` on the complement of `defl`, with a
/// check for copies of a multiple eigenvalue that one Krylov sequence missed.
fn largest_complete(
    op: &mut Op<'_>,
    defl: Deflation,
    n: usize,
    k: usize,
    what: &'static str,
) -> Result<Vec<f64>> {
    let mut defl = defl;
    let found = lanczos(op, &defl, n, k, what, MAX_OPS, true)?;
    let (mut values, vectors) = (found.values, found.vectors);
    if k < 2 {
        return Ok(values);
    }
    defl.locked = vectors;
    for _ in 0..k {
        let extra = lanczos(op, &defl, n, 1, what, MAX_OPS, true)?;
        let (Some(&v), Some(x)) = (extra.values.first(), extra.vectors.into_iter().next()) else {
            break;
        };
        let last = values[values.len() - 1];
        if !(v > last + 10.0 * TOL * last.abs()) {
            break;
        }
        values.push(v);
        values.sort_by(|a, b| b.total_cmp(a));
        values.truncate(k);
        defl.locked.push(x);
    }
    Ok(values)
}

/// The symmetric routines' precondition.
fn check(g: &Graph) -> Result<()> {
    if g.directed() {
        return Err(Error::Ode(crate::ode::Error::NotApplicable(
            "the Laplacian spectrum is computed for undirected graphs only".into(),
        )));
    }
    let dmax = g.degrees().iter().copied().fold(0.0, f64::max);
    let (lo, hi) = DEGREE_RANGE;
    if dmax != 0.0 && !(lo..=hi).contains(&dmax) {
        return Err(Error::Ode(crate::ode::Error::NotApplicable(format!(
            "the largest degree is {dmax:e}, outside [{lo:e}, {hi:e}], where the sparse \
             eigensolvers' sums of squares stay in floating-point range: scale the weights \
             (the eigenvalues scale with them)"
        ))));
    }
    Ok(())
}

/// `y = L x` for an undirected graph.
fn laplacian_apply(g: &Graph, x: &[f64], y: &mut [f64]) {
    let adj = g.adjacency();
    let (ptr, idx, val) = (adj.row_offsets(), adj.col_indices(), adj.values());
    for (i, (yi, &d)) in y.iter_mut().zip(g.degrees()).enumerate() {
        let (lo, hi) = (ptr[i], ptr[i + 1]);
        let ax: f64 = idx[lo..hi]
            .iter()
            .zip(&val[lo..hi])
            .map(|(&j, &a)| a * x[j])
            .sum();
        *yi = d * x[i] - ax;
    }
}

/// The sparse Laplacian plus `shift` on the diagonal, as faer's CSC (the
/// CSR of a symmetric matrix read column by column).
fn shifted_laplacian(g: &Graph, shift: f64) -> Result<SparseColMat<usize, f64>> {
    let n = g.n();
    let nnz = g.adjacency().nnz() + n;
    limits::check(
        "n (sparse Laplacian)",
        limits::bytes::<f64>(nnz).saturating_mul(4),
    )?;
    let (ptr, idx, mut val) = g.laplacian().disassemble();
    for i in 0..n {
        for k in ptr[i]..ptr[i + 1] {
            if idx[k] == i {
                val[k] += shift;
            }
        }
    }
    let sym = SymbolicSparseColMat::new_checked(n, n, ptr, None, idx);
    Ok(SparseColMat::new(sym, val))
}

/// A factor of `a`, or `None` when it would fill in past [`FILL_RATIO`] or
/// `a` is not positive definite.
fn shift_invert(a: &SparseColMat<usize, f64>) -> Result<Option<SparseCholesky>> {
    let Some(mut chol) = SparseCholesky::analyse(a, FILL_RATIO)? else {
        return Ok(None);
    };
    Ok(chol.factor(a).then_some(chol))
}

/// The `k` smallest Laplacian eigenvalues of an undirected graph, ascending:
/// one exact zero per connected component, then the smallest nonzero ones.
///
/// Always sparse, whatever `n` ([`Graph::smallest_eigenvalues`] picks the
/// dense path for small graphs).
///
/// # Errors
/// A directed graph, `k` not in `1..=n`, a budget that the factor or the
/// Lanczos basis does not fit, or no convergence.
pub fn smallest_eigenvalues(g: &Graph, k: usize) -> Result<Vec<f64>> {
    smallest(g, k, true)
}

/// [`smallest_eigenvalues`], with shift-invert where `factor` allows it and
/// the factor stays sparse.
fn smallest(g: &Graph, k: usize, factor: bool) -> Result<Vec<f64>> {
    let n = g.n();
    check(g)?;
    if k == 0 || k > n {
        return Err(Error::Ode(crate::ode::Error::BadParameter {
            name: "k",
            value: k.to_string(),
            why: format!("must be in 1..={n} (the number of agents)"),
        }));
    }
    let mut poll = Poll::new();
    let (label, sizes) = components(g, &mut poll)?;
    let zeros = sizes.len().min(k);
    let defl = Deflation {
        labels: Some((label, sizes)),
        locked: vec![],
    };
    let want = (k - zeros).min(defl.dim(n));
    let mut out = vec![0.0; zeros];
    if want == 0 {
        return Ok(out);
    }
    let dmax = g.degrees().iter().copied().fold(0.0, f64::max);
    let what = "the smallest Laplacian eigenvalues";
    // Gershgorin: every eigenvalue is at most 2 dmax, so c I - L >= 0.
    let c = 2.0 * dmax;
    let mut flipped = |x: &[f64], y: &mut [f64]| -> Result<()> {
        laplacian_apply(g, x, y);
        y.iter_mut().zip(x).for_each(|(yi, xi)| *yi = c * xi - *yi);
        Ok(())
    };
    // The residual bound on mu = c - lambda, relative to lambda itself.
    let tol = |mu: f64| TOL * (c - mu).max(0.0);
    if want == 1 {
        let top = extreme::top_eigenvalue(&mut flipped, &defl, n, what, PLAIN_OPS, false, &tol)?;
        if top.converged {
            out.push((c - top.value).max(0.0));
            return Ok(out);
        }
    }
    let shift = 1e-10 * dmax;
    let factored = if factor {
        let a = shifted_laplacian(g, shift)?;
        stoppable(what, move || shift_invert(&a))?
    } else {
        None
    };
    if let Some(mut si) = factored {
        let mut op = |x: &[f64], y: &mut [f64]| -> Result<()> {
            si.solve(x, y);
            Ok(())
        };
        let mu = if want == 1 {
            let rel = |mu: f64| TOL * mu.abs();
            let top = extreme::top_eigenvalue(&mut op, &defl, n, what, MAX_OPS, true, &rel)?;
            vec![top.value]
        } else {
            largest_complete(&mut op, defl, n, want, what)?
        };
        out.extend(mu.iter().map(|m| (1.0 / m - shift).max(0.0)));
        return Ok(out);
    }
    if want == 1 {
        // No factor: the accuracy is what the unshifted iteration can
        // resolve, where that is coarser (a lambda_2 below about
        // 16 eps c / TOL).
        let loose = |mu: f64| tol(mu).max(2.0 * extreme::rounding_floor(mu));
        let top = extreme::top_eigenvalue(&mut flipped, &defl, n, what, MAX_OPS, true, &loose)?;
        out.push((c - top.value).max(0.0));
        return Ok(out);
    }
    let mu = largest_complete(&mut flipped, defl, n, want, what)?;
    out.extend(mu.iter().map(|m| (c - m).max(0.0)));
    Ok(out)
}

/// The largest Laplacian eigenvalue of an undirected graph: Lanczos on `L`,
/// and where the top of the spectrum is too clustered for it to converge
/// (rings, lattices), shift-invert about a shift just above the estimate.
///
/// # Errors
/// A directed graph, a budget that the factor or the Lanczos basis does not
/// fit, or no convergence.
pub fn lambda_max(g: &Graph) -> Result<f64> {
    lambda_max_with(g, PLAIN_OPS)
}

/// [`lambda_max`], with `plain_ops` Lanczos steps on `L` before shift-invert.
fn lambda_max_with(g: &Graph, plain_ops: usize) -> Result<f64> {
    check(g)?;
    let what = "the largest Laplacian eigenvalue";
    let mut op = |x: &[f64], y: &mut [f64]| -> Result<()> {
        laplacian_apply(g, x, y);
        Ok(())
    };
    let none = Deflation {
        labels: None,
        locked: vec![],
    };
    let n = g.n();
    let rel = |v: f64| TOL * v.abs();
    let plain = extreme::top_eigenvalue(&mut op, &none, n, what, plain_ops, false, &rel)?;
    if plain.converged || plain.value == 0.0 {
        return Ok(plain.value);
    }
    // sigma I - L is positive definite exactly when sigma > lambda_max (the
    // factorisation says which, and the offset grows until it is), and the
    // closer sigma is, the faster shift-invert converges on a clustered top.
    // So it runs in rounds of a few hundred solves, each from a shift just
    // above the best estimate so far: every Ritz value is a lower bound on
    // lambda_max, and the last round's residual bound sets the offset.
    let (mut theta, mut bound) = (plain.value, plain.bound);
    let first = top_shifted(g, theta)?;
    let Some(mut si) = stoppable(what, move || SparseCholesky::analyse(&first, FILL_RATIO))? else {
        return extreme::top_eigenvalue(&mut op, &none, n, what, MAX_OPS, true, &rel)
            .map(|t| t.value);
    };
    let mut stalled = false;
    for round in 0..SHIFT_ROUNDS {
        // A round that did not raise the estimate would repeat itself: the
        // next is the last, with the whole budget.
        let last = stalled || round + 1 == SHIFT_ROUNDS;
        let mut offset = (10.0 * bound).max(1e-9 * theta);
        let mut sigma = None;
        for _ in 0..16 {
            let a = top_shifted(g, theta + offset)?;
            let (back, ok) = stoppable(what, move || {
                let ok = si.factor(&a);
                Ok::<_, Error>((si, ok))
            })?;
            si = back;
            if ok {
                sigma = Some(theta + offset);
                break;
            }
            offset *= 10.0;
        }
        let Some(sigma) = sigma else {
            break;
        };
        let mut inverse = |x: &[f64], y: &mut [f64]| -> Result<()> {
            si.solve(x, y);
            Ok(())
        };
        // mu = 1 / (sigma - lambda): a distance d in mu is d / mu^2 in lambda.
        let tol = |mu: f64| TOL * (sigma - 1.0 / mu).abs() * mu * mu;
        let budget = if last { MAX_OPS } else { ROUND_OPS };
        let mu = extreme::top_eigenvalue(&mut inverse, &none, n, what, budget, last, &tol)?;
        let estimate = sigma - 1.0 / mu.value;
        if mu.converged {
            return Ok(estimate);
        }
        // Not converged, so not the last round (which is strict).
        if estimate > theta {
            theta = estimate;
            bound = mu.bound / (mu.value * mu.value);
        } else {
            stalled = true;
        }
    }
    extreme::top_eigenvalue(&mut op, &none, n, what, MAX_OPS, true, &rel).map(|t| t.value)
}

/// `sigma I - L` for an undirected graph, as faer's CSC.
fn top_shifted(g: &Graph, sigma: f64) -> Result<SparseColMat<usize, f64>> {
    let a = shifted_laplacian(g, -sigma)?;
    Ok(SparseColMat::new(
        a.symbolic()
            .to_owned()
            .map_err(|e| Error::Ode(crate::ode::Error::NotApplicable(format!("{e:?}"))))?,
        a.val().iter().map(|v| -v).collect(),
    ))
}

/// The worst relative residual `|(p^T L)_j| / (p_j d_j)` of a left null vector.
pub(crate) fn left_residual(g: &Graph, p: &[f64]) -> f64 {
    let n = g.n();
    let d = g.degrees();
    let mut inflow = vec![0.0; n];
    for (i, j, &a) in g.adjacency().triplet_iter() {
        inflow[j] += p[i] * a;
    }
    (0..n)
        .map(|j| (p[j] * d[j] - inflow[j]).abs() / (p[j] * d[j]).abs().max(f64::MIN_POSITIVE))
        .fold(0.0, f64::max)
}

/// `L^T` without the last agent's row and column (CSC: row `j` of `L` is
/// column `j` of `L^T`), and the right-hand side `a_{r i}` that fixing
/// `p_r = 1` moves across.
fn reduced_transpose(g: &Graph) -> Result<(SparseColMat<usize, f64>, Vec<f64>)> {
    let n = g.n();
    let r = n - 1;
    let nnz = g.adjacency().nnz() + n;
    limits::check(
        "n (reduced Laplacian)",
        limits::bytes::<f64>(nnz).saturating_mul(4),
    )?;
    let (ptr, idx, val) = g.laplacian().disassemble();
    let mut cp = limits::with_capacity("n (reduced Laplacian)", n)?;
    let mut ri = limits::with_capacity("n (reduced Laplacian)", nnz)?;
    let mut v = limits::with_capacity("n (reduced Laplacian)", nnz)?;
    cp.push(0);
    for j in 0..r {
        for k in ptr[j]..ptr[j + 1] {
            if idx[k] != r {
                ri.push(idx[k]);
                v.push(val[k]);
            }
        }
        cp.push(ri.len());
    }
    let mut b = vec![0.0; r];
    for k in ptr[r]..ptr[r + 1] {
        if idx[k] != r {
            b[idx[k]] = -val[k];
        }
    }
    let sym = SymbolicSparseColMat::new_checked(r, r, cp, None, ri);
    Ok((SparseColMat::new(sym, v), b))
}

/// Whether an LU factor of the reduced `L^T` is likely to stay sparse: the
/// Cholesky fill of the symmetrised pattern `L + L^T` (an estimate of the
/// factor's size) against [`FILL_RATIO`] and the memory budget.
fn lu_is_sparse(g: &Graph) -> Result<bool> {
    let n = g.n();
    let nnz = g.adjacency().nnz() + n;
    limits::check(
        "n (LU ordering)",
        limits::bytes::<usize>(nnz + n).saturating_mul(16),
    )?;
    let l = g.laplacian();
    let (ptr, idx, _) = (&l + &l.transpose()).disassemble();
    let nnz = idx.len();
    let pattern = SymbolicSparseColMat::new_checked(n, n, ptr, None, idx);
    let sym = factorize_symbolic_cholesky(
        pattern.as_ref(),
        Side::Lower,
        SymmetricOrdering::Amd,
        Default::default(),
    )
    .map_err(|e| {
        Error::Ode(crate::ode::Error::NotApplicable(format!(
            "sparse LU ordering failed: {e:?}"
        )))
    })?;
    let estimate = sym.len_val().saturating_mul(2);
    let fits = limits::check(
        "n (LU factor)",
        limits::bytes::<f64>(estimate).saturating_mul(3),
    )
    .is_ok();
    Ok(fits && estimate <= FILL_RATIO.saturating_mul(nnz))
}

/// The left null vector of a strongly connected directed graph by a sparse
/// LU solve, or `None` when the LU would fill in too much or fails.
pub(crate) fn left_null_vector_lu(g: &Graph) -> Result<Option<Vec<f64>>> {
    use faer::linalg::solvers::Solve;
    let n = g.n();
    if n == 1 {
        return Ok(Some(vec![1.0]));
    }
    if !lu_is_sparse(g)? {
        return Ok(None);
    }
    let (m, mut b) = reduced_transpose(g)?;
    let Ok(lu) = m.sp_lu() else {
        return Ok(None);
    };
    lu.solve_in_place(MatMut::from_column_major_slice_mut(&mut b, n - 1, 1));
    b.push(1.0);
    let sum: f64 = b.iter().sum();
    b.iter_mut().for_each(|v| *v /= sum);
    Ok(b.iter().all(|&v| v > 0.0 && v.is_finite()).then_some(b))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs().max(1e-300)
    }

    /// Dense and sparse agree on the `k` smallest and on `lambda_max`.
    fn agrees_with_dense(g: &Graph, k: usize) {
        let dense = g.laplacian_spectrum().unwrap();
        let sparse = smallest_eigenvalues(g, k).unwrap();
        assert_eq!(sparse.len(), k);
        for (i, (s, d)) in sparse.iter().zip(&dense).enumerate() {
            if *d < 1e-9 {
                assert_eq!(*s, 0.0, "eigenvalue {i}: {s} for a zero");
            } else {
                assert!(rel(*s, *d) < 1e-10, "eigenvalue {i}: {s} vs dense {d}");
            }
        }
        // One value past the zeros: the single-eigenvalue Lanczos paths.
        let zeros = dense.iter().take_while(|&&d| d < 1e-9).count();
        let one = smallest_eigenvalues(g, zeros + 1).unwrap();
        assert!(
            rel(one[zeros], dense[zeros]) < 1e-10,
            "first nonzero eigenvalue {} vs dense {}",
            one[zeros],
            dense[zeros]
        );
        let top = lambda_max(g).unwrap();
        assert!(
            rel(top, dense[dense.len() - 1]) < 1e-10,
            "lambda_max {top} vs {}",
            dense[dense.len() - 1]
        );
    }

    #[test]
    fn sparse_spectra_match_the_dense_ones() {
        agrees_with_dense(&Graph::grid(&[30, 20]).unwrap(), 6);
        agrees_with_dense(&Graph::random_regular(4, 500, 3).unwrap(), 4);
        agrees_with_dense(&Graph::erdos_renyi(600, 0.02, 1).unwrap(), 3);
        agrees_with_dense(&Graph::watts_strogatz(500, 4, 0.1, 7).unwrap(), 5);
    }

    #[test]
    fn lambda_max_by_shift_invert_rounds() {
        // Forty plain steps leave a clustered top unsettled, so the rounds
        // of shift-invert give the answer: path 4 cos^2(pi / 2n), ring of
        // odd n 4 sin^2(pi (n - 1) / 2n).
        let pi = std::f64::consts::PI;
        let (n, m) = (1500usize, 1201usize);
        let cases = [
            (
                Graph::path(n).unwrap(),
                4.0 * (pi / (2 * n) as f64).cos().powi(2),
            ),
            (
                Graph::ring(m, 1).unwrap(),
                4.0 * (pi * (m / 2) as f64 / m as f64).sin().powi(2),
            ),
        ];
        for (g, exact) in cases {
            let mut op = |x: &[f64], y: &mut [f64]| -> Result<()> {
                laplacian_apply(&g, x, y);
                Ok(())
            };
            let none = Deflation {
                labels: None,
                locked: vec![],
            };
            let tol = |v: f64| TOL * v.abs();
            let plain =
                extreme::top_eigenvalue(&mut op, &none, g.n(), "test", 40, false, &tol).unwrap();
            assert!(!plain.converged, "{plain:?}");
            let top = lambda_max_with(&g, 40).unwrap();
            assert!(rel(top, exact) < 1e-12, "{top} vs {exact}");
        }
    }

    #[test]
    fn a_lone_lambda_2_through_the_factor_keeps_the_null_space_out() {
        // Two cliques K_k joined by one edge: the antisymmetric quotient
        // [[k - 1 + 2w, -(k - 1)], [-1, 1]] gives lambda_2 =
        // 4w / (k + 2w + sqrt((k + 2w)^2 - 8w)). The shift-invert operator's
        // null-space eigenvalue, 1 / shift, once leaked in through rounding.
        let (k, w) = (300usize, 1.0);
        let mut edges = Vec::new();
        for i in 0..k {
            for j in i + 1..k {
                edges.push((i, j, 1.0));
                edges.push((k + i, k + j, 1.0));
            }
        }
        edges.push((k - 1, k, w));
        let g = Graph::from_edges(2 * k, &edges, false).unwrap();
        let tr = k as f64 + 2.0 * w;
        let exact = 4.0 * w / (tr + (tr * tr - 8.0 * w).sqrt());
        let l2 = smallest_eigenvalues(&g, 2).unwrap()[1];
        assert!(rel(l2, exact) < 1e-10, "{l2} vs {exact}");
    }

    #[test]
    fn degrees_out_of_floating_point_range_are_refused() {
        for w in [1e120, 1e-120] {
            let edges: Vec<_> = (0..499).map(|i| (i, i + 1, w)).collect();
            let g = Graph::from_edges(500, &edges, false).unwrap();
            for e in [
                lambda_max(&g).unwrap_err(),
                smallest_eigenvalues(&g, 2).unwrap_err(),
            ] {
                assert!(e.to_string().contains("scale the weights"), "{e}");
            }
        }
    }

    #[test]
    fn a_small_lambda_2_without_a_factor_is_resolved_to_the_rounding() {
        // lambda_2 = 4 sin^2(pi / 2n) = 3.9e-5, below what the unshifted
        // iteration resolves to TOL (16 eps c = 1.4e-14 against TOL lambda_2
        // = 3.9e-16): it is accepted at that rounding, a relative 4e-10.
        let n = 500;
        let exact = 4.0 * (std::f64::consts::PI / (2 * n) as f64).sin().powi(2);
        let l2 = smallest(&Graph::path(n).unwrap(), 2, false).unwrap()[1];
        assert!(rel(l2, exact) < 1e-9, "{l2} vs {exact}");
        let factored = smallest(&Graph::path(n).unwrap(), 2, true).unwrap()[1];
        assert!(rel(factored, exact) < 1e-11, "{factored} vs {exact}");
    }

    #[test]
    fn one_eigenvalue_on_a_clustered_spectrum() {
        // Closed forms (the dense solver's absolute error, eps ||L||, is
        // too large relative to these lambda_2): path lambda_k =
        // 4 sin^2(pi k / 2n), ring 4 sin^2(pi k / n). The top of each is
        // clustered, so lambda_max needs more than the plain steps.
        let s2 = |x: f64| 4.0 * x.sin().powi(2);
        let pi = std::f64::consts::PI;
        let n = 1500;
        let path = Graph::path(n).unwrap();
        let l2 = smallest_eigenvalues(&path, 2).unwrap()[1];
        assert!(
            rel(l2, s2(pi / (2 * n) as f64)) < 1e-10,
            "path lambda_2 {l2}"
        );
        let top = lambda_max(&path).unwrap();
        let exact = s2(pi * (n - 1) as f64 / (2 * n) as f64);
        assert!(rel(top, exact) < 1e-12, "path lambda_max {top} vs {exact}");
        let n = 1201;
        let ring = Graph::ring(n, 1).unwrap();
        let l2 = smallest_eigenvalues(&ring, 2).unwrap()[1];
        assert!(rel(l2, s2(pi / n as f64)) < 1e-10, "ring lambda_2 {l2}");
        let top = lambda_max(&ring).unwrap();
        let exact = s2(pi * (n / 2) as f64 / n as f64);
        assert!(rel(top, exact) < 1e-12, "ring lambda_max {top} vs {exact}");
    }

    #[test]
    fn weighted_and_disconnected_graphs_match_the_dense_ones() {
        let mut edges = Vec::new();
        let mut draw = Draw::new(11);
        for (i, j, _) in Graph::grid(&[25, 20]).unwrap().edges() {
            edges.push((i, j, draw.uniform_in(0.1, 10.0)));
        }
        agrees_with_dense(&Graph::from_edges(500, &edges, false).unwrap(), 4);
        // Two grids and an isolated agent: three zeros first.
        let mut edges = Vec::new();
        for (i, j, w) in Graph::grid(&[15, 15]).unwrap().edges() {
            edges.push((i, j, w));
            edges.push((i + 225, j + 225, 2.0 * w));
        }
        let g = Graph::from_edges(451, &edges, false).unwrap();
        assert!(!g.is_connected());
        agrees_with_dense(&g, 6);
    }

    #[test]
    fn multiple_eigenvalues_are_all_found() {
        // A square grid: 2 - 2cos(pi a / n) + 2 - 2cos(pi b / n), so
        // (1, 0) and (0, 1) coincide, as do (2, 0) and (0, 2).
        let n = 25;
        let g = Graph::grid(&[n, n]).unwrap();
        let path = |a: usize| 2.0 - 2.0 * (std::f64::consts::PI * a as f64 / n as f64).cos();
        let mut exact: Vec<f64> = (0..n)
            .flat_map(|a| (0..n).map(move |b| path(a) + path(b)))
            .collect();
        exact.sort_by(f64::total_cmp);
        let got = smallest_eigenvalues(&g, 7).unwrap();
        assert_eq!(got[0], 0.0);
        for i in 1..7 {
            assert!(
                rel(got[i], exact[i]) < 1e-10,
                "{i}: {} vs {}",
                got[i],
                exact[i]
            );
        }
    }

    #[test]
    fn closed_forms_at_scale() {
        // Path: lambda_k = 2 - 2cos(pi k / n); ring: 2 - 2cos(2 pi k / n).
        let n = 20_000;
        let path = smallest_eigenvalues(&Graph::path(n).unwrap(), 3).unwrap();
        for k in 1..3 {
            let exact = 2.0 - 2.0 * (std::f64::consts::PI * k as f64 / n as f64).cos();
            assert!(
                rel(path[k], exact) < 1e-8,
                "path {k}: {} vs {exact}",
                path[k]
            );
        }
        let ring = Graph::ring(n, 1).unwrap();
        let l2 = smallest_eigenvalues(&ring, 3).unwrap();
        let exact = 2.0 - 2.0 * (2.0 * std::f64::consts::PI / n as f64).cos();
        assert!(
            rel(l2[1], exact) < 1e-8 && rel(l2[2], exact) < 1e-8,
            "{l2:?} vs {exact}"
        );
        let top = lambda_max(&ring).unwrap();
        assert!(rel(top, 4.0) < 1e-10, "{top}");
    }

    #[test]
    fn directed_left_null_vectors_by_lu() {
        let n = 2000;
        let mut edges: Vec<_> = (0..n).map(|i| (i, (i + 1) % n, 1.0)).collect();
        let mut draw = Draw::new(5);
        for _ in 0..n / 4 {
            let (i, j) = (draw.below(n), draw.below(n));
            if i != j && j != (i + 1) % n {
                edges.push((i, j, draw.uniform_in(0.5, 2.0)));
            }
        }
        edges.sort_by_key(|e| (e.0, e.1));
        edges.dedup_by_key(|e| (e.0, e.1));
        let g = Graph::from_edges(n, &edges, true).unwrap();
        let p = left_null_vector_lu(&g).unwrap().expect("a sparse LU");
        // The dense solve: L^T with its last row replaced by sum p = 1.
        let mut m = g.laplacian_dense().unwrap().transpose();
        m.row_mut(n - 1).fill(1.0);
        let mut b = nalgebra::DVector::zeros(n);
        b[n - 1] = 1.0;
        let dense = m.lu().solve(&b).unwrap();
        for (s, d) in p.iter().zip(dense.iter()) {
            assert!(rel(*s, *d) < 1e-10, "{s} vs dense {d}");
        }
        assert!(left_residual(&g, &p) < 1e-12);
        assert!(p.iter().all(|&v| v > 0.0));
        assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    }
}

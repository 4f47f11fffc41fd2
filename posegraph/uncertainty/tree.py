"""Marginal covariances from GTSAM's Bayes tree: every variable's in one pass from the roots down.

Each clique of a ``gtsam.GaussianBayesTree`` holds the conditional
``R x_F + S x_S = d`` of its frontal variables ``F`` given its separator ``S``
(whitened: unit noise).  Given the joint covariance ``Sigma_SS`` of the
separator, the clique's joint follows exactly:

    G = R^-1 S,   Sigma_FS = -G Sigma_SS,   Sigma_FF = R^-1 R^-T + G Sigma_SS G^T.

A child's separator lies in its parent's clique (the running intersection
property), so one walk from the roots down, carrying each clique's joint to its
children, yields the marginal of every variable at the cost of a few dense
products per clique.  GTSAM's ``marginalCovariance(key)`` answers one key at a
time through the separator "shortcuts" instead (sphere2500: 4.6 s for all keys
against 0.16 s here; see ``docs/covariances.md``).

The pass runs with numpy's OpenBLAS held to one thread (``one_blas_thread``): its
products are small and many, and OpenBLAS's threads spin while they wait, so on
a busy 2-core machine two threads made the pass 6-37x slower (smallGrid3D 0.22 s
against 6 ms); idle, they gain 0-20% (docs/covariances.md).
"""

from __future__ import annotations

import contextlib

import gtsam
import numpy as np

__all__ = ["all_marginals", "joint_marginal", "one_blas_thread"]


def one_blas_thread() -> contextlib.AbstractContextManager:
    """numpy's BLAS on one thread inside the block (threadpoolctl), as many as before after it.
    Process-wide while it lasts."""
    from threadpoolctl import threadpool_limits

    return threadpool_limits(limits=1, user_api="blas")


def _clique_joint(
    conditional: gtsam.GaussianConditional,
    parent: tuple[np.ndarray, np.ndarray] | None,
    parent_cov: np.ndarray | None,
    dim: int,
) -> tuple[np.ndarray, np.ndarray, int]:
    """(keys, joint covariance of the clique's keys (frontals first), number of frontals)."""
    model = conditional.get_model()
    if model is not None and not np.allclose(model.sigmas(), 1.0):
        raise ValueError("the Bayes tree's conditionals must be whitened (unit noise models)")
    keys = np.asarray(conditional.keys(), dtype=np.intp)
    r = conditional.R()
    f = r.shape[1]
    nf = f // dim
    if keys.size == nf:  # a root: no separator
        r_inv = np.linalg.inv(r)
        return keys, r_inv @ r_inv.T, nf
    sorted_keys, order = parent
    pos = order[np.searchsorted(sorted_keys, keys[nf:])]
    idx = (dim * pos[:, None] + np.arange(dim)).ravel()
    sss = parent_cov.take(idx, axis=0).take(idx, axis=1)
    x = np.linalg.solve(r, np.concatenate([np.eye(f), conditional.S()], axis=1))
    r_inv, g = x[:, :f], x[:, f:]
    cross = g @ sss
    cross *= -1.0
    cov = np.empty((keys.size * dim, keys.size * dim))
    cov[:f, :f] = r_inv @ r_inv.T - cross @ g.T
    cov[:f, f:] = cross
    cov[f:, :f] = cross.T
    cov[f:, f:] = sss
    return keys, cov, nf


def all_marginals(tree: gtsam.GaussianBayesTree, count: int, dim: int) -> np.ndarray:
    """(count, dim, dim) marginal covariances of the variables 0 .. count-1 of a Bayes tree whose
    variables all have dimension ``dim``, in the linear system's own coordinates (symmetric)."""
    out = np.zeros((count, dim, dim))
    stack = [(root, None, None) for root in tree.roots()]
    with one_blas_thread():
        while stack:
            clique, parent, parent_cov = stack.pop()
            keys, cov, nf = _clique_joint(clique.conditional(), parent, parent_cov, dim)
            frontal = cov[: nf * dim, : nf * dim].reshape(nf, dim, nf, dim)
            out[keys[:nf]] = np.einsum("iaib->iab", frontal)
            children = clique.nrChildren()
            if children:
                order = np.argsort(keys)
                lookup = (keys[order], order)
                stack.extend((clique[c], lookup, cov) for c in range(children))
    return 0.5 * (out + np.swapaxes(out, 1, 2))


def joint_marginal(tree: gtsam.GaussianBayesTree, a: int, b: int, dim: int) -> np.ndarray:
    """(2 dim, 2 dim) joint covariance of variables a and b (a first), GTSAM's
    ``jointMarginalCovariance``; a == b gives the marginal twice, fully correlated."""
    if a == b:
        sigma = tree.marginalCovariance(a)
        return np.block([[sigma, sigma], [sigma, sigma]])
    joint = tree.jointMarginalCovariance([a, b])
    out = np.block([[joint.at(a, a), joint.at(a, b)], [joint.at(b, a), joint.at(b, b)]])
    return 0.5 * (out + out.T)

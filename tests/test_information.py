"""Reading broken information matrices: the documented rules of each mode, checked from their definitions."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from posegraph.graph import information as inf
from posegraph.graph.synthetic import break_information, make_graph


def random_symmetric(rng: np.random.Generator, m: int, k: int, negative: int) -> np.ndarray:
    """(m, k, k) symmetric matrices with ``negative`` negative eigenvalues, spread over 6 decades."""
    q, _ = np.linalg.qr(rng.normal(size=(m, k, k)))
    lam = 10.0 ** rng.uniform(-3, 3, size=(m, k))
    lam[:, :negative] *= -1
    return (q * lam[:, None, :]) @ np.swapaxes(q, 1, 2)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), k=st.sampled_from([3, 6]), negative=st.integers(0, 2))
def test_clip_raises_each_low_eigenvalue_to_the_floor_and_keeps_the_eigenvectors(seed, k, negative) -> None:
    info = random_symmetric(np.random.default_rng(seed), 8, k, negative)
    out = inf.clip(info)
    lam, vec = np.linalg.eigh(info)
    floor = inf.FLOOR * lam[:, -1]
    broken = lam[:, 0] <= 0  # these random matrices are far from the boundary: not definite <=> lambda_min < 0
    for r in np.flatnonzero(broken):  # the rule, eigenpair by eigenpair: out v = max(lambda, floor) v
        scale = np.abs(lam[r]).max()  # the matrix norm: rounding is relative to it
        want = np.maximum(lam[r], floor[r])
        np.testing.assert_allclose(out[r] @ vec[r], vec[r] * want, rtol=0, atol=1e-12 * scale)
        np.testing.assert_allclose(out[r], out[r].T, rtol=0, atol=1e-12 * scale)
    assert np.array_equal(out[~broken], info[~broken])  # positive definite ones: untouched, bit for bit


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_clip_is_the_nearest_matrix_with_the_floor(seed) -> None:
    """No symmetric matrix with every eigenvalue at or above the floor is nearer (Frobenius)."""
    rng = np.random.default_rng(seed)
    info = random_symmetric(rng, 1, 6, 2)[0]
    out = inf.clip(info[None])[0]
    floor = inf.FLOOR * np.linalg.eigvalsh(info)[-1]
    best = np.linalg.norm(out - info)
    for _ in range(50):
        trial = out + 0.3 * best * rng.normal(size=(6, 6))
        trial = 0.5 * (trial + trial.T)
        lam, vec = np.linalg.eigh(trial)
        trial = (vec * np.maximum(lam, floor)) @ vec.T  # any admissible matrix
        assert np.linalg.norm(trial - info) >= best * (1 - 1e-12)


def test_diagnosis_classes() -> None:
    info = np.stack([np.diag([1.0, 2, 3, 4, 5, 6])] * 5)
    info[1, 2, 3] = info[1, 3, 2] = 10.0  # indefinite
    info[2, 5, 5] = 0.0  # singular
    info[3, 5, 5] = 1e-12  # positive definite, however ill-conditioned (parking-garage has three): fine
    info[4] = 0.0  # no information at all
    d = inf.diagnose(info)
    assert d.indefinite.tolist() == [1] and d.singular.tolist() == [2] and d.empty.tolist() == [4]
    assert d.broken.tolist() == [1, 2] and not d.ok
    assert np.array_equal(inf.clip(info[3:4]), info[3:4])
    assert inf.diagnose(info[:1]).ok


def test_block_diagonal_and_isotropic_follow_their_definitions() -> None:
    rng = np.random.default_rng(3)
    info = random_symmetric(rng, 10, 6, 0)
    info[:4] = random_symmetric(rng, 4, 6, 1)  # some indefinite
    blocks = inf.block_diagonal(info)
    assert np.all(blocks[:, :3, 3:] == 0) and np.all(blocks[:, 3:, :3] == 0)
    np.testing.assert_array_equal(blocks[:, :3, :3], inf.clip(info[:, :3, :3]))
    np.testing.assert_array_equal(blocks[:, 3:, 3:], inf.clip(info[:, 3:, 3:]))
    iso = inf.isotropic(info)
    for r in range(len(info)):
        for lo, hi in ((0, 3), (3, 6)):
            precision = 3.0 / np.trace(np.linalg.inv(blocks[r, lo:hi, lo:hi]))
            np.testing.assert_allclose(iso[r, lo:hi, lo:hi], precision * np.eye(3), rtol=1e-12, atol=0)
    assert np.all(iso[:, :3, 3:] == 0)
    two_d = inf.isotropic(random_symmetric(rng, 3, 3, 0))
    assert np.allclose(two_d[:, 2, :2], 0) and np.allclose(two_d[:, 0, 0], two_d[:, 1, 1])


def test_repair_reports_what_it_changed_and_strict_changes_nothing() -> None:
    graph = break_information(make_graph("sphere", 120, seed=2).graph, fraction=1 / 3, seed=4)
    broken = inf.diagnose(graph.information)
    assert broken.indefinite.size == round(graph.num_edges / 3)
    out, changed = inf.repair(graph.information, "clip")
    assert np.array_equal(changed, broken.broken) and inf.diagnose(out).ok
    same, none = inf.repair(graph.information, "strict")
    assert none.size == 0 and same is not None and np.array_equal(same, graph.information)
    out, changed = inf.repair(graph.information, "isotropic")
    assert inf.diagnose(out).ok and np.isin(broken.broken, changed).all()
    assert np.all(out[:, :3, 3:] == 0) and np.allclose(out[:, 0, 0], out[:, 2, 2], rtol=1e-15)
    with pytest.raises(ValueError, match="unknown"):
        inf.repair(graph.information, "nearest")


def test_the_cause_names_the_cross_terms() -> None:
    graph = break_information(make_graph("grid", 125, seed=1).graph)
    d = inf.diagnose(graph.information)
    assert sorted(inf.cross_term_causes(graph.information[d.indefinite], most=2)) == [("z", "pitch"), ("z", "roll")]

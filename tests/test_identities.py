"""Every line of the SO(3)/SE(3) identity sheet, checked through posegraph.identities."""

from __future__ import annotations

import math
import re
import subprocess
import sys
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from posegraph import identities as ids
from posegraph.identities._coefficients import _AD1, _AD2, _AD3, _AD4, _JAC_COEFFS, _coefficient
from posegraph.identities._linalg import _QUAD, _eq, _errors_eq
from posegraph.identities._registry import SheetSection, by_id, records
from posegraph.identities._samples import _unit
from posegraph.lie import se3, series, so3

SHEET = Path(__file__).resolve().parent / "data" / "so3-se3-identities.txt"  # a copy of the sheet, as distributed
SHARED_SHEET = Path(__file__).resolve().parents[1].parent / "shared" / "reference" / "so3-se3-identities.txt"

RECORDS = ids.REGISTRY
CORRECTED = [r for r in RECORDS if r.correction is not None]
APPROXIMATIONS = [r for r in RECORDS if r.kind == "approximation"]
SLOW = {"so3.jacobian.interp", "se3.interp.jacobian"}  # the F_n(alpha) series, ~0.5 s each


def _rid(r: ids.Identity) -> str:
    return r.id


# --------------------------------------------------------------------------- each line holds


@pytest.mark.parametrize("record", RECORDS, ids=_rid)
def test_line_holds(record: ids.Identity) -> None:
    result = ids.evaluate(record, seed=0)
    assert result.passed, f"{record.id}: residual {result.max_residual:.3e} > {record.tolerance:.0e} ({record.claim})"


# --------------------------------------------------------------------------- corrections are real


@pytest.mark.parametrize("record", CORRECTED, ids=_rid)
def test_printed_form_fails(record: ids.Identity) -> None:
    assert record.why and record.printed_check is not None
    residual = record.printed_check(np.random.default_rng(0))
    assert residual > 1e-3, f"{record.id}: the printed form holds (residual {residual:.3e}); no correction needed"


def test_corrections_found() -> None:
    assert {r.id for r in CORRECTED} == {
        "so3.algebra.uvv",
        "se3.algebra.quintic",
        "se3.algebra.commutator_hat",
        "se3.algebra.commutator_curlyhat",
        "se3.algebra.commutator_nested_hat",
        "se3.algebra.commutator_nested_curlyhat",
        "se3.group.odot_gram",
        "se3.jacobian.definition",
        "se3.jacobian.closed_form",
        "se3.jacobian.approx",
        "se3.jacobian.inverse_series",
        "se3.jacobian.inverse_approx",
        "se3.interp.jacobian",
    }


def test_ill_typed_printed_forms_are_reported_as_such() -> None:
    finite = {"so3.algebra.uvv", "se3.algebra.quintic", "se3.jacobian.closed_form"}
    for r in CORRECTED:
        residual = r.printed_check(np.random.default_rng(0))
        assert math.isfinite(residual) == (r.id in finite), r.id


# --------------------------------------------------------------------------- order of every approximation


@pytest.mark.parametrize("record", APPROXIMATIONS, ids=_rid)
@pytest.mark.parametrize("seed", [0, 1])
def test_approximation_order(record: ids.Identity, seed: int) -> None:
    fit = record.fit(np.random.default_rng(seed))
    assert fit.measured >= fit.samples // 2
    assert abs(fit.worst_exponent - (record.order + 1)) <= ids.ORDER_TOLERANCE, fit


def test_order_fit_rejects_a_wrong_approximation() -> None:
    """exp((phi + dphi)^) ~ exp(dphi^) exp(phi^), the Jacobian dropped, is only of order 0."""
    rng = np.random.default_rng(0)
    phi = rng.uniform(0.5, 3.0, (20, 1)) * _unit(rng, 20)
    d = _unit(rng, 20)
    fit = ids.fit_order(lambda h: _errors_eq(so3.exp(phi + h * d), so3.exp(h * d) @ so3.exp(phi)), order=1)
    assert abs(fit.worst_exponent - 1.0) < 0.05 and fit.deviation > 0.9


def test_order_fit_rejects_a_higher_order_than_claimed() -> None:
    """1 + phi^ + phi^ phi^ / 2 is of order 2, so its error is h^3, not the h^2 of order 1."""
    d = _unit(np.random.default_rng(1), 20)
    fit = ids.fit_order(
        lambda h: _errors_eq(so3.exp(h * d), np.eye(3) + so3.hat(h * d) + 0.5 * so3.hat(h * d) @ so3.hat(h * d)),
        order=1,
    )
    assert abs(fit.worst_exponent - 3.0) < 0.05 and fit.deviation > 0.9


def test_order_fit_needs_measurable_samples() -> None:
    fit = ids.fit_order(lambda h: np.zeros(10), order=1)
    assert fit.deviation == math.inf and fit.measured == 0


# --------------------------------------------------------------------------- the registry covers the sheet

EXPECTED_PER_SECTION = {
    # u^ = [..]^ ; (au + bv)^ ; u^T = -u^ ; u^ v = -v^ u ; u^ u = 0 ; (Wu)^ ; u^ v^ ; u^ W v^ (3 printed lines) ;
    # u^ v^ u^ ; (u^)^3 + (u^T u) u^ ; u^ v^ v^ - v^ v^ u^ ; [u^, v^] ; n nested brackets
    ids.SO3_ALGEBRA: 13,
    # C = exp = sum ; closed form ; ~ 1 + phi^ ; C^-1 = C^T = sum (2: identity + ~ 1 - phi^) ; phi = phi a ; a^T a = 1 ;
    # C^T C = 1 = C C^T ; tr C ; det C ; C a = a ; C phi = phi ; C a^ = a^ C ; C phi^ = phi^ C ; (Cu)^ ; exp((Cu)^)
    ids.SO3_GROUP: 16,
    # J = int = sum ; closed form ; ~ 1 + phi^/2 ; J^-1 = sum B_n ; closed form ; ~ 1 - phi^/2 ; exp((phi + dphi)^) ~ ;
    # C = 1 + phi^ J ; J(phi) = C J(-phi) ; (exp(dphi^) C)^alpha ~ ; A(alpha, phi) = .. = sum F_n ; the legend line
    ids.SO3_JACOBIAN: 12,
    # x^ ; x^curly ; (ax + by)^ ; (ax + by)^curly ; x^c y = -y^c x ; x^c x = 0 ; quartic ; quintic ; [x^, y^] ;
    # [x^c, y^c] ; nested ^ ; nested curly ; p^odot ; p^circledcirc ; x^ p = p^odot x ; p^T x^ = x^T p^circledcirc
    ids.SE3_ALGEBRA: 16,
    # xi = [rho, phi] ; T = exp = sum ; closed form ; ~ 1 + xi^ ; T blocks ; xi^c = ad ; curlyT = exp = sum ;
    # closed form (2 printed lines) ; ~ 1 + xi^c ; Ad(T) blocks ; tr(T), det(T) (2) ; Ad(T1 T2) ;
    # T^-1 = exp = sum ~ (2) ; T^-1 blocks ; curlyT^-1 = exp = sum ~ (2) ; curlyT^-1 blocks ; curlyT xi = xi ;
    # T xi^ = xi^ T, curlyT xi^c = xi^c curlyT (2) ; (curlyT x)^, (curlyT x)^c (2) ; exp((curlyT x)^) ;
    # exp((curlyT x)^c) ; (Tp)^odot ; (Tp)^odotT (Tp)^..
    ids.SE3_GROUP: 28,
    # curlyJ = int = sum ; closed form (2 printed lines) ; ~ 1 + xi/2 ; blocks [[J, Q], [0, J]] ;
    # curlyJ^-1 = sum ~ (2) ; curlyJ^-1 blocks ; Q = double sum ; Q closed form (3 printed lines) ;
    # exp((xi + dxi)^) ~ ; exp((xi + dxi)^c) ~ ;
    # curlyT = 1 + xi^c curlyJ ; curlyJ xi^c = xi^c curlyJ ; curlyJ(xi) = curlyT curlyJ(-xi)
    ids.SE3_JACOBIAN: 14,
    # (exp(dxi^) T)^alpha ~ ; curlyA(alpha, xi) = .. = sum F_n
    ids.SE3_INTERPOLATION: 2,
}


def test_registry_counts_per_section() -> None:
    assert Counter(r.section for r in RECORDS) == EXPECTED_PER_SECTION
    assert [s for s in ids.SECTIONS] == list(EXPECTED_PER_SECTION)


def test_registry_ids_unique_and_well_formed() -> None:
    assert len({r.id for r in RECORDS}) == len(RECORDS)
    for r in RECORDS:
        assert re.fullmatch(r"(so3|se3)\.[a-z_]+(\.[a-z_0-9]+)?", r.id), r.id
        assert r.kind in {"identity", "definition", "approximation"}
        assert (r.kind == "approximation") == (r.order is not None)
        assert (r.correction is None) == (r.why is None) == (r.printed_check is None)


SECTION_MODULES = {
    ids.SO3_ALGEBRA: "so3_algebra",
    ids.SO3_GROUP: "so3_group",
    ids.SO3_JACOBIAN: "so3_jacobian",
    ids.SE3_ALGEBRA: "se3_algebra",
    ids.SE3_GROUP: "se3_group",
    ids.SE3_JACOBIAN: "se3_jacobian",
    ids.SE3_INTERPOLATION: "se3_interpolation",
}


def test_every_check_sits_in_the_module_of_its_section() -> None:
    for r in RECORDS:
        declared = r.errors if r.kind == "approximation" else r.check
        assert declared.__module__ == f"posegraph.identities.{SECTION_MODULES[r.section]}", r.id
        assert by_id(r.id) is r


def test_line_refuses_inconsistent_records() -> None:
    line = SheetSection(ids.SO3_ALGEBRA).line
    with pytest.raises(ValueError, match="order"):
        line("so3.algebra.x", kind="approximation", printed="p", claim="c")
    with pytest.raises(ValueError, match="order"):
        line("so3.algebra.x", printed="p", claim="c", order=1)
    with pytest.raises(ValueError, match="correction"):
        line("so3.algebra.x", printed="p", claim="c", correction="true form")
    with pytest.raises(ValueError, match="duplicate"):
        line("so3.algebra.hat", printed="p", claim="c")(lambda rng: 0.0)
    with pytest.raises(ValueError, match="section"):
        SheetSection("SO(4) Lie algebra")
    assert records() == ids.REGISTRY and len(ids.REGISTRY) == 101  # nothing was registered above


def test_imports_without_gtsam() -> None:
    code = (
        "import sys; sys.modules['gtsam'] = None; sys.modules['matplotlib'] = None\n"
        "import posegraph.identities as ids\n"
        "assert 'gtsam' not in [m for m in sys.modules if sys.modules[m] is not None]\n"
        "print(len(ids.REGISTRY), sorted(ids.__all__) == sorted(set(ids.__all__)))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["101", "True"]


def _normal(text: str) -> str:
    return re.sub(r"\s+", " ", text).strip().removesuffix(r"\\").strip()


@pytest.mark.skipif(not SHARED_SHEET.exists(), reason="no shared copy of the sheet next to the repository")
def test_the_bundled_sheet_is_the_shared_one_byte_for_byte() -> None:
    assert SHEET.read_bytes() == SHARED_SHEET.read_bytes()


def test_registry_covers_every_line_of_the_sheet() -> None:
    lines = [_normal(line) for line in SHEET.read_text().splitlines()]
    math_lines = [l for l in lines if "&" in l or l.startswith("$$\\alpha")]
    printed = [[_normal(p) for p in r.printed.split("\n")] for r in RECORDS]
    for parts, r in zip(printed, RECORDS):  # every record quotes the sheet verbatim
        for p in parts:
            assert any(p in l for l in lines), f"{r.id}: not on the sheet: {p[:60]}"
    flat = [p for parts in printed for p in parts]
    for line in math_lines:  # every line of the sheet has a record
        body = line.removeprefix("$$").removesuffix("$$").strip()
        assert any(body in p or p in body for p in flat), f"no record for: {line[:70]}"
    # 100 math lines: 6 continuation lines (u^ W v^: 2, curlyT: 1, curlyJ: 1, Q: 2) and 94 statements;
    # 7 of those hold two records (C^-1, tr/det T, T^-1, curlyT^-1, T xi^ / curlyT xi^c, (curlyT x)^ / ^c, curlyJ^-1)
    assert len(math_lines) == 100
    assert sum(l.startswith("&\\quad") for l in math_lines) == 6
    assert len(RECORDS) == 94 + 7


# --------------------------------------------------------------------------- claims made in the corrections


def test_uvv_left_side_is_symmetric_printed_right_side_skew() -> None:
    rng = np.random.default_rng(0)
    u, v = rng.normal(size=(2, 50, 3)) * 3.0
    uh, vh = so3.hat(u), so3.hat(v)
    lhs = uh @ vh @ vh - vh @ vh @ uh
    rhs = so3.hat(np.einsum("nij,nj->ni", vh, np.einsum("nij,nj->ni", uh, v)))
    assert np.allclose(lhs, np.swapaxes(lhs, -1, -2), atol=1e-12)
    assert np.allclose(rhs, -np.swapaxes(rhs, -1, -2), atol=1e-12)


@given(
    u=st.lists(st.floats(-10, 10), min_size=3, max_size=3),
    v=st.lists(st.floats(-10, 10), min_size=3, max_size=3),
)
@settings(max_examples=50, deadline=None)
def test_quintic_4x4_leaves_the_predicted_remainder(u: list[float], v: list[float]) -> None:
    """With the 4x4 wedge, (x^)^5 + 2 v^T v (x^)^3 + (v^T v)^2 x^ = v^T v [[0, (v^T u) v], [0^T, 0]]."""
    x = np.array(u + v)
    xh = se3.hat(x)
    vv = float(np.dot(v, v))
    mp = np.linalg.matrix_power
    got = mp(xh, 5) + 2 * vv * mp(xh, 3) + vv**2 * xh
    want = np.zeros((4, 4))
    want[:3, 3] = vv * float(np.dot(v, u)) * np.array(v)
    scale = max(1.0, np.linalg.norm(mp(xh, 5)), vv**2 * np.linalg.norm(xh))
    assert np.linalg.norm(got - want) <= 1e-12 * scale


def _twists(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    phi = rng.uniform(1e-3, np.pi - 1e-3, (n, 1)) * _unit(rng, n)
    return np.concatenate([rng.uniform(0, 10, (n, 1)) * _unit(rng, n), phi], axis=-1)


def test_4x4_counterparts_named_in_the_corrections() -> None:
    """The 4x4 sums the misprinted SE(3) Jacobian lines actually describe, and the 4x4 closed form."""
    xi = _twists(40, 2)
    t = np.linalg.norm(xi[:, 3:], axis=-1)[:, None, None]
    xh = se3.hat(xi)
    j4 = series.jacobian_series(xh, 60)
    integral = sum(w * series.exp_series(a * xh, 60) for a, w in _QUAD)
    assert np.abs(integral - j4).max() < 1e-13 * np.abs(j4).max()
    c2, c3 = (t - np.sin(t)) / t**3, (t**2 + 2 * np.cos(t) - 2) / (2 * t**4)
    closed = np.eye(4) + 0.5 * xh + c2 * xh @ xh + c3 * xh @ xh @ xh
    assert np.abs(closed - j4).max() < 1e-11 * np.abs(j4).max()
    assert np.abs(np.linalg.inv(j4) - series.jacobian_inv_series(xh, 90)).max() < 1e-12 * np.abs(j4).max()


# --------------------------------------------------------------------------- random seeds and inputs


@given(seed=st.integers(min_value=0, max_value=2**63 - 1))
@settings(max_examples=6, deadline=None)
def test_every_fast_line_holds_for_random_seeds(seed: int) -> None:
    for record in RECORDS:
        if record.id in SLOW:
            continue
        value = record.check(np.random.default_rng(seed))
        assert value <= record.tolerance, f"{record.id} at seed {seed}: {value:.3e}"


@given(
    angle=st.one_of(st.sampled_from([0.0, 1e-12, 1e-8, np.pi - 1e-6]), st.floats(0.0, np.pi)),
    rho=st.floats(0.0, 10.0),
    seed=st.integers(0, 2**32 - 1),
)
@settings(max_examples=40, deadline=None)
def test_printed_coefficients_match_the_series(angle: float, rho: float, seed: int) -> None:
    """The printed curlyT, curlyJ and Q closed forms at single hypothesis-chosen twists."""
    rng = np.random.default_rng(seed)
    xi = np.concatenate([rho * _unit(rng, 1), angle * _unit(rng, 1)], axis=-1)
    t = np.array([angle])
    xc = se3.curlyhat(xi)
    mp = np.linalg.matrix_power

    def poly(coeffs) -> np.ndarray:
        return np.eye(6) + sum(f(t)[:, None, None] * mp(xc, k + 1) for k, f in enumerate(coeffs))

    ad = poly((_AD1, _AD2, _AD3, _AD4))
    jac = poly(_JAC_COEFFS)
    assert _eq(ad, series.exp_series(xc, 60)) < ids.TOLERANCE
    assert _eq(jac, series.jacobian_series(xc, 60)) < ids.TOLERANCE
    assert _eq(se3.left_jacobian(xi), jac) < ids.TOLERANCE


def test_coefficient_rejects_a_singular_printed_coefficient() -> None:
    with pytest.raises(ValueError):
        _coefficient([(1, 0, "cos")], 1, 1)  # cos(t)/t is not finite at 0


# --------------------------------------------------------------------------- run_all and the table


def test_run_all_and_table() -> None:
    results = ids.run_all(seed=0)
    assert [r.id for r in results] == [r.id for r in RECORDS]
    assert all(r.passed for r in results)
    for r in results:
        if r.correction:
            assert r.printed_residual is not None and r.printed_residual > 1e-3
        if r.kind == "approximation":
            assert r.exponent is not None and abs(r.exponent - 2.0) <= ids.ORDER_TOLERANCE
    table = ids.format_table(results)
    lines = table.splitlines()
    for r in results:
        assert any(line.startswith(r.id + " ") for line in lines), r.id
    assert "FAIL" not in table
    assert table.count("misprinted") == len(CORRECTED)
    assert lines[-1] == f"{len(results)}/{len(results)} passed, {len(CORRECTED)} corrected lines"


def test_table_shows_failures() -> None:
    fake = ids.Result("x.y", ids.SO3_ALGEBRA, "p", "true form", 1.0, 1e-12, False, printed_residual=math.inf)
    table = ids.format_table([fake])
    assert "FAIL" in table and "ill-typed" in table and "true form" in table

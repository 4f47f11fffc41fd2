"""The registry of the identity sheet: one :class:`Identity` record per statement, in sheet order.

Each section module declares its lines with the decorator of its section::

    line = SheetSection(SO3_ALGEBRA).line

    @line("so3.algebra.cubic", printed=r"...", claim="(u^)^3 + (u^T u) u^ = 0")
    def _so3_hat_cubic(rng: np.random.Generator) -> float: ...

The decorated function is the record's check: ``check(rng) -> residual``
for an identity or definition, ``errors(rng) -> (h -> per-sample residuals)``
for an approximation (``kind="approximation"``, with its ``order``).  It is
returned unchanged.  :func:`records` lists the records in the order of
:data:`SECTIONS`, and within a section in the order of declaration.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal, TypeVar, cast

import numpy as np

from ._linalg import IllTyped
from ._order import ORDER_TOLERANCE, Errors, OrderFit, fit_order

Check = Callable[[np.random.Generator], float]
"""A record's check: the largest residual over a batch of samples drawn from the generator."""
ErrorsOf = Callable[[np.random.Generator], Errors]
"""An approximation's residuals at size h, for a batch of samples drawn from the generator."""
Kind = Literal["identity", "definition", "approximation"]
F = TypeVar("F", bound=Callable[..., object])

SO3_ALGEBRA = "SO(3) Lie algebra"
SO3_GROUP = "SO(3) Lie group"
SO3_JACOBIAN = "SO(3) Jacobian"
SE3_ALGEBRA = "SE(3) Lie algebra"
SE3_GROUP = "SE(3) Lie group"
SE3_JACOBIAN = "SE(3) Jacobian"
SE3_INTERPOLATION = "SE(3) interpolation"
SECTIONS = (SO3_ALGEBRA, SO3_GROUP, SO3_JACOBIAN, SE3_ALGEBRA, SE3_GROUP, SE3_JACOBIAN, SE3_INTERPOLATION)
"""The sections of the sheet, in sheet order."""

TOLERANCE = 1e-12
"""Largest relative residual accepted for an identity (float64 eps is 2.2e-16)."""


@dataclass(frozen=True)
class Identity:
    """One statement of the sheet and its numerical check."""

    id: str
    section: str
    printed: str  # the sheet's LaTeX, copied (continuation lines joined by newlines)
    claim: str  # the statement checked, in plain text, as read
    kind: str  # "identity" | "definition" | "approximation"
    check: Check
    order: int | None = None  # approximations: the order of the approximation
    errors: ErrorsOf | None = None  # approximations: residuals at size h
    correction: str | None = None  # the true statement when the printed one is false
    why: str | None = None
    printed_check: Check | None = None  # residual of the printed form (inf: ill-typed)
    reading: str | None = None  # how an ambiguous OCR symbol was read
    tolerance: float = TOLERANCE

    def fit(self, rng: np.random.Generator) -> OrderFit:
        """The order fit of an approximation."""
        if self.errors is None or self.order is None:
            raise TypeError(f"{self.id} is not an approximation")
        return fit_order(self.errors(rng), self.order)


@dataclass(frozen=True)
class Result:
    """The outcome of one record's check."""

    id: str
    section: str
    printed: str
    correction: str | None
    max_residual: float  # identities: relative residual; approximations: |exponent - (order + 1)|
    tolerance: float
    passed: bool
    kind: str = "identity"
    order: int | None = None
    exponent: float | None = None  # approximations: the fitted exponent farthest from order + 1
    printed_residual: float | None = None  # records with a correction: the printed form's residual (inf: ill-typed)


_RECORDS: list[Identity] = []
_BY_ID: dict[str, Identity] = {}


def _literal(fn: Check) -> Check:
    """A printed-form check: its residual, or inf when the printed form is ill-typed."""

    def check(rng: np.random.Generator) -> float:
        try:
            return fn(rng)
        except IllTyped:
            return float("inf")

    check.__doc__ = fn.__doc__
    check.__name__ = fn.__name__
    return check


def _order_check(errors: ErrorsOf, order: int) -> Check:
    """An approximation's check: the deviation of its fitted error exponent from order + 1."""

    def check(rng: np.random.Generator) -> float:
        return fit_order(errors(rng), order).deviation

    check.__name__ = errors.__name__
    return check


@dataclass(frozen=True)
class SheetSection:
    """One section of the sheet; its :meth:`line` decorator registers that section's records."""

    title: str

    def __post_init__(self) -> None:
        if self.title not in SECTIONS:
            raise ValueError(f"not a section of the sheet: {self.title!r}")

    def line(
        self,
        identity_id: str,
        /,
        *,
        printed: str,
        claim: str,
        kind: Kind = "identity",
        order: int | None = None,
        correction: str | None = None,
        why: str | None = None,
        printed_check: Check | None = None,
        reading: str | None = None,
    ) -> Callable[[F], F]:
        """Register the decorated function as the check of sheet line ``identity_id`` (see the module docstring).

        ``printed`` is the sheet's LaTeX verbatim, ``claim`` the statement checked in plain text.
        A false printed line carries all of ``correction`` (the true statement, which the check
        verifies), ``why`` and ``printed_check`` (the printed form's residual; ill-typed -> inf).
        """
        if (kind == "approximation") != (order is not None):
            raise ValueError(f"{identity_id}: an approximation, and only an approximation, has an order")
        if not (correction is None) == (why is None) == (printed_check is None):
            raise ValueError(f"{identity_id}: a correction needs its why and its printed_check")

        def register(fn: F) -> F:
            if identity_id in _BY_ID:
                raise ValueError(f"duplicate identity id {identity_id}")
            if order is None:
                check, errors, tolerance = cast(Check, fn), None, TOLERANCE
            else:
                errors = cast(ErrorsOf, fn)
                check, tolerance = _order_check(errors, order), ORDER_TOLERANCE
            record = Identity(
                identity_id,
                self.title,
                printed,
                claim,
                kind,
                check,
                order=order,
                errors=errors,
                correction=correction,
                why=why,
                printed_check=None if printed_check is None else _literal(printed_check),
                reading=reading,
                tolerance=tolerance,
            )
            _RECORDS.append(record)
            _BY_ID[identity_id] = record
            return fn

        return register


def records() -> tuple[Identity, ...]:
    """Every registered record, in sheet order (by section, then in the order of declaration)."""
    return tuple(sorted(_RECORDS, key=lambda r: SECTIONS.index(r.section)))


def by_id(identity_id: str) -> Identity:
    """The registry record with this id."""
    return _BY_ID[identity_id]

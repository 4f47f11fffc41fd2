"""The SO(3)/SE(3) identity sheet, line by line, as a registry of numerical checks.

Every line of the sheet (Barfoot, *State Estimation for Robotics*, identities
and approximations; the tests hold a copy of it) is one
:class:`Identity` record, or two when a printed line holds two statements
(``T xi^ = xi^ T, curlyT xi^curly = xi^curly curlyT``) or a chain that ends in
an approximation (``C^-1 = C^T = sum ... ~ 1 - phi^``).  Each record is
declared next to its check, with the ``line`` decorator of its section, in one
module per section of the sheet: ``so3_algebra``, ``so3_group``,
``so3_jacobian`` (with the legend), ``se3_algebra``, ``se3_group``,
``se3_jacobian``, ``se3_interpolation``.

A record's ``check(rng)`` evaluates both sides over a batch of samples that
always includes angles 0, 1e-12, 1e-8, near-pi angles (pi - 1e-6) and
translations up to |rho| = 10, and returns the largest residual
``||lhs - rhs||_F / max(1, norms of all terms)``.  The printed closed forms are
evaluated from their printed coefficients (a Taylor series of the printed
expression below 1.5 rad, the expression itself above), and compared with the
sheet's series (``posegraph.lie.series``) and with ``posegraph.lie``.

An approximation ``A ~ B`` of order k is checked by its order: the residual at
perturbation size h must fall like h^(k+1).  Its check returns the largest
deviation of the fitted log-log slope (h = 1e-2 .. 1e-5) from k + 1.

A printed line that is false carries ``correction`` (the true statement, which
is what ``check`` verifies), ``why``, and ``printed_check``, the residual of the
line as printed (``inf`` when the printed line is ill-typed, e.g. a 6x6 matrix
said to equal a 4x4 one).

numpy and ``posegraph.lie`` (plus the table printer ``posegraph.io.tables``);
no GTSAM.  Entry points: :data:`REGISTRY`, :func:`run_all`, :func:`format_table`.
"""

from __future__ import annotations

# Importing a section module registers its lines.
from . import se3_algebra, se3_group, se3_interpolation, se3_jacobian, so3_algebra, so3_group, so3_jacobian  # noqa: F401
from ._order import ORDER_TOLERANCE, fit_order
from ._registry import (
    SE3_ALGEBRA,
    SE3_GROUP,
    SE3_INTERPOLATION,
    SE3_JACOBIAN,
    SECTIONS,
    SO3_ALGEBRA,
    SO3_GROUP,
    SO3_JACOBIAN,
    TOLERANCE,
    Identity,
    Result,
    records,
)
from ._report import evaluate, format_table, run_all

__all__ = [
    "SO3_ALGEBRA",
    "SO3_GROUP",
    "SO3_JACOBIAN",
    "SE3_ALGEBRA",
    "SE3_GROUP",
    "SE3_JACOBIAN",
    "SE3_INTERPOLATION",
    "SECTIONS",
    "TOLERANCE",
    "ORDER_TOLERANCE",
    "Identity",
    "Result",
    "REGISTRY",
    "evaluate",
    "fit_order",
    "run_all",
    "format_table",
]

REGISTRY: tuple[Identity, ...] = records()
"""Every record of the sheet, in sheet order."""

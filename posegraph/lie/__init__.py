"""Lie groups SO(3) and SE(3) in the conventions of Barfoot's identity sheet (numpy only).

``so3`` and ``se3`` hold the closed forms, ``series`` the sheet's series forms,
``charts`` the moves to and from GTSAM's chart, ``rotations`` the other
parametrisations (quaternions, roll-pitch-yaw, SE(2)) and homogeneous-matrix
helpers, ``numerical`` central differences.  Twists are ``xi = [rho, phi]``;
perturbations are on the left.  ``reference`` (mpmath, 50+ digits) and
``accuracy`` are imported on demand.
"""

from . import charts, numerical, rotations, se3, series, so3

__all__ = ["so3", "se3", "series", "charts", "rotations", "numerical"]

"""Noise levels of a trajectory, estimated from the data: measurement sigmas and motion-prior PSDs.

Measurement noise (``sigma_trans`` m, ``sigma_rot`` rad) comes from the
high-frequency part of the input: the third differences of the world-frame
positions and of the integrated body rotation increments
``theta_i = sum_{k<i} log(C_k^T C_{k+1})`` are almost pure noise at 30-200 Hz
(white noise of sigma gives third differences of variance 20 sigma^2; the
motion's share is its jerk times dt^3), and their robust scale
(1.4826 x median absolute deviation) / sqrt(20) is the sigma, per axis, pooled
by RMS over the three axes.  With ``relative`` the increments
``log(Z_k^-1 Z_{k+1})`` are the measurements: their second differences give
the sigma (variance 6 sigma^2).

The motion prior (factors.motion: a body-velocity change across a keyframe
has covariance ``Q (dt_1 + dt_2) / 3``) needs the power spectral density
``Q`` of the body acceleration per body axis ``[rho, phi]``.  It is chosen
per axis by Stein's unbiased risk estimate (SURE) of a linear stand-in for
the smoother: along one axis, smoothing with this prior and measurement
noise sigma is the Whittaker smoother ``(I + lam D^T D)^-1`` (``D`` the second
difference; the first difference of the increments with ``relative``) with
``lam = 3 sigma^2 / (2 Q dt^3)``, applied to the body-frame path of that axis.
The smoother is computed exactly in O(n) per ``lam`` after one FFT: the
orthonormal DCT-II diagonalises the free-ends difference matrix ``L``, with
``D_1^T D_1 = L`` and ``D_2^T D_2 = L^2`` less a rank-two boundary term
(Woodbury).  So is its risk estimate
``|y - H y|^2 - n sigma^2 + 2 sigma^2 tr(H)``, first on frequency bands about
1% wide over a coarse grid of ``Q``, then exactly by golden-section search;
the ``Q`` of least risk, summed over the pieces, wins.  The body-frame paths:

- rotation: ``theta`` above;
- translation: ``x_i = sum_{k<i} C^_k^T (p_{k+1} - p_k)`` with ``C^`` the rotations
  smoothed along ``theta`` with a tenth of the rotation axes' ``lam`` -- a
  lightly smoothed rotation, so that rotation noise does not show up as
  sideways motion (``|p_{k+1} - p_k| x`` the rotation error) and a heavily
  smoothed one does not remove real pitching or rolling from the body path.
  (``posegraph.smoothing.smoother`` later tries the translation PSDs again along
  the smoothed trajectory's own rotations.)

The smoothing time of an axis, ``tau = lam^(1/4) dt`` (the Whittaker
smoother's cut-off period over 2 pi), sets the default keyframe spacing.  Each
PSD is searched at or above the one whose smoothing time is the longest
piece's duration (``psd_floor``: a longer smoothing time changes nothing but
the conditioning; on short or nearly straight pieces the risk is flat below
it and rounding ran the search down to the grid's end, 1e-16, where the
solver stalls on a system too badly conditioned to improve), and kept within
1e-4 of the largest of its group (translation, rotation), which the solver
needs for a well-conditioned system.  Only pieces of at least ``MIN_POSES`` poses take part (the third
differences and the risk estimate need a few samples), each with its longest
prefix of a fast FFT length (2^a 3^b 5^c).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from posegraph.lie import so3

__all__ = [
    "MIN_POSES",
    "SIGMA_FLOOR",
    "Q_RATIO_FLOOR",
    "STAGE1_LAMBDA_FRACTION",
    "NoiseModel",
    "rotation_path",
    "increments",
    "robust_sigma",
    "dct",
    "idct",
    "nice_length",
    "smooth_series",
    "estimate_noise",
    "translation_psd",
    "psd_floor",
    "with_smoothness",
]

MIN_POSES = 8  # the fewest poses of a piece that is smoothed (and takes part in the noise estimate)
SIGMA_FLOOR = 1e-9  # m and rad: below this, noise is taken as this (exact data)
Q_RATIO_FLOOR = 1e-4  # a PSD is at least this times the largest of its group
STAGE1_LAMBDA_FRACTION = 0.1  # rotations used to express translation in the body frame: lam_rot x this
_COARSE_LOG = np.arange(-16.0, 10.01, 0.5)  # log10 of the PSDs tried first
_FINE_STEP = 0.01  # decades: the golden-section search stops at this width
_MAD = 1.482602218505602
_DIFF_VARIANCE = {1: 2.0, 2: 6.0, 3: 20.0}


@dataclass(frozen=True)
class NoiseModel:
    """Noise levels for smoothing.

    Attributes:
        sigma_trans, sigma_rot: measurement noise per axis (m, rad): of each pose, or with
            ``relative`` of each increment between consecutive poses.
        q_psd: (6,) PSD of the body acceleration, order [rho, phi] ((m/s^2)^2/Hz, (rad/s^2)^2/Hz).
        smoothing_time: (6,) seconds, per axis: the time scale below which motion is smoothed away.
        relative: whether the sigmas are of increments.
        estimated: which of 'sigma_trans', 'sigma_rot', 'q_psd' came from the data.
    """

    sigma_trans: float
    sigma_rot: float
    q_psd: np.ndarray
    smoothing_time: np.ndarray
    relative: bool = False
    estimated: tuple[str, ...] = field(default=())

    def to_dict(self) -> dict:
        return {
            "sigma_trans_m": self.sigma_trans,
            "sigma_rot_deg": float(np.degrees(self.sigma_rot)),
            "q_psd": [float(v) for v in self.q_psd],
            "q_psd_order": "[rho_x, rho_y, rho_z, phi_x, phi_y, phi_z] body frame, (m/s^2)^2/Hz and (rad/s^2)^2/Hz",
            "smoothing_time_s": [float(v) for v in self.smoothing_time],
            "relative": self.relative,
            "estimated": list(self.estimated),
        }


def rotation_path(rotations: np.ndarray) -> np.ndarray:
    """theta (n, 3): integrated body-frame rotation increments log(C_k^T C_{k+1}), theta_0 = 0."""
    steps = so3.log(np.swapaxes(rotations[:-1], 1, 2) @ rotations[1:])
    return np.concatenate([np.zeros((1, 3)), np.cumsum(steps, axis=0)])


def increments(poses: np.ndarray) -> np.ndarray:
    """log(Z_k^-1 Z_{k+1}) (n-1, 6), in [rho, phi]."""
    from posegraph.lie import se3

    return se3.log(se3.inverse(poses[:-1]) @ poses[1:])


def robust_sigma(diffs: list[np.ndarray], order: int) -> np.ndarray:
    """Per column: 1.4826 MAD / sqrt(var factor) of order-th differences pooled over pieces (RMS if MAD is 0)."""
    d = np.concatenate([x for x in diffs if x.size], axis=0) if any(x.size for x in diffs) else np.zeros((0, 3))
    if d.shape[0] == 0:
        return np.full(d.shape[1], SIGMA_FLOOR)
    centred = d - np.median(d, axis=0)
    mad = _MAD * np.median(np.abs(centred), axis=0)
    rms = np.sqrt(np.mean(centred**2, axis=0))
    return np.maximum(np.where(mad > 0, mad, rms) / np.sqrt(_DIFF_VARIANCE[order]), SIGMA_FLOOR)


def dct(x: np.ndarray) -> np.ndarray:
    """Orthonormal DCT-II along axis 0 (n, ...) by one FFT of the mirrored series."""
    n = x.shape[0]
    e = np.fft.rfft(np.concatenate([x, x[::-1]], axis=0), axis=0)[:n]
    k = np.arange(n)
    scale = np.where(k == 0, np.sqrt(1.0 / n), np.sqrt(2.0 / n)) * 0.5
    shift = np.exp(-0.5j * np.pi * k / n)
    return (e * (scale * shift).reshape((n,) + (1,) * (x.ndim - 1))).real


def idct(c: np.ndarray) -> np.ndarray:
    """The inverse of ``dct`` (orthonormal DCT-III) along axis 0."""
    n = c.shape[0]
    k = np.arange(n)
    scale = np.where(k == 0, np.sqrt(1.0 / n), np.sqrt(2.0 / n))
    x = np.zeros((2 * n,) + c.shape[1:], dtype=complex)
    x[:n] = c * (scale * np.exp(0.5j * np.pi * k / n)).reshape((n,) + (1,) * (c.ndim - 1))
    return (np.fft.ifft(x, axis=0)[:n] * (2 * n)).real


@dataclass
class _Spectrum:
    """A series prepared for the exact Whittaker smoother ``(I + lam D_m^T D_m)^-1`` (see the module notes).

    With ``L`` the free-ends second-difference (Neumann) matrix, which the
    orthonormal DCT-II diagonalises (eigenvalues ``d_k = 2 - 2 cos(pi k / n)``),
    ``D_1^T D_1 = L`` and ``D_2^T D_2 = L^2 - u u^T - w w^T`` with
    ``u = e_1 - e_0``, ``w = e_{n-1} - e_{n-2}``: order 1 is diagonal in the DCT,
    order 2 a rank-two update of a diagonal (Woodbury): the smoother and its
    risk cost O(n) per weight after one FFT.  For a first, coarse look at the
    risk the frequencies are pooled into bands about 1% wide (within a few
    percent of the exact risk, at a cost independent of n).
    """

    trend: np.ndarray  # (n, k) the straight line (order 2) or constant (order 1) taken out
    coeffs: np.ndarray  # (n, k) DCT of the series less its trend
    d: np.ndarray  # (n,) eigenvalues of L
    u: np.ndarray  # (n,) DCT of e_1 - e_0
    w: np.ndarray  # (n,) DCT of e_{n-1} - e_{n-2}
    prods: dict  # per frequency: 'yy', 'uy', 'wy' (n, k), 'uu', 'uw', 'ww', 'd', 'count' (n,)
    bands: dict  # the same (and 'uu', 'uw', 'ww', 'count', 'd') summed over bands about 1% wide
    n: int
    columns: dict = field(default_factory=dict, repr=False)  # (banded, order, column) -> risk's inputs

    @classmethod
    def of(cls, x: np.ndarray, order: int = 2) -> _Spectrum:
        n = x.shape[0]
        j = np.arange(n, dtype=float)[:, None]
        if order == 2:  # the smoother keeps straight lines: take the best one out (exactly, for the residual)
            jc = j - j.mean()
            slope = (jc * (x - x.mean(axis=0))).sum(axis=0) / (jc * jc).sum()
            trend = x.mean(axis=0) + slope * jc
        else:  # ... and order 1 keeps constants
            trend = np.broadcast_to(x.mean(axis=0), x.shape)
        y = dct(x - trend)
        k = np.arange(n)
        d = 2.0 - 2.0 * np.cos(np.pi * k / n)
        c = np.where(k == 0, np.sqrt(1.0 / n), np.sqrt(2.0 / n))
        u = c * (np.cos(1.5 * np.pi * k / n) - np.cos(0.5 * np.pi * k / n))
        w = c * (np.cos(np.pi * k * (2 * n - 1) / (2 * n)) - np.cos(np.pi * k * (2 * n - 3) / (2 * n)))
        prods = {
            "yy": y * y,
            "uy": u[:, None] * y,
            "wy": w[:, None] * y,
            "uu": u * u,
            "uw": u * w,
            "ww": w * w,
            "d": d,
            "count": np.ones(n),
        }
        edges = np.unique(np.concatenate([[0, 1], np.round(np.geomspace(1, n, 800)).astype(int), [n]]))
        starts = edges[:-1]
        mid = np.sqrt(np.maximum(edges[:-1], 0.5) * np.maximum(edges[1:] - 1, 0.5))
        bands = {key: np.add.reduceat(v, starts, axis=0) for key, v in prods.items()}
        bands.update(
            count=np.diff(edges).astype(float),
            d=np.where(starts == 0, 0.0, 2.0 - 2.0 * np.cos(np.pi * np.minimum(mid, n - 1) / n)),
        )
        return cls(np.array(trend), y, d, u, w, prods, bands, n)

    def risk(self, lam: np.ndarray, sigma: float, order: int, column: int, banded: bool = False) -> np.ndarray:
        """SURE ``|y - H y|^2 - n sigma^2 + 2 sigma^2 tr(H)`` of one column for each lam (g,): (g,).

        Sums by einsum, not BLAS: BLAS threads cost far more than these sums on a busy machine.
        """
        src = self.bands if banded else self.prods
        d, yy, uy, wy = self._inputs(banded, order, column)
        lam = np.asarray(lam, dtype=float)
        g = 1.0 / (1.0 + lam[:, None] * d[None])  # (g, frequencies)
        h = 1.0 - g

        def dot(m, v):
            return np.einsum("gf,f->g", m, v)

        fit = dot(h * h, yy)
        trace = dot(g, src["count"])
        if order == 2:
            uu, uw, ww = src["uu"], src["uw"], src["ww"]
            a11, a12, a22 = 1.0 / lam - dot(g, uu), -dot(g, uw), 1.0 / lam - dot(g, ww)  # S = I/lam - U^T M^-1 U
            det = a11 * a22 - a12 * a12
            t1, t2 = dot(g, uy), dot(g, wy)
            c1, c2 = (a22 * t1 - a12 * t2) / det, (a11 * t2 - a12 * t1) / det
            hg, gg = h * g, g * g
            q11, q12, q22 = dot(gg, uu), dot(gg, uw), dot(gg, ww)
            fit += -2.0 * (c1 * dot(hg, uy) + c2 * dot(hg, wy)) + c1 * c1 * q11 + 2.0 * c1 * c2 * q12 + c2 * c2 * q22
            trace += (a22 * q11 - 2.0 * a12 * q12 + a11 * q22) / det  # tr(S^-1 U^T M^-2 U)
        return fit + 2.0 * sigma**2 * trace - self.n * sigma**2

    def _inputs(self, banded: bool, order: int, column: int) -> tuple[np.ndarray, ...]:
        """(d^order, yy, uy, wy) (f,) of one column for ``risk``, contiguous: made once, kept for the
        golden-section search's many calls."""
        key = (banded, order, column)
        if key not in self.columns:
            src = self.bands if banded else self.prods
            cols = tuple(np.ascontiguousarray(src[name][:, column]) for name in ("yy", "uy", "wy"))
            self.columns[key] = (src["d"] ** order, *cols)
        return self.columns[key]

    def smooth(self, lam: np.ndarray, order: int) -> np.ndarray:
        """The exactly Whittaker-smoothed series (n, k) for lam (k,)."""
        g = 1.0 / (1.0 + lam[None] * (self.d**order)[:, None])  # (n, k)
        coeffs = g * self.coeffs
        if order == 2:
            gu, gw = g * self.u[:, None], g * self.w[:, None]
            s11, s12, s22 = (gu * self.u[:, None]).sum(0), (gu * self.w[:, None]).sum(0), (gw * self.w[:, None]).sum(0)
            a11, a12, a22 = 1.0 / lam - s11, -s12, 1.0 / lam - s22
            det = a11 * a22 - a12 * a12
            t1, t2 = (gu * self.coeffs).sum(0), (gw * self.coeffs).sum(0)
            c1, c2 = (a22 * t1 - a12 * t2) / det, (a11 * t2 - a12 * t1) / det
            coeffs = coeffs + gu * c1 + gw * c2
        return idct(coeffs) + self.trend


def nice_length(n: int, up: bool) -> int:
    """The nearest length 2^a 3^b 5^c at or above (``up``) or at or below n: fast FFTs."""
    best = None
    a = 1
    while a <= 2 * n:
        b = a
        while b <= 2 * n:
            c = b
            while c <= 2 * n:
                if (up and c >= n and (best is None or c < best)) or (not up and c <= n and (best is None or c > best)):
                    best = c
                c *= 5
            b *= 3
        a *= 2
    return int(best)


def smooth_series(x: np.ndarray, lam: np.ndarray, order: int) -> np.ndarray:
    """The Whittaker-smoothed series (n, k), computed on x mirrored out to a fast FFT length
    (exact up to a slight change near the far end)."""
    n = x.shape[0]
    m = nice_length(n, up=True)
    if m > n:
        pad = x[-2::-1][: m - n]
        if pad.shape[0] < m - n:
            pad = np.concatenate([pad, np.repeat(x[:1], m - n - pad.shape[0], axis=0)])
        x = np.concatenate([x, 2 * x[-1] - pad], axis=0)  # point reflection: continues the slope
    return _Spectrum.of(x, order).smooth(lam, order)[:n]


def _lam(q: np.ndarray, sigma: np.ndarray, dt: float) -> np.ndarray:
    return 3.0 * sigma**2 / (2.0 * q * dt**3)


def psd_floor(pieces: list[tuple[np.ndarray, np.ndarray]], sigma: np.ndarray) -> np.ndarray:
    """The least PSD per axis (k,) for measurement sigmas (k,): the one whose smoothing time
    ``lam^(1/4) dt`` is the duration of the longest piece, ``3 sigma^2 dt / (2 T^4)``."""
    floors = [3.0 * sigma**2 * float(np.median(np.diff(t))) / (2.0 * float(t[-1] - t[0]) ** 4) for t, _ in pieces]
    return np.min(floors, axis=0)


def _choose_q(spectra: list[tuple[_Spectrum, float]], sigma: np.ndarray, order: int, floor: np.ndarray) -> np.ndarray:
    """Per column, the PSD of least SURE summed over pieces, at least ``floor`` (``psd_floor``): a coarse
    grid, then golden-section search.  Below the floor the risk is flat (smoother than the data span
    changes nothing) and its rank-two (Woodbury) terms lose all precision, down to NaN: rounding would
    pick the minimum there.  A risk that is not finite counts as infinite."""
    out = np.empty(sigma.size)
    for c in range(sigma.size):

        def total(log_q: np.ndarray, banded: bool = False, c: int = c) -> np.ndarray:
            q = 10.0 ** np.asarray(log_q, dtype=float)
            with np.errstate(all="ignore"):
                risk = sum(spec.risk(_lam(q, sigma[c], dt), sigma[c], order, c, banded) for spec, dt in spectra)
            return np.where(np.isfinite(risk), risk, np.inf)

        low = float(np.log10(floor[c]))
        grid = np.concatenate([[low], _COARSE_LOG[_COARSE_LOG > low]])
        k = int(np.argmin(total(grid, banded=True)))
        lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]
        ratio = (np.sqrt(5.0) - 1.0) / 2.0
        a, b = hi - ratio * (hi - lo), lo + ratio * (hi - lo)
        fa, fb = total(np.array([a, b]))
        while hi - lo > _FINE_STEP:
            if fa < fb:
                hi, b, fb = b, a, fa
                a = hi - ratio * (hi - lo)
                fa = total(np.array([a]))[0]
            else:
                lo, a, fa = a, b, fb
                b = lo + ratio * (hi - lo)
                fb = total(np.array([b]))[0]
        out[c] = 10.0 ** (0.5 * (lo + hi))
    return out


def estimate_noise(
    pieces: list[tuple[np.ndarray, np.ndarray]],
    relative: bool = False,
    sigma_trans: float | None = None,
    sigma_rot: float | None = None,
) -> tuple[NoiseModel, list[np.ndarray | None]]:
    """Noise levels from pieces of trajectory [(t (n,) s, poses (n, 4, 4)), ...] (see the module notes).

    Given sigmas are used as they are; the PSDs are always estimated (each piece's
    longest prefix of a fast FFT length takes part).  Also returns, per piece, a starting
    guess for the solver (n, 4, 4): rotations smoothed along ``theta`` and positions
    smoothed per world axis (None with ``relative``, and for a piece too short to take
    part: fewer than ``MIN_POSES`` poses).  ValueError if no piece has ``MIN_POSES``.
    """
    index = [k for k, (t, _) in enumerate(pieces) if t.size >= MIN_POSES]
    if not index:
        raise ValueError(f"noise estimation needs a piece of at least {MIN_POSES} poses")
    usable = [pieces[k] for k in index]
    cut = [nice_length(t.size, up=False) for t, _ in usable]
    dts = [float(np.median(np.diff(t))) for t, _ in usable]
    estimated = []
    thetas = [rotation_path(z[:, :3, :3]) for _, z in usable]
    incs = [increments(z[:m]) for (_, z), m in zip(usable, cut)] if relative else None
    if sigma_trans is None or sigma_rot is None:
        if relative:
            s_t = robust_sigma([np.diff(u[:, :3], n=2, axis=0) for u in incs], 2)
            s_r = robust_sigma([np.diff(u[:, 3:], n=2, axis=0) for u in incs], 2)
        else:
            s_t = robust_sigma([np.diff(z[:, :3, 3], n=3, axis=0) for _, z in usable], 3)
            s_r = robust_sigma([np.diff(th, n=3, axis=0) for th in thetas], 3)
    if sigma_trans is None:
        sigma_trans = float(np.sqrt(np.mean(s_t**2)))
        estimated.append("sigma_trans")
    if sigma_rot is None:
        sigma_rot = float(np.sqrt(np.mean(s_r**2)))
        estimated.append("sigma_rot")
    sigma_trans = max(float(sigma_trans), SIGMA_FLOOR)
    sigma_rot = max(float(sigma_rot), SIGMA_FLOOR)
    sig_t, sig_r = np.full(3, sigma_trans), np.full(3, sigma_rot)
    floor_t, floor_r = psd_floor(usable, sig_t), psd_floor(usable, sig_r)

    if relative:
        q_r = _choose_q([(_Spectrum.of(u[:, 3:], 1), dt) for u, dt in zip(incs, dts)], sig_r, 1, floor_r)
        q_t = _choose_q([(_Spectrum.of(u[:, :3], 1), dt) for u, dt in zip(incs, dts)], sig_t, 1, floor_t)
    else:
        spectra_r = [(_Spectrum.of(th[:m]), dt) for th, m, dt in zip(thetas, cut, dts)]
        q_r = _choose_q(spectra_r, sig_r, 2, floor_r)
        spectra_t = []
        for (_, z), m, (spec, dt), th in zip(usable, cut, spectra_r, thetas):
            light = spec.smooth(_lam(q_r, sig_r, dt) * STAGE1_LAMBDA_FRACTION, 2)
            c_hat = z[:m, :3, :3] @ so3.exp(light - th[:m])
            steps = np.einsum("nji,nj->ni", c_hat[:-1], np.diff(z[:m, :3, 3], axis=0))
            spectra_t.append((_Spectrum.of(np.concatenate([np.zeros((1, 3)), np.cumsum(steps, axis=0)])), dt))
        q_t = _choose_q(spectra_t, sig_t, 2, floor_t)
    q_t = np.maximum(q_t, Q_RATIO_FLOOR * q_t.max())
    q_r = np.maximum(q_r, Q_RATIO_FLOOR * q_r.max())
    q = np.concatenate([q_t, q_r])
    estimated.append("q_psd")
    dt = float(np.median(np.concatenate([np.diff(t) for t, _ in usable])))
    sigma6 = np.array([sigma_trans] * 3 + [sigma_rot] * 3)
    model = NoiseModel(sigma_trans, sigma_rot, q, _lam(q, sigma6, dt) ** 0.25 * dt, relative, tuple(estimated))

    guesses: list[np.ndarray | None] = [None] * len(pieces)
    if not relative:
        q_world = np.full(3, np.exp(np.mean(np.log(q_t))))
        for k, (_, z), th, dt in zip(index, usable, thetas, dts):
            guess = z.copy()
            guess[:, :3, :3] = z[:, :3, :3] @ so3.exp(smooth_series(th, _lam(q_r, sig_r, dt), 2) - th)
            guess[:, :3, 3] = smooth_series(z[:, :3, 3], _lam(q_world, sig_t, dt), 2)
            guesses[k] = guess
    return model, guesses


def translation_psd(
    pieces: list[tuple[np.ndarray, np.ndarray]], rotations: list[np.ndarray], sigma_trans: float
) -> np.ndarray:
    """Translation PSDs (3,) by SURE along the body-frame paths ``x_i = sum C_k^T (p_{k+1} - p_k)``
    with the given rotations (n, 3, 3) per piece (e.g. smoothed ones), floored as in estimate_noise."""
    sig = np.full(3, max(float(sigma_trans), SIGMA_FLOOR))
    spectra, usable = [], []
    for (t, z), c in zip(pieces, rotations):
        if t.size < MIN_POSES:
            continue
        usable.append((t, z))
        m = nice_length(t.size, up=False)
        steps = np.einsum("nji,nj->ni", c[: m - 1], np.diff(z[:m, :3, 3], axis=0))
        spectra.append(
            (_Spectrum.of(np.concatenate([np.zeros((1, 3)), np.cumsum(steps, axis=0)])), float(np.median(np.diff(t))))
        )
    if not spectra:
        raise ValueError(f"translation_psd needs a piece of at least {MIN_POSES} poses")
    q = _choose_q(spectra, sig, 2, psd_floor(usable, sig))
    return np.maximum(q, Q_RATIO_FLOOR * q.max())


def with_smoothness(model: NoiseModel, smoothness: float) -> NoiseModel:
    """The model with the motion prior ``smoothness`` times as strong (PSDs divided by it)."""
    if smoothness == 1.0:
        return model
    return NoiseModel(
        model.sigma_trans,
        model.sigma_rot,
        model.q_psd / smoothness,
        model.smoothing_time * smoothness**0.25,
        model.relative,
        model.estimated,
    )

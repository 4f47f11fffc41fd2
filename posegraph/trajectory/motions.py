"""Realistic synthetic trajectories with ground truth, deterministic by seed (numpy only).

For the smoothing tests and benchmarks: a ground-truth path ``T_world_body``
sampled at a fixed rate, and noisy copies of it.

- ``handheld``: a camera carried through a room; slow wandering positions
  (metres, below 0.5 Hz), a walking bob (about 1 cm at 1.8 Hz vertical,
  0.9 Hz sideways), a look direction that pans and tilts (tens of degrees,
  below 0.5 Hz) with a small gait sway; speeds around 0.5-1 m/s.
- ``car``: a road vehicle, x forward, z up: a smooth speed profile (3-20 m/s),
  straights and turns of 25-250 m radius joined smoothly, gentle hills; the
  body pitches with the grade and with braking, rolls in the turns (about
  0.5 degrees per m/s^2 of lateral acceleration).

Noise (``add_noise``) is white: ``T = [R exp(n_r^), p + n_t]`` with
``n_t ~ N(0, sigma_trans^2 1)`` in the world frame and ``n_r ~ N(0, sigma_rot^2 1)``
in the body frame, both per axis.
"""

from __future__ import annotations

import numpy as np

from ..lie import so3
from ..lie.rotations import homogeneous, rpy_to_matrix

__all__ = ["handheld", "car", "add_noise", "MOTIONS"]


def _ypr(yaw: np.ndarray, pitch: np.ndarray, roll: np.ndarray) -> np.ndarray:
    """Rz(yaw) Ry(pitch) Rx(roll) (n, 3, 3)."""
    return rpy_to_matrix(np.stack([roll, pitch, yaw], axis=-1))


def _waves(
    rng: np.random.Generator, t: np.ndarray, fmin: float, fmax: float, rms: float, k: int = 6, falloff: float = 1.0
) -> np.ndarray:
    """A sum of k sinusoids, frequencies log-uniform in [fmin, fmax], amplitudes ~ f^-falloff, given RMS."""
    f = np.exp(rng.uniform(np.log(fmin), np.log(fmax), k))
    amp = f**-falloff
    amp *= rms * np.sqrt(2.0) / np.linalg.norm(amp)
    phase = rng.uniform(0, 2 * np.pi, k)
    return np.sin(2 * np.pi * f[None] * t[:, None] + phase[None]) @ amp


def handheld(duration: float = 60.0, rate: float = 100.0, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """A hand-held camera path: timestamps (n,) from 0 and poses T_world_body (n, 4, 4)."""
    rng = np.random.default_rng(seed)
    t = np.arange(round(duration * rate) + 1) / rate
    pos = np.stack(
        [_waves(rng, t, 0.02, 0.3, 1.5), _waves(rng, t, 0.02, 0.3, 1.5), _waves(rng, t, 0.03, 0.4, 0.15) + 1.5], axis=1
    )
    gait = 2 * np.pi * 1.8 * t + rng.uniform(0, 2 * np.pi)
    pos[:, 2] += 0.01 * np.sin(gait)
    pos[:, 0] += 0.008 * np.sin(0.5 * gait)
    yaw = _waves(rng, t, 0.02, 0.3, 0.8)
    pitch = _waves(rng, t, 0.05, 0.5, 0.12) + 0.01 * np.sin(gait + 0.7)
    roll = _waves(rng, t, 0.05, 0.5, 0.05) + 0.01 * np.sin(0.5 * gait + 0.3)
    return t, homogeneous(_ypr(yaw, pitch, roll), pos)


def _smooth_bumps(
    rng: np.random.Generator,
    t: np.ndarray,
    mean_gap: float,
    width: tuple[float, float],
    height: tuple[float, float],
    signed: bool,
) -> np.ndarray:
    """A sum of raised-cosine bumps at random times: smooth (C1) profiles of turns or speed changes."""
    out = np.zeros_like(t)
    start = rng.uniform(0, mean_gap)
    while start < t[-1]:
        w = rng.uniform(*width)
        h = rng.uniform(*height) * (rng.choice([-1.0, 1.0]) if signed else 1.0)
        inside = (t >= start) & (t <= start + w)
        out[inside] += h * 0.5 * (1 - np.cos(2 * np.pi * (t[inside] - start) / w))
        start += w + rng.exponential(mean_gap)
    return out


def _low_pass(x: np.ndarray, width: float) -> np.ndarray:
    """Columns of x (n, k) convolved with a unit Gaussian of ``width`` samples (edges held), by FFT."""
    pad = int(4 * width) + 1
    xp = np.concatenate([np.repeat(x[:1], pad, 0), x, np.repeat(x[-1:], pad, 0)])
    m = xp.shape[0]
    freq = np.fft.rfftfreq(m)
    gain = np.exp(-0.5 * (2 * np.pi * freq * width) ** 2)
    return np.fft.irfft(np.fft.rfft(xp, axis=0) * gain[:, None], n=m, axis=0)[pad:-pad]


def car(duration: float = 120.0, rate: float = 50.0, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """A car path: timestamps (n,) from 0 and poses T_world_body (n, 4, 4), x forward, z up."""
    rng = np.random.default_rng(seed)
    over = 8  # integrate on a finer grid, then sample
    n = round(duration * rate) + 1
    tf = np.arange((n - 1) * over + 1) / (rate * over)
    dt = 1.0 / (rate * over)
    speed = 11.0 + _waves(rng, tf, 0.005, 0.05, 3.0, k=4) - _smooth_bumps(rng, tf, 25.0, (4, 10), (2, 6), False)
    speed = 3.0 + np.logaddexp(0.0, speed - 3.0)  # a smooth floor at about 3 m/s
    curvature = _smooth_bumps(rng, tf, 6.0, (3, 12), (1 / 250, 1 / 25), True)
    yaw = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] * curvature[1:] + speed[:-1] * curvature[:-1]) * dt)])
    s = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * dt)])
    k_hill = 2 * np.pi / rng.uniform(150, 400)
    grade = 0.03 * np.sin(k_hill * s + rng.uniform(0, 2 * np.pi))  # slope angle (rad), up to ~1.7 degrees
    vel = speed[:, None] * np.stack([np.cos(yaw) * np.cos(grade), np.sin(yaw) * np.cos(grade), np.sin(grade)], 1)
    pos = np.concatenate([np.zeros((1, 3)), np.cumsum(0.5 * (vel[1:] + vel[:-1]) * dt, axis=0)])
    accel = np.gradient(speed, dt)
    lateral = speed**2 * curvature
    deg = np.pi / 180
    suspension = _low_pass(np.stack([0.4 * deg * accel, 0.5 * deg * lateral], axis=1), 0.25 * rate * over)
    pitch = -grade + suspension[:, 0]  # nose dips when braking (accel < 0)
    roll = suspension[:, 1]  # body leans out of the turn
    rotations = _ypr(yaw, pitch, roll)
    keep = np.arange(n) * over
    return tf[keep], homogeneous(rotations[keep], pos[keep])


MOTIONS = {"handheld": handheld, "car": car}


def add_noise(poses: np.ndarray, sigma_trans: float, sigma_rot: float, seed: int = 0) -> np.ndarray:
    """Noisy copies (n, 4, 4): world-frame translation noise, body-frame rotation noise (per-axis sigmas)."""
    rng = np.random.default_rng(seed)
    n = poses.shape[0]
    out = poses.copy()
    out[:, :3, :3] = poses[:, :3, :3] @ so3.exp(rng.normal(0.0, sigma_rot, (n, 3)))
    out[:, :3, 3] += rng.normal(0.0, sigma_trans, (n, 3))
    return out

"""posegraph.smoothing: interpolation at and between keyframes, keyframes and pieces, the noise estimate
(exact Whittaker smoother and SURE against dense algebra), and smoothing itself: errors go down,
clean trajectories stay clean, gaps are not bridged, relative measurements, resampling, settings."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import posegraph.smoothing
from posegraph.errors import InputError, InputWarning
from posegraph.io.trajectory import Trajectory, format_trajectory, parse_trajectory
from posegraph.lie import rotations as rot
from posegraph.lie import se3, so3
from posegraph.smoothing import (
    MIN_POSES,
    SmoothOptions,
    interpolate_keyframes,
    keyframe_times,
    segments,
    smooth,
    split_pieces,
)
from posegraph.smoothing import noise as nz
from posegraph.trajectory.motions import add_noise, car, handheld

from helpers import quiet


def ape(est, gt):
    dt = np.linalg.norm(est[:, :3, 3] - gt[:, :3, 3], axis=1)
    dr = np.linalg.norm(so3.log(np.swapaxes(gt[:, :3, :3], 1, 2) @ est[:, :3, :3]), axis=1)
    return float(np.sqrt(np.mean(dt**2))), float(np.degrees(np.sqrt(np.mean(dr**2))))


DEFAULTS = SmoothOptions()


def quiet_smooth(traj, options=DEFAULTS, **kw):
    return quiet(smooth, traj, options, **kw)


@pytest.fixture(scope="module")
def noisy_handheld():
    t, truth = handheld(duration=20, rate=100, seed=7)
    return t, truth, add_noise(truth, 0.01, np.radians(1.0), seed=8)


# ------------------------------------------------------- interpolation ---


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), k=st.integers(3, 12))
def test_interpolation_at_keyframes_is_the_keyframe_and_between_is_the_geodesic(seed, k):
    rng = np.random.default_rng(seed)
    tau = np.cumsum(rng.uniform(0.05, 1.0, k))
    kf = se3.exp(np.concatenate([rng.normal(scale=5, size=(k, 3)), rng.normal(scale=0.8, size=(k, 3))], axis=1))
    at = interpolate_keyframes(tau, kf, tau)
    np.testing.assert_array_equal(at[:-1], kf[:-1])  # alpha = 0: exactly the keyframe
    np.testing.assert_allclose(at[-1], kf[-1], atol=1e-12 * 10)  # alpha = 1 of the last segment
    mid = interpolate_keyframes(tau, kf, 0.5 * (tau[:-1] + tau[1:]))
    rel = mid @ se3.inverse(kf[:-1])  # (T2 T1^-1)^(1/2): its square is T2 T1^-1
    np.testing.assert_allclose(rel @ rel, kf[1:] @ se3.inverse(kf[:-1]), atol=1e-9 * 10)
    j, alpha = segments(tau, np.linspace(tau[0], tau[-1], 50))
    assert np.all((alpha >= 0) & (alpha <= 1 + 1e-12)) and np.all((j >= 0) & (j <= k - 2))
    np.testing.assert_allclose(tau[j] + alpha * (tau[j + 1] - tau[j]), np.linspace(tau[0], tau[-1], 50), atol=1e-12)


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), speed=st.floats(0.0, 20.0), turn=st.floats(0.0, 1.0))
def test_interpolation_reproduces_a_constant_twist_anywhere(seed, speed, turn):
    rng = np.random.default_rng(seed)
    w = np.concatenate([speed * rng.normal(size=3) / np.sqrt(3), turn * rng.normal(size=3) / np.sqrt(3)])
    start = se3.exp(rng.normal(scale=3, size=6))
    tau = np.sort(rng.uniform(0, 3, 6))
    kf = start @ se3.exp(tau[:, None] * w)
    t = np.sort(rng.uniform(tau[0], tau[-1], 20))
    np.testing.assert_allclose(
        interpolate_keyframes(tau, kf, t), start @ se3.exp(t[:, None] * w), atol=1e-9 * (1 + speed)
    )


def test_keyframe_times_and_pieces():
    t = np.arange(10) * 0.1
    np.testing.assert_array_equal(keyframe_times(t, every=4), t[[0, 4, 8, 9]])
    np.testing.assert_array_equal(keyframe_times(t, every=20), t[[0, 4, 9]])  # at least three
    tau = keyframe_times(t, spacing=0.25)
    assert tau[0] == t[0] and tau[-1] == t[-1] and np.allclose(np.diff(tau), 0.225)
    assert keyframe_times(t[:2], every=1).size == 3  # two poses: a keyframe half-way
    gaps = np.concatenate([np.arange(5) * 0.1, 3.0 + np.arange(5) * 0.1])
    assert split_pieces(gaps, 1.0) == [slice(0, 5), slice(5, 10)]
    assert split_pieces(gaps, 5.0) == [slice(0, 10)]


# ---------------------------------------------------- the noise estimate ---


def dense_whittaker(n, lam, order):
    d = np.diff(np.eye(n), n=order, axis=0)
    return np.linalg.inv(np.eye(n) + lam * d.T @ d)


@pytest.mark.parametrize("order", [1, 2])
def test_whittaker_smoother_and_its_risk_are_exact(order):
    rng = np.random.default_rng(1)
    n = 300
    x = np.stack([np.linspace(0, 40, n) ** 1.5 + rng.normal(size=n), rng.normal(size=n)], axis=1)
    spec = nz._Spectrum.of(x, order)
    for lam in [1e-2, 1.0, 1e3, 1e6]:
        hat = dense_whittaker(n, lam, order)
        np.testing.assert_allclose(spec.smooth(np.array([lam, lam]), order), hat @ x, atol=1e-8 * np.abs(x).max())
        for c in range(2):
            sure = np.sum((x[:, c] - hat @ x[:, c]) ** 2) - n + 2 * np.trace(hat)
            assert spec.risk(np.array([lam]), 1.0, order, c)[0] == pytest.approx(sure, rel=1e-8, abs=1e-6)
    c = nz.dct(x)
    k, j = np.arange(n)[:, None], np.arange(n)[None]
    basis = np.sqrt(2.0 / n) * np.cos(np.pi * k * (2 * j + 1) / (2 * n))
    basis[0] /= np.sqrt(2.0)
    np.testing.assert_allclose(c, basis @ x, atol=1e-9)
    np.testing.assert_allclose(nz.idct(c), x, atol=1e-9)


def test_noise_estimate_is_close_to_the_truth(noisy_handheld):
    t, truth, z = noisy_handheld
    model, guesses = nz.estimate_noise([(t, z)])
    assert model.sigma_trans == pytest.approx(0.01, rel=0.1)
    assert np.degrees(model.sigma_rot) == pytest.approx(1.0, rel=0.1)
    assert set(model.estimated) == {"sigma_trans", "sigma_rot", "q_psd"}
    assert np.all(model.q_psd > 0) and np.all(model.smoothing_time > 0)
    assert ape(guesses[0], truth)[0] < 0.5 * ape(z, truth)[0]  # the starting guess is already smoothed
    given_model, _ = nz.estimate_noise([(t, z)], sigma_trans=0.02, sigma_rot=0.01)
    assert given_model.sigma_trans == 0.02 and given_model.sigma_rot == 0.01
    assert given_model.estimated == ("q_psd",)
    assert nz.nice_length(100001, up=True) == 101250 and nz.nice_length(100001, up=False) == 100000


# ------------------------------------------------------------- smoothing ---


def test_smoothing_lowers_both_errors_several_fold(noisy_handheld):
    t, truth, z = noisy_handheld
    r = quiet_smooth(Trajectory(t, z, "tum"))
    before, after = ape(z, truth), ape(r.trajectory.poses, truth)
    assert after[0] < before[0] / 3 and after[1] < before[1] / 3, (before, after)
    assert r.ok and len(r.pieces) == 1 and r.pieces[0].result.final_cost < r.pieces[0].result.initial_cost
    assert r.keyframe_every >= 1 and r.num_keyframes <= t.size
    np.testing.assert_array_equal(r.trajectory.timestamps, t)
    report = r.to_dict()
    assert report["poses_in"] == report["poses_out"] == t.size and report["noise"]["estimated"]


def test_car_motion_is_smoothed_in_the_body_frame():
    t, truth = car(duration=20, rate=50, seed=3)
    z = add_noise(truth, 0.01, np.radians(1.0), seed=4)
    r = quiet_smooth(Trajectory(t, z, "tum"))
    before, after = ape(z, truth), ape(r.trajectory.poses, truth)
    assert after[0] < before[0] / 3 and after[1] < before[1] / 4, (before, after)
    q = r.noise.q_psd
    assert q[1] < q[0]  # a car does not slide sideways: the lateral prior is tighter than the forward one


def test_clean_trajectory_stays_within_its_noise_floor():
    t, truth = handheld(duration=10, rate=100, seed=9)
    r = quiet_smooth(Trajectory(t, truth, "tum"))
    err = ape(r.trajectory.poses, truth)
    assert err[0] <= r.noise.sigma_trans and err[1] <= np.degrees(r.noise.sigma_rot)
    assert r.noise.sigma_trans < 1e-5  # the motion's own third differences: tiny at 100 Hz


def test_gaps_split_the_trajectory_and_are_not_bridged():
    t1, a = handheld(duration=5, rate=50, seed=1)
    b = se3.exp(np.array([1.0, 0, 0, 0, 0, 0.8])) @ a  # after the gap: elsewhere, turned
    t = np.concatenate([t1, t1[-1] + 3.0 + t1])
    truth = np.concatenate([a, b])
    z = add_noise(truth, 0.005, np.radians(0.5), seed=2)
    traj = Trajectory(t, z, "tum", lines=np.arange(1, t.size + 1))
    with pytest.warns(InputWarning, match=r"1 gaps longer than .*the longest 3 s before line 252.*2 separate pieces"):
        r = smooth(traj, SmoothOptions(max_gap=1.0))
    assert [(p.start, p.stop) for p in r.pieces] == [(0, 251), (251, 502)]
    after = ape(r.trajectory.poses, truth)
    assert after[0] < 0.004 and after[1] < 0.4  # each piece smoothed on its own
    ends = np.array([249, 250, 251, 252])  # no pull across the jump
    jump = np.linalg.norm(r.trajectory.poses[ends, :3, 3] - truth[ends, :3, 3], axis=1)
    assert jump.max() < 0.02
    bridged = quiet_smooth(traj, SmoothOptions(max_gap=5.0))
    assert len(bridged.pieces) == 1


def test_short_pieces_are_passed_through():
    t = np.concatenate([np.arange(MIN_POSES - 1) * 0.1, 10.0 + np.arange(MIN_POSES) * 0.1])
    truth = se3.exp(np.outer(t, [1.0, 0, 0, 0, 0, 0.1]))
    z = add_noise(truth, 0.01, 0.01, seed=3)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", InputWarning)
        r = smooth(Trajectory(t, z, "tum", source="f.tum"), SmoothOptions(max_gap=1.0))
    assert any(
        f"f.tum: 1 pieces of fewer than {MIN_POSES} poses between gaps ({MIN_POSES - 1} poses)" in str(w.message)
        for w in caught
    )
    assert r.pieces[0].result is None and r.pieces[1].result is not None and r.ok
    np.testing.assert_array_equal(r.trajectory.poses[: MIN_POSES - 1], z[: MIN_POSES - 1])  # as they were
    assert r.num_keyframes == r.pieces[1].keyframe_times.size  # a piece passed through has none
    assert r.to_dict()["pieces"][0]["termination"] == f"passed through (fewer than {MIN_POSES} poses)"


def test_a_smoothed_file_keeps_every_line_it_did_not_change_byte_for_byte():
    """Comments, blank lines, line ends, and the poses of a piece passed through: as read."""
    t, truth = handheld(duration=2, rate=30, seed=4)
    z = add_noise(truth, 0.01, np.radians(1.0), seed=5)
    t = np.concatenate([t[:4], t[4:] + 5.0])  # a piece of 4 poses, a gap, a piece of 57
    rows = [
        f"{a:.6f} " + " ".join(f"{v:.6f}" for v in np.r_[p[:3, 3], rot.matrix_to_quaternion(p[:3, :3])])
        for a, p in zip(t, z)
    ]
    lines = ["# t tx ty tz qx qy qz qw", ""] + rows[:4] + ["", "# after the gap", "   "] + rows[4:]
    text = "\r\n".join(lines) + "\r\n"
    traj = quiet(parse_trajectory, text, "tum", name="in.tum")
    r = quiet_smooth(traj)
    assert r.pieces[0].result is None and r.pieces[1].result is not None
    out = format_trajectory(r.trajectory)
    out_lines = out.split("\r\n")
    assert out.count("\r\n") == len(lines) and out.endswith("\r\n") and "\n" not in out.replace("\r\n", "")
    same = [k for k, (a, b) in enumerate(zip(lines, out_lines)) if a == b]
    assert same == [0, 1, 2, 3, 4, 5, 6, 7, 8]  # everything but the smoothed poses, as read
    np.testing.assert_allclose(quiet(parse_trajectory, out, "tum").poses, r.trajectory.poses, atol=1e-15)


def test_a_refined_motion_prior_reports_both_costs_of_the_refined_problem():
    """The refinement changes the prior's weights: the start cost is then the new problem's too (before:
    the old problem's start against the new one's end, 25.8 -> 26.1, reported as a failed smoothing)."""
    t, truth = car(duration=2, rate=10, seed=1)
    z = add_noise(truth, 0.001, np.radians(0.1), seed=8)
    r = quiet_smooth(Trajectory(t[:10] + 1000.0, z[:10], "tum"))
    piece = r.pieces[0].result
    assert any("motion prior refined" in note for note in r.notes)
    assert r.ok and piece.final_cost < piece.initial_cost, (piece.initial_cost, piece.final_cost)


# ---------------------------------------------------------- the minimum ---


def test_the_minimum_is_one_documented_constant():
    assert MIN_POSES == 8
    assert "MIN_POSES" in smooth.__doc__ and "MIN_POSES" in posegraph.smoothing.__doc__
    doc = (Path(__file__).parent.parent / "docs" / "smoothing.md").read_text()
    assert f"**The minimum: {MIN_POSES} poses** (`posegraph.smoothing.MIN_POSES`)" in doc


@pytest.mark.parametrize("n", range(1, MIN_POSES))
def test_fewer_poses_than_the_minimum_are_refused_with_the_file_name(n):
    t, truth = handheld(duration=1, rate=30, seed=1)
    with pytest.raises(InputError) as info:
        smooth(Trajectory(t[:n], truth[:n], "tum", source="short.tum"))
    assert str(info.value) == f"short.tum: {n} poses: smoothing needs at least {MIN_POSES}"


def test_pieces_all_shorter_than_the_minimum_are_refused_with_the_file_name():
    t = np.concatenate([np.arange(5) * 0.1, 10.0 + np.arange(MIN_POSES - 1) * 0.1, 30.0 + np.arange(3) * 0.1])
    truth = se3.exp(np.outer(t, [1.0, 0, 0, 0, 0, 0.1]))
    with pytest.raises(InputError) as info:
        quiet_smooth(Trajectory(t, truth, "tum", source="gaps.tum"))
    assert str(info.value) == (
        f"gaps.tum: 3 pieces between gaps longer than 2 s, the longest of {MIN_POSES - 1} poses: "
        f"smoothing needs a piece of at least {MIN_POSES} (raise --max-gap?)"
    )
    assert quiet_smooth(Trajectory(t, truth, "tum"), SmoothOptions(max_gap=30.0)).ok  # one piece: smoothed


@pytest.mark.parametrize("motion", [handheld, car])
@pytest.mark.parametrize("n", range(MIN_POSES, 21))
def test_trajectories_at_the_minimum_and_above_are_really_smoothed(motion, n):
    """Cost down, a result that is not the input, and closer to the truth (before: stuck at cost 1e14,
    or a traceback, for most lengths from 8 to 30: the PSD estimate ran to 1e-16)."""
    t, truth = motion(duration=1, rate=30, seed=n)
    z = add_noise(truth[:n], 0.01, np.radians(1.0), seed=n + 1)
    r = quiet_smooth(Trajectory(t[:n], z, "tum"))
    piece = r.pieces[0].result
    assert r.ok and piece.final_cost < piece.initial_cost and piece.termination.startswith("converged")
    assert np.all(r.noise.q_psd >= 1e-10)  # no runaway to the search's end
    before, after = ape(z, truth[:n]), ape(r.trajectory.poses, truth[:n])
    assert after[0] < before[0] and after[1] < before[1], (before, after)
    relative = quiet_smooth(Trajectory(t[:n], z, "tum"), SmoothOptions(relative=True))
    assert relative.ok and relative.pieces[0].result.final_cost < relative.pieces[0].result.initial_cost


def test_relative_measurements_smooth_odometry_and_keep_the_start():
    t, truth = handheld(duration=10, rate=50, seed=5)
    rng = np.random.default_rng(6)
    steps = (
        se3.inverse(truth[:-1]) @ truth[1:] @ se3.exp(rng.normal(size=(t.size - 1, 6)) * ([0.002] * 3 + [0.002] * 3))
    )
    odo = [truth[0]]
    for s in steps:  # dead reckoning: drifts
        odo.append(odo[-1] @ s)
    odo = np.stack(odo)
    r = quiet_smooth(Trajectory(t, odo, "tum"), SmoothOptions(relative=True))
    assert r.noise.relative and r.ok
    np.testing.assert_allclose(r.trajectory.poses[0], odo[0], atol=1e-12)  # the gauge: the first pose stays

    def rpe(p):
        e = se3.log(se3.inverse(se3.inverse(truth[:-1]) @ truth[1:]) @ se3.inverse(p[:-1]) @ p[1:])
        return float(np.sqrt(np.mean(np.sum(e[:, :3] ** 2, axis=1))))

    assert rpe(r.trajectory.poses) < 0.5 * rpe(odo)


def test_resampling_and_settings(noisy_handheld):
    t, _, z = noisy_handheld
    traj = Trajectory(t + 100.0, z, "tum")
    r = quiet_smooth(traj, SmoothOptions(resample_dt=0.05, keyframe_dt=0.04))
    out = r.trajectory
    np.testing.assert_allclose(np.diff(out.timestamps), 0.05)
    assert out.timestamps[0] == 100.0 and out.timestamps[-1] <= t[-1] + 100.0 and len(out) == 401
    assert r.keyframe_every is None and r.keyframe_spacing == pytest.approx(0.04, rel=0.01)
    given = quiet_smooth(traj, SmoothOptions(sigma_trans=0.01, sigma_rot=np.radians(1.0)))
    assert given.noise.sigma_trans == 0.01 and "sigma_trans" not in given.noise.estimated
    plain = quiet_smooth(traj)
    stiff = quiet_smooth(traj, SmoothOptions(smoothness=100.0))
    np.testing.assert_allclose(stiff.noise.q_psd, plain.noise.q_psd / 100.0)

    def jitter(p):  # frame-to-frame change of the body velocity
        u = se3.log(se3.inverse(p[:-1]) @ p[1:])
        return float(np.mean(np.linalg.norm(np.diff(u, axis=0), axis=1)))

    assert jitter(stiff.trajectory.poses) < jitter(plain.trajectory.poses)
    with pytest.raises(ValueError, match="not both"):
        SmoothOptions(keyframe_dt=0.1, keyframe_every=2)
    with pytest.raises(ValueError, match="smoothness"):
        SmoothOptions(smoothness=0.0)


def test_nanosecond_times_resample_exactly():
    t, truth = handheld(duration=2, rate=100, seed=2)
    ns = 1403636579758555392 + np.round(t * 1e9).astype(np.int64)
    traj = Trajectory(ns / 1e9, truth, "euroc", stamps_ns=ns)
    r = quiet_smooth(traj, SmoothOptions(resample_dt=0.1))
    assert r.trajectory.stamps_ns[0] == ns[0]
    assert np.all(np.diff(r.trajectory.stamps_ns) == 100_000_000)


# ------------------------------------------------- chunks: the same bits ---


def _problem(relative: bool):
    """A smoothing problem (factor sets, keyframe start, fixed poses) of 1,001 poses."""
    from posegraph.smoothing.model import build_factors

    t, truth = handheld(duration=10, rate=100, seed=3)
    z = add_noise(truth, 0.01, np.radians(1.0), seed=4)
    noise, _ = nz.estimate_noise([(t, z)], relative)
    tau = keyframe_times(t, 7)
    return build_factors(t, z, tau, noise), interpolate_keyframes(t, z, tau), (0,) if relative else ()


@pytest.mark.parametrize("relative", [False, True])
@pytest.mark.parametrize("chart", ["right", "left"])
def test_the_solver_in_chunks_gives_the_same_bits(monkeypatch, relative, chart):
    """LevenbergMarquardt linearises and costs CHUNK factors at a time: at 97 (chunks of every size, the last
    one short) every number it makes and hands GTSAM is the one-pass number, bit for bit."""
    from posegraph.optimizer import lm

    factor_sets, start, fixed = _problem(relative)
    assert all(len(fs) <= lm.CHUNK for fs in factor_sets)  # one pass at the default
    plain = lm.LevenbergMarquardt(factor_sets, start, fixed=fixed, chart=chart)
    lins_plain = plain.linearize(start)
    cost_plain = plain.cost(start)
    monkeypatch.setattr(lm, "CHUNK", 97)
    chunked = lm.LevenbergMarquardt(factor_sets, start, fixed=fixed, chart=chart)
    assert chunked.cost(start) == cost_plain
    for a, b in zip(lins_plain, chunked.linearize(start)):
        for name in ("keys", "residual", "jacobians", "cost"):
            assert getattr(a, name).tobytes() == getattr(b, name).tobytes(), name
    for pa, pb in zip(plain._plans, chunked._plans):  # the numbers GTSAM is given
        for ga, gb in zip(pa, pb):
            assert all(np.array_equal(x, y) for x, y in zip(ga.a_views, gb.a_views))
            assert all(np.array_equal(x, y) for x, y in zip(ga.b_views, gb.b_views))
    rb = chunked.run()
    monkeypatch.setattr(lm, "CHUNK", 32768)
    ra = lm.LevenbergMarquardt(factor_sets, start, fixed=fixed, chart=chart).run()
    assert ra.poses.tobytes() == rb.poses.tobytes()
    assert [h.cost for h in ra.history] == [h.cost for h in rb.history]
    assert ra.termination == rb.termination


def test_chunked_costs_are_the_factor_sets_costs(monkeypatch):
    from posegraph.optimizer import lm

    monkeypatch.setattr(lm, "CHUNK", 50)
    factor_sets, start, _ = _problem(False)
    for fs in factor_sets:
        assert lm.chunked_costs(fs, start).tobytes() == fs.costs(start).tobytes()


def test_interpolation_in_chunks_gives_the_same_bits(monkeypatch):
    from posegraph.smoothing import model

    rng = np.random.default_rng(5)
    tau = np.cumsum(rng.uniform(0.1, 0.3, 40))
    keyframes = se3.exp(rng.normal(size=(40, 6)))
    t = np.sort(rng.uniform(tau[0] - 0.2, tau[-1] + 0.2, 1000))
    whole = interpolate_keyframes(tau, keyframes, t)
    monkeypatch.setattr(model, "CHUNK", 33)
    assert interpolate_keyframes(tau, keyframes, t).tobytes() == whole.tobytes()
    j, alpha = segments(tau, t)
    assert whole.tobytes() == se3.interpolate(keyframes[j], keyframes[j + 1], alpha).tobytes()

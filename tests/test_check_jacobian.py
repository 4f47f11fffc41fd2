"""check_jacobian names the convention of each library's between Jacobian that the project computes."""

from __future__ import annotations

import gtsam
import numpy as np
import pytest

from posegraph import conventions as cv
from posegraph.conventions import libraries
from posegraph.lie import se3

TI = se3.exp(np.array([0.5, -1.0, 2.0, 0.3, -0.6, 1.2]))
TJ = se3.exp(np.array([0.1, 1.0, -2.0, 0.7, 0.2, -0.4]))
Z = se3.inverse(TI) @ TJ @ se3.exp(np.array([0.05, -0.02, 0.03, 0.01, 0.04, -0.03]))


def test_gtsam_pose3_between_with_h_is_gtsams_chart():
    def between(a, b):
        return gtsam.Pose3(a).between(gtsam.Pose3(b)).matrix()

    h1, h2 = np.zeros((6, 6), order="F"), np.zeros((6, 6), order="F")
    gtsam.Pose3(TI).between(gtsam.Pose3(TJ), h1, h2)
    report = cv.check_jacobian(between, h1, TI, TJ, wrt=0)
    assert report.best == "gtsam" and report.matches and report.tied == ["gtsam"]
    assert all(e > 0.1 for n, e in report.errors.items() if n != "gtsam")
    text = str(report)
    assert text.startswith("matches gtsam (right, [omega, v])") and "barfoot" in text and "P Ad(T)^-1" in text
    # H_2 = 1 in every right chart whose output is read in the same chart: a tie, said so
    tied = cv.check_jacobian(between, h2, TI, TJ, wrt=1)
    assert {"gtsam", "sophus", "g2o"} <= set(tied.tied) and "equally" in str(tied)


def test_gtsam_between_factor_is_gtsams_chart():
    lib = libraries.library("GTSAM")
    hi, hj = lib.between_jacobians(TI, TJ, Z)
    for wrt, h in ((0, hi), (1, hj)):
        report = cv.check_jacobian(lambda a, b: lib.between_error(a, b, Z), h, TI, TJ, wrt=wrt)
        assert report.best == "gtsam" and report.matches


@pytest.mark.parametrize("name", list(cv.ALL_CHARTS))
def test_each_charts_between_jacobians_are_identified(name):
    c = cv.chart(name)
    _, hi, hj = c.between_jacobians(TI, TJ, Z)
    for wrt, h in ((0, hi), (1, hj)):
        report = cv.check_jacobian(lambda a, b: c.between_error(a, b, Z), h, TI, TJ, wrt=wrt)
        assert report.best == name and report.tied == [name], report


def test_one_chart_complex_step_and_bad_arguments():
    c = cv.chart("barfoot")
    _, hi, _ = c.between_jacobians(TI, TJ, Z)
    report = cv.check_jacobian(
        lambda a, b: c.between_error(a, b, Z), hi, TI, TJ, charts="barfoot", judge="complex-step"
    )
    assert set(report.errors) == {"barfoot"} and report.judge == "complex-step" and report.errors["barfoot"] < 1e-14
    wrong = cv.check_jacobian(lambda a, b: c.between_error(a, b, Z), np.eye(6), TI, TJ)
    assert not wrong.matches and str(wrong).startswith("matches no chart")
    with pytest.raises(ValueError, match="wrt"):
        cv.check_jacobian(lambda a: a, np.eye(6), TI, wrt=1)

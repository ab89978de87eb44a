"""HiGHS's QP solver as the peer of the safety QP (tests and benches/distance_peers.py)."""

from __future__ import annotations

from typing import Any

import numpy as np


def highs_qp_model(highspy: Any, u_ref: np.ndarray, w: np.ndarray, a: np.ndarray, b: np.ndarray,
                   lower: np.ndarray, upper: np.ndarray) -> Any:
    """The HighsModel of min 1/2 (u - u_ref)^T W (u - u_ref) s.t. a u <= b, lower <= u <= upper
    (W = diag(w); the constant term dropped)."""
    n, m = len(u_ref), len(b)
    lp = highspy.HighsLp()
    lp.num_col_, lp.num_row_ = n, m
    lp.col_cost_ = -w * u_ref
    lp.col_lower_, lp.col_upper_ = lower, upper
    lp.row_lower_, lp.row_upper_ = np.full(m, -highspy.kHighsInf), b
    lp.a_matrix_.format_ = highspy.MatrixFormat.kRowwise
    lp.a_matrix_.start_ = np.arange(0, n * m + 1, n)
    lp.a_matrix_.index_ = np.tile(np.arange(n), m)
    lp.a_matrix_.value_ = np.ascontiguousarray(a).ravel()
    hessian = highspy.HighsHessian()
    hessian.dim_, hessian.format_ = n, highspy.HessianFormat.kTriangular
    hessian.start_, hessian.index_, hessian.value_ = np.arange(n + 1), np.arange(n), w
    model = highspy.HighsModel()
    model.lp_, model.hessian_ = lp, hessian
    return model


def quiet_highs(highspy: Any) -> Any:
    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    return h

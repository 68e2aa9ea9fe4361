"""Quasi-static stance forces: a small QP that shares a required wrench among the stance feet.

Given the stance feet at positions r_i relative to the centre of mass (k, 3) [m] and the wrench the
ground must supply, F (3,) [N] (weight plus m·a: F = m (a + g ẑ)) and M (3,) [N·m] about the centre of
mass (0 quasi-statically), the ground reaction forces f_i (k, 3) [N] solve

    minimise    w_f Σ|f_i|² + w_m |Σ r_i × f_i − M|²
    subject to  Σ f_i = F                                   (the force is carried exactly)
                f_iz ≥ 0,  |f_ix|, |f_iy| ≤ μ f_iz          (unilateral contact, friction pyramid)

The moment is a heavily weighted penalty, not a constraint: where the stance cannot balance it (two
diagonal feet and a centre of mass off their line, or a centre of mass outside a 3-foot triangle)
the QP returns the nearest balance and reports the moment it leaves (``moment_residual``), which a
real robot carries dynamically (it tips). Where it can, the residual is ~0 and the forces are the
least-norm distribution (for four feet around the centre of mass: the share each leg gets from the
lever rule). The unconstrained optimum comes from the KKT system; OSQP (as the MPC uses) solves the
cases where it breaks a friction or unilateral constraint.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import osqp
from scipy import sparse

#: default weights: forces [N]² against moments [N·m]² (a 1 N·m imbalance costs as much as 1000 N of force)
FORCE_WEIGHT = 1.0
MOMENT_WEIGHT = 1e6


@dataclass
class StanceForces:
    """forces (k, 3) [N] at the stance feet; moment_residual (3,) [N·m] left unbalanced about the centre of
    mass; force_residual (3,) [N] of the required force not carried (non-zero only without stance feet)."""

    forces: np.ndarray
    moment_residual: np.ndarray
    force_residual: np.ndarray


def _skew(r: np.ndarray) -> np.ndarray:
    x, y, z = r
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def _cone_ok(f: np.ndarray, mu: float, tol: float = 1e-6) -> bool:
    fz = f[:, 2]
    return bool(np.all(fz >= -tol) and np.all(np.abs(f[:, :2]) <= mu * fz[:, None] + tol))


def stance_forces(feet: np.ndarray, force: np.ndarray, moment: np.ndarray | None = None, mu: float = 0.8,
                  force_weight: float = FORCE_WEIGHT, moment_weight: float = MOMENT_WEIGHT) -> StanceForces:
    """Ground reaction forces (see module docstring) for stance feet ``feet`` (k, 3) relative to the centre of
    mass [m], required force ``force`` (3,) [N] and moment ``moment`` (3,) [N·m] (default 0), friction ``mu``."""
    feet = np.asarray(feet, dtype=float).reshape(-1, 3)
    force = np.asarray(force, dtype=float)
    moment = np.zeros(3) if moment is None else np.asarray(moment, dtype=float)
    k = len(feet)
    if k == 0:
        return StanceForces(np.zeros((0, 3)), moment.copy(), force.copy())
    n = 3 * k
    a_m = np.hstack([_skew(r) for r in feet])  # (3, 3k): Σ r_i × f_i
    c = np.tile(np.eye(3), k)  # (3, 3k): Σ f_i
    h = force_weight * np.eye(n) + moment_weight * a_m.T @ a_m
    kkt = np.block([[2 * h, c.T], [c, np.zeros((3, 3))]])
    rhs = np.concatenate([2 * moment_weight * a_m.T @ moment, force])
    sol = np.linalg.lstsq(kkt, rhs, rcond=None)[0]
    f = sol[:n].reshape(k, 3)
    if not _cone_ok(f, mu):
        f = _solve_constrained(h, a_m, moment, c, force, k, mu, moment_weight)
    return StanceForces(f, a_m @ f.reshape(-1) - moment, force - f.sum(axis=0))


def _solve_constrained(h: np.ndarray, a_m: np.ndarray, moment: np.ndarray, c: np.ndarray, force: np.ndarray,
                       k: int, mu: float, moment_weight: float) -> np.ndarray:
    """The QP with its inequality constraints, by OSQP; a force it cannot carry within the cones is the
    nearest feasible one (the equality relaxed to a stiff penalty)."""
    rows = []
    for i in range(k):  # per foot: fz >= 0, mu fz ± fx >= 0, mu fz ± fy >= 0
        for coeffs in ((0, 0, 1), (1, 0, mu), (-1, 0, mu), (0, 1, mu), (0, -1, mu)):
            row = np.zeros(3 * k)
            row[3 * i:3 * i + 3] = coeffs
            rows.append(row)
    cone = np.array(rows)
    big = 1e8  # the required force as a penalty 100x stiffer than the moment: feasible whenever it can be met
    p = 2 * (h + big * c.T @ c)
    q = -2 * (moment_weight * a_m.T @ moment + big * c.T @ force)
    solver = osqp.OSQP()
    solver.setup(sparse.csc_matrix(p), q, sparse.csc_matrix(cone), np.zeros(len(cone)), np.full(len(cone), np.inf),
                 verbose=False, eps_abs=1e-7, eps_rel=1e-7, max_iter=20000, polishing=True)
    res = solver.solve(raise_error=False)
    if res.x is None or not np.all(np.isfinite(res.x)):
        raise RuntimeError(f"stance force QP failed ({res.info.status})")
    return res.x.reshape(k, 3)


def leg_torques(jacobians: np.ndarray, forces_body: np.ndarray) -> np.ndarray:
    """Joint torques [N·m] (..., 4, 3) that hold ground reaction forces ``forces_body`` (..., 4, 3) [N] in the
    body frame at feet with Jacobians ``jacobians`` (..., 4, 3, 3) (d foot position in the body frame / d leg
    joints): τ = −Jᵀ f (massless legs; the force acts at the foot link's origin)."""
    return -np.einsum("...lij,...li->...lj", jacobians, forces_body)

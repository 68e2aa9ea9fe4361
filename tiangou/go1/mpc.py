"""Convex model-predictive control of stance forces on the single-rigid-body model, solved by OSQP.

Model (Di Carlo et al. 2018): state x = (roll, pitch, yaw, p (3) [m], ω (3) [rad/s] world,
v (3) [m/s] world, g) (13,), inputs u = ground reaction forces of the four feet in the world frame
(12,) [N]. With the yaw rotation R_z(ψ), the world inertia I_w = R_z I_b R_zᵀ and foot lever arms
r_i = foot_i − com:

    d(rpy)/dt ≈ R_zᵀ ω,   dp/dt = v,   dω/dt = I_w⁻¹ Σ r_i × f_i,   dv/dt = Σ f_i / m − (0, 0, g)

is linear in (x, u) for a fixed yaw and fixed lever arms. It is discretised by the matrix
exponential at ``dt`` and condensed (X = A_qp x0 + B_qp U) into a dense QP over the forces only:

    min_U  (X − X_ref)ᵀ L (X − X_ref) + α ‖U − U_w‖²   (U_w: the weight shared by the stance feet)
    s.t.   |f_x|, |f_y| ≤ μ f_z,   c_ik f_min ≤ f_z ≤ c_ik f_max   (c_ik = planned contact of foot i at step k)

A swing foot gets f_z ∈ [0, 0], so the cone forces its whole force to zero; the constraint matrix
therefore never changes and OSQP is set up once, then only its P values, q and bounds are updated
and it is warm-started from the previous solution.
"""

from __future__ import annotations

import time

import numpy as np
import osqp
import scipy.sparse as sp

from tiangou.go1.config import MPCConfig

NX, NU = 13, 12


def skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def rot_z(psi: float) -> np.ndarray:
    c, s = np.cos(psi), np.sin(psi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


class ConvexMPC:
    """Stance-force MPC of a body of ``mass`` [kg] and body-frame inertia ``inertia`` (3, 3) [kg·m²]."""

    def __init__(self, cfg: MPCConfig, mass: float, inertia: np.ndarray, gravity: float = 9.81):
        self.cfg = cfg
        self.mass = mass
        self.inertia = np.asarray(inertia, float)
        self.gravity = gravity
        self.n = cfg.horizon
        self.solve_times: list[float] = []  # wall seconds per solve
        self.failures = 0
        nu = NU * self.n
        self._L = np.tile(np.asarray(cfg.weights, float), self.n)
        # friction pyramid + normal-force bounds per foot: 4 rows of cone, 1 row of f_z
        mu = cfg.mu
        foot = np.array([[1, 0, -mu], [-1, 0, -mu], [0, 1, -mu], [0, -1, -mu], [0, 0, 1]], float)
        self._A = sp.block_diag([foot] * (4 * self.n), format="csc")
        self._cone_rows = 5
        self._triu = np.triu_indices(nu)
        # dense upper-triangular pattern, column-major as CSC stores it
        cols, rows = np.tril_indices(nu)
        self._px_index = (rows, cols)
        pattern = sp.csc_matrix((np.ones(rows.size), (rows, cols)), shape=(nu, nu))
        pattern.sort_indices()
        self._pattern = pattern
        self._solver: osqp.OSQP | None = None

    # -- model ---------------------------------------------------------------------------------
    def _discrete(self, psi: float, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(A_d (13, 13), B_d (13, 12)) at yaw ψ [rad] and lever arms r (4, 3) [m]."""
        rz = rot_z(psi)
        inv_iw = np.linalg.inv(rz @ self.inertia @ rz.T)
        a = np.zeros((NX, NX))
        a[0:3, 6:9] = rz.T
        a[3:6, 9:12] = np.eye(3)
        a[11, 12] = -1.0
        b = np.zeros((NX, NU))
        for i in range(4):
            b[6:9, 3 * i:3 * i + 3] = inv_iw @ skew(r[i])
            b[9:12, 3 * i:3 * i + 3] = np.eye(3) / self.mass
        m = np.zeros((NX + NU, NX + NU))
        m[:NX, :NX] = a
        m[:NX, NX:] = b
        # exact: m is nilpotent (m⁴ = 0: ω→rpy, g→v→p are chains of at most three), so the
        # exponential series ends after the cubic term
        h = m * self.cfg.dt
        h2 = h @ h
        e = np.eye(NX + NU) + h + h2 / 2.0 + (h2 @ h) / 6.0
        return e[:NX, :NX], e[:NX, NX:]

    def _condensed(self, x0: np.ndarray, x_ref: np.ndarray, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Hessian H (12N, 12N) and gradient g (12N,) of the condensed QP (yaw per step from the reference)."""
        n = self.n
        aqp = np.zeros((NX * n, NX))
        bqp = np.zeros((NX * n, NU * n))
        a_prev, row = np.eye(NX), np.zeros((NX, NU * n))
        for k in range(n):
            # step k maps x_k to x_{k+1}; its yaw is the reference's at that step
            ad, bd = self._discrete(x_ref[k, 2], r)
            a_prev = ad @ a_prev
            row = ad @ row
            row[:, NU * k:NU * (k + 1)] = bd
            aqp[NX * k:NX * (k + 1)] = a_prev
            bqp[NX * k:NX * (k + 1)] = row
        lb = bqp * self._L[:, None]
        h = 2.0 * (bqp.T @ lb + self.cfg.force_weight * np.eye(NU * n))
        g = 2.0 * lb.T @ (aqp @ x0 - x_ref.reshape(-1))
        return h, g

    # -- solve ---------------------------------------------------------------------------------
    def solve(self, x0: np.ndarray, x_ref: np.ndarray, r: np.ndarray, contacts: np.ndarray) -> np.ndarray:
        """Foot forces [N] for the first step, shape (4, 3) world frame.

        x0: state (13,); x_ref: reference states (N, 13); r: lever arms foot − com (4, 3) [m];
        contacts: planned stance flags (N, 4).
        """
        t0 = time.perf_counter()
        h, g = self._condensed(x0, x_ref, r)
        c = np.asarray(contacts, float).reshape(-1)  # (N*4,)
        nrow = self._cone_rows * 4 * self.n
        lo = np.full(nrow, -np.inf)
        hi = np.zeros(nrow)
        lo[4::5] = c * self.cfg.fz_min
        hi[4::5] = c * self.cfg.fz_max
        # regularise towards an even share of the weight among the stance feet (not towards zero,
        # which would starve the late horizon steps and make the first step over-push)
        n_st = c.reshape(self.n, 4).sum(axis=1, keepdims=True)
        share = np.where(n_st > 0, self.mass * self.gravity / np.maximum(n_st, 1), 0.0) * c.reshape(self.n, 4)
        u_ref = np.zeros((self.n, 4, 3))
        u_ref[:, :, 2] = share
        g = g - 2.0 * self.cfg.force_weight * u_ref.reshape(-1)
        px = h[self._px_index]
        if self._solver is None:
            p = self._pattern.copy()
            p.data = px
            self._solver = osqp.OSQP()
            self._solver.setup(p, g, self._A, lo, hi, verbose=False, warm_starting=True, polishing=False,
                               eps_abs=1e-4, eps_rel=1e-4, max_iter=400, adaptive_rho=True)
        else:
            self._solver.update(Px=px, q=g, l=lo, u=hi)
        res = self._solver.solve(raise_error=False)  # an unsolved step falls back below, it does not raise
        self.solve_times.append(time.perf_counter() - t0)
        u = res.x
        if u is None or not np.all(np.isfinite(u)):
            self.failures += 1
            # fall back to sharing the weight among the planned stance feet
            u = np.zeros(NU * self.n)
            k0 = c[:4]
            if k0.sum() > 0:
                u[2:12:3] = k0 * self.mass * self.gravity / k0.sum()
        return u[:NU].reshape(4, 3)

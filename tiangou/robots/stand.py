"""Stand a robot on its legs under its joint PD and record the base height (a model sanity check)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tiangou.robots.kinematics import Kinematics
from tiangou.robots.spec import RobotSpec


@dataclass
class StandResult:
    """Base height trace [m], shape (T,), at ``dt`` [s]; peak |torque| [N·m] over the run."""

    height: np.ndarray
    dt: float
    nominal_height: float
    peak_torque: float

    @property
    def max_deviation(self) -> float:
        """Largest |height - nominal| [m] over the run."""
        return float(np.max(np.abs(self.height - self.nominal_height)))


#: how the weight is shared among the four feet by :func:`static_stand_torque`
SHARES = ("equal", "com")


def static_stand_torque(spec: RobotSpec, mass: float, share: str = "equal") -> np.ndarray:
    """Joint torques [N·m] (12,) that hold ``mass`` [kg] on four feet in the default pose.

    τ = Jᵀ F per leg, with F the force each foot presses on the ground: ``share="equal"``, (0, 0, -m g / 4)
    on every foot (the platform's first reading); ``"com"``, the lever-rule share of the robot's true centre
    of mass (:func:`tiangou.robots.load.leg_shares`: Tiangou's rear legs carry about 56 %). The centre of
    mass is the robot's own at any ``mass`` (a payload is assumed to sit on it).
    """
    jac = Kinematics(spec).foot_jacobian(spec.default_q)[0]  # (4, 3, 3)
    if share == "equal":
        weights = np.full(4, 0.25)
    elif share == "com":
        from tiangou.robots.load import leg_shares

        weights = leg_shares(spec)
    else:
        raise ValueError(f"gravity offset share: expected one of {', '.join(SHARES)}, got {share!r}")
    return np.concatenate([jac[leg].T @ np.array([0.0, 0.0, -mass * 9.81 * weights[leg]]) for leg in range(4)])


def hold_targets(spec: RobotSpec, mass: float, share: str = "equal") -> np.ndarray:
    """PD targets (12,) [rad] whose static error produces :func:`static_stand_torque`.

    A pure PD sags by τ/Kp under load (about 0.12 rad at Tiangou's knees, which then bend further
    and saturate at 57.5 N·m); offsetting the targets by τ/Kp holds the default pose instead.
    """
    return spec.default_q + static_stand_torque(spec, mass, share) / spec.kp


def stand(spec: RobotSpec, seconds: float = 5.0, timestep: float = 0.002, offset_targets: bool = True,
          backend: str = "pybullet", options=None) -> StandResult:
    """Drop the robot onto a plane in its default pose and hold it with PD for ``seconds``.

    With ``offset_targets`` the PD aims at :func:`hold_targets`; without, at the default pose.
    ``backend``: the simulator (:mod:`tiangou.sim.backends`); ``options``: its ``env.mujoco`` options
    (default: their defaults).
    """
    from tiangou.sim.backends import make_worlds

    worlds = make_worlds(backend, spec, 1, timestep, spec.kp, spec.kd, spec.torque_limits, options)
    try:
        nominal = Kinematics(spec).standing_height()
        z = np.zeros(3)
        worlds.reset(0, spec.default_q, np.zeros(12), np.array([0.0, 0.0, nominal + 0.005]),
                     np.array([0.0, 0.0, 0.0, 1.0]), z, z)
        target = hold_targets(spec, worlds.total_mass(0)) if offset_targets else spec.default_q
        steps = int(round(seconds / timestep))
        heights = np.empty(steps)
        peak = 0.0
        for i in range(steps):
            worlds.step(target[None, :], 1)
            worlds.read_state()
            peak = max(peak, float(np.abs(worlds.tau).max()))
            heights[i] = worlds.pos[0, 2]
        return StandResult(heights, timestep, nominal, peak)
    finally:
        worlds.close()

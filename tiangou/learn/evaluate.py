"""Evaluation: M deterministic episodes of a policy, the average return y of Algorithm 2, and errors.

The episodes run on :class:`tiangou.sim.batch.ImitationBatch` (the engine under the vec env), one
world per episode, with the policy's deterministic action (the Gaussian mean). A world whose
episode has ended keeps stepping but is no longer counted. Start frames (reference state
initialisation) come from ``seed``, so two policies evaluated with the same seed face the same M
starts, which makes "trained vs untrained" a paired comparison.

Per episode: undiscounted return Σ r_t (Eq. 13), length, survival (ended by the clip's end or the
time limit, not by early termination), and over its steps the mean of each reward term, the
joint-angle RMSE [rad], the root position error [m] and orientation error [rad] against the
reference, and the forward velocity in the heading frame [m/s] against the reference's.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
import torch
from tensordict import TensorDict

from tiangou.motion.clip import MotionClip
from tiangou.sim.history import ObsHistory
from tiangou.sim.reward import TERM_NAMES, orientation_error
from tiangou.transforms import yaw_of


@dataclass
class EvalResult:
    """Per-episode figures (arrays of length M) and their means (:meth:`metrics`)."""

    returns: list[float]
    lengths: list[int]
    survived: list[bool]
    terms: dict[str, list[float]]  #: mean value of each Eq. 13 kernel per episode
    joint_rmse: list[float]
    root_position_error: list[float]
    root_orientation_error: list[float]
    forward_velocity: list[float]
    reference_forward_velocity: list[float]
    extra: dict[str, Any] = field(default_factory=dict)

    def metrics(self) -> dict[str, float]:
        """The means over episodes; ``average_return`` is the y that BO maximises."""
        out = {
            "average_return": float(np.mean(self.returns)),
            "return_std": float(np.std(self.returns)),
            "mean_episode_length": float(np.mean(self.lengths)),
            "survival_rate": float(np.mean(self.survived)),
            "joint_rmse_rad": float(np.mean(self.joint_rmse)),
            "root_position_error_m": float(np.mean(self.root_position_error)),
            "root_orientation_error_rad": float(np.mean(self.root_orientation_error)),
            "forward_velocity_mps": float(np.mean(self.forward_velocity)),
            "reference_forward_velocity_mps": float(np.mean(self.reference_forward_velocity)),
            "episodes": float(len(self.returns)),
        }
        out.update({f"reward_{k}": float(np.mean(v)) for k, v in self.terms.items()})
        return out

    def to_dict(self) -> dict[str, Any]:
        return {"metrics": self.metrics(), "episodes": asdict(self)}


def _forward_speed(lin_vel: np.ndarray, quat: np.ndarray) -> np.ndarray:
    yaw = yaw_of(quat)
    return np.cos(yaw) * lin_vel[:, 0] + np.sin(yaw) * lin_vel[:, 1]


@torch.no_grad()
def evaluate_policy(policy: torch.nn.Module, clips: list[MotionClip], env_cfg: Any, episodes: int, seed: int = 0,
                    max_steps: int | None = None, device: str = "cpu") -> EvalResult:
    """Run ``episodes`` deterministic episodes of ``policy`` (an rsl-rl ``MLPModel`` actor or subclass).

    ``policy`` is called on a TensorDict with the ``policy`` observation group (B, obs_dim), and,
    for an actor with a ``history`` window H (the Transformer), ``policy_history`` (B, H·obs_dim);
    it returns actions (B, 12). ``max_steps`` caps each episode (default: the env's time limit).
    """
    from tiangou.sim.batch import ImitationBatch

    policy.eval()
    batch = ImitationBatch(clips, episodes, env_cfg, seed=seed)
    try:
        batch.reset()
        n, t, w = episodes, batch.table, batch.worlds
        limit = max_steps or env_cfg.max_episode_length
        alive = np.ones(n, dtype=bool)
        survived = np.zeros(n, dtype=bool)
        ret, length = np.zeros(n), np.zeros(n, dtype=int)
        sums = {k: np.zeros(n) for k in ("sq_q", "pos", "rot", "v", "v_ref", *TERM_NAMES)}
        window = getattr(policy, "history", None)
        history = ObsHistory(n, batch.policy_dim, window) if window else None
        if history is not None:
            history.reset(batch.obs[:, :batch.policy_dim])
        for _ in range(limit):
            groups = {"policy": torch.as_tensor(batch.obs[:, :batch.policy_dim], device=device)}
            if history is not None:
                groups["policy_history"] = torch.as_tensor(history.flat, device=device)
            actions = policy(TensorDict(groups, batch_size=[n])).cpu().numpy().astype(float)
            terminated, truncated = batch.step(actions, time_out=length + 1 >= limit)
            if history is not None:  # ended episodes keep stepping uncounted: no refill needed
                history.push(batch.obs[:, :batch.policy_dim])
            rows = t.row(batch.clip, batch.frame)
            m = alive.astype(float)
            ret += m * batch.reward
            length += alive
            sums["sq_q"] += m * np.square(w.q - t.q[rows]).mean(axis=1)
            sums["pos"] += m * np.linalg.norm(w.pos - t.root_pos[rows], axis=1)
            sums["rot"] += m * orientation_error(t.root_quat[rows], w.quat)
            sums["v"] += m * _forward_speed(w.lin_vel, w.quat)
            sums["v_ref"] += m * t.command[rows, 0]
            for j, name in enumerate(TERM_NAMES):
                sums[name] += m * batch.terms[:, j]
            ended = alive & (terminated | truncated)
            survived |= ended & ~terminated
            alive &= ~ended
            if not alive.any():
                break
        survived |= alive  # reached the step cap standing
        steps = np.maximum(length, 1)
        return EvalResult(
            returns=ret.tolist(), lengths=length.tolist(), survived=survived.tolist(),
            terms={name: (sums[name] / steps).tolist() for name in TERM_NAMES},
            joint_rmse=np.sqrt(sums["sq_q"] / steps).tolist(),
            root_position_error=(sums["pos"] / steps).tolist(),
            root_orientation_error=(sums["rot"] / steps).tolist(),
            forward_velocity=(sums["v"] / steps).tolist(),
            reference_forward_velocity=(sums["v_ref"] / steps).tolist(),
            extra={"seed": seed, "max_steps": limit})
    finally:
        batch.worlds.close()

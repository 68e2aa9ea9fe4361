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

**Per clip.** Episode j tracks clip j mod C (C clips), so every clip gets ⌊M / C⌋ or ⌈M / C⌉ of the
M episodes, and :meth:`EvalResult.per_clip` reports return, survival, forward speed and yaw rate
against each clip's command (its mean command over the loop, what the robot agent selects it by):
one average over clips hides the clip that fails. Evaluation episodes are nominal: one clip each,
no switches, no Stand or rest starts and no pushes (:meth:`tiangou.sim.config.EnvConfig.nominal_episodes`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import torch
from tensordict import TensorDict

from tiangou.learn.clip_metrics import metric_key, per_clip_from_metrics  # noqa: F401  (re-exported)
from tiangou.motion.clip import MotionClip
from tiangou.sim.history import ObsHistory
from tiangou.sim.reward import TERM_NAMES, orientation_error
from tiangou.transforms import yaw_of

if TYPE_CHECKING:
    from tiangou.sim.config import EnvConfig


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
    clip: list[str] = field(default_factory=list)  #: the clip each episode tracked
    yaw_rate: list[float] = field(default_factory=list)  #: mean yaw rate [rad/s]
    command: list[list[float]] = field(default_factory=list)  #: the clip's command (forward, lateral, yaw rate)
    extra: dict[str, Any] = field(default_factory=dict)

    def per_clip(self) -> dict[str, dict[str, float]]:
        """Per clip name: episodes, mean return, survival, forward speed and yaw rate, and the clip's command."""
        out: dict[str, dict[str, float]] = {}
        for name in dict.fromkeys(self.clip):
            idx = [i for i, c in enumerate(self.clip) if c == name]
            cmd = self.command[idx[0]]
            out[name] = {"episodes": float(len(idx)), "return": float(np.mean([self.returns[i] for i in idx])),
                         "survival": float(np.mean([self.survived[i] for i in idx])),
                         "forward_mps": float(np.mean([self.forward_velocity[i] for i in idx])),
                         "yaw_radps": float(np.mean([self.yaw_rate[i] for i in idx])),
                         "command_forward_mps": float(cmd[0]), "command_yaw_radps": float(cmd[2])}
        return out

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
        for name, figures in self.per_clip().items():
            key = metric_key(name)
            out.update({f"clip.{key}.{k}": v for k, v in figures.items() if k != "episodes"})
        return out

    def to_dict(self) -> dict[str, Any]:
        return {"metrics": self.metrics(), "episodes": asdict(self)}


def _forward_speed(lin_vel: np.ndarray, quat: np.ndarray) -> np.ndarray:
    yaw = yaw_of(quat)
    return np.cos(yaw) * lin_vel[:, 0] + np.sin(yaw) * lin_vel[:, 1]


@torch.no_grad()
def evaluate_policy(policy: torch.nn.Module, clips: list[MotionClip], env_cfg: EnvConfig, episodes: int, seed: int = 0,
                    max_steps: int | None = None, device: str = "cpu") -> EvalResult:
    """Run ``episodes`` deterministic episodes of ``policy`` (an rsl-rl ``MLPModel`` actor or subclass).

    ``policy`` is called on a TensorDict with the ``policy`` observation group (B, obs_dim), and,
    for an actor with a ``history`` window H (the Transformer), ``policy_history`` (B, H·obs_dim);
    it returns actions (B, 12). ``max_steps`` caps each episode (default: the env's time limit).
    """
    from tiangou.sim.batch import ImitationBatch

    policy.eval()
    env_cfg = env_cfg.nominal_episodes()
    batch = ImitationBatch(clips, episodes, env_cfg, seed=seed)
    try:
        batch.fixed_clip = np.arange(episodes) % batch.table.num_clips
        batch.reset()
        n, t, w = episodes, batch.table, batch.worlds
        limit = max_steps or env_cfg.max_episode_length
        alive = np.ones(n, dtype=bool)
        survived = np.zeros(n, dtype=bool)
        ret, length = np.zeros(n), np.zeros(n, dtype=int)
        sums = {k: np.zeros(n) for k in ("sq_q", "pos", "rot", "v", "v_ref", "yaw_rate", *TERM_NAMES)}
        clip_of = batch.clip.copy()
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
            ref = batch.reference_state()
            m = alive.astype(float)
            ret += m * batch.reward
            length += alive
            sums["sq_q"] += m * np.square(w.q - t.q[rows]).mean(axis=1)
            sums["pos"] += m * np.linalg.norm(w.pos - ref[:, 24:27], axis=1)
            sums["rot"] += m * orientation_error(ref[:, 27:31], w.quat)
            sums["v"] += m * _forward_speed(w.lin_vel, w.quat)
            sums["yaw_rate"] += m * w.ang_vel[:, 2]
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
            clip=[t.names[c] for c in clip_of.tolist()], yaw_rate=(sums["yaw_rate"] / steps).tolist(),
            command=[t.clip_command[c].round(4).tolist() for c in clip_of.tolist()],
            extra={"seed": seed, "max_steps": limit})
    finally:
        batch.worlds.close()

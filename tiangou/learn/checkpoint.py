"""Read checkpoints safely, and rebuild the actor of one without an environment (evaluation, export).

Checkpoints may come from a user or from an MLflow store, so they are never unpickled freely:
:func:`read_checkpoint` loads with ``torch.load(weights_only=True)`` (tensors, state dicts,
containers, numbers, strings only) and refuses anything else with
:class:`~tiangou.errors.UnsafeCheckpoint` before any of it runs. What the trainer writes (rsl-rl's
format: state dicts, ``iter``, ``infos`` of ints) is plain data, so its own checkpoints load.
"""

from __future__ import annotations

import pickle
import re
from pathlib import Path
from typing import Any

import torch
from tensordict import TensorDict

from tiangou.errors import DataError, UnsafeCheckpoint
from tiangou.learn.config import PPOConfig
from tiangou.learn.rsl_config import train_cfg

#: what :func:`load_actor` needs of a checkpoint
ACTOR_KEYS = ("actor_state_dict",)
#: what a resume needs (rsl-rl's ``PPO.save`` plus ``OnPolicyRunner.save``'s ``iter``)
RESUME_KEYS = ("actor_state_dict", "critic_state_dict", "optimizer_state_dict", "iter")

#: torch's weights_only refusal of a class or function names it as ``GLOBAL module.name``
_GLOBAL = re.compile(r"[^\n]*\bGLOBAL\b[^\n]*")


def read_checkpoint(path: str | Path, required: tuple[str, ...] = ACTOR_KEYS,
                    map_location: str | torch.device | None = "cpu") -> dict[str, Any]:
    """The dict stored in the checkpoint ``path``, loaded without running any of its pickle.

    Raises :class:`UnsafeCheckpoint` (naming the file and the object it refused) for a pickled
    object beyond plain data, and :class:`DataError` for a missing, corrupt or truncated file or
    one without the ``required`` keys.
    """
    path = Path(path)
    if not path.is_file():
        raise DataError(f"{path}: not a training checkpoint (no such file)")
    try:
        data = torch.load(str(path), map_location=map_location, weights_only=True)
    except pickle.UnpicklingError as exc:
        found = _GLOBAL.search(str(exc))
        if found:  # weights_only met a class or function: loading it freely would run the file's code
            raise UnsafeCheckpoint(
                f"{path}: refused: the checkpoint holds a pickled Python object, not only tensors, state dicts, "
                f"numbers and strings, and unpickling it could run arbitrary code ({found.group(0).strip()}). "
                f"Only checkpoints written by the trainer are loaded") from None
        raise DataError(f"{path}: not a readable torch checkpoint ({str(exc).splitlines()[0]})") from None
    except Exception as exc:  # truncated, or not a torch file at all (the unpickler meets garbage in many ways)
        first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise DataError(f"{path}: not a readable torch checkpoint ({first})") from None
    if not isinstance(data, dict):
        raise DataError(f"{path}: not a training checkpoint (holds a {type(data).__name__}, not a dict)")
    missing = [k for k in required if k not in data]
    if missing:
        raise DataError(f"{path}: not a training checkpoint (no {', '.join(missing)})")
    return data


def build_actor(ppo: PPOConfig, obs_dim: int, num_actions: int) -> torch.nn.Module:
    """The actor of ``ppo.arch`` as :func:`~tiangou.learn.rsl_config.train_cfg` configures it.

    obs_dim: the size of one policy observation (the env's ``policy`` group); an actor that reads a
    window of H of them (the Transformer) takes H·obs_dim inputs and has ``history`` H.
    """
    from rsl_rl.utils import resolve_class

    from tiangou.learn.rsl_config import default_obs_groups

    cls, kwargs = resolve_class(train_cfg_actor(ppo))
    groups = {"policy": torch.zeros(1, obs_dim)}
    if ppo.history:
        groups["policy_history"] = torch.zeros(1, ppo.history * obs_dim)
    obs = TensorDict(groups, batch_size=[1])
    return cls(obs, {"actor": default_obs_groups(ppo)["actor"]}, "actor", num_actions, **kwargs)


def train_cfg_actor(ppo: PPOConfig) -> dict[str, Any]:
    from tiangou.learn.config import TrainConfig

    return train_cfg(ppo, TrainConfig(num_envs=1, num_steps_per_env=1))["actor"]


def _actor_sizes(checkpoint: str | Path, data: dict[str, Any], ppo: PPOConfig) -> tuple[int, int]:
    """(obs_dim per policy observation, num_actions) of a checkpoint's actor.

    From ``infos`` where the trainer recorded them; older checkpoints (MLP only): from the weights.
    """
    infos = data.get("infos") or {}
    if isinstance(infos, dict) and "obs_dim" in infos and "num_actions" in infos:
        return int(infos["obs_dim"]), int(infos["num_actions"])
    state = data["actor_state_dict"]
    linear = sorted((k for k in state if k.startswith("mlp.") and k.endswith(".weight") and k.split(".")[1].isdigit()),
                    key=lambda k: int(k.split(".")[1]))
    if ppo.arch != "mlp" or not linear:
        raise DataError(f"{checkpoint}: not a checkpoint of a {ppo.arch} actor (it records no observation size "
                        f"and its actor_state_dict holds no MLP weights)")
    return state[linear[0]].shape[1], state[linear[-1]].shape[0]


def load_actor(checkpoint: str | Path, ppo: PPOConfig) -> torch.nn.Module:
    """The actor (normaliser included) of an rsl-rl checkpoint written by the trainer, in eval mode.

    Input and output sizes come from the checkpoint (``infos``, or an MLP's weights); ``ppo``
    gives the architecture, and a mismatch (another arch, hidden sizes or activation) raises
    :class:`DataError` naming the file. The file is read by :func:`read_checkpoint` (no pickled code runs).
    """
    data = read_checkpoint(checkpoint, ACTOR_KEYS)
    state = data["actor_state_dict"]
    if not isinstance(state, dict) or not any(k.startswith("mlp.") for k in state):
        raise DataError(f"{checkpoint}: not a training checkpoint (actor_state_dict holds no network weights)")
    obs_dim, num_actions = _actor_sizes(checkpoint, data, ppo)
    actor = build_actor(ppo, obs_dim, num_actions)
    try:
        actor.load_state_dict(state)
    except RuntimeError as exc:
        raise DataError(f"{checkpoint}: weights do not match the ppo config's architecture "
                        f"(ppo.arch {ppo.arch}): {exc}") from exc
    return actor.eval()

"""Export the actor, observation normaliser included, to TorchScript and ONNX and check both.

The exported function is ``actions = policy(obs)``: ``obs`` is the actor's observation vector (the
env's ``policy`` group, unnormalised, shape (B, obs_dim); for an actor with a history window H, the
Transformer, the ``policy_history`` group, shape (B, H·obs_dim) with obs_dim = H × one observation),
``actions`` the deterministic action (the Gaussian mean, shape (B, num_actions), in the env's action
units). The DDPM actor's export is its K-step reverse chain unrolled (x_K = 0, so it is deterministic). The empirical normaliser of
rsl-rl sits inside both files, so a robot-side runtime feeds raw observations.

Both files are checked against the live actor on random observations drawn around the
normaliser's own statistics (so the normalisation is exercised, not bypassed): TorchScript and
onnxruntime must agree with PyTorch within ``atol`` (1e-5 by default), or :class:`ExportMismatch`.
"""

from __future__ import annotations

import copy
import inspect
import json
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Protocol, cast

import numpy as np
import torch
from torch import nn

from tiangou.errors import ExportMismatch
from tiangou.paths import atomic_write


@dataclass
class ExportResult:
    """Files written by :func:`export_policy` and how closely they match the actor."""

    torchscript: str  #: path of the TorchScript module
    onnx: str  #: path of the ONNX model (input "obs", output "actions", dynamic batch)
    obs_dim: int  #: inputs of the exported function (history × one policy observation)
    num_actions: int
    max_abs_diff_torchscript: float
    max_abs_diff_onnx: float
    samples: int
    history: int = 1  #: policy observations per input (H of the Transformer, else 1)

    def to_dict(self) -> dict:
        return asdict(self)


def _probe_observations(actor: nn.Module, obs_dim: int, samples: int, seed: int) -> torch.Tensor:
    """Random observations: N(mean, (3·std)²) of the actor's normaliser, or N(0, 9) without one."""
    g = torch.Generator().manual_seed(seed)
    x = torch.randn(samples, obs_dim, generator=g) * 3.0
    norm = getattr(actor, "obs_normalizer", None)
    if norm is not None and hasattr(norm, "_mean"):
        x = x * norm._std.detach().cpu() + norm._mean.detach().cpu()
    return x


class _Exportable(Protocol):
    """What export needs of an actor besides being a module: rsl-rl's model classes and ours have these
    (``nn.Module.__getattr__`` types every attribute as a tensor or a module, so they are named here)."""

    obs_dim: int

    def as_onnx(self, *args: Any, **kwargs: Any) -> nn.Module: ...

    def as_jit(self) -> nn.Module: ...


def _onnx_module(actor: nn.Module) -> nn.Module:
    """``actor.as_onnx()`` across rsl-rl-lib releases: 5.5.0/5.5.1 take ``verbose``, 5.5.2 takes nothing."""
    exportable = cast(_Exportable, actor)
    if "verbose" in inspect.signature(exportable.as_onnx).parameters:
        return exportable.as_onnx(verbose=False)
    return exportable.as_onnx()


def export_policy(actor: nn.Module, out_dir: str | Path, samples: int = 256, atol: float = 1e-5,
                  seed: int = 0, stem: str = "policy") -> ExportResult:
    """Write ``<stem>.pt`` (TorchScript) and ``<stem>.onnx`` of ``actor`` into ``out_dir`` and check them.

    actor: an rsl-rl ``MLPModel`` or one of :mod:`tiangou.learn.models` (they provide
    ``as_jit``/``as_onnx``, which copy the normaliser, the network and the deterministic head). Returns an :class:`ExportResult`; also writes
    ``<stem>.json`` with the same fields for the robot side.
    """
    import onnxruntime as ort

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    actor = copy.deepcopy(actor).cpu().eval()
    obs_dim = int(cast(_Exportable, actor).obs_dim)

    # each file whole or not at all (atomic_write): the bundle, the registry and the robot read them
    jit_path = out / f"{stem}.pt"
    scripted = torch.jit.script(cast(_Exportable, actor).as_jit().cpu().eval())
    with atomic_write(jit_path) as tmp:
        scripted.save(str(tmp))

    onnx_path = out / f"{stem}.onnx"
    onnx_module = _onnx_module(actor).cpu().eval()
    # the TorchScript-based exporter: no extra graph rewrites, and a named dynamic batch axis
    with atomic_write(onnx_path) as tmp:
        torch.onnx.export(onnx_module, (torch.zeros(1, obs_dim),), str(tmp), dynamo=False,
                          export_params=True, opset_version=18, input_names=["obs"], output_names=["actions"],
                          dynamic_axes={"obs": {0: "batch"}, "actions": {0: "batch"}})

    x = _probe_observations(actor, obs_dim, samples, seed)
    with torch.no_grad():
        reference = cast(_Exportable, actor).as_jit().eval()(x).numpy()  # the un-scripted eager module: ground truth
        from_jit = torch.jit.load(str(jit_path))(x).numpy()
    session = ort.InferenceSession(str(onnx_path), providers=["CPUExecutionProvider"])
    from_onnx = session.run(["actions"], {"obs": x.numpy().astype(np.float32)})[0]
    d_jit = float(np.max(np.abs(from_jit - reference)))
    d_onnx = float(np.max(np.abs(from_onnx - reference)))
    result = ExportResult(str(jit_path), str(onnx_path), obs_dim, int(reference.shape[1]), d_jit, d_onnx, samples,
                          int(getattr(actor, "history", None) or 1))
    with atomic_write(out / f"{stem}.json") as tmp:
        tmp.write_text(json.dumps(result.to_dict(), indent=2))
    if not (d_jit <= atol and d_onnx <= atol):
        raise ExportMismatch(f"exported policy differs from the actor: TorchScript {d_jit:.3g}, "
                             f"ONNX {d_onnx:.3g} (tolerance {atol:g}) on {samples} random observations")
    return result

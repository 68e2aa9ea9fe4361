"""The deploy bundle: one zip with everything the robot-side agent needs to run a policy.

Members (read into memory, never extracted to disk by name, so a crafted zip cannot write files):

- ``policy.pt`` — TorchScript, ``actions = policy(obs)`` (normaliser inside; :mod:`tiangou.learn.export`);
  ``obs`` is the last ``layout["history"]`` policy observations, oldest first, flattened (1 for
  an MLP or DDPM actor, H for the Transformer; :mod:`tiangou.sim.history`);
- ``policy.onnx`` — the same in ONNX (optional);
- ``reference.npz`` — per clip ``i``: ``q_i`` (K, 12), ``root_pos_i`` (K, 3), ``root_quat_i`` (K, 4),
  ``phase_command_i`` (K, 5), at the control rate (the training env's :class:`~tiangou.sim.motion_table.MotionTable`);
- ``deploy.json`` — ``layout`` (:class:`~tiangou.deploy.layout.PolicyLayout`, from :func:`policy_layout_of`:
  robot, joints, observation blocks, action parametrisation, control rate, PD gains, the PD torque clamp
  and ``safety``, the command limits the policy was trained under), ``clips`` (name, frames, loop frame),
  ``unit_offset`` (12,) [rad per kg] and ``mass_kg`` (the gravity offset τ_static/Kp = unit_offset · mass).

The zip is written with fixed timestamps, so the same policy and clips give the same SHA-256.
"""

from __future__ import annotations

import hashlib
import io
import json
import zipfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from tiangou.config import canonical_json
from tiangou.deploy.layout import PolicyLayout
from tiangou.deploy.reference import ReferenceClip, loop_frame
from tiangou.errors import DeployError, RobotSpecError
from tiangou.paths import atomic_write

if TYPE_CHECKING:
    from tiangou.learn.config import PPOConfig
    from tiangou.learn.export import ExportResult
    from tiangou.motion.clip import MotionClip
    from tiangou.robots.spec import RobotSpec
    from tiangou.sim.config import EnvConfig

#: the deploy bundle's file name, in an export folder and among a registered model's extra files
BUNDLE_NAME = "deploy_bundle.zip"

MAX_MEMBER_BYTES = 512 * 2**20
_FIXED_TIME = (2020, 1, 1, 0, 0, 0)


def policy_layout_of(env_cfg: EnvConfig, spec: RobotSpec, history: int = 1) -> PolicyLayout:
    """The observation/action contract of a policy trained in env ``env_cfg`` on robot ``spec``.

    history: policy observations per policy input (the Transformer's window H; 1 otherwise).
    ``safety``: the window the env's safety clamp applies (the robot's limits unless
    ``env.safety_clamp`` sets them), left out for a robot that declares none.
    """
    from tiangou.sim.observations import policy_layout, policy_size

    horizon = [int(h) for h in env_cfg.ref_horizon]
    try:
        safety = env_cfg.safety_clamp.limits(spec)
    except RobotSpecError:  # the robot declares no command limits: nothing to record
        safety = None
    return PolicyLayout(
        robot=spec.name,
        joints=list(spec.joint_names),
        obs_dim=policy_size(len(horizon)),
        obs_layout=[tuple(b) for b in policy_layout(horizon)],
        ref_horizon=horizon,
        history=int(history),
        num_actions=12,
        action_mode=env_cfg.action_mode,
        action_scale=float(env_cfg.action_scale),
        action_clip=float(env_cfg.action_clip),
        gravity_offset=bool(env_cfg.gravity_offset),
        control_dt=float(env_cfg.control_dt),
        kp=float(env_cfg.kp or spec.kp),
        kd=float(env_cfg.kd if env_cfg.kd is not None else spec.kd),
        torque_limit=float(env_cfg.torque_limit if env_cfg.torque_limit is not None else max(spec.torque_limits)),
        safety=safety,
    )


def bundle_checkpoint(checkpoint: str | Path, ppo: PPOConfig, env_cfg: EnvConfig, clip_paths: Sequence[str | Path],
                      out_dir: str | Path) -> tuple[ExportResult, dict[str, Any]]:
    """A training checkpoint as a robot takes it: TorchScript + ONNX (:func:`tiangou.learn.export_checkpoint`,
    checked equal) and the bundle beside them (``out_dir/deploy_bundle.zip``, its clips loaded from
    ``clip_paths`` as the training loaded them, its observation window the exported policy's); the
    export's result and :func:`build_bundle`'s. What the train stage registers and the tools write."""
    from tiangou.learn import export_checkpoint
    from tiangou.learn.setup import reference_clips
    from tiangou.robots.spec import load_robot

    result = export_checkpoint(checkpoint, ppo, out_dir)
    bundle = build_bundle(Path(out_dir) / BUNDLE_NAME, result.torchscript, reference_clips(clip_paths, env_cfg.robot),
                          env_cfg, load_robot(env_cfg.robot), onnx=result.onnx, history=result.history)
    return result, bundle


def build_bundle(out: str | Path, torchscript: str | Path, clips: list[MotionClip], env_cfg: EnvConfig, spec: RobotSpec,
                 onnx: str | Path | None = None, history: int = 1) -> dict[str, Any]:
    """Write the bundle to ``out``; returns ``{"path", "sha256", "size", "layout"}``.

    ``clips``: the MotionClips the policy was trained on; ``env_cfg``: its env section;
    ``history``: the policy's observation window (``ExportResult.history``).
    """
    from tiangou.robots.stand import static_stand_torque
    from tiangou.robots.urdf_model import parse_urdf
    from tiangou.sim.motion_table import MotionTable

    layout = policy_layout_of(env_cfg, spec, history).to_json()
    table = MotionTable.for_env(clips, env_cfg, spec.name)
    arrays: dict[str, np.ndarray] = {}
    meta = []
    for i, (start, n) in enumerate(zip(table.offsets.tolist(), table.lengths.tolist(), strict=True)):
        sl = slice(start, start + n)
        arrays[f"q_{i}"], arrays[f"root_pos_{i}"] = table.q[sl], table.root_pos[sl]
        arrays[f"root_quat_{i}"], arrays[f"phase_command_{i}"] = table.root_quat[sl], table.phase_command[sl]
        gaits = clips[i].gaits
        meta.append({"name": gaits[0] if len(gaits) == 1 else ",".join(gaits) or f"clip{i}", "frames": n,
                     "loop": int(table.loops[i]) if table.loop_mode == "wrap" else loop_frame(table.q[sl])})
    npz = io.BytesIO()
    # numpy's stubs: **kwds is matched against the allow_pickle: bool keyword too
    np.savez(npz, **arrays)  # type: ignore[arg-type]
    from tiangou.retarget.feasibility import stand_pose

    stand_q = stand_pose(spec, clips)
    info = {"layout": layout, "clips": meta, "mass_kg": float(parse_urdf(spec.urdf_path).total_mass),
            **({"stand_q": stand_q.tolist()} if stand_q is not None else {}),
            "unit_offset": (static_stand_torque(spec, 1.0, getattr(env_cfg, "gravity_offset_share", "equal"))
                            / layout["kp"]).tolist()}
    members = {"deploy.json": canonical_json(info).encode(), "reference.npz": npz.getvalue(),
               "policy.pt": Path(torchscript).read_bytes()}
    if onnx is not None:
        members["policy.onnx"] = Path(onnx).read_bytes()
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        for name, payload in members.items():
            z.writestr(zipfile.ZipInfo(name, _FIXED_TIME), payload, zipfile.ZIP_DEFLATED)
    data = buf.getvalue()
    out = Path(out)
    with atomic_write(out) as tmp:
        tmp.write_bytes(data)
    return {"path": str(out), "sha256": hashlib.sha256(data).hexdigest(), "size": len(data), "layout": layout}


class Policy:
    """A loaded policy: ``policy(obs)`` with obs (obs_dim,) float → action (12,) float64."""

    def __init__(self, runtime: str, model: Any):
        self.runtime = runtime
        self._model = model

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        x = np.asarray(obs, dtype=np.float32).reshape(1, -1)
        if self.runtime == "onnx":
            return np.asarray(self._model.run(["actions"], {"obs": x})[0][0], dtype=float)
        import torch

        with torch.no_grad():
            return self._model(torch.from_numpy(x))[0].numpy().astype(float)


@dataclass
class Bundle:
    """A verified bundle in memory: its info (``deploy.json``, the layout as written), clips and policy,
    and the layout read (:class:`~tiangou.deploy.layout.PolicyLayout`)."""

    info: dict[str, Any]
    clips: list[ReferenceClip]
    policy: Policy
    layout: PolicyLayout


class _Members:
    """The members of a bundle's zip, read into memory with a size limit; errors name the member."""

    def __init__(self, data: bytes, where: str):
        self.where = where
        try:
            self.zip = zipfile.ZipFile(io.BytesIO(data))
        except zipfile.BadZipFile as exc:
            raise DeployError(f"{where}: not a zip ({exc})") from None

    def __getitem__(self, name: str) -> bytes:
        try:
            zi = self.zip.getinfo(name)
        except KeyError:
            raise DeployError(f"{self.where}: no member {name!r}") from None
        if zi.file_size > MAX_MEMBER_BYTES:
            raise DeployError(f"{self.where}: {name} is {zi.file_size} bytes (limit {MAX_MEMBER_BYTES})")
        return self.zip.read(zi)

    def info(self) -> dict[str, Any]:
        try:
            info = json.loads(self["deploy.json"])
        except ValueError as exc:
            raise DeployError(f"{self.where}: deploy.json is not JSON ({exc})") from None
        if not isinstance(info, dict) or not {"layout", "clips"} <= info.keys():
            raise DeployError(f"{self.where}: deploy.json malformed (expected 'layout' and 'clips')")
        return info


def policy_history(layout: dict[str, Any] | PolicyLayout) -> int:
    """The layout's observation window (bundles from before the Transformer have none: 1)."""
    if isinstance(layout, PolicyLayout):
        return layout.history
    return int(layout.get("history", 1))


def bundle_info(data: bytes, where: str = "bundle") -> dict[str, Any]:
    """``deploy.json`` of a bundle (layout, clips, gravity offset) without loading the policy."""
    return _Members(data, where).info()


def read_bundle(data: bytes, runtime: str = "torchscript", where: str = "bundle") -> Bundle:
    """Parse and load a bundle from bytes; a malformed one raises :class:`DeployError` naming the member."""
    member = _Members(data, where)
    info = member.info()
    layout, metas = PolicyLayout.parse(info["layout"], f"{where}: deploy.json layout"), info["clips"]
    try:
        npz = np.load(io.BytesIO(member["reference.npz"]), allow_pickle=False)
        clips = [ReferenceClip(m["name"], npz[f"q_{i}"], npz[f"root_pos_{i}"], npz[f"root_quat_{i}"],
                               npz[f"phase_command_{i}"], int(m["loop"])) for i, m in enumerate(metas)]
    except (KeyError, ValueError, TypeError) as exc:
        raise DeployError(f"{where}: reference.npz malformed ({exc!r})") from None
    if runtime == "onnx":
        import onnxruntime as ort

        model: Any = ort.InferenceSession(member["policy.onnx"], providers=["CPUExecutionProvider"])
    else:
        import torch

        try:
            model = torch.jit.load(io.BytesIO(member["policy.pt"]), map_location="cpu").eval()
        except RuntimeError as exc:
            raise DeployError(f"{where}: policy.pt is not a TorchScript module ({exc})") from None
    policy = Policy(runtime, model)
    inputs = layout.obs_dim * layout.history
    try:
        probe = policy(np.zeros(inputs))
    except Exception as exc:  # a policy of another input size: TorchScript and onnxruntime raise their own errors
        raise DeployError(f"{where}: the policy does not take {inputs} inputs ({layout.obs_dim} observations × "
                          f"history {layout.history}, as the layout says): {str(exc).splitlines()[0]}") from None
    if probe.shape != (layout.num_actions,):
        raise DeployError(f"{where}: the policy maps {inputs} inputs to shape {probe.shape}, "
                          f"the layout says {layout.num_actions} actions")
    return Bundle(info, clips, policy, layout)

"""Policy push over LCM: the deploying side (:class:`Pusher`) and the robot side (:class:`PushReceiver`).

Protocol (types in ``lcm_types/policy_push.lcm``):

1. the pusher sends a signed manifest, then every chunk of the bundle (paced, ``chunks_per_ms``);
2. it sends a commit (``final = false``) and waits ``ack_timeout_s`` for an acknowledgement;
3. the receiver answers INCOMPLETE with the missing chunk indices, the pusher resends them and
   commits again, up to ``retries`` times; the last commit is ``final``, and a push still missing
   chunks then is rejected as truncated;
4. with every chunk in, the receiver checks, in order: signature (HMAC-SHA256 over the manifest, so
   a wrong key or a forged manifest stops here), size and SHA-256 of the reassembled bundle, the
   layout against the robot, the version against the running one (older only with ``rollback``),
   and finally that the bundle loads and the policy maps the layout's observation to its actions.
   Then it answers ACCEPTED or REJECTED with the reason. Nothing changes on a rejection: the last
   good policy keeps running.

A manifest is also rejected at once (before any chunk) when its signature or layout is wrong, so a
pusher learns the reason without sending megabytes.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
import uuid
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

from tiangou.config import canonical_json
from tiangou.deploy import signing
from tiangou.deploy.lcm_types import (
    policy_ack_lcmt,
    policy_chunk_lcmt,
    policy_commit_lcmt,
    policy_manifest_lcmt,
)
from tiangou.deploy.wire import now_us
from tiangou.errors import DeployError

MANIFEST = "tiangou_policy_manifest"
CHUNK = "tiangou_policy_chunk"
COMMIT = "tiangou_policy_commit"
ACK = "tiangou_policy_ack"

ACCEPTED, REJECTED, INCOMPLETE = 0, 1, 2
STATUS_NAMES = {ACCEPTED: "accepted", REJECTED: "rejected", INCOMPLETE: "incomplete"}


def make_manifest(data: bytes, key: bytes, registry_name: str, version: int, alias: str, layout: dict,
                  chunk_size: int, rollback: bool = False) -> policy_manifest_lcmt:
    """A signed manifest for bundle bytes ``data``."""
    m = policy_manifest_lcmt()
    m.timestamp_us = now_us()
    m.push_id = uuid.uuid4().hex
    m.policy_id = f"{registry_name}/{version}"
    m.registry_name = registry_name
    m.version = int(version)
    m.alias = alias or ""
    m.sha256 = hashlib.sha256(data).hexdigest()
    m.size = len(data)
    m.chunk_size = int(chunk_size)
    m.num_chunks = max(1, math.ceil(len(data) / chunk_size))
    m.layout_json = canonical_json(layout)
    m.rollback = bool(rollback)
    m.signature = signing.sign(m, key)
    return m


def chunk_messages(m: policy_manifest_lcmt, data: bytes) -> list[policy_chunk_lcmt]:
    out = []
    for i in range(m.num_chunks):
        c = policy_chunk_lcmt()
        c.push_id = m.push_id
        c.index = i
        piece = data[i * m.chunk_size:(i + 1) * m.chunk_size]
        c.size = len(piece)
        c.data = piece
        out.append(c)
    return out


def ack_message(push_id: str, policy_id: str, version: int, status: int, reason: str = "",
                missing: list[int] | None = None, running: tuple[str, int] = ("", 0)) -> policy_ack_lcmt:
    a = policy_ack_lcmt()
    a.timestamp_us = now_us()
    a.push_id, a.policy_id, a.version, a.status, a.reason = push_id, policy_id, int(version), int(status), reason
    a.missing = list(missing or [])[:4096]
    a.num_missing = len(a.missing)
    a.running_policy_id, a.running_version = running
    return a


@dataclass
class PushResult:
    """What became of a push."""

    accepted: bool
    status: str
    reason: str
    push_id: str
    policy_id: str
    version: int
    attempts: int
    resent_chunks: int
    seconds: float
    bytes: int
    running_policy_id: str = ""
    running_version: int = 0

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


class Pusher:
    """Sends one bundle to a robot agent over ``lc`` and waits for its verdict.

    ``pump(timeout_s)`` handles incoming messages; by default ``lc.handle_timeout``. An in-process
    test passes a function that also runs the agent's loop on the same LCM instance.
    """

    def __init__(self, lc: Any, chunks_per_ms: float = 2.0, ack_timeout_s: float = 5.0, retries: int = 3,
                 pump: Callable[[float], None] | None = None):
        self.lc = lc
        self.chunks_per_ms = chunks_per_ms
        self.ack_timeout_s = ack_timeout_s
        self.retries = retries
        self.pump = pump or (lambda t: lc.handle_timeout(max(1, int(t * 1000))))
        self._acks: list[policy_ack_lcmt] = []
        self._sub = lc.subscribe(ACK, lambda _c, data: self._acks.append(policy_ack_lcmt.decode(data)))

    def close(self) -> None:
        self.lc.unsubscribe(self._sub)

    def _send_chunks(self, chunks: list[policy_chunk_lcmt]) -> None:
        t0 = time.monotonic()
        for n, c in enumerate(chunks):
            self.lc.publish(CHUNK, c.encode())
            ahead = (n + 1) / (self.chunks_per_ms * 1000.0) - (time.monotonic() - t0)
            if ahead > 0:
                time.sleep(ahead)

    def _wait(self, push_id: str, timeout: float) -> policy_ack_lcmt | None:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            for i, a in enumerate(self._acks):
                if a.push_id == push_id:
                    return self._acks.pop(i)
            self.pump(min(0.01, max(end - time.monotonic(), 0.001)))
        return None

    def push(self, manifest: policy_manifest_lcmt, data: bytes, drop: Callable[[int, int], bool] | None = None) -> PushResult:
        """Push ``data`` under ``manifest``. ``drop(attempt, index)`` skips sending a chunk (tests of loss)."""
        t0 = time.monotonic()
        chunks = chunk_messages(manifest, data)
        self.lc.publish(MANIFEST, manifest.encode())
        early = self._wait(manifest.push_id, 0.05)  # a manifest rejected at once (signature, layout)
        if early is not None and early.status == REJECTED:
            return self._result(manifest, early, 0, 0, t0, len(data))
        to_send = list(range(len(chunks)))
        resent = 0
        ack = None
        for attempt in range(self.retries + 1):
            self._send_chunks([chunks[i] for i in to_send if drop is None or not drop(attempt, i)])
            commit = policy_commit_lcmt()
            commit.push_id, commit.attempt, commit.final = manifest.push_id, attempt, attempt == self.retries
            self.lc.publish(COMMIT, commit.encode())
            ack = self._wait(manifest.push_id, self.ack_timeout_s)
            if ack is None:
                if attempt == self.retries:
                    raise DeployError(f"no acknowledgement from the robot agent within {self.ack_timeout_s:g} s "
                                      f"after {attempt + 1} commits (is `tiangou robot-agent` running on this LCM URL?)")
                self.lc.publish(MANIFEST, manifest.encode())  # the agent may have missed the manifest
                to_send = list(range(len(chunks)))
                continue
            if ack.status != INCOMPLETE:
                return self._result(manifest, ack, attempt + 1, resent, t0, len(data))
            to_send = [int(i) for i in ack.missing if 0 <= int(i) < len(chunks)]
            resent += len(to_send)
        assert ack is not None
        return self._result(manifest, ack, self.retries + 1, resent, t0, len(data))

    @staticmethod
    def _result(m, ack, attempts: int, resent: int, t0: float, size: int) -> PushResult:
        return PushResult(ack.status == ACCEPTED, STATUS_NAMES.get(ack.status, str(ack.status)), ack.reason, m.push_id,
                          m.policy_id, m.version, attempts, resent, time.monotonic() - t0, size,
                          ack.running_policy_id, ack.running_version)


@dataclass
class _Incoming:
    manifest: policy_manifest_lcmt
    chunks: dict[int, bytes] = field(default_factory=dict)


class PushReceiver:
    """The robot side: reassembles pushes and decides (module docstring, step 4).

    ``check_layout(layout) -> str | None`` returns why a layout does not fit the robot; ``running()``
    gives (policy_id, version) of what runs; ``load(manifest, data) -> str | None`` loads a verified
    bundle, returning why it failed. ``publish(ack)`` sends an acknowledgement.
    """

    MAX_PENDING = 4

    def __init__(self, key: bytes, check_layout: Callable[[dict], str | None], running: Callable[[], tuple[str, int]],
                 load: Callable[[policy_manifest_lcmt, bytes], str | None], publish: Callable[[policy_ack_lcmt], None]):
        self.key = key
        self.check_layout, self.running, self.load, self.publish = check_layout, running, load, publish
        self.pending: dict[str, _Incoming] = {}
        self.verdicts: dict[str, policy_ack_lcmt] = {}  # push_id -> final answer, resent on repeated commits

    def _reject(self, m: policy_manifest_lcmt, reason: str) -> None:
        self.pending.pop(m.push_id, None)
        ack = ack_message(m.push_id, m.policy_id, m.version, REJECTED, reason, running=self.running())
        self.verdicts[m.push_id] = ack
        self.publish(ack)

    def check_manifest(self, m: policy_manifest_lcmt) -> str | None:
        """Why a manifest is refused before any chunk (signature, layout, version, sizes), or None."""
        if not signing.verify(m, self.key):
            return "signature does not verify with this robot's key (wrong key, or the manifest was altered)"
        try:
            layout = json.loads(m.layout_json)
        except ValueError as exc:
            return f"layout_json is not JSON ({exc})"
        bad = self.check_layout(layout)
        if bad:
            return f"layout does not match this robot: {bad}"
        run_id, run_version = self.running()
        if run_id and m.version < run_version and not m.rollback:
            return (f"version {m.version} is older than the running {run_id} (version {run_version}); "
                    f"push with --rollback to go back")
        if m.num_chunks < 1 or m.size < 0 or m.chunk_size < 1 or m.num_chunks != max(1, math.ceil(m.size / m.chunk_size)):
            return f"inconsistent sizes: {m.size} bytes in {m.num_chunks} chunks of {m.chunk_size}"
        return None

    @staticmethod
    def check_data(m: policy_manifest_lcmt, data: bytes) -> str | None:
        """Why the bytes are not the bundle the (verified) manifest describes (size, SHA-256), or None."""
        if len(data) != m.size:
            return f"size mismatch: received {len(data)} bytes, the manifest says {m.size}"
        digest = hashlib.sha256(data).hexdigest()
        if digest != m.sha256:
            return f"sha256 mismatch: received {digest[:16]}…, the manifest says {m.sha256[:16]}… (corrupted chunk)"
        return None

    def on_manifest(self, m: policy_manifest_lcmt) -> None:
        if m.push_id in self.verdicts:
            return
        reason = self.check_manifest(m)
        if reason:
            self._reject(m, reason)
            return
        if m.push_id not in self.pending:
            while len(self.pending) >= self.MAX_PENDING:
                self.pending.pop(next(iter(self.pending)))
            self.pending[m.push_id] = _Incoming(m)

    def on_chunk(self, c: policy_chunk_lcmt) -> None:
        inc = self.pending.get(c.push_id)
        if inc is None or not 0 <= c.index < inc.manifest.num_chunks:
            return
        inc.chunks[int(c.index)] = bytes(c.data)

    def on_commit(self, c: policy_commit_lcmt) -> None:
        if c.push_id in self.verdicts:
            self.publish(self.verdicts[c.push_id])
            return
        inc = self.pending.get(c.push_id)
        if inc is None:
            return  # no manifest seen: the pusher resends it after its timeout
        m = inc.manifest
        missing = [i for i in range(m.num_chunks) if i not in inc.chunks]
        if missing:
            if c.final:
                self._reject(m, f"truncated push: {len(missing)} of {m.num_chunks} chunks never arrived")
            else:
                self.publish(ack_message(m.push_id, m.policy_id, m.version, INCOMPLETE, "", missing, self.running()))
            return
        data = b"".join(inc.chunks[i] for i in range(m.num_chunks))
        reason = self.check_data(m, data) or self.load(m, data)
        if reason:
            self._reject(m, reason)
            return
        self.pending.pop(m.push_id, None)
        ack = ack_message(m.push_id, m.policy_id, m.version, ACCEPTED, "", running=self.running())
        self.verdicts[m.push_id] = ack
        self.publish(ack)

"""The shared key and HMAC-SHA256 signatures of policy manifests.

The key is 32 random bytes written as hex, held by the deploying machine and the robot: in the
environment variable named by ``deploy.agent.key_env`` (``TIANGOU_DEPLOY_KEY``) or in a key file
(``deploy.agent.key_file``). ``tiangou keygen --out FILE`` makes one. The signature covers
every manifest field except itself, as canonical JSON (:func:`manifest_payload`); the manifest
carries the bundle's SHA-256, so a valid signature vouches for every byte of the policy.
"""

from __future__ import annotations

import hashlib
import hmac
import os
import secrets
from pathlib import Path

from tiangou.config import canonical_json
from tiangou.errors import DeployError

KEY_BYTES = 32
HOW_TO_MAKE_A_KEY = ("make one with `tiangou keygen --out deploy.key`, then set {env}=$(cat deploy.key) "
                     "or pass --key-file deploy.key, on the robot and on the deploying machine")

#: manifest fields covered by the signature, in the .lcm order
SIGNED_FIELDS = ("timestamp_us", "push_id", "policy_id", "registry_name", "version", "alias", "sha256", "size",
                 "chunk_size", "num_chunks", "layout_json", "rollback")


def generate_key() -> str:
    """A new key, hex."""
    return secrets.token_hex(KEY_BYTES)


def write_key(path: str | Path) -> Path:
    """Write a new key to ``path`` (mode 0600); refuses to overwrite an existing file."""
    path = Path(path)
    if path.exists():
        raise DeployError(f"{path}: exists; refusing to overwrite a key (remove it first)")
    path.parent.mkdir(parents=True, exist_ok=True)
    # written whole under a private name, then linked onto the target: a reader never sees a half-written key,
    # and the link fails (instead of overwriting) if another process made the file meanwhile
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{os.urandom(4).hex()}.partial")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    try:
        with os.fdopen(fd, "w") as f:
            f.write(generate_key() + "\n")
            f.flush()
            os.fsync(f.fileno())
        try:
            os.link(tmp, path)
        except FileExistsError:
            raise DeployError(f"{path}: exists; refusing to overwrite a key (remove it first)") from None
    finally:
        tmp.unlink(missing_ok=True)
    return path


def parse_key(text: str, where: str) -> bytes:
    text = text.strip()
    try:
        key = bytes.fromhex(text)
    except ValueError:
        raise DeployError(f"{where}: the key must be hex (64 hex digits from `tiangou keygen`)") from None
    if len(key) < 16:
        raise DeployError(f"{where}: the key is {len(key)} bytes; at least 16 are needed (keygen writes 32)")
    return key


def load_key(env: str = "TIANGOU_DEPLOY_KEY", key_file: str | Path | None = None) -> bytes:
    """The shared key from ``$env``, else ``key_file``; no key is a :class:`DeployError` saying how to make one."""
    if os.environ.get(env):
        return parse_key(os.environ[env], f"${env}")
    if key_file is not None:
        path = Path(key_file)
        if not path.exists():
            raise DeployError(f"key file {path} does not exist; " + HOW_TO_MAKE_A_KEY.format(env=env))
        return parse_key(path.read_text(), str(path))
    raise DeployError(f"no deploy key: ${env} is not set and no key file was given; " + HOW_TO_MAKE_A_KEY.format(env=env))


def manifest_payload(msg) -> bytes:
    """Canonical JSON of the signed manifest fields."""
    return canonical_json({k: getattr(msg, k) for k in SIGNED_FIELDS}).encode()


def sign(msg, key: bytes) -> str:
    return hmac.new(key, manifest_payload(msg), hashlib.sha256).hexdigest()


def verify(msg, key: bytes) -> bool:
    return hmac.compare_digest(sign(msg, key), str(msg.signature))

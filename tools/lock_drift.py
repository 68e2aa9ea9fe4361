"""List how the packages of the running environment differ from a pip-compile lock.

Usage: ``python tools/lock_drift.py requirements.lock`` (what ``make test-latest`` runs in its
throw-away venv). Prints one line per package whose installed version is not the locked one, then
the packages installed but not locked and locked but not installed; exits 0 (drift is a report,
the suite that follows says whether it matters).
"""

from __future__ import annotations

import re
import sys
from importlib import metadata
from pathlib import Path

from packaging.utils import canonicalize_name as canonical

_PIN = re.compile(r"^([A-Za-z0-9][A-Za-z0-9._-]*)==([^\s;#]+)")
#: installed into every venv, or the project itself: not part of the lock's comparison
_IGNORED = {"tiangou", "pip", "setuptools", "wheel"}


def read_lock(path: Path) -> dict[str, str]:
    """``{name: version}`` of every ``name==version`` line of a pip-compile output."""
    pins: dict[str, str] = {}
    for n, line in enumerate(path.read_text().splitlines(), 1):
        line = line.strip()
        if not line or line.startswith("#") or line.startswith("-"):
            continue
        m = _PIN.match(line)
        if not m:
            raise SystemExit(f"{path}:{n}: expected 'name==version', got {line!r}")
        pins[canonical(m[1])] = m[2]
    return pins


def installed() -> dict[str, str]:
    return {canonical(d.metadata["Name"]): d.version for d in metadata.distributions() if d.metadata["Name"]}


def public(version: str) -> str:
    """The version without its local label (2.13.0+cpu → 2.13.0), as the lock writes torch."""
    return version.split("+", 1)[0]


def main(argv: list[str]) -> int:
    if len(argv) != 1:
        print(__doc__, file=sys.stderr)
        return 2
    lock, have = read_lock(Path(argv[0])), installed()
    changed = sorted(n for n in set(lock) & set(have) - _IGNORED if public(have[n]) != lock[n])
    extra = sorted(set(have) - set(lock) - _IGNORED)
    missing = sorted(set(lock) - set(have) - _IGNORED)
    print(f"== drift from {argv[0]}: {len(changed)} changed, {len(extra)} not in the lock, {len(missing)} locked but not installed")
    width = max([len(n) for n in changed + extra + missing] + [7])
    for n in changed:
        print(f"  {n:<{width}}  lock {lock[n]:<14} latest {have[n]}")
    for n in extra:
        print(f"  {n:<{width}}  not in the lock  latest {have[n]}")
    for n in missing:
        print(f"  {n:<{width}}  lock {lock[n]:<14} not installed")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

"""Generate the Python of the deploy LCM types with ``lcm-gen`` (shipped in the ``lcm`` wheel).

``python tools/gen_lcm_types.py`` (``make lcm-types``) rewrites ``tiangou/deploy/lcm_types/*.py`` from the
``.lcm`` files beside them. The structs declare no LCM package (the walk-these-ways types do not, and the
fingerprint must match theirs); ``--package-prefix`` places the modules in ``tiangou.deploy.lcm_types`` so
they import as an ordinary package, with no ``sys.path`` edits. ``tests/deploy/test_wire.py`` regenerates
into a temporary folder and fails when the committed files are stale.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TYPES = ROOT / "tiangou" / "deploy" / "lcm_types"
PREFIX = "tiangou.deploy.lcm_types"


def lcm_gen() -> str:
    found = shutil.which("lcm-gen", path=str(Path(sys.executable).parent)) or shutil.which("lcm-gen")
    if not found:
        raise SystemExit("lcm-gen not found: it ships in the lcm wheel (pip install lcm)")
    return found


def generate(out: Path) -> list[Path]:
    """Write the generated modules (and the package's ``__init__.py``) into ``out``; return their paths."""
    sources = sorted(TYPES.glob("*.lcm"))
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run([lcm_gen(), "--python", "--ppath", tmp, "--package-prefix", PREFIX, *map(str, sources)],
                       check=True, capture_output=True, text=True)
        made = Path(tmp, *PREFIX.split("."))
        out.mkdir(parents=True, exist_ok=True)
        written = []
        for path in sorted(made.glob("*.py")):
            target = out / path.name
            shutil.copyfile(path, target)
            written.append(target)
    return written


if __name__ == "__main__":
    for p in generate(TYPES):
        print(p.relative_to(ROOT))

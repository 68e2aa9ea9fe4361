"""An import budget: the CLI, and every module a command that trains nothing loads, import no torch.

Each check runs in a fresh interpreter (this session has torch loaded already). A module-level
``import torch`` (or rsl-rl, whose writers pull torch, TensorBoard, W&B and Neptune) added anywhere on
these paths fails it, with the chain that brought it in.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

#: modules a cache hit, `tiangou deploy` and `tiangou evaluate` on an evaluated version must not load
FORBIDDEN = ("torch", "rsl_rl", "tensorboard", "wandb", "neptune")

#: the CLI (every command module registers at import), then the flows and tasks of commands that train nothing
#: — their training tasks included, which a cache hit imports to read its record
PATHS = {
    "cli": ["flows.cli"],
    "transfer (cached)": ["flows.cli", "flows.transfer", "tasks.train", "tasks.evaluate", "tasks.deploy", "tasks.retarget",
                          "tasks.go1", "tasks.robots", "tasks.ingest", "flows.ablation", "flows.stage_runner"],
    "deploy": ["flows.cli", "flows.deploy", "flows.local_server"],
    "evaluate": ["flows.cli", "flows.evaluate"],
}

_PROBE = r"""
import importlib, json, sys
loaded_by = {}
class Spy:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in FORBIDDEN and name not in loaded_by:
            import traceback
            frames = [f for f in traceback.extract_stack() if "importlib" not in f.filename][-6:]
            loaded_by[name] = [f"{f.filename.rsplit('/', 2)[-2:]}:{f.lineno}" for f in frames]
        return None
FORBIDDEN = %r
sys.meta_path.insert(0, Spy())
for m in %r:
    importlib.import_module(m)
print(json.dumps({"loaded": sorted({m.split(".")[0] for m in sys.modules} & set(FORBIDDEN)),
                  "by": {k: v for k, v in loaded_by.items() if "." not in k}}))
"""


@pytest.mark.parametrize("path", list(PATHS), ids=list(PATHS))
def test_non_training_paths_import_no_torch(path):
    code = _PROBE % (FORBIDDEN, PATHS[path])
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=os.environ.copy(), timeout=300)
    assert out.returncode == 0, out.stderr[-3000:]
    result = json.loads(out.stdout.strip().splitlines()[-1])
    assert result["loaded"] == [], f"{path}: imports {result['loaded']}; first imported from {result['by']}"


def test_the_probe_sees_a_torch_import():
    """The check above can fail: a module that imports torch is reported."""
    code = _PROBE % (FORBIDDEN, ["tasks.mlflow_writer"])
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=os.environ.copy(), timeout=300)
    assert out.returncode == 0, out.stderr[-3000:]
    assert "torch" in json.loads(out.stdout.strip().splitlines()[-1])["loaded"]

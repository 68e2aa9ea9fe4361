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


# --- layering: the library knows nothing of its flows; importing tasks has no side effects -------------------

_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
#: what the library (tiangou/) must never load: the orchestration and tracking layers, and the layers above it
LIBRARY_FORBIDDEN = ("prefect", "mlflow", "tasks", "flows")


def _modules(package: str) -> list[str]:
    """Every module of ``package`` (a top-level folder of the project), generated LCM types left out."""
    from pathlib import Path

    root = Path(_ROOT)
    out = []
    for path in sorted((root / package).rglob("*.py")):
        if "lcm_types" in path.parts:
            continue
        rel = path.relative_to(root).with_suffix("")
        parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
        out.append(".".join(parts))
    return out


def _run(code: str, env: dict[str, str] | None = None) -> dict:
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=_ROOT,
                         env=env or os.environ.copy(), timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


_LIBRARY_PROBE = r"""
import importlib, json, sys
failed = {}
for m in %r:
    try:
        importlib.import_module(m)
    except ImportError as exc:  # an optional backend (mujoco_warp) that is not installed
        failed[m] = str(exc)
print(json.dumps({"loaded": sorted({m.split(".")[0] for m in sys.modules} & set(%r)), "failed": failed}))
"""


def test_the_library_imports_no_orchestration_and_no_upper_layer():
    """Every tiangou module imported in one fresh interpreter leaves Prefect, MLflow, tasks and flows unloaded."""
    result = _run(_LIBRARY_PROBE % (_modules("tiangou"), LIBRARY_FORBIDDEN))
    assert result["loaded"] == [], f"the library imports {result['loaded']}"
    assert set(result["failed"]) <= {m for m in _modules("tiangou") if "warp" in m}, result["failed"]


def test_the_library_probe_sees_a_forbidden_import():
    result = _run(_LIBRARY_PROBE % (["tasks.stage_store"], LIBRARY_FORBIDDEN))
    assert {"prefect", "tasks"} <= set(result["loaded"])


def test_importing_tasks_makes_no_folder_and_installs_no_hook(tmp_path):
    """``import tasks`` (and the modules a key computation uses) sets environment defaults only."""
    state = tmp_path / "state"
    env = {**os.environ, "TIANGOU_HOME": str(state)}
    for key in ("PREFECT_HOME", "MLFLOW_TRACKING_URI", "PREFECT_LOCAL_STORAGE_PATH"):
        env.pop(key, None)
    code = r"""
import json, sys
hooks = []
real = sys.addaudithook
sys.addaudithook = lambda hook: (hooks.append(hook), real(hook))[1]
import os, tasks, tasks.settings, tasks.caching, tasks.import_times
print(json.dumps({"hooks": len(hooks), "installed": tasks.import_times.installed(),
                  "prefect_home": os.environ["PREFECT_HOME"], "mlflow": os.environ["MLFLOW_TRACKING_URI"]}))
"""
    result = _run(code, env)
    assert not state.exists(), f"import tasks made {state}"
    assert result["hooks"] == 0 and not result["installed"]
    assert result["prefect_home"] == str(state / "prefect") and result["mlflow"].endswith(f"{state}/mlflow.db")


def test_flows_register_their_sections_and_prepare_the_state(tmp_path):
    """The library's loader knows the stage sections only; importing flows adds run, transfer, sweep, compare."""
    state = tmp_path / "state"
    env = {**os.environ, "TIANGOU_HOME": str(state)}
    env.pop("PREFECT_HOME", None)
    code = r"""
import json
from tiangou.config import SECTIONS, load_config
from tiangou.errors import ConfigError
before = sorted(SECTIONS)
cfg = load_config("quick")  # the preset's transfer section waits for its registration
try:
    load_config(overrides=["run.seed=1"])
    unknown = ""
except ConfigError as exc:
    unknown = str(exc)
import flows  # noqa: F401
seeded = load_config("quick", ["run.seed=3"])
print(json.dumps({"before": before, "after": sorted(SECTIONS), "unknown": unknown,
                  "fps": cfg.transfer.retarget_video.fps, "seeds": [seeded.train.seed, seeded.bo.seed]}))
"""
    result = _run(code, env)
    flow_sections = {"run", "transfer", "sweep", "compare"}
    assert not flow_sections & set(result["before"])
    assert flow_sections <= set(result["after"])
    assert "unknown configuration section 'run'" in result["unknown"]
    assert result["fps"] == 10.0 and result["seeds"] == [3, 3]
    assert (state / "prefect").is_dir()


def _import_graph(type_checking: bool = True) -> dict[str, set[str]]:
    """module -> the platform modules it imports (anywhere in its source: lazy imports too, and the imports
    under ``if TYPE_CHECKING:`` unless ``type_checking`` is false)."""
    import ast
    from pathlib import Path

    def checker_only(tree: ast.AST) -> set[int]:
        """ids of the nodes under ``if TYPE_CHECKING:`` (never run: the type checker's references)."""
        ids: set[int] = set()
        for node in ast.walk(tree):
            if isinstance(node, ast.If) and (
                    (isinstance(node.test, ast.Name) and node.test.id == "TYPE_CHECKING")
                    or (isinstance(node.test, ast.Attribute) and node.test.attr == "TYPE_CHECKING")):
                ids |= {id(n) for b in node.body for n in ast.walk(b)}
        return ids

    mods = {m: Path(_ROOT, *m.split(".")) for pkg in ("tiangou", "tasks", "flows") for m in _modules(pkg)}
    graph: dict[str, set[str]] = {}
    for name in mods:
        base = Path(_ROOT, *name.split("."))
        path = base / "__init__.py" if base.is_dir() else base.with_suffix(".py")
        is_pkg = path.name == "__init__.py"
        edges: set[str] = set()
        tree = ast.parse(path.read_text())
        skip = set() if type_checking else checker_only(tree)
        for node in ast.walk(tree):
            if id(node) in skip:
                continue
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                pkg = name.split(".") if is_pkg else name.split(".")[:-1]
                prefix = pkg[: len(pkg) - node.level + 1] if node.level else []
                mod = ".".join([*prefix, *([node.module] if node.module else [])])
                targets = [mod, *(f"{mod}.{a.name}" for a in node.names)]
            else:
                continue
            # a module importing its own package (or the package its submodules) is no cycle of the code's
            edges |= {t for t in targets if t in mods and t != name and not name.startswith(t + ".")
                      and not t.startswith(name + ".")}
        graph[name] = edges
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_no_import_cycles():
    """No two modules of tiangou/, tasks/ and flows/ import each other, directly or round a loop, in what runs
    (at import or lazily). Imports under ``if TYPE_CHECKING:`` are left out: they name types for the checker
    (``Config``'s typed sections, the evaluation's ``Evaluation``) and never run; the layers test below still
    reads them."""
    assert _cycles(_import_graph(type_checking=False)) == []


def test_layers_import_downwards_only():
    """tiangou imports neither tasks nor flows, and tasks never flows, anywhere in their source."""
    graph = _import_graph()
    up = {m: sorted(t for t in targets if t.split(".")[0] in (("tasks", "flows") if m.startswith("tiangou") else ("flows",)))
          for m, targets in graph.items() if not m.startswith("flows")}
    assert {m: t for m, t in up.items() if t} == {}


def test_the_cycle_check_sees_a_cycle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": set()}) == [["a", "b", "c"]]

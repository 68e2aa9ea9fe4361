"""Cross-run cache keys for stage tasks.

Prefect's default policy caches only within one run and TASK_SOURCE hashes only the task's own
lines, so a stage's key here is built from what really determines its output, and from nothing
that depends on where or by whom the stage was launched:

- **every task parameter, by its declared type.** A parameter annotated ``Path`` (or
  ``Path | None``, ``list[Path]``) names an input file or folder: it is hashed by the SHA-256 of its
  *contents*, so the same file at another path, or reached from another working directory, gives
  the same key, and an edited file a new one. Everything else — strings included, and the resolved
  config sections — is hashed by its canonical JSON; a section passed as its pydantic model
  (:class:`tiangou.config.Section`, any ``BaseModel``) is keyed by its JSON dump, so the model and
  the plain data it dumps to give the same key. A string is never looked up on disk (the
  config's robot name ``"tiangou"`` is a name, not the ``tiangou/`` folder).
- **the code the stage runs**: the normalised source (the syntax tree without docstrings or
  comments) of the task's module and of every platform module (``tiangou``, ``tasks``, ``flows``)
  it imports, transitively, found statically (lazy imports inside functions included). An edit to
  a helper the stage calls invalidates it; an edit elsewhere, or to a docstring, does not. A stage
  whose code loads robot descriptions also covers the shipped ones (``conf/robots/*.yaml`` and the
  URDF files they name): a robot given by a YAML *path* inside a config section is identified by
  that path only — pass ``--refresh`` after editing such a file.
- the package version, the task's name, and the versions of the third-party packages whose numbers the
  stages compute with (:data:`COMPUTE_PACKAGES`: torch, rsl-rl, PyBullet, numpy...): another install
  recomputes rather than mixing results.

Parameters whose name starts with ``_`` (run ids, progress callbacks) are left out of the key.
A task whose result names an entry of the tracking store (a registry version, an evaluation run) uses
:func:`store_cache_key_fn`, which adds the store's URI: the same stage against another MLflow store
(another server, another ``TIANGOU_HOME``) runs again instead of returning a version that store lacks.
"""

from __future__ import annotations

import ast
import hashlib
import inspect
import json
import os
import sys
import types
import typing
from functools import cache
from pathlib import Path
from typing import Any

from tiangou import __version__
from tiangou.config import plain_data, stable_hash
from tiangou.errors import DataError
from tiangou.paths import PROJECT_ROOT

#: top-level packages whose sources are part of a stage's code
PLATFORM_PACKAGES = ("tiangou", "tasks", "flows")
#: distributions whose versions are part of every key (they decide the numbers a stage produces)
COMPUTE_PACKAGES = ("torch", "rsl-rl-lib", "pybullet", "numpy", "scipy", "pandas", "pyarrow", "gymnasium", "osqp",
                    "onnx", "onnxruntime", "mujoco", "mujoco-warp")
#: a stage whose code closure includes this module also covers the shipped robot descriptions
_ROBOT_LOADER = "tiangou.robots.spec"


def file_hash(path: str | Path) -> str:
    """SHA-256 of a file's contents (or of a folder's files, sorted by relative path)."""
    path = Path(path)
    if not path.exists():
        raise DataError(f"{path}: a stage's input file does not exist (needed for its cache key)")
    h = hashlib.sha256()
    files = sorted(p for p in path.rglob("*") if p.is_file() and "__pycache__" not in p.parts) \
        if path.is_dir() else [path]
    for f in files:
        h.update(str(f.relative_to(path) if path.is_dir() else "").encode())
        with open(f, "rb") as fh:
            for chunk in iter(lambda: fh.read(1 << 20), b""):
                h.update(chunk)
    return h.hexdigest()


# --- the code a stage runs -------------------------------------------------------------------------------


def _module_file(name: str) -> Path | None:
    """The source file of platform module ``name`` (a package's ``__init__.py``), or None."""
    if name.split(".")[0] not in PLATFORM_PACKAGES:
        return None
    base = PROJECT_ROOT.joinpath(*name.split("."))
    for candidate in (base.with_suffix(".py"), base / "__init__.py"):
        if candidate.is_file():
            return candidate
    return None


def _strip_docstrings(tree: ast.AST) -> ast.AST:
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            body = node.body
            first = body[0] if body else None
            if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) and isinstance(first.value.value, str):
                node.body = body[1:] or [ast.Pass()]
    return tree


#: parsed sources on disk: file -> [SHA-256 of its bytes, digest, imports]; per Python (its ``ast.dump`` differs)
_SOURCES_FILE = f"sources-py{sys.version_info[0]}{sys.version_info[1]}-v2.json"  # v2: class-level TYPE_CHECKING
_sources: dict[str, list] | None = None
_sources_dirty = False


def _sources_path() -> Path:
    from tiangou.paths import state_dir

    return state_dir() / "cache" / _SOURCES_FILE


def _known_sources() -> dict[str, list]:
    global _sources
    if _sources is None:
        try:
            _sources = json.loads(_sources_path().read_text())
        except (OSError, ValueError):
            _sources = {}
    return _sources


def _save_sources() -> None:
    """Write the parsed-sources record back when this process parsed a file it did not hold (atomic; two
    processes writing at once both write valid records, the last one stays)."""
    global _sources_dirty
    if not _sources_dirty:
        return
    path = _sources_path()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        part = path.with_name(f".{path.name}.{os.getpid()}.part")
        part.write_text(json.dumps(_known_sources()))
        part.replace(path)
        _sources_dirty = False
    except OSError:  # a read-only state folder: parse again next time
        pass


@cache
def _parsed(path: Path) -> tuple[str, tuple[str, ...]]:
    """(digest of the normalised source, platform modules imported) of one file.

    Parsing a stage's closure (a hundred files) takes about a second per command on a loaded 2-core machine,
    so the result is kept on disk per file (``<state>/cache/sources-*.json``) and reused while the file's
    bytes are the same (their SHA-256: reading and hashing is cheap, parsing is not)."""
    global _sources_dirty
    raw = path.read_bytes()
    sha = hashlib.sha256(raw).hexdigest()
    known = _known_sources().get(str(path))
    if known and known[0] == sha:
        return known[1], tuple(known[2])
    digest, imports = _parse(path, raw.decode())
    _known_sources()[str(path)] = [sha, digest, list(imports)]
    _sources_dirty = True
    return digest, imports


def _scanned_nodes(tree: ast.AST) -> list[ast.AST]:
    """The nodes of ``tree`` but the bodies of ``if TYPE_CHECKING:`` in a class: those declare attribute types
    for the checker only (:class:`tiangou.config.Config`'s sections). A module-level ``if TYPE_CHECKING:`` is
    scanned: packages name the modules of their lazy attributes there (:mod:`tiangou.lazy`)."""
    out: list[ast.AST] = []
    todo = [tree]
    while todo:
        node = todo.pop()
        out.append(node)
        children = list(ast.iter_child_nodes(node))
        if isinstance(node, ast.ClassDef):
            children = [c for c in children if not (isinstance(c, ast.If) and isinstance(c.test, ast.Name)
                                                    and c.test.id == "TYPE_CHECKING")]
        todo.extend(children)
    return out


def _parse(path: Path, text: str) -> tuple[str, tuple[str, ...]]:
    tree = ast.parse(text, filename=str(path))
    package = ".".join(path.relative_to(PROJECT_ROOT).with_suffix("").parts)
    if path.name == "__init__.py":
        package = package.rsplit(".", 1)[0] + ".__init__"
    imports: set[str] = set()
    for node in _scanned_nodes(tree):
        if isinstance(node, ast.Import):
            imports.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: resolve against this file's package
                parts = package.split(".")[: -node.level]
                base = ".".join(parts + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            imports.add(base)
            imports.update(f"{base}.{alias.name}" for alias in node.names)  # `from pkg import module`
    platform: set[str] = set()
    for name in imports:
        parts = name.split(".")
        if parts[0] in PLATFORM_PACKAGES:
            # importing a.b.c runs a/__init__, a/b/__init__ too
            platform.update(".".join(parts[: i + 1]) for i in range(len(parts)))
    normalised = ast.dump(_strip_docstrings(tree), annotate_fields=False, include_attributes=False)
    return hashlib.sha256(normalised.encode()).hexdigest(), tuple(sorted(m for m in platform if _module_file(m) is not None))


def code_closure(module: str) -> list[str]:
    """The platform modules ``module`` runs: itself and everything it imports, transitively (sorted)."""
    seen: set[str] = set()
    parts = module.split(".")
    todo = [".".join(parts[: i + 1]) for i in range(len(parts))]  # importing a.b runs a/__init__ too
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        path = _module_file(name)
        if path is None:
            continue
        seen.add(name)
        todo.extend(_parsed(path)[1])
    return sorted(seen)


@cache
def _robot_descriptions_hash() -> str:
    """The shipped robot YAMLs and the URDF files they name (a parametric robot's URDF is built from its
    YAML by code already in the closure)."""
    import yaml

    from tiangou.robots.spec import resolve_urdf

    h = hashlib.sha256()
    for yaml_path in sorted((PROJECT_ROOT / "conf" / "robots").glob("*.yaml")):
        h.update(yaml_path.name.encode() + yaml_path.read_bytes())
        try:
            loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml's when built with it: 10x faster
            urdf = (yaml.load(yaml_path.read_text(), Loader=loader) or {}).get("urdf")
            path = resolve_urdf(urdf, yaml_path) if isinstance(urdf, str) else None
        except Exception:  # a broken description fails in the stage itself, with its own message
            path = None
        if path is not None:
            h.update(file_hash(path).encode())
    return h.hexdigest()


@cache
def code_hash(module: str) -> str:
    """Hash of the normalised sources of :func:`code_closure` (plus robot descriptions, module docstring)."""
    h = hashlib.sha256()
    closure = code_closure(module)
    for name in closure:
        h.update(name.encode())
        h.update(_parsed(_module_file(name))[0].encode())  # type: ignore[arg-type]
    if _ROBOT_LOADER in closure:
        h.update(_robot_descriptions_hash().encode())
    _save_sources()
    return h.hexdigest()[:16]


@cache
def dependency_versions() -> dict[str, str]:
    """Installed versions of :data:`COMPUTE_PACKAGES` (``"absent"`` for one not installed)."""
    from importlib.metadata import PackageNotFoundError, version

    out = {}
    for name in COMPUTE_PACKAGES:
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = "absent"
    return out


# --- parameters by declared type -----------------------------------------------------------------------------


def _is_path_type(tp: Any) -> str | None:
    """'one' for Path / Path | None, 'many' for list[Path] / tuple[Path, ...] (optionally | None), else None."""
    if tp is Path or (isinstance(tp, type) and issubclass(tp, Path)):
        return "one"
    origin = typing.get_origin(tp)
    args = [a for a in typing.get_args(tp) if a is not type(None)]
    if origin in (typing.Union, types.UnionType) and len(args) == 1:
        return _is_path_type(args[0])
    if origin in (list, tuple) and args and all(_is_path_type(a) == "one" for a in args if a is not Ellipsis):
        return "many"
    return None


def _hints(fn: Any) -> dict[str, Any]:
    if fn is None:
        return {}
    try:
        return typing.get_type_hints(fn)
    except Exception as exc:  # an annotation that does not resolve is a bug in the task module
        raise TypeError(f"cache key: the annotations of {fn.__module__}.{fn.__qualname__} do not resolve: {exc}") \
            from exc


def _param_key(kind: str | None, value: Any) -> Any:
    if value is None or kind is None:
        return plain_data(value)
    if kind == "one":
        return {"file": file_hash(value)}
    return [{"file": file_hash(v)} for v in value]


def stage_key(task_name: str, parameters: dict[str, Any], store: str | None = None, fn: Any = None) -> str:
    """The cache key of stage ``task_name`` run as ``fn(**parameters)`` (bound to tracking store ``store``).

    ``fn``: the task's function, for its parameter types and its code (module docstring); without
    it every parameter is hashed by value and no code is covered (for keys of derived files).
    """
    hints = _hints(fn)
    payload: dict[str, Any] = {
        "task": task_name,
        "version": __version__,
        "dependencies": dependency_versions(),
        "params": {k: _param_key(_is_path_type(hints.get(k)), v)
                   for k, v in sorted(parameters.items()) if not k.startswith("_")},
    }
    if fn is not None:
        payload["code"] = code_hash(fn.__module__)
    if store is not None:
        payload["store"] = store
    return f"{task_name}-{stable_hash(payload, 32)}"


def _task_fn(task: Any) -> Any:
    fn = getattr(task, "fn", None)
    return inspect.unwrap(fn) if fn is not None else None


def stage_cache_key_fn(context: Any, parameters: dict[str, Any]) -> str:
    """Prefect ``cache_key_fn``: :func:`stage_key` of the running task."""
    task = getattr(context, "task", None)
    return stage_key(getattr(task, "name", "task"), parameters, fn=_task_fn(task))


def store_cache_key_fn(context: Any, parameters: dict[str, Any]) -> str:
    """:func:`stage_cache_key_fn` bound to the current tracking store (module docstring)."""
    from tasks.tracking import tracking_uri

    task = getattr(context, "task", None)
    return stage_key(getattr(task, "name", "task"), parameters, tracking_uri(), fn=_task_fn(task))


def stage_key_fn_of(task_obj: Any) -> Any:
    """The platform key function behind ``task_obj``'s cache policy (None for an uncached task)."""
    fn = getattr(getattr(task_obj, "cache_policy", None), "cache_key_fn", None) or getattr(task_obj, "cache_key_fn", None)
    return getattr(fn, "__wrapped__", fn)


def task_key(task: Any, parameters: dict[str, Any]) -> str:
    """The key ``task`` (a stage task, :func:`tasks.stage_store.stage_task`) gets for ``parameters``."""
    store = None
    if stage_key_fn_of(task) is store_cache_key_fn:
        from tasks.tracking import tracking_uri

        store = tracking_uri()
    fn = _task_fn(task)
    if fn is not None:  # Prefect keys a call with its defaults filled in: so must this
        bound = inspect.signature(fn).bind_partial(**parameters)
        bound.apply_defaults()
        parameters = dict(bound.arguments)
    return stage_key(task.name, parameters, store, fn=fn)

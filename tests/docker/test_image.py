"""docker/Dockerfile and .dockerignore: the build context holds what the image COPYs and none of the local state."""

from __future__ import annotations

import os
import re
import shlex
import subprocess
from pathlib import Path

import tomllib

from tiangou.paths import PROJECT_ROOT

DOCKERFILE = PROJECT_ROOT / "docker" / "Dockerfile"
DOCKERIGNORE = PROJECT_ROOT / ".dockerignore"


def _instructions() -> list[tuple[str, str]]:
    """(INSTRUCTION, arguments) of the Dockerfile, continuation lines joined, comments dropped."""
    out, pending = [], ""
    for raw in DOCKERFILE.read_text().splitlines():
        line = raw.strip()
        if not pending and (not line or line.startswith("#")):
            continue
        if line.endswith("\\"):
            pending += line[:-1] + " "
            continue
        line, pending = pending + line, ""
        word, _, rest = line.partition(" ")
        out.append((word.upper(), rest.strip()))
    return out


def _copy_sources() -> list[str]:
    sources = []
    for word, args in _instructions():
        if word in ("COPY", "ADD"):
            parts = [p for p in shlex.split(args) if not p.startswith("--")]
            sources += parts[:-1]
    return sources


def _pattern_regex(pattern: str) -> re.Pattern:
    """A .dockerignore pattern as Docker's patternmatcher reads it: anchored at the context root, ``*`` within
    one path segment, ``**`` across any number of them."""
    out, i = "", 0
    while i < len(pattern):
        c = pattern[i]
        if pattern.startswith("**/", i):
            out, i = out + "(?:.*/)?", i + 3
            continue
        if pattern.startswith("**", i):
            out, i = out + ".*", i + 2
            continue
        if c == "*":
            out += "[^/]*"
        elif c == "?":
            out += "[^/]"
        elif c == "[":
            end = pattern.index("]", i)
            out, i = out + pattern[i:end + 1], end + 1
            continue
        else:
            out += re.escape(c)
        i += 1
    return re.compile(out + r"\Z")


def _rules() -> list[tuple[bool, re.Pattern]]:
    rules = []
    for line in DOCKERIGNORE.read_text().splitlines():
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        negate = line.startswith("!")
        pattern = os.path.normpath(line.lstrip("!").strip()).lstrip("/")
        rules.append((negate, _pattern_regex(pattern)))
    return rules


def excluded(path: str, rules=None) -> bool:
    """Whether Docker leaves ``path`` (relative to the context) out: the last matching rule wins, and a rule
    that matches a folder covers everything in it."""
    rules = _rules() if rules is None else rules
    parts = Path(path).parts
    prefixes = ["/".join(parts[:n]) for n in range(1, len(parts) + 1)]
    verdict = False
    for negate, regex in rules:
        if any(regex.match(p) for p in prefixes):
            verdict = not negate
    return verdict


def test_matcher_follows_docker_semantics():
    rules = [(False, _pattern_regex("*.pyc")), (False, _pattern_regex("**/__pycache__")), (False, _pattern_regex("a"))]
    assert excluded("x.pyc", rules) and not excluded("pkg/x.pyc", rules)  # anchored at the root
    assert excluded("pkg/sub/__pycache__/m.pyc", rules) and excluded("__pycache__", rules)
    assert excluded("a/b/c", rules) and not excluded("ab", rules)
    assert not excluded("b", rules + [(True, _pattern_regex("b"))])


def test_dockerignore_excludes_local_state():
    assert DOCKERIGNORE.is_file()
    for path in (".venv", ".venv/bin/python", ".tiangou", ".tiangou/prefect/prefect.db", ".git", ".git/HEAD",
                 "tiangou/__pycache__/paths.cpython-311.pyc", "flows/commands/__pycache__/run.cpython-311.pyc",
                 "tiangou/robots/x.pyc", "tiangou.egg-info/PKG-INFO", ".pytest_cache/v/cache/nodeids",
                 ".ruff_cache/x", ".mypy_cache/3.11/x.json", "mlruns/0/meta.yaml", "mlartifacts/1/a",
                 "build/lib/x.py", "dist/tiangou-0.1.0.tar.gz"):
        assert excluded(path), path


def _files_under(source: str) -> list[str]:
    try:
        out = subprocess.run(["git", "ls-files", "-z", "--", source], cwd=PROJECT_ROOT, capture_output=True,
                             text=True, timeout=60, check=True).stdout
        files = [f for f in out.split("\0") if f]
    except (OSError, subprocess.SubprocessError):
        files = []
    return files or [source]


def test_dockerignore_keeps_what_the_dockerfile_copies():
    sources = _copy_sources()
    assert {"requirements.lock", "pyproject.toml", "README.md", "tiangou", "flows", "prefect.yaml"} <= set(sources)
    for source in sources:
        assert (PROJECT_ROOT / source).exists(), source
        assert not excluded(source), f".dockerignore leaves out {source}, which the Dockerfile COPYs"
        for path in _files_under(source):
            assert not excluded(path), f".dockerignore leaves out {path} (COPY {source})"


def test_dockerfile_installs_through_the_lock():
    instructions = _instructions()
    installs = [args for word, args in instructions if word == "RUN" and "pip install" in args]
    assert installs
    for args in installs:
        for command in args.split("&&"):
            if "pip install" in command:
                assert "-c requirements.lock" in command, command
    assert "psycopg2-binary" not in DOCKERFILE.read_text()  # a project dependency now, pinned by the lock
    copy_lock = next(i for i, (w, a) in enumerate(instructions) if w == "COPY" and "requirements.lock" in a)
    first_install = next(i for i, (w, a) in enumerate(instructions) if w == "RUN" and "pip install" in a)
    assert copy_lock < first_install


def test_dockerfile_sets_tiangou_project_to_its_workdir():
    """prefect.yaml's pull step changes to $TIANGOU_PROJECT: in the image, that is where the code is."""
    instructions = _instructions()
    workdir = [a for w, a in instructions if w == "WORKDIR"][-1]
    env = {}
    for word, args in instructions:
        if word == "ENV":
            for item in shlex.split(args):
                key, _, value = item.partition("=")
                env[key] = value
    assert env.get("TIANGOU_PROJECT") == workdir
    assert any(w == "RUN" and "-e ." in a for w, a in instructions), "editable: PROJECT_ROOT is the workdir"


def test_packages_the_install_finds_are_copied():
    include = tomllib.loads((PROJECT_ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"]["find"]
    names = {pattern.rstrip("*") for pattern in include["include"]}
    assert names and names <= set(_copy_sources())


def test_torch_pin_matches_the_lock():
    args = dict(a.partition("=")[::2] for w, a in _instructions() if w == "ARG")
    lock = (PROJECT_ROOT / "requirements.lock").read_text()
    assert f"torch=={args['TORCH_VERSION']}\n" in lock

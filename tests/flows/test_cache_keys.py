"""Stage cache keys: typed inputs only, the same from any working directory, covering each stage's own code;
stage records as JSON under a lock: one computation per key, stale locks broken, pickles refused."""

from __future__ import annotations

import base64
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from tiangou.paths import PROJECT_ROOT

KEY_SCRIPT = textwrap.dedent("""
    import json, sys
    from pathlib import Path
    from tasks.caching import task_key
    from tasks.retarget import retarget_cell
    clip = Path(sys.argv[1])
    params = {"source_clip": clip, "gait": "Trot", "variant": "car",
              "retarget_config": {"source": "go1", "target": "tiangou"}, "_experiment": "x"}
    print(json.dumps({"key": task_key(retarget_cell, params)}))
""")


def _key_from(cwd: Path, clip: Path, home: Path) -> str:
    env = {**os.environ, "PYTHONPATH": str(PROJECT_ROOT), "TIANGOU_HOME": str(home)}
    out = subprocess.run([sys.executable, "-c", KEY_SCRIPT, str(clip)], cwd=cwd, env=env, capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout.strip().splitlines()[-1])["key"]


def test_a_stage_key_is_the_same_from_any_working_directory(tmp_path):
    clip = tmp_path / "clip.parquet"
    clip.write_bytes(b"frames")
    elsewhere = tmp_path / "elsewhere"
    (elsewhere / "tiangou").mkdir(parents=True)  # a folder named like the config's robot string
    (elsewhere / "tiangou" / "x.py").write_text("x = 1\n")
    from_root = _key_from(PROJECT_ROOT, clip, tmp_path / "home")
    from_elsewhere = _key_from(elsewhere, clip, tmp_path / "home")
    assert from_root == from_elsewhere
    (elsewhere / "tiangou" / "x.py").write_text("x = 2\n")  # a string is a name, never a file's contents
    assert _key_from(elsewhere, clip, tmp_path / "home") == from_root


def test_path_typed_inputs_are_hashed_by_content_strings_never(tmp_path):
    from tasks.caching import task_key
    from tasks.retarget import retarget_cell

    a, b = tmp_path / "a.parquet", tmp_path / "b.parquet"
    a.write_bytes(b"same")
    b.write_bytes(b"same")
    base = {"gait": "Trot", "variant": "car", "retarget_config": {"target": "tiangou"}, "_experiment": "e"}
    key_a = task_key(retarget_cell, {**base, "source_clip": a})
    assert task_key(retarget_cell, {**base, "source_clip": str(b)}) == key_a  # same content, other path
    b.write_bytes(b"edited")
    assert task_key(retarget_cell, {**base, "source_clip": b}) != key_a
    assert task_key(retarget_cell, {**base, "source_clip": a, "_experiment": "other"}) == key_a  # _ ignored
    assert task_key(retarget_cell, {**base, "source_clip": a, "variant": "ik"}) != key_a


def test_a_section_model_is_keyed_by_its_data(tmp_path):
    """Tasks take the config sections as their models: the key is the model's JSON data (the same key as the
    dumped dict a stored trial passes), and a changed field is a new key."""
    from tasks.caching import task_key
    from tasks.train import train_task
    from tiangou.config import load_config

    cfg = load_config("quick")
    base = {"clip_paths": [], "resume_from": None, "_experiment": "e"}
    models = {"ppo": cfg.ppo, "train": cfg.train, "env": cfg.env}
    key = task_key(train_task, {**base, **models})
    assert task_key(train_task, {**base, **{k: m.model_dump(mode="json") for k, m in models.items()}}) == key
    assert task_key(train_task, {**base, **models, "env": cfg.env.model_copy(update={"kp": 123.0})}) != key
    tuned = load_config("quick", ["ppo.gamma=0.5"])
    assert task_key(train_task, {**base, **models, "ppo": tuned.ppo}) != key


def test_a_task_given_a_model_works_on_its_own_copy():
    """What a task changes in the section it was given stays its own (a flow reuses its config's models)."""
    from tiangou.config import section_of
    from tiangou.sim.config import EnvConfig

    env = EnvConfig()
    mine = section_of(EnvConfig, env)
    mine.kp = 99.0
    assert env.kp != 99.0 and section_of(EnvConfig, {"kp": 7.0}).kp == 7.0


def test_a_missing_input_file_is_a_clear_error(tmp_path):
    from tasks.caching import task_key
    from tasks.retarget import retarget_cell
    from tiangou.errors import DataError

    with pytest.raises(DataError, match="missing.parquet"):
        task_key(retarget_cell, {"source_clip": tmp_path / "missing.parquet", "gait": "Trot"})


def _fake_platform(root: Path) -> None:
    files = {
        "tiangou/__init__.py": "",
        "tiangou/used.py": '"""Docstring."""\n\ndef f():\n    return 1  # a comment\n',
        "tiangou/lazy.py": "def g():\n    return 2\n",
        "tiangou/unused.py": "def h():\n    return 3\n",
        "tasks/__init__.py": "",
        "tasks/stage.py": "from tiangou.used import f\n\ndef run():\n    from tiangou import lazy\n    return f() + lazy.g()\n",
    }
    for rel, text in files.items():
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_text(text)


def test_a_stage_key_covers_the_code_it_imports_and_only_that(tmp_path, monkeypatch):
    import tasks.caching as caching

    _fake_platform(tmp_path)
    monkeypatch.setattr(caching, "PROJECT_ROOT", tmp_path)

    def fresh_hash() -> str:
        caching._parsed.cache_clear()
        caching.code_hash.cache_clear()
        return caching.code_hash("tasks.stage")

    try:
        assert caching.code_closure("tasks.stage") == ["tasks", "tasks.stage", "tiangou", "tiangou.lazy",
                                                        "tiangou.used"]
        h0 = fresh_hash()
        (tmp_path / "tiangou/unused.py").write_text("def h():\n    return 4\n")
        assert fresh_hash() == h0  # outside the closure
        (tmp_path / "tiangou/used.py").write_text('"""Another docstring."""\n\ndef f():\n    return 1\n')
        assert fresh_hash() == h0  # docstrings and comments are not code
        (tmp_path / "tiangou/lazy.py").write_text("def g():\n    return 5\n")
        h1 = fresh_hash()
        assert h1 != h0  # a lazy import inside a function counts
        (tmp_path / "tasks/stage.py").write_text((tmp_path / "tasks/stage.py").read_text() + "\nX = 1\n")
        assert fresh_hash() != h1  # the task module itself counts (tasks/, not only tiangou/)
    finally:
        caching._parsed.cache_clear()
        caching.code_hash.cache_clear()


def test_parsed_sources_are_kept_on_disk_and_follow_the_bytes(tmp_path, monkeypatch):
    import tasks.caching as caching

    _fake_platform(tmp_path)
    monkeypatch.setattr(caching, "PROJECT_ROOT", tmp_path)
    monkeypatch.setattr(caching, "_sources_path", lambda: tmp_path / "cache" / "sources.json")
    parsed: list[str] = []
    real = caching._parse
    monkeypatch.setattr(caching, "_parse", lambda path, text: parsed.append(path.name) or real(path, text))

    def new_process_hash() -> str:  # what another command would compute: nothing in memory
        caching._sources = None
        caching._parsed.cache_clear()
        caching.code_hash.cache_clear()
        return caching.code_hash("tasks.stage")

    try:
        h0 = new_process_hash()
        assert "stage.py" in parsed and (tmp_path / "cache" / "sources.json").exists()
        parsed.clear()
        assert new_process_hash() == h0 and parsed == []  # read back, nothing parsed
        lazy = tmp_path / "tiangou/lazy.py"
        lazy.write_text(lazy.read_text().replace("2", "7"))  # same size, maybe the same mtime: other bytes
        assert new_process_hash() != h0 and parsed == ["lazy.py"]
    finally:
        caching._sources = None
        caching._parsed.cache_clear()
        caching.code_hash.cache_clear()


def test_real_stage_closures_are_separate():
    from tasks.caching import code_closure

    robots = code_closure("tasks.robots")
    assert "tiangou.robots.spec" in robots and "tasks.caching" in robots
    assert not any(m.startswith("tiangou.learn") for m in robots)  # a training edit leaves the robot cards cached
    assert any(m.startswith("tiangou.learn") for m in code_closure("tasks.train"))


# --- the stage store: locks, JSON records ---------------------------------------------------------------------

def _slow_stage_body(x: int, marker: str, seconds: float = 0.0) -> dict:
    with open(marker, "a") as fh:
        fh.write("computed\n")
    time.sleep(seconds)
    return {"x": x, "path": Path(marker), "pid": os.getpid()}


def _make_stage():
    from tasks.stage_store import stage_task

    return stage_task("test-slow-stage")(_slow_stage_body)


def _record(prefix: str) -> Path:
    from tasks.stage_store import storage_path

    return next(p for p in sorted(storage_path().glob(f"{prefix}*"), key=lambda p: -p.stat().st_mtime))


@pytest.fixture
def prefect_home(tmp_path, monkeypatch):
    monkeypatch.setenv("TIANGOU_HOME", str(tmp_path / "home"))
    return tmp_path


FLOW_SCRIPT = textwrap.dedent("""
    import json, sys
    from tasks.settings import configure_environment
    configure_environment()
    from prefect import flow
    from tests.flows.test_cache_keys import _make_stage
    stage = _make_stage()

    @flow
    def one_flow(x: int, marker: str):
        return stage(x, marker, 8.0, return_state=True)

    state = one_flow(7, sys.argv[1])
    print(json.dumps({"state": state.name, "result": state.result()}))
""")


def test_two_processes_asking_for_one_cell_at_once_compute_it_once(tmp_path):
    home = tmp_path / "home"
    marker = tmp_path / "computations.txt"
    env = {**os.environ, "PYTHONPATH": str(PROJECT_ROOT), "TIANGOU_HOME": str(home)}
    for k in ("PREFECT_HOME", "PREFECT_LOCAL_STORAGE_PATH", "MLFLOW_TRACKING_URI", "PREFECT_API_URL"):
        env.pop(k, None)
    # the embedded stores made once (as the CLI does), then two flows at once on one state folder
    subprocess.run([sys.executable, "-c", "from tasks.settings import configure_environment, initialise_stores; "
                    "configure_environment(); initialise_stores()"], env=env, check=True, timeout=300)
    procs = [subprocess.Popen([sys.executable, "-c", FLOW_SCRIPT, str(marker)], env=env, cwd=PROJECT_ROOT,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for _ in range(2)]
    outs = [p.communicate(timeout=300) for p in procs]
    assert all(p.returncode == 0 for p in procs), [o[1][-2000:] for o in outs]
    results = [json.loads(o[0].strip().splitlines()[-1]) for o in outs]
    assert marker.read_text().count("computed") == 1  # the second waited for the first's lock, then read it
    assert sorted(r["state"] for r in results) == ["Cached", "Completed"]
    assert results[0]["result"] == results[1]["result"]  # a fresh result is what the cache returns
    assert results[0]["result"]["path"] == str(marker)
    records = list((home / "prefect" / "storage").glob("test-slow-stage-*"))
    assert len(records) == 1
    assert json.loads(records[0].read_text())["metadata"]["serializer"]["type"] == "tiangou-json"
    from tasks.stage_store import StateLockManager

    locks = StateLockManager(home / "prefect" / "storage" / ".locks")
    assert [p.stem for p in locks.directory.glob("*.lock")] == [records[0].name]
    assert not locks.is_locked(records[0].name)  # released


def test_a_pickle_in_the_shared_folder_is_refused_not_unpickled(prefect_home):
    from prefect import flow

    from flows.stage_runner import run_stage
    from tiangou.errors import UnsafeRecord

    stage = _make_stage()
    marker = prefect_home / "computations.txt"

    @flow
    def stage_flow(x: int):
        return run_stage("slow", stage, x=x, marker=str(marker)).result

    @flow
    def direct_flow(x: int):
        return stage(x, str(marker))

    stage_flow(3)
    record = _record("test-slow-stage-")
    import cloudpickle

    pwned = prefect_home / "pwned"

    class Payload:
        def __reduce__(self):
            return (Path.touch, (pwned,))

    data = json.loads(record.read_text())
    data["metadata"]["serializer"] = {"type": "pickle", "picklelib": "cloudpickle"}
    data["result"] = base64.encodebytes(cloudpickle.dumps(Payload())).decode()
    record.write_text(json.dumps(data))
    with pytest.raises(UnsafeRecord, match="serializer 'pickle'"):
        stage_flow(3)
    assert marker.read_text().count("computed") == 1
    assert direct_flow(3)["x"] == 3  # a direct call recomputes, uncached
    assert marker.read_text().count("computed") == 2
    assert not pwned.exists()
    assert json.loads(record.read_text())["metadata"]["serializer"]["type"] == "pickle"  # left for its owner


def test_a_stage_result_that_is_not_json_is_refused_when_written():
    import numpy as np

    from tasks.stage_store import StageJSONSerializer

    s = StageJSONSerializer()
    assert s.loads(s.dumps({"a": np.float32(1.5), "b": np.arange(2), "p": Path("/x")})) == \
        {"a": 1.5, "b": [0, 1], "p": "/x"}
    with pytest.raises(TypeError, match="must be JSON"):
        s.dumps({"obj": object()})


LOCK_HOLDER = textwrap.dedent("""
    import sys, time
    from pathlib import Path
    from tasks.stage_store import StateLockManager
    locks = StateLockManager(Path(sys.argv[1]))
    assert locks.acquire_lock("k", "other-process", acquire_timeout=5)
    print("held", flush=True)
    time.sleep(600)
""")


def test_a_lock_excludes_other_holders_and_dies_with_its_process(tmp_path):
    from tasks.stage_store import StateLockManager

    env = {**os.environ, "PYTHONPATH": str(PROJECT_ROOT)}
    holder = subprocess.Popen([sys.executable, "-c", LOCK_HOLDER, str(tmp_path)], env=env, stdout=subprocess.PIPE,
                              text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        locks = StateLockManager(tmp_path)
        assert locks.is_locked("k")
        t0 = time.monotonic()
        assert not locks.acquire_lock("k", "me", acquire_timeout=0.5)  # another live process holds it
        assert time.monotonic() - t0 >= 0.5
        holder.send_signal(signal.SIGKILL)  # no clean-up runs: the kernel drops the lock with the process
        holder.wait(timeout=30)
        assert locks.acquire_lock("k", "me", acquire_timeout=5.0)
    finally:
        holder.kill()
        holder.wait()
    assert locks.is_lock_holder("k", "me")
    # within one process, two transactions exclude each other too; a release by a non-holder is a no-op
    assert not locks.acquire_lock("k", "you", acquire_timeout=0.3)
    locks.release_lock("k", "you")
    assert locks.is_lock_holder("k", "me")
    locks.release_lock("k", "me")
    assert not locks.is_locked("k")
    assert locks.acquire_lock("k", "you", acquire_timeout=0.3)
    locks.release_all("k")  # what run_stage does once a transaction is over
    assert not locks.is_locked("k")

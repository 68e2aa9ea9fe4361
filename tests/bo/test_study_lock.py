"""One writer per study file: two processes never lose each other's observations.

Processes are started with ``spawn`` (nothing shared but the file system, as two ``tiangou bo``
commands would be).
"""

from __future__ import annotations

import json
import multiprocessing as mp
import os
import time
from pathlib import Path

import pytest

from tiangou.bo import GPConfig, SearchSpace, Study
from tiangou.bo.study import lock_path
from tiangou.errors import InUseError

PER_WRITER = 20


def _space() -> SearchSpace:
    return SearchSpace.from_dict({"factors": [
        {"name": "learning_rate", "kind": "log", "values": [1e-5, 5e-5, 1e-4, 5e-4, 1e-3, 5e-3]},
        {"name": "clip", "kind": "ordinal", "values": [0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45]}]})


def _new() -> Study:
    return Study(_space(), GPConfig(fit=False), seed=0)


def _turn_taker(path: str, writer: int, start) -> None:
    """Load-modify-save cycles under the lock: observe grid points writer, writer + 2, writer + 4, ..."""
    space = _space()
    start.wait()
    for k in range(PER_WRITER):
        with Study.locked(path, _new, timeout=60) as study:
            time.sleep(0.002)  # widen the window between load and save that a lost update needs
            study.observe(space.config(writer + 2 * k), float(writer + 2 * k))


def test_two_processes_taking_turns_lose_nothing(tmp_path):
    path = tmp_path / "study.json"
    ctx = mp.get_context("spawn")
    start = ctx.Barrier(2)  # both writers ready (imports done) before either begins: they really overlap
    procs = [ctx.Process(target=_turn_taker, args=(str(path), w, start)) for w in (0, 1)]
    for p in procs:
        p.start()
    for p in procs:
        p.join(120)
        assert p.exitcode == 0
    study = Study.load(path)
    assert sorted(t.index for t in study.completed()) == list(range(2 * PER_WRITER))
    assert len(study.trials) == 2 * PER_WRITER and study.gp.n == 2 * PER_WRITER
    assert [t.id for t in study.trials] == list(range(2 * PER_WRITER))  # ids are positions: no duplicates


def _holder(path: str, held, release) -> None:
    """Hold the study for a session: observe one point, then wait to be told to leave."""
    with Study.locked(path, _new) as study:
        study.observe(_space().config(5), 5.0)
        held.set()
        release.wait(60)


def _start_holder(path: Path):
    ctx = mp.get_context("spawn")
    held, release = ctx.Event(), ctx.Event()
    proc = ctx.Process(target=_holder, args=(str(path), held, release))
    proc.start()
    assert held.wait(60), "the holder never took the lock"
    return proc, release


def test_a_second_writer_is_refused_while_a_session_holds_the_study(tmp_path):
    path = tmp_path / "study.json"
    proc, release = _start_holder(path)
    try:
        before = path.read_text()
        with pytest.raises(InUseError) as err:
            with Study.locked(path, _new):
                pass
        message = str(err.value)
        assert str(path) in message and f"pid {proc.pid}" in message and "session" in message
        assert "--set bo.study=" in message

        # a study used without the lock is refused at its first save, at once (no wait for the session)
        reader = Study.load(path)  # reading is always allowed
        t0 = time.perf_counter()
        with pytest.raises(InUseError, match=f"pid {proc.pid}"):
            reader.observe(_space().config(7), 7.0)
        assert time.perf_counter() - t0 < 5
        assert path.read_text() == before

        # the flow opens its study the same way
        from flows.bo import open_study
        from tiangou.config import load_config

        cfg = load_config(None, ["bo.objective=synthetic"])
        with pytest.raises(InUseError, match="open for writing by another process"):
            with open_study(cfg, _space(), path):
                pass
    finally:
        release.set()
        proc.join(60)
    assert proc.exitcode == 0
    # released: a waiting writer gets the study with the holder's observation in it
    with Study.locked(path, _new, timeout=10) as study:
        assert [t.index for t in study.completed()] == [5]
        study.observe(_space().config(7), 7.0)
    assert sorted(t.index for t in Study.load(path).completed()) == [5, 7]
    assert json.loads(lock_path(path).read_text() or "{}") == {}  # no stale holder recorded


def test_a_waiting_writer_gets_the_study_when_the_holder_leaves(tmp_path):
    path = tmp_path / "study.json"
    proc, release = _start_holder(path)
    try:
        import threading

        threading.Timer(1.0, release.set).start()
        t0 = time.perf_counter()
        with Study.locked(path, _new, timeout=30) as study:
            waited = time.perf_counter() - t0
            assert [t.index for t in study.completed()] == [5]
        assert waited >= 0.5
    finally:
        release.set()
        proc.join(60)


def _stale_writer(path: str) -> None:
    study = Study.load(path)
    study.observe(_space().config(3), 3.0)


def test_a_stale_load_modify_save_is_refused_not_lost(tmp_path):
    path = tmp_path / "study.json"
    first = _new()
    first.path = path
    first.observe(_space().config(1), 1.0)
    mine = Study.load(path)  # this process loads ...
    ctx = mp.get_context("spawn")
    other = ctx.Process(target=_stale_writer, args=(str(path),))  # ... another one loads, observes and saves ...
    other.start()
    other.join(60)
    assert other.exitcode == 0
    with pytest.raises(InUseError, match="changed by another process since this one read it"):
        mine.observe(_space().config(2), 2.0)  # ... so this save would drop the other's observation
    assert sorted(t.index for t in Study.load(path).completed()) == [1, 3]
    again = Study.load(path)  # what the message says to do
    again.observe(_space().config(2), 2.0)
    assert sorted(t.index for t in Study.load(path).completed()) == [1, 2, 3]


def _die_holding(path: str) -> None:
    with Study.locked(path, _new) as study:
        study.observe(_space().config(4), 4.0)
        os._exit(9)  # killed mid-session: no cleanup runs


def test_a_killed_holder_releases_the_lock(tmp_path):
    path = tmp_path / "study.json"
    proc = mp.get_context("spawn").Process(target=_die_holding, args=(str(path),))
    proc.start()
    proc.join(60)
    assert proc.exitcode == 9
    with Study.locked(path, _new) as study:  # at once: the kernel dropped the dead process's lock
        assert [t.index for t in study.completed()] == [4]


def test_a_state_file_without_a_revision_still_loads_and_saves(tmp_path):
    path = tmp_path / "old.json"
    study = _new()
    study.path = path
    study.observe(_space().config(0), 0.5)
    data = json.loads(path.read_text())
    del data["revision"]  # written before revisions existed
    path.write_text(json.dumps(data))
    old = Study.load(path)
    old.observe(_space().config(1), 1.5)
    assert len(Study.load(path).completed()) == 2


def test_fresh_study_replaces_the_old_one_under_the_lock(tmp_path):
    path = tmp_path / "study.json"
    with Study.locked(path, _new) as study:
        study.observe(_space().config(0), 0.5)
    with Study.locked(path, _new, resume=False) as study:
        assert study.trials == []
        study.observe(_space().config(1), 1.5)
    assert [t.index for t in Study.load(path).trials] == [1]

"""``atomic_write``: concurrent writers never leave a partial file or temp files; a failed write keeps the old one.

Processes are started with ``spawn`` (as Dask workers are), so nothing is shared but the file system.
"""

from __future__ import annotations

import hashlib
import multiprocessing as mp
import os
import time
from pathlib import Path

import pytest

from tiangou.paths import atomic_write

WRITES = 60  # per writer


def _payload(writer: int, seq: int) -> bytes:
    """A self-checking file: a header with the body's length and hash, then 20-400 kB of body."""
    body = os.urandom(20_000 + (writer * 7919 + seq * 104_729) % 380_000)
    head = f"writer={writer} seq={seq} len={len(body)} sha={hashlib.sha256(body).hexdigest()}\n".encode()
    return head + body


def check(data: bytes) -> tuple[int, int]:
    """(writer, seq) of a whole file; AssertionError for a partial or mixed one."""
    head, _, body = data.partition(b"\n")
    fields = dict(kv.split("=") for kv in head.decode().split())
    assert int(fields["len"]) == len(body), f"partial file: {len(body)} of {fields['len']} bytes"
    assert hashlib.sha256(body).hexdigest() == fields["sha"], "mixed file"
    return int(fields["writer"]), int(fields["seq"])


def _writer(path: str, writer: int, start, mode: str) -> None:
    start.wait()
    for seq in range(WRITES):
        data = _payload(writer, seq)
        if mode == "atomic":
            with atomic_write(path) as tmp:
                tmp.write_bytes(data)
        else:  # what the platform must not do: write the target in place
            Path(path).write_bytes(data)


def _race(tmp_path: Path, mode: str) -> tuple[list[str], set[tuple[int, int]]]:
    """Two writer processes on one target while this process reads it; (errors seen, versions seen)."""
    target = tmp_path / "shared.bin"
    target.write_bytes(_payload(9, 0))
    ctx = mp.get_context("spawn")
    start = ctx.Barrier(2)  # both writers ready (imports done) before either begins: they really overlap
    procs = [ctx.Process(target=_writer, args=(str(target), w, start, mode)) for w in (1, 2)]
    for p in procs:
        p.start()
    errors, seen = [], set()

    def look() -> None:
        try:
            seen.add(check(target.read_bytes()))
        except (AssertionError, ValueError, KeyError, UnicodeDecodeError) as exc:
            errors.append(str(exc))
        except FileNotFoundError:  # never expected: a rename replaces the target, it is never absent
            errors.append("target missing")

    while any(p.is_alive() for p in procs):
        look()
    for p in procs:
        p.join(60)
        assert p.exitcode == 0
    look()  # the file the writers left: two in-place writers can leave it mixed, which counts as an error seen
    return errors, seen


def test_concurrent_writers_leave_whole_files_and_no_temp_files(tmp_path):
    errors, seen = _race(tmp_path, "atomic")
    assert errors == []
    assert len(seen) > 2  # the reader did see the writers' versions come and go
    assert [p.name for p in tmp_path.iterdir()] == ["shared.bin"]  # no .partial left behind


def test_the_race_test_sees_in_place_writes(tmp_path):
    """The control: without atomic_write the same race shows partial files (so the test above means something)."""
    errors, _ = _race(tmp_path, "in-place")
    assert errors, "in-place writes were never seen half-written; the race test is too weak on this machine"


def test_failure_mid_write_keeps_the_previous_content(tmp_path):
    target = tmp_path / "out.json"
    target.write_text('{"old": true}')
    with pytest.raises(RuntimeError, match="disk on fire"):
        with atomic_write(target) as tmp:
            tmp.write_text('{"new": tr')  # half written when the writer fails
            raise RuntimeError("disk on fire")
    assert target.read_text() == '{"old": true}'
    assert [p.name for p in tmp_path.iterdir()] == ["out.json"]


def _killed_writer(path: str) -> None:
    with atomic_write(path) as tmp:
        tmp.write_text("half")
        os._exit(3)  # the process dies mid-write: no cleanup, no rename


def test_a_killed_writer_leaves_the_target_intact(tmp_path):
    target = tmp_path / "out.txt"
    target.write_text("previous")
    p = mp.get_context("spawn").Process(target=_killed_writer, args=(str(target),))
    p.start()
    p.join(60)
    assert p.exitcode == 3
    assert target.read_text() == "previous"
    # its temp file is hidden and never read (removing other writers' temp files would race with them)
    assert all(q.name.startswith(".out.txt.") and q.name.endswith(".partial") for q in tmp_path.iterdir() if q != target)


def test_data_is_fsynced_before_the_rename_and_the_folder_after(tmp_path, monkeypatch):
    events: list[tuple[str, str]] = []
    real_fsync, real_replace = os.fsync, os.replace

    def fsync(fd):
        events.append(("fsync", os.readlink(f"/proc/self/fd/{fd}")))
        return real_fsync(fd)

    def replace(src, dst):
        events.append(("replace", str(dst)))
        return real_replace(src, dst)

    monkeypatch.setattr(os, "fsync", fsync)
    monkeypatch.setattr(os, "replace", replace)
    target = tmp_path / "x.txt"
    with atomic_write(target) as tmp:
        tmp.write_text("data")
    kinds = [(k, Path(p).name if k == "fsync" else p) for k, p in events]
    assert kinds[0][0] == "fsync" and kinds[0][1].endswith(".partial")
    assert kinds[1] == ("replace", str(target))
    assert kinds[2] == ("fsync", tmp_path.name)  # the folder: the rename is on disk too
    assert target.read_text() == "data"


def test_long_names_still_get_a_temp_name_that_fits(tmp_path):
    target = tmp_path / ("n" * 250 + ".json")
    with atomic_write(target) as tmp:
        assert len(tmp.name) <= 255
        tmp.write_text("{}")
    assert target.read_text() == "{}"


def _tiny_space():
    from tiangou.bo import SearchSpace

    return SearchSpace.from_dict({"factors": [{"name": "clip", "kind": "ordinal", "values": [0.1, 0.2]},
                                              {"name": "lam", "kind": "ordinal", "values": [0.9, 0.95]}]})


@pytest.mark.parametrize("writer", ["study", "posterior_table", "motion_imitation"])
def test_platform_writers_are_atomic(writer, tmp_path, monkeypatch):
    """The writers go through atomic_write: a failure while writing leaves the old file and no temp file."""
    import tiangou.paths

    target = tmp_path / f"out.{writer}"
    target.write_text("previous")
    calls = []
    real = tiangou.paths.atomic_write

    def spy(path):
        calls.append(Path(path))
        return real(path)

    if writer == "study":
        import tiangou.bo.study as mod
        from tiangou.bo import GPConfig, Study

        space = _tiny_space()
        monkeypatch.setattr(mod, "atomic_write", spy)
        Study(space, GPConfig(fit=False), path=target).observe({"clip": 0.1, "lam": 0.9}, 1.0)
    elif writer == "posterior_table":
        import tiangou.bo.report as mod
        from tiangou.bo import GPConfig, Study

        space = _tiny_space()
        study = Study(space, GPConfig(fit=False))
        study.observe({"clip": 0.1, "lam": 0.9}, 1.0)
        monkeypatch.setattr(mod, "atomic_write", spy)
        mod.write_posterior_table(study, target)
    else:
        import tiangou.motion.motion_imitation as mod
        from tiangou.learn import reference_clips

        monkeypatch.setattr(mod, "atomic_write", spy)
        mod.write_motion_imitation(reference_clips([])[0], target)
    assert calls == [target]
    assert target.read_text() != "previous"
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".partial")]


def test_study_save_is_atomic_under_concurrent_readers(tmp_path):
    """A reader polling a study file while it is saved never reads half a JSON document."""
    import json
    import threading

    from tiangou.bo import GPConfig, SearchSpace, Study

    space = SearchSpace.from_dict({"factors": [{"name": "lr", "kind": "log", "values": [10.0 ** -k for k in range(1, 9)]},
                                               {"name": "clip", "kind": "ordinal", "values": [0.1 * k for k in range(1, 9)]}]})
    path = tmp_path / "study.json"
    study = Study(space, GPConfig(fit=False), path=path)
    study.save()
    bad, stop = [], threading.Event()

    def read() -> None:
        while not stop.is_set():
            try:
                json.loads(path.read_text())
            except ValueError as exc:
                bad.append(str(exc))

    reader = threading.Thread(target=read)
    reader.start()
    t0 = time.perf_counter()
    try:
        for c in study.suggest(q=40):
            study.observe(c, 1.0)
    finally:
        stop.set()
        reader.join()
    assert bad == [] and time.perf_counter() - t0 < 60
    assert {p.name for p in tmp_path.iterdir()} == {"study.json", "study.json.lock"}

"""A damaged journal never stops the bridge, and an earlier session's scene can be reopened.

Real headless Blender children of the tests' own (they are killed and their journals cut).
"""

from __future__ import annotations

import json
import os
import signal
import stat
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import anyio
import numpy as np
import pytest
from mcp import ClientSession, StdioServerParameters, stdio_client

from blender_bridge import change_log, journal
from server.bridge import Bridge
from server.bridge_client import BridgeError
from server.config import Settings
from tests.conftest import require_blender

pytestmark = [pytest.mark.blender, pytest.mark.timeout(300)]

SPINE = [[float(np.cos(t)), float(np.sin(t)), 0.1 * t] for t in np.linspace(0, 4, 20)]


def _settings(out: Path, **kw: object) -> Settings:
    return Settings(out_dir=out, bridge_port=None, bridge_token=None, call_timeout=60, **kw)  # type: ignore[arg-type]


def _ready_dirs() -> set[str]:
    return {p.name for p in Path(tempfile.gettempdir()).glob("bp_ready_*")}


@pytest.fixture
def private_tmp(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A temporary folder of this test's own, so other processes' bp_ready_* never count."""
    folder = tmp_path / "tmp"
    folder.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(folder))
    return folder


def _names(b: Bridge) -> list[str]:
    return sorted(o["name"] for o in b.call("scene_info")[0]["objects"])


def _crash_message(b: Bridge) -> str:
    """The message of the call that meets the killed bridge (bridge_crashed, restarted)."""
    with pytest.raises(BridgeError) as exc:
        b.call("scene_info")
    assert exc.value.etype == "bridge_crashed"
    return exc.value.message


def _kill(b: Bridge) -> int:
    pid = int(b.call("ping")[0]["pid"])
    os.kill(pid, signal.SIGKILL)
    assert b.process is not None and b.process.proc is not None
    b.process.proc.wait(10)
    return pid


def _settle(path: Path, generations: int, timeout: float = 30.0) -> None:
    """Wait for the idle checkpoint that makes `generations` journal files (BP_JOURNAL_IDLE_S
    is short in these tests)."""
    deadline = time.monotonic() + timeout
    while len(journal.generations(path)) < generations:
        assert time.monotonic() < deadline, journal.generations(path)
        time.sleep(0.05)


def test_a_cut_journal_falls_back_a_generation_and_never_loops(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, private_tmp: Path
) -> None:
    require_blender()
    monkeypatch.setenv("BP_JOURNAL_IDLE_S", "0.2")
    # Secrets of the HTTP front door: the Blender child must not inherit them (issue 15 item 7).
    monkeypatch.setenv("BP_HTTP_TOKEN", "h" * 40)
    monkeypatch.setenv("BP_OAUTH_PASSPHRASE", "the owner's passphrase")
    assert _ready_dirs() == set()
    b = Bridge(_settings(tmp_path))
    try:
        b.call("build_vessel", {"spine": SPINE, "name": "First"})
        assert b.process is not None and b.process.proc is not None
        path = b.process.journal
        _settle(path, 2)  # the empty scene at start, then the idle checkpoint after First
        b.call("build_vessel", {"spine": SPINE, "name": "Second"})
        _settle(path, 3)
        env = Path(f"/proc/{b.process.proc.pid}/environ").read_bytes().split(b"\0")
        names = {e.split(b"=", 1)[0] for e in env}
        assert b"BP_TOKEN" in names
        assert not names & {b"BP_HTTP_TOKEN", b"BP_OAUTH_PASSPHRASE", b"BP_BRIDGE_TOKEN"}

        # The scene is the user's: folder 0700, every journal generation and change log 0600,
        # the bridge's log 0600.
        gens = journal.generations(path)
        logs = change_log.logs(path)
        assert len(gens) == 3 and len(logs) == 2  # the change logs after the start, after First
        assert stat.S_IMODE(path.parent.stat().st_mode) == 0o700
        assert all(stat.S_IMODE(p.stat().st_mode) == 0o600 for p in gens + logs)
        assert stat.S_IMODE((tmp_path / "logs" / "bridge.log").stat().st_mode) == 0o600
        assert stat.S_IMODE((tmp_path / "logs").stat().st_mode) == 0o700

        # Cut the newest generation in half, then kill the bridge.
        size = path.stat().st_size
        with open(path, "r+b") as f:
            f.truncate(size // 2)
        old_pid = _kill(b)
        msg = _crash_message(b)
        # The fallback is the generation before (after First), then its change log, which
        # holds Second: nothing is lost. The damaged file is kept whole.
        assert "as it was after the last completed change" in msg, msg
        assert "1 save(s) before the last: the newer ones were damaged" in msg, msg
        assert "1 later change(s) replayed from the change log" in msg and "saved at" in msg, msg
        assert "moved aside" in msg and ".0.damaged-" in msg, msg
        assert _names(b) == ["First", "Second"]
        aside = list(path.parent.glob(f"{path.stem}.0.damaged-*.blend"))
        assert len(aside) == 1 and aside[0].stat().st_size == size // 2
        pid = int(b.call("ping")[0]["pid"])
        assert pid != old_pid
        # No restart loop: the same bridge answers call after call and saves good journals.
        b.call("build_vessel", {"spine": SPINE, "name": "Third"})
        assert int(b.call("ping")[0]["pid"]) == pid
        assert journal.looks_complete(path) and _names(b) == ["First", "Second", "Third"]

        # Every generation damaged: an empty scene, said so, and still no loop.
        for p in journal.generations(path):
            p.write_bytes(b"BLENDER-garbage")
        _kill(b)
        with pytest.raises(BridgeError) as exc:
            b.call("scene_info")
        assert "the scene is empty" in exc.value.message and "moved aside" in exc.value.message
        assert _names(b) == []
        assert int(b.call("ping")[0]["pid"]) == int(b.call("ping")[0]["pid"])
    finally:
        b.stop()
    assert _ready_dirs() == set()  # no bp_ready_* folder left behind (3 starts)


def test_serve_restore_reopens_the_previous_session_and_prunes_old_ones(tmp_path: Path) -> None:
    require_blender()
    folder = tmp_path / "journal"
    folder.mkdir()
    old = time.time() - 30 * 86400
    for i in range(3):  # three stale sessions a month old: pruned by age
        stale = folder / f"session-{99_999_910 + i}-dead.blend"
        stale.write_bytes(b"BLENDER old")
        os.utime(stale, (old, old))
    first = Bridge(_settings(tmp_path))
    try:
        first.call("build_vessel", {"spine": SPINE, "name": "Kept"})
        assert first.process is not None
        ours = first.process.journal
    finally:
        first.stop()
    # That session's server was this test process, which still runs: name its journal as an
    # exited server's would be (journals of live processes are never an "earlier session").
    previous = folder / ours.name.replace(f"session-{os.getpid()}-", "session-99999999-")
    for gen in journal.generations(ours) + change_log.logs(ours):
        gen.rename(folder / gen.name.replace(ours.stem, previous.stem))

    fresh = Bridge(_settings(tmp_path))  # without --restore: a new, empty scene
    try:
        assert _names(fresh) == []
    finally:
        fresh.stop()

    # `serve --restore`, as an MCP client launches it: the earlier session's scene is back.
    async def restored_names() -> tuple[list[str], str]:
        env = {k: v for k, v in os.environ.items() if not k.startswith("BP_")}
        params = StdioServerParameters(
            command=sys.executable,
            args=["-m", "server", "serve", "--restore", "--out-dir", str(tmp_path)],
            env=env,
        )
        async with stdio_client(params) as (read, write), ClientSession(read, write) as c:
            await c.initialize()
            r = await c.call_tool("scene_info", {})
            assert not r.is_error, r.content
            names = sorted(o["name"] for o in r.structured_content["objects"])
            return names, r.structured_content["restored"]

    names, restored = anyio.run(restored_names)
    assert names == ["Kept"]
    # The result says what was restored, from which file and when (not only the log).
    assert "restored as it was after the last completed change (1 object(s))" in restored
    assert "saved at" in restored
    log = (tmp_path / "logs" / "server.log").read_text()
    assert f"serve --restore: reopening {previous}" in log
    assert "the scene was restored as it was after the last completed change (1 object(s))" in log
    assert previous.exists()  # copied in, never moved: the earlier session's file stays
    assert not list(folder.glob("session-9999991?-dead*"))


def test_prune_keeps_the_newest_sessions_and_the_current_one(tmp_path: Path) -> None:
    now = time.time()
    dead = 99_999_900  # beyond any pid_max: processes that no longer run

    def made(name: str, age: float) -> Path:
        p = tmp_path / name
        p.write_bytes(b"BLENDER")
        os.utime(p, (now - age, now - age))
        return p

    for i in range(8):
        for suffix in (".blend", ".1.blend"):
            made(f"session-{dead + i}-x{suffix}", 60 * i)
    current = tmp_path / f"session-{dead + 7}-x.blend"  # the oldest by time, but it is ours
    live = made(f"session-{os.getppid()}-live.blend", 30 * 86400)  # old, but its process runs
    made(f".session-{dead + 3}-x.0123.tmp.blend@", 7200)  # a save cut short by a crash
    fresh = made(f".session-{dead + 7}-x.4567.tmp.blend", 0)  # a save under way now
    gone = journal.prune(tmp_path, keep=3, exclude=current, now=now)
    left = sorted(p.name for p in tmp_path.iterdir())
    kept = [f"session-{dead + i}-x{s}" for i in (0, 1, 2, 7) for s in (".blend", ".1.blend")]
    assert left == sorted([fresh.name, live.name, *kept])
    assert len(gone) == 9
    # `serve --restore` takes the newest earlier session's journal, never a live one's.
    assert journal.newest_readable(tmp_path, exclude=current) is None  # none is a whole .blend


def _state(b: Bridge) -> dict[str, object]:
    """Every object's name, statistics and placement: what a replay must reproduce."""
    out: dict[str, object] = {}
    for o in b.call("scene_info")[0]["objects"]:
        info = b.call("scene_info", {"name": o["name"]})[0]["object"]
        out[o["name"]] = {k: info.get(k) for k in ("stats", "location", "materials")}
    return out


def test_changes_after_the_checkpoint_are_logged_and_replayed_after_a_kill(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, private_tmp: Path
) -> None:
    """Between checkpoints a call costs one append to the change log, not a save of the
    scene; a killed bridge comes back with every answered change, by replaying the log (a
    cut record at its end is ignored). A call that reads outside state takes a checkpoint."""
    require_blender()
    monkeypatch.setenv("BP_JOURNAL_IDLE_S", "3600")  # no idle checkpoint in this test
    b = Bridge(_settings(tmp_path))
    try:
        b.call("build_vessel", {"spine": SPINE, "name": "A"})
        assert b.process is not None
        path = b.process.journal
        size_at_start = path.stat().st_size
        mtime_at_start = path.stat().st_mtime_ns
        b.call("scatter_points", {"count": 3000, "seed": 7, "name": "Cloud"})
        b.call("build_vessel", {"spine": SPINE, "name": "B", "radius": 0.3})
        b.call("transform_object", {"objects": ["B"], "location": [0.5, 0, 0]})
        b.call("combine_objects", {"objects": ["A", "B"], "operation": "union", "name": "AB"})
        b.call("set_material", {"objects": ["AB"], "material": "Red", "color": [1, 0, 0]})
        b.call("transform_object", {"objects": ["Cloud"], "copies": 2, "location": [3, 0, 0]})
        # Only the start's checkpoint so far: no call saved the scene, each appended a record.
        assert len(journal.generations(path)) == 1
        assert path.stat().st_mtime_ns == mtime_at_start and path.stat().st_size == size_at_start
        (log,) = change_log.logs(path)
        assert [e.op for e in change_log.read(log)] == [
            "build_vessel", "scatter_points", "build_vessel", "transform_object",
            "combine_objects", "set_material", "transform_object",
        ]  # fmt: skip
        before = _state(b)
        assert set(before) == {"AB", "Cloud", "Cloud.001", "Cloud.002"}

        # A record cut short (a crash mid-append, before its reply) is ignored.
        with open(log, "ab") as f:
            f.write(change_log.change_record("build_vessel", {"spine": SPINE}, {})[:40])
        _kill(b)
        msg = _crash_message(b)
        assert "as it was after the last completed change (4 object(s))" in msg, msg
        assert "then 7 later change(s) replayed from the change log" in msg, msg
        assert _state(b) == before

        # The restart took a checkpoint of the replayed scene; a file import (outside state)
        # is not logged but saved, so the journal holds it without its file.
        gens = len(journal.generations(path))
        (tmp_path / "part.obj").write_text(
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 1 4 3\n"
        )
        b.call("import_file", {"path": "part.obj", "name": "Part"})
        assert len(journal.generations(path)) == min(gens + 1, journal.GENERATIONS)
        (tmp_path / "part.obj").unlink()
        b.call("transform_object", {"objects": ["Part"], "location": [0, 0, 2]})
        after = _state(b)
        _kill(b)
        _crash_message(b)
        assert _state(b) == after
    finally:
        b.stop()


def _running(pid: int) -> bool:
    """Whether process pid runs (a zombie, exited but not yet reaped, does not)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except FileNotFoundError:
        return False
    except OSError:  # no /proc: ask the kernel
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return False
        return True


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX reparents an orphan; Windows does not")
def test_a_server_killed_outright_leaves_no_blender_running_and_its_scene_restorable(
    tmp_path: Path,
) -> None:
    """SIGKILL gives the server no chance to stop its Blender: the bridge notices that the
    process that started it is gone and stops by itself, its journal closed, and the next
    `serve --restore` reopens the scene."""
    require_blender()
    script = (
        "import sys, time\n"
        "from pathlib import Path\n"
        "from server.bridge import Bridge\n"
        "from server.config import Settings\n"
        "b = Bridge(Settings(out_dir=Path(sys.argv[1]), bridge_port=None, bridge_token=None))\n"
        f"b.call('build_vessel', {{'spine': {json.dumps(SPINE)}, 'name': 'Kept'}})\n"
        "print(b.call('ping')[0]['pid'], flush=True)\n"
        "time.sleep(600)\n"
    )
    env = {k: v for k, v in os.environ.items() if not k.startswith("BP_")}
    env["PYTHONPATH"] = str(Path(__file__).resolve().parents[2])
    server = subprocess.Popen(
        [sys.executable, "-c", script, str(tmp_path)], stdout=subprocess.PIPE, text=True, env=env
    )
    blender = 0
    try:
        assert server.stdout is not None
        blender = int(server.stdout.readline())
        assert _running(blender)
        server.send_signal(signal.SIGKILL)
        server.wait(timeout=30)
        deadline = time.monotonic() + 60
        while _running(blender) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not _running(blender), "the orphaned Blender is still running"
    finally:
        server.kill()
        if blender and _running(blender):
            os.kill(blender, signal.SIGKILL)
    log = (tmp_path / "logs" / "bridge.log").read_text()
    assert "is gone: stopping" in log
    again = Bridge(_settings(tmp_path, restore_previous=True))
    try:
        assert _names(again) == ["Kept"]
    finally:
        again.stop()

"""The journal's change log file (blender_bridge/change_log.py): records read back as written,
arrays in binary; a record cut short or damaged ends the log there, never raises."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from blender_bridge import change_log
from blender_bridge.contracts.vessel import BuildVesselArgs


def _log(tmp_path: Path, records: list[bytes]) -> Path:
    journal = tmp_path / "session-1-ab.blend"
    lg = change_log.ChangeLog(journal, "t0")
    lg.append(records, seconds=0.5)
    assert lg.changes == len(records) and lg.bytes == sum(map(len, records))
    lg.close()
    return lg.path


def test_a_call_is_logged_by_its_validated_arguments_with_arrays_in_binary(
    tmp_path: Path,
) -> None:
    spine = np.column_stack([np.linspace(0, 1, 500), np.zeros(500), np.zeros(500)])
    params = BuildVesselArgs.model_validate({"spine": spine, "radius": 0.2, "name": "V"})
    rec = change_log.record_of("build_vessel", params, {}, {})
    assert len(rec) < spine.nbytes + 2000  # the spine travels as 12 kB of float64, not JSON
    path = _log(tmp_path, [rec, change_log.change_record("delete_objects", {"all": True}, {})])
    assert path.name == "session-1-ab.t0.log" and change_log.logs(
        tmp_path / "session-1-ab.blend"
    ) == [path]
    first, second = change_log.read(path)
    again = BuildVesselArgs.model_validate(change_log_args(first))
    assert np.array_equal(again.spine, spine) and again.radius == 0.2 and again.name == "V"
    assert (second.op, second.args) == ("delete_objects", {"all": True})


def change_log_args(entry: change_log.Entry) -> dict:
    from blender_bridge.contracts.arrays import join_attachments

    return join_attachments(entry.args, entry.attachments)


def test_a_cut_or_damaged_record_ends_the_log_without_raising(tmp_path: Path) -> None:
    recs = [change_log.change_record("op", {"i": i}, {}) for i in range(3)]
    path = _log(tmp_path, recs)
    whole = path.read_bytes()
    for cut in (len(whole) - 1, len(whole) - len(recs[2]) + 5, len(whole) - len(recs[2]) + 2):
        path.write_bytes(whole[:cut])
        assert [e.args["i"] for e in change_log.read(path)] == [0, 1]
    damaged = bytearray(whole)
    damaged[len(recs[0]) + 30] ^= 0xFF  # a flipped bit in the second record's body
    path.write_bytes(bytes(damaged))
    assert [e.args["i"] for e in change_log.read(path)] == [0]
    path.write_bytes(b"garbage" * 10)
    assert list(change_log.read(path)) == []
    assert list(change_log.read(tmp_path / "missing.log")) == []


def test_the_next_record_names_the_following_checkpoint(tmp_path: Path) -> None:
    journal = tmp_path / "session-1-ab.blend"
    lg = change_log.ChangeLog(journal, "t0")
    lg.append([change_log.change_record("op", {}, {})])
    lg.close(next_token="t1")
    assert lg.changes == 1  # the link is not a change
    entries = list(change_log.read(lg.path))
    assert [e.op for e in entries] == ["op", None] and entries[1].next == "t1"
    # A log with nothing in it is not created just to say where the next one is.
    empty = change_log.ChangeLog(journal, "t2")
    empty.close(next_token="t3")
    assert not empty.path.exists()

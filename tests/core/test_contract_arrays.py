"""Array fields of the contracts: lists, attachments, files and recorded references.

Independent answers: arrays written by the test (numpy, hand-written CSV/PLY) come back equal;
limits are refused before the data is allocated (a .npy header that declares too many rows is
refused without reading the rows).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated

import numpy as np
import pytest
from pydantic import ValidationError

from blender_bridge.contracts.arrays import (
    ArraySpec,
    FileRef,
    join_attachments,
)
from blender_bridge.contracts.base import Contract, describe_validation_error
from blender_bridge.contracts.vessel import BuildVesselArgs


class Cloud(Contract):
    points: Annotated[np.ndarray, ArraySpec(cols=3, min_len=2, max_len=1000)]
    radii: Annotated[np.ndarray, ArraySpec(cols=None, max_len=1000, positive=True)] | None = None


class Nested(Contract):
    inner: Cloud


def error_of(model, data, **ctx) -> tuple[str, str | None]:
    with pytest.raises(ValidationError) as exc:
        model.model_validate(data, context=ctx or None)
    return describe_validation_error(exc.value)


def test_a_json_list_becomes_a_float64_array() -> None:
    c = Cloud.model_validate({"points": [[0, 0, 0], [1, 2, 3]], "radii": [1, 2]})
    assert c.points.dtype == np.float64 and c.points.shape == (2, 3)
    assert c.points.tolist() == [[0, 0, 0], [1, 2, 3]] and c.radii.tolist() == [1.0, 2.0]


@pytest.mark.parametrize(
    ("data", "field", "words"),
    [
        ({"points": [[0, 0, 0]]}, "points", "at least 2"),
        ({"points": [[0, 0], [1, 1]]}, "points", "[x, y, z]"),
        ({"points": [[0, 0, 0], [1, float("nan"), 0]]}, "points[1]", "finite"),
        ({"points": [[0, 0, 0], [1e300, 0, 0]]}, "points[1]", "magnitude"),
        ({"points": [[0, 0, 0], [1, 0, 0]], "radii": [1, -1]}, "radii[1]", "> 0"),
        # the first row that breaks a rule is named, wherever it lies
        ({"points": [[0, 0, 0], [1, 0, 0], [2, float("-inf"), 0]]}, "points[2]", "finite"),
        ({"points": [[0, 0, 0], [1, 0, 0], [0, 0, -1e300], [1e300, 0, 0]]}, "points[2]", "magn"),
        ({"points": [[0, 0, 0], [1, 0, 0]], "radii": [1, 2, 0, -3]}, "radii[2]", "> 0"),
        ({"points": [[0, 0, 0], [1, 0, 0]], "extra": 1}, "extra", "unknown field"),
        ({"points": "a.txt"}, "points", ".npy"),
        ({"points": "a\x00b.npy"}, "points", "NUL"),
    ],
)
def test_bad_arrays_are_refused_naming_the_field(data, field, words) -> None:
    message, got = error_of(Cloud, data)
    assert got == field and words in message, message


def test_a_list_over_the_limit_is_refused_before_it_becomes_an_array() -> None:
    row = [0.0, 0.0, 0.0]
    message, field = error_of(Cloud, {"points": [row] * 1001})
    assert field == "points" and "1,001 rows; at most 1,000" in message


def test_unknown_keys_are_refused_at_every_level() -> None:
    message, field = error_of(Nested, {"inner": {"points": [[0, 0, 0], [1, 0, 0]], "pionts": 1}})
    assert field == "inner.pionts", message


def test_a_bool_is_not_made_from_any_string() -> None:
    spine = [[0, 0, 0], [1, 0, 0]]
    assert BuildVesselArgs.model_validate({"spine": spine, "closed": "false"}).closed is False
    _, field = error_of(BuildVesselArgs, {"spine": spine, "closed": "nope"})
    assert field == "closed"


def test_the_server_passes_a_file_name_on_unread() -> None:
    c = Cloud.model_validate({"points": "clouds/a.npy"})
    assert isinstance(c.points, FileRef) and c.points == "clouds/a.npy"
    assert c.model_dump(mode="json") == {"points": "clouds/a.npy", "radii": None}


def write_ply(path: Path, pts: np.ndarray, binary: bool) -> None:
    head = (
        f"ply\nformat {'binary_little_endian' if binary else 'ascii'} 1.0\n"
        f"element vertex {len(pts)}\nproperty float x\nproperty float y\nproperty float z\n"
        "property uchar red\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n"
    )
    with open(path, "wb") as f:
        f.write(head.encode())
        if binary:
            rec = np.zeros(len(pts), dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("r", "u1")])
            rec["x"], rec["y"], rec["z"] = pts.T
            f.write(rec.tobytes())
        else:
            for p in pts:
                f.write(f"{p[0]} {p[1]} {p[2]} 7\n".encode())


@pytest.mark.parametrize("kind", ["npy", "csv", "ply_ascii", "ply_binary"])
def test_a_file_under_the_output_directory_is_read(tmp_path, kind) -> None:
    pts = np.array([[0, 0, 0], [0.5, 0.25, 1], [1, 2, 3]], dtype=np.float64)
    name = f"cloud.{kind.split('_')[0]}"
    path = tmp_path / name
    if kind == "npy":
        np.save(path, pts)
    elif kind == "csv":
        path.write_text("x,y,z\n" + "\n".join(",".join(str(v) for v in p) for p in pts) + "\n")
    else:
        write_ply(path, pts, binary=kind == "ply_binary")
    c = Cloud.model_validate({"points": name}, context={"roots": [tmp_path]})
    assert np.array_equal(
        c.points, pts.astype(np.float32).astype(np.float64) if "ply" in kind else pts
    )


def test_files_outside_the_allowed_directories_are_refused(tmp_path) -> None:
    out, other = tmp_path / "out", tmp_path / "other"
    out.mkdir()
    other.mkdir()
    np.save(other / "p.npy", np.zeros((3, 3)))
    os.symlink(other / "p.npy", out / "link.npy")
    for name in ("../other/p.npy", "link.npy", str(other / "p.npy")):
        message, field = error_of(Cloud, {"points": name}, roots=[out])
        assert field == "points" and ("leaves" in message or "relative" in message), message


def test_a_npy_declaring_too_many_rows_is_refused_before_reading(tmp_path) -> None:
    path = tmp_path / "big.npy"
    with open(path, "wb") as f:  # the header of a 2,000,000 x 3 array, and no data at all
        np.lib.format.write_array_header_1_0(
            f, {"descr": "<f8", "fortran_order": False, "shape": (2_000_000, 3)}
        )
    message, field = error_of(Cloud, {"points": "big.npy"}, roots=[tmp_path])
    assert field == "points" and "2,000,000 rows; at most 1,000" in message


def test_a_recorded_array_is_kept_once_and_read_back_exactly(tmp_path) -> None:
    pts = np.random.default_rng(1).normal(size=(500, 3))
    c = Cloud.model_validate({"points": pts})
    rec = c.model_dump(mode="json", context={"store": tmp_path})
    ref = rec["points"]
    assert ref["shape"] == [500, 3] and (tmp_path / ref["file"]).is_file()
    again = Cloud.model_validate(rec, context={"roots": [tmp_path]})
    assert np.array_equal(again.points, pts)
    # A kept file that changed is refused: the recipe would not re-run what was made.
    np.save(tmp_path / ref["file"], pts + 1)
    message, field = error_of(Cloud, rec, roots=[tmp_path])
    assert field == "points" and "changed" in message


def test_small_arrays_stay_inline_in_a_recipe(tmp_path) -> None:
    c = Cloud.model_validate({"points": [[0, 0, 0], [1, 0, 0]]})
    assert c.model_dump(mode="json", context={"store": tmp_path})["points"] == [
        [0, 0, 0],
        [1, 0, 0],
    ]


def test_arrays_travel_as_attachments_and_come_back_equal() -> None:
    pts = np.random.default_rng(2).normal(size=(40_000, 3))
    c = BuildVesselArgs.model_validate({"spine": pts, "radii": np.full(40_000, 0.1)})
    attachments: dict = {}
    wire = c.model_dump(mode="json", context={"attachments": attachments})
    assert wire["spine"] == {"$attachment": "a0"} and wire["radii"] == {"$attachment": "a1"}
    assert len(repr(wire)) < 2_000  # the JSON header stays small whatever the spine's size
    back = BuildVesselArgs.model_validate(join_attachments(wire, attachments))
    assert np.array_equal(back.spine, pts) and np.array_equal(back.radii, c.radii)


def test_a_list_sent_as_json_text_is_read_as_the_list() -> None:
    c = Cloud.model_validate({"points": "[[0, 0, 0], [1, 2, 3]]"})
    assert c.points.tolist() == [[0, 0, 0], [1, 2, 3]]
    message, field = error_of(Cloud, {"points": "[[0, 0, 0], [1, 2"})
    assert field == "points" and "not valid JSON" in message

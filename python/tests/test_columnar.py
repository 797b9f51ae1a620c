"""The columnar library (Arrow IPC) read by pyarrow and polars as it is: one row per
configuration, the same numbers as the JSON library, and rivet reads it back."""

import json

import numpy as np
import pytest

import rivet
from conftest import GOLDEN_TASK, run_cli

pa_ipc = pytest.importorskip("pyarrow.ipc")
pl = pytest.importorskip("polars")


def test_pyarrow_and_polars_read_the_arrow_library_row_for_row(tmp_path):
    json_path, arrow_path = tmp_path / "library.json", tmp_path / "library.arrow"
    run_cli("optimize", "--task", str(GOLDEN_TASK), "--out", str(json_path))
    run_cli("optimize", "--task", str(GOLDEN_TASK), "--out", str(arrow_path))
    doc = json.loads(json_path.read_text())
    expected = []
    for h in doc["holes"]:
        for omega, s in h["solutions"].items():
            expected += [(h["id"], float(omega), "before", b["q"], b["d"]) for b in s["before"]]
            expected += [(h["id"], float(omega), "after", a["q"], a["d"]) for a in s["after"]]
    table = pa_ipc.open_file(str(arrow_path)).read_all()
    assert table.num_rows == len(expected)
    rows = list(zip(table["hole"].to_pylist(), table["omega"].to_pylist(), table["set"].to_pylist(), table["q"].to_pylist(), table["d"].to_pylist()))
    assert rows == expected, "every configuration, bit for bit"
    meta = json.loads(table.schema.metadata[b"rivet.library"])
    assert meta["task"] == doc["task"] and [h["id"] for h in meta["holes"]] == [h["id"] for h in doc["holes"]]

    frame = pl.read_ipc(arrow_path)
    after = frame.filter(pl.col("set") == "after")
    assert after.height == sum(1 for r in expected if r[2] == "after")
    best = after.group_by("hole", "omega").agg(pl.col("d").min()).sort("hole", "omega")
    for hole, omega, d in best.iter_rows():
        assert d == min(a["d"] for a in next(h for h in doc["holes"] if h["id"] == hole)["solutions"][rivet_key(omega)]["after"])

    library = rivet.Library.load(arrow_path)
    assert library == rivet.Library.load(json_path)
    assert np.array_equal(library.configurations(doc["holes"][0]["id"]), rivet.Library.load(json_path).configurations(doc["holes"][0]["id"]))


def rivet_key(omega):
    return str(int(omega)) if float(omega).is_integer() else repr(omega)

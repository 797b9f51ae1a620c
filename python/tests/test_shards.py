"""A task optimised in shards on a Dask cluster (a LocalCluster of two worker processes) and
merged is the one run's library, bit for bit; libraries pickle; bad shards raise by name."""

import importlib.util
import json
import pickle

import pytest

import rivet
from conftest import ROOT, timeless

distributed = pytest.importorskip("dask.distributed")


def forty_hole_task(tmp_path):
    scene = json.loads((ROOT / "scenes" / "panel64.json").read_text())
    rows = ["id,x,y,z,nx,ny,nz,group,cluster"]
    for h in scene["holes"][:40]:
        rows.append(",".join([h["id"], *map(repr, h["position"]), *map(repr, h["normal"]), h["group"], h["cluster"]]))
    (tmp_path / "holes.csv").write_text("\n".join(rows) + "\n")
    task = tmp_path / "task.toml"
    task.write_text('holes = "holes.csv"\n[vibration]\nomegas = [70.0]\n[optimize]\nconfigs_per_hole = 4\nseed = 7\n')
    return task


def example():
    spec = importlib.util.spec_from_file_location("dask_shards", ROOT / "examples" / "dask_shards.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_shards_on_a_dask_cluster_merge_into_the_one_run_bit_for_bit(tmp_path):
    task = forty_hole_task(tmp_path)
    whole = rivet.Cell.load(task).optimize(threads=2)
    assert len(whole) == 40 and not whole.is_shard
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        merged = example().optimize_in_shards(client, str(task), 5, threads=1)
    assert merged == whole
    assert timeless(json.loads(merged.to_json())) == timeless(json.loads(whole.to_json()))
    assert merged.range == (0, 40) and not merged.is_shard


def test_libraries_pickle_and_shards_merge_in_python_as_on_the_command_line(tmp_path):
    task = forty_hole_task(tmp_path)
    cell = rivet.Cell.load(task)
    parts = [rivet.optimize_shard(task, (i, 3), threads=1) for i in range(3)]
    assert [p.range for p in parts] == [(0, 13), (13, 26), (26, 40)] and all(p.is_shard for p in parts)
    again = pickle.loads(pickle.dumps(parts[1]))
    assert again == parts[1] and again.to_json() == parts[1].to_json()
    assert cell.optimize(holes=(13, 26), threads=1) == parts[1]
    merged = rivet.Library.merge([parts[2], parts[0], parts[1]])
    assert merged == cell.optimize(threads=2)
    for i, p in enumerate(parts):
        p.save(tmp_path / f"s{i}.json")
    import subprocess
    from conftest import rivet_binary

    done = subprocess.run([str(rivet_binary()), "library", "merge", *(str(tmp_path / f"s{i}.json") for i in range(3)), "--out", str(tmp_path / "m.json")], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert rivet.Library.load(tmp_path / "m.json") == merged

    with pytest.raises(rivet.FormatError, match="overlap"):
        rivet.Library.merge([parts[0], parts[0]])
    with pytest.raises(rivet.FormatError, match="holes 13..26 are in no shard"):
        rivet.Library.merge([parts[0], parts[2]])
    with pytest.raises(rivet.InvalidInputError, match="holes: 30..50 is out of bounds"):
        cell.optimize(holes=(30, 50))
    with pytest.raises(rivet.InvalidInputError, match="shard"):
        cell.optimize(shard=(3, 3))
    with pytest.raises(rivet.InvalidInputError, match="not both"):
        cell.optimize(holes=(0, 3), shard=(0, 3))

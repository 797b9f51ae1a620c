"""The pipeline from Python: the same library, plan and replan as the command line, bit for bit."""

import json
import os
import signal
import threading
import time

import numpy as np
import pytest

import rivet
from conftest import GOLDEN_TASK, ROOT, read_json, run_cli, timeless


@pytest.fixture(scope="module")
def cli_outputs(tmp_path_factory):
    out = tmp_path_factory.mktemp("cli")
    task = str(GOLDEN_TASK.relative_to(ROOT))
    run_cli("optimize", "--task", task, "--out", str(out / "library.json"))
    run_cli("plan", "--task", task, "--library", str(out / "library.json"), "--omega", "100", "--out", str(out / "plan.json"))
    run_cli(
        "replan", "--task", task, "--library", str(out / "library.json"), "--plan", str(out / "plan.json"),
        "--at", "R-M05", "--order", "L-T05,L-M06,R-B05,R-M06", "--out", str(out / "replan.json"),
    )
    return out


@pytest.fixture(scope="module")
def cell():
    # The task's path as the command line was given it, so that the recorded `source` agrees.
    cwd = os.getcwd()
    os.chdir(ROOT)
    try:
        return rivet.Cell.load(str(GOLDEN_TASK.relative_to(ROOT)))
    finally:
        os.chdir(cwd)


def test_a_library_made_from_python_is_the_commands(cell, cli_outputs, tmp_path):
    library = cell.optimize(threads=2)
    theirs = rivet.Library.load(cli_outputs / "library.json")
    assert library == theirs
    assert timeless(json.loads(library.to_json())) == timeless(read_json(cli_outputs / "library.json"))
    library.save(tmp_path / "again.json")
    assert rivet.Library.load(tmp_path / "again.json") == library
    m = library.configurations("R-T05", 70.0)
    assert m.shape == (6, 7) and library.displacements("R-T05").shape == (6,)
    assert np.array_equal(library.displacements("R-T05"), [a["d"] for a in read_json(cli_outputs / "library.json")["holes"][1]["solutions"]["70"]["after"]])


def test_plan_and_replan_from_python_are_the_commands(cell, cli_outputs):
    library = rivet.Library.load(cli_outputs / "library.json")
    plan = cell.plan(library, omega=100.0)
    assert timeless(plan.to_dict()) == timeless(read_json(cli_outputs / "plan.json"))
    assert plan.valid and plan.path.shape[1] == 7
    assert plan.path.shape[0] == len(plan.path_holes)
    replanned = cell.replan(rivet.Plan.load(cli_outputs / "plan.json"), library, at="R-M05", order=["L-T05", "L-M06", "R-B05", "R-M06"])
    assert timeless(replanned.to_dict()) == timeless(read_json(cli_outputs / "replan.json"))
    assert replanned.order == ["L-T05", "L-M06", "R-B05", "R-M06"]
    assert np.array_equal(replanned.path[0], np.array(plan.selected[plan.order.index("R-M05")]["q"]))


def test_check_finds_the_collision_the_command_finds(cell):
    inside = np.array([0.0, 0.9, 0.0, -0.3, 0.0, 1.2, 0.0])
    free = np.array([0.0, -0.785398, 0.0, -2.356194, 0.0, 1.570796, 0.785398])
    assert cell.check(free)["valid"] and cell.check(free)["clearance"] > 0
    result = cell.check(inside)
    assert not result["valid"] and result["collisions"], result


def test_ctrl_c_raises_keyboard_interrupt_within_a_second_and_keeps_the_finished_holes():
    cell = rivet.Cell.default()
    sent = []

    def interrupt():
        sent.append(time.monotonic())
        os.kill(os.getpid(), signal.SIGINT)

    # About 3 s of work on two cores; the signal comes after 0.3 s.
    timer = threading.Timer(0.3, interrupt)
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt) as caught:
            cell.optimize(configs_per_hole=200, omega=[70.0], seed=2, threads=2)
    finally:
        timer.cancel()
    latency = time.monotonic() - sent[0]
    assert latency < 1.0, latency
    partial = caught.value.partial
    assert 0 < len(partial) < 64
    # What was finished is what an uninterrupted run makes of those holes.
    whole = cell.optimize(configs_per_hole=200, omega=[70.0], seed=2, resume=partial, threads=2)
    assert len(whole) == 64
    for hole in partial.hole_ids:
        assert np.array_equal(partial.configurations(hole), whole.configurations(hole))


def test_bad_input_raises_the_right_exception_with_a_message(cell, cli_outputs, tmp_path):
    robot = rivet.Robot.panda()
    cases = [
        (lambda: robot.forward_kinematics(np.zeros(6)), ValueError, "shape"),
        (lambda: robot.jacobian(np.zeros((3, 2, 7))), ValueError, "shape"),
        (lambda: robot.mass_matrix([0, 0, np.nan, 0, 0, 0, 0]), ValueError, "q[2]"),
        (lambda: robot.forward_kinematics(np.array([["a"] * 7])), ValueError, "float64"),
        (lambda: robot.forward_kinematics("seven"), ValueError, "q"),
        (lambda: rivet.VibrationModel(robot).displacement(np.zeros(7), -70.0), ValueError, "omega"),
        (lambda: rivet.VibrationModel(robot, stiffness=[1.0, 2.0]), ValueError, "stiffness"),
        (lambda: rivet.VibrationModel(robot).displacement(np.zeros(7), 70.0, metric="rms"), ValueError, "metric"),
        (lambda: rivet.Robot.from_urdf(tmp_path / "none.urdf", "tip"), FileNotFoundError, "none.urdf"),
        (lambda: rivet.Cell.load(tmp_path / "none.toml"), FileNotFoundError, "none.toml"),
        (lambda: rivet.Library.load(tmp_path / "none.json"), FileNotFoundError, "none.json"),
        (lambda: cell.plan(rivet.Library.load(cli_outputs / "library.json"), order=["R-T05", "X-99"]), ValueError, "X-99"),
        (lambda: cell.plan(rivet.Library.load(cli_outputs / "library.json"), start=np.zeros(3)), ValueError, "start"),
        (lambda: cell.plan(rivet.Library.load(cli_outputs / "library.json"), lambda_=-1.0), ValueError, "lambda"),
        (lambda: cell.replan(rivet.Plan.load(cli_outputs / "plan.json"), rivet.Library.load(cli_outputs / "library.json"), at="Z-1", order=["R-T05"]), ValueError, "Z-1"),
        (lambda: rivet.Library.configurations(rivet.Library.load(cli_outputs / "library.json"), "nope"), ValueError, "nope"),
        (lambda: cell.check(np.zeros(8)), ValueError, "shape"),
    ]
    bad_task = tmp_path / "bad.toml"
    bad_task.write_text("[plan]\nlambda = \"ten\"\n")
    cases.append((lambda: rivet.Cell.load(bad_task), rivet.FormatError, "lambda"))
    bad_library = tmp_path / "bad.json"
    bad_library.write_text('{"holes": 3}')
    cases.append((lambda: rivet.Library.load(bad_library), rivet.FormatError, "bad.json"))
    for call, kind, needle in cases:
        with pytest.raises(kind) as caught:
            call()
        assert isinstance(caught.value, rivet.Error), caught.value
        assert needle in str(caught.value), (needle, str(caught.value))


def test_the_readme_example_runs_as_written():
    text = (ROOT / "README.md").read_text()
    start = text.index("```python\n") + len("```python\n")
    code = text[start : text.index("```", start)]
    cwd = os.getcwd()
    os.chdir(ROOT)
    try:
        exec(compile(code, "README.md", "exec"), {})
    finally:
        os.chdir(cwd)


def test_a_plan_timed_from_python_is_the_commands(cell, cli_outputs, tmp_path):
    library = rivet.Library.load(cli_outputs / "library.json")
    task = str(GOLDEN_TASK.relative_to(ROOT))
    out = tmp_path / "timed.json"
    run_cli("plan", "--task", task, "--library", str(cli_outputs / "library.json"), "--omega", "100", "--timed", "--out", str(out))
    plan = cell.plan(library, omega=100.0)
    timed, trajectory = cell.time_plan(plan)
    theirs = read_json(out)
    # Durations are computed, not measured: equal to the last digit.
    assert timed.timing == theirs["timing"]
    assert trajectory.duration == theirs["timing"]["total_s"]
    again = rivet.Trajectory.from_json((tmp_path / "timed_trajectory.json").read_text())
    for t in (0.0, 0.5, trajectory.duration / 2, trajectory.duration):
        for ours, cli in zip(trajectory.sample(t), again.sample(t)):
            assert np.array_equal(ours, cli)
    # At 1 kHz, differentiated as the controller does, within the limits.
    s = trajectory.sampled(1000.0)
    q = s["q"]
    limits = {k: np.array(v) for k, v in trajectory.limits.items()}
    v = np.diff(q, axis=0) * 1e3
    a = np.diff(v, axis=0) * 1e3
    j = np.diff(a, axis=0) * 1e3
    for name, values in (("velocity", v), ("acceleration", a), ("jerk", j)):
        assert np.all(np.abs(values).max(axis=0) <= limits[name] * (1 + 1e-6)), name
    assert np.all(s["qd"][0] == 0) and np.all(s["qd"][-1] == 0)
    with pytest.raises(ValueError):
        trajectory.sampled(0.0)


def test_a_band_library_and_soft_poses_from_python_are_the_commands(cell, tmp_path):
    task = str(GOLDEN_TASK.relative_to(ROOT))
    run_cli("optimize", "--task", task, "--omega-band", "0.05", "--out", str(tmp_path / "band.json"))
    library = cell.optimize(threads=2, omega_band=0.05)
    assert timeless(json.loads(library.to_json())) == timeless(read_json(tmp_path / "band.json"))
    doc = json.loads(library.to_json())
    assert doc["task"]["vibration"]["omega_band"] == 0.05
    entries = [a for h in doc["holes"] for s in h["solutions"].values() for a in s["after"]]
    assert entries and all(a["sensitivity"] >= 1.0 for a in entries)
    with pytest.raises(rivet.InvalidInputError, match="omega_band"):
        cell.optimize(omega_band=1.5)
    with pytest.raises(rivet.InvalidInputError, match="soft_poses"):
        cell.optimize(soft_poses=True)
    soft = json.loads(cell.optimize(configs_per_hole=2, mode="faithful", soft_poses=True).to_json())
    assert soft["task"]["optimize"]["soft_poses"] is True


def test_a_task_with_stations_plans_from_python_as_on_the_command_line(tmp_path):
    ids = ["R-T01", "R-T04", "L-T01", "L-T04"]
    panel = read_json(ROOT / "scenes" / "panel64.json")
    rows = ["id,x,y,z,nx,ny,nz,group,cluster"] + [
        ",".join([h["id"], *map(repr, h["position"]), *map(repr, h["normal"]), h["group"], h["cluster"]]) for h in panel["holes"] if h["id"] in ids
    ]
    (tmp_path / "holes.csv").write_text("\n".join(rows) + "\n")
    (tmp_path / "task.toml").write_text(
        'tip = "bar_tip"\nholes = "holes.csv"\n[optimize]\nconfigs_per_hole = 4\n[vibration]\nomegas = [70.0]\n'
        '[collision]\nignore_pairs = [["panda_link1", "floor"]]\n'
        '[[cell.station]]\nname = "right"\nbase = { position = [0.0, -0.12, 0.0] }\nholes = ["R-T01", "R-T04"]\n'
        '[[cell.station]]\nname = "left"\nbase = { position = [0.0, 0.12, 0.0] }\nholes = ["L-T01", "L-T04"]\n'
    )
    task = str(tmp_path / "task.toml")
    run_cli("optimize", "--task", task, "--out", str(tmp_path / "library.json"))
    run_cli("plan", "--task", task, "--library", str(tmp_path / "library.json"), "--out", str(tmp_path / "plan.json"))
    cell = rivet.Cell.load(task)
    assert cell.stations == ["right", "left"]
    library = cell.optimize(threads=2)
    assert library == rivet.Library.load(tmp_path / "library.json")
    plan = cell.plan(library)
    assert timeless(plan.to_dict()) == timeless(read_json(tmp_path / "plan.json"))
    assert [s["station"] for s in plan.stations] == ["right", "left"]
    right = next(s for s in plan.selected if s["hole"].startswith("R-"))
    assert cell.check(np.array(right["q"]), station="right")["valid"]
    with pytest.raises(ValueError, match="no station named `middle`"):
        cell.check(np.array(right["q"]), station="middle")

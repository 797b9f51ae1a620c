"""The robot and vibration models from Python against Pinocchio, and batches against single calls."""

import numpy as np
import pinocchio as pin
import pytest

import rivet
from conftest import ROOT

PANDA_URDF = ROOT / "robots" / "panda_bucking_bar.urdf"

# A six-axis arm (UR5-like geometry) with tilted joint frames, offset inertias and a tool.
SIX_AXIS_URDF = """<robot name="six">
  <link name="base"/>
  {links}
  <link name="tool"><inertial><origin xyz="0 0 0.05"/><mass value="0.4"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.0005"/></inertial></link>
  <joint name="tool_joint" type="fixed"><parent link="l5"/><child link="tool"/><origin xyz="0 0 0.08" rpy="0 0.3 0"/></joint>
  <link name="tip"/>
  <joint name="tip_joint" type="fixed"><parent link="tool"/><child link="tip"/><origin xyz="0.01 0 0.12"/></joint>
</robot>"""

SIX_AXIS = [
    # (origin xyz, origin rpy, axis, mass)
    ((0, 0, 0.089), (0, 0, 0), (0, 0, 1), 3.7),
    ((0, 0.136, 0), (0, 1.5708, 0), (0, 1, 0), 8.4),
    ((0, -0.12, 0.425), (0, 0, 0), (0, 1, 0), 2.3),
    ((0, 0, 0.392), (0, 1.5708, 0), (0, 1, 0), 1.2),
    ((0, 0.093, 0), (0, 0, 0), (0, 0, 1), 1.2),
    ((0, 0, 0.095), (0.2, 0, 0), (0, 1, 0), 0.19),
]


def six_axis_urdf(tmp_path):
    parts = []
    for i, (xyz, rpy, axis, mass) in enumerate(SIX_AXIS):
        parent = "base" if i == 0 else f"l{i - 1}"
        parts.append(
            f'<link name="l{i}"><inertial><origin xyz="0.01 0.02 0.03" rpy="0.1 0.2 0.3"/><mass value="{mass}"/>'
            f'<inertia ixx="0.02" ixy="0.001" ixz="0.002" iyy="0.03" iyz="0.001" izz="0.025"/></inertial></link>'
            f'<joint name="j{i}" type="revolute"><parent link="{parent}"/><child link="l{i}"/>'
            f'<origin xyz="{xyz[0]} {xyz[1]} {xyz[2]}" rpy="{rpy[0]} {rpy[1]} {rpy[2]}"/>'
            f'<axis xyz="{axis[0]} {axis[1]} {axis[2]}"/><limit lower="-6.2" upper="6.2" effort="100" velocity="3"/></joint>'
        )
    path = tmp_path / "six.urdf"
    path.write_text(SIX_AXIS_URDF.format(links="".join(parts)))
    return path


def arms(tmp_path):
    six = six_axis_urdf(tmp_path)
    return [(rivet.Robot.panda(), str(PANDA_URDF), "bar_tip"), (rivet.Robot.from_urdf(six, "tip"), str(six), "tip")]


def random_configurations(robot, count, seed):
    rng = np.random.default_rng(seed)
    lo, hi = robot.lower_limits, robot.upper_limits
    return lo + (hi - lo) * rng.random((count, robot.dof))


def relative_close(ours, theirs, tol=1e-9):
    scale = max(np.abs(theirs).max(), 1e-300)
    assert np.abs(ours - theirs).max() <= tol * scale, np.abs(ours - theirs).max() / scale


def test_the_model_agrees_with_pinocchio_on_two_arms(tmp_path):
    for robot, urdf, tip in arms(tmp_path):
        model = pin.buildModelFromUrdf(urdf)
        data = model.createData()
        frame = model.getFrameId(tip)
        assert model.nv == robot.dof
        for q in random_configurations(robot, 25, 3):
            pin.computeJointJacobians(model, data, q)
            pin.updateFramePlacements(model, data)
            relative_close(robot.forward_kinematics(q), data.oMf[frame].homogeneous)
            relative_close(robot.jacobian(q), pin.getFrameJacobian(model, data, frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED))
            relative_close(robot.mass_matrix(q), pin.crba(model, data, q, pin.Convention.WORLD) if hasattr(pin, "Convention") else pin.crba(model, data, q))


def test_natural_frequencies_are_those_of_pinocchios_mass_matrix():
    robot = rivet.Robot.panda()
    model = pin.buildModelFromUrdf(str(PANDA_URDF))
    data = model.createData()
    for q in random_configurations(robot, 10, 5):
        m = pin.crba(model, data, q)
        m = np.triu(m) + np.triu(m, 1).T
        # K = 1e5 I: ω² are the eigenvalues of M⁻¹K.
        reference = np.sqrt(np.sort(np.linalg.eigvals(np.linalg.solve(m, 1e5 * np.eye(7))).real))
        relative_close(robot.natural_frequencies(q), reference, 1e-8)


def test_batches_equal_single_calls_bit_for_bit(tmp_path):
    for robot, _, _ in arms(tmp_path):
        # 150 rows: more than one of the kernel's 64-row tasks, and a short last one.
        qs = random_configurations(robot, 150, 11)
        vib = rivet.VibrationModel(robot)
        for method in (robot.forward_kinematics, robot.jacobian, robot.mass_matrix, robot.natural_frequencies, vib.natural_frequencies):
            batch = method(qs)
            assert batch.shape[0] == len(qs)
            for i, q in enumerate(qs):
                assert np.array_equal(batch[i], method(q)), method
        for metric in ("impact", "peak"):
            d = vib.displacement(qs, 70.0, metric=metric)
            d2, g = vib.displacement(qs, 70.0, metric=metric, gradient=True)
            assert d.shape == (len(qs),) and g.shape == (len(qs), robot.dof)
            for i, q in enumerate(qs):
                assert d[i] == vib.displacement(q, 70.0, metric=metric)
                di, gi = vib.displacement(q, 70.0, metric=metric, gradient=True)
                assert d2[i] == di and np.array_equal(g[i], gi)


def test_the_gradient_is_the_derivative_of_the_displacement():
    robot = rivet.Robot.panda()
    vib = rivet.VibrationModel(robot)
    q = np.array([0.1, -0.6, 0.2, -2.1, 0.15, 1.7, 0.6])
    d, g = vib.displacement(q, 100.0, gradient=True)
    h = 1e-6
    for j in range(7):
        e = np.zeros(7)
        e[j] = h
        fd = (vib.displacement(q + e, 100.0) - vib.displacement(q - e, 100.0)) / (2 * h)
        assert abs(fd - g[j]) <= 1e-5 * np.abs(g).max(), (j, fd, g[j])
    assert d > 0


def test_the_model_matches_the_rivet_inspect_command_to_the_last_digit():
    import json
    from conftest import run_cli

    robot = rivet.Robot.panda()
    vib = rivet.VibrationModel(robot)
    q = [0.1, -0.6, 0.2, -2.1, 0.15, 1.7, 0.6]
    out = json.loads(run_cli("inspect", "--q", ",".join(map(repr, q)), "--omega", "70,100", "--json").stdout)["configurations"][0]
    assert np.array_equal(robot.jacobian(q), np.array(out["jacobian"]))
    assert np.array_equal(robot.mass_matrix(q), np.array(out["mass_matrix"]))
    for entry in out["displacement"]:
        assert vib.displacement(q, entry["omega"], metric="impact") == entry["impact"]
        assert vib.displacement(q, entry["omega"], metric="peak") == entry["peak"]


def test_a_panda_from_files_with_its_srdf_has_the_embedded_ready_state():
    srdf = ROOT / "robots" / "panda_bucking_bar.srdf"
    from_files = rivet.Robot.from_urdf(PANDA_URDF, "bar_tip", srdf=srdf)
    ready = rivet.Robot.panda().named_state("ready")
    assert np.array_equal(from_files.named_state("ready"), ready)
    assert ready.tolist() == [0.0, -np.pi / 4, 0.0, -3 * (np.pi / 4), 0.0, np.pi / 2, np.pi / 4]
    with pytest.raises(ValueError, match="no SRDF"):
        rivet.Robot.from_urdf(PANDA_URDF, "bar_tip").named_state("ready")

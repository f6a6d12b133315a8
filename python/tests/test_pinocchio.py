"""The robot descriptions in models/ through eda against Pinocchio's own URDF parser and
algorithms (PyPI `pin`), at random states: the tip's pose and world-aligned Jacobian, M(q),
RNEA and ABA. Skipped with a notice when Pinocchio is not installed (CI installs it)."""

import pathlib

import numpy as np
import pytest

import eda

REPO = pathlib.Path(__file__).resolve().parents[2]

# (file, eda's tip option, the frame compared, joints Pinocchio locks at 0 as eda does off
# the chain to the tip)
MODELS = [
    ("iiwa14.urdf", None, "flange", []),
    ("fr3.urdf", None, "link8", []),
    ("panda.urdf", None, "panda_link8", []),
    ("panda_hand.urdf", "panda_hand_tcp", "panda_hand_tcp", ["panda_finger_joint1", "panda_finger_joint2"]),
    ("ur5.urdf", None, "tool0", []),
]

# Two implementations of the same figures agree to rounding: every quantity is held relative to
# its own size (at least 1: M and the Jacobian are O(1), ABA's accelerations on a light wrist
# without armature reach 1e3 rad/s²). Measured: at most 1.7e-15 (the Panda's M); the issue's
# bar is 1e-12.
TOL = 1e-14


def close(ours, theirs, what):
    scale = max(1.0, float(np.max(np.abs(theirs))))
    err = float(np.max(np.abs(np.asarray(ours) - np.asarray(theirs))))
    assert err <= TOL * scale, f"{what}: {err:.3e} (scale {scale:.3g})"


@pytest.mark.parametrize("file,tip,tip_frame,locked", MODELS, ids=[m[0] for m in MODELS])
def test_matches_pinocchio_at_random_states(file, tip, tip_frame, locked):
    pin = pytest.importorskip("pinocchio", reason="NOTICE: Pinocchio's Python bindings (pip install pin) are not installed: the model comparisons are skipped")
    path = str(REPO / "models" / file)
    full = pin.buildModelFromUrdf(path)
    if locked:
        ids = [full.getJointId(name) for name in locked]
        model = pin.buildReducedModel(full, ids, pin.neutral(full))
    else:
        model = full
    data = model.createData()
    # eda without armature: Pinocchio reads no Drake transmissions
    m = eda.Model.from_urdf(path, tip=tip, armature=False)
    n = model.nv
    assert m.dof == n == (6 if file == "ur5.urdf" else 7)
    frame = model.getFrameId(tip_frame)
    assert model.frames[frame].name == tip_frame
    rng = np.random.default_rng(7)
    lo = np.maximum(model.lowerPositionLimit, -3.0)
    hi = np.minimum(model.upperPositionLimit, 3.0)
    for _ in range(25):
        q = lo + (hi - lo) * (0.05 + 0.9 * rng.random(n))
        qd = rng.uniform(-1.5, 1.5, n)
        qdd = rng.uniform(-3, 3, n)
        tau = rng.uniform(-5, 5, n)
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        pose = data.oMf[frame]
        ours = m.frame_pose(q, tip_frame)
        close(ours[:3, :3], pose.rotation, f"{file} tip rotation")
        close(ours[:3, 3], pose.translation, f"{file} tip position")
        J = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)
        close(m.frame_jacobian(q, tip_frame), J, f"{file} Jacobian")
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        close(m.crba(q), M, f"{file} M")
        close(m.rnea(q, qd, qdd), pin.rnea(model, data, q, qd, qdd), f"{file} RNEA")
        close(m.aba(q, qd, tau), pin.aba(model, data, q, qd, tau), f"{file} ABA")

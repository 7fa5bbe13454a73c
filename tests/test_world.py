"""The shared plain types: poses compose and invert, atoms print as PDDL."""

import numpy as np
import pytest
from pydantic import ValidationError

from iropro_drake.world import Atom, Landmark, Pose, WorldState


def test_pose_composition_and_inverse_round_trip():
    X_AB = Pose.from_xyz_rpy((0.1, -0.2, 0.3), (0.2, -0.4, 1.1))
    X_BC = Pose.from_xyz_rpy((0.0, 0.5, -0.1), (0.0, 0.3, -2.0))
    X_AC = X_AB @ X_BC
    np.testing.assert_allclose(X_AC.matrix(), X_AB.matrix() @ X_BC.matrix(), atol=1e-12)
    np.testing.assert_allclose((X_AC @ X_AC.inverse()).matrix(), np.eye(4), atol=1e-12)


def test_pose_yaw_and_rpy():
    pose = Pose.from_xyz_rpy((0, 0, 0), (0.0, 0.0, 0.7))
    assert pose.yaw() == pytest.approx(0.7)
    np.testing.assert_allclose(pose.rpy(), (0.0, 0.0, 0.7), atol=1e-12)


def test_pose_quaternion_is_normalised_and_zero_rejected():
    assert Pose(quat_wxyz=(2.0, 0.0, 0.0, 0.0)).quat_wxyz == (1.0, 0.0, 0.0, 0.0)
    with pytest.raises(ValidationError, match="quat_wxyz"):
        Pose(quat_wxyz=(0.0, 0.0, 0.0, 0.0))


def test_world_state_prints_sorted_pddl_and_round_trips_json():
    cube = Landmark(name="cube1", type="cube", pose=Pose(xyz=(0.6, 0.2, 0.955)),
                    dims=(0.066, 0.066, 0.05), type_confidence=0.9)
    state = WorldState(
        landmarks=(cube,),
        atoms=(Atom(predicate="on", args=("cube1", "posa")),
               Atom(predicate="clear", args=("cube1",))),
    )
    assert state.to_pddl() == "(clear cube1)\n(on cube1 posa)"
    assert WorldState.model_validate_json(state.model_dump_json()) == state
    assert state.landmark("cube1") == cube
    with pytest.raises(KeyError):
        state.landmark("roof9")


def test_top_of_a_block_is_its_top_face_and_of_a_position_the_table():
    cube = Landmark(name="cube1", type="cube", pose=Pose(xyz=(0.6, 0.0, 0.805)),
                    dims=(0.066, 0.066, 0.05))
    position = Landmark(name="posa", type="position", pose=Pose(xyz=(0.6, 0.0, 0.78)),
                        dims=(0.05, 0.05, 0.001))
    assert cube.top_z == pytest.approx(0.83)
    assert position.top_z == 0.78  # the marker's thickness is not a step to stand on
    assert "top_z" not in cube.model_dump()

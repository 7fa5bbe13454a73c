"""Block types read from their model files, checked against Drake's own reading of them."""


import numpy as np
import pytest
from pydrake.geometry import Convex
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant

from iropro_drake.knowledge import blocks
from iropro_drake.knowledge.rules import DEFAULT_TYPES_FILE, load_types


def test_every_model_file_is_a_block_type():
    assert set(blocks.block_types()) >= {"cube", "base", "roof"}
    assert set(blocks.OBJECT_DIMS) == set(blocks.block_types())
    with pytest.raises(KeyError):
        blocks.block_model("pyramid")


@pytest.mark.parametrize("block_type", blocks.block_types())
def test_block_reads_as_drake_reads_its_model(block_type):
    """Dims, mass and flat top agree with Drake's convex hull of the collision mesh and
    the mass of the parsed body."""
    model = blocks.block_model(block_type)
    hull = Convex(str(blocks.BLOCKS_DIR / f"{block_type}.obj")).GetConvexHull()
    low, high = hull.CalcBoundingBox()
    np.testing.assert_allclose(model.dims, high - low, atol=1e-12)
    plant = MultibodyPlant(0.0)
    Parser(plant).AddModels(str(blocks.BLOCKS_DIR / f"{block_type}.sdf"))
    assert plant.GetBodyByName(block_type).default_mass() == pytest.approx(model.mass)
    up = [f for f in range(hull.num_faces()) if hull.face_normal(f)[2] > 1 - 1e-9]
    if not up:
        assert model.top is None
        return
    assert model.top is not None
    area = sum(hull.area(f) for f in up)
    corners = np.array(model.top.outline)
    shoelace = 0.5 * np.sum(corners[:, 0] * np.roll(corners[:, 1], -1)
                            - corners[:, 1] * np.roll(corners[:, 0], -1))
    assert shoelace == pytest.approx(area)  # counter-clockwise, the same face
    assert model.top.height == pytest.approx(hull.element_centroid(up[0])[2])


def test_the_roof_has_no_flat_top_and_the_cube_a_full_one():
    assert blocks.block_model("roof").top is None  # its ridge is two 45-degree slopes
    top = blocks.block_model("cube").top
    assert top.height == pytest.approx(0.025)
    assert top.contains(0.0329, -0.0329) and not top.contains(0.0331, 0.0)


def test_perception_types_every_block_model_by_its_size():
    """Perception's reference sizes come from the model files: a box of each model's size
    is typed as that model, and types.yaml holds no sizes of its own."""
    knowledge = load_types()
    assert "sizes:" not in DEFAULT_TYPES_FILE.read_text()
    for block_type in blocks.block_types():
        assert knowledge.classify(blocks.block_dims(block_type)).type == block_type


def _at(x, y=0.0, z=0.0, yaw=0.0):
    X = np.eye(4)
    X[:2, :2] = [[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]]
    X[:3, 3] = x, y, z
    return X


@pytest.mark.parametrize(
    ("X_WB", "depth"),
    [
        (_at(0.10), 0.0),  # side by side, touching
        (_at(0.0, z=0.10), 0.0),  # stacked
        (_at(0.12), -0.02),  # 2 cm apart
        (_at(0.095), 0.005),  # 5 mm into each other
        # turned 45 degrees, corner first: it reaches 0.05 * sqrt(2) towards the other
        (_at(0.05 + 0.05 * np.sqrt(2) - 0.003, yaw=np.pi / 4), 0.003),
    ],
)
def test_box_overlap_depth(X_WB, depth):
    cube = (0.1, 0.1, 0.1)
    assert blocks.box_overlap(_at(0.0), cube, X_WB, cube) == pytest.approx(depth, abs=1e-9)

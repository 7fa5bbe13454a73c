"""Names shared by perception, planning, teaching and the workcell (no Drake, no numpy).

PDDL type names as written in files; users see them upper-cased (``obj`` as OBJECT).
``ELEMENT_TYPE`` is the root of perception's type hierarchy; PDDL's own built-in root,
``object``, is ``planning.model.PDDL_ROOT_TYPE`` and is never declared.
"""

from __future__ import annotations

POSITION_TYPE = "position"
OBJECT_TYPE = "obj"
ELEMENT_TYPE = "element"

ARMS = ("left", "right")
GRIPPER_OF_ARM = {"left": "claw", "right": "suction"}


def position_landmark(scene_name: str) -> str:
    """The landmark name of a marked position: scene name ``B`` -> ``posb``."""
    return "pos" + scene_name.lower()

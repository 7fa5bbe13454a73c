"""Names shared by perception, planning, teaching and the workcell (no Drake, no numpy).

PDDL type names as written in files; users see them upper-cased (``obj`` as OBJECT).
``ELEMENT_TYPE`` is the root of perception's type hierarchy; PDDL's own built-in root,
``object``, is ``planning.model.PDDL_ROOT_TYPE`` and is never declared.
"""

from __future__ import annotations

import re
from typing import Literal

POSITION_TYPE = "position"
OBJECT_TYPE = "obj"
ELEMENT_TYPE = "element"

# The one rule for a name the user gives or the system makes (action, type, predicate,
# object, landmark, role, domain): a lowercase letter, then lowercase letters, digits,
# '-' and '_' -- a PDDL name that is also safe in a file name and a URL. Names stored and
# sent have at most NAME_MAX_LENGTH characters; a PDDL variable is "?" and a name.
NAME_PATTERN = r"^[a-z][a-z0-9_\-]*$"
VARIABLE_PATTERN = r"^\?" + NAME_PATTERN[1:]
NAME_MAX_LENGTH = 64

# The arms and the gripper each carries are the robots' (``iropro_drake.robots``).
# What a program tells each gripper: its verb to take hold of a block, then to let go.
GRIP_AND_RELEASE = {"claw": ("close", "open"), "suction": ("on", "off")}
GRIPPER_VERBS = tuple(verb for pair in GRIP_AND_RELEASE.values() for verb in pair)
GRIPPING_VERBS = tuple(grip for grip, _ in GRIP_AND_RELEASE.values())
GripperVerb = Literal[GRIPPER_VERBS]  # the same verbs as a field type


def position_landmark(scene_name: str) -> str:
    """The landmark name of a marked position: scene name ``B`` -> ``posb``."""
    return "pos" + scene_name.lower()


def is_name(text: str) -> bool:
    """True if ``text`` follows ``NAME_PATTERN`` (all of it: no trailing newline)."""
    return re.fullmatch(NAME_PATTERN, text) is not None

"""Writes panda_arm.urdf and meshes/*.obj from example-robot-data's ``panda_description``
(Apache-2.0, LICENSE here; ``pip install example-robot-data==6.0.0``).

Run from anywhere: ``python models/panda/make_panda_models.py``. The outputs are committed
(about 300 kB), so a fresh clone needs neither the 131 MB wheel nor a mesh converter: Drake
1.58 reads no DAE, and the visuals here are the package's collision STL meshes written as
OBJ (coarser than its DAE visuals, the same shapes). Kinematics, limits and inertias are
the package's, unchanged. Arm links carry no collision geometry (only the hand's finger
pads touch the world, as on Baxter), which keeps contact cheap. The Franka hand is
``franka_hand.sdf`` (written by hand from the same URDF's hand and finger numbers).
"""

import struct
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
PACKAGE = "share/example-robot-data/robots/panda_description"
DRAKE_XMLNS = "http://drake.mit.edu"
ARM_LINKS = tuple(f"panda_link{i}" for i in range(9))
ARM_JOINTS = tuple(f"panda_joint{i}" for i in range(1, 9))
MESH_URL = "package://iropro_drake/models/panda/meshes/{}.obj"
COLOURS = {"panda_link0": "0.9 0.9 0.9 1", "panda_link7": "0.15 0.15 0.15 1"}


def _source() -> Path:
    import cmeel

    return Path(cmeel.__file__).resolve().parent.parent / "cmeel.prefix" / PACKAGE


def stl_to_obj(stl: Path, obj: Path) -> None:
    """A binary STL as an OBJ with shared vertices (rounded to 0.01 mm) and one normal per
    face (flat shading; the renderer needs normals)."""
    data = stl.read_bytes()
    (count,) = struct.unpack_from("<I", data, 80)
    triangles = np.frombuffer(data, dtype=np.dtype([("n", "<3f4"), ("v", "<9f4"),
                                                    ("a", "<u2")]), count=count, offset=84)
    corners = np.round(triangles["v"].reshape(-1, 3).astype(float), 5)
    vertices, index = np.unique(corners, axis=0, return_inverse=True)
    faces = [face for face in index.reshape(-1, 3) + 1 if len(set(face)) == 3]
    lines = [f"# from example-robot-data panda_description {stl.name} (Apache-2.0)"]
    lines += [f"v {x:.5f} {y:.5f} {z:.5f}" for x, y, z in vertices]
    for a, b, c in faces:
        n = np.cross(vertices[b - 1] - vertices[a - 1], vertices[c - 1] - vertices[a - 1])
        n = n / (np.linalg.norm(n) or 1.0)
        lines.append(f"vn {n[0]:.4f} {n[1]:.4f} {n[2]:.4f}")
    lines += [f"f {a}//{i} {b}//{i} {c}//{i}" for i, (a, b, c) in enumerate(faces, 1)]
    obj.write_text("\n".join(lines) + "\n")


def arm_urdf(source: ET.Element) -> ET.Element:
    robot = ET.Element("robot", {"name": "panda", "xmlns:drake": DRAKE_XMLNS})
    for link in source.findall("link"):
        if link.get("name") not in ARM_LINKS:
            continue
        for collision in link.findall("collision"):
            link.remove(collision)
        for visual in link.findall("visual"):
            mesh = visual.find("geometry/mesh")
            name = Path(mesh.get("filename")).stem
            mesh.set("filename", MESH_URL.format(name))
            ET.SubElement(visual, "material", {"name": link.get("name")}).append(
                ET.Element("color", {"rgba": COLOURS.get(link.get("name"), "0.95 0.95 0.95 1")}))
        robot.append(link)
    for joint in source.findall("joint"):
        name = joint.get("name")
        if name not in ARM_JOINTS:
            continue
        for extra in joint.findall("safety_controller"):
            joint.remove(extra)
        for dynamics in joint.findall("dynamics"):
            joint.remove(dynamics)
        if joint.get("type") == "revolute":
            ET.SubElement(joint, "dynamics", {"damping": "0.1"})
        robot.append(joint)
        if joint.get("type") == "revolute":
            transmission = ET.SubElement(robot, "transmission",
                                         {"type": "SimpleTransmission", "name": f"{name}_tr"})
            ET.SubElement(transmission, "joint", {"name": name})
            ET.SubElement(transmission, "actuator", {"name": f"{name}_motor"})
    return robot


def main() -> None:
    source = _source()
    (HERE / "meshes").mkdir(exist_ok=True)
    for stl in sorted((source / "meshes" / "collision").glob("*.stl")):
        if stl.stem.startswith("link") or stl.stem in ("hand", "finger"):
            stl_to_obj(stl, HERE / "meshes" / f"{stl.stem}.obj")
    robot = arm_urdf(ET.parse(source / "urdf" / "panda.urdf").getroot())
    ET.indent(robot)
    header = ("<?xml version=\"1.0\"?>\n<!-- Franka Panda arm (links 0-8) from example-robot-data "
              "6.0.0 panda_description\n     (Apache-2.0, see LICENSE); written by "
              "make_panda_models.py: do not edit by hand. -->\n")
    (HERE / "panda_arm.urdf").write_text(header + ET.tostring(robot, encoding="unicode") + "\n")
    (HERE / "LICENSE").write_text((source / "LICENSE").read_text())


if __name__ == "__main__":
    main()

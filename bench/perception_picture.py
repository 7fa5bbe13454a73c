"""Draws the worst frames that ``bench/perception.py --worst FILE`` kept: the head
camera's depth image (shaded, near = light) with each detected box's edges projected on
it, coloured by type and labelled, and each true block's centre marked (white cross).

Usage: .venv/bin/python bench/perception_picture.py WORST.npz KEY OUT.png
       (KEY e.g. ``crowded_ours``; without KEY and OUT, lists the keys and their badness)
"""

from __future__ import annotations

import sys

import numpy as np
from PIL import Image, ImageDraw

from iropro_drake.camera.scene import intrinsics_of
from iropro_drake.paths import DIAGRAMS_DIR
from iropro_drake.station.scenario import load_scenario, table_top_z

COLOURS = {"cube": (230, 60, 60), "base": (60, 120, 230), "roof": (60, 190, 80),
           "obj": (250, 200, 0)}


def project(points: np.ndarray, X_WC: np.ndarray, K) -> np.ndarray:
    p_C = (points - X_WC[:3, 3]) @ X_WC[:3, :3]
    return np.stack([K.fx * p_C[:, 0] / p_C[:, 2] + K.cx, K.fy * p_C[:, 1] / p_C[:, 2] + K.cy], 1)


def box_edges(X_WB: np.ndarray, dims) -> list[tuple[np.ndarray, np.ndarray]]:
    half = np.asarray(dims) / 2.0
    corners = {(sx, sy, sz): X_WB[:3, :3] @ (half * (sx, sy, sz)) + X_WB[:3, 3]
               for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)}
    return [(corners[a], corners[b]) for a in corners for b in corners
            if a < b and sum(x != y for x, y in zip(a, b, strict=True)) == 1]


def draw(record: dict, K, table_z: float) -> Image.Image:
    depth = np.nan_to_num(record["depth"], posinf=0.0)
    valid = depth > 0
    lo, hi = np.quantile(depth[valid], [0.01, 0.99])
    shade = np.where(valid, 255 - 200 * np.clip((depth - lo) / (hi - lo), 0, 1), 0)
    image = Image.fromarray(shade.astype(np.uint8)).convert("RGB")
    pen = ImageDraw.Draw(image)
    X_WC = record["X_WC"]
    for X_WB, dims, kind in zip(record["seen_poses"], record["seen_dims"],
                                record["seen_types"], strict=True):
        colour = COLOURS.get(str(kind), (250, 0, 250))
        for a, b in box_edges(X_WB, dims):
            (u0, v0), (u1, v1) = project(np.array([a, b]), X_WC, K)
            pen.line([(u0, v0), (u1, v1)], fill=colour, width=2)
        (u, v), = project(X_WB[None, :3, 3] + [0, 0, dims[2] / 2], X_WC, K)
        pen.text((u + 3, v - 12), "OBJECT" if kind == "obj" else str(kind).upper(), fill=colour)
    for x, y, _ in record["true"]:
        (u, v), = project(np.array([[x, y, table_z]]), X_WC, K)
        pen.line([(u - 4, v), (u + 4, v)], fill=(255, 255, 255))
        pen.line([(u, v - 4), (u, v + 4)], fill=(255, 255, 255))
    return image


def main() -> None:
    data = np.load(sys.argv[1])
    keys = sorted({k.rsplit("_", 1)[0] for k in data.files if k.endswith("_depth")})
    if len(sys.argv) < 4:
        for key in keys:
            print(key, data[f"{key}_badness"].tolist())
        return
    key = sys.argv[2]
    record = {name: data[f"{key}_{name}"] for name in
              ("depth", "X_WC", "true", "seen_poses", "seen_dims", "seen_types")}
    scenario = load_scenario(DIAGRAMS_DIR / "task1.yaml")
    draw(record, intrinsics_of(scenario), table_top_z(scenario)).save(sys.argv[3])


if __name__ == "__main__":
    main()

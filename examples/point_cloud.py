"""A coloured point cloud written as PLY and read back with ``renderer.load``
(as pyrender and Open3D users load clouds), drawn as round points of 3 pixels,
unlit, in their own colours, with no light and no camera: ``render(scene)``
frames it.

    python examples/point_cloud.py --out docs/images/examples --size 320x240
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np
import trimesh

import renderer
from renderer import Material, OffscreenRenderer, Scene


def trefoil(n: int) -> np.ndarray:
    """n points on a thickened trefoil knot, with noise: a cloud of (n, 3)."""
    rng = np.random.default_rng(1)
    s = rng.uniform(0, 2 * np.pi, n)
    centre = np.column_stack([np.sin(s) + 2 * np.sin(2 * s), np.cos(s) - 2 * np.cos(2 * s), -np.sin(3 * s)])
    return centre + rng.normal(scale=0.18, size=(n, 3))


def main(out=".", size=(640, 480), points=20000):
    xyz = trefoil(points)
    height = (xyz[:, 2] - xyz[:, 2].min()) / np.ptp(xyz[:, 2])
    rgb = np.column_stack([height, 0.3 + 0.4 * (1 - height), 1 - height])
    colours = np.round(np.column_stack([rgb, np.ones(points)]) * 255).astype(np.uint8)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "cloud.ply"
        trimesh.PointCloud(xyz, colors=colours).export(path)  # any PLY of points (Open3D's, a scanner's)
        cloud = renderer.load(path)                           # a points node, colours kept
    scene = Scene(background=(1, 1, 1))
    scene.add(cloud, material=Material(unlit=True, point_size=3, point_shape="round"), id=1)
    with OffscreenRenderer(*size) as r:
        result = r.render(scene, outputs=("color", "instance"))
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    renderer.save_png(out / "point_cloud.png", result.color)
    return {"scene": scene, "result": result, "xyz": xyz, "colors": colours}


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=".", help="folder for the picture")
    parser.add_argument("--size", default="640x480", help="WxH")
    args = parser.parse_args()
    main(args.out, tuple(int(v) for v in args.size.split("x")))

"""Synthetic data from an OpenCV calibration: ``K``, ``R``, ``t`` as OpenCV gives
them, and colour, depth, normals and instance ids of one render, saved with the
camera's JSON beside them. A world point X is seen at pixel ``K (R X + t)``,
exactly the pixel the render shows it in.

    python examples/opencv_camera.py --out docs/images/examples --size 320x240
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import renderer
from renderer import Camera, Material, OffscreenRenderer, PointLight, Scene, shapes, transforms


def main(out=".", size=(640, 480)):
    w, h = size
    f = 0.9 * w
    K = np.array([[f, 0.0, (w - 1) / 2], [0.0, f, (h - 1) / 2], [0.0, 0.0, 1.0]])  # your calibration
    rvec = np.array([0.35, 0.0, 0.0])                       # Rodrigues, as cv2.solvePnP returns
    t = np.array([0.0, -0.1, 3.0])
    scene = Scene(background=(0.05, 0.05, 0.08))
    scene.add(shapes.plane(4, 4), matrix=transforms.rotate((1, 0, 0), 90) @ transforms.translate(0, 0, -0.5),
              material=Material(diffuse=(0.5, 0.5, 0.5)), id=1, name="floor")
    scene.add(shapes.sphere(0.5, 48, 24), matrix=transforms.translate(-0.6, 0, 0),
              material=Material(diffuse=(0.8, 0.3, 0.2), specular=(0.5, 0.5, 0.5), shininess=40), id=2, name="ball")
    scene.add(shapes.cube(0.8), matrix=transforms.translate(0.7, -0.1, 0.2) @ transforms.rotate((0, 1, 0), 30),
              material=Material(diffuse=(0.2, 0.5, 0.8)), id=3, name="box")
    scene.add(PointLight(position=(0, -3, -2), color=(1, 1, 1)))   # near the camera, in OpenCV's y-down world
    camera = Camera.from_opencv(K, rvec, t, w, h)
    with OffscreenRenderer(w, h) as r:
        result = r.render(scene, camera, outputs=("color", "depth", "normals", "instance"), normal_space="opencv")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    result.save(out / "opencv_frame.png")                  # + .depth.npy, .normals.npy, .instance.npy, .camera.json
    renderer.save_png(out / "opencv_camera.png", renderer.show(result).image)  # the four outputs side by side
    return {"scene": scene, "result": result, "K": K, "rvec": rvec, "t": t}


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=".", help="folder for the outputs and the picture")
    parser.add_argument("--size", default="640x480", help="WxH")
    args = parser.parse_args()
    main(args.out, tuple(int(v) for v in args.size.split("x")))

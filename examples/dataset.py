"""A small synthetic dataset: random views on the upper hemisphere around some
labelled objects (``renderer.RandomViews``), each rendered once with colour,
depth and instance ids and saved with its camera JSON (``K``, the poses, the
instance table), so that any label can be traced back to its object and any
pixel back to its ray. ``renderer dataset SCENE --views N --out DIR`` does this
for a scene file (and writes a NeRF ``transforms.json``).

    python examples/dataset.py --out docs/images/examples --size 160x120
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import renderer
from renderer import DirectionalLight, Material, OffscreenRenderer, RandomViews, Scene, shapes, transforms


def main(out=".", size=(320, 240), views=4):
    scene = Scene(background=(0.1, 0.1, 0.1))
    scene.add(shapes.plane(4, 4), matrix=transforms.rotate((1, 0, 0), -90), material=Material(diffuse=(0.45,) * 3),
              id=0, name="floor")
    objects = [(shapes.sphere(0.4, 32, 16), (-0.8, 0.4, 0.0), (0.8, 0.3, 0.2)),
               (shapes.cube(0.7), (0.8, 0.35, 0.3), (0.2, 0.5, 0.8)),
               (shapes.torus(0.35, 0.12), (0.0, 0.12, -0.9), (0.3, 0.7, 0.3))]
    for k, (mesh, where, colour) in enumerate(objects, start=1):
        scene.add(mesh, matrix=transforms.translate(*where), material=Material(diffuse=colour), id=k, name=f"object{k}")
    scene.add(DirectionalLight((0.3, 1.0, 0.5)))
    cameras = RandomViews(views, seed=3, hemisphere=True).cameras(scene, size[0] / size[1])
    out = Path(out)
    folder = out / "dataset"
    folder.mkdir(parents=True, exist_ok=True)
    results, pictures = [], []
    with OffscreenRenderer(*size) as r:
        for i, camera in enumerate(cameras):
            result = r.render(scene, camera, outputs=("color", "depth", "instance"))
            result.save(folder / f"{i:04d}.png")       # 0000.png, 0000.depth.npy, 0000.instance.npy, 0000.camera.json
            results.append(result)
            pictures.append(np.vstack([result.images()["color"][:, :, :3], result.images()["instance"]]))
    renderer.save_png(out / "dataset.png", np.hstack(pictures))
    return {"scene": scene, "cameras": cameras, "results": results, "folder": folder}


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=".", help="folder for the dataset and the picture")
    parser.add_argument("--size", default="320x240", help="WxH")
    parser.add_argument("--views", type=int, default=4)
    args = parser.parse_args()
    main(args.out, tuple(int(v) for v in args.size.split("x")), args.views)

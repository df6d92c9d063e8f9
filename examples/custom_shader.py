"""Your own fragment shader: the toon shader shipped with the package
(``renderer.example_shader("toon.frag")``, found from any folder), beside our
Blinn-Phong and with a uniform changed from Python. A user's shader
``#include``s our blocks (``surface_in.glsl``, ``lighting.glsl``) and gets the
same uniforms as ours.

    python examples/custom_shader.py --out docs/images/examples --size 240x180
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import renderer
from renderer import Camera, Material, OffscreenRenderer, PointLight, Program, Scene, shapes


def main(out=".", size=(320, 240)):
    toon = Program.from_files(fragment=renderer.example_shader("toon.frag"), uniforms={"bands": 4.0,
                                                                                        "rim_color": (0, 0, 0)})
    plain = Material(diffuse=(0.75, 0.22, 0.12), specular=(1, 1, 1), shininess=50)
    shaded = Material(diffuse=(0.75, 0.22, 0.12), specular=(1, 1, 1), shininess=50, shader=toon)
    camera = Camera.perspective(fovy=35).look_at((0, 1.2, 4.2), (0, 0.1, 0), (0, 1, 0))
    images = []
    with OffscreenRenderer(*size) as r:
        for material, bands in ((plain, None), (shaded, 4.0), (shaded, 2.0)):
            if bands is not None:
                toon["bands"] = bands                      # takes effect on the next frame, no recompile
            scene = Scene(background=(0.95, 0.95, 0.95))
            scene.add(shapes.teapot(1.0), material=material, id=1)
            scene.add(PointLight((2, 3, 4)))
            images.append(r.render(scene, camera, outputs=("color", "instance")))
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    renderer.save_png(out / "custom_shader.png", np.hstack([im.color[:, :, :3] for im in images]))
    return {"results": images, "camera": camera}


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=".", help="folder for the picture")
    parser.add_argument("--size", default="320x240", help="WxH")
    args = parser.parse_args()
    main(args.out, tuple(int(v) for v in args.size.split("x")))

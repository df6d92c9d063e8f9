"""pyrender's "Minimal Example for Offscreen Rendering" (its documentation's
quickstart), ported line by line. pyrender loads examples/models/fuze.obj, which
is not shipped here: an icosphere of the same size stands in for it (so that the
test can check the depth against the exact sphere).

    python examples/pyrender_quickstart.py --out docs/images/examples --size 400x400
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import trimesh

import renderer
from renderer import Camera, Material, Mesh, OffscreenRenderer, Scene, SpotLight


def main(out=".", size=(400, 400)):
    # fuze_trimesh = trimesh.load('examples/models/fuze.obj')
    fuze_trimesh = trimesh.creation.icosphere(subdivisions=4, radius=0.05)
    mesh = Mesh.from_trimesh(fuze_trimesh)                 # pyrender.Mesh.from_trimesh(fuze_trimesh)
    scene = Scene()                                        # pyrender.Scene()
    # a dark material: the light below gives about 4.5 at this distance (the fuze bottle is dark too)
    scene.add(mesh, material=Material(ambient=(0.02, 0.02, 0.02), diffuse=(0.2, 0.14, 0.08)), id=1)
    camera = Camera.perspective(yfov=np.pi / 3.0, aspect=1.0)  # pyrender.PerspectiveCamera(yfov=..., aspectRatio=1.0)
    s = np.sqrt(2) / 2
    camera_pose = np.array([
        [0.0, -s, s, 0.3],
        [1.0, 0.0, 0.0, 0.0],
        [0.0, s, s, 0.35],
        [0.0, 0.0, 0.0, 1.0],
    ])
    scene.add(camera, pose=camera_pose)                    # a camera node's matrix is its pose (camera-to-world)
    # pyrender.SpotLight(color=np.ones(3), intensity=3.0, innerConeAngle=np.pi/16.0, outerConeAngle=np.pi/6.0):
    # a hard-edged OpenGL spot of the outer cone, pyrender's intensity / pi, inverse-square falloff.
    light = SpotLight(direction=(0, 0, -1), cutoff=np.degrees(np.pi / 6.0), color=np.ones(3),
                      intensity=3.0 / np.pi, attenuation=(0, 0, 1))
    scene.add(light, pose=camera_pose)
    with OffscreenRenderer(*size) as r:                    # pyrender.OffscreenRenderer(400, 400)
        result = r.render(scene, outputs=("color", "depth", "instance"))  # color, depth = r.render(scene)
    color, depth = result.color, result.depth
    depth_as_pyrender = np.where(np.isfinite(depth), depth, 0.0)  # pyrender: 0 where nothing was drawn
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    renderer.save_png(out / "pyrender_quickstart.png", renderer.show(color, depth).image)
    return {"scene": scene, "result": result, "pose": camera_pose, "radius": 0.05, "depth": depth_as_pyrender}


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=".", help="folder for the picture")
    parser.add_argument("--size", default="400x400", help="WxH")
    args = parser.parse_args()
    main(args.out, tuple(int(v) for v in args.size.split("x")))

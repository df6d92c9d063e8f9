"""Shadow maps: a sphere and a torus over a floor under a directional light
straight above and a spot light, rendered without and with shadows
(``render(..., shadows=True)``, or ``Scene(shadows=True)``; pyrender's
``RenderFlags.SHADOWS_ALL``). A directional light casts the sphere's shadow as a
disc of the sphere's radius straight below it.

    python examples/shadows.py --out docs/images/examples --size 240x180
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import renderer
from renderer import Camera, DirectionalLight, Material, OffscreenRenderer, Scene, SpotLight, shapes, transforms


def main(out=".", size=(320, 240)):
    scene = Scene(background=(0.6, 0.7, 0.9))
    scene.add(shapes.plane(6, 6), matrix=transforms.rotate((1, 0, 0), -90),
              material=Material(ambient=(0.15,) * 3, diffuse=(0.8, 0.8, 0.8)), name="floor")
    scene.add(shapes.sphere(0.5, 48, 24), matrix=transforms.translate(-0.6, 1.0, 0),
              material=Material(ambient=(0.15,) * 3, diffuse=(0.8, 0.25, 0.2)), name="sphere")
    scene.add(shapes.torus(0.45, 0.15), matrix=transforms.translate(0.9, 0.8, 0.3) @ transforms.rotate((1, 0, 0), 60),
              material=Material(ambient=(0.15,) * 3, diffuse=(0.2, 0.45, 0.8)), name="torus")
    scene.add(DirectionalLight((0, 1, 0), (0.6, 0.6, 0.6)))  # straight above
    scene.add(SpotLight((2.5, 4, 2.5), (-2.5, -4, -2.5), cutoff=35, color=(0.5, 0.5, 0.45)))
    camera = Camera.perspective(fovy=40).look_at((0, 3.5, 5.5), (0, 0.4, 0), (0, 1, 0))
    with OffscreenRenderer(*size) as r:
        without = r.render(scene, camera)
        with_shadows = r.render(scene, camera, shadows=True)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    renderer.save_png(out / "shadows.png", np.hstack([without[:, :, :3], with_shadows[:, :, :3]]))
    return {"scene": scene, "camera": camera, "without": without, "with": with_shadows}


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=".", help="folder for the picture")
    parser.add_argument("--size", default="320x240", help="WxH")
    args = parser.parse_args()
    main(args.out, tuple(int(v) for v in args.size.split("x")))

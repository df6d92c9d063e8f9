"""PyVista's basic off-screen plot, ported: ``pv.Plotter(off_screen=True)``,
``add_mesh(pv.Sphere(), color="orange")``, ``show(screenshot="sphere.png")``.
Like PyVista, ``render(scene)`` with no camera frames the scene by itself (from
the diagonal, PyVista's isometric view) and lights it with a headlight, as the
scene has no light of its own.

    python examples/pyvista_sphere.py --out docs/images/examples --size 320x240
"""

from __future__ import annotations

import argparse
from pathlib import Path

import renderer
from renderer import Material, OffscreenRenderer, Scene, shapes

ORANGE = (1.0, 0.647, 0.0)  # matplotlib's (and so PyVista's) "orange"


def main(out=".", size=(1024, 768)):
    sphere = shapes.sphere(0.5, slices=30, stacks=30)       # pv.Sphere(): radius 0.5, 30 x 30
    scene = Scene(background=(0.3, 0.3, 0.3))              # PyVista's default background is dark grey
    scene.add(sphere, material=Material(ambient=(0, 0, 0), diffuse=ORANGE, specular=(0, 0, 0)), id=0)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    with OffscreenRenderer(*size) as r:                    # pv.Plotter(off_screen=True, window_size=size)
        result = r.render(scene, outputs=("color", "instance"))
    renderer.save_png(out / "sphere.png", result.color)    # plotter.show(screenshot="sphere.png")
    return {"scene": scene, "result": result, "radius": 0.5, "color": ORANGE}


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=".", help="folder for the picture")
    parser.add_argument("--size", default="1024x768", help="WxH (PyVista's default window)")
    args = parser.parse_args()
    main(args.out, tuple(int(v) for v in args.size.split("x")))

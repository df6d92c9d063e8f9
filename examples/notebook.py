"""In a notebook: a ``RenderResult`` shows itself (its ``_repr_png_``: every output
side by side, ids in stable colours, depth grey, normals as colours), and
``renderer.show(...)`` shows any arrays, ids and depth included. Run as a script
it saves what the cells would show. In Jupyter, the cells are:

    result = r.render(scene, outputs=("color", "depth", "normals", "instance"))
    result                                      # every output, side by side
    renderer.show(result.color, result.instance)

    python examples/notebook.py --out docs/images/examples --size 200x150
"""

from __future__ import annotations

import argparse
from pathlib import Path

import renderer
from renderer import Material, OffscreenRenderer, Scene, shapes, transforms


def main(out=".", size=(320, 240)):
    scene = Scene(background=(1, 1, 1))
    scene.add(shapes.torus(0.8, 0.3), material=Material(diffuse=(0.9, 0.6, 0.2)), id=1)
    scene.add(shapes.sphere(0.45, 32, 16), matrix=transforms.translate(0, 0.2, 0), material=Material(diffuse=(0.3, 0.6, 0.9)),
              id=2)
    with OffscreenRenderer(*size) as r:                     # no camera, no light: framed and headlit
        result = r.render(scene, outputs=("color", "depth", "normals", "instance"))
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "notebook.png").write_bytes(result._repr_png_())  # what Jupyter shows for `result`
    picture = renderer.show(result.color, result.instance)  # a renderer.Picture (displayed when IPython runs)
    return {"scene": scene, "result": result, "picture": picture}


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=".", help="folder for the picture")
    parser.add_argument("--size", default="320x240", help="WxH")
    args = parser.parse_args()
    main(args.out, tuple(int(v) for v in args.size.split("x")))

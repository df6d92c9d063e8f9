"""Open3D's examples/python/visualization/render_to_image.py, ported line by
line: four lit shapes, a sun light, the axes, and two views set up with
``setup_camera(vertical_fov, center, eye, up)``, each saved as an image.

Open3D's meshes are built with trimesh here (``create_cylinder(r, h)`` is
``trimesh.creation.cylinder(radius=r, height=h)``, both along z; ``create_box(w,
h, d)`` spans [0, w] x [0, h] x [0, d]); ``translate`` is the node's matrix.
The sun (direction it shines, 75000 lux in Filament's physical units) is a
``DirectionalLight`` toward the sun, of intensity 1 in the course's units.

    python examples/open3d_render_to_image.py --out docs/images/examples --size 640x480
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import trimesh

import renderer
from renderer import Camera, DirectionalLight, Material, Mesh, OffscreenRenderer, Scene, transforms


def material(rgba):                                        # rendering.MaterialRecord(), shader "defaultLit"
    # Open3D also lights with an image-based ambient light by default: a constant ambient of 0.4 x the colour
    return Material(ambient=[0.4 * c for c in rgba[:3]], diffuse=rgba[:3], specular=(0.3, 0.3, 0.3), shininess=40)


def main(out=".", size=(640, 480)):
    yellow, green = material([1.0, 0.75, 0.0, 1.0]), material([0.0, 0.5, 0.0, 1.0])
    grey, white = material([0.7, 0.7, 0.7, 1.0]), material([1.0, 1.0, 1.0, 1.0])

    cyl = Mesh.from_trimesh(trimesh.creation.cylinder(radius=.05, height=3))
    sphere = Mesh.from_trimesh(trimesh.creation.icosphere(subdivisions=3, radius=.2))
    box = Mesh.from_trimesh(trimesh.creation.box(extents=(2, 2, 1), transform=transforms.translate(1, 1, 0.5)),
                            smooth=False)
    solid = Mesh.from_trimesh(trimesh.creation.icosahedron().apply_scale(0.5), smooth=False)

    scene = Scene(background=(1, 1, 1))                    # Open3D's default background is white
    nodes = {
        "cyl": scene.add(cyl, material=green, matrix=transforms.translate(-2, 0, 1.5), name="cyl"),
        "sphere": scene.add(sphere, material=yellow, matrix=transforms.translate(-2, 0, 3), name="sphere"),
        "box": scene.add(box, material=grey, matrix=transforms.translate(-1, -1, 0), name="box"),
        "solid": scene.add(solid, material=white, matrix=transforms.translate(0, 0, 1.75), name="solid"),
    }
    # set_sun_light(direction=[0.707, 0, -0.707], color=[1, 1, 1], intensity=75000): direction is where it shines
    scene.add(DirectionalLight(direction=-np.array([0.707, 0.0, -0.707]), color=(1, 1, 1), intensity=1.0))
    axes = np.array([[0, 0, 0], [1, 0, 0], [0, 0, 0], [0, 1, 0], [0, 0, 0], [0, 0, 1]], float)  # show_axes(True)
    scene.add_lines(axes, colors=np.repeat(np.eye(3), 2, axis=0), width=2, name="axes")

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    results = []
    with OffscreenRenderer(*size) as render:               # rendering.OffscreenRenderer(640, 480)
        for name, eye in (("test.png", [0, 10, 0]), ("test2.png", [-10, 0, 0])):
            camera = Camera.perspective(fovy=60.0).look_at(eye=eye, center=[0, 0, 0], up=[0, 0, 1])  # setup_camera
            img = render.render(scene, camera, outputs=("color", "instance"))          # render_to_image()
            renderer.save_png(out / f"open3d_{name}", img.color)                       # o3d.io.write_image
            results.append((camera, img))
    return {"scene": scene, "results": results, "nodes": nodes}


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=".", help="folder for the pictures")
    parser.add_argument("--size", default="640x480", help="WxH")
    args = parser.parse_args()
    main(args.out, tuple(int(v) for v in args.size.split("x")))

"""Render the README's pictures with the project itself.

    python docs/make_images.py            # writes docs/images/*.png
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from renderer import (Camera, DirectionalLight, Material, OffscreenRenderer, PointLight, Scene, Texture, checkerboard,
                      shapes, transforms as T)
from renderer.scene.material import ILLUMINATIONS, SHADINGS

OUT = Path(__file__).resolve().parent / "images"
SHARED = Path(__file__).resolve().parents[2] / "shared" / "cse167x"


def shading_grid(cell=(300, 170)) -> Image.Image:
    """Shading (rows) x illumination (columns): a coarse sphere and a teapot under a
    point light, so that flat facets, Gouraud's missed highlights and the lobes differ."""
    scene = Scene(background=(0.12, 0.12, 0.14))
    mat = Material(ambient=(0.04, 0.04, 0.05), diffuse=(0.7, 0.25, 0.15), specular=(0.6, 0.6, 0.6), shininess=40,
                   roughness=0.35)
    scene.add(shapes.sphere(0.8, 16, 12), material=mat, matrix=T.translate(-1.0, 0, 0))
    teapot_mat = Material(ambient=(0.04, 0.04, 0.05), diffuse=(0.2, 0.35, 0.7), specular=(0.6, 0.6, 0.6),
                          shininess=40, roughness=0.35)
    scene.add(shapes.teapot(0.55, grid=6), material=teapot_mat, matrix=T.translate(1.0, -0.15, 0) @ T.rotate((0, 1, 0), -30))
    scene.add(PointLight((-1.5, 2.5, 3.0), (1.0, 1.0, 1.0)))
    scene.add(DirectionalLight((1.0, 0.3, 0.5), (0.15, 0.15, 0.2)))
    camera = Camera.perspective(24).look_at((0, 0.6, 5.5), (0, 0, 0), (0, 1, 0))
    w, h = cell
    label_w, label_h = 90, 24
    grid = Image.new("RGB", (label_w + w * 3, label_h + h * 3), (255, 255, 255))
    draw = ImageDraw.Draw(grid)
    with OffscreenRenderer(w, h, samples=4) as r:
        for i, shading in enumerate(SHADINGS):
            draw.text((8, label_h + i * h + h // 2 - 6), shading, fill=(0, 0, 0))
            for j, illumination in enumerate(ILLUMINATIONS):
                if i == 0:
                    draw.text((label_w + j * w + 8, 6), illumination, fill=(0, 0, 0))
                image = r.render(scene, camera, shading=shading, illumination=illumination)
                grid.paste(Image.fromarray(np.ascontiguousarray(image[:, :, :3])), (label_w + j * w, label_h + i * h))
    return grid


def receding_checkerboard(size=(400, 250)) -> Image.Image:
    """A checkerboard floor to the horizon with nearest filtering and with mipmaps."""
    board = checkerboard(256, 16)
    camera = Camera.perspective(50, near=0.1, far=300).look_at((0, 1, 0), (0, 0.8, -10), (0, 1, 0))
    w, h = size
    out = Image.new("RGB", (2 * w + 10, h + 24), (255, 255, 255))
    draw = ImageDraw.Draw(out)
    with OffscreenRenderer(w, h, samples=1) as r:
        for i, (filter_, label) in enumerate((("nearest", "nearest: moire"), ("trilinear", "trilinear mipmaps"))):
            scene = Scene(background=(0.55, 0.65, 0.85))
            scene.add(shapes.plane(400, 400), matrix=T.rotate((1, 0, 0), -90),
                      material=Material(ambient=(1, 1, 1), texture=Texture(board, filter=filter_), uv_scale=(80, 80)))
            image = r.render(scene, camera)
            out.paste(Image.fromarray(np.ascontiguousarray(image[:, :, :3])), (i * (w + 10), 24))
            draw.text((i * (w + 10) + 6, 6), label, fill=(0, 0, 0))
    return out


def mirror_room(size=(400, 300)) -> Image.Image | None:
    """The course's HW3 scene6 (a box room with mirror-like objects) rasterized,
    rasterized with shadow maps, and ray traced (the course's own picture); None
    without the course's data beside the checkout."""
    from renderer import load_scene

    path = SHARED / "hw3" / "hw3-submissionscenes" / "scene6.test"
    if not path.is_file():
        return None
    scene = load_scene(path)
    w, h = size
    out = Image.new("RGB", (3 * w + 20, h + 24), (255, 255, 255))
    draw = ImageDraw.Draw(out)
    panels = (("rasterized", dict(method="raster", shadows=False)),
              ("rasterized, shadow maps", dict(method="raster", shadows=True)),
              ("ray traced (--method raytrace)", dict(method="raytrace")))
    with OffscreenRenderer(w, h, samples=4) as r:
        for i, (label, options) in enumerate(panels):
            image = r.render(scene, **options)
            out.paste(Image.fromarray(np.ascontiguousarray(image[:, :, :3])), (i * (w + 10), 24))
            draw.text((i * (w + 10) + 6, 6), label, fill=(0, 0, 0))
    return out


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    for name, make in (("shading_grid.png", shading_grid), ("mipmaps.png", receding_checkerboard),
                       ("mirror_room.png", mirror_room)):
        image = make()
        if image is None:
            print(f"skipped {OUT / name}: the course's scene files are not at {SHARED}")
            continue
        image.save(OUT / name)
        print(f"wrote {OUT / name}")


if __name__ == "__main__":
    main()

"""Render the README's pictures of the programmable pipeline: your own shaders,
passes over images, render to texture, GPU tessellation and geometry shaders.

    python docs/make_pipeline_images.py       # writes docs/images/{user_shader,post,...}.png
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

from renderer import (FXAA, Blur, Camera, Material, OffscreenRenderer, Outline, PointLight, Program, RenderTexture,
                      Scene, ToneMap, shapes, transforms as T)

HERE = Path(__file__).resolve().parent
OUT = HERE / "images"
TOON = HERE.parent / "shaders" / "examples" / "toon.frag"


def _strip(images, labels) -> Image.Image:
    """Images side by side, each with its label above it."""
    h, w = images[0].shape[:2]
    out = Image.new("RGB", (w * len(images), h + 22), (255, 255, 255))
    draw = ImageDraw.Draw(out)
    for i, (image, label) in enumerate(zip(images, labels)):
        out.paste(Image.fromarray(np.ascontiguousarray(image[:, :, :3])), (i * w, 22))
        draw.text((i * w + 6, 5), label, fill=(0, 0, 0))
    return out


def _teapot_scene(material, tessellation="cpu", background=(0.16, 0.17, 0.2)) -> Scene:
    scene = Scene(background=background)
    scene.add(shapes.teapot(1.0, tessellation=tessellation), material=material)
    scene.add(shapes.plane(6, 6), material=Material(diffuse=(0.5, 0.5, 0.55)),
              matrix=T.translate(0, -0.76, 0) @ T.rotate((1, 0, 0), -90))
    scene.add(PointLight((2.5, 4.0, 3.0), (1.0, 1.0, 1.0)))
    return scene


CAMERA = Camera.perspective(32).look_at((1.6, 1.7, 4.6), (0, -0.1, 0), (0, 1, 0))
RED = dict(ambient=(0.08, 0.03, 0.03), diffuse=(0.75, 0.22, 0.12), specular=(0.8, 0.8, 0.8), shininess=50)


def user_shader(size=(300, 220)) -> Image.Image:
    toon = Program.from_files(fragment=TOON, uniforms={"bands": 3.0, "rim_color": (0.05, 0.02, 0.02)})
    with OffscreenRenderer(*size, samples=4) as r:
        ours = r.render(_teapot_scene(Material(**RED)), CAMERA)
        theirs = r.render(_teapot_scene(Material(**RED, shader=toon)), CAMERA)
        toon["bands"] = 2.0
        two = r.render(_teapot_scene(Material(**RED, shader=toon)), CAMERA)
    return _strip([ours, theirs, two], ["our Blinn-Phong", "toon.frag, bands = 3", "program['bands'] = 2"])


def post(size=(240, 180)) -> Image.Image:
    scene = _teapot_scene(Material(**{**RED, "specular": (3, 3, 3)}))  # a highlight far above 1
    with OffscreenRenderer(*size, samples=1) as r:
        plain = r.render(scene, CAMERA)
        images = [plain,
                  r.render(scene, CAMERA, post=[ToneMap(exposure=1.4, curve="aces")]),
                  r.render(scene, CAMERA, post=[Outline(color=(0, 0, 0), depth_threshold=0.04, normal_degrees=40)]),
                  r.render(scene, CAMERA, post=[Blur(4)]),
                  r.render(scene, CAMERA, post=[FXAA()])]
    return _strip(images, ["scene pass (clamped)", "ToneMap(1.4, 'aces')", "Outline()", "Blur(4)", "FXAA()"])


def render_to_texture(size=(300, 220)) -> Image.Image:
    """A monitor in the room showing what a second camera sees of the room (left:
    that camera's own image, rendered directly)."""
    room = _teapot_scene(Material(**RED), background=(0.3, 0.35, 0.45))
    room.add(shapes.cube(0.5), material=Material(diffuse=(0.2, 0.6, 0.3)), matrix=T.translate(1.3, -0.5, 0.4))
    watcher = Camera.perspective(40).look_at((-2.4, 0.4, 2.2), (0.3, -0.2, 0), (0, 1, 0))
    monitor = RenderTexture(watcher, 320, 200)
    screen = Material(ambient=(0, 0, 0), emission=(1, 1, 1), texture=monitor)
    room.add(shapes.plane(1.92, 1.2), material=screen, matrix=T.translate(-0.6, 0.75, -1.6) @ T.rotate((0, 1, 0), 15))
    room.add(shapes.cube(1.0), material=Material(diffuse=(0.1, 0.1, 0.1)),
             matrix=T.translate(-0.6, 0.75, -1.6) @ T.rotate((0, 1, 0), 15) @ T.translate(0, 0, -0.06)
             @ T.scale(2.0, 1.28, 0.1))
    camera = Camera.perspective(42).look_at((1.4, 1.5, 4.4), (-0.2, 0.1, -0.6), (0, 1, 0))
    with OffscreenRenderer(*size, samples=4) as r:
        # what the texture holds: the room less the monitor (left out of its own image)
        direct = r.render(Scene(room.nodes[:-2], background=room.background), watcher)
        shown = r.render(room, camera)
    return _strip([direct, shown], ["the second camera's own image", "RenderTexture on the monitor"])


def tessellation(size=(220, 170)) -> Image.Image:
    """The GPU teapot with its triangles' edges: fixed levels, and auto levels at
    three distances (the far one, enlarged, has few triangles)."""
    images, labels = [], []
    edge_mat = Material(**RED, edges=(1, 1, 1), edge_width=1.0)
    with OffscreenRenderer(*size, samples=4) as r:
        r._frames.drawer.count_primitives = True
        for level in (2, 6):
            images.append(r.render(_teapot_scene(edge_mat, tessellation=level), CAMERA))
            labels.append(f"level {level}: {r._frames.drawer.primitives} triangles")
        for distance in (1.0, 2.5):
            camera = Camera.perspective(32).look_at(np.array([1.6, 1.7, 4.6]) * distance, (0, -0.1, 0), (0, 1, 0))
            images.append(r.render(_teapot_scene(edge_mat, tessellation="auto"), camera))
            labels.append(f"auto, {distance:g}x as far: {r._frames.drawer.primitives} triangles")
    return _strip(images, labels)


def geometry(size=(240, 180)) -> Image.Image:
    sphere_scene = Scene(background=(0.16, 0.17, 0.2))
    sphere = shapes.sphere(1.0, 16, 10)
    material = Material(ambient=(0.05, 0.05, 0.08), diffuse=(0.25, 0.45, 0.8), specular=(0.5, 0.5, 0.5),
                        shininess=30)
    sphere_scene.add(sphere, material=material)
    sphere_scene.add(PointLight((2.5, 3.0, 4.0), (1, 1, 1)))
    camera = Camera.perspective(35).look_at((0, 0.8, 4.2), (0, 0, 0), (0, 1, 0))
    faceted = Scene(background=sphere_scene.background)
    faceted.add(sphere, material=Material(**{**material.__dict__, "face_normals": True, "name": None}))
    faceted.add(PointLight((2.5, 3.0, 4.0), (1, 1, 1)))
    edged = Scene(background=sphere_scene.background)
    edged.add(sphere, material=Material(**{**material.__dict__, "edges": (1, 1, 1), "edge_width": 1.5, "name": None}))
    edged.add(PointLight((2.5, 3.0, 4.0), (1, 1, 1)))
    with OffscreenRenderer(*size, samples=4) as r:
        images = [r.render(edged, camera),
                  r.render(sphere_scene, camera, normal_lines="vertex", normal_length=0.3),
                  r.render(sphere_scene, camera, normal_lines="face", normal_length=0.3),
                  r.render(faceted, camera)]
    return _strip(images, ["edges (one pass)", "normals per vertex", "normals per face", "face_normals=True"])


def main() -> None:
    OUT.mkdir(exist_ok=True)
    for name, make in (("user_shader", user_shader), ("post", post), ("render_to_texture", render_to_texture),
                       ("tessellation", tessellation), ("geometry_shaders", geometry)):
        make().save(OUT / f"{name}.png", optimize=True)
        print(f"wrote {OUT / (name + '.png')}")


if __name__ == "__main__":
    main()

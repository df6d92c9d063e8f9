"""A glTF asset, labelled for synthetic data: a textured, metallic-roughness
model written as ``.glb`` (by trimesh, standing in for any asset you have), read
back with ``renderer.load``, placed three times with an instance id each, and
rendered with its instance ids. ``scene.add(renderer.load(...), id=..., name=...)``
labels every part of a model.

    python examples/gltf_asset.py --out docs/images/examples --size 320x240
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np
import trimesh
from PIL import Image

import renderer
from renderer import Camera, DirectionalLight, OffscreenRenderer, PointLight, Scene, transforms


def make_asset(path: Path) -> Path:
    """A 'mug': a textured cylinder and a handle, each with its glTF material."""
    body = trimesh.creation.cylinder(radius=0.4, height=0.9, sections=48)
    body.apply_transform(transforms.rotate((1, 0, 0), -90))  # glTF is y up
    u = np.arctan2(body.vertices[:, 2], body.vertices[:, 0]) / (2 * np.pi) + 0.5
    v = body.vertices[:, 1] / 0.9 + 0.5
    stripes = np.zeros((64, 64, 3), np.uint8)
    stripes[:] = (230, 225, 210)
    stripes[::16] = stripes[1::16] = (40, 90, 160)
    body.visual = trimesh.visual.TextureVisuals(uv=np.column_stack([u, v]), material=trimesh.visual.material.PBRMaterial(
        baseColorTexture=Image.fromarray(stripes), metallicFactor=0.0, roughnessFactor=0.5))
    handle = trimesh.creation.torus(major_radius=0.22, minor_radius=0.06)
    handle.apply_transform(transforms.translate(0.42, 0, 0))
    handle.visual = trimesh.visual.TextureVisuals(material=trimesh.visual.material.PBRMaterial(
        baseColorFactor=[200, 60, 40, 255], metallicFactor=0.0, roughnessFactor=0.4))
    scene = trimesh.Scene()
    scene.add_geometry(body, geom_name="body")
    scene.add_geometry(handle, geom_name="handle")
    scene.export(path)
    return path


def main(out=".", size=(640, 480), asset=None):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(asset) if asset else make_asset(Path(tmp) / "mug.glb")
        scene = Scene(background=(0.92, 0.92, 0.95))
        mugs = [scene.add(renderer.load(path), id=10 + k, name=f"mug{k}", matrix=transforms.translate(1.2 * k - 1.2, 0, 0)
                          @ transforms.rotate((0, 1, 0), 40 * k)) for k in range(3)]
    scene.add(DirectionalLight((0.5, 1.0, 0.8), (2.0, 2.0, 2.0)))
    scene.add(PointLight((0, 2, 3), (1.5, 1.5, 1.5)))
    camera = Camera.perspective(fovy=35).look_at((0, 1.2, 4.5), (0, 0, 0), (0, 1, 0))
    with OffscreenRenderer(*size) as r:
        result = r.render(scene, camera, outputs=("color", "instance"))
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    renderer.save_png(out / "gltf_asset.png", renderer.show(result).image)
    return {"scene": scene, "result": result, "camera": camera, "mugs": mugs}


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=".", help="folder for the picture")
    parser.add_argument("--size", default="640x480", help="WxH")
    parser.add_argument("--asset", help="a .glb or .gltf of your own instead of the made-up mug")
    args = parser.parse_args()
    main(args.out, tuple(int(v) for v in args.size.split("x")), args.asset)

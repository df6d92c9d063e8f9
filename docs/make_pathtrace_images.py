"""Render the README's path-tracing pictures with the project itself: the Cornell box
of ``benchmarks/pathtrace.py`` and a glTF asset (made here with trimesh: glTF
metallic-roughness materials on a few shapes, saved as .glb and read back by
``renderer.load``), each rasterized, path-traced and path-traced then denoised, side
by side; prints the times.

    python docs/make_pathtrace_images.py   # writes docs/images/pathtrace_cornell.png, docs/images/pathtrace_gltf.png
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from PIL import Image

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))

import renderer  # noqa: E402
from renderer import Camera, Environment, Material, OffscreenRenderer, PointLight, Scene  # noqa: E402

OUT = ROOT / "docs" / "images"


def strip(images) -> Image.Image:
    h, w = images[0].shape[:2]
    out = Image.new("RGB", (w * len(images) + 4 * (len(images) - 1), h), (255, 255, 255))
    for k, image in enumerate(images):
        out.paste(Image.fromarray(np.ascontiguousarray(image[:, :, :3])), (k * (w + 4), 0))
    return out


def timed(label, fn):
    start = time.perf_counter()
    value = fn()
    print(f"{label}: {time.perf_counter() - start:.2f} s")
    return value


def three_ways(r: OffscreenRenderer, raster_scene, traced_scene, camera, spp: int, name: str):
    timed(f"{name} warm-up", lambda: (r.render(raster_scene, camera), r.render(traced_scene, camera,
                                                                                method="pathtrace", spp=1)))
    raster = timed(f"{name} rasterized", lambda: r.render(raster_scene, camera))
    traced = timed(f"{name} path traced, {spp} spp", lambda: r.render(traced_scene, camera, method="pathtrace",
                                                                      spp=spp))
    denoised = timed(f"{name} path traced, {spp} spp, denoised",
                     lambda: r.render(traced_scene, camera, method="pathtrace", spp=spp, denoise=True))
    return [raster, traced, denoised]


def cornell(r, spp):
    from pathtrace import cornell_box, ours

    desc = cornell_box()
    traced, camera = ours(desc)
    raster, _ = ours(desc)
    raster.add(PointLight(position=(0.0, 0.9, 0.0), color=(0.9, 0.75, 0.5), attenuation=(0.6, 0.0, 0.4)))
    return three_ways(r, raster, traced, camera, spp, "cornell")


def gltf_asset(folder: Path) -> Path:
    """Three shapes with glTF materials (gold, red plastic, brushed steel) on a
    slab, written by trimesh as a .glb."""
    import trimesh
    from trimesh.visual.material import PBRMaterial

    def part(mesh, color, metallic, roughness, at):
        mesh.apply_translation(at)
        mesh.visual = trimesh.visual.TextureVisuals(material=PBRMaterial(
            baseColorFactor=[*color, 1.0], metallicFactor=metallic, roughnessFactor=roughness))
        return mesh

    scene = trimesh.Scene()
    scene.add_geometry(part(trimesh.creation.box((4.0, 0.2, 2.4)), (0.55, 0.55, 0.52), 0.0, 0.8, (0, -0.6, 0)), "slab")
    scene.add_geometry(part(trimesh.creation.icosphere(4, 0.5), (1.0, 0.77, 0.34), 1.0, 0.25, (-1.2, 0.0, 0)), "gold")
    scene.add_geometry(part(trimesh.creation.torus(0.42, 0.16, 64, 32), (0.8, 0.06, 0.04), 0.0, 0.35, (0, -0.1, 0.1)),
                       "torus")
    scene.add_geometry(part(trimesh.creation.cylinder(0.38, 1.0, 64), (0.92, 0.92, 0.95), 1.0, 0.55, (1.2, 0.0, 0)),
                       "steel")
    path = folder / "asset.glb"
    scene.export(path)
    return path


def sky(width=256):
    from make_pbr_images import sky as pbr_sky

    return pbr_sky(width)


def gltf(r, spp):
    sys.path.insert(0, str(ROOT / "docs"))
    with tempfile.TemporaryDirectory() as folder:
        asset = renderer.load(gltf_asset(Path(folder)))
    scenes = []
    for _ in range(2):
        scene = Scene(background=(0, 0, 0), environment=Environment(sky(), intensity=0.8))
        scene.add(asset)
        scenes.append(scene)
    raster, traced = scenes
    raster.add(PointLight((2.0, 3.0, 3.0), (1.0, 1.0, 1.0)))
    traced.add(PointLight((2.0, 3.0, 3.0), (1.0, 1.0, 1.0)))
    camera = Camera.perspective(32, near=0.1, far=30).look_at((0.0, 1.6, 4.6), (0, -0.15, 0), (0, 1, 0))
    return three_ways(r, raster, traced, camera, spp, "gltf")


def main() -> None:
    with OffscreenRenderer(240, 240, samples=4, srgb=True) as r:
        strip(cornell(r, 256)).save(OUT / "pathtrace_cornell.png", optimize=True)
    with OffscreenRenderer(320, 200, samples=4, srgb=True) as r:
        strip(gltf(r, 128)).save(OUT / "pathtrace_gltf.png", optimize=True)


if __name__ == "__main__":
    main()

"""Render the README's glTF pictures with the project itself: a metallic x roughness
grid of the glTF metallic-roughness material, and a textured, normal-mapped asset
built here procedurally (tiles: base colour, metallic-roughness, normal and
occlusion maps), written as a .glb by trimesh and read back by ``renderer.load``;
both lit by point lights and a procedural sky (``renderer.Environment``).

    python docs/make_pbr_images.py        # writes docs/images/pbr_grid.png, docs/images/pbr_asset.png
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

import renderer
from renderer import Camera, DirectionalLight, Environment, OffscreenRenderer, PbrMaterial, PointLight, Scene, shapes
from renderer import transforms as T

OUT = Path(__file__).resolve().parent / "images"
LEVELS = (0.0, 0.25, 0.5, 0.75, 1.0)


def lights(scene: Scene) -> None:
    scene.add(DirectionalLight((-0.6, 0.8, 1.0), (1.1, 1.05, 1.0)))
    scene.add(PointLight((3.0, 2.0, 4.0), (12.0, 12.5, 14.0), attenuation=(0, 0, 1)))
    scene.add(DirectionalLight((0.3, -0.6, 0.4), (0.25, 0.25, 0.3)))  # a fill from below


def sky(width: int = 512) -> np.ndarray:
    """A procedural equirectangular environment (linear HDR): a blue sky brightening
    to the horizon, a sun, a warm grey ground."""
    from renderer.scene.environment import directions

    d, _ = directions(width // 2, width)
    up = d[..., 1:2]
    zenith, horizon, ground = np.array([0.15, 0.3, 0.75]), np.array([0.8, 0.85, 0.9]), np.array([0.25, 0.22, 0.2])
    t = np.clip(up, 0, 1) ** 0.5
    image = np.where(up > 0, horizon * (1 - t) + zenith * t, ground * (1 - 0.5 * np.clip(-up * 3, 0, 1)))
    sun = np.array([-0.5, 0.6, 0.62]) / np.linalg.norm([-0.5, 0.6, 0.62])
    image = image + 60.0 * (d @ sun > np.cos(np.radians(2.5)))[..., None] * np.array([1.0, 0.95, 0.85])
    return image.astype(np.float32)


def material_grid(cell: int = 120) -> Image.Image:
    """Rows: metallic 0 to 1; columns: roughness 0 to 1; a gold-ish base colour, lit
    by the procedural sky (image-based ambient) and the point lights."""
    scene = Scene(background=(0.06, 0.06, 0.07), environment=Environment(sky(), intensity=0.6, background=False))
    ball = shapes.sphere(0.42, 64, 32)
    for i, metallic in enumerate(LEVELS):
        for j, roughness in enumerate(LEVELS):
            m = PbrMaterial(base_color=(0.95, 0.64, 0.38), metallic=metallic, roughness=roughness)
            scene.add(ball, material=m, matrix=T.translate(j - 2.0, 2.0 - i, 0))
    lights(scene)
    camera = Camera.orthographic(2.55, 2.55, near=0.1, far=20).look_at((0, 0, 8), (0, 0, 0), (0, 1, 0))
    label = 48
    n = len(LEVELS)
    out = Image.new("RGB", (label + cell * n, label + cell * n), (255, 255, 255))
    with OffscreenRenderer(cell * n, cell * n, samples=4, srgb=True) as r:
        out.paste(Image.fromarray(np.ascontiguousarray(r.render(scene, camera)[:, :, :3])), (label, label))
    draw = ImageDraw.Draw(out)
    for k, v in enumerate(LEVELS):
        draw.text((label + k * cell + cell // 2 - 22, 8), f"rough {v:g}", fill=(0, 0, 0))
        draw.text((2, label + k * cell + cell // 2 - 6), f"m {v:g}", fill=(0, 0, 0))
    return out


def tile_maps(size: int = 256, tiles: int = 4):
    """Procedural tiles: base colour (sRGB), metallic-roughness (B metal, G rough),
    tangent-space normal map from a height field, occlusion in the grout."""
    y, x = np.mgrid[0:size, 0:size] / size * tiles
    fx, fy = x % 1.0, y % 1.0
    edge = np.minimum(np.minimum(fx, 1 - fx), np.minimum(fy, 1 - fy))  # distance to the grout line
    height = np.clip(edge / 0.1, 0, 1) ** 0.5  # tiles raised, bevelled into the grout
    rng = np.random.default_rng(7)
    tint = rng.uniform(0.75, 1.0, (tiles, tiles))[y.astype(int) % tiles, x.astype(int) % tiles]
    gold = (np.array([0.9, 0.65, 0.3])[None, None] * tint[..., None])
    stone = np.array([0.25, 0.22, 0.2])[None, None] * np.ones_like(tint)[..., None]
    checker = ((x.astype(int) + y.astype(int)) % 2 == 0)[..., None]
    grout = (height < 0.99)[..., None]
    base = np.where(grout, stone, np.where(checker, gold, np.array([0.15, 0.35, 0.55])[None, None] * tint[..., None]))
    metal = np.where(grout[..., 0], 0.0, np.where(checker[..., 0], 1.0, 0.0))
    rough = np.where(grout[..., 0], 0.9, np.where(checker[..., 0], 0.5, 0.3))
    # normals from the height field; image rows run downward, so +y (up in the image) is -row
    gy, gx = np.gradient(height * 0.04 * size / tiles)
    normal = np.dstack([-gx, gy, np.ones_like(gx)])
    normal /= np.linalg.norm(normal, axis=2, keepdims=True)
    occlusion = 0.45 + 0.55 * height
    to8 = lambda a: np.round(np.clip(a, 0, 1) * 255).astype(np.uint8)
    srgb = np.where(base <= 0.0031308, 12.92 * base, 1.055 * np.power(base, 1 / 2.4) - 0.055)
    mr = np.dstack([to8(occlusion), to8(rough), to8(metal)])  # R occlusion, G roughness, B metallic (glTF's packing)
    return to8(srgb), mr, to8((normal + 1) / 2)


def asset_file(folder: Path) -> Path:
    """A rounded tiled box as a .glb with PBR maps, written by trimesh."""
    import trimesh
    from trimesh.visual.material import PBRMaterial
    from trimesh.visual.texture import TextureVisuals

    base, mr, normal = tile_maps()
    box = trimesh.creation.box(extents=(2, 2, 2))
    box = box.subdivide().subdivide()
    # per-face planar texture coordinates, on vertices of their own (one per corner)
    v = box.vertices
    n = box.face_normals[np.repeat(np.arange(len(box.faces)), 3)]
    corner = box.faces.reshape(-1)
    p = v[corner]
    axis = np.abs(n).argmax(axis=1)
    u = np.where(axis == 0, -np.sign(n[:, 0]) * p[:, 2], np.where(axis == 1, p[:, 0], np.sign(n[:, 2]) * p[:, 0]))
    w = np.where(axis == 1, -np.sign(n[:, 1]) * p[:, 2], p[:, 1])
    uv = np.column_stack([(u + 1) / 2, (w + 1) / 2])
    mesh = trimesh.Trimesh(p, np.arange(len(p)).reshape(-1, 3), vertex_normals=n, process=False)
    material = PBRMaterial(baseColorTexture=Image.fromarray(base), metallicRoughnessTexture=Image.fromarray(mr),
                           normalTexture=Image.fromarray(normal), occlusionTexture=Image.fromarray(mr),
                           metallicFactor=1.0, roughnessFactor=1.0, name="tiles")
    mesh.visual = TextureVisuals(uv=uv, material=material)
    path = folder / "tiles.glb"
    mesh.export(path)
    return path


def asset(size=(480, 360)) -> Image.Image:
    with tempfile.TemporaryDirectory() as folder:
        model = renderer.load(asset_file(Path(folder)))
    scene = Scene(environment=Environment(sky(), intensity=0.8))
    scene.add(model, matrix=T.rotate((1, 0, 0), 25) @ T.rotate((0, 1, 0), -30))
    lights(scene)
    camera = Camera.perspective(30).look_at((0, 0.8, 7), (0, 0, 0), (0, 1, 0))
    with OffscreenRenderer(*size, samples=4, srgb=True) as r:
        return Image.fromarray(np.ascontiguousarray(r.render(scene, camera)[:, :, :3]))


if __name__ == "__main__":
    OUT.mkdir(exist_ok=True)
    material_grid().save(OUT / "pbr_grid.png")
    asset().save(OUT / "pbr_asset.png")
    print(f"wrote {OUT / 'pbr_grid.png'}, {OUT / 'pbr_asset.png'}")

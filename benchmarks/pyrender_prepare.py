"""What the pyrender scripts of the benchmark read, prepared with our package
beforehand (not timed), so that they need neither our package nor its scene
format, as a pyrender user would start from a mesh file:

- :func:`write_glb`: the scene file's objects as one binary glTF (trimesh's
  exporter): one node per object with its world matrix, its mesh (positions,
  normals and triangles as our renderer draws them) and a metallic-roughness
  material whose base colour is the object's diffuse colour (metallic 0,
  roughness 0.5, as ``pyrender_runner.py``). No camera and no lights: the scripts
  set those up themselves.
- :func:`write_views`: the cameras of ``renderer dataset`` (``RandomViews``) or
  ``renderer turntable`` (``Orbit``) for that scene, through our public camera-path
  API, with each view's near and far planes fitted as our renderer fits them, the
  files each view writes (the same names as ours), the scene's lights and
  background: the JSON that ``pyrender_dataset.py`` reads.

    python benchmarks/pyrender_prepare.py glb scenes/teapot_room.txt OUT.glb
    python benchmarks/pyrender_prepare.py dataset scenes/teapot_room.txt OUT.json --views 100 --size 320x240 --depth --out DIR
    python benchmarks/pyrender_prepare.py turntable scenes/teapot_room.txt OUT.json --frames 100 --size 320x240 --out DIR
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if sys.path[:1] != [str(ROOT)]:
    sys.path.insert(0, str(ROOT))  # this checkout's renderer, before any installed one


def write_glb(scene_path, out) -> dict:
    """The scene file's drawables as a .glb at ``out``; returns what it holds."""
    import trimesh
    from trimesh.visual.material import PBRMaterial

    import renderer

    scene = renderer.load_scene(scene_path)
    drawables, _, _ = scene.collect()
    ts = trimesh.Scene()
    triangles = 0
    for i, d in enumerate(drawables):
        m = d.mesh
        faces = (np.arange(len(m.positions)) if m.indices is None else np.asarray(m.indices)).reshape(-1, 3)
        material = PBRMaterial(baseColorFactor=[*d.material.diffuse, 1.0], metallicFactor=0.0, roughnessFactor=0.5)
        mesh = trimesh.Trimesh(vertices=np.asarray(m.positions, np.float64), faces=faces,
                               vertex_normals=np.asarray(m.normals, np.float64), process=False,
                               visual=trimesh.visual.TextureVisuals(material=material))
        ts.add_geometry(mesh, node_name=f"{m.name}{i}", geom_name=f"{m.name}{i}", transform=np.asarray(d.world))
        triangles += len(faces)
    Path(out).write_bytes(ts.export(file_type="glb"))
    return {"objects": len(drawables), "triangles": triangles}


def scene_lights(scene) -> list[dict]:
    """The scene's lights in world space: point lights' positions, directional
    lights' directions toward the light."""
    _, placed, _ = scene.collect()
    lights = []
    for p in placed:
        h = p.world_homogeneous()
        if h[3] == 0.0:
            lights.append({"kind": "directional", "direction": [float(v) for v in h[:3]],
                           "color": list(p.light.color)})
        else:
            lights.append({"kind": "point", "position": [float(v) for v in h[:3] / h[3]],
                           "color": list(p.light.color), "attenuation": list(p.light.attenuation)})
    return lights


def write_views(kind: str, scene_path, out_json, out_dir, count: int, size, depth: bool = False,
                depth_scale: float = 1000.0, seed: int = 0) -> dict:
    """The views of ``renderer dataset SCENE --views COUNT [--depth]`` (kind
    "dataset") or of ``renderer turntable SCENE --frames COUNT`` (kind
    "turntable"), with their default options, as plain data for the pyrender loop."""
    import renderer
    from renderer.scene.camera_paths import Orbit, RandomViews
    from renderer.scene.framing import fit_depth_range

    width, height = size
    scene = renderer.load_scene(scene_path)
    drawables, _, _ = scene.collect()
    out_dir = Path(out_dir)
    if kind == "dataset":
        path = RandomViews(count, seed=seed)
        color_name, depth_name = "images/{:04d}.png", ("depth/{:04d}.png" if depth else None)
    elif kind == "turntable":
        path = Orbit(count)
        color_name, depth_name = "frame_{:04d}.png", None
    else:
        raise ValueError(f"unknown kind {kind!r}")
    views = []
    cameras = path.cameras(scene, width / height)
    for i, cam in enumerate(cameras):
        near, far = fit_depth_range(cam.view, drawables, cam.near, cam.far)
        views.append({"pose": np.linalg.inv(cam.view).tolist(), "yfov_deg": float(cam.fovy), "znear": near,
                      "zfar": far, "color": color_name.format(i),
                      "depth": None if depth_name is None else depth_name.format(i)})
    spec = {"kind": kind, "width": width, "height": height, "out": str(out_dir), "views": views,
            "depth_scale": depth_scale, "transforms": "transforms.json" if kind == "dataset" else None,
            "lights": scene_lights(scene), "background": list(scene.background)}
    Path(out_json).write_text(json.dumps(spec))
    return spec


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("what", choices=("glb", "dataset", "turntable"))
    p.add_argument("scene")
    p.add_argument("out")
    p.add_argument("--views", "--frames", type=int, default=100, dest="count")
    p.add_argument("--size", default="320x240")
    p.add_argument("--depth", action="store_true")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out-dir", "--dir", dest="out_dir", default=".")
    a = p.parse_args(argv)
    if a.what == "glb":
        print(write_glb(a.scene, a.out))
    else:
        size = tuple(int(v) for v in a.size.lower().split("x"))
        spec = write_views(a.what, a.scene, a.out, a.out_dir, a.count, size, a.depth, seed=a.seed)
        print(f"{len(spec['views'])} views to {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

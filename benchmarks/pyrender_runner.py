"""pyrender's side of the benchmark: the same scene arrays (``floor.scene_arrays``)
drawn with ``pyrender.OffscreenRenderer`` (always 4x MSAA; it reads back colour and
depth every frame, as its API does). Run under the interpreter that has pyrender
(``--python`` of run.py), with ``PYOPENGL_PLATFORM=egl``."""

from __future__ import annotations

import math
import os

os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

import numpy as np

if not hasattr(np, "infty"):  # pyrender 0.1.45 still uses numpy 1 names
    np.infty = np.inf

import pyrender  # noqa: E402
import pyrender.renderer  # noqa: E402

PYRENDER_SAMPLES = 4


def import_check() -> str:
    return pyrender.__version__ if hasattr(pyrender, "__version__") else "unknown"


def build_scene(arrays: dict, width: int, height: int) -> pyrender.Scene:
    n_point = sum(not l["directional"] for l in arrays["lights"])
    n_dir = len(arrays["lights"]) - n_point
    # pyrender allows 4 lights of each kind unless told otherwise; W4 has 8 point lights.
    pyrender.renderer.MAX_N_LIGHTS = max(4, n_point, n_dir)
    scene = pyrender.Scene(bg_color=[*arrays["background"], 1.0], ambient_light=[0.1, 0.1, 0.1])
    for o in arrays["objects"]:
        kwargs = {}
        if o["texture"] is not None:
            sampler = pyrender.Sampler(magFilter=pyrender.constants.GLTF.LINEAR,
                                       minFilter=pyrender.constants.GLTF.LINEAR_MIPMAP_LINEAR)
            kwargs["baseColorTexture"] = pyrender.Texture(source=o["texture"], source_channels="RGBA", sampler=sampler)
        material = pyrender.MetallicRoughnessMaterial(baseColorFactor=[*o["diffuse"], 1.0], metallicFactor=0.0,
                                                      roughnessFactor=0.5, **kwargs)
        prim = pyrender.Primitive(positions=o["positions"], normals=o["normals"],
                                  texcoord_0=o["texcoords"] if o["texture"] is not None else None,
                                  indices=o["indices"].reshape(-1, 3), material=material)
        scene.add(pyrender.Mesh([prim]), pose=o["model"])
    for l in arrays["lights"]:
        pose = np.eye(4)
        if l["directional"]:
            # pyrender lights shine along -z of their pose; z = the direction toward the light.
            z = np.asarray(l["direction"] if "direction" in l else l["position"], float)
            z = z / np.linalg.norm(z)
            x = np.cross([0, 1, 0], z) if abs(z[1]) < 0.9 else np.cross([1, 0, 0], z)
            x /= np.linalg.norm(x)
            pose[:3, :3] = np.stack([x, np.cross(z, x), z], 1)
            scene.add(pyrender.DirectionalLight(color=l["color"], intensity=1.0), pose=pose)
        else:
            pose[:3, 3] = l["position"]
            scene.add(pyrender.PointLight(color=l["color"], intensity=1.0), pose=pose)
    camera = pyrender.PerspectiveCamera(yfov=math.radians(arrays["fovy"]), znear=arrays["near"], zfar=arrays["far"],
                                        aspectRatio=width / height)
    scene._bench_camera = scene.add(camera, pose=np.linalg.inv(arrays["view"]))
    return scene


class PyrenderRenderer:
    """The same interface as floor.FloorRenderer: render() -> (H, W, 4) uint8."""

    def __init__(self, scene: pyrender.Scene, width: int, height: int, samples: int = 4):
        if samples != PYRENDER_SAMPLES:
            raise ValueError(f"pyrender always renders with {PYRENDER_SAMPLES}x MSAA, not {samples}")
        self.scene = scene  # from build_scene (not timed: it is the scene, not the renderer)
        self.r = pyrender.OffscreenRenderer(width, height)

    def render(self, view=None) -> np.ndarray:
        if view is not None:
            self.scene.set_pose(self.scene._bench_camera, np.linalg.inv(view))
        color, _depth = self.r.render(self.scene, flags=pyrender.RenderFlags.RGBA)
        return color

    def release(self) -> None:
        self.r.delete()


if __name__ == "__main__":
    # One-shot (W5): python pyrender_runner.py ARRAYS.pkl OUT.png WIDTH HEIGHT SAMPLES
    import sys

    from PIL import Image

    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    from floor import load_arrays

    arrays_path, out, w, h, s = sys.argv[1:6]
    r = PyrenderRenderer(build_scene(load_arrays(arrays_path), int(w), int(h)), int(w), int(h), int(s))
    Image.fromarray(r.render()).save(out, format="PNG", compress_level=6)
    r.release()

"""A hand-written pyrender loop writing what ``renderer dataset`` or ``renderer
turntable`` writes, for the same scene and cameras:

    python benchmarks/pyrender_dataset.py VIEWS.json ROOM.glb [--write-threads N]

VIEWS.json comes from ``pyrender_prepare.py dataset|turntable`` (our camera paths,
computed beforehand, so that this side needs only pyrender): image size, one
camera-to-world pose, vertical field of view and near/far planes per view, the
files each view writes, the scene's lights and background. ROOM.glb comes from
``pyrender_prepare.py glb`` (the scene's meshes, world matrices and colours).

One OffscreenRenderer and one Scene; per view the camera node's pose (and its
near/far planes) is set and ``render`` returns colour and depth; the colour is
written as an 8-bit RGB PNG and, where the view asks for depth, the depth (eye-space
z, 0 where nothing was drawn, as ours) as a 16-bit greyscale PNG of
``round(depth * depth_scale)``, both with Pillow at zlib level 6, as ours writes
them. A dataset ends with a transforms.json (instant-ngp / nerfstudio: intrinsics
and each frame's file names and pose). ``--write-threads N`` writes the files on N
threads while the next view renders (default 0: in the loop, as most scripts do).
"""

import json
import math
import os
import sys
from concurrent.futures import ThreadPoolExecutor

os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

import numpy as np

if not hasattr(np, "infty"):  # pyrender 0.1.45 still uses this numpy 1 name
    np.infty = np.inf

import pyrender  # noqa: E402
import trimesh  # noqa: E402
from PIL import Image  # noqa: E402


def look_at_pose(direction):
    """A pose whose -z points along -direction (pyrender lights shine down their -z)."""
    z = np.asarray(direction, float)
    z = z / np.linalg.norm(z)
    x = np.cross([0.0, 0.0, 1.0], z) if abs(z[2]) < 0.9 else np.cross([1.0, 0.0, 0.0], z)
    x /= np.linalg.norm(x)
    pose = np.eye(4)
    pose[:3, :3] = np.stack([x, np.cross(z, x), z], axis=1)
    return pose


def write_views(color, depth, view, spec):
    out = spec["out"]
    Image.fromarray(color).save(os.path.join(out, view["color"]), format="PNG", compress_level=6)
    if view["depth"]:
        q = np.round(depth.astype(np.float64) * spec["depth_scale"])
        q[(depth > 0) & (q < 1)] = 1  # 0 is "no data"
        Image.fromarray(q.astype(np.uint16)).save(os.path.join(out, view["depth"]), format="PNG", compress_level=6)


def main(argv):
    views_json, glb = argv[1], argv[2]
    threads = int(argv[argv.index("--write-threads") + 1]) if "--write-threads" in argv else 0
    with open(views_json) as f:
        spec = json.load(f)
    w, h = spec["width"], spec["height"]
    for v in spec["views"][:1]:
        for name in (v["color"], v["depth"]):
            if name:
                os.makedirs(os.path.dirname(os.path.join(spec["out"], name)) or spec["out"], exist_ok=True)

    scene = pyrender.Scene.from_trimesh_scene(trimesh.load(glb), bg_color=[*spec["background"], 1.0],
                                              ambient_light=[0.1, 0.1, 0.1])
    for light in spec["lights"]:
        if light["kind"] == "point":
            pose = np.eye(4)
            pose[:3, 3] = light["position"]
            scene.add(pyrender.PointLight(color=light["color"], intensity=16.0), pose=pose)
        else:
            scene.add(pyrender.DirectionalLight(color=light["color"], intensity=3.0),
                      pose=look_at_pose(light["direction"]))
    first = spec["views"][0]
    camera = pyrender.PerspectiveCamera(yfov=math.radians(first["yfov_deg"]), znear=first["znear"],
                                        zfar=first["zfar"], aspectRatio=w / h)
    camera_node = scene.add(camera, pose=np.asarray(first["pose"]))
    renderer = pyrender.OffscreenRenderer(w, h)
    pool = ThreadPoolExecutor(threads) if threads else None
    pending = []
    for view in spec["views"]:
        camera.znear, camera.zfar = view["znear"], view["zfar"]
        scene.set_pose(camera_node, np.asarray(view["pose"]))
        color, depth = renderer.render(scene)
        if pool is None:
            write_views(color, depth, view, spec)
        else:
            pending.append(pool.submit(write_views, color, depth, view, spec))
    for p in pending:
        p.result()
    if pool is not None:
        pool.shutdown()
    renderer.delete()

    if spec.get("transforms"):
        fy = 0.5 * h / math.tan(math.radians(first["yfov_deg"]) / 2)
        frames = [{"file_path": v["color"], "transform_matrix": v["pose"],
                   **({"depth_file_path": v["depth"]} if v["depth"] else {})} for v in spec["views"]]
        doc = {"camera_model": "OPENCV", "fl_x": fy, "fl_y": fy, "cx": w / 2, "cy": h / 2, "w": w, "h": h,
               "camera_angle_x": 2 * math.atan(w / (2 * fy)), "camera_angle_y": math.radians(first["yfov_deg"]),
               "integer_depth_scale": 1.0 / spec["depth_scale"], "frames": frames}
        with open(os.path.join(spec["out"], spec["transforms"]), "w") as f:
            json.dump(doc, f, indent=2)
    print(f"wrote {len(spec['views'])} views to {spec['out']}")


if __name__ == "__main__":
    main(sys.argv)

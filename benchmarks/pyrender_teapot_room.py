"""The shortest pyrender script a user would write for scenes/teapot_room.txt:
load the room's meshes from a binary glTF, add the scene file's camera and
lights, render once, write the PNG.

    python benchmarks/pyrender_teapot_room.py OUT.png [ROOM.glb]

ROOM.glb (default: teapot_room.glb next to OUT.png) is what
``python benchmarks/pyrender_prepare.py glb scenes/teapot_room.txt ROOM.glb`` writes:
the ten objects' meshes (positions, normals, triangles: 9,420), world matrices and
base colours (the diffuse colours), no camera, no lights. The camera and the two
lights are the scene file's lines, written out below; pyrender's lights are
physically based (a point light falls off with the square of the distance, the
BRDF divides by pi), so their intensities are chosen to light the room about as
brightly. 640x480 (the file's ``size``), pyrender's 4x MSAA, RGB PNG via imageio.
"""

import os
import sys

os.environ.setdefault("PYOPENGL_PLATFORM", "egl")  # headless

import imageio.v3 as iio
import numpy as np

if not hasattr(np, "infty"):  # pyrender 0.1.45 still uses this numpy 1 name
    np.infty = np.inf

import pyrender
import trimesh


def look_at(eye, center, up):
    """Camera-to-world pose (OpenGL: the camera looks down its -z)."""
    eye, center, up = (np.asarray(v, float) for v in (eye, center, up))
    z = eye - center
    z /= np.linalg.norm(z)
    x = np.cross(up, z)
    x /= np.linalg.norm(x)
    pose = np.eye(4)
    pose[:3, :3] = np.stack([x, np.cross(z, x), z], axis=1)
    pose[:3, 3] = eye
    return pose


out = sys.argv[1]
glb = sys.argv[2] if len(sys.argv) > 2 else os.path.join(os.path.dirname(os.path.abspath(out)), "teapot_room.glb")

scene = pyrender.Scene.from_trimesh_scene(trimesh.load(glb), bg_color=[0.08, 0.09, 0.12, 1.0],
                                          ambient_light=[0.1, 0.1, 0.1])
# camera 0 -4.2 2.4  0 0 0.35  0 0 1  35
scene.add(pyrender.PerspectiveCamera(yfov=np.radians(35.0), znear=0.1, zfar=99.0),
          pose=look_at([0, -4.2, 2.4], [0, 0, 0.35], [0, 0, 1]))
# light -1.2 -1.0 2.0 1   1.0 0.9 0.75 1  (a point light)
scene.add(pyrender.PointLight(color=[1.0, 0.9, 0.75], intensity=16.0), pose=look_at([-1.2, -1.0, 2.0], [0, 0, 0], [0, 0, 1]))
# light 1.0 -0.4 0.6 0    0.25 0.35 0.6 1  (directional, toward the light)
scene.add(pyrender.DirectionalLight(color=[0.25, 0.35, 0.6], intensity=3.0), pose=look_at([1.0, -0.4, 0.6], [0, 0, 0], [0, 0, 1]))

renderer = pyrender.OffscreenRenderer(640, 480)
color, _ = renderer.render(scene)
iio.imwrite(out, color)
renderer.delete()

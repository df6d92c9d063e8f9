"""pyrender's examples/example.py (its offscreen part), ported line by line:
meshes from trimesh (with vertex colours, with face colours), a point cloud, a
directional and a spot light at the camera, a perspective camera from a pose,
and one offscreen render of colour and depth. pyrender's fuze, drill, wood and
water-bottle models are not shipped here: trimesh primitives of their sizes stand
in for them. pyrender's viewer calls have no offscreen equivalent and are left out
(``renderer view`` is the viewer of scene files).

    python examples/pyrender_example.py --out docs/images/examples --size 640x480
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import trimesh

import renderer
from renderer import Camera, DirectionalLight, Material, Mesh, Node, OffscreenRenderer, Scene, SpotLight, transforms


def main(out=".", size=(640, 480)):
    rng = np.random.default_rng(0)  # pyrender's example uses np.random: seeded here so that runs agree

    # Mesh creation (pyrender.Mesh.from_trimesh -> renderer.Mesh.from_trimesh)
    fuze_trimesh = trimesh.creation.cylinder(radius=0.03, height=0.12)      # stands in for models/fuze.obj
    fuze_mesh = Mesh.from_trimesh(fuze_trimesh)
    drill_trimesh = trimesh.creation.box(extents=(0.05, 0.12, 0.15))         # for models/drill.obj
    drill_mesh = Mesh.from_trimesh(drill_trimesh)
    drill_pose = np.eye(4)
    drill_pose[0, 3] = 0.1
    drill_pose[2, 3] = -np.min(drill_trimesh.vertices[:, 2])
    wood_trimesh = trimesh.creation.box(extents=(0.6, 0.6, 0.02))            # for models/wood.obj
    wood_trimesh.apply_translation((0, 0, -0.01))
    wood_mesh = Mesh.from_trimesh(wood_trimesh)
    bottle_trimesh = trimesh.creation.capsule(height=0.16, radius=0.035)     # for models/WaterBottle.glb,
    bottle_trimesh.apply_transform(transforms.rotate((1, 0, 0), -90))        # which stands along its y axis
    bottle_mesh = Mesh.from_trimesh(bottle_trimesh)
    bottle_pose = np.array([
        [1.0, 0.0, 0.0, 0.1],
        [0.0, 0.0, -1.0, -0.16],
        [0.0, 1.0, 0.0, 0.13],
        [0.0, 0.0, 0.0, 1.0],
    ])

    # per-vertex colours (pyrender's random floats in [0, 1])
    boxv_trimesh = trimesh.creation.box(extents=0.1 * np.ones(3))
    boxv_trimesh.visual.vertex_colors = rng.uniform(size=boxv_trimesh.vertices.shape)
    boxv_mesh = Mesh.from_trimesh(boxv_trimesh, smooth=False)
    # per-face colours
    boxf_trimesh = trimesh.creation.box(extents=0.1 * np.ones(3))
    boxf_trimesh.visual.face_colors = rng.uniform(size=boxf_trimesh.faces.shape)
    boxf_mesh = Mesh.from_trimesh(boxf_trimesh, smooth=False)
    # a point cloud (pyrender.Mesh.from_points -> Scene.add_points, below)
    points = trimesh.creation.icosphere(radius=0.05).vertices
    point_colors = rng.uniform(size=points.shape)

    # Lights: pyrender's intensity / pi (the course's units; see "Colour and units" in the README)
    direc_l = DirectionalLight(color=np.ones(3), intensity=1.0)
    # (pyrender's spot of 10 cd saturates a grey surface half a metre away, there as here: 2 cd here)
    spot_l = SpotLight(color=np.ones(3), intensity=2.0 / np.pi, cutoff=np.degrees(np.pi / 6), attenuation=(0, 0, 1))

    # Camera: yfov in radians, as pyrender's PerspectiveCamera(yfov=np.pi / 3.0)
    cam = Camera.perspective(yfov=np.pi / 3.0)
    cam_pose = np.array([
        [0.0, -np.sqrt(2) / 2, np.sqrt(2) / 2, 0.5],
        [1.0, 0.0, 0.0, 0.0],
        [0.0, np.sqrt(2) / 2, np.sqrt(2) / 2, 0.4],
        [0.0, 0.0, 0.0, 1.0],
    ])

    # Scene: pyrender's ambient_light=0.02 is each material's ambient colour here
    scene = Scene(background=(0, 0, 0))
    grey = Material(ambient=(0.02, 0.02, 0.02), diffuse=(0.35, 0.35, 0.35), specular=(0.2, 0.2, 0.2), shininess=30)
    coloured = Material(ambient=(0.02, 0.02, 0.02), diffuse=(1, 1, 1))  # vertex colours replace the diffuse

    # By manually creating nodes (pyrender's translation= is a matrix here)
    fuze_node = Node(mesh=fuze_mesh, material=grey, name="fuze",
                     matrix=transforms.translate(0.1, 0.15, -np.min(fuze_trimesh.vertices[:, 2])))
    scene.add(fuze_node)                                   # scene.add_node(fuze_node)
    boxv_node = scene.add(Node(mesh=boxv_mesh, material=coloured, name="boxv",
                               matrix=transforms.translate(-0.1, 0.10, 0.05)))
    boxf_node = scene.add(Node(mesh=boxf_mesh, material=coloured, name="boxf",
                               matrix=transforms.translate(-0.1, -0.10, 0.05)))
    points_node = scene.add_points(points, colors=point_colors, size=3, shape="round", name="points",
                                   matrix=transforms.translate(0.0, -0.1, 0.2))

    # By using the add() utility function, with pyrender's pose=
    drill_node = scene.add(drill_mesh, pose=drill_pose, material=grey, name="drill")
    bottle_node = scene.add(bottle_mesh, pose=bottle_pose, material=grey, name="bottle")
    wood_node = scene.add(wood_mesh, material=Material(ambient=(0.02,) * 3, diffuse=(0.5, 0.35, 0.2)), name="wood")
    scene.add(direc_l, pose=cam_pose)
    scene.add(spot_l, pose=cam_pose)

    # Rendering offscreen from that camera
    scene.add(cam, pose=cam_pose)
    with OffscreenRenderer(*size) as r:                    # OffscreenRenderer(viewport_width=..., viewport_height=...)
        result = r.render(scene, outputs=("color", "depth", "instance"))  # color, depth = r.render(scene)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    renderer.save_png(out / "pyrender_example.png", result.color)
    nodes = [fuze_node, boxv_node, boxf_node, points_node, drill_node, bottle_node, wood_node]
    return {"scene": scene, "result": result, "camera": Camera.from_pose(cam_pose, yfov=np.pi / 3.0), "nodes": nodes}


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=".", help="folder for the picture")
    parser.add_argument("--size", default="640x480", help="WxH")
    args = parser.parse_args()
    main(args.out, tuple(int(v) for v in args.size.split("x")))

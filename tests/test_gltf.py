"""Loading model files (renderer.load, Node/Scene/Mesh.from_trimesh, the scene
file's mesh line): glTF files written here from the specification's layout, OBJ
with MTL, PLY with vertex colours, STL; what each part keeps, where the hierarchy
puts it, and one clear error per broken file. No OpenGL needed."""

from __future__ import annotations

import json

import numpy as np
import pytest

import renderer
from renderer import Material, Mesh, Node, PbrMaterial, Scene, SceneError, Texture
from renderer import transforms as T
from renderer.loaders.scene_file import load_scene

from gltf_files import Gltf, quad

CAM = "camera 0 0 5 0 0 0 0 1 0 45\n"


def two_part_file(path, ext=".glb"):
    """A gold metal quad at x = -2 and a red rough one at x = +2, in one mesh of two
    primitives... of two nodes (one per part)."""
    g = Gltf()
    p, n, uv, idx = quad(0.5)
    gold = g.material(base_color=[1.0, 0.766, 0.336, 1.0], metallic=1.0, roughness=0.3, name="gold")
    red = g.material(base_color=[0.8, 0.05, 0.05, 1.0], metallic=0.0, roughness=0.9, name="red")
    g.node(name="gold part", translation=(-2, 0, 0), mesh=g.mesh([g.primitive(p, n, uv, idx, gold)], name="a"))
    g.node(name="red part", translation=(2, 0, 0), mesh=g.mesh([g.primitive(p, n, uv, idx, red)], name="b"))
    return g.save(path / f"two{ext}")


@pytest.mark.parametrize("ext", [".glb", ".gltf"])
def test_two_parts_keep_their_own_materials_and_places(tmp_path, ext):
    root = renderer.load(two_part_file(tmp_path, ext))
    assert isinstance(root, Node) and root.name == "two"
    parts = {node.name: (node, world) for node, world in Scene([root]).traverse() if node.mesh is not None}
    assert set(parts) == {"gold part", "red part"}
    gold, world_gold = parts["gold part"]
    red, world_red = parts["red part"]
    assert isinstance(gold.material, PbrMaterial) and gold.material.name == "gold"
    assert gold.material.base_color == pytest.approx((1.0, 0.766, 0.336, 1.0))
    assert (gold.material.metallic, gold.material.roughness) == pytest.approx((1.0, 0.3))
    assert red.material.base_color == pytest.approx((0.8, 0.05, 0.05, 1.0))
    assert (red.material.metallic, red.material.roughness) == pytest.approx((0.0, 0.9))
    np.testing.assert_allclose(world_gold, T.translate(-2, 0, 0))
    np.testing.assert_allclose(world_red, T.translate(2, 0, 0))


def test_node_hierarchy_matrices_and_names(tmp_path):
    g = Gltf()
    p, n, uv, idx = quad(0.25)
    m = g.mesh([g.primitive(p, n, uv, idx, g.material(base_color=[0, 1, 0, 1]))])
    grandchild = g.node(root=False, name="leaf", mesh=m, scale=(2, 2, 2))
    child = g.node(root=False, name="arm", translation=(2, 0, 0), children=[grandchild])
    # 90 degrees about z, as a quaternion (x, y, z, w), then a column-major matrix node above it
    rotated = g.node(root=False, name="turn", rotation=(0, 0, np.sin(np.pi / 4), np.cos(np.pi / 4)), children=[child])
    lift = T.translate(0, 0, 1)
    g.node(name="lift", matrix=lift.T.reshape(-1).tolist(), children=[rotated])
    root = renderer.load(g.save(tmp_path / "tree.gltf"))
    (lift_node,) = root.children
    assert [lift_node.name, lift_node.children[0].name, lift_node.children[0].children[0].name] == ["lift", "turn", "arm"]
    (leaf, world), = [(nd, w) for nd, w in Scene([root]).traverse() if nd.mesh is not None]
    assert leaf.name == "leaf"
    expected = lift @ T.rotate((0, 0, 1), 90) @ T.translate(2, 0, 0) @ T.scale(2, 2, 2)
    np.testing.assert_allclose(world, expected, atol=1e-12)
    # the part's centre lands where the file says: (2, 0, 0) turned to (0, 2, 0), lifted by 1
    np.testing.assert_allclose((world @ [0, 0, 0, 1])[:3], [0, 2, 1], atol=1e-12)
    np.testing.assert_allclose((world @ [0.25, 0, 0, 1])[:3], [0, 2.5, 1], atol=1e-12)


def test_cameras_and_punctual_lights(tmp_path):
    g = Gltf()
    p, n, uv, idx = quad()
    g.node(mesh=g.mesh([g.primitive(p, n, uv, idx)]))
    g.doc["cameras"] = [{"type": "perspective", "perspective": {"yfov": 0.5, "znear": 0.2, "zfar": 50}}]
    g.doc["extensions"] = {"KHR_lights_punctual": {"lights": [
        {"type": "directional", "color": [1, 0.5, 0.25], "intensity": 3.0},
        {"type": "spot", "intensity": 2.0, "spot": {"outerConeAngle": 0.5}}]}}
    g.node(name="cam", camera=0, translation=(0, 0, 5))
    g.node(name="sun", rotation=(-np.sin(np.pi / 8), 0, 0, np.cos(np.pi / 8)),  # -45 degrees about x
           extensions={"KHR_lights_punctual": {"light": 0}})
    g.node(name="spot", translation=(0, 2, 0), extensions={"KHR_lights_punctual": {"light": 1}})
    scene = Scene([renderer.load(g.save(tmp_path / "lit.gltf"))])
    _, lights, cameras = scene.collect()
    (camera, world), = cameras
    assert camera.fovy == pytest.approx(np.degrees(0.5)) and (camera.near, camera.far) == (0.2, 50)
    np.testing.assert_allclose(world, T.translate(0, 0, 5))
    sun, spot = lights
    # a directional light shines down its node's -z: toward the light is +z, turned -45 degrees about x
    np.testing.assert_allclose(sun.world_homogeneous(), [0, np.sqrt(0.5), np.sqrt(0.5), 0], atol=1e-9)
    assert sun.light.radiance == pytest.approx((3 / np.pi, 1.5 / np.pi, 0.75 / np.pi))
    assert spot.light.cutoff == pytest.approx(np.degrees(0.5)) and spot.light.attenuation == (0, 0, 1)
    np.testing.assert_allclose(spot.world_homogeneous(), [0, 2, 0, 1])


def test_primitives_of_one_mesh_become_child_nodes(tmp_path):
    g = Gltf()
    p, n, uv, idx = quad()
    a, b = g.material(base_color=[1, 0, 0, 1]), g.material(base_color=[0, 0, 1, 1])
    g.node(name="both", mesh=g.mesh([g.primitive(p, n, uv, idx, a), g.primitive(p, n, uv, idx, b)], name="m"))
    (node,) = renderer.load(g.save(tmp_path / "p.glb")).children
    assert node.mesh is None and [c.mesh.name for c in node.children] == ["m/0", "m/1"]
    assert [c.material.base_color[:3] for c in node.children] == [(1, 0, 0), (0, 0, 1)]


def test_texture_coordinates_samplers_and_material_details(tmp_path):
    g = Gltf()
    p, n, uv, idx = quad()
    pixels = np.zeros((2, 4, 4), np.uint8)
    pixels[0, 0] = (255, 0, 0, 255)  # the image's top-left texel
    tex = g.texture(pixels, sampler={"wrapS": 33648, "wrapT": 33071, "magFilter": 9728, "minFilter": 9728})
    mat = g.material(base_color_texture=tex, normalTexture={"index": tex, "scale": 0.5},
                     occlusionTexture={"index": tex, "strength": 0.25}, emissiveFactor=[1, 0.5, 0.25],
                     extensions={"KHR_materials_emissive_strength": {"emissiveStrength": 4.0}},
                     alphaMode="MASK", alphaCutoff=0.3, doubleSided=True)
    g.node(mesh=g.mesh([g.primitive(p, n, uv, idx, mat)]))
    (node,) = renderer.load(g.save(tmp_path / "t.gltf")).children
    m = node.material
    base = m.base_color_texture.texture
    assert (base.wrap_s, base.wrap_t, base.filter, base.srgb) == ("mirrored-repeat", "clamp-to-edge", "nearest", True)
    assert m.normal_texture.texture.srgb is False and m.normal_scale == 0.5 and m.occlusion_strength == 0.25
    assert m.emissive == pytest.approx((4.0, 2.0, 1.0))
    assert (m.alpha_mode, m.alpha_cutoff, m.double_sided) == ("mask", 0.3, True)
    np.testing.assert_array_equal(base.image[0, 0], (255, 0, 0, 255))
    # glTF's (0, 0) is the image's top-left; the renderer's texture coordinates have it at v = 1
    mesh = node.mesh
    corner = np.argmin(mesh.positions[:, 0] - mesh.positions[:, 1])  # (-1, +1): glTF uv (0, 0)
    np.testing.assert_allclose(mesh.texcoords[corner], [0, 1])
    # tangents generated for the normal map: along +u (+x here), right-handed
    np.testing.assert_allclose(mesh.tangents, [[1, 0, 0, 1]] * 4, atol=1e-6)


def test_default_material_and_flat_normals_without_normal_attribute(tmp_path):
    g = Gltf()
    g.node(mesh=g.mesh([g.primitive([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], indices=[0, 1, 3, 1, 2, 3])]))
    (node,) = renderer.load(g.save(tmp_path / "d.glb")).children
    m = node.material
    assert (m.base_color, m.metallic, m.roughness, m.alpha_mode) == ((1, 1, 1, 1), 1.0, 1.0, "opaque")
    tri = node.mesh.triangles()
    assert len(tri) == 2 and node.mesh.vertex_count == 6  # one vertex per corner: flat
    np.testing.assert_allclose(node.mesh.normals[:3], [[0, -1, 0]] * 3, atol=1e-6)
    np.testing.assert_allclose(node.mesh.normals[3:], [[1, 1, 1] / np.sqrt(3)] * 3, atol=1e-6)


def test_file_tangents_are_kept(tmp_path):
    g = Gltf()
    p, n, uv, idx = quad()
    tex = g.texture(np.full((1, 1, 3), 128, np.uint8))
    mat = g.material(normalTexture={"index": tex})
    g.node(mesh=g.mesh([g.primitive(p, n, uv, idx, mat, tangents=[[0, 1, 0, -1]] * 4)]))
    (node,) = renderer.load(g.save(tmp_path / "tan.glb")).children
    np.testing.assert_allclose(node.mesh.tangents, [[0, 1, 0, -1]] * 4)


# ------------------------------------------------------------------------------------
# trimesh formats


def test_obj_with_mtl_keeps_kd_ks_ns_and_map_kd_per_part(tmp_path):
    from PIL import Image

    Image.fromarray(np.full((2, 2, 3), 200, np.uint8)).save(tmp_path / "wood.png")
    (tmp_path / "a.mtl").write_text("newmtl red\nKd 0.8 0.1 0.1\nKs 0.5 0.4 0.3\nNs 40\n"
                                    "newmtl wood\nKd 1 1 1\nmap_Kd wood.png\n")
    (tmp_path / "a.obj").write_text("mtllib a.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nv 3 0 0\nv 2 1 0\n"
                                    "vt 0 0\nvt 1 0\nvt 0 1\nusemtl red\nf 1 2 3\nusemtl wood\nf 4/1 5/2 6/3\n")
    root = renderer.load(tmp_path / "a.obj")
    parts = {n.material.name: n for n, _ in Scene([root]).traverse() if n.mesh is not None}
    assert set(parts) == {"red", "wood"}
    red, wood = parts["red"].material, parts["wood"].material
    assert isinstance(red, Material)
    assert (red.diffuse, red.specular, red.shininess, red.texture) == ((0.8, 0.1, 0.1), (0.5, 0.4, 0.3), 40.0, None)
    assert isinstance(wood.texture, Texture) and wood.texture.image[0, 0].tolist()[:3] == [200, 200, 200]
    assert parts["wood"].mesh.positions[:, 0].min() == 2  # each part keeps its own geometry


def test_ply_vertex_colours_and_stl(tmp_path):
    import trimesh

    box = trimesh.creation.box()
    box.visual.vertex_colors = np.tile([255, 0, 0, 128], (len(box.vertices), 1)).astype(np.uint8)
    box.export(tmp_path / "c.ply")
    box.export(tmp_path / "c.stl")
    ply = renderer.load(tmp_path / "c.ply")
    np.testing.assert_allclose(ply.mesh.colors, [[1, 0, 0, 128 / 255]] * len(ply.mesh.colors), atol=1e-6)
    grey = Material(diffuse=(0.3, 0.3, 0.3))
    stl = renderer.load(tmp_path / "c.stl", material=grey)
    assert stl.material is grey and len(stl.mesh.triangles()) == 12 and stl.mesh.colors is None


def test_from_trimesh(tmp_path):
    import trimesh

    sphere = trimesh.creation.icosphere(subdivisions=1)
    mesh = Mesh.from_trimesh(sphere)
    assert mesh.vertex_count == len(sphere.vertices) and len(mesh.triangles()) == len(sphere.faces)
    np.testing.assert_allclose(np.linalg.norm(mesh.normals, axis=1), 1, atol=1e-6)
    s = trimesh.Scene()
    s.add_geometry(sphere, node_name="ball", transform=T.translate(0, 3, 0))
    scene = Scene.from_trimesh(s, background=(0, 0, 0, 0))
    assert scene.background_alpha == 0
    (node, world), = [(n, w) for n, w in scene.traverse() if n.mesh is not None]
    assert node.name == "ball"
    np.testing.assert_allclose(world, T.translate(0, 3, 0))
    # a glTF file read by trimesh: what trimesh keeps of the material comes across
    s2 = trimesh.load(two_part_file(tmp_path))
    materials = sorted((n.material.name, n.material.metallic) for n, _ in Scene.from_trimesh(s2).traverse()
                       if n.mesh is not None)
    assert materials == [("gold", 1.0), ("red", 0.0)]


# ------------------------------------------------------------------------------------
# the scene file's mesh line


def test_scene_file_mesh_line_keeps_parts_apart(tmp_path):
    two_part_file(tmp_path)
    (tmp_path / "s.txt").write_text(CAM + "translate 0 1 0\ndiffuse 0 1 0\nambient 0.1 0.1 0.1\n"
                                    "mesh two.glb\nmesh two.glb\n")
    scene = load_scene(tmp_path / "s.txt")
    parts = [(n, w) for n, w in scene.traverse() if n.mesh is not None]
    assert len(parts) == 4
    by_name = {}
    for n, w in parts:
        by_name.setdefault(n.name, []).append((n, w))
    (g1, w1), (g2, _) = by_name["gold part"]
    assert g1.mesh is g2.mesh and g1.material is g2.material  # loaded once, placed twice
    np.testing.assert_allclose(w1, T.translate(0, 1, 0) @ T.translate(-2, 0, 0))
    assert by_name["red part"][0][0].material.base_color[:3] == pytest.approx((0.8, 0.05, 0.05))
    assert g1.material.ambient == (0.1, 0.1, 0.1)  # the scene file's ambient light, on the file's own material


def test_scene_file_background_alpha(tmp_path):
    scene = renderer.parse_scene(CAM + "background 0.2 0.3 0.4 0\ncube 1\n")
    assert scene.background == (0.2, 0.3, 0.4) and scene.background_alpha == 0.0
    assert renderer.parse_scene(CAM + "background 0.2 0.3 0.4\ncube 1\n").background_alpha == 1.0
    with pytest.raises(SceneError, match=r"<string>:2: background: alpha must be in \[0, 1\], got 2"):
        renderer.parse_scene(CAM + "background 0.2 0.3 0.4 2\ncube 1\n")


# ------------------------------------------------------------------------------------
# errors: one clear message naming the file


def broken(tmp_path, name, change):
    g = Gltf()
    p, n, uv, idx = quad()
    g.node(mesh=g.mesh([g.primitive(p, n, uv, idx, g.material())]))
    path = g.save(tmp_path / name)
    doc = json.loads(path.read_text())
    change(doc)
    path.write_text(json.dumps(doc))
    return path


BROKEN = {
    "index out of range": (lambda d: d["accessors"][-1].update(count=99), "runs past the end"),
    "no position": (lambda d: d["meshes"][0]["primitives"][0]["attributes"].pop("POSITION"), "no POSITION"),
    "missing buffer file": (lambda d: d["buffers"][0].update(uri="nowhere.bin"), "file not found"),
    "missing image": (lambda d: d.update(images=[{"uri": "missing.png"}], textures=[{"source": 0}],
                                         materials=[{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}]),
                      "image 0 (missing.png): file not found"),
    "bad material": (lambda d: d["materials"][0].update(alphaMode="SOMETIMES"), "unknown alphaMode"),
    "bad reference": (lambda d: d["meshes"][0]["primitives"][0].update(material=7), "material 7 does not exist"),
    "version 1": (lambda d: d["asset"].update(version="1.0"), "version 1.0 is not supported"),
    "node cycle": (lambda d: d["nodes"][0].update(children=[0]), "cycle"),
    "required extension": (lambda d: d.update(extensionsRequired=["KHR_draco_mesh_compression"]),
                           "requires glTF extension KHR_draco_mesh_compression"),
}


@pytest.mark.parametrize("case", sorted(BROKEN))
def test_broken_gltf_files_raise_one_clear_error(tmp_path, case):
    change, words = BROKEN[case]
    path = broken(tmp_path, "bad.gltf", change)
    with pytest.raises(SceneError) as info:
        renderer.load(path)
    assert str(info.value).startswith(f"{path}: ") and words in str(info.value)


def test_not_gltf_at_all(tmp_path):
    for name, data in (("junk.gltf", b"{not json"), ("junk.glb", b"glTF\x02\x00\x00\x00\x10"),
                       ("empty.gltf", b"")):
        (tmp_path / name).write_bytes(data)
        with pytest.raises(SceneError, match=f"{name}: "):
            renderer.load(tmp_path / name)
    with pytest.raises(SceneError, match="file not found"):
        renderer.load(tmp_path / "absent.glb")


def test_obj_with_missing_material_library_or_texture(tmp_path):
    obj = tmp_path / "a.obj"
    obj.write_text("mtllib a.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl wood\nf 1 2 3\n")
    with pytest.raises(SceneError, match=r"a.obj: material library not found: .*a.mtl"):
        renderer.load(obj)
    (tmp_path / "a.mtl").write_text("newmtl wood\nKd 1 1 1\nmap_Kd -s 1 1 1 wood.png\n")
    with pytest.raises(SceneError, match=r"a.obj: texture image not found: .*wood.png \(map_Kd in a.mtl\)"):
        renderer.load(obj)


def test_cli_reports_a_broken_model_in_one_line(tmp_path, capsys):
    from renderer.cli import main

    broken(tmp_path, "bad.gltf", BROKEN["missing image"][0])
    (tmp_path / "s.txt").write_text(CAM + "mesh bad.gltf\n")
    assert main(["render", str(tmp_path / "s.txt"), "-o", str(tmp_path / "out.png")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"renderer: error: {tmp_path / 's.txt'}:2: mesh: ")
    assert "missing.png" in err[0] and not (tmp_path / "out.png").exists()


@pytest.mark.parametrize("kwargs,kind,words", [
    (dict(metallic=1.5), ValueError, "metallic must be in [0, 1]"),
    (dict(roughness="rough"), ValueError, "roughness must be a number in [0, 1]"),
    (dict(base_color=(1, 1)), ValueError, "base_color must be 3 or 4 numbers"),
    (dict(base_color=(1, 1, 1, 2)), ValueError, "alpha at most 1"),
    (dict(alpha_mode="sometimes"), ValueError, "alpha_mode must be one of opaque, mask, blend"),
    (dict(normal_texture="bumps.png"), TypeError, "normal_texture must be a renderer.Texture"),
    (dict(double_sided="yes"), TypeError, "double_sided must be True, False or None"),
    (dict(point_size=0), ValueError, "point_size must be a positive number of pixels"),
])
def test_pbr_material_checks_its_arguments(kwargs, kind, words):
    from renderer import RendererError

    with pytest.raises(kind) as info:
        PbrMaterial(**kwargs)
    assert isinstance(info.value, RendererError) and words in str(info.value)
    with pytest.raises(ValueError, match="texcoord must be 0 or 1"):
        renderer.TextureInput(Texture(np.zeros((2, 2, 3), np.uint8)), texcoord=2)

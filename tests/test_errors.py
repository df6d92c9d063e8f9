"""The error contract: every error a user can cause through the Python API is a
RendererError, raised by the call that receives the bad value, with a message that
names the argument. (The scene-file reader's errors are tested in test_scene_file.)"""

from __future__ import annotations

import numpy as np
import pytest

import renderer
from renderer import (Camera, DirectionalLight, Material, MatrixStack, Mesh, Node, PointLight, RendererError, Scene,
                      SpotLight, Texture, shapes, transforms)
from renderer.errors import ArgumentError, ArgumentTypeError

# (call, the built-in type it must also be, a word the message must contain)
BAD_CALLS = {
    "light colour word": (lambda: PointLight(color="white"), ValueError, "color"),
    "light colour count": (lambda: PointLight(color=(1, 1)), ValueError, "color"),
    "light position NaN": (lambda: PointLight(position=(0, float("nan"), 0)), ValueError, "position"),
    "attenuation all zero": (lambda: PointLight(attenuation=(0, 0, 0)), ValueError, "attenuation"),
    "attenuation word": (lambda: PointLight(attenuation="none"), ValueError, "attenuation"),
    "directional zero": (lambda: DirectionalLight(direction=(0, 0, 0)), ValueError, "direction"),
    "spot cutoff word": (lambda: SpotLight(cutoff="wide"), ValueError, "cutoff"),
    "spot cutoff range": (lambda: SpotLight(cutoff=120), ValueError, "cutoff"),
    "spot exponent": (lambda: SpotLight(exponent=200), ValueError, "exponent"),
    "material ambient word": (lambda: Material(ambient="grey"), ValueError, "ambient"),
    "material negative": (lambda: Material(diffuse=(-1, 0, 0)), ValueError, "diffuse"),
    "material shininess word": (lambda: Material(shininess="shiny"), ValueError, "shininess"),
    "material shading": (lambda: Material(shading="smooth"), ValueError, "shading"),
    "material illumination": (lambda: Material(illumination="pbr"), ValueError, "illumination"),
    "material roughness": (lambda: Material(roughness=0), ValueError, "roughness"),
    "material texture type": (lambda: Material(texture="wood.png"), TypeError, "texture"),
    "material uv_scale": (lambda: Material(uv_scale=(1, 0)), ValueError, "uv_scale"),
    "camera kind": (lambda: Camera("fisheye"), ValueError, "kind"),
    "camera fovy": (lambda: Camera.perspective(fovy=180), ValueError, "fovy"),
    "camera near zero": (lambda: Camera.perspective(near=0), ValueError, "near"),
    "camera far before near": (lambda: Camera.perspective(near=10, far=1), ValueError, "far"),
    "camera aspect": (lambda: Camera.perspective(aspect=-1), ValueError, "aspect"),
    "camera view shape": (lambda: Camera().set_view(np.eye(3)), ValueError, "view"),
    "intrinsics fx": (lambda: Camera.from_intrinsics(0, 1, 0, 0, 10, 10), ValueError, "fx"),
    "node mesh type": (lambda: Node(mesh="teapot"), TypeError, "mesh"),
    "node material type": (lambda: Node(mesh=shapes.cube(), material=(1, 0, 0)), TypeError, "material"),
    "node light type": (lambda: Node(light="sun"), TypeError, "light"),
    "node matrix shape": (lambda: Node(matrix=np.eye(3)), ValueError, "matrix"),
    "node matrix words": (lambda: Node(matrix="identity"), ValueError, "matrix"),
    "node child type": (lambda: Node().add("child"), TypeError, "child"),
    "scene add type": (lambda: Scene().add(42), TypeError, "Scene".lower()),
    "scene background": (lambda: Scene(background="blue"), ValueError, "background"),
    "scene camera type": (lambda: Scene(camera=np.eye(4)), TypeError, "camera"),
    "mesh positions": (lambda: Mesh(np.zeros((3, 2))), ValueError, "position"),
    "texture filter": (lambda: Texture(np.zeros((2, 2, 3), np.uint8), filter="bicubic"), ValueError, "filter"),
    "rotate zero axis": (lambda: transforms.rotate((0, 0, 0), 10), ValueError, "axis"),
    "translate word": (lambda: transforms.look_at("eye", (0, 0, 0), (0, 1, 0)), ValueError, "eye"),
    "matrix stack pop": (lambda: MatrixStack().pop(), IndexError, "pop"),
    "matrix stack mult": (lambda: MatrixStack().mult("m"), ValueError, "matrix"),
    "teapot size": (lambda: shapes.teapot(-1), ValueError, "size"),
}


@pytest.mark.parametrize("case", sorted(BAD_CALLS))
def test_bad_values_raise_renderer_errors_naming_the_argument(case):
    call, builtin, word = BAD_CALLS[case]
    with pytest.raises(RendererError) as info:
        call()
    assert isinstance(info.value, builtin), f"{type(info.value).__name__} is not also a {builtin.__name__}"
    assert word.lower() in str(info.value).lower(), str(info.value)


def test_every_error_type_lives_in_errors_and_is_exported():
    import renderer.errors as errors

    for name in ("MeshError", "TextureError", "MatrixStackError", "SizeError", "SceneError", "ShaderError",
                 "GLUnavailableError", "ArgumentError", "ArgumentTypeError"):
        cls = getattr(errors, name)
        assert issubclass(cls, RendererError)
        assert cls.__module__ == "renderer.errors"
        assert getattr(renderer, name) is cls


def test_render_with_a_matrix_for_a_camera_says_what_to_pass(make_renderer):
    scene = Scene()
    scene.add(shapes.cube(), material=Material(diffuse=(1, 1, 1)))
    r = make_renderer(8, 8)
    with pytest.raises(ArgumentTypeError, match="camera must be a renderer.Camera") as info:
        r.render(scene, np.eye(4))
    assert "set_view" in str(info.value)
    with pytest.raises(ArgumentTypeError, match="scene must be a renderer.Scene"):
        r.render("scene.txt", Camera())
    with pytest.raises(ArgumentError, match="object_transform"):
        r.render(scene, Camera().look_at((0, 0, 5), (0, 0, 0), (0, 1, 0)), object_transform=np.eye(3))
    with pytest.raises(ArgumentError, match="shading"):
        r.render(scene, Camera().look_at((0, 0, 5), (0, 0, 0), (0, 1, 0)), shading="smooth")


def test_stereo_arguments_are_renderer_errors():
    from renderer.render.stereo import StereoCamera, compose

    cam = Camera.perspective().look_at((0, 0, 5), (0, 0, 0), (0, 1, 0))
    with pytest.raises(ArgumentError, match="interocular"):
        StereoCamera(cam, -1, 5)
    with pytest.raises(ArgumentError, match="convergence"):
        StereoCamera(cam, 0.1, 0)
    with pytest.raises(ArgumentError, match="stereo mode"):
        compose(np.zeros((2, 2, 3)), np.zeros((2, 2, 3)), "top-bottom")


@pytest.mark.parametrize("pile, tri, count", [("vertextex 0 0 0 0 0\nvertextex 1 0 0 1 0\n", "tritex", 2),
                                              ("", "tritex", 0), ("", "trinormaltex", 0)])
def test_textured_triangle_index_errors_name_the_pile(pile, tri, count):
    from renderer.errors import SceneError
    from renderer.loaders.scene_file import parse_scene

    text = "camera 0 0 5 0 0 0 0 1 0 45\n" + pile + f"{tri} 0 1 5\n"
    with pytest.raises(SceneError) as info:
        parse_scene(text, "t.txt")
    pile_name = "vertextex" if tri == "tritex" else "vertexnormaltex"
    assert info.value.line == text.count("\n")
    assert f"index {5 if count else 0} is out of range" in str(info.value)
    assert f"the {pile_name} pile has {count}" in str(info.value), str(info.value)

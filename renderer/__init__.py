"""A renderer for the classic programmable OpenGL pipeline of the CSE167x course.

The pure-math parts (``transforms``, ``MatrixStack``, meshes, shapes, materials,
lights, cameras, the scene graph and the scene-file reader) need no OpenGL;
:class:`OffscreenRenderer` is the one thing that creates a context. The layers
(``math``, ``io``, ``scene``, ``loaders``, ``controls``, ``gl``, ``render``,
``viewer``, ``web``, ``cli``) are described in ``docs/architecture.md``.
"""

from __future__ import annotations

from .errors import (ArgumentError, ArgumentTypeError, BudgetError, FileAccessError, ForkError, GLUnavailableError,
                     MatrixStackError, MeshError, MeshFileError, OutputError, RendererError, RendererWarning,
                     RenderTimeout, SceneBudgetError, SceneError, ShaderError, SizeBudgetError, SizeError,
                     TextureError)
from .math import transforms
from .math.matrix_stack import MatrixStack
from .scene import shapes
from .scene.budgets import Budgets
from .scene.camera import Camera
from .scene.environment import Environment
from .scene.graph import Node, Scene
from .scene.light import MAX_LIGHTS, DirectionalLight, PointLight, SpotLight
from .scene.material import Material
from .scene.mesh import Mesh
from .scene.pbr_material import PbrMaterial, TextureInput
from .scene.program import Program
from .scene.render_texture import RenderTexture
from .scene.texture import Texture, checkerboard

__version__ = "0.1.0"

# Loaded on first use, so that ``import renderer`` stays cheap and needs no OpenGL:
# name -> (module, attribute; None for the module itself).
_LAZY = {
    "load": ("renderer.loaders.meshes", "load"),
    "load_scene": ("renderer.loaders.scene_file", "load_scene"),
    "parse_scene": ("renderer.loaders.scene_file", "parse_scene"),
    "OffscreenRenderer": ("renderer.render.offscreen", "OffscreenRenderer"),
    "RenderOptions": ("renderer.render.options", "RenderOptions"),
    "save_png": ("renderer.io.images", "save_png"),
    "save_depth_png": ("renderer.io.images", "save_depth_png"),
    "PngWriter": ("renderer.io.png_writer", "PngWriter"),
    "RenderResult": ("renderer.render.outputs", "RenderResult"),
    "show": ("renderer.io.visualize", "show"),
    "Picture": ("renderer.io.visualize", "Picture"),
    "stereo": ("renderer.render.stereo", None),
    "png_writer": ("renderer.io.png_writer", None),
    "post": ("renderer.render.post", None),
    "ToneMap": ("renderer.render.post", "ToneMap"),
    "FXAA": ("renderer.render.post", "FXAA"),
    "Outline": ("renderer.render.post", "Outline"),
    "Blur": ("renderer.render.post", "Blur"),
    "UserPass": ("renderer.render.post", "UserPass"),
    "render_many": ("renderer.render.batch", "render_many"),
    "camera_paths": ("renderer.scene.camera_paths", None),
    "Orbit": ("renderer.scene.camera_paths", "Orbit"),
    "KeyframePath": ("renderer.scene.camera_paths", "KeyframePath"),
    "RandomViews": ("renderer.scene.camera_paths", "RandomViews"),
    "VideoWriter": ("renderer.io.video", "VideoWriter"),
    "Widget": ("renderer.web.widget", "Widget"),
    "ViewServer": ("renderer.web.server", "ViewServer"),
}

__all__ = [
    "ArgumentError", "ArgumentTypeError", "BudgetError", "Budgets", "Camera", "DirectionalLight", "Environment",
    "FileAccessError", "ForkError", "GLUnavailableError", "MAX_LIGHTS", "Material", "MatrixStack", "MatrixStackError",
    "Mesh", "MeshError", "MeshFileError", "Node", "OutputError", "PbrMaterial", "PointLight", "Program",
    "RenderTexture", "RenderTimeout", "RendererError", "RendererWarning", "Scene", "SceneBudgetError", "SceneError",
    "ShaderError", "SizeBudgetError", "SizeError", "SpotLight", "Texture", "TextureError", "TextureInput", "checkerboard",
    "example_shader", "shapes", "transforms", *_LAZY,
]


def example_shader(name: str):
    """The path of one of the example shaders shipped with the package
    (``shaders/examples/``, e.g. ``"toon.frag"``), from any folder and in an
    installed package alike: ``Program.from_files(fragment=renderer.example_shader("toon.frag"))``.
    An unknown name is an :class:`ArgumentError` that lists the examples."""
    from pathlib import Path

    here = Path(__file__).resolve().parent
    for folder in (here.parent / "shaders" / "examples", here / "shaders" / "examples"):  # checkout, installed
        if folder.is_dir():
            break
    else:
        raise ArgumentError(f"the example shaders are missing (looked in {here.parent / 'shaders'} and "
                            f"{here / 'shaders'}); reinstall the package")
    names = sorted(p.name for p in folder.iterdir() if p.is_file())
    if not isinstance(name, str) or name not in names:
        raise ArgumentError(f"example_shader: no example {name!r}; the examples are {', '.join(names)}")
    return folder / name


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        module, attr = _LAZY[name]
        value = importlib.import_module(module)
        if attr is not None:
            value = getattr(value, attr)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'renderer' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_LAZY))

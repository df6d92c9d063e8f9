"""A renderer for the classic programmable OpenGL pipeline of the CSE167x course.

The pure-math parts (``transforms``, ``MatrixStack``, meshes, shapes, materials,
lights, cameras, the scene graph and the scene-file reader) need no OpenGL;
:class:`OffscreenRenderer` is the one thing that creates a context.
"""

from __future__ import annotations

from . import shapes, transforms
from .camera import Camera
from .errors import GLUnavailableError, RendererError, SceneError, ShaderError, SizeError
from .light import MAX_LIGHTS, DirectionalLight, PointLight, SpotLight
from .material import Material
from .matrix_stack import MatrixStack, MatrixStackError
from .mesh import Mesh, MeshError
from .scene import Node, Scene
from .texture import Texture, TextureError, checkerboard

__version__ = "0.1.0"

_LAZY = {
    "load_scene": ("renderer.scene_file", "load_scene"),
    "parse_scene": ("renderer.scene_file", "parse_scene"),
    "OffscreenRenderer": ("renderer.offscreen", "OffscreenRenderer"),
    "save_png": ("renderer.image_io", "save_png"),
    "save_depth_png": ("renderer.image_io", "save_depth_png"),
}

__all__ = [
    "Camera", "DirectionalLight", "GLUnavailableError", "MAX_LIGHTS", "Material", "MatrixStack",
    "MatrixStackError", "Mesh", "MeshError", "Node", "PointLight", "RendererError", "Scene",
    "SceneError", "ShaderError", "SizeError", "SpotLight", "Texture", "TextureError", "checkerboard", "shapes",
    "transforms", *_LAZY,
]


def __getattr__(name: str):
    # The scene-file reader and the GL renderer load on first use, so that
    # ``import renderer`` stays cheap and needs no OpenGL.
    if name in _LAZY:
        import importlib

        module, attr = _LAZY[name]
        value = getattr(importlib.import_module(module), attr)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'renderer' has no attribute {name!r}")

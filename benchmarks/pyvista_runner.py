"""PyVista's (VTK's) side of the benchmark: the same scene arrays
(``floor.scene_arrays``) drawn with ``pyvista.Plotter(off_screen=True)``. Run under
the interpreter that has pyvista (``--pyvista-python`` of run.py).

How it is set up, as a competent PyVista user would for the same picture:

- Off screen through EGL: ``VTK_DEFAULT_OPENGL_WINDOW=vtkEGLRenderWindow`` (the ``vtk``
  wheel from PyPI has EGL built in; without the variable it first tries X, warns
  "bad X server connection" and then falls back to EGL itself).
- 4x MSAA (``enable_anti_aliasing("msaa", multi_samples=4)``; PyVista's theme default
  is 8).
- No light kit (``lighting="none"``); the workload's lights as VTK scene lights: point
  lights positional, with a cone of 180 degrees (not spots) and the same constant /
  linear / quadratic attenuation; directional lights shining from ``position`` toward
  the origin. Intensity 1, the light's colour for diffuse and specular.
- VTK's own Phong material (per-fragment, ``interpolation="phong"``) with the object's
  ambient (+ emission), diffuse, specular colours and specular power, each
  coefficient 1; the meshes' own normals (no ``compute_normals``).
- Back faces culled for closed meshes (``prop.culling = "back"``), open ones drawn
  two-sided (VTK's two-sided lighting, its default).
- The same camera: position, focal point and view-up from the view matrix, the
  vertical field of view, and the workload's near/far as the clipping range (VTK's
  automatic clipping range is not used: ``camera_set`` is true and the interactor
  never runs).
- Objects that share a mesh (W6) share one ``pyvista.PolyData`` and one
  ``vtkPolyDataMapper`` (one set of buffers), each with its own actor (matrix) and
  property (colour); the others each have their own mesh and mapper. The PolyData
  are built before the clock starts (:func:`build_meshes`), as pyrender's scene is;
  the plotter, actors and lights (and VTK's GL context, at the first render) count
  in the time to first frame.
- Textures (W4): ``pyvista.Texture`` with mipmaps, linear filtering and repeat.

Per frame: ``plotter.render()`` then the resolved colour read back from the front
buffer (what ``plotter.image`` reads, without the ``vtkWindowToImageFilter``) into
an (H, W, 4) uint8 numpy array, top row first.
"""

from __future__ import annotations

import os

os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")

import numpy as np  # noqa: E402
import pyvista as pv  # noqa: E402
from vtkmodules.util.numpy_support import vtk_to_numpy  # noqa: E402
from vtkmodules.vtkCommonCore import vtkUnsignedCharArray  # noqa: E402
from vtkmodules.vtkRenderingCore import vtkPolyDataMapper  # noqa: E402

pv.OFF_SCREEN = True


def import_check() -> str:
    import vtk

    return f"{pv.__version__} (VTK {vtk.vtkVersion.GetVTKVersion()})"


def _polydata(o: dict) -> pv.PolyData:
    mesh = pv.PolyData.from_regular_faces(o["positions"], o["indices"].reshape(-1, 3).astype(np.int64))
    mesh.point_data["Normals"] = o["normals"]
    mesh.point_data.active_normals_name = "Normals"
    if o["texture"] is not None and o["texcoords"] is not None:
        mesh.active_texture_coordinates = o["texcoords"]
    return mesh


def build_meshes(arrays: dict) -> list:
    """One ``pyvista.PolyData`` per object, objects that share a mesh (``mesh_key``) and
    no texture sharing one: the scene's meshes, built before the clock starts (as
    pyrender's scene is)."""
    meshes, by_key = [], {}
    for o in arrays["objects"]:
        key = o.get("mesh_key", id(o))
        if o["texture"] is None and key in by_key:
            meshes.append(by_key[key])
            continue
        mesh = _polydata(o)
        if o["texture"] is None:
            by_key[key] = mesh
        meshes.append(mesh)
    return meshes


def _light(l: dict) -> pv.Light:
    light = pv.Light(color=l["color"], intensity=1.0, light_type="scene light")
    if l["directional"]:
        light.positional = False
        light.position = tuple(l["position"])  # toward the light: it shines from there to the origin
        light.focal_point = (0.0, 0.0, 0.0)
    else:
        light.positional = True
        light.position = tuple(l["position"])
        light.cone_angle = 180.0  # a point light, not a spot
        light.attenuation_values = tuple(l["attenuation"])
    return light


class PyvistaRenderer:
    """The same interface as floor.FloorRenderer: render() -> (H, W, 4) uint8."""

    def __init__(self, arrays: dict, width: int, height: int, samples: int = 4, meshes: list | None = None):
        self.width, self.height = width, height
        meshes = build_meshes(arrays) if meshes is None else meshes
        p = self.plotter = pv.Plotter(off_screen=True, window_size=(width, height), lighting="none")
        if samples > 1:
            p.enable_anti_aliasing("msaa", multi_samples=samples)
        else:
            p.disable_anti_aliasing()
        p.set_background(arrays["background"])
        p.renderer.SetBackgroundAlpha(1.0)  # opaque, as the other variants' images

        mappers: dict = {}  # one mapper (one set of GL buffers) per distinct mesh
        for o, mesh in zip(arrays["objects"], meshes):
            mapper = mappers.get(id(mesh))
            if mapper is None:
                mapper = mappers[id(mesh)] = vtkPolyDataMapper()
                mapper.SetInputData(mesh)
                mapper.ScalarVisibilityOff()
            actor = pv.Actor(mapper=mapper)
            prop = actor.prop
            prop.interpolation = "phong"
            amb = np.clip(np.add(o["ambient"], o["emission"]), 0.0, 1.0)
            prop.ambient, prop.ambient_color = 1.0, tuple(amb)
            prop.diffuse, prop.diffuse_color = 1.0, tuple(o["diffuse"])
            prop.specular, prop.specular_color = 1.0, tuple(o["specular"])
            prop.specular_power = max(float(o["shininess"]), 0.0)
            if o.get("closed", True):
                prop.culling = "back"
            if o["texture"] is not None:
                tex = pv.Texture(np.ascontiguousarray(o["texture"]))
                tex.mipmap = True
                tex.interpolate = True
                tex.repeat = True
                actor.texture = tex
            actor.user_matrix = np.asarray(o["model"], float)
            p.add_actor(actor, reset_camera=False)

        for l in arrays["lights"]:
            p.add_light(_light(l))

        cam = p.renderer.GetActiveCamera()
        cam.SetViewAngle(float(arrays["fovy"]))  # vertical, as VTK's default
        self.near, self.far = float(arrays["near"]), float(arrays["far"])
        self._set_view(arrays["view"])
        p.renderer.camera_set = True  # never reset the camera to the scene's bounds
        if hasattr(p, "_on_first_render_request"):
            # What show() does before its first render (plotter.render() draws nothing
            # before it), without show()'s own render and screenshot: the first
            # render() below is then the first frame, context creation and upload included.
            p._on_first_render_request()
        else:  # another pyvista version: show() draws one frame more
            p.show(auto_close=False)
        self.window = p.render_window
        self._pixels = vtkUnsignedCharArray()

    def _set_view(self, view) -> None:
        pose = np.linalg.inv(np.asarray(view, float))  # eye to world
        eye, forward, up = pose[:3, 3], -pose[:3, 2], pose[:3, 1]
        cam = self.plotter.renderer.GetActiveCamera()
        cam.SetPosition(*eye)
        cam.SetFocalPoint(*(eye + forward))
        cam.SetViewUp(*up)
        cam.SetClippingRange(self.near, self.far)

    def render(self, view=None) -> np.ndarray:
        if view is not None:
            self._set_view(view)
        self.plotter.render()
        w, h = self.width, self.height
        # front = 1: the resolved display framebuffer (as plotter.image reads it)
        self.window.GetRGBACharPixelData(0, 0, w - 1, h - 1, 1, self._pixels)
        return vtk_to_numpy(self._pixels).reshape(h, w, 4)[::-1].copy()

    def gl_renderer(self) -> str:
        for line in self.window.ReportCapabilities().splitlines():
            if line.startswith("OpenGL renderer string:"):
                return line.split(":", 1)[1].strip()
        return ""

    def release(self) -> None:
        self.plotter.close()


if __name__ == "__main__":
    # One-shot: python pyvista_runner.py ARRAYS.pkl OUT.png WIDTH HEIGHT SAMPLES
    import sys

    from PIL import Image

    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    from floor import load_arrays

    arrays_path, out, w, h, s = sys.argv[1:6]
    r = PyvistaRenderer(load_arrays(arrays_path), int(w), int(h), int(s))
    Image.fromarray(r.render()).save(out, format="PNG", compress_level=6)
    r.release()

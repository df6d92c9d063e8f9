"""Running the ray tracer's compute program (``shaders/raytrace.comp``, OpenGL
4.3) over the scene buffers, tile by tile, and reading the image back.

The GL layer knows the buffers only by their attributes (``primitives``,
``normals``, ``nodes``, ``materials``, ``colors``: float32 arrays, see
:mod:`renderer.render.raytrace.buffers`) and the camera by ``eye_to_world``,
``lens`` and ``orthographic``. The lights are the rasterizer's Lights uniform
block (:func:`renderer.gl.draw.light_block`) in world space. A scene's
environment (``image``, ``texture``, ``sh``, ``intensity``, ``background``) is
bound from the rasterizer's texture cache, as ``draw.py`` binds it.
"""

from __future__ import annotations

import moderngl
import numpy as np

from ..errors import GLUnavailableError
from ..scene.light import MAX_LIGHTS
from .context import GL_43
from .draw import light_block
from .programs import ProgramLibrary

STAGES = {"compute": "raytrace.comp"}
LOCAL_SIZE = 8  # raytrace.comp's local_size_x and _y
LIGHTS_BINDING = 0
REQUIRED_GL = GL_43


def require_compute(ctx: moderngl.Context, what: str) -> None:
    """GLUnavailableError unless ``ctx`` runs compute shaders (GL 4.3): ``what``
    ("ray tracing", "path tracing") says who needs them."""
    if ctx.version_code < REQUIRED_GL:
        raise GLUnavailableError(f"{what} needs OpenGL 4.3 compute shaders; this context has "
                                 f"{ctx.version_code // 100}.{ctx.version_code % 100 // 10}")
BACKGROUND_UNIT, ENVIRONMENT_UNIT = 0, 1  # texture units of the environment's image and prefiltered chain
FIRST_MATERIAL_UNIT = 2  # then the course materials' textures, MAX_TRACED_TEXTURES at most
#: Distinct material textures a trace binds at most (raytrace.comp's, defined from here):
#: with the environment's two, within the 16 units every GL 4.3 gives a compute shader.
MAX_TRACED_TEXTURES = 8


class ComputeRayTracer:
    """The ray tracer of one context: its program (from ``programs``), the scene
    buffers of the last scene traced (kept while the same buffers object is traced
    again) and the pixel buffer."""

    def __init__(self, ctx: moderngl.Context, programs: ProgramLibrary, textures=None):
        require_compute(ctx, "ray tracing")
        self.ctx = ctx
        self.programs = programs
        self.textures = textures  # the drawer's GPU texture cache (gl/resource_cache.py), for the environment
        self._scene = None  # the buffers object uploaded
        self._features: dict = {}  # its trace_features
        self._gpu: list[moderngl.Buffer] = []
        self._pixels: moderngl.Buffer | None = None
        self._lights: moderngl.Buffer | None = None

    def _upload(self, buffers) -> None:
        if self._scene is buffers:
            return
        for b in self._gpu:
            b.release()
        # storage-buffer bindings 0-3, 5 and 6 (raytrace.comp, intersect.glsl); 4 holds the pixels
        self._gpu = upload_scene(self.ctx, buffers)
        self._features = trace_features(buffers)
        self._scene = buffers

    def trace(self, buffers, camera, lights, width: int, height: int, *, max_depth: int, ray_offset: float,
              background=(0.0, 0.0, 0.0), background_alpha: float = 1.0, srgb: bool = False, tile: int = 64,
              environment=None, progress=None) -> np.ndarray:
        """The image, (H, W, 4) uint8, top row first. ``lights`` are placed lights
        (world space); ``environment``: the scene's Environment, or None;
        ``progress(done, total)`` is called after every tile, each of which is
        finished before the next is dispatched (so a KeyboardInterrupt stops the
        trace between tiles)."""
        ctx = self.ctx
        textures = scene_textures(buffers, environment, self.textures, "ray tracer")
        self._upload(buffers)
        prog = self.programs.program(STAGES, {"MAX_LIGHTS": MAX_LIGHTS, "OUTPUT_SRGB": int(bool(srgb)),
                                              "HAS_ENVIRONMENT": int(environment is not None),
                                              "MAX_TRACED_TEXTURES": MAX_TRACED_TEXTURES,
                                              "HAS_SPOT": int(light_block(np.eye(4), lights)[0]),
                                              **self._features})
        bind_scene(self._gpu)
        size = width * height * 4
        if self._pixels is None or self._pixels.size != size:
            if self._pixels is not None:
                self._pixels.release()
            self._pixels = ctx.buffer(reserve=size)
        self._pixels.bind_to_storage_buffer(4)
        self._lights = bind_lights(ctx, prog, self._lights, lights)
        set_view(prog, camera, width, height, background, background_alpha)
        _set(prog, "max_depth", int(max_depth))
        _set(prog, "ray_offset", float(ray_offset))
        bind_material_textures(prog, self.textures, textures)
        if environment is not None:
            self.textures.collect()
            self.textures.get(environment.image).use(BACKGROUND_UNIT)
            self.textures.get(environment.texture).use(ENVIRONMENT_UNIT)
            _set(prog, "background_map", BACKGROUND_UNIT)
            _set(prog, "environment_map", ENVIRONMENT_UNIT)
            _write(prog, "environment_sh", np.asarray(environment.sh, np.float32).tobytes())
            _set(prog, "environment_levels", float(len(environment.texture.levels)))
            _set(prog, "environment_intensity", float(environment.intensity))
            _set(prog, "eye_to_world", (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0))  # world space already
            _set(prog, "environment_background", int(bool(environment.background)))
        tiles = [(x, y) for y in range(0, height, tile) for x in range(0, width, tile)]
        groups = -(-tile // LOCAL_SIZE)
        for k, (x, y) in enumerate(tiles):
            _set(prog, "tile_origin", (x, y))
            prog.run(groups, groups, 1)
            ctx.finish()
            if progress is not None:
                progress(k + 1, len(tiles))
        ctx.memory_barrier()
        data = self._pixels.read()
        return np.frombuffer(data, dtype=np.uint8).reshape(height, width, 4).copy()

    def release(self) -> None:
        for b in self._gpu:
            b.release()
        self._gpu = []
        self._scene = None
        for b in (self._pixels, self._lights):
            if b is not None:
                b.release()
        self._pixels = self._lights = None


#: The storage-buffer bindings of the scene buffers, in upload_scene's order (4 is the
#: tracer's own output: the ray tracer's pixels, the path tracer's sums).
SCENE_BINDINGS = (0, 1, 2, 3, 5, 6)


def upload_scene(ctx: moderngl.Context, buffers) -> list:
    """The GPU copies of a ray-traced scene's buffers (intersect.glsl, trace.glsl),
    shared by the ray tracer and the path tracer, in the order of SCENE_BINDINGS."""
    return [ctx.buffer(np.ascontiguousarray(a, dtype=np.float32).tobytes())
            for a in (buffers.primitives, buffers.normals, buffers.nodes, buffers.materials, buffers.colors,
                      buffers.texcoords)]


def trace_features(buffers) -> dict:
    """What a traced scene has, as the defines that leave the code of the rest out
    of the traced programs (intersect.glsl, trace.glsl, raytrace.comp): ``TRACE_TRIANGLES``
    and ``TRACE_ELLIPSOIDS`` (its primitives' kinds), ``TRACE_ALPHA`` (a primitive
    whose material is not opaque), ``TRACE_COLORS`` (vertex colours), ``TRACE_TEXTURES``
    (its material textures: how many slots the samplers loop over), ``TRACE_COURSE``,
    ``TRACE_UNLIT`` and ``TRACE_PBR`` (its materials' kinds) and ``TRACE_MODEL`` (the
    illumination model of all its course materials, -1 where they differ). A CPU GL
    (llvmpipe) runs its invocations as the lanes of SIMD vectors and so every branch
    that any lane takes, whatever the others need: there the code a scene never
    reaches costs as much as the code it does (scene7: 1.5x the time)."""
    prim = np.asarray(buffers.primitives)
    meta = prim[:, 3].view(np.int32) if len(prim) else np.zeros((0, 4), np.int32)
    kinds = set(meta[:, 0].tolist())
    materials = np.asarray(buffers.materials)
    material_kinds = set(materials[:, 4, 0].astype(np.int64).tolist())
    course = materials[materials[:, 4, 0] == 0]
    models = set(course[:, 2, 3].astype(np.int64).tolist())
    return {"TRACE_TRIANGLES": int(0 in kinds or not kinds), "TRACE_ELLIPSOIDS": int(1 in kinds),
            "TRACE_ALPHA": int(bool((meta[:, 3] != 0).any())), "TRACE_COLORS": int(bool((meta[:, 2] & 1).any())),
            "TRACE_TEXTURES": len(tuple(getattr(buffers, "textures", ()))),
            "TRACE_COURSE": int(0 in material_kinds), "TRACE_UNLIT": int(1 in material_kinds),
            "TRACE_PBR": int(2 in material_kinds), "TRACE_MODEL": models.pop() if len(models) == 1 else -1}


def bind_scene(gpu: list) -> None:
    for binding, b in zip(SCENE_BINDINGS, gpu):
        b.bind_to_storage_buffer(binding)


def scene_textures(buffers, environment, cache, what: str) -> tuple:
    """The material textures a trace binds, checked: a texture cache to bind them
    (and the environment) from, and at most MAX_TRACED_TEXTURES of them."""
    textures = tuple(getattr(buffers, "textures", ()))
    if (environment is not None or textures) and cache is None:
        raise GLUnavailableError(f"this {what} has no texture cache to bind textures from")
    if len(textures) > MAX_TRACED_TEXTURES:
        raise GLUnavailableError(f"the {what} binds at most {MAX_TRACED_TEXTURES} material textures, "
                                 f"got {len(textures)}")
    return textures


def bind_material_textures(prog, cache, textures) -> None:
    """The material textures on units FIRST_MATERIAL_UNIT, ... (``material_textures``)."""
    if not textures:
        return
    cache.collect()
    for k, texture in enumerate(textures):
        cache.get(texture).use(FIRST_MATERIAL_UNIT + k)
    units = [FIRST_MATERIAL_UNIT + k for k in range(len(textures))]
    units += [units[0]] * (MAX_TRACED_TEXTURES - len(units))  # unused slots: a texture, never sampled
    try:  # a program that samples only the first slots (TRACE_TEXTURES) keeps only those
        length = prog["material_textures"].array_length
    except KeyError:
        return
    _set(prog, "material_textures", units[0] if length == 1 else units[:length])


def bind_lights(ctx: moderngl.Context, prog, buffer, placed_lights):
    """The Lights block of ``placed_lights`` in world space, written into ``buffer``
    (made where None) and bound; returns the buffer."""
    _, block = light_block(np.eye(4), placed_lights)
    if buffer is None:
        buffer = ctx.buffer(reserve=len(block))
    buffer.write(block)
    buffer.bind_to_uniform_block(LIGHTS_BINDING)
    _set(prog, "Lights", binding=LIGHTS_BINDING)
    _set(prog, "num_lights", len(placed_lights))
    return buffer


def set_view(prog, camera, width: int, height: int, background, background_alpha: float) -> None:
    """The image size, the camera's primary rays (trace.glsl's camera_ray) and what a
    primary ray that misses sees."""
    _set(prog, "image_size", (width, height))
    _set(prog, "camera_to_world", tuple(np.asarray(camera.eye_to_world, np.float32).T.reshape(-1)))
    _set(prog, "lens", tuple(float(v) for v in camera.lens))
    _set(prog, "orthographic", int(camera.orthographic))
    _set(prog, "background", tuple(float(v) for v in background))
    _set(prog, "background_alpha", float(background_alpha))


def _set(prog, name: str, value=None, *, binding: int | None = None) -> None:
    try:
        member = prog[name]
    except KeyError:
        return  # optimized out
    if binding is not None:
        member.binding = binding
    else:
        member.value = value


def _write(prog, name: str, data: bytes) -> None:
    try:
        member = prog[name]
    except KeyError:
        return  # optimized out
    member.write(data)

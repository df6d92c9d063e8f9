"""Running the path tracer's compute program (``shaders/pathtrace.comp``, OpenGL
4.3): one sample per pixel a pass, tile by tile, into float32 sums that stay on the
GPU until they are read back.

Like :mod:`renderer.gl.compute` (whose scene buffers' bindings and texture slots it
shares) the GL layer knows the buffers by their attributes: the ray tracer's scene
buffers (``primitives``, ``normals``, ``nodes``, ``materials``, ``colors``,
``texcoords``, ``textures``), the light tables (``emitters``, ``emitter_count``,
``primitive_lights``) and the environment's (``cdf``, ``total``, ``size``), see
:mod:`renderer.render.pathtrace.lights`; the camera by ``eye_to_world``, ``lens``
and ``orthographic``.
"""

from __future__ import annotations

import moderngl
import numpy as np

from ..scene.light import MAX_LIGHTS
from .compute import (LOCAL_SIZE, MAX_TRACED_TEXTURES, _set, bind_lights, bind_material_textures,
                      bind_scene, require_compute, scene_textures, set_view, trace_features,
                      upload_scene)
from .programs import ProgramLibrary

STAGES = {"compute": "pathtrace.comp"}
ENVIRONMENT_UNIT = 0
ACCUM_BINDING, EMITTERS_BINDING, PRIMITIVE_LIGHTS_BINDING, ENVIRONMENT_BINDING = 4, 7, 8, 9
#: vec4s per pixel in the sums: radiance and coverage, albedo, normal.
ACCUM_ROWS = 3


class ComputePathTracer:
    """The path tracer of one context: its program, the buffers of the last scene
    (kept while the same objects are traced again) and the sums of the frame being
    traced (:meth:`begin`, :meth:`run_pass` per sample, :meth:`read`).

    The sums stay until the next :meth:`begin`, whatever else the context draws
    meanwhile: :meth:`rebind` binds the frame's buffers and uniforms again so that
    more passes add to the same sums (``generation`` counts the frames begun, so a
    caller can tell its sums from another frame's). Pass ``k`` adds the same sample
    whether the passes before it ran in one call or many, so a frame accumulated in
    steps has the same bytes as one traced at once."""

    def __init__(self, ctx: moderngl.Context, programs: ProgramLibrary, textures=None):
        require_compute(ctx, "path tracing")
        self.ctx = ctx
        self.programs = programs
        self.textures = textures
        self._scene = None
        self._features: dict = {}  # the uploaded scene's trace_features (compute.py)
        self._gpu: list[moderngl.Buffer] = []
        self._light_key = None
        self._light_gpu: list[moderngl.Buffer] = []
        self._accum: moderngl.Buffer | None = None
        self._lights: moderngl.Buffer | None = None
        self._prog = None
        self._tiles: list = []
        self._groups = 0
        self._size = (0, 0)
        self._frame: dict | None = None  # begin()'s arguments, for rebind()
        self.generation = 0  # frames begun so far

    def _buffer(self, array) -> moderngl.Buffer:
        return self.ctx.buffer(np.ascontiguousarray(array, dtype=np.float32).tobytes())

    def _upload(self, buffers, lights, environment) -> None:
        if self._scene is not buffers:
            for b in self._gpu:
                b.release()
            self._gpu = upload_scene(self.ctx, buffers)
            self._features = trace_features(buffers)  # the scene's kinds of primitive and material only
            self._scene = buffers
        key = (id(lights), id(environment))
        if self._light_key != key:
            for b in self._light_gpu:
                b.release()
            cdf = environment.cdf if environment is not None else np.zeros(4, np.float32)
            self._light_gpu = [self._buffer(lights.emitters), self._buffer(lights.primitive_lights),
                               self._buffer(cdf)]
            self._light_key = key
            self._held = (lights, environment)

    def begin(self, buffers, lights, camera, placed_lights, width: int, height: int, *, seed: int,
              max_bounces: int, ray_epsilon: float, background=(0.0, 0.0, 0.0), background_alpha: float = 1.0,
              environment=None, environment_tables=None, tile: int = 64, lens=(0.0, 1.0)) -> int:
        """Set up a frame: upload what changed, bind everything, clear the sums.
        ``environment``: the scene's Environment (its ``image`` and ``intensity``) with
        its ``environment_tables``, or None; ``lens``: (aperture diameter, focus
        distance) of a thin lens (aperture 0: a pinhole). Returns the frame's ``generation``."""
        self._frame = dict(buffers=buffers, lights=lights, camera=camera, placed_lights=placed_lights, width=width,
                           height=height, seed=seed, max_bounces=max_bounces, ray_epsilon=ray_epsilon,
                           background=background, background_alpha=background_alpha, environment=environment,
                           environment_tables=environment_tables, tile=tile, lens=lens)
        self.generation += 1
        self._bind(clear=True, **self._frame)
        return self.generation

    def rebind(self, generation: int) -> None:
        """Bind frame ``generation``'s buffers, textures and uniforms again (after
        other GL work in the context), keeping its sums, so that :meth:`run_pass`
        goes on adding to them. Raises ``RuntimeError`` if another frame was begun
        since (its sums are gone) or the tracer was released."""
        if self._frame is None or generation != self.generation:
            raise RuntimeError("the path tracer's sums are another frame's now: begin this one again")
        self._bind(clear=False, **self._frame)

    def _bind(self, *, clear: bool, buffers, lights, camera, placed_lights, width: int, height: int, seed: int,
              max_bounces: int, ray_epsilon: float, background, background_alpha: float, environment,
              environment_tables, tile: int, lens) -> None:
        ctx = self.ctx
        textures = scene_textures(buffers, environment, self.textures, "path tracer")
        self._upload(buffers, lights, environment_tables)
        prog = self.programs.program(STAGES, {"MAX_LIGHTS": MAX_LIGHTS, "HAS_ENVIRONMENT": int(environment is not None),
                                              "MAX_TRACED_TEXTURES": MAX_TRACED_TEXTURES, **self._features})
        bind_scene(self._gpu)
        for binding, b in zip((EMITTERS_BINDING, PRIMITIVE_LIGHTS_BINDING, ENVIRONMENT_BINDING), self._light_gpu):
            b.bind_to_storage_buffer(binding)
        size = width * height * ACCUM_ROWS * 16
        if self._accum is None or self._accum.size != size:
            if self._accum is not None:
                self._accum.release()
            self._accum = ctx.buffer(reserve=size)
            clear = True
        if clear:
            self._accum.clear()
        self._accum.bind_to_storage_buffer(ACCUM_BINDING)
        self._lights = bind_lights(ctx, prog, self._lights, placed_lights)
        set_view(prog, camera, width, height, background, background_alpha)
        _set(prog, "aperture", float(lens[0]))
        _set(prog, "focus_distance", float(lens[1]))
        _set(prog, "seed", int(seed) & 0xFFFFFFFF)
        _set(prog, "max_bounces", int(max_bounces))
        _set(prog, "ray_epsilon", float(ray_epsilon))
        _set(prog, "emitter_count", int(lights.emitter_count))
        bind_material_textures(prog, self.textures, textures)
        if environment is not None:
            self.textures.collect()
            self.textures.get(environment.image).use(ENVIRONMENT_UNIT)
            _set(prog, "environment_image", ENVIRONMENT_UNIT)
            _set(prog, "environment_intensity", float(environment.intensity))
            _set(prog, "environment_background", int(bool(environment.background)))
            _set(prog, "environment_size", tuple(int(v) for v in environment_tables.size))
            _set(prog, "environment_total", float(environment_tables.total))
        self._prog = prog
        self._tiles = [(x, y) for y in range(0, height, tile) for x in range(0, width, tile)]
        self._groups = -(-tile // LOCAL_SIZE)
        self._size = (width, height)

    def run_pass(self, sample_index: int) -> None:
        """Add sample ``sample_index`` to every pixel, tile by tile, and wait for it."""
        prog = self._prog
        _set(prog, "sample_index", int(sample_index))
        for x, y in self._tiles:
            _set(prog, "tile_origin", (x, y))
            prog.run(self._groups, self._groups, 1)
        self.ctx.finish()

    def read(self) -> np.ndarray:
        """The sums, (H, W, ACCUM_ROWS, 4) float32, top row first."""
        self.ctx.memory_barrier()
        width, height = self._size
        return np.frombuffer(self._accum.read(), dtype=np.float32).reshape(height, width, ACCUM_ROWS, 4).copy()

    def release(self) -> None:
        for b in self._gpu + self._light_gpu:
            b.release()
        self._gpu, self._light_gpu = [], []
        self._scene = self._light_key = self._frame = None
        for b in (self._accum, self._lights):
            if b is not None:
                b.release()
        self._accum = self._lights = None

"""Path-tracing a frame: the scene buffers (the ray tracer's, cached per scene
state), the light tables, and the passes of the GL layer's compute program
(:class:`renderer.gl.pathtrace.ComputePathTracer`), one sample per pixel each, with
progress after every pass, a time limit between passes, and the means read back."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ...gl.pathtrace import ComputePathTracer
from ..raytrace.buffers import ray_camera
from ..raytrace.tracer import SceneBufferCache, traced_drawables
from .lights import environment_tables, light_tables
from .options import PathOptions

#: Pixels per side of a tile (one dispatch).
TILE = 64


@dataclass
class PathImage:
    """A path-traced frame, top row first: ``radiance`` (H, W, 3) float32 linear,
    unclamped, the mean of the samples (premultiplied by coverage where the background
    is transparent); ``alpha`` (H, W) the share of samples that hit something (or an
    environment shown as background); ``albedo`` (H, W, 3), the mean base colour of
    the first hits; ``normals`` (H, W, 3), the mean world-space shading normal there
    (the denoiser's); ``spp`` the samples per pixel taken, in ``seconds``."""

    radiance: np.ndarray
    alpha: np.ndarray
    albedo: np.ndarray
    normals: np.ndarray
    spp: int
    seconds: float


def thin_lens(camera) -> tuple[float, float]:
    """(aperture diameter, focus distance along the view axis) of a frame's camera;
    (0, 1) for a pinhole."""
    if camera is None or getattr(camera, "aperture", 0.0) <= 0:
        return (0.0, 1.0)
    return (float(camera.aperture), float(camera.focal_distance))


def ray_epsilon(buffers) -> float:
    """How far new rays start from a surface: a ten-thousandth of the scene's size,
    plus what float32 resolves at the scene's largest coordinate."""
    lo, hi = buffers.nodes[0, 0, :3].astype(np.float64), buffers.nodes[0, 1, :3].astype(np.float64)
    size = float(np.linalg.norm(hi - lo))
    reach = float(max(np.abs(lo).max(), np.abs(hi).max()))
    return 1e-4 * size + 8e-7 * reach + 1e-7


class PathTracer:
    """Path-traces frames in one context (call with it current)."""

    def __init__(self, ctx, programs, textures=None):
        self.gpu = ComputePathTracer(ctx, programs, textures)
        self.cache = SceneBufferCache()
        self._lights = None  # (buffers, tables)
        self._environment = None  # (environment, tables)

    def _light_tables(self, buffers, drawables):
        if self._lights is None or self._lights[0] is not buffers:
            self._lights = (buffers, light_tables(buffers, drawables))
        return self._lights[1]

    def _environment_tables(self, environment):
        if environment is None:
            return None
        if self._environment is None or self._environment[0] is not environment:
            self._environment = (environment, environment_tables(environment.image.image))
        return self._environment[1]

    def start(self, frame, width: int, height: int, options: PathOptions, *, object_transform=None,
              illumination=None) -> "PathAccumulation":
        """Begin a frame with no samples yet: :meth:`PathAccumulation.advance` adds
        them, pass by pass, in as many calls as the caller likes."""
        drawables = traced_drawables(frame, object_transform)
        buffers = self.cache.buffers(drawables, illumination)
        lights = self._light_tables(buffers, drawables)
        environment = getattr(frame, "environment", None)
        tables = self._environment_tables(environment)
        generation = self.gpu.begin(buffers, lights, ray_camera(frame.view, frame.projection), frame.lights, width,
                                    height, seed=options.seed, max_bounces=options.max_bounces,
                                    ray_epsilon=ray_epsilon(buffers), background=frame.background,
                                    background_alpha=getattr(frame, "background_alpha", 1.0),
                                    environment=environment, environment_tables=tables, tile=TILE,
                                    lens=thin_lens(getattr(frame, "camera", None)))
        return PathAccumulation(self.gpu, generation)

    def render(self, frame, width: int, height: int, options: PathOptions, *, object_transform=None,
               illumination=None, progress=None) -> PathImage:
        run = self.start(frame, width, height, options, object_transform=object_transform, illumination=illumination)
        total = options.passes
        shown_total = options.spp if options.time_limit is None or options.spp is not None else None
        start = time.perf_counter()
        while run.done < total:
            run.advance(1, rebind=False)
            done = run.done
            elapsed = time.perf_counter() - start
            if progress is not None:
                progress(done, shown_total if shown_total is not None else None)
            # progressive: no pass is started that the time limit would cut (at the mean pass time)
            if options.time_limit is not None and elapsed + elapsed / done > options.time_limit:
                break
        return run.image()

    def release(self) -> None:
        self.gpu.release()
        self.cache.clear()
        self._lights = self._environment = None


class PathAccumulation:
    """A path-traced frame being accumulated (:meth:`PathTracer.start`): ``done``
    samples per pixel so far. :meth:`advance` adds passes ``done``, ``done + 1`` ...
    to the GPU's sums (binding the frame again first, so other GL work may come
    between calls), :meth:`image` reads the mean so far. The image after N passes
    has the same bytes however the N were split into calls: the sums are added in
    the same order. Call both with the context current. Only the tracer's last
    frame can go on: another frame begun since makes :meth:`advance` raise
    ``RuntimeError`` (``valid`` is then False)."""

    def __init__(self, gpu: ComputePathTracer, generation: int):
        self.gpu = gpu
        self.generation = generation
        self.done = 0
        self.seconds = 0.0

    @property
    def valid(self) -> bool:
        return self.gpu.generation == self.generation and self.gpu._frame is not None

    def advance(self, passes: int = 1, *, rebind: bool = True) -> int:
        """Run ``passes`` more passes (one sample per pixel each); returns ``done``."""
        if rebind or not self.valid:
            self.gpu.rebind(self.generation)
        start = time.perf_counter()
        for _ in range(int(passes)):
            self.gpu.run_pass(self.done)
            self.done += 1
        self.seconds += time.perf_counter() - start
        return self.done

    def image(self) -> PathImage:
        """The mean of the samples so far (at least one)."""
        if self.done < 1:
            raise RuntimeError("no samples yet: advance() first")
        if not self.valid:
            raise RuntimeError("the path tracer's sums are another frame's now")
        sums = self.gpu.read().astype(np.float64) / self.done
        return PathImage(sums[:, :, 0, :3].astype(np.float32), sums[:, :, 0, 3].astype(np.float32),
                         sums[:, :, 1, :3].astype(np.float32), _unit(sums[:, :, 2, :3]), self.done, self.seconds)


def _unit(n: np.ndarray) -> np.ndarray:
    length = np.linalg.norm(n, axis=-1, keepdims=True)
    return np.divide(n, length, out=np.zeros_like(n), where=length > 0).astype(np.float32)


def encode_color(radiance: np.ndarray, alpha: np.ndarray, background, srgb: bool) -> np.ndarray:
    """The 8-bit RGBA image of a path-traced frame: straight colour (radiance over
    coverage where anything covers the pixel, else the background colour), clamped
    to [0, 1], sRGB-encoded where ``srgb``, rounded; alpha the coverage."""
    a = alpha.astype(np.float64)[:, :, None]
    bg = np.broadcast_to(np.asarray(background, np.float64)[:3], radiance.shape)
    straight = np.where(a > 0, radiance / np.where(a > 0, a, 1.0), bg)
    c = np.clip(straight, 0.0, 1.0)
    if srgb:
        c = np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1 / 2.4) - 0.055)
    rgba = np.concatenate([c, np.clip(a, 0.0, 1.0)], axis=2)
    return np.round(rgba * 255.0).astype(np.uint8)

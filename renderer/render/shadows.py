"""Shadow maps, backend-neutral: where each light's depth map lies in one atlas,
the light-space cameras that draw them, the uniform block the lighting shader
reads them through (``shaders/include/shadows.glsl``), and the keys that tell
whether a map must be drawn again.

* A **directional** light gets one orthographic map, fitted to the bounds of the
  scene's geometry in light space.
* A **spot** light (cutoff up to 85 degrees) gets one perspective map over its
  cone.
* A **point** light (and a spot light wider than 85 degrees) gets a cube: six
  perspective maps, one per axis direction of world space, each a little wider
  than 90 degrees so that filtering never runs off a face.

Every map is a square tile of ``resolution`` texels in one depth texture (the
atlas); a light's maps are drawn again only when the light, the geometry or the
resolution changed since they were last drawn.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ArgumentError
from ..math import transforms
from ..scene.light import MAX_LIGHTS, DirectionalLight, SpotLight

#: Tiles (maps) in one atlas; a cube takes six. Lights beyond are not shadowed.
MAX_SHADOW_TILES = 32
DEFAULT_RESOLUTION = 1024
WIDEST_SPOT = 85.0  # degrees of cutoff: a spot light beyond this gets a cube
CUBE_MARGIN = 2  # texels each cube face extends past 90 degrees
#: World axes of the cube faces (+x, -x, +y, -y, +z, -z) and their up vectors.
CUBE_FACES = (((1, 0, 0), (0, -1, 0)), ((-1, 0, 0), (0, -1, 0)), ((0, 1, 0), (0, 0, 1)),
              ((0, -1, 0), (0, 0, -1)), ((0, 0, 1), (0, -1, 0)), ((0, 0, -1), (0, -1, 0)))


def check_resolution(resolution) -> int:
    if isinstance(resolution, bool) or not isinstance(resolution, (int, np.integer)) or not 16 <= resolution <= 8192:
        raise ArgumentError(f"shadow_resolution must be a whole number of texels in 16..8192, got {resolution!r}")
    return int(resolution)


@dataclass
class ShadowTile:
    """One depth map: the light-space view and projection that draw it, and
    ``texel``, a texel's size in world units (at distance 1 from the light, for a
    perspective map)."""

    view: np.ndarray
    projection: np.ndarray
    texel: float
    perspective: bool


@dataclass
class ShadowLayout:
    """The maps of one frame: per light, its tiles (none where it casts no
    shadow) and its key; ``tiles`` in atlas order."""

    resolution: int
    tiles: list[ShadowTile] = field(default_factory=list)
    first_tile: list[int] = field(default_factory=list)  # per light; -1: not shadowed
    tile_count: list[int] = field(default_factory=list)
    keys: list[tuple] = field(default_factory=list)  # per light, what its maps depend on

    @property
    def columns(self) -> int:
        return max(1, math.ceil(math.sqrt(len(self.tiles))))

    @property
    def rows(self) -> int:
        return max(1, math.ceil(len(self.tiles) / self.columns))

    @property
    def atlas_size(self) -> tuple[int, int]:
        return (self.columns * self.resolution, self.rows * self.resolution)

    def tile_viewport(self, k: int) -> tuple[int, int, int, int]:
        """The atlas pixels of tile ``k``: (x, y, width, height)."""
        r = self.resolution
        return ((k % self.columns) * r, (k // self.columns) * r, r, r)

    def tile_rect(self, k: int) -> tuple[float, float, float, float]:
        """Tile ``k`` in atlas texture coordinates: x0, y0, x1, y1."""
        x, y, w, h = self.tile_viewport(k)
        aw, ah = self.atlas_size
        return (x / aw, y / ah, (x + w) / aw, (y + h) / ah)


def scene_corners(drawables, geometry: np.ndarray) -> np.ndarray | None:
    """World-space corners (8N, 3) of the drawables' bounding boxes, with
    ``geometry`` (the object transform) applied."""
    corners = [(d.mesh.corners() @ (geometry @ d.world).T)[:, :3] for d in drawables]
    return np.vstack(corners) if corners else None


def geometry_key(drawables, geometry: np.ndarray) -> tuple:
    """What every map depends on besides its light: the meshes and where they are."""
    worlds = np.array([d.world for d in drawables]) if drawables else np.zeros((0, 4, 4))
    return (tuple(id(d.mesh) for d in drawables), worlds.tobytes(), np.asarray(geometry).tobytes())


def layout_shadows(lights, drawables, geometry: np.ndarray, resolution: int) -> ShadowLayout:
    """The maps of a frame's placed lights (:class:`~renderer.scene.graph.PlacedLight`,
    world space) over its drawables; ``geometry`` is the object transform between
    the drawables' world matrices and the world (identity but in the course's HW2
    viewer controls)."""
    layout = ShadowLayout(check_resolution(resolution))
    corners = scene_corners(drawables, geometry)
    gkey = geometry_key(drawables, geometry)
    for placed in lights:
        tiles = [] if corners is None else _light_tiles(placed, corners, layout.resolution)
        if len(layout.tiles) + len(tiles) > MAX_SHADOW_TILES:
            tiles = []
        layout.first_tile.append(len(layout.tiles) if tiles else -1)
        layout.tile_count.append(len(tiles))
        layout.tiles += tiles
        light = placed.light
        layout.keys.append((type(light).__name__, repr(light), placed.world.tobytes(), gkey, layout.resolution))
    return layout


def _light_tiles(placed, corners: np.ndarray, resolution: int) -> list[ShadowTile]:
    light, world = placed.light, placed.world
    if isinstance(light, DirectionalLight):
        d = world[:3, :3] @ np.asarray(light.direction)
        d = d / np.linalg.norm(d)
        centre = 0.5 * (corners.min(axis=0) + corners.max(axis=0))
        radius = max(float(np.linalg.norm(corners - centre, axis=1).max()), 1e-6)
        view = transforms.look_at(centre + 2 * radius * d, centre, _up_for(d))
        local = corners @ view[:3, :3].T + view[:3, 3]
        lo, hi = local.min(axis=0), local.max(axis=0)
        pad = 1e-3 * radius + 2 * (hi[:2] - lo[:2]).max() / resolution  # room for filtering at the edges
        proj = transforms.ortho(lo[0] - pad, hi[0] + pad, lo[1] - pad, hi[1] + pad,
                                max(-hi[2] - pad, 1e-6 * radius), -lo[2] + pad)
        texel = float(max(hi[0] - lo[0], hi[1] - lo[1]) + 2 * pad) / resolution
        return [ShadowTile(view, proj, texel, False)]
    position = (world @ np.append(light.position, 1.0))[:3]
    far = float(np.linalg.norm(corners - position, axis=1).max()) * 1.01
    if far <= 0:
        return []
    near = far / 500.0
    if isinstance(light, SpotLight) and light.cutoff <= WIDEST_SPOT:
        d = world[:3, :3] @ np.asarray(light.direction)
        d = d / np.linalg.norm(d)
        half = math.atan(math.tan(math.radians(light.cutoff)) * (1.0 + 4.0 / resolution))  # 2 texels of margin
        view = transforms.look_at(position, position + d, _up_for(d))
        proj = transforms.perspective(math.degrees(2 * half), 1.0, near, far)
        return [ShadowTile(view, proj, 2 * math.tan(half) / resolution, True)]
    # a cube: each face a little wider than 90 degrees
    half = math.atan(1.0 + 2.0 * CUBE_MARGIN / resolution)
    tiles = []
    for axis, up in CUBE_FACES:
        view = transforms.look_at(position, position + np.asarray(axis, float), up)
        proj = transforms.perspective(math.degrees(2 * half), 1.0, near, far)
        tiles.append(ShadowTile(view, proj, 2 * math.tan(half) / resolution, True))
    return tiles


def _up_for(d: np.ndarray) -> tuple:
    return (0.0, 1.0, 0.0) if abs(d[1]) < 0.99 else (1.0, 0.0, 0.0)


def shadow_block(layout: ShadowLayout, view: np.ndarray) -> bytes:
    """The Shadows uniform block (``shaders/include/shadows.glsl``, std140) for a
    frame seen through ``view``: per tile the matrix from eye space to its atlas
    texture coordinates and depth, its rectangle and texel size; per light its
    first tile and tile count; the eye-to-world matrix (cube faces are world
    axes); the atlas texel."""
    eye_to_world = np.linalg.inv(view)
    matrices = np.zeros((MAX_SHADOW_TILES, 4, 4))
    rects = np.zeros((MAX_SHADOW_TILES, 4))
    texels = np.zeros((MAX_SHADOW_TILES, 4))
    for k, tile in enumerate(layout.tiles):
        x0, y0, x1, y1 = layout.tile_rect(k)
        to_tile = np.array([[(x1 - x0) / 2, 0, 0, (x1 + x0) / 2], [0, (y1 - y0) / 2, 0, (y1 + y0) / 2],
                            [0, 0, 0.5, 0.5], [0, 0, 0, 1.0]])
        matrices[k] = to_tile @ tile.projection @ tile.view @ eye_to_world
        rects[k] = (x0, y0, x1, y1)
        texels[k] = (tile.texel, float(tile.perspective), 0, 0)
    lights = np.zeros((MAX_LIGHTS, 4), np.int32)
    lights[:, 0] = -1
    n = len(layout.first_tile)
    lights[:n, 0] = layout.first_tile
    lights[:n, 1] = layout.tile_count
    aw, ah = layout.atlas_size
    tail = np.array([1.0 / aw, 1.0 / ah, 0, 0], np.float32)
    return b"".join([np.ascontiguousarray(matrices.transpose(0, 2, 1), np.float32).tobytes(),
                     rects.astype(np.float32).tobytes(), texels.astype(np.float32).tobytes(), lights.tobytes(),
                     np.ascontiguousarray(eye_to_world.T, np.float32).tobytes(), tail.tobytes()])

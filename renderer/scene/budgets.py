"""Resource budgets, as plain data: how much a scene (or one render) may make the
process spend before anything is spent.

The defaults never bother normal work (an 8K image at 4x multisampling, a few 8K
textures, an 8-million-triangle scene, a grader key script, a scene file of tens of
megabytes); a scene written to exhaust memory or time is refused with a message
that names the budget and the command-line flag that raises it. Each budget is
checked where its resource is about to be spent: file sizes before a file is read,
decoded texture bytes from the image header before decoding, triangles before a
shape is built, key presses before an alias is expanded, glTF node depth before the
node transforms are combined, a user shader's expanded size as its includes are
expanded, pixels x samples before a framebuffer is made.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

from ..errors import ArgumentError

MiB = 1 << 20
MAX_NODE_DEPTH = 512  # what the recursive walks of the scene graph stay well within

#: The command-line flag that sets each budget.
FLAGS = {
    "max_pixel_samples": "--max-pixel-samples",
    "max_texture_bytes": "--max-texture-bytes",
    "max_triangles": "--max-triangles",
    "max_key_presses": "--max-key-presses",
    "max_scene_bytes": "--max-scene-bytes",
    "max_asset_bytes": "--max-asset-bytes",
    "max_node_depth": "--max-node-depth",
    "max_shader_bytes": "--max-shader-bytes",
}


@dataclass(frozen=True)
class Budgets:
    """``max_pixel_samples``: width x height x samples of one framebuffer (the
    default, 2^27, holds 7680x4320 at 4x; about 1.5 GB of framebuffer and readback).
    ``max_texture_bytes``: decoded texture bytes per scene, each image counted once
    whatever filters use it. ``max_triangles``: triangles a scene draws, every
    instance counted. ``max_key_presses``: key presses a key script expands to.
    ``max_scene_bytes``: the size of a scene file or key script.
    ``max_asset_bytes``: the size of a texture or mesh file. ``max_node_depth``: how
    deep a mesh file's node hierarchy (glTF) may nest. ``max_shader_bytes``: the
    size of one stage of a user's program with its includes expanded (and so of
    each of its files)."""

    max_pixel_samples: int = 1 << 27
    max_texture_bytes: int = 256 * MiB
    max_triangles: int = 1 << 23
    max_key_presses: int = 100_000
    max_scene_bytes: int = 64 * MiB
    max_asset_bytes: int = 512 * MiB
    max_node_depth: int = 256
    max_shader_bytes: int = 1 * MiB

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ArgumentError(f"{f.name} must be a whole number of at least 1, got {v!r}")
        if self.max_node_depth > MAX_NODE_DEPTH:
            raise ArgumentError(f"max_node_depth must be at most {MAX_NODE_DEPTH} (the scene graph is walked "
                                f"recursively, within Python's recursion limit), got {self.max_node_depth}")


DEFAULT_BUDGETS = Budgets()


def raise_hint(name: str) -> str:
    """How to raise the budget ``name``, for messages."""
    return f"raise it with {FLAGS[name]} N (Budgets.{name})"

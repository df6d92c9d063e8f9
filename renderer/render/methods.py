"""Which method draws a frame, and what each method cannot draw.

A method (``raster``, ``raytrace``, ``pathtrace``) declares, for a frame, the features it cannot
draw, each with where it was met (a node, the scene, a render option): an
:class:`Unsupported` list. :func:`choose_method` turns ``method="auto"`` into a
method from that list, and refuses an explicit method whose list is not empty
(an :class:`~renderer.errors.ArgumentError` naming every feature and where), before
any pixel is drawn. Nothing is dropped silently.

The lists themselves are the methods' own: the rasterizer draws everything a scene
can hold but a camera's lens (:func:`raster_unsupported`; it has no mirror
reflections: ``maxdepth`` is the ray tracer's), the ray
tracer's list is :func:`renderer.render.raytrace.capabilities.unsupported`, the path
tracer's :func:`renderer.render.pathtrace.capabilities.unsupported` (``auto`` never
chooses it: it is asked for by name), and a
material kind says which of its features the ray tracer draws
(:meth:`~renderer.render.material_kinds.MaterialKind.untraced`).
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import ArgumentError

METHODS = ("raster", "raytrace", "pathtrace", "auto")


@dataclass(frozen=True)
class Unsupported:
    """A feature a method cannot draw, and where the frame has it: ``where`` is
    ``node 'name'`` (or ``node #k`` for a node without a name), ``the scene``, or
    ``render option``."""

    feature: str
    where: str

    def __str__(self) -> str:
        return f"{self.feature} ({self.where})"


def node_label(drawable, index: int) -> str:
    """How messages name a drawable's node: its name, else its place in the traversal."""
    name = getattr(drawable.node, "name", None)
    return f"node {name!r}" if name else f"node #{index}"


def describe(items) -> str:
    """``feature (where, where, ...); feature (...)``: each feature once, its places in
    order met, at most five named."""
    places: dict[str, list[str]] = {}
    for item in items:
        seen = places.setdefault(item.feature, [])
        if item.where not in seen:
            seen.append(item.where)
    parts = []
    for feature, where in places.items():
        shown = ", ".join(where[:5]) + (f" and {len(where) - 5} more" if len(where) > 5 else "")
        parts.append(f"{feature} ({shown})")
    return "; ".join(parts)


def check_method(method) -> str:
    if method not in METHODS:
        raise ArgumentError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    return method


def prefers_raytrace(scene) -> bool:
    """Whether ``auto`` would ray-trace this scene, given that the ray tracer can
    draw all of it: a scene file that uses a command only HW3 (the course's ray
    tracer) has. A file with neither dialect's own commands is neutral and
    rasterized, as is a scene made in Python (unless it says ``dialect="hw3"``)."""
    commands = getattr(scene, "dialect_commands", None)
    if commands is None:
        return getattr(scene, "dialect", None) == "hw3"
    return "hw3" in commands


#: What the rasterizer cannot draw, by the name the render asks for it by (its
#: whole list: it draws everything a scene can hold but a camera's lens).
RASTER_REFUSES = {"aperture": "camera aperture (depth of field: the rasterizer projects through a pinhole)"}

#: What each method's refusal advises instead.
_INSTEAD = {"raster": "render with method='pathtrace'",
            "raytrace": "render with method='raster' (or 'auto', which chooses the rasterizer for such frames)",
            "pathtrace": "render with method='raster'"}


def raster_unsupported(options=()) -> list[Unsupported]:
    """The rasterizer's list for a frame whose render asks for ``options``."""
    return [Unsupported(RASTER_REFUSES[name], "the camera") for name in options if name in RASTER_REFUSES]


def choose_method(method: str, scene, unsupported: dict, compute: bool = True) -> str:
    """``raster``, ``raytrace`` or ``pathtrace`` for a frame of ``scene``.

    ``unsupported`` maps a method to a callable giving its list for the frame
    (worked out only when needed; a method not in it draws everything). ``auto``
    ray-traces where :func:`prefers_raytrace`, the GL has compute shaders
    (``compute``) and the ray tracer's list is empty, and rasterizes otherwise; it
    never path-traces. The method chosen or asked for must have an empty list,
    else it is an ArgumentError naming each feature and where it is."""
    check_method(method)
    lists: dict[str, list] = {}

    def missing(m: str) -> list:
        if m not in lists:
            lists[m] = unsupported[m]() if m in unsupported else []
        return lists[m]

    if method == "auto":
        method = "raytrace" if compute and prefers_raytrace(scene) and not missing("raytrace") else "raster"
    if missing(method):
        raise ArgumentError(f"method {method!r} cannot draw: {describe(missing(method))}; {_INSTEAD[method]}")
    return method

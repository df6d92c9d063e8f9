"""The viewer's keys as data: one table of bindings, from which both the key handling
(:func:`action_for`) and the help text (:func:`keys_help`) are made.

A key is named as :meth:`renderer.viewer.Viewer.press` takes it: its character
(``"w"``, ``"+"``), or a name for keys without one (``"escape"``, ``"left"``,
``"home"``, ``"f1"``). Nothing here needs a window or OpenGL, so ``renderer view
--help`` lists the keys without loading GLFW.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..scene.light import MAX_LIGHTS

ORBIT_KEY_DEGREES = 5.0  # an arrow key turns the orbit camera by this much
LIGHT_KEYS = 12  # F1 ... F12 switch lights 1 ... 12 (and "f13" ... by name, up to MAX_LIGHTS)


@dataclass(frozen=True)
class Binding:
    """``keys`` do ``action`` (a method of the viewer, ``_do_<action>``, given
    ``argument``) under ``controls`` (``"orbit"``, ``"course"``, or ``None``: both)."""

    keys: tuple[str, ...]
    action: str
    argument: object = None
    controls: str | None = None


@dataclass(frozen=True)
class HelpLine:
    keys: str
    text: str


BINDINGS: tuple[Binding, ...] = (
    Binding(("escape", "q", "\x1b"), "quit"),
    # orbit controls
    Binding(("left",), "orbit_turn", ((0, 1, 0), -ORBIT_KEY_DEGREES), "orbit"),
    Binding(("right",), "orbit_turn", ((0, 1, 0), ORBIT_KEY_DEGREES), "orbit"),
    Binding(("up",), "orbit_turn", ((1, 0, 0), -ORBIT_KEY_DEGREES), "orbit"),
    Binding(("down",), "orbit_turn", ((1, 0, 0), ORBIT_KEY_DEGREES), "orbit"),
    Binding(("+", "="), "orbit_zoom", 1, "orbit"),
    Binding(("-", "_"), "orbit_zoom", -1, "orbit"),
    Binding(("r", "home"), "orbit_reset", None, "orbit"),
    # course controls: the HW2 viewer's own keys, handled by CourseControls
    Binding(("left", "right", "up", "down", "+", "-", "t", "s", "v", "r", "g"), "course_key", None, "course"),
    # both
    Binding(("1",), "shading", "flat"),
    Binding(("2",), "shading", "gouraud"),
    Binding(("3",), "shading", "phong"),
    Binding(("0",), "shading", None),
    Binding(("i",), "next_illumination"),
    Binding(("w",), "toggle_wireframe"),
    Binding(("m",), "toggle_grid"),
    Binding(("e",), "toggle_edges"),
    Binding(("n",), "next_normals"),
    Binding(("o",), "toggle_shadows"),
    Binding(("l",), "toggle_lights"),
    *(Binding((f"f{i + 1}",), "toggle_light", i) for i in range(MAX_LIGHTS)),
    Binding(("p",), "screenshot"),
    Binding(("h",), "help"),
)

HELP = {
    "orbit controls (default)": (
        HelpLine("left drag", "orbit (trackball) about the scene's centre"),
        HelpLine("right / middle drag, shift + left drag", "pan"),
        HelpLine("scroll", "zoom"),
        HelpLine("arrows", f"orbit by {ORBIT_KEY_DEGREES:g} degrees"),
        HelpLine("+ / -", "zoom in / out"),
        HelpLine("r, Home", "reset the view"),
    ),
    "course controls (--controls course, HW2's keys)": (
        HelpLine("arrows", "view mode: rotate the eye about the origin by `amount` degrees; "
                           "translate/scale mode: move/scale the scene by amount x 0.01"),
        HelpLine("+ / -", "amount + 1 / - 1 (starts at 5)"),
        HelpLine("v / t / s", "view / translate / scale mode"),
        HelpLine("r", "reset eye, up, amount, mode, translation and scale"),
    ),
    "both": (
        HelpLine("1 / 2 / 3", "flat / Gouraud / Phong shading for every object (0: each object's own)"),
        HelpLine("i", "next illumination model: phong, blinn-phong, torrance-sparrow, each object's own"),
        HelpLine("w", "wireframe on/off"),
        HelpLine("m", "multi-view on/off: this view with front, top and side views, as a grid"),
        HelpLine("e", "edges over the shaded surfaces on/off (one pass, a geometry shader)"),
        HelpLine("n", "normals as lines: per vertex, per face, off"),
        HelpLine("o", "shadow maps on/off (on to start for HW3 files and `shadows on`)"),
        HelpLine("l", "all lights on/off"),
        HelpLine(f"F1 ... F{LIGHT_KEYS}", f"light 1 ... {LIGHT_KEYS} on/off"),
        HelpLine("p", "save a screenshot (PNG of exactly what is shown)"),
        HelpLine("h", "print these keys"),
        HelpLine("Escape, q", "quit"),
    ),
}
_HELP_CONTROLS = {"orbit controls (default)": "orbit", "course controls (--controls course, HW2's keys)": "course",
                  "both": None}


def _table(controls: str) -> dict[str, Binding]:
    table: dict[str, Binding] = {}
    for binding in BINDINGS:
        if binding.controls in (None, controls):
            for key in binding.keys:
                table.setdefault(key, binding)  # the first binding of a key wins
    return table


_TABLES = {controls: _table(controls) for controls in ("orbit", "course")}


def action_for(key: str, controls: str) -> Binding | None:
    """The binding of ``key`` under ``controls``, or None when the key does nothing."""
    return _TABLES[controls].get(key)


#: A browser's names for the keys named here (``KeyboardEvent.key``, as the page of
#: ``renderer serve`` and jupyter_rfb send them); a single character is itself.
DOM_KEYS = {"ArrowLeft": "left", "ArrowRight": "right", "ArrowUp": "up", "ArrowDown": "down",
            "Escape": "escape", "Esc": "escape", "Home": "home",
            **{f"F{i}": f"f{i}" for i in range(1, MAX_LIGHTS + 1)}}


def key_name(dom_key: str) -> str | None:
    """The name :func:`action_for` takes for a browser's ``KeyboardEvent.key``:
    ``"ArrowLeft"`` is ``"left"``, ``"F1"`` is ``"f1"``, a character is itself;
    None for keys with no binding by that name (``"Shift"``, ``"Tab"``...)."""
    if len(dom_key) == 1:
        return dom_key
    return DOM_KEYS.get(dom_key)


def keys_help(controls: str | None = None) -> str:
    """The keys, as ``renderer view --help`` and the ``h`` key list them."""
    sections = [(title, lines) for title, lines in HELP.items()
                if _HELP_CONTROLS[title] is None or controls in (None, _HELP_CONTROLS[title])]
    width = max(len(line.keys) for _, lines in sections for line in lines)
    out = []
    for title, lines in sections:
        out.append(f"{title}:")
        out += [f"  {line.keys.ljust(width)}  {line.text}" for line in lines]
    return "\n".join(out)

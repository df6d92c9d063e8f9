"""What input does to a view, without a window or OpenGL: :class:`ViewSession`.

One session is one view of a scene: its camera controls (the orbit camera, or the
course's HW2 keys), the :class:`~renderer.viewer.state.ViewState` the other keys
change, and the multi-view switch. Keys go through the one key table
(:mod:`renderer.viewer.keys`), the mouse through :meth:`ViewSession.button`,
:meth:`~ViewSession.move` and :meth:`~ViewSession.scroll`. The GLFW window
(:class:`~renderer.viewer.viewer.Viewer`) and the browser's views
(:mod:`renderer.web`) each hold a session, so a key means the same in both.

The actions that only a front end can carry out (``quit``, ``screenshot``,
``help``) are handed back by :meth:`ViewSession.press` for it to do.
"""

from __future__ import annotations

from ..controls.orbit import OrbitCamera
from ..errors import ArgumentError, RendererError
from ..math import transforms
from ..render.grid import axis_cameras
from ..render.passes import NORMAL_LINES
from ..scene.camera import Camera
from ..scene.graph import Scene
from ..scene.light import MAX_LIGHTS
from ..scene.material import ILLUMINATIONS
from .keys import Binding, action_for
from .state import ViewState

CONTROLS = ("orbit", "course")
#: Actions of the key table that the front end carries out (a window closes, a page
#: downloads its picture); :meth:`ViewSession.press` returns them undone.
FRONT_END_ACTIONS = frozenset({"quit", "screenshot", "help"})


class ViewSession:
    """The state of one interactive view of ``scene`` and what input does to it.

    ``controls`` is ``"orbit"`` (trackball, pan, zoom) or ``"course"`` (the HW2
    viewer's keys, no mouse). ``grid_cameras``: the other cells of the multi-view
    layout (default front, top and side views); given, the layout is on from the
    start. ``camera`` is the view to start from (default: the scene's own camera,
    else one that frames the scene). ``grid_allowed=False`` makes the ``m`` key do nothing (a stereo window).
    ``changes`` counts the changes to what the view shows, so a front end can tell
    whether its last frame is still current.
    """

    def __init__(self, scene: Scene, controls: str = "orbit", *, srgb: bool = False, grid_cameras=None,
                 grid_allowed: bool = True, camera: Camera | None = None):
        if controls not in CONTROLS:
            raise ArgumentError(f"controls must be one of {', '.join(CONTROLS)}, got {controls!r}")
        self.scene = scene
        self.controls = controls
        self.state = ViewState(srgb=srgb, shadows=bool(getattr(scene, "shadows", False)))
        self.grid_cameras = None if grid_cameras is None else list(grid_cameras)
        if self.grid_cameras is not None and not all(isinstance(c, Camera) for c in self.grid_cameras):
            raise ArgumentError("grid_cameras must be a sequence of renderer.Camera")
        self.grid_allowed = bool(grid_allowed)
        self.grid = bool(self.grid_cameras) and self.grid_allowed
        if camera is not None and not isinstance(camera, Camera):
            raise ArgumentError(f"camera must be a renderer.Camera or None, got {type(camera).__name__}")
        self.orbit = OrbitCamera.from_scene(scene, camera)
        self.course = None
        if controls == "course":
            from types import SimpleNamespace

            from ..controls.course import CourseControls

            try:
                self.course = CourseControls.from_scene(scene if camera is None else SimpleNamespace(camera=camera))
            except ValueError as exc:
                raise RendererError(f"--controls course: {exc}") from None
        self.drag: str | None = None  # "orbit" or "pan" while a button is held
        self.cursor: tuple[float, float] | None = None
        self.changes = 0

    # keys ---------------------------------------------------------------------------
    def press(self, key: str) -> Binding | None:
        """Apply one key by name (``"left"``, ``"escape"``, ``"f1"``, ...) or
        character, as the key table binds it under this session's controls. Returns
        the binding (None: the key does nothing); a front-end action
        (:data:`FRONT_END_ACTIONS`) is returned without being done."""
        binding = action_for(key, self.controls)
        if binding is None:
            return None
        if binding.action not in FRONT_END_ACTIONS:
            getattr(self, "_do_" + binding.action)(key if binding.action == "course_key" else binding.argument)
            self.changes += 1
        return binding

    def _do_course_key(self, key: str) -> None:
        self.course.press(key)

    def _do_orbit_turn(self, axis_degrees) -> None:
        axis, degrees = axis_degrees
        self.orbit.rotate(transforms.rotate(axis, degrees))

    def _do_orbit_zoom(self, steps: int) -> None:
        self.orbit.zoom(steps)

    def _do_orbit_reset(self, _) -> None:
        self.orbit.reset()

    def _do_shading(self, shading: str | None) -> None:
        self.state.shading = shading

    def _do_next_illumination(self, _) -> None:
        cycle = (*ILLUMINATIONS, None)
        self.state.illumination = cycle[(cycle.index(self.state.illumination) + 1) % len(cycle)]

    def _do_toggle_grid(self, _) -> None:
        if self.grid_allowed:
            self.grid = not self.grid

    def _do_toggle_wireframe(self, _) -> None:
        self.state.wireframe = not self.state.wireframe

    def _do_toggle_shadows(self, _) -> None:
        self.state.shadows = not self.state.shadows

    def _do_toggle_edges(self, _) -> None:
        self.state.edges = not self.state.edges

    def _do_next_normals(self, _) -> None:
        cycle = (None, *NORMAL_LINES)
        self.state.normal_lines = cycle[(cycle.index(self.state.normal_lines) + 1) % len(cycle)]

    def _do_toggle_lights(self, _) -> None:
        self.state.lights_on = not self.state.lights_on

    def _do_toggle_light(self, index: int) -> None:
        self.state.lights_off ^= {index}

    # the mouse ----------------------------------------------------------------------
    def button(self, button: str, pressed: bool, shift: bool = False) -> None:
        """A mouse button (``"left"``, ``"right"``, ``"middle"``) pressed or
        released: a left drag orbits, a right or middle one (or shift + left) pans.
        The course's controls have no mouse."""
        if self.course is not None:
            return
        if not pressed:
            self.drag = None
        elif button == "left" and not shift:
            self.drag = "orbit"
        else:
            self.drag = "pan"

    def move(self, x: float, y: float, width: float, height: float) -> bool:
        """The cursor at (x, y) in a ``width`` x ``height`` view (screen units, y
        down); True if a drag moved the camera."""
        previous, self.cursor = self.cursor, (float(x), float(y))
        if self.drag is None or previous is None or previous == self.cursor or width <= 0 or height <= 0:
            return False
        (x0, y0), (x1, y1) = previous, self.cursor
        if self.drag == "orbit":
            self.orbit.drag(x0, y0, x1, y1, width, height)
        else:
            self.orbit.pan(x1 - x0, y1 - y0, height)
        self.changes += 1
        return True

    def scroll(self, steps: float) -> bool:
        """Zoom by ``steps`` wheel steps (positive: closer); True if it did."""
        if self.course is not None or not steps:
            return False
        self.orbit.zoom(steps)
        self.changes += 1
        return True

    # what is drawn ------------------------------------------------------------------
    def camera(self) -> Camera:
        """The camera of the current view."""
        return self.course.camera() if self.course is not None else self.orbit.camera()

    def object_transform(self):
        """The course's translate/scale controls (None under the orbit controls)."""
        return self.course.object_transform() if self.course is not None else None

    def cameras(self, cell_aspect: float) -> list[Camera]:
        """The cameras of the multi-view layout, one per cell, row-major from the
        top left: the interactive one, then ``grid_cameras`` (default: front, top
        and side orthographic views of the whole scene, for cells of
        ``cell_aspect``)."""
        return [self.camera(), *(self.grid_cameras or axis_cameras(self.scene, cell_aspect))]

    def lights(self) -> list[int] | None:
        """The indices of the scene's lights that are on (None: all of them), as
        :meth:`~renderer.render.offscreen.OffscreenRenderer.render` takes them."""
        state = self.state
        if state.lights_on and not state.lights_off:
            return None
        return [i for i in range(MAX_LIGHTS) if state.light_enabled(i)]

    def render_options(self) -> dict:
        """The keyword arguments of ``OffscreenRenderer.render`` that draw this
        view as the window draws it (besides the camera and object transform)."""
        state = self.state
        return dict(shading=state.shading, illumination=state.illumination, wireframe=state.wireframe,
                    edges=state.edges, normal_lines=state.normal_lines, shadows=state.shadows,
                    lights=self.lights())

    def status(self) -> str:
        """One line: the course controls' state (under them) and the view state."""
        parts = [self.course.status()] if self.course is not None else []
        if self.grid:
            parts.append("multi-view")
        parts.append(self.state.summary())
        return " | ".join(parts)

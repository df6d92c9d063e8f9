from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared" / "cse167x"


def pytest_addoption(parser):
    parser.addoption("--soak", action="store_true", help="run the full-length soak tests")


@pytest.fixture(scope="session")
def shared_dir() -> Path:
    """The course's conformance data, beside the checkout; tests skip without it."""
    if not SHARED.is_dir():
        pytest.skip(f"course data not found at {SHARED}")
    return SHARED


@pytest.fixture(scope="session")
def gl_available():
    from renderer.gl.context import create_context
    from renderer.errors import GLUnavailableError

    try:
        gl = create_context()
    except GLUnavailableError as exc:
        pytest.skip(f"no OpenGL: {exc}")
    gl.release()
    return True


@pytest.fixture
def make_renderer(gl_available):
    """Factory for OffscreenRenderers that are closed after the test."""
    from renderer.offscreen import OffscreenRenderer

    made = []

    def make(width=64, height=64, samples=1, backend=None):
        r = OffscreenRenderer(width, height, samples=samples, backend=backend)
        made.append(r)
        return r

    yield make
    for r in made:
        r.close()

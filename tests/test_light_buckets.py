"""Programs are compiled for light capacities of 2, 8 and 64 (renderer.render.variants.
LIGHT_BUCKETS): every count, at and across each capacity's edge, lights as the
equation says (re-evaluated in numpy by test_shading's model), and the right
capacity is the one used."""

from __future__ import annotations

import numpy as np
import pytest

from renderer import Material, PointLight
from renderer.render.variants import LIGHT_BUCKETS, light_bucket

from test_shading import H, W, camera, pixels, quad_scene, shade, world_of


def test_the_buckets():
    assert LIGHT_BUCKETS == (2, 8, 64)
    assert [light_bucket(n) for n in (0, 1, 2, 3, 8, 9, 64)] == [2, 2, 2, 8, 8, 64, 64]


@pytest.mark.parametrize("count", [1, 2, 3, 8, 9, 17])
def test_every_count_lights_as_the_equation_says(make_renderer, count):
    r = make_renderer(W, H)
    m = Material(ambient=(0, 0, 0), diffuse=(1, 1, 1))
    rng = np.random.default_rng(count)
    lights = [PointLight((x, y, 0.5 + z), (c, c * 0.6, 0.2), attenuation=(1, 0, 3))
              for x, y, z, c in zip(rng.uniform(-1, 1, count), rng.uniform(-1, 1, count), rng.uniform(0, 1, count),
                                    rng.uniform(0.1, 0.4, count))]
    image = r.render(quad_scene(m, lights), camera())
    for row, col in [(10, 10), (32, 32), (50, 20), (5, 60)]:
        assert pixels(image, row, col) == pytest.approx(shade(world_of(row, col), (0, 0, 1), m, lights), abs=2 / 255)
    used = {v.output.lights for v in r._frames.drawer._variants}
    assert used == {light_bucket(count)}


def test_a_frame_compiles_only_what_it_needs_and_a_change_of_lights_compiles_the_rest_once(make_renderer):
    """With the lights as the first frame had them, only the variants drawn are
    compiled; the first change of the lights compiles the new variant with its
    companions (every capacity, with and without spot code), so that later
    changes compile nothing."""
    from renderer.gl.context import release_pooled_contexts
    from renderer.scene.light import SpotLight

    release_pooled_contexts()  # a context whose library holds nothing yet
    r = make_renderer(W, H)
    m = Material(ambient=(0, 0, 0), diffuse=(1, 1, 1))
    one = [PointLight((0, 0, 1), (0.5, 0.5, 0.5))]
    for _ in range(3):
        r.render(quad_scene(m, one), camera())
    programs = r._frames.drawer.programs
    assert len(programs) == 1
    many = one * 5  # another capacity: the new variant and its companions
    r.render(quad_scene(m, many), camera())
    assert len(programs) == 2 * len(LIGHT_BUCKETS)
    for lights in (one, one * 12, [SpotLight(position=(0, 0, 1), direction=(0, 0, -1), color=(1, 1, 1), cutoff=30.0)]):
        image = r.render(quad_scene(m, lights), camera())
        assert image[..., :3].max() > 0
    assert len(programs) == 2 * len(LIGHT_BUCKETS)

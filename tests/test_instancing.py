"""Instanced draws (renderer.gl.draw.draw_batches): consecutive objects that share a
mesh and a program are one draw call with per-instance matrices and materials, and
the image is the one per-object draws give, pixel for pixel."""

from __future__ import annotations

import numpy as np
import pytest

from renderer import (Camera, DirectionalLight, Material, PointLight, Scene, Texture, checkerboard, shapes,
                      transforms as T)


def crowd(count=120, shading="phong", texture=None, mirror_every=0):
    rng = np.random.default_rng(7)
    ball = shapes.sphere(0.3, 12, 8)
    ball_uv = shapes.plane(0.5, 0.5) if texture is not None else None
    scene = Scene(background=(0.05, 0.05, 0.1))
    for i in range(count):
        x, y = i % 12 - 5.5, i // 12 - 4.5
        m = T.translate(x * 0.8, y * 0.8, -rng.uniform(0, 2)) @ T.rotate((0, 1, 0), 31.0 * i)
        if mirror_every and i % mirror_every == 0:
            m = m @ T.scale(-1, 1, 1)
        kwargs = dict(diffuse=tuple(rng.uniform(0.1, 0.9, 3)), specular=tuple(rng.uniform(0, 1, 3)),
                      shininess=float(rng.uniform(5, 80)), emission=tuple(rng.uniform(0, 0.1, 3)), shading=shading)
        if texture is not None:
            kwargs.update(texture=texture, uv_scale=(1 + i % 3, 1 + i % 2))
        scene.add(ball if ball_uv is None else ball_uv, matrix=m, material=Material(**kwargs))
    scene.add(PointLight(position=(3, 4, 6), color=(1, 0.9, 0.8), attenuation=(1, 0.02, 0.01)))
    scene.add(DirectionalLight(direction=(-1, 1, 2), color=(0.2, 0.2, 0.3)))
    return scene


CAMERA = Camera.perspective(45, near=1, far=30).look_at((0, 0, 9), (0, 0, -1), (0, 1, 0))


def both_ways(r, scene, render=None):
    render = render or (lambda: r.render(scene, CAMERA))
    drawer = r._frames.drawer
    drawer.instancing = True
    instanced = render()
    calls = drawer.draw_calls
    drawer.instancing = False
    separate = render()
    assert drawer.draw_calls == len(scene.collect()[0])
    drawer.instancing = True
    return instanced, separate, calls


@pytest.mark.parametrize("samples", [1, 4])
def test_instanced_draws_match_per_object_draws(make_renderer, samples):
    r = make_renderer(160, 120, samples=samples)
    instanced, separate, calls = both_ways(r, crowd())
    assert calls == 1  # 120 objects, one mesh, one program: one call
    assert (instanced[..., :3] != (13, 13, 26)).any(axis=2).mean() > 0.3
    np.testing.assert_array_equal(instanced, separate)


def test_more_objects_than_one_call_holds_are_split_and_each_keeps_its_material(make_renderer):
    """MAX_INSTANCES materials fit one call's block: 600 objects sharing one mesh are
    three calls (256 + 256 + 88), each object in its own colour, as drawn one by one."""
    from renderer.scene.mesh import MAX_INSTANCES

    assert MAX_INSTANCES == 256
    r = make_renderer(240, 180)
    scene = Scene(background=(0, 0, 0))
    ball = shapes.sphere(0.2, 8, 6)
    rng = np.random.default_rng(3)
    for i in range(600):
        x, y = i % 30 - 14.5, i // 30 - 9.5
        scene.add(ball, matrix=T.translate(x * 0.5, y * 0.5, -4.0),
                  material=Material(ambient=(0, 0, 0), emission=tuple(rng.uniform(0.1, 1.0, 3))))
    camera = Camera.orthographic(7.6, 5.7, near=1, far=10).look_at((0, 0, 0), (0, 0, -1), (0, 1, 0))
    instanced, separate, calls = both_ways(r, scene, lambda: r.render(scene, camera))
    assert calls == 3
    np.testing.assert_array_equal(instanced, separate)
    # the ball centres show their own emission: the last ones (the third call) too
    for i in (0, 255, 256, 511, 512, 599):
        x, y = i % 30 - 14.5, i // 30 - 9.5
        col, row = int(round((x * 0.5 + 7.6) / 15.2 * 240 - 0.5)), int(round((5.7 - y * 0.5) / 11.4 * 180 - 0.5))
        expected = 255 * np.asarray(scene.nodes[i].material.emission)
        assert np.abs(instanced[row, col, :3] - expected).max() <= 1.5, (i, instanced[row, col], expected)


@pytest.mark.parametrize("shading", ["flat", "gouraud"])
def test_per_vertex_shading_instanced(make_renderer, shading):
    r = make_renderer(96, 72)
    instanced, separate, calls = both_ways(r, crowd(60, shading=shading))
    assert calls == 1
    np.testing.assert_array_equal(instanced, separate)


def test_textured_instances_keep_their_own_uv_scale(make_renderer):
    r = make_renderer(128, 96)
    board = Texture(checkerboard(64, 4), filter="nearest")
    instanced, separate, calls = both_ways(r, crowd(48, texture=board))
    assert calls == 1
    np.testing.assert_array_equal(instanced, separate)


def test_mirrored_instances_break_the_run(make_renderer):
    """Every fourth object is mirrored (clockwise winding): it cannot share a call
    with its neighbours, and the runs between still do."""
    r = make_renderer(96, 72)
    scene = crowd(40, mirror_every=4)
    instanced, separate, calls = both_ways(r, scene)
    assert calls == 20  # 10 mirrored singles and the 10 runs of 3 between them
    np.testing.assert_array_equal(instanced, separate)


def test_instanced_depth_matches(make_renderer):
    r = make_renderer(96, 72)
    scene = crowd(60)
    instanced, separate, calls = both_ways(r, scene, lambda: r.render_depth(scene, CAMERA))
    assert calls == 1
    np.testing.assert_array_equal(instanced, separate)
    assert np.isfinite(instanced).mean() > 0.15

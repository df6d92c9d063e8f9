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


# Multi-draw indirect (renderer/gl/mesh_pool.py): objects with meshes of their own,
# pooled into shared buffers, drawn many meshes a call.

def own_meshes(count=300, seed=5, start=0):
    """``count`` objects in a grid, each with a mesh of its own (spheres of
    different tessellations and radii, so the pool's slots differ in size) and an
    emission of its own; returns the scene and each object's expected colour."""
    rng = np.random.default_rng(seed)
    scene = Scene(background=(0, 0, 0))
    colours = []
    for i in range(count):
        x, y = i % 30 - 14.5, i // 30 - 9.5
        ball = shapes.sphere(0.15 + 0.05 * rng.uniform(), 6 + (i + start) % 5, 4 + (i + start) % 3)
        emission = tuple(rng.uniform(0.1, 1.0, 3))
        colours.append(emission)
        scene.add(ball, matrix=T.translate(x * 0.5, y * 0.5, -4.0),
                  material=Material(ambient=(0, 0, 0), diffuse=(0, 0, 0), specular=(0, 0, 0), emission=emission))
    return scene, colours


GRID_CAMERA = Camera.orthographic(7.6, 5.7, near=1, far=10).look_at((0, 0, 0), (0, 0, -1), (0, 1, 0))


def grid_pixel(i):
    x, y = i % 30 - 14.5, i // 30 - 9.5
    return int(round((5.7 - y * 0.5) / 11.4 * 180 - 0.5)), int(round((x * 0.5 + 7.6) / 15.2 * 240 - 0.5))


def pooled_and_not(r, render):
    drawer = r._frames.drawer
    drawer.multi_draw = True
    pooled = render()
    calls = drawer.draw_calls
    drawer.multi_draw = False
    alone = render()
    alone_calls = drawer.draw_calls
    drawer.multi_draw = True
    return pooled, alone, calls, alone_calls


@pytest.mark.parametrize("samples", [1, 4])
def test_objects_with_their_own_meshes_are_drawn_a_few_calls_each_in_its_colour(make_renderer, samples):
    """300 objects, 300 meshes: without the pool one call each; with it one
    multi-draw call per MAX_INSTANCES objects (256 + 44), the same image, and each
    ball's centre its own emission."""
    r = make_renderer(240, 180, samples=samples)
    scene, colours = own_meshes()
    pooled, alone, calls, alone_calls = pooled_and_not(r, lambda: r.render(scene, GRID_CAMERA))
    assert (calls, alone_calls) == (2, 300)
    np.testing.assert_array_equal(pooled, alone)
    for i in (0, 1, 137, 255, 256, 299):
        row, col = grid_pixel(i)
        assert np.abs(pooled[row, col, :3] - 255 * np.asarray(colours[i])).max() <= 1.5, (i, pooled[row, col])


def test_without_indirect_draws_each_instanced_call_writes_its_rows_and_meshes_are_not_shared(make_renderer):
    """A context older than GL 4.3 (a window on some systems, macOS's 4.1) has no
    multi-draw-indirect: instanced calls draw as before and each mesh is its own call."""
    r = make_renderer(240, 180)
    scene, _ = own_meshes(40)
    drawer = r._frames.drawer
    pooled = r.render(scene, GRID_CAMERA)
    drawer.indirect = False
    try:
        plain = r.render(scene, GRID_CAMERA)
        assert drawer.draw_calls == 40
        shared = r.render(crowd(30), CAMERA)  # one mesh: still one instanced call
        assert drawer.draw_calls == 1
    finally:
        drawer.indirect = True
    np.testing.assert_array_equal(pooled, plain)
    np.testing.assert_array_equal(shared, r.render(crowd(30), CAMERA))


def test_pooled_geometry_outputs_keep_each_objects_id_and_depth(make_renderer):
    r = make_renderer(240, 180)
    scene, _ = own_meshes(120)
    for i, node in enumerate(scene.nodes):
        node.id = 1000 + i
    render = lambda: r.render(scene, GRID_CAMERA, outputs=("color", "depth", "instance"))  # noqa: E731
    pooled, alone, calls, _ = pooled_and_not(r, render)
    for name in ("color", "depth", "instance"):
        np.testing.assert_array_equal(pooled[name], alone[name])
    for i in (0, 59, 119):
        row, col = grid_pixel(i)
        assert pooled["instance"][row, col] == 1000 + i
        assert abs(pooled["depth"][row, col] - 4.0) < 0.21  # the ball's front, within its radius


def test_the_pool_grows_and_forgets_meshes_that_are_gone(make_renderer):
    """More vertices than the pool starts with (it doubles, its old contents kept),
    then a second scene of new meshes while the first one's are collected (the pool
    compacts to the live ones): every frame as drawn one call an object."""
    import gc

    r = make_renderer(240, 180)
    for seed in (1, 2, 3):
        scene, colours = own_meshes(300, seed=seed, start=seed)
        for node in scene.nodes:  # finer meshes: 300 x ~300 vertices, past the first capacity (16k)
            node.mesh = shapes.sphere(0.2 + 0.001 * seed, 20 + (seed % 3), 14)
        pooled, alone, calls, _ = pooled_and_not(r, lambda: r.render(scene, GRID_CAMERA))
        np.testing.assert_array_equal(pooled, alone)
        assert calls == 2
        row, col = grid_pixel(299)
        assert np.abs(pooled[row, col, :3] - 255 * np.asarray(colours[299])).max() <= 1.5
        pools = list(r._frames.drawer.pools._pools.values())
        assert len(pools) == 1 and pools[0].generation >= 1
        # what it holds: this scene's meshes, and at most one scene's before them (compacted away when it grows)
        vertices = sum(len(n.mesh.positions) for n in scene.nodes)
        assert vertices <= pools[0]._vertices <= 2 * vertices + 1
        del scene, pooled, alone
        gc.collect()


def test_a_run_breaks_where_the_meshes_layout_differs(make_renderer):
    """A textured mesh (texture coordinates) and an untextured one have different
    vertex layouts: alternating them, no two neighbours share a pool."""
    r = make_renderer(96, 72)
    scene = Scene(background=(0, 0, 0))
    for i in range(6):
        mesh = shapes.sphere(0.3, 8, 6) if i % 2 else shapes.cube(0.4)
        if i % 2:
            mesh = type(mesh)(mesh.positions, mesh.normals, indices=mesh.indices)
        scene.add(mesh, matrix=T.translate(i - 2.5, 0, -4), material=Material(emission=(0.5, 0.2, 0.1)))
    camera = Camera.perspective(60, near=1, far=10).look_at((0, 0, 0), (0, 0, -1), (0, 1, 0))
    pooled, alone, calls, alone_calls = pooled_and_not(r, lambda: r.render(scene, camera))
    np.testing.assert_array_equal(pooled, alone)
    layouts = {tuple(name for _, _, name in r._frames.drawer.meshes.get(n.mesh).content) for n in scene.nodes}
    assert len(layouts) == 2
    assert calls == alone_calls == 6


def test_a_materials_key_is_kept_until_a_field_is_set():
    """The drawer asks every material for its key every frame: the same object while
    nothing changed, a new one (and unequal) once a field is set; a copy made by
    pickling works its own out again (the key holds object ids)."""
    import pickle

    from renderer import PbrMaterial

    for m, field, value in ((Material(diffuse=(0.2, 0.3, 0.4)), "diffuse", (0.5, 0.3, 0.4)),
                            (PbrMaterial(base_color=(1, 0, 0, 1)), "roughness", 0.25)):
        first = m.key()
        assert m.key() is first
        setattr(m, field, value)
        assert m.key() != first
        copy = pickle.loads(pickle.dumps(m))
        assert "_key" not in copy.__dict__ and copy.key() == m.key()


def test_a_material_changed_in_place_between_frames_is_drawn_changed(make_renderer):
    r = make_renderer(64, 48)
    scene, colours = own_meshes(30)
    for node in scene.nodes:
        node.material.emission = (0.2, 0.4, 0.6)
    before = r.render(scene, GRID_CAMERA)
    scene.nodes[0].material.emission = (1.0, 0.0, 0.0)
    after = r.render(scene, GRID_CAMERA)
    changed = np.argwhere((before != after).any(axis=2))
    assert len(changed) > 0
    row, col = grid_pixel(0)
    row, col = row * 48 // 180, col * 64 // 240
    assert after[row, col, 0] == 255 and after[row, col, 1] == 0

"""Culling what cannot be seen (renderer.render.culling): back faces of closed
meshes and objects outside the view frustum are skipped without changing a pixel.

The expectations are independent of the culling code: a mesh's closedness is known
from how it was built, "identical" means equal to the same render with culling
forced off (``double_sided=True``), and a skipped object is one whose box lies
behind the camera by construction."""

from __future__ import annotations

import numpy as np
import pytest

from renderer import Camera, DirectionalLight, Material, Mesh, PointLight, Scene, shapes, transforms as T
from renderer.render.frame import setup_frame


def test_closed_meshes_are_recognized():
    for mesh in (shapes.cube(), shapes.sphere(), shapes.sphere(1, 64, 32), shapes.torus(), shapes.cylinder(),
                 shapes.cone()):
        assert mesh.closed, mesh
        # the shapes declare it; the same arrays without the declaration are judged closed too
        assert Mesh(mesh.positions, mesh.normals, indices=mesh.indices).closed, mesh
    for mesh in (shapes.plane(), shapes.cylinder(caps=False), shapes.cone(cap=False)):
        assert not mesh.closed and not Mesh(mesh.positions, indices=mesh.indices).closed, mesh
    cube = shapes.cube()
    tris = cube.triangles()
    open_meshes = {
        "plane": shapes.plane(),
        "open cylinder": shapes.cylinder(caps=False),
        "inside out": Mesh(cube.positions, indices=tris[:, ::-1]),  # closed, but facing in
        "a face missing": Mesh(cube.positions, indices=tris[2:]),
        "a face flipped": Mesh(cube.positions, indices=np.vstack([tris[:2, ::-1], tris[2:]])),
        "lines": Mesh(cube.positions, mode="lines"),
    }
    for name, mesh in open_meshes.items():
        assert not mesh.closed, name


def lit_scene(material_kwargs=None, matrix=None):
    scene = Scene(background=(0.1, 0.2, 0.3))
    kw = material_kwargs or {}
    placements = [(shapes.cube(1.2), T.translate(-1.6, 0, 0) @ T.rotate((1, 1, 0), 30)),
                  (shapes.sphere(0.8, 24, 16), T.translate(0, 0.2, -0.5)),
                  (shapes.torus(0.7, 0.25), T.translate(1.6, 0, 0) @ T.rotate((1, 0, 0), 60))]
    for mesh, placed in placements:
        m = placed if matrix is None else matrix @ placed
        scene.add(mesh, matrix=m, material=Material(diffuse=(0.7, 0.5, 0.3), specular=(0.5, 0.5, 0.5),
                                                    shininess=30, **kw))
    scene.add(PointLight(position=(2, 3, 4), color=(1, 1, 1)))
    scene.add(DirectionalLight(direction=(-1, 0.5, 1), color=(0.3, 0.3, 0.4)))
    return scene


CAMERA = Camera.perspective(40, near=0.5, far=30).look_at((0.5, 1.5, 7), (0, 0, 0), (0, 1, 0))


@pytest.mark.parametrize("samples", [1, 4])
def test_culled_closed_meshes_render_identically(make_renderer, samples):
    r = make_renderer(160, 120, samples=samples)
    culled = r.render(lit_scene(), CAMERA)
    two_sided = r.render(lit_scene({"double_sided": True}), CAMERA)
    frame = setup_frame(lit_scene(), CAMERA, 160 / 120)
    assert frame.cull_back.all(), "every object here is closed and seen from outside"
    covered = (culled[..., :3] != (26, 51, 76)).any(axis=2)
    assert covered.mean() > 0.12  # the objects are there
    if samples == 1:
        np.testing.assert_array_equal(culled, two_sided)
        return
    # Multisampled, a sample on a silhouette edge, where a front and a back face meet
    # at equal depth, may go to the back face when both are drawn: the pixels that may
    # differ are silhouette pixels only (and few), everything else is identical.
    differs = (culled != two_sided).any(axis=2)
    padded = np.pad(covered, 1, mode="edge")
    edge = np.zeros_like(covered)
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            edge |= padded[1 + dy:1 + dy + covered.shape[0], 1 + dx:1 + dx + covered.shape[1]] != covered
    assert not (differs & ~edge).any(), np.argwhere(differs & ~edge)[:5].tolist()
    assert differs.sum() <= 0.02 * edge.sum()


def test_a_mirrored_closed_object_still_renders_identically(make_renderer):
    mirror = T.scale(-1, 1, 1)
    r = make_renderer(160, 120)
    frame = setup_frame(lit_scene(matrix=mirror), CAMERA, 160 / 120)
    assert frame.mirrored.all() and frame.cull_back.all()
    culled = r.render(lit_scene(matrix=mirror), CAMERA)
    np.testing.assert_array_equal(culled, r.render(lit_scene({"double_sided": True}, matrix=mirror), CAMERA))
    # and its outline is the mirror image of the unmirrored scene's seen through the mirrored camera
    plain = r.render(lit_scene(), Camera.perspective(40, near=0.5, far=30).look_at((-0.5, 1.5, 7), (0, 0, 0),
                                                                                   (0, 1, 0)))
    outline = (culled[..., :3] != (26, 51, 76)).any(axis=2)
    plain_outline = (plain[..., :3] != (26, 51, 76)).any(axis=2)
    assert outline.mean() > 0.12
    assert np.mean(outline[:, ::-1] == plain_outline) > 0.995  # up to rasterization at the edges


def test_culling_reaches_the_gl(make_renderer):
    """An open plane forced single-sided disappears when seen from behind: back-face
    culling is really switched on (a renderer that never culls fails this)."""
    plane = shapes.plane(2, 2)  # in z = 0, facing +z
    behind = Camera.perspective(40, near=0.1, far=10).look_at((0, 0, -3), (0, 0, 0), (0, 1, 0))
    r = make_renderer(32, 32)
    for sided, visible in ((None, True), (True, True), (False, False)):
        scene = Scene(background=(0, 0, 0))
        scene.add(plane, material=Material(emission=(1, 1, 1), double_sided=sided))
        image = r.render(scene, behind)
        assert (image[16, 16, :3] == 255).all() == visible, sided


def test_inside_a_closed_mesh_its_back_faces_are_drawn(make_renderer):
    scene = Scene(background=(0, 0, 0))
    scene.add(shapes.sphere(5, 32, 16), material=Material(ambient=(0, 0, 0), emission=(0.5, 0.5, 0.5)))
    inside = Camera.perspective(60, near=0.1, far=20).look_at((0, 0, 0), (0, 0, -1), (0, 1, 0))
    assert not setup_frame(scene, inside, 1.0).cull_back[0]
    image = make_renderer(32, 32).render(scene, inside)
    assert (image[..., :3] == 128).all()  # the sphere's inside fills the view


def test_a_near_plane_cutting_a_closed_mesh_keeps_it_two_sided(make_renderer):
    """The eye just outside a cube, the near plane inside it: the cut-open cube
    shows its back faces, so it must not be culled."""
    scene = Scene(background=(0, 0, 0))
    scene.add(shapes.cube(2), material=Material(diffuse=(0.8, 0.8, 0.8)))
    scene.add(PointLight(position=(0, 0, 0.5)))
    camera = Camera.perspective(60, near=0.2, far=20).look_at((0, 0, 1.1), (0, 0, 0), (0, 1, 0))
    assert not setup_frame(scene, camera, 1.0).cull_back[0]
    r = make_renderer(48, 48)
    two_sided = Scene(background=(0, 0, 0), nodes=[])
    two_sided.add(shapes.cube(2), material=Material(diffuse=(0.8, 0.8, 0.8), double_sided=True))
    two_sided.add(PointLight(position=(0, 0, 0.5)))
    np.testing.assert_array_equal(r.render(scene, camera), r.render(two_sided, camera))


def test_objects_outside_the_frustum_cost_no_draw_call(make_renderer):
    camera = Camera.perspective(40, near=0.5, far=30).look_at((0, 0, 5), (0, 0, 0), (0, 1, 0))
    visible = Scene(background=(0, 0, 0))
    visible.add(shapes.sphere(1), material=Material(diffuse=(1, 0, 0)))
    visible.add(PointLight(position=(0, 0, 5)))
    crowded = Scene(background=(0, 0, 0), nodes=list(visible.nodes))
    for where in ((0, 0, 10), (12, 0, 0), (0, -12, 0), (0, 0, -40)):  # behind, right, below, beyond far
        crowded.add(shapes.cube(1), matrix=T.translate(*where), material=Material(diffuse=(0, 1, 0)))
    r = make_renderer(64, 64)
    expected = r.render(visible, camera)
    frame = setup_frame(crowded, camera, 1.0)
    assert frame.skipped == 4 and len(frame.drawables) == 1
    np.testing.assert_array_equal(r.render(crowded, camera), expected)
    assert r._frames.drawer.draw_calls == 1


def test_an_object_straddling_the_frustum_is_drawn():
    camera = Camera.perspective(40, near=0.5, far=30).look_at((0, 0, 5), (0, 0, 0), (0, 1, 0))
    scene = Scene()
    scene.add(shapes.plane(100, 100), matrix=T.rotate((1, 0, 0), -90))  # a floor through the whole view
    scene.add(shapes.cube(2), matrix=T.translate(0, 0, 5))  # around the eye, cut by the near plane
    assert setup_frame(scene, camera, 1.0).skipped == 0


def test_the_scene_file_sets_double_sided():
    from renderer.errors import SceneError
    from renderer.loaders.scene_file import parse_scene

    cam = "camera 0 0 5 0 0 0 0 1 0 45\n"
    scene = parse_scene(cam + "doublesided off\nsphere 0 0 0 1\ndoublesided on\nsphere 2 0 0 1\n"
                        "doublesided auto\nsphere 4 0 0 1\n")
    assert [n.material.double_sided for n in scene.nodes] == [False, True, None]
    with pytest.raises(SceneError, match="doublesided: expects one of on, off, auto"):
        parse_scene(cam + "doublesided yes\n")

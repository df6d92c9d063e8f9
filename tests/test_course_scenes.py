"""The course's own scene files, rendered and compared with the course's images.

HW2's `demo.txt` is compared with the student-consensus grader images (two students'
independent renders, which agree to within 1 level on almost every pixel); HW3's
scenes are ray-traced in the course (shadows, mirror reflections), so only the parts
a rasterizer must reproduce are held to a tight tolerance (ambient and emission
only scenes), and the rest to the share of pixels that their shadows leave alone.
See ../shared/cse167x/SOURCES.md for where each image came from.
"""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

from renderer.loaders.scene_file import load_scene


def within(a, b, levels):
    d = np.abs(a[:, :, :3].astype(int) - b[:, :, :3].astype(int)).max(axis=2)
    return d <= levels


def render_file(path, samples=1):
    from renderer.render.offscreen import OffscreenRenderer

    scene = load_scene(path)
    w, h = scene.size or (640, 480)
    with OffscreenRenderer(w, h, samples=samples) as r:
        return r.render(scene)


@pytest.mark.parametrize("student", ["TomFahey", "SabreHawk"])
def test_demo_txt_matches_the_grader_reference(shared_dir, gl_available, student):
    image = render_file(shared_dir / "hw2" / "demo.txt", samples=1)
    assert image.shape == (500, 500, 4)
    ref = np.asarray(Image.open(shared_dir / "hw2" / "reference_consensus" / student / "demo.txt.input.txt.000.png").convert("RGB"))
    ok = within(image, ref, 2)
    share = ok.mean()
    print(f"demo.txt vs {student}: {share:.4%} of pixels within 2 levels")
    # Measured 98.85 %: every pixel but the teapot's matches; the course's teapot is a
    # differently tessellated mesh (teapot.obj) of the same Newell surface.
    assert share >= 0.985
    teapot = np.zeros(ok.shape, bool)
    teapot[225:330, 170:340] = True
    assert ok[~teapot].mean() >= 0.999


@pytest.mark.parametrize("name", ["demo.txt", "test.txt", "scene.txt", "hw1.txt", "student_scenes/demo2.txt"])
def test_every_hw2_scene_renders(shared_dir, gl_available, name):
    scene = load_scene(shared_dir / "hw2" / name)
    image = render_file(shared_dir / "hw2" / name)
    assert image.shape[:2] == (scene.size[1], scene.size[0])
    blue = (image[:, :, 0] == 0) & (image[:, :, 1] == 0) & (image[:, :, 2] == 255)
    assert blue[0, 0], "HW2's background is blue"
    assert 0.01 < (~blue).mean() < 0.99, "something is drawn"


HW3 = ["testscenes/scene1.test", "testscenes/scene2.test", "testscenes/scene3.test",
       "hw3-submissionscenes/scene4-ambient.test", "hw3-submissionscenes/scene4-diffuse.test",
       "hw3-submissionscenes/scene4-emission.test", "hw3-submissionscenes/scene4-specular.test",
       "hw3-submissionscenes/scene5.test", "hw3-submissionscenes/scene6.test", "hw3-submissionscenes/scene7.test"]


@pytest.fixture(scope="module")
def hw3_images(shared_dir, gl_available):
    return {name: render_file(shared_dir / "hw3" / name) for name in HW3}


@pytest.mark.parametrize("name", HW3)
def test_every_hw3_scene_renders(shared_dir, hw3_images, name):
    image = hw3_images[name]
    assert image.shape == (480, 640, 4)
    assert load_scene(shared_dir / "hw3" / name).background == (0, 0, 0), "HW3's background is black"
    if "scene6" not in name:  # the Cornell box fills the frame
        assert tuple(image[0, 0, :3]) == (0, 0, 0)
    assert (image[:, :, :3].max(axis=2) > 0).mean() > 0.05


# (scene, reference, share within `levels` that must hold); measured values in comments.
WATERMARKED = [
    ("scene4-ambient", 2, 0.999),    # 99.96 %
    ("scene4-emission", 2, 0.999),   # 99.96 %
    ("scene4-diffuse", 2, 0.92),     # 93.8 %: the ray tracer's shadows
    ("scene4-specular", 2, 0.92),    # 94.4 %
    ("scene5", 2, 0.93),             # 95.2 %
    ("scene7", 2, 0.93),             # 94.4 %
    ("scene6", 2, 0.72),             # 74.7 %: shadows and mirror reflections
]


@pytest.mark.parametrize("name,levels,share", WATERMARKED)
def test_hw3_scenes_match_the_grader_images_outside_the_watermark(shared_dir, hw3_images, name, levels, share):
    folder = shared_dir / "hw3" / "reference_watermarked"
    mask = np.asarray(Image.open(folder / "watermark_mask_DERIVED.png").convert("L")) > 0
    ref = np.asarray(Image.open(folder / f"diff_{name}.png").convert("RGB"))
    ok = within(hw3_images[f"hw3-submissionscenes/{name}.test"], ref, levels)[~mask]
    print(f"{name}: {ok.mean():.4%} within {levels} levels outside the watermark")
    assert ok.mean() >= share


@pytest.mark.parametrize("name,reference,share", [
    ("scene1", "scene1-camera4.jpg", 0.98),  # 98.7 % within 8 levels (JPEG)
    ("scene2", "scene2-camera1.jpg", 0.93),  # 95.0 %
    ("scene3", "scene3.jpg", 0.92),          # 94.3 %
])
def test_hw3_testscenes_match_the_official_jpegs(shared_dir, hw3_images, name, reference, share):
    ref = np.asarray(Image.open(shared_dir / "hw3" / "testscenes" / reference).convert("RGB"))
    ok = within(hw3_images[f"testscenes/{name}.test"], ref, 8)
    print(f"{name}: {ok.mean():.4%} within 8 levels of {reference}")
    assert ok.mean() >= share

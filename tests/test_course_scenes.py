"""The course's own scene files, rendered and compared with the course's images.

HW2's `demo.txt` is compared with the student-consensus grader images (two students'
independent renders, which agree to within 1 level on almost every pixel); the other
HW2 scenes, which have no image, with the course's own teapot mesh rasterized and lit
in numpy (hw2_raster.py). HW3's scenes are ray-traced in the course (shadows, mirror
reflections): the whole images are held to the share of pixels their shadows leave
alone, and where a numpy model of the course's ray tracer (hw3_raycast.py) accounts
for every shadow and reflection, the grader's image minus those effects must be our
image to within rounding. See ../shared/cse167x/SOURCES.md for where each image came
from, and tests/README.md for which wrong renderer each test rules out.
"""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

import hw2_raster
import hw3_raycast
from conftest import course_scene


def within(a, b, levels):
    d = np.abs(a[:, :, :3].astype(int) - b[:, :, :3].astype(int)).max(axis=2)
    return d <= levels


def render_file(path, samples=1, shadows=None):
    """The course's file at ``path`` (loaded once for the session), rendered."""
    from renderer.render.offscreen import OffscreenRenderer

    scene = course_scene(path)
    w, h = scene.size or (640, 480)
    with OffscreenRenderer(w, h, samples=samples) as r:
        return r.render(scene, shadows=shadows)


@pytest.fixture(scope="module")
def demo_png(shared_dir, gl_available, tmp_path_factory):
    """What `renderer render demo.txt --samples 1` writes."""
    from renderer.cli import main

    out = tmp_path_factory.mktemp("demo") / "demo.png"
    assert main(["render", str(shared_dir / "hw2" / "demo.txt"), "-o", str(out), "--samples", "1"]) == 0
    return np.asarray(Image.open(out).convert("RGB"))


@pytest.mark.parametrize("student", ["TomFahey", "SabreHawk"])
def test_renderer_render_of_demo_txt_matches_the_grader_reference(shared_dir, demo_png, student):
    """`renderer render demo.txt --samples 1`, the PNG it writes, against the grader's
    image 000 (the initial view). test_replay checks the same image through the
    course's key controls (CourseControls' camera); this goes through the command
    line, the scene's own camera and the PNG writer. Rules out, among others, a
    scene camera that is mis-read, an unlit or wrongly lit scene, and a flipped or
    mis-sized output."""
    image = demo_png
    assert image.shape == (500, 500, 3)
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


def test_test_txt_is_demo_txt(shared_dir):
    """test.txt is byte-identical to demo.txt (SOURCES.md): the demo.txt tests cover
    it, and it is not rendered again."""
    assert (shared_dir / "hw2" / "test.txt").read_bytes() == (shared_dir / "hw2" / "demo.txt").read_bytes()


# The teapot scenes without a reference image, against the course's teapot.obj
# rasterized and lit by hw2_raster (numpy, sharing no code with the renderer).
# Measured on llvmpipe (silhouette IoU; median |diff| inside the teapot, 2 pixels in
# from the silhouette), for the right renderer / the image upside down / no lights:
#   scene.txt  0.991, 3 levels / IoU 0.000 / median 113
#   hw1.txt    0.977, 0 levels / IoU 0.611 / median 25
#   demo2.txt  0.985, 1 level  / IoU 0.136 / median 92
# The two meshes are tessellations of one surface: the silhouettes differ by about a
# pixel along the outline (IoU 0.977-0.991), and the normals by a few degrees, which
# moves shininess-100 highlights (the median pixel stays within 3 levels).
HW2_SILHOUETTE_IOU = 0.95
HW2_MEDIAN_LEVELS = 8


@pytest.mark.parametrize("name", ["scene.txt", "hw1.txt", "student_scenes/demo2.txt"])
def test_hw2_teapot_scenes_match_the_course_mesh_rasterized_in_numpy(shared_dir, gl_available, name):
    path = shared_dir / "hw2" / name
    text = path.read_text()
    scene = course_scene(path)
    image = render_file(path)[:, :, :3].astype(int)
    reference = hw2_raster.parse(text)
    assert image.shape[:2] == (reference.height, reference.width) == (scene.size[1], scene.size[0])
    covered, colour = hw2_raster.render_teapots(reference, shared_dir / "hw2" / "teapot.obj")
    blue = (image[:, :, 0] == 0) & (image[:, :, 1] == 0) & (image[:, :, 2] == 255)
    assert blue[~covered].mean() > 0.99, "HW2's background is blue, and only the teapot is drawn"
    drawn = ~blue
    iou = (drawn & covered).sum() / (drawn | covered).sum()
    inner = covered.copy()
    for dy in range(-2, 3):
        for dx in range(-2, 3):
            inner &= np.roll(np.roll(covered, dy, 0), dx, 1)
    diff = np.abs(image - np.round(colour * 255)).max(axis=2)[inner]
    print(f"{name}: silhouette IoU {iou:.4f}, median |diff| {np.median(diff):.1f} over {inner.sum()} pixels")
    assert iou >= HW2_SILHOUETTE_IOU  # where the teapot is, and which way up
    assert np.median(diff) <= HW2_MEDIAN_LEVELS  # and how it is lit


HW3 = ["testscenes/scene1.test", "testscenes/scene2.test", "testscenes/scene3.test",
       "hw3-submissionscenes/scene4-ambient.test", "hw3-submissionscenes/scene4-diffuse.test",
       "hw3-submissionscenes/scene4-emission.test", "hw3-submissionscenes/scene4-specular.test",
       "hw3-submissionscenes/scene5.test", "hw3-submissionscenes/scene6.test", "hw3-submissionscenes/scene7.test"]


@pytest.fixture(scope="module")
def hw3_images(shared_dir, gl_available):
    """The HW3 scenes rasterized without shadow maps (HW3 files get them by
    default): these tests check the local lighting equation, with the shadows and
    reflections of the course's ray tracer modelled apart (hw3_raycast). The ray
    tracer and the shadow maps are tested in test_raytrace.py and test_shadows.py."""
    return {name: render_file(shared_dir / "hw3" / name, shadows=False) for name in HW3}


@pytest.mark.parametrize("name", HW3)
def test_every_hw3_scene_renders(shared_dir, hw3_images, name):
    image = hw3_images[name]
    assert image.shape == (480, 640, 4)
    assert course_scene(shared_dir / "hw3" / name).background == (0, 0, 0), "HW3's background is black"
    if "scene6" not in name:  # the Cornell box fills the frame
        assert tuple(image[0, 0, :3]) == (0, 0, 0)
    assert (image[:, :, :3].max(axis=2) > 0).mean() > 0.05


# (scene, reference, share within `levels` that must hold); measured values in comments.
# These shares are of the whole image, shadows and mirror reflections included, which
# the rasterizer does not draw. They catch gross errors, not fine ones: scene6's in
# particular cannot tell a renderer without specular terms (77.3 %) from the right
# one (74.7 %), since its reflective objects are dominated by the mirror term either
# way. test_hw3_grader_images_less_shadows_and_mirrors_are_our_images below is the
# fine check, and the one that separates those.
WATERMARKED = [
    ("scene4-ambient", 2, 0.999),    # 99.96 %
    ("scene4-emission", 2, 0.999),   # 99.96 %
    ("scene4-diffuse", 2, 0.92),     # 93.8 %: the ray tracer's shadows
    ("scene4-specular", 2, 0.92),    # 94.4 %; no specular: 87.8 %
    ("scene5", 2, 0.93),             # 95.2 %; no specular: 82.3 %
    ("scene7", 2, 0.93),             # 94.4 %; no specular: 84.7 %
    ("scene6", 2, 0.72),             # 74.7 %: shadows and mirror reflections; attenuation ignored: 0.6 %
]


def watermark_mask(shared_dir):
    path = shared_dir / "hw3" / "reference_watermarked" / "watermark_mask_DERIVED.png"
    return np.asarray(Image.open(path).convert("L")) > 0


@pytest.mark.parametrize("name,levels,share", WATERMARKED)
def test_hw3_scenes_match_the_grader_images_outside_the_watermark(shared_dir, hw3_images, name, levels, share):
    folder = shared_dir / "hw3" / "reference_watermarked"
    mask = watermark_mask(shared_dir)
    ref = np.asarray(Image.open(folder / f"diff_{name}.png").convert("RGB"))
    ok = within(hw3_images[f"hw3-submissionscenes/{name}.test"], ref, levels)[~mask]
    print(f"{name}: {ok.mean():.4%} within {levels} levels outside the watermark")
    assert ok.mean() >= share


# The scenes whose geometry hw3_raycast follows in reasonable time (scene5's 1000
# spheres and scene7's 100,000 triangles would take it minutes), every third pixel in
# each direction. Measured on llvmpipe: share of the modelled pixels within 2 levels,
# all of them / on reflective surfaces, for the right renderer and three wrong ones:
#                    right            no specular      attenuation off   normals by M
#   scene4-diffuse   100 %            100 %            100 %             89.3 %
#   scene4-specular  100 % / 100 %    56.9 % / 56.9 %  100 %             91.1 % / 91.1 %
#   scene6           99.996 / 99.97 % 89.0 % / 0.4 %   0.1 % / 1.1 %     96.9 % / 71.5 %
# (scene4 has no attenuation, and only scene6's sphere4 is scaled non-uniformly.)
# The model itself reproduces the grader's images there: all (scene4) and 99.996 %
# (scene6) of those pixels within 1 level.
MODELLED = ["scene4-diffuse", "scene4-specular", "scene6"]
MODEL_STEP = 3
MODEL_SHARE = 0.995


@pytest.mark.parametrize("name", MODELLED)
def test_hw3_grader_images_less_shadows_and_mirrors_are_our_images(shared_dir, hw3_images, name):
    """Where the numpy model of the course's ray tracer (hw3_raycast: its own parser,
    Whitted rules from the course's slides, one mirror bounce) accounts for every
    shadow and reflection, the grader's image with the shadowed lights added back
    and the mirror term taken off is what a rasterizer draws. The grader truncates
    to 8 bits (COURSE-NOTES 2.3) and we round, so the two differ by under 1.5
    levels: the tolerance is 2. Rules out a renderer without specular terms,
    without attenuation, or with normals transformed by the model-view (see the
    table above)."""
    folder = shared_dir / "hw3" / "reference_watermarked"
    step = np.s_[::MODEL_STEP, ::MODEL_STEP]
    model = hw3_raycast.analyse(hw3_raycast.parse((shared_dir / "hw3" / "hw3-submissionscenes" / f"{name}.test").read_text()),
                                MODEL_STEP)
    ref = np.asarray(Image.open(folder / f"diff_{name}.png").convert("RGB")).astype(float)[step]
    ours = hw3_images[f"hw3-submissionscenes/{name}.test"][:, :, :3].astype(float)[step]
    # the model's pixels, away from silhouettes (where pixel centres may see either
    # surface) and from the watermark
    region = model.modelled & ~watermark_mask(shared_dir)[step]
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            region &= np.roll(np.roll(model.ident, dy, 0), dx, 1) == model.ident
    assert region.mean() > 0.15, "the model covers too little of the image to test anything"
    # the model is the course's tracer here (a check of this test, not of the renderer)
    traced = np.floor(model.traced * 255)
    assert (np.abs(traced - ref).max(axis=2)[region] <= 1).mean() >= 0.999
    expected = ref + 255 * (model.shadowed - model.mirror)
    ok = (np.abs(ours - expected).max(axis=2) <= 2)
    reflective = region & model.specular
    print(f"{name}: {ok[region].mean():.4%} of {region.sum()} modelled pixels within 2 levels"
          + (f", {ok[reflective].mean():.4%} of {reflective.sum()} on reflective surfaces" if reflective.any() else ""))
    assert ok[region].mean() >= MODEL_SHARE
    if reflective.sum() > 1000:
        assert ok[reflective].mean() >= MODEL_SHARE


def _sets_specular_or_attenuation(text: str) -> bool:
    for line in text.splitlines():
        words = line.split()
        if words and words[0] == "specular" and any(float(v) != 0 for v in words[1:4]):
            return True
        if words and words[0] == "attenuation" and [float(v) for v in words[1:4]] != [1, 0, 0]:
            return True
    return False


@pytest.mark.parametrize("name,reference,share", [
    ("scene1", "scene1-camera4.jpg", 0.98),  # 98.7 % within 8 levels (JPEG)
    ("scene2", "scene2-camera1.jpg", 0.93),  # 95.0 %
    ("scene3", "scene3.jpg", 0.92),          # 94.3 %
])
def test_hw3_testscenes_match_the_official_jpegs(shared_dir, hw3_images, name, reference, share):
    """The official JPEGs: geometry, cameras, per-object ambient colours (scenes 2
    and 3) and diffuse lighting by a point and a directional light (scene 1). These
    scenes have no specular colour and no attenuation, so no comparison with them
    can tell a renderer that drops either from the right one: the specular and
    attenuation checks are the modelled ones above (scene4-specular, scene6)."""
    ref = np.asarray(Image.open(shared_dir / "hw3" / "testscenes" / reference).convert("RGB"))
    assert not _sets_specular_or_attenuation((shared_dir / "hw3" / "testscenes" / f"{name}.test").read_text()), \
        "this scene now sets a specular colour or attenuation: check what this comparison can tell apart"
    ok = within(hw3_images[f"testscenes/{name}.test"], ref, 8)
    print(f"{name}: {ok.mean():.4%} within 8 levels of {reference}")
    assert ok.mean() >= share

"""Running on untrusted input, second round (issue 27): the surface added since the
first hardening (tests/test_untrusted.py) — model files, jobs files, datasets and
turntables, user shaders, patches. Each test reproduces an attack of the hostile
pass and was checked to fail without its fix. Every test is bounded in time and
memory (declared sizes and small budgets, never the bomb itself) and touches only
tmp_path."""

from __future__ import annotations

import base64
import json
import os
import re
import signal
import struct
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from renderer import Budgets, Program
from renderer.errors import FileAccessError, OutputError, RendererError, SceneBudgetError, SceneError
from renderer.io.files import ReadPolicy, check_output, read_bytes, write_outputs
from renderer.loaders.scene_file import load_scene, parse_scene

from cli_inproc import run_cli
from conftest import REPO, hang_guard

CAM = "camera 0 0 5 0 0 0 0 1 0 45\n"
SCENE = "size 32 24\n" + CAM + "point 0 0 5 1 1 1\ndiffuse 1 0 0\nsphere 0 0 0 1\n"
ENV = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO), str(REPO / "tests"), os.environ.get("PYTHONPATH", "")])}


def cli(*args, cwd=None, env=None):
    """The command in this process (tests/cli_inproc.py): what it does, not what its
    process does; :func:`cli_process` for that."""
    return run_cli(*args, cwd=cwd, env=env)


def cli_process(*args, cwd=None, timeout=120, env=None):
    return subprocess.run([sys.executable, "-m", "renderer", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, env={**ENV, **(env or {})}, timeout=timeout)


def one_error_line(res) -> str:
    assert res.returncode != 0, res.stdout
    assert "Traceback" not in res.stderr, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("renderer") and "error" in lines[0], res.stderr
    return lines[0]


def no_traceback(res):
    assert "Traceback" not in res.stderr and "Traceback" not in res.stdout, res.stderr
    return res


def write_jobs(path: Path, jobs) -> Path:
    path.write_text("".join((j if isinstance(j, str) else json.dumps(j)) + "\n" for j in jobs))
    return path


@pytest.fixture
def no_hang():
    """Fail (instead of blocking the suite) if the test takes more than 30 s."""
    with hang_guard(30):
        yield


@pytest.fixture
def sandbox(tmp_path):
    """scenes/ (the scene's folder, with s.txt), private/ (outside, with a secret)."""
    for d in ("scenes/sub", "private"):
        (tmp_path / d).mkdir(parents=True)
    (tmp_path / "scenes" / "s.txt").write_text(SCENE)
    Image.fromarray(np.full((4, 4, 3), 200, np.uint8)).save(tmp_path / "private" / "secret.png")
    return tmp_path


# ------------------------------------------------------------------------------------
# escapes


def test_a_sandboxed_read_is_of_the_file_checked_while_a_link_flips(tmp_path):
    """Time of check to time of use: another process flips scenes/link between a
    folder inside and one outside; each read opens the file once and checks the file
    it opened (its real path), so nothing outside is ever read (without: about one
    read in six returned the outside file)."""
    for d in ("scenes/good", "private"):
        (tmp_path / d).mkdir(parents=True)
    (tmp_path / "scenes" / "good" / "t.png").write_bytes(b"inside")
    (tmp_path / "private" / "t.png").write_bytes(b"SECRET")
    link = tmp_path / "scenes" / "link"
    os.symlink("good", link)
    flipper = subprocess.Popen([sys.executable, "-c", (
        "import os, sys\nlink, outside = sys.argv[1], sys.argv[2]\ntmp = link + '.tmp'\ni = 0\n"
        "while True:\n    i += 1\n    os.symlink(('good', outside)[i % 2], tmp)\n    os.replace(tmp, link)\n"),
        str(link), str(tmp_path / "private")])
    policy = ReadPolicy.confined([tmp_path / "scenes"])
    seen = {"inside": 0, "refused": 0, "secret": 0}
    try:
        time.sleep(0.2)  # flipping
        deadline = time.monotonic() + 3.0
        while time.monotonic() < deadline and sum(seen.values()) < 3000:
            try:
                data = read_bytes(link / "t.png", "texture image", 1000, policy)
            except FileAccessError as exc:
                assert "is outside the folders" in str(exc)
                seen["refused"] += 1
                continue
            seen["secret" if data == b"SECRET" else "inside"] += 1
    finally:
        flipper.kill()
        flipper.wait()
    print(f"reads while a link flips: {seen}")
    assert seen["secret"] == 0 and seen["inside"] > 0


def test_a_scene_output_through_a_link_in_the_out_dir_is_refused(gl_available, tmp_path):
    """``output ln/pwn.png`` under ``--out-dir out`` with out/ln a link to another
    folder: refused before anything is rendered (the check was lexical)."""
    (tmp_path / "out").mkdir()
    (tmp_path / "elsewhere").mkdir()
    os.symlink(tmp_path / "elsewhere", tmp_path / "out" / "ln")
    (tmp_path / "s.txt").write_text(SCENE + "output ln/pwn.png\n")
    for extra in ([], ["--sandbox"], ["--outputs", "color,depth"]):
        line = one_error_line(cli("render", tmp_path / "s.txt", "--out-dir", tmp_path / "out", *extra))
        assert "outside the output folder" in line, line
        assert os.listdir(tmp_path / "elsewhere") == []
    (tmp_path / "out" / "sub").mkdir()
    (tmp_path / "s.txt").write_text(SCENE + "output sub/ok.png\n")  # a real folder inside is fine
    assert cli("render", tmp_path / "s.txt", "--out-dir", tmp_path / "out").returncode == 0
    assert (tmp_path / "out" / "sub" / "ok.png").is_file()


def test_an_output_folder_swapped_for_a_link_after_the_check_is_not_written_through(tmp_path):
    """The folder is opened once to write, and the opened folder is checked: a folder
    replaced by a link to another one after the check receives nothing."""
    (tmp_path / "out" / "sub").mkdir(parents=True)
    (tmp_path / "elsewhere").mkdir()
    target = check_output(tmp_path / "out" / "sub" / "x.png", root=tmp_path / "out")
    os.rename(tmp_path / "out" / "sub", tmp_path / "out" / "old")
    os.symlink(tmp_path / "elsewhere", tmp_path / "out" / "sub")
    with pytest.raises(OutputError, match="outside the output folder"):
        write_outputs([(target, lambda f: f.write(b"data"))])
    assert os.listdir(tmp_path / "elsewhere") == [] and os.listdir(tmp_path / "out" / "old") == []


def test_sandboxed_shader_includes_say_nothing_of_the_files_outside(gl_available, sandbox):
    """A sandboxed scene's shader that includes an absolute path, ../outside or
    /etc/hostname is refused by name: the same words whether the file exists, and
    nothing of its content (the host name) in the message."""
    root = sandbox
    (root / "private" / "secret.glsl").write_text("// TOP-SECRET\nfloat x() { return 1.0; }\n")
    hostname = Path("/etc/hostname").read_text().strip() if Path("/etc/hostname").is_file() else None
    lines = {}
    for name in ("/etc/hostname", str(root / "private" / "secret.glsl"), "../private/secret.glsl",
                 "../private/none.glsl", "/etc/no-such-file"):
        (root / "scenes" / "mine.frag").write_text('#version 330 core\n#include "surface_in.glsl"\n'
                                                   f'#include "{name}"\nout vec4 c;\nvoid main() {{ c = vec4(1); }}\n')
        (root / "scenes" / "s.txt").write_text(SCENE + "shader mine.frag\ncube 1\n")
        line = one_error_line(cli("render", root / "scenes" / "s.txt", "-o", root / "o.png", "--sandbox"))
        assert "is outside the folders this scene may read" in line, line
        assert "TOP-SECRET" not in line and (not hostname or hostname not in line.split(name)[-1])
        lines[name] = re.sub(r"include file \S+ is", "include file X is", line)
    assert len(set(lines.values())) == 1, lines  # existence is not told
    assert not (root / "o.png").exists()


def test_a_scene_shader_is_read_once_when_the_scene_is_read(gl_available, make_renderer, sandbox):
    """The shader a sandboxed scene names is read (and checked) when the scene is
    read; editing the file afterwards to include a file outside changes nothing the
    renderer draws (it compiles the text read then, and reads no file)."""
    root = sandbox
    frag = root / "scenes" / "mine.frag"
    frag.write_text('#version 330 core\n#include "surface_in.glsl"\nout vec4 c;\nvoid main() { c = vec4(0, 1, 0, 1); }\n')
    (root / "private" / "red.glsl").write_text("vec4 colour() { return vec4(1, 0, 0, 1); }\n")
    scene = parse_scene(SCENE + "shader mine.frag\ncube 2\n", path=str(root / "scenes" / "s.txt"),
                        policy=ReadPolicy.confined([root / "scenes"]))
    frag.write_text(f'#version 330 core\n#include "surface_in.glsl"\n#include "{root / "private" / "red.glsl"}"\n'
                    "out vec4 c;\nvoid main() { c = colour(); }\n")
    image = make_renderer(32, 24, samples=1).render(scene)
    centre = image[12, 16, :3]
    assert tuple(centre) == (0, 255, 0), centre


def test_sandboxed_jobs_take_scene_files_only_and_keep_to_their_folder(gl_available, tmp_path):
    """A jobs file is code: ``"scene": "os:system"`` would run a command. Under
    --sandbox (batch, turntable, dataset) factories are refused, each job by itself;
    a jobs file's scene files and outputs must be inside its folder."""
    (tmp_path / "jobs").mkdir()
    (tmp_path / "jobs" / "s.txt").write_text(SCENE)
    pwned = tmp_path / "PWNED"
    jobs = write_jobs(tmp_path / "jobs" / "jobs.jsonl", [
        {"scene": "os:system", "scene_args": {"command": f"touch {pwned}"}, "output": "out/a.png"},
        {"scene": "s.txt", "output": "out/ok.png"},
        {"scene": "/etc/passwd", "output": "out/c.png"},
        {"scene": "../outside.txt", "output": "out/d.png"},
        {"scene": "s.txt", "output": str(tmp_path / "abs.png")},
        {"scene": "s.txt", "output": "../up.png"},
    ])
    (tmp_path / "outside.txt").write_text(SCENE)
    for env in ({}, {"RENDERER_SANDBOX": "1"}):
        res = no_traceback(cli("batch", jobs, "--workers", "1", *([] if env else ["--sandbox"]), "--overwrite",
                               env=env))
        assert res.returncode == 1 and not pwned.exists(), res.stderr
        errors = sorted(line for line in res.stderr.splitlines() if line.startswith("renderer: jobs.jsonl:"))
        assert len(errors) == 5, res.stderr
        assert "jobs.jsonl:1: scene 'os:system' names a Python scene factory, which runs code" in errors[0]
        assert "/etc/passwd is outside the folders" in errors[1] and "outside.txt is outside" in errors[2]
        assert "must be relative" in errors[3] and "must not contain '..'" in errors[4]
        assert "1 done" in res.stdout and (tmp_path / "jobs" / "out" / "ok.png").is_file()
    assert sorted(os.listdir(tmp_path)) == ["jobs", "outside.txt"]
    for command in (["turntable", "os:system", "--frames", "2"], ["dataset", "os:system", "--views", "2", "--out",
                                                                  tmp_path / "ds"]):
        line = one_error_line(cli(*command, "--sandbox", cwd=tmp_path))
        assert "names a Python scene factory, which runs code" in line, line
    assert sorted(os.listdir(tmp_path)) == ["jobs", "outside.txt"]


def test_a_sandboxed_batch_output_through_a_link_is_refused(gl_available, tmp_path):
    (tmp_path / "jobs").mkdir()
    (tmp_path / "elsewhere").mkdir()
    (tmp_path / "jobs" / "s.txt").write_text(SCENE)
    os.symlink(tmp_path / "elsewhere", tmp_path / "jobs" / "ln")
    jobs = write_jobs(tmp_path / "jobs" / "jobs.jsonl", [{"scene": "s.txt", "output": "ln/sub/pwn.png"}])
    res = no_traceback(cli("batch", jobs, "--workers", "1", "--sandbox"))
    assert res.returncode == 1 and "outside the output folder" in res.stderr, res.stderr
    assert os.listdir(tmp_path / "elsewhere") == []


# ------------------------------------------------------------------------------------
# hangs


def test_a_fifo_at_an_output_path_does_not_block_the_resume_check(gl_available, tmp_path):
    """A FIFO (or a link to one) where a frame's PNG or .npy would go: the resume
    check opens nothing that is not a regular file, and the job fails by name (the
    batch blocked forever; here it runs in a child with a time limit)."""
    (tmp_path / "s.txt").write_text(SCENE)
    os.mkfifo(tmp_path / "fifo")
    os.mkfifo(tmp_path / "a.png")
    os.symlink(tmp_path / "fifo", tmp_path / "b.png")
    os.mkfifo(tmp_path / "c.normals.npy")
    jobs = write_jobs(tmp_path / "jobs.jsonl", [
        {"scene": "s.txt", "output": "a.png"}, {"scene": "s.txt", "output": "b.png"},
        {"scene": "s.txt", "outputs": ["color", "normals"], "output": "c.png"}])
    try:
        res = no_traceback(cli_process("batch", jobs, "--workers", "1", timeout=60))
    except subprocess.TimeoutExpired:
        pytest.fail("the batch blocked on a FIFO")
    errors = [line for line in res.stderr.splitlines() if line.startswith("renderer: jobs.jsonl:")]
    assert res.returncode == 1 and len(errors) == 3 and all("FIFO" in e for e in errors), res.stderr


def test_a_fifo_or_a_device_as_the_jobs_file_is_refused_at_once(tmp_path, no_hang):
    os.mkfifo(tmp_path / "jobs.jsonl")
    line = one_error_line(cli("batch", tmp_path / "jobs.jsonl"))
    assert "is a FIFO (named pipe), not a regular file" in line, line
    line = one_error_line(cli("batch", "/dev/zero"))
    assert "is a character device" in line, line


# ------------------------------------------------------------------------------------
# bombs: budgets count before the work

POS = struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0)
POS_URI = "data:application/octet-stream;base64," + base64.b64encode(POS).decode()


def gltf(path: Path, **members) -> Path:
    """A one-triangle glTF file with ``members`` replaced."""
    doc = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
           "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
           "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"}],
           "bufferViews": [{"buffer": 0, "byteLength": 36}], "buffers": [{"byteLength": 36, "uri": POS_URI}]}
    doc.update(members)
    path.write_text(json.dumps(doc))
    return path


def peak_kb() -> int:
    return int([line.split()[1] for line in open("/proc/self/status") if line.startswith("VmHWM")][0])


def test_gltf_accessors_are_counted_from_their_declared_sizes_before_they_are_read(tmp_path):
    """An accessor with no buffer and a count of 10^8 (5.5 GB from 232 bytes), with
    a sparse part too, is refused from its declared count before anything is made."""
    import renderer

    sparse = {"count": 1, "indices": {"bufferView": 0, "componentType": 5125}, "values": {"bufferView": 0}}
    for name, accessor in (("zeros", {"componentType": 5126, "count": 10 ** 8, "type": "VEC3"}),
                           ("sparse", {"componentType": 5126, "count": 10 ** 8, "type": "VEC3", "sparse": sparse})):
        before = peak_kb()
        t0 = time.perf_counter()
        with pytest.raises(RendererError, match="declares 33333333 triangles.*--max-triangles"):
            renderer.load(gltf(tmp_path / f"{name}.gltf", accessors=[accessor]))
        assert time.perf_counter() - t0 < 1 and peak_kb() - before < 50_000
    # an attribute declared longer than the positions is refused before it is read
    doc = gltf(tmp_path / "long.gltf", meshes=[{"primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}}]}],
               accessors=[{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"},
                          {"componentType": 5126, "count": 10 ** 9, "type": "VEC3"}])
    with pytest.raises(SceneError, match="NORMAL has 1000000000 entries for 3 positions"):
        renderer.load(doc)
    # through a scene file, at the mesh line, by the scene's budget
    with pytest.raises(SceneBudgetError, match="s.txt:2: mesh: the model file declares 33333333 triangles"):
        parse_scene(CAM + "mesh zeros.gltf\n", path=str(tmp_path / "s.txt"))


def test_a_gltf_node_listed_twice_is_refused_and_a_shared_mesh_is_read_once(tmp_path):
    """Each node lists the next twice, 24 deep (1 KB; 2^24 copies, minutes and
    gigabytes, and --max-triangles did not stop it): refused, glTF's nodes form
    trees. One mesh drawn by 20,000 nodes is read once and counted once per node,
    before it is read."""
    import renderer

    nodes = [{"children": [i + 1, i + 1]} for i in range(24)] + [{"mesh": 0}]
    t0 = time.perf_counter()
    with pytest.raises(SceneError, match="node 1 is listed as a child of node 0 and of node 0"):
        renderer.load(gltf(tmp_path / "dag.gltf", nodes=nodes))
    assert time.perf_counter() - t0 < 1
    shared = gltf(tmp_path / "shared.gltf", nodes=[{"children": list(range(1, 20001))}] + [{"mesh": 0}] * 20000)
    t0 = time.perf_counter()
    with pytest.raises(SceneBudgetError, match="s.txt:2: mesh: the model file declares 20000 triangles"):
        parse_scene(CAM + "mesh shared.gltf\n", path=str(tmp_path / "s.txt"), budgets=Budgets(max_triangles=1000))
    node = renderer.load(shared)
    print(f"a mesh of 20,000 nodes refused in {time.perf_counter() - t0:.2f} s and read")
    drawn = node.children[0].children
    assert len(drawn) == 20000 and len({id(n.mesh) for n in drawn}) == 1  # one mesh, read once
    assert time.perf_counter() - t0 < 10


def test_a_100k_node_chain_is_refused_for_its_depth_at_once(tmp_path):
    nodes = [{"children": [i + 1]} for i in range(99_999)] + [{"mesh": 0}]
    path = gltf(tmp_path / "chain.gltf", nodes=nodes)
    t0 = time.perf_counter()
    with pytest.raises(SceneBudgetError, match="nest more than 256 deep"):
        parse_scene(CAM + "mesh chain.gltf\n", path=str(tmp_path / "s.txt"))
    elapsed = time.perf_counter() - t0
    print(f"a 100,000-node chain refused in {elapsed:.2f} s (it took 26 s)")
    assert elapsed < 5


def test_patches_teapots_and_geometry_stages_are_counted_as_they_are_drawn(tmp_path):
    """``patch`` lines were not counted at all (4M triangles under a budget of
    1000); a teapot the GPU tessellates at level 64 counted as 170 triangles, drawn
    as 262,144; a geometry stage that emits many triangles per triangle was not
    counted."""
    vertices = "".join(f"vertex {i % 4} {i // 4} 0\n" for i in range(16))
    patch = "patch " + " ".join(map(str, range(16))) + "\n"
    with pytest.raises(SceneBudgetError, match=r"p.txt:\d+: patch: the scene would have 1200 triangles"):
        parse_scene(CAM + vertices + patch * 6, path="p.txt", budgets=Budgets(max_triangles=1000))  # 200 each
    with pytest.raises(SceneBudgetError, match=r"p.txt:19: patch: the scene would have 8192 triangles"):
        parse_scene(CAM + vertices + "tessellation 64\n" + patch, path="p.txt", budgets=Budgets(max_triangles=1000))
    with pytest.raises(SceneBudgetError, match="t.txt:3: teapot: the scene would have 262144 triangles"):
        parse_scene(CAM + "tessellation 64\nteapot 1\n", path="t.txt", budgets=Budgets(max_triangles=100_000))
    assert parse_scene(CAM + "tessellation 2\nteapot 1\n", path="t.txt", budgets=Budgets(max_triangles=256))
    (tmp_path / "many.geom").write_text(
        "#version 330 core\nlayout(triangles) in;\nlayout(triangle_strip, max_vertices = 256) out;\n"
        "void main() { for (int i = 0; i < 256; ++i) { gl_Position = gl_in[i % 3].gl_Position; EmitVertex(); } }\n")
    scene = CAM + "shader many.geom\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n" + "tri 0 1 2\n" * 4
    with pytest.raises(SceneBudgetError, match=r"s.txt:7: tri: the scene would have 508 triangles"):
        parse_scene(scene, path=str(tmp_path / "s.txt"), budgets=Budgets(max_triangles=500))  # 254 a triangle
    assert Program.from_files(tmp_path / "many.geom").amplification == 254


def test_environment_and_obj_images_count_against_the_texture_budget(tmp_path):
    """An environment image and an OBJ's map_Kd image (4-5 GB from 420 KB PNGs) are
    counted from their headers before they are decoded."""
    from test_untrusted import png_of_zeros

    png_of_zeros(tmp_path / "big.png", 4000, 2000, colour_type=2)  # 24 MB decoded
    with pytest.raises(SceneBudgetError, match=r"s.txt:2: environment: big.png \(as the floats an environment is "
                                               r"made from\) decodes to 192000000 bytes"):
        parse_scene(CAM + "environment big.png\nsphere 0 0 0 1\n", path=str(tmp_path / "s.txt"),
                    budgets=Budgets(max_texture_bytes=64 << 20))
    (tmp_path / "m.mtl").write_text("newmtl m\nKd 1 1 1\nmap_Kd big.png\n")
    (tmp_path / "m.obj").write_text("mtllib m.mtl\nusemtl m\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n"
                                    "f 1/1 2/2 3/3\n")
    with pytest.raises(SceneBudgetError, match=r"s.txt:2: mesh: m.obj decodes to 24000000 bytes"):
        parse_scene(CAM + "mesh m.obj\n", path=str(tmp_path / "s.txt"), budgets=Budgets(max_texture_bytes=16 << 20))


def test_an_include_of_a_huge_file_is_refused_by_its_size_unread(tmp_path):
    (tmp_path / "huge.glsl").touch()
    os.truncate(tmp_path / "huge.glsl", 3 << 30)  # 3 GB, sparse: nothing on disk
    (tmp_path / "a.frag").write_text('#version 330 core\n#include "huge.glsl"\nout vec4 c;\nvoid main() { c = vec4(1); }\n')
    before, t0 = peak_kb(), time.perf_counter()
    with pytest.raises(FileAccessError, match="huge.glsl is 3221225472 bytes or more, over the limit of 1048576"):
        Program.from_files(tmp_path / "a.frag")
    assert time.perf_counter() - t0 < 1 and peak_kb() - before < 10_000


def test_frame_patterns_and_frame_counts_are_bounded_before_anything_is_made(tmp_path):
    """``{frame:1000000000d}`` made a 4 GB name (and a 1 GB line on stderr);
    ``--frames``/``--views 100000000`` took 5.8 GB and a MemoryError before any
    frame; random views were drawn for all the declared views, not the frames asked."""
    from renderer.render.batch import plan
    from renderer.scene.camera_paths import RandomViews

    (tmp_path / "s.txt").write_text(SCENE)
    job = {"scene": str(tmp_path / "s.txt"), "output": str(tmp_path / "{frame:1000000000d}.png")}
    p = plan([job])
    assert len(p.finished[0].error) < 300 and "at most 32" in p.finished[0].error
    for pattern, words in (("{frame.__class__}.png", "cannot fill in"), ("{frame:{job}d}.png", "not a format"),
                           ("{nope}.png", "cannot fill in")):
        p = plan([{**job, "output": str(tmp_path / pattern)}])
        assert words in p.finished[0].error, p.finished[0].error
    before = peak_kb()
    p = plan([{**job, "output": str(tmp_path / "{frame}.png"), "path": {"kind": "orbit", "frames": 10 ** 8}}])
    assert "the job has 100000000 frames, over the budget of 100000 frames per job" in p.finished[0].error
    views = {"kind": "random", "views": 10 ** 8}
    p = plan([{**job, "output": str(tmp_path / "{frame}.png"), "path": views, "frames": [0, 99_999_999]}])
    assert len(p.tasks) == 2
    cameras = RandomViews(10 ** 8).cameras(None, 1.0, [0, 99_999_999])
    np.testing.assert_allclose(cameras[0].view, RandomViews(3).cameras(None, 1.0, [0])[0].view)
    assert peak_kb() - before < 50_000  # the 10^8 views are never drawn
    for command in (["turntable", tmp_path / "s.txt", "--frames", "100000000"],
                    ["dataset", tmp_path / "s.txt", "--views", "100000000", "--out", tmp_path / "ds"]):
        line = one_error_line(cli(*command))
        assert "100000000 frames is over the budget of 100000 frames per job; raise it with --max-frames" in line
    assert sorted(os.listdir(tmp_path)) == ["s.txt"]


# ------------------------------------------------------------------------------------
# crashes and wrong results


def test_a_negative_or_small_byte_stride_is_refused(tmp_path):
    """A negative byteStride made as_strided read before the buffer (a segfault from
    463 bytes), a small one overlapping elements (heap bytes as vertex colours); a
    sparse index of componentType 9999 was read as float64."""
    import renderer

    strides = (-100_000, -12, 4, 256)
    paths = [gltf(tmp_path / f"s{stride}.gltf", bufferViews=[{"buffer": 0, "byteLength": 36, "byteStride": stride}])
             for stride in strides]
    # in a child (a segfault must not take the suite with it), one for all four files:
    # each file's error on a line of its own, and the child alive after the last
    code = ("import sys, renderer\nfor path in sys.argv[1:]:\n    try:\n        renderer.load(path)\n"
            "    except renderer.RendererError as e:\n        print(str(e).replace(chr(10), ' '), flush=True)\n"
            "    else:\n        print('loaded', flush=True)\nprint('done')\n")
    res = subprocess.run([sys.executable, "-c", code, *map(str, paths)], capture_output=True, text=True, env=ENV,
                         timeout=60)
    lines = res.stdout.splitlines()
    assert res.returncode == 0 and len(lines) == len(strides) + 1 and lines[-1] == "done", \
        (res.returncode, res.stdout, res.stderr)
    for stride, line in zip(strides, lines):
        assert f"byteStride {stride}; it must be from the element's size" in line, (stride, line, res.stderr)
    sparse = {"count": 1, "indices": {"bufferView": 0, "componentType": 9999}, "values": {"bufferView": 0}}
    with pytest.raises(SceneError, match="sparse indices have componentType 9999"):
        renderer.load(gltf(tmp_path / "sparse.gltf", accessors=[
            {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "sparse": sparse}]))
    for bad in ({"byteOffset": -4}, {"count": -1}, {"count": 1.5}):
        with pytest.raises(SceneError):
            renderer.load(gltf(tmp_path / "bad.gltf", accessors=[
                {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", **bad}]))


def test_deep_json_is_one_error_everywhere(tmp_path):
    """JSON nested 100,000 deep: RecursionError from renderer.load and
    read_transforms, and in a jobs file it killed the whole batch."""
    import renderer
    from renderer.loaders.nerf import read_transforms

    deep = "[" * 100_000 + "]" * 100_000
    (tmp_path / "deep.gltf").write_text('{"asset": {"version": "2.0"}, "extras": ' + deep + "}")
    with pytest.raises(SceneError, match="nests too deeply"):
        renderer.load(tmp_path / "deep.gltf")
    (tmp_path / "transforms.json").write_text('{"frames": ' + deep + "}")
    with pytest.raises(RendererError, match="nests too deeply"):
        read_transforms(tmp_path / "transforms.json")


def test_a_bad_job_fails_that_job_only(gl_available, tmp_path):
    """A singular camera view, a line nested 100,000 deep, a 5000-digit number,
    /dev/zero as the scene or the output, each failed the whole batch with a
    traceback; now each is its job's one-line error and the good job is rendered."""
    (tmp_path / "s.txt").write_text(SCENE)
    singular = [[0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 1]]
    jobs = write_jobs(tmp_path / "jobs.jsonl", [
        {"scene": "s.txt", "camera": {"view": singular}, "output": "a.png"},
        '{"scene": "s.txt", "output": "b.png", "x": ' + "[" * 100_000 + "]" * 100_000 + "}",
        '{"scene": "s.txt", "samples": ' + "9" * 5000 + ', "output": "c.png"}',
        {"scene": "/dev/zero", "output": "d.png"},
        {"scene": "s.txt", "output": "/dev/zero"},
        {"scene": "s.txt", "output": "ok.png"},
    ])
    res = no_traceback(cli("batch", jobs, "--workers", "1"))
    errors = {int(line.split(":")[2]): line for line in res.stderr.splitlines() if line.startswith("renderer: jobs.")}
    assert res.returncode == 1 and sorted(errors) == [1, 2, 3, 4, 5], res.stderr
    assert "invertible" in errors[1] and "nests too deeply" in errors[2] and "digits" in errors[3]
    assert "character device" in errors[4] and ".png file name pattern" in errors[5]
    assert "1 done" in res.stdout and (tmp_path / "ok.png").is_file()
    assert all(len(line) < 400 for line in res.stderr.splitlines())


def test_command_line_arguments_that_raised_tracebacks_are_one_line(gl_available, tmp_path):
    (tmp_path / "s.txt").write_text(SCENE)
    for spec in ("blur:inf", "blur:-inf", "blur:nan", "tonemap:1_0", "tonemap:nan", "outline:1e999"):
        line = one_error_line(cli("render", tmp_path / "s.txt", "-o", tmp_path / "o.png", "--post", spec))
        assert "post:" in line, line
    (tmp_path / "deep.txt").write_text(SCENE + "maxdepth 2147483648\n")
    line = one_error_line(cli("render", tmp_path / "deep.txt", "-o", tmp_path / "o.png"))
    assert "deep.txt:6: maxdepth: at most 256" in line
    for address in ("foo://bar", "tcp://[::1", "inproc://x", "ucx://host:1", "tcp://host:99999"):
        res = cli("batch", tmp_path / "jobs.jsonl", "--scheduler", address)
        assert res.returncode == 2 and "tcp://HOST:PORT" in res.stderr and "Traceback" not in res.stderr
    line = one_error_line(cli("turntable", tmp_path / "s.txt", "--turns", "1e308", "--frames", "2"))
    assert "turns must be a number from" in line and "math domain" not in line
    assert sorted(os.listdir(tmp_path)) == ["deep.txt", "s.txt"]


def test_dataset_and_turntable_targets_are_checked_before_rendering(gl_available, tmp_path):
    (tmp_path / "s.txt").write_text(SCENE)
    (tmp_path / "file").write_text("x")
    line = one_error_line(cli("dataset", tmp_path / "s.txt", "--views", "2", "--out", tmp_path / "file"))
    assert "is not a folder" in line
    (tmp_path / "ds" / "transforms.json").mkdir(parents=True)
    line = one_error_line(cli("dataset", tmp_path / "s.txt", "--views", "2", "--out", tmp_path / "ds"))
    assert "transforms.json" in line and "is a directory" in line
    assert not (tmp_path / "ds" / "images").exists()
    (tmp_path / "v.gif").mkdir()
    for video, fps, words in ((tmp_path / "v.gif", 30, "is a directory"), (tmp_path / "t.gif", 1e-300, "fps must be"),
                              (tmp_path / "t.mp4", 1e308, "fps must be"), (tmp_path / "no" / "t.gif", 30,
                                                                            "does not exist")):
        line = one_error_line(cli("turntable", tmp_path / "s.txt", "--frames", "2", "--video", video, "--fps", fps,
                                  "--out-dir", tmp_path / "frames"))
        assert words in line, line
    assert not (tmp_path / "frames").exists()


def test_the_video_encoder_leaves_no_temporary_file(tmp_path):
    """SIGTERM while a video is encoded removed nothing (the named temporary file
    stayed, and no later run removed it); a killed run's file is removed by the
    next video written to the folder; an encoder that writes nothing is an error."""
    from renderer.cli.safety import Terminated, terminations_raise
    from renderer.io.files import TEMP_PREFIX
    from renderer.io.video import VideoError, VideoWriter

    frame = np.zeros((24, 32, 3), np.uint8)
    with pytest.raises(Terminated), terminations_raise():
        with VideoWriter(tmp_path / "v.gif", fps=10) as video:
            video.write(frame)
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(5)  # the handler raises here
    assert os.listdir(tmp_path) == []
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    (tmp_path / f"{TEMP_PREFIX}{int(dead.stdout)}-0123abcd").write_bytes(b"left by a SIGKILL")
    with VideoWriter(tmp_path / "v.gif", fps=10) as video:
        video.write(frame)
    assert os.listdir(tmp_path) == ["v.gif"]
    with pytest.raises(RendererError, match="fps must be from"):
        VideoWriter(tmp_path / "w.gif", fps=1e-300)
    with pytest.raises(RendererError, match="fps must be from"):
        VideoWriter(tmp_path / "w.mp4", fps=1e308)


# the first raise may land in a gc callback, which swallows it (with this warning): the
# time limit raises again until the command's block is left
@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
def test_a_timeout_while_a_model_loads_exits_124(tmp_path):
    """The time limit's exception was caught by the readers on the way (a model
    file's, a scene line's) and reported as a scene error, exit 2; raised inside a
    gc callback it was swallowed and the watchdog ended the process (status 1)."""
    from renderer.cli import main

    # 100,000 nodes that draw one triangle: seconds of Python (the alarm is handled there)
    gltf(tmp_path / "many.gltf", nodes=[{"children": list(range(1, 100_001))}] + [{"mesh": 0}] * 100_000)
    (tmp_path / "s.txt").write_text(SCENE + "mesh many.gltf\n")
    t0 = time.perf_counter()
    code = main(["render", str(tmp_path / "s.txt"), "-o", str(tmp_path / "o.png"), "--timeout", "0.5"])
    assert code == 124 and time.perf_counter() - t0 < 1.5
    assert not (tmp_path / "o.png").exists()


def _rerun(tmp_path, command, *args):
    res = no_traceback(cli(*command, *args, "--workers", "1", "--size", "32x24", "--samples", "1"))
    assert res.returncode == 0, res.stderr
    return res.stdout


def test_a_rerun_with_other_views_renders_them_and_one_with_more_views_extends(gl_available, tmp_path):
    """A dataset rerun with another --seed kept the old images and wrote new poses
    (6-16 levels off them); a turntable rerun with more frames kept the old frames.
    The frames' PNGs carry their camera's key: another one is rendered again, the
    same one (view i whatever --views says; frame 0 of any orbit) is kept."""
    from renderer.loaders.nerf import read_transforms

    (tmp_path / "s.txt").write_text(SCENE.replace("size 32 24\n", ""))
    ds = ["dataset", tmp_path / "s.txt", "--out", tmp_path / "ds"]
    assert "2 done, 0 skipped" in _rerun(tmp_path, ds, "--views", "2", "--seed", "0")
    first = np.asarray(Image.open(tmp_path / "ds" / "images" / "0001.png"))
    assert "2 done, 0 skipped" in _rerun(tmp_path, ds, "--views", "2", "--seed", "1")
    again = np.asarray(Image.open(tmp_path / "ds" / "images" / "0001.png"))
    assert "2 skipped" in _rerun(tmp_path, ds, "--views", "2", "--seed", "1")
    assert "1 done, 2 skipped" in _rerun(tmp_path, ds, "--views", "3", "--seed", "1")  # extended
    assert not np.array_equal(first, again)
    assert len(read_transforms(tmp_path / "ds" / "transforms.json")) == 3
    tt = ["turntable", tmp_path / "s.txt", "--out-dir", tmp_path / "tt"]
    assert "2 done, 0 skipped" in _rerun(tmp_path, tt, "--frames", "2")
    assert "3 done, 1 skipped" in _rerun(tmp_path, tt, "--frames", "4")  # frame 0 is the same camera


def test_a_failed_dataset_rerun_leaves_transforms_json_as_it_was(gl_available, tmp_path):
    (tmp_path / "s.txt").write_text(SCENE)
    ds = ["dataset", tmp_path / "s.txt", "--out", tmp_path / "ds", "--views", "2", "--workers", "1"]
    assert cli(*ds).returncode == 0
    before = (tmp_path / "ds" / "transforms.json").read_bytes()
    (tmp_path / "ds" / "images" / "0001.png").unlink()
    (tmp_path / "ds" / "images" / "0001.png").mkdir()  # that view cannot be written
    res = no_traceback(cli(*ds, "--overwrite"))
    assert res.returncode == 1 and "transforms.json not written: 1 of 2 views failed" in res.stderr, res.stderr
    assert (tmp_path / "ds" / "transforms.json").read_bytes() == before


def test_the_resume_check_inflates_the_image_data_and_the_clash_check_resolves_names(tmp_path):
    """A PNG whose chunks and checksums are whole but whose IDAT does not inflate
    counted as done; ``sub/../a.png`` and ``a.png`` were two files to the clash check."""
    import zlib

    from renderer.render.batch import plan, png_complete

    Image.new("RGB", (32, 24)).save(tmp_path / "good.png")
    assert png_complete(tmp_path / "good.png", (32, 24))

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    ihdr = struct.pack(">IIBBBBB", 32, 24, 8, 2, 0, 0, 0)
    for name, idat in (("garbage", b"\x78\x9c" + b"not deflate data at all"),
                       ("short", zlib.compress(b"\0" * 100)), ("long", zlib.compress(b"\0" * 10_000))):
        (tmp_path / f"{name}.png").write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", idat)
                                               + chunk(b"IEND", b""))
        assert not png_complete(tmp_path / f"{name}.png"), name
    (tmp_path / "s.txt").write_text(SCENE)
    (tmp_path / "sub").mkdir()
    p = plan([{"scene": str(tmp_path / "s.txt"), "output": str(tmp_path / "a.png")},
              {"scene": str(tmp_path / "s.txt"), "output": str(tmp_path / "sub" / ".." / "a.png")}])
    assert [r.status for r in p.finished] == ["failed"] and "also writes" in p.finished[0].error


def test_a_scene_file_mesh_keeps_its_lights_and_mtllib_names_several_libraries(tmp_path):
    doc = gltf(tmp_path / "lit.gltf", nodes=[{"mesh": 0}, {"extensions": {"KHR_lights_punctual": {"light": 0}}}],
               scenes=[{"nodes": [0, 1]}], extensions={"KHR_lights_punctual": {"lights": [{"type": "point"}]}})
    scene = parse_scene(CAM + f"mesh {doc.name}\n", path=str(tmp_path / "s.txt"))
    assert len(scene.collect()[1]) == 1  # the file's light (was dropped)
    (tmp_path / "a.mtl").write_text("newmtl a\nKd 1 0 0\n")
    (tmp_path / "b.mtl").write_text("newmtl b\nKd 0 1 0\n")
    (tmp_path / "m.obj").write_text("mtllib a.mtl b.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\n"
                                    "usemtl b\nf 1 3 2\n")
    scene = parse_scene(CAM + "mesh m.obj\n", path=str(tmp_path / "s.txt"))  # was refused
    colours = sorted(tuple(np.round(d.material.diffuse, 3)) for d in scene.collect()[0])
    assert colours == [(0.0, 1.0, 0.0), (1.0, 0.0, 0.0)], colours


def test_api_errors_are_renderer_errors(tmp_path):
    """RenderResult.save(5), Camera.set_view(singular), read_transforms naming
    /etc/passwd: each a RendererError (TypeError, LinAlgError, a file opened
    anywhere)."""
    from renderer import Camera
    from renderer.errors import ArgumentError, ArgumentTypeError
    from renderer.loaders.nerf import read_transforms
    from renderer.render.outputs import RenderResult

    with pytest.raises(ArgumentError, match="invertible"):
        Camera.perspective(45).set_view(np.zeros((4, 4)))
    result = RenderResult.__new__(RenderResult)
    result.outputs = ("color",)
    with pytest.raises(ArgumentTypeError, match="save\\(\\) takes the colour image's path"):
        result.save(5)
    (tmp_path / "transforms.json").write_text(json.dumps({"camera_angle_x": 0.7, "frames": [
        {"file_path": "/etc/passwd", "transform_matrix": np.eye(4).tolist()}]}))
    with pytest.raises(RendererError, match="frame 0: image /etc/passwd is outside the folders"):
        read_transforms(tmp_path / "transforms.json")


def test_a_binary_stl_with_a_lying_count_is_one_clear_error(tmp_path):
    import renderer

    data = b"\0" * 80 + struct.pack("<I", 1000) + b"\0" * 50  # declares 1000 triangles, holds 1
    (tmp_path / "lie.stl").write_bytes(data)
    with pytest.raises(SceneError, match="declares 1000 triangles .* but which holds 134 bytes"):
        renderer.load(tmp_path / "lie.stl")


def test_a_big_gltf_image_gives_no_pillow_warning(tmp_path, recwarn):
    from renderer.io.images import read_image
    from test_untrusted import png_of_zeros

    png_of_zeros(tmp_path / "big.png", 10_000, 10_000, colour_type=0)  # over Pillow's warning threshold
    with pytest.raises(RendererError, match="refused"):
        read_image(tmp_path / "big.png", reserve=lambda n: (_ for _ in ()).throw(RendererError("refused")))
    assert not [w for w in recwarn if "DecompressionBomb" in type(w.message).__name__]

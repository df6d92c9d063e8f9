"""Running on untrusted scenes: writes confined to the output folder and checked before
rendering (all or none, no temporary file left by signals), reads confined and bounded,
resource budgets refused before the memory is spent, signals and time limits honoured
between draw calls, fork safety, numbers as the course's C parser reads them, one
error contract."""

from __future__ import annotations

import copy
import json
import os
import pickle
import select
import signal
import struct
import subprocess
import sys
import time
import zlib
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from renderer import Budgets, Program
from renderer.errors import (ArgumentError, ArgumentTypeError, BudgetError, FileAccessError, ForkError, OutputError,
                             RendererError, SceneBudgetError, SceneError, SizeBudgetError)
from renderer.io.files import TEMP_PREFIX, ReadPolicy, check_output, clean_stale_temporaries, read_bytes, write_outputs
from renderer.loaders.keyscript import load_keyscript, parse_keyscript
from renderer.loaders.scene_file import load_scene, parse_scene

from cli_inproc import run_cli
from conftest import REPO, hang_guard

CAM = "camera 0 0 5 0 0 0 0 1 0 45\n"
SCENE = "size 32 24\n" + CAM + "point 0 0 5 1 1 1\ndiffuse 1 0 0\nsphere 0 0 0 1\n"
ENV = {**os.environ, "PYTHONPATH": str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", "")}


def cli(*args, cwd=None, env=None):
    """The command in this process (tests/cli_inproc.py): what it does, not what its
    process does; :func:`cli_process` for that."""
    return run_cli(*args, cwd=cwd, env=env)


def cli_process(*args, cwd=None, timeout=120):
    return subprocess.run([sys.executable, "-m", "renderer", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, env=ENV, timeout=timeout)


def one_error_line(res) -> str:
    assert res.returncode != 0, res.stdout
    assert "Traceback" not in res.stderr, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("renderer: error: "), res.stderr
    return lines[0]


@pytest.fixture
def no_hang():
    """Fail (instead of blocking the suite) if the test takes more than 20 s."""
    with hang_guard(20):
        yield


def png_of_zeros(path: Path, width: int, height: int, colour_type: int = 6) -> None:
    """A PNG of zeros written row by row (never held in memory): tiny on disk, large decoded."""
    channels = {0: 1, 2: 3, 6: 4}[colour_type]

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    z = zlib.compressobj(9)
    row = b"\0" * (1 + width * channels)
    body = b"".join(z.compress(row) for _ in range(height)) + z.flush()
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, colour_type, 0, 0, 0))
                     + chunk(b"IDAT", body) + chunk(b"IEND", b""))


def peak_rss_mb(args, cwd) -> tuple[subprocess.CompletedProcess, float]:
    """Run the command line in a child and measure the child's own peak resident memory
    (VmHWM: getrusage's ru_maxrss would also count the parent's memory at the fork
    before the exec)."""
    code = ("import sys\nfrom renderer.cli import main\ntry:\n    rc = main(sys.argv[1:])\nfinally:\n"
            "    hwm = [l.split()[1] for l in open('/proc/self/status') if l.startswith('VmHWM')][0]\n"
            "    print('PEAK_KB', hwm, file=sys.stderr)\n"
            "sys.exit(rc)\n")
    res = subprocess.run([sys.executable, "-c", code, *map(str, args)], capture_output=True, text=True, cwd=cwd,
                         env=ENV, timeout=120)
    peak = [line for line in res.stderr.splitlines() if line.startswith("PEAK_KB")]
    assert peak, res.stderr
    res.stderr = "\n".join(line for line in res.stderr.splitlines() if not line.startswith("PEAK_KB"))
    return res, int(peak[0].split()[1]) / 1024


# ------------------------------------------------------------------------------------
# writes


@pytest.mark.parametrize("name, phrase", [("/tmp/x.png", "must be relative"), ("../x.png", "must not contain '..'"),
                                          ("a/../../x.png", "must not contain '..'"), ("~/x.png", "must be relative")])
def test_a_scene_output_line_names_a_file_in_the_output_folder(name, phrase):
    with pytest.raises(SceneError) as info:
        parse_scene(CAM + f"output {name}\nsphere 0 0 0 1\n", path="s.txt")
    assert (info.value.line, phrase in str(info.value)) == (2, True), str(info.value)
    assert parse_scene(CAM + "output sub/x.png\nsphere 0 0 0 1\n", path="s.txt").output == "sub/x.png"


def test_the_output_line_is_relative_to_out_dir(gl_available, tmp_path):
    (tmp_path / "s.txt").write_text(SCENE + "output o.png\n")
    (tmp_path / "out").mkdir()
    res = cli("render", tmp_path / "s.txt", "--out-dir", tmp_path / "out", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert sorted(os.listdir(tmp_path / "out")) == ["o.png"] and not (tmp_path / "o.png").exists()


def test_unusable_targets_are_refused_before_rendering(tmp_path):
    (tmp_path / "dir.png").mkdir()
    os.mkfifo(tmp_path / "fifo.png")
    os.symlink(tmp_path / "dir.png", tmp_path / "to_dir.png")
    os.symlink("/dev/null", tmp_path / "to_null.png")
    cases = {"dir.png": "is a directory", "fifo.png": "is a FIFO", "to_dir.png": "is a directory (through a symbolic link)",
             "to_null.png": "is a character device", "x.xyz": "extension '.xyz' is not an image format",
             "noext": "no extension to tell the image format", "missing/x.png": "does not exist", "a" * 252 + ".png": "name is longer"}
    for name, phrase in cases.items():
        with pytest.raises(OutputError, match=phrase.replace("(", r"\(").replace(")", r"\)")):
            check_output(tmp_path / name)
    with pytest.raises(OutputError, match="cannot store this image"):
        check_output(tmp_path / "d.jpg", mode="I;16")
    assert os.path.exists("/dev/null") and not os.path.isfile("/dev/null")
    check_output(tmp_path / ("a" * 251 + ".png"))  # 255 bytes: the limit itself is fine


def test_every_output_or_none(gl_available, tmp_path):
    (tmp_path / "s.txt").write_text(SCENE)
    for depth, phrase in [(tmp_path / "missing" / "d.png", "does not exist"), (tmp_path / "c.png", "the same file"),
                          (tmp_path / "d.jpg", "cannot store")]:
        line = one_error_line(cli("render", tmp_path / "s.txt", "-o", tmp_path / "c.png", "--depth", depth))
        assert phrase in line, line
        assert sorted(os.listdir(tmp_path)) == ["s.txt"]
    res = cli("render", tmp_path / "s.txt", "-o", tmp_path / "c.jpg", "--depth", tmp_path / "d.tif")
    assert res.returncode == 0, res.stderr
    assert Image.open(tmp_path / "c.jpg").format == "JPEG" and Image.open(tmp_path / "d.tif").mode == "I;16"
    (tmp_path / "long").mkdir()
    long_name = tmp_path / "long" / ("b" * 250 + ".png")  # a valid name whose temporary one would be too long
    assert cli("render", tmp_path / "s.txt", "-o", long_name).returncode == 0 and long_name.is_file()
    assert os.listdir(tmp_path / "long") == [long_name.name]


def test_a_failed_write_replaces_nothing_and_leaves_nothing(tmp_path):
    first, second = tmp_path / "a.png", tmp_path / "b.png"
    first.write_bytes(b"old")

    def full_disk(f):
        f.write(b"x" * 100)
        raise OSError(28, "No space left on device")

    targets = [check_output(first), check_output(second)]
    with pytest.raises(OutputError, match="b.png: no space left on the device"):
        write_outputs([(targets[0], lambda f: f.write(b"new")), (targets[1], full_disk)])
    assert first.read_bytes() == b"old" and sorted(os.listdir(tmp_path)) == ["a.png"]


def test_the_data_has_no_name_while_it_is_written_and_stale_temporaries_are_removed(tmp_path):
    """O_TMPFILE: while an output is encoded the folder holds no new name, so a SIGKILL
    then leaves nothing; a named temporary of a dead process is removed by the next write."""
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    stale = tmp_path / f"{TEMP_PREFIX}{int(dead.stdout)}-0123abcd"
    stale.write_bytes(b"left by a SIGKILL")
    mine = tmp_path / f"{TEMP_PREFIX}{os.getpid()}-0123abcd"  # a live process's: kept
    mine.write_bytes(b"")
    seen = []

    def encode(f):
        f.write(b"data")
        seen.append(sorted(os.listdir(tmp_path)))

    write_outputs([(check_output(tmp_path / "x.png"), encode)])
    assert seen == [sorted([mine.name])]  # the stale one already gone, no name for the data yet
    assert sorted(os.listdir(tmp_path)) == sorted([mine.name, "x.png"]) and (tmp_path / "x.png").read_bytes() == b"data"
    assert clean_stale_temporaries(tmp_path) == 0


def render_scene_that_takes_seconds(tmp_path) -> Path:
    lights = "".join(f"point {i % 5 - 2} {i // 5 - 2} 4 0.05 0.05 0.05\n" for i in range(25))
    spheres = "".join(f"sphere 0 0 {-i * 0.01} 3\n" for i in range(25))
    scene = tmp_path / "slow.txt"
    scene.write_text("size 3000 3000\n" + CAM + "specular 1 1 1\nshininess 30\ndiffuse 0.5 0.5 0.5\n" + lights + spheres)
    return scene


# The command line in a child that says "drawing" on stdout once the GL has finished
# the first piece of the frame's work (a paced draw call or a ray-traced tile: each
# ends in ctx.finish), and goes on rendering: the test signals it there, inside a
# render with seconds of work left, on a fast machine or a loaded one alike, instead
# of after a sleep that a loaded machine can spend before the render has begun.
_SAYS_WHEN_DRAWING = """
import sys
import moderngl

real_finish = moderngl.Context.finish


def finish(self):
    real_finish(self)
    if not finish.said:
        finish.said = True
        print("drawing", flush=True)


finish.said = False
moderngl.Context.finish = finish
from renderer.cli import main
sys.exit(main(sys.argv[1:]))
"""


def render_process(*args, **kwargs) -> subprocess.Popen:
    """``renderer render ARGS`` in a child, returned once it has said it is drawing
    (a child that says nothing for 60 s is killed and the test fails)."""
    proc = subprocess.Popen([sys.executable, "-c", _SAYS_WHEN_DRAWING, "render", *map(str, args)], env=ENV,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kwargs)
    ready, _, _ = select.select([proc.stdout], [], [], 60)
    line = proc.stdout.readline() if ready else ""
    if line.strip() != "drawing":
        proc.kill()
        _, err = proc.communicate()
        raise AssertionError(f"the render never waited for a piece of its GL work (ctx.finish: no pacing?), "
                             f"or did not start: {line!r} exit {proc.returncode} {err}")
    return proc


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP])
def test_sigterm_and_sighup_stop_a_real_render_within_a_second_and_leave_no_file(gl_available, tmp_path, sig):
    """Even inside one draw call that takes seconds: while the command renders,
    SIGTERM and SIGHUP keep their default action (nothing has a name on disk)."""
    scene = render_scene_that_takes_seconds(tmp_path)
    out = tmp_path / "o.png"
    proc = render_process(scene, "-o", out)
    sent = time.monotonic()
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    waited = time.monotonic() - sent
    if proc.returncode == 0:
        pytest.skip("the render finished before the signal")
    print(f"{signal.Signals(sig).name}: exited {waited:.2f} s after the signal")
    assert proc.returncode == -sig and "Traceback" not in err, err
    assert waited < 1.0
    assert sorted(os.listdir(tmp_path)) == ["slow.txt"]


def test_ctrl_c_is_honoured_between_draw_calls(gl_available, tmp_path):
    """A frame of many draw calls: without the pacing, llvmpipe would do all their work
    in the final readback, which Python cannot interrupt."""
    scene = tmp_path / "many.txt"
    lights = "".join(f"point {i - 2} 1 5 0.2 0.2 0.2\n" for i in range(4))
    scene.write_text("size 2500 2500\n" + CAM + "diffuse 0.5 0.5 0.5\nspecular 1 1 1\nshininess 20\n" + lights
                     + "".join(f"sphere 0 0 {i * 0.001} {3 + i * 0.001}\n" for i in range(60)))  # 60 draw calls
    # Ctrl-C's default action, as a terminal's foreground job has it (a background
    # job of a non-interactive shell inherits SIGINT ignored: the render would finish)
    proc = render_process(scene, "-o", tmp_path / "o.png",
                          preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    sent = time.monotonic()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    waited = time.monotonic() - sent
    if proc.returncode == 0:
        pytest.skip("the render finished before the interrupt")
    print(f"Ctrl-C: exited {waited:.2f} s after the signal")
    assert proc.returncode == 130 and "interrupted" in err and "Traceback" not in err, err
    assert waited < 2.0  # about 0.2 s of GPU work, plus the exit (without the pacing: over a minute)
    assert sorted(os.listdir(tmp_path)) == ["many.txt"]


def test_timeout_stops_a_render(gl_available, tmp_path):
    scene = render_scene_that_takes_seconds(tmp_path)
    t0 = time.monotonic()
    res = cli_process("render", scene, "-o", tmp_path / "o.png", "--timeout", "1.5")  # the watchdog may end it
    elapsed = time.monotonic() - t0
    if res.returncode == 0:
        pytest.skip("the render finished within the time limit")
    # between draw calls: exit 124 with one line; inside a draw call that outlasts the
    # limit by a second: the watchdog ends the process (status 1)
    assert res.returncode in (124, 1) and "Traceback" not in res.stderr, res.stderr
    if res.returncode == 124:
        assert "--timeout 1.5 seconds" in one_error_line(res)
    assert elapsed < 5 and sorted(os.listdir(tmp_path)) == ["slow.txt"]


def test_sigterm_while_writing_removes_the_temporary_files(tmp_path):
    """In the write phase SIGTERM raises, so named temporary files (used where there
    is no O_TMPFILE) are removed."""
    from renderer.cli.safety import Terminated, terminations_raise

    target = check_output(tmp_path / "x.png")

    def encode(f):
        f.write(b"partial")
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(5)  # the handler raises here

    with pytest.raises(Terminated), terminations_raise():
        write_outputs([(target, encode)])
    assert os.listdir(tmp_path) == []


# ------------------------------------------------------------------------------------
# reads


def test_fifos_and_devices_are_refused_with_their_own_message(tmp_path, no_hang):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    with pytest.raises(SceneError, match="is a FIFO \\(named pipe\\), not a scene file"):
        load_scene(fifo)
    with pytest.raises(SceneError, match="is a character device, not a scene file"):
        load_scene("/dev/zero")
    with pytest.raises(SceneError, match="is a FIFO \\(named pipe\\), not a key script"):
        load_keyscript(fifo)
    for command in ("texture pipe", "mesh pipe"):
        with pytest.raises(SceneError, match="is a FIFO \\(named pipe\\), not a regular file"):
            parse_scene(CAM + command + "\nsphere 0 0 0 1\n", path=str(tmp_path / "s.txt"))
    with pytest.raises(SceneError, match="texture image not found"):
        parse_scene(CAM + "texture nothing.png\n", path=str(tmp_path / "s.txt"))


def test_file_sizes_are_bounded_before_reading(tmp_path):
    (tmp_path / "s.txt").write_text(SCENE)
    with pytest.raises(SceneError, match="over the limit of 50 bytes; raise it with "
                       "--max-scene-bytes"):
        load_scene(tmp_path / "s.txt", budgets=Budgets(max_scene_bytes=50))
    (tmp_path / "k.txt").write_text("input r\n" * 20)
    with pytest.raises(SceneError, match="over the limit of 100 bytes"):
        load_keyscript(tmp_path / "k.txt", budgets=Budgets(max_scene_bytes=100))
    with pytest.raises(FileAccessError, match="over the limit of 10 bytes"):
        read_bytes(tmp_path / "s.txt", "file", 10)


@pytest.fixture
def sandbox(tmp_path):
    """scenes/ (the scene's folder), assets/ (an asset root) and private/ (outside)."""
    for d in ("scenes/sub", "assets", "private"):
        (tmp_path / d).mkdir(parents=True)
    img = np.full((4, 4, 3), 200, np.uint8)
    for p in ("scenes/sub/in.png", "assets/shared.png", "private/secret.png"):
        Image.fromarray(img).save(tmp_path / p)
    (tmp_path / "private" / "m.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    os.symlink(tmp_path / "private", tmp_path / "scenes" / "link")
    return tmp_path


def sandboxed(root: Path, line: str, **kwargs):
    return parse_scene(CAM + line + "\nsphere 0 0 0 1\n", path=str(root / "scenes" / "s.txt"),
                       policy=ReadPolicy.confined([root / "scenes", *kwargs.get("roots", ())]))


def test_sandbox_confines_reads_without_telling_what_exists(sandbox):
    root = sandbox
    assert sandboxed(root, "texture sub/in.png").nodes[0].material.texture is not None
    messages = {}
    for name in ("../private/secret.png", "../private/nothing.png", str(root / "private" / "secret.png"),
                 "link/secret.png", "link/nothing.png"):
        with pytest.raises(SceneError) as info:
            sandboxed(root, f"texture {name}")
        assert "is outside the folders this scene may read" in str(info.value), str(info.value)
        messages[name] = str(info.value).replace("secret", "X").replace("nothing", "X")
    # the same words whether the file exists or not
    assert messages["../private/secret.png"] == messages["../private/nothing.png"]
    assert messages["link/secret.png"] == messages["link/nothing.png"]
    with pytest.raises(SceneError, match="not found: .*/scenes/~/secret.png"):  # no ~ expansion in the sandbox
        sandboxed(root, "texture ~/secret.png")
    with pytest.raises(SceneError, match="outside the folders"):
        sandboxed(root, "mesh ../private/m.obj")
    with pytest.raises(SceneError, match="outside the folders"):
        sandboxed(root, "texture ../assets/shared.png")
    assert sandboxed(root, "texture ../assets/shared.png", roots=[root / "assets"]).nodes[0].material.texture


def test_sandbox_covers_the_files_a_mesh_names(sandbox):
    root = sandbox
    (root / "private" / "m.mtl").write_text("newmtl m\nKd 1 0 0\nmap_Kd ../private/secret.png\n")
    (root / "scenes" / "m.obj").write_text("mtllib ../private/m.mtl\nusemtl m\nv 0 0 0\nv 1 0 0\nv 0 1 0\n"
                                           "vt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n")
    with pytest.raises(SceneError, match="mesh: material library .*private/m.mtl is outside the folders"):
        sandboxed(root, "mesh m.obj")  # what the mesh names outside is not read
    unconfined = parse_scene(CAM + "mesh m.obj\n", path=str(root / "scenes" / "s.txt"))
    texture = unconfined.collect()[0][0].material.texture
    assert np.all(texture.image[..., :3] == 200)  # without the sandbox it is read


def test_sandbox_from_the_command_line_and_the_environment(gl_available, sandbox):
    root = sandbox
    (root / "scenes" / "s.txt").write_text(SCENE + "texture ../private/secret.png\ncube 1\n")
    for args, env in [(["--sandbox"], {}), ([], {"RENDERER_SANDBOX": "1"})]:
        res = cli("render", root / "scenes" / "s.txt", "-o", root / "o.png", *args, env=env)
        line = one_error_line(res)
        assert "s.txt:6: texture: texture image " in line and "private/secret.png is outside" in line
    (root / "scenes" / "s.txt").write_text(SCENE + "texture ../assets/shared.png\ncube 1\n")
    res = cli("render", root / "scenes" / "s.txt", "-o", root / "o.png", "--sandbox", "--asset-root", root / "assets")
    assert res.returncode == 0, res.stderr


SECRET_GLSL = "// TOP-SECRET-42\nfloat leaked() { return 42.0; }\n"
USER_FRAG = '#version 330 core\n#include "surface_in.glsl"\n#include "{include}"\nout vec4 c;\nvoid main() {{ c = vec4(1.0); }}\n'


def test_a_sandboxed_shader_cannot_include_a_file_outside_its_folders(sandbox):
    """The includes of a user's shader are read through the sandbox when the Program
    is made: one outside is refused, with the same words whether it exists or not,
    and its content never appears; our own include blocks stay includable."""
    root = sandbox
    (root / "private" / "secret.glsl").write_text(SECRET_GLSL)
    policy = ReadPolicy.confined([root / "scenes"])
    messages = {}
    for name in ("../private/secret.glsl", "../private/nothing.glsl", str(root / "private" / "secret.glsl"),
                 "link/secret.glsl", "link/nothing.glsl", "sub/../../private/secret.glsl"):
        (root / "scenes" / "mine.frag").write_text(USER_FRAG.format(include=name))
        with pytest.raises(FileAccessError) as info:
            Program.from_files(root / "scenes" / "mine.frag", policy=policy)
        message = str(info.value)
        assert message.startswith(f"{root / 'scenes' / 'mine.frag'}:3: include file "), message
        assert "is outside the folders this scene may read" in message, message
        assert "TOP-SECRET" not in message and "leaked" not in message
        messages[name] = message.replace("secret", "X").replace("nothing", "X")
    assert messages["../private/secret.glsl"] == messages["../private/nothing.glsl"]
    assert messages["link/secret.glsl"] == messages["link/nothing.glsl"]
    # the same file is read without the sandbox (so the refusal above is the sandbox's)
    (root / "scenes" / "mine.frag").write_text(USER_FRAG.format(include="../private/secret.glsl"))
    assert "TOP-SECRET-42" in Program.from_files(root / "scenes" / "mine.frag").sources["fragment"].text
    # inside the sandbox, and our own blocks, are fine
    (root / "scenes" / "sub" / "mine.glsl").write_text("float mine() { return 1.0; }\n")
    (root / "scenes" / "mine.frag").write_text(USER_FRAG.format(include="sub/mine.glsl"))
    text = Program.from_files(root / "scenes" / "mine.frag", policy=policy).sources["fragment"].text
    assert "float mine()" in text and "v_normal" in text  # surface_in.glsl, from shaders/include/
    # a stage's own file outside is refused before it is looked at
    with pytest.raises(FileAccessError, match="fragment shader .*private/x.frag is outside the folders"):
        Program.from_files(root / "private" / "x.frag", policy=policy)


def test_a_sandboxed_scene_file_shader_cannot_include_outside(gl_available, sandbox):
    root = sandbox
    (root / "private" / "secret.glsl").write_text(SECRET_GLSL)
    (root / "scenes" / "mine.frag").write_text(USER_FRAG.format(include="../private/secret.glsl"))
    with pytest.raises(SceneError, match=r"s\.txt:2: shader: .*mine\.frag:3: include file .*secret\.glsl is outside"):
        sandboxed(root, "shader mine.frag")
    (root / "scenes" / "s.txt").write_text(SCENE + "shader mine.frag\ncube 1\n")
    line = one_error_line(cli("render", root / "scenes" / "s.txt", "-o", root / "o.png", "--sandbox"))
    assert "s.txt:6: shader: " in line and "secret.glsl is outside the folders" in line, line
    assert "TOP-SECRET" not in line and "leaked" not in line
    assert not (root / "o.png").exists()


def _include_chain(folder: Path, levels: int, copies: int) -> Path:
    """f0.frag includes f1.glsl ``copies`` times, which includes f2.glsl as often, ...,
    down to a leaf: ``copies ** levels`` leaves when expanded."""
    for k in range(levels, 0, -1):
        body = "float leaf() { return 1.0; }\n" if k == levels else f'#include "f{k + 1}.glsl"\n' * copies
        (folder / f"f{k}.glsl").write_text("// level %d\n" % k + body)
    (folder / "f0.frag").write_text('#version 330 core\n' + '#include "f1.glsl"\n' * copies
                                    + "out vec4 c;\nvoid main() { c = vec4(1.0); }\n")
    return folder / "f0.frag"


def test_an_include_bomb_is_refused_at_once(tmp_path):
    """A file that includes the next twice, 17 levels deep (2^17 copies of the leaf),
    is refused by its depth as soon as the expansion gets there; one 4 times, 9 levels
    deep (within the depth), by the number of includes; neither is expanded."""
    from renderer import Program
    from renderer.errors import ShaderError

    for name in ("deep", "wide"):
        (tmp_path / name).mkdir()
    deep, wide = _include_chain(tmp_path / "deep", 17, 2), _include_chain(tmp_path / "wide", 9, 4)
    t0 = time.perf_counter()
    with pytest.raises(ShaderError, match=r"f16\.glsl:2: includes nest deeper than 16 levels \(from .*f0\.frag\)"):
        Program.from_files(deep)
    t1 = time.perf_counter()
    with pytest.raises(ShaderError, match=r"f0\.frag: more than 1024 #include expansions"):
        Program.from_files(wide)
    t2 = time.perf_counter()
    print(f"include bombs refused in {(t1 - t0) * 1e3:.1f} ms (deep) and {(t2 - t1) * 1e3:.1f} ms (wide)")
    assert t2 - t0 < 0.5
    ok = tmp_path / "ok"
    ok.mkdir()
    source = Program.from_files(_include_chain(ok, 16, 1)).sources["fragment"]  # 16 levels is allowed
    assert source.text.count("float leaf()") == 1 and len(source.files) == 17


def test_a_shader_and_its_expanded_includes_are_bounded_by_max_shader_bytes(tmp_path):
    from renderer import Program

    (tmp_path / "big.glsl").write_text("// " + "x" * 100_000 + "\n")
    (tmp_path / "a.frag").write_text('#version 330 core\n' + '#include "big.glsl"\n' * 12
                                     + "out vec4 c;\nvoid main() { c = vec4(1.0); }\n")
    with pytest.raises(BudgetError, match=r"a\.frag with its includes expanded is over 1048576 bytes \(reached at "
                                          r".*big\.glsl:1\); raise it with --max-shader-bytes N \(Budgets\.max_shader_bytes\)"):
        Program.from_files(tmp_path / "a.frag")
    assert len(Program.from_files(tmp_path / "a.frag", budgets=Budgets(max_shader_bytes=2 << 20))
               .sources["fragment"].text) > 1_200_000
    with pytest.raises(FileAccessError, match=r"big\.glsl is 100004 bytes or more, over the limit of 50000 bytes"):
        Program.from_files(tmp_path / "a.frag", budgets=Budgets(max_shader_bytes=50_000))
    (tmp_path / "s.txt").write_text(CAM + "shader a.frag\nsphere 0 0 0 1\n")
    with pytest.raises(SceneBudgetError, match=r"s\.txt:2: shader: .*over 1048576 bytes"):
        load_scene(tmp_path / "s.txt")


# ------------------------------------------------------------------------------------
# budgets


def test_framebuffer_budget_refused_before_memory_is_spent(gl_available, tmp_path):
    (tmp_path / "s.txt").write_text("size 16384 8192\n" + CAM + "sphere 0 0 0 1\n")
    res, peak = peak_rss_mb(["render", tmp_path / "s.txt", "-o", tmp_path / "o.png"], tmp_path)
    line = one_error_line(res)
    assert "s.txt:1: size: image size 16384x8192 at samples=4" in line and "--max-pixel-samples" in line
    assert "fewer samples" in line and "smaller size" in line
    print(f"16384x8192 refused at a peak of {peak:.0f} MB (it would take about 5.9 GB)")
    assert peak < 400
    with pytest.raises(SizeBudgetError):
        from renderer.render.offscreen import OffscreenRenderer
        OffscreenRenderer(100, 100, samples=4, budgets=Budgets(max_pixel_samples=1000))


def test_incomplete_framebuffers_are_one_clear_error(make_renderer):
    with pytest.raises(RendererError, match="cannot make a 16x16 framebuffer with samples=3.*fewer samples"):
        make_renderer(16, 16, samples=3)


def test_texture_budget_is_checked_from_the_header_before_decoding(gl_available, tmp_path):
    png_of_zeros(tmp_path / "bomb.png", 6000, 6000)  # 144 MB decoded, a few hundred KB on disk
    Image.fromarray(np.zeros((8, 8, 4), np.uint8)).save(tmp_path / "small.png")
    assert (tmp_path / "bomb.png").stat().st_size < 1_000_000
    for name in ("bomb", "small"):
        (tmp_path / f"{name}.txt").write_text(SCENE + f"texture {name}.png\ncube 1\n")
    base, base_peak = peak_rss_mb(["render", tmp_path / "small.txt", "-o", tmp_path / "o.png",
                                   "--max-texture-bytes", "64M"], tmp_path)
    assert base.returncode == 0, base.stderr
    res, peak = peak_rss_mb(["render", tmp_path / "bomb.txt", "-o", tmp_path / "b.png", "--max-texture-bytes", "64M"],
                            tmp_path)
    line = one_error_line(res)
    assert "bomb.txt:6: texture: bomb.png decodes to 144000000 bytes" in line and "--max-texture-bytes" in line
    print(f"a 144 MB texture refused at a peak of {peak:.0f} MB ({base_peak:.0f} MB with a small texture)")
    assert peak < base_peak + 40


def test_a_texture_is_decoded_once_whatever_its_filters(tmp_path):
    Image.fromarray(np.zeros((100, 100, 4), np.uint8)).save(tmp_path / "t.png")
    lines = "".join(f"texture t.png {f}\ncube 1\n" for f in ("nearest", "linear", "mipmap", "trilinear", "anisotropic"))
    scene = parse_scene(CAM + lines, path=str(tmp_path / "s.txt"), budgets=Budgets(max_texture_bytes=60_000))
    textures = [n.material.texture for n in scene.nodes]
    assert len({t.filter for t in textures}) == 5
    assert all(t.image is textures[0].image for t in textures)  # one decoded array, counted once (40 KB)
    with pytest.raises(SceneBudgetError, match="s.txt:2: texture: t.png decodes to 40000 bytes"):
        parse_scene(CAM + lines, path=str(tmp_path / "s.txt"), budgets=Budgets(max_texture_bytes=30_000))


def test_triangle_budget_refused_before_memory_is_spent(tmp_path):
    (tmp_path / "s.txt").write_text(CAM + "".join(f"teapot {1 + i / 10000}\n" for i in range(10000)))
    res, peak = peak_rss_mb(["render", tmp_path / "s.txt", "-o", tmp_path / "o.png", "--max-triangles", "1M"],
                            tmp_path)
    line = one_error_line(res)
    assert "s.txt:" in line and "teapot: the scene would have" in line and "--max-triangles" in line
    print(f"10,000 teapots of different sizes refused at a peak of {peak:.0f} MB (they would take 4.7 GB)")
    assert peak < 400
    with pytest.raises(SceneBudgetError, match=":7: tri: the scene would have 3 triangles"):
        parse_scene(CAM + "vertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n" + "tri 0 1 2\n" * 3,
                    path="s.txt", budgets=Budgets(max_triangles=2))


def test_key_script_expansion_is_bounded_before_it_is_expanded():
    text = "alias many " + " ".join(["r"] * 1000) + "\ninput " + " ".join(["many"] * 1000) + "\n"  # 10^6 presses
    t0 = time.perf_counter()
    with pytest.raises(SceneBudgetError, match="k.txt:2: the key script expands to more than 100000"):
        parse_keyscript(text, path="k.txt")
    assert time.perf_counter() - t0 < 1.0
    assert len(parse_keyscript(text, path="k.txt", budgets=Budgets(max_key_presses=10 ** 6))) == 10 ** 6


def gltf_chain(path: Path, depth: int) -> None:
    pos = struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0)
    import base64
    nodes = [{"children": [i + 1], "translation": [0.001, 0, 0]} for i in range(depth - 1)] + [{"mesh": 0}]
    path.write_text(json.dumps({
        "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": nodes,
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
        "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0],
                       "max": [1, 1, 0]}],
        "bufferViews": [{"buffer": 0, "byteLength": 36}],
        "buffers": [{"byteLength": 36, "uri": "data:application/octet-stream;base64," + base64.b64encode(pos).decode()}]}))


def test_gltf_node_depth_is_bounded_and_the_traversal_is_linear(tmp_path):
    gltf_chain(tmp_path / "deep.gltf", 4000)  # trimesh's own lookup takes minutes (cubic in the depth)
    t0 = time.perf_counter()
    with pytest.raises(SceneBudgetError, match="s.txt:2: mesh: the model file's nodes nest more than 256 deep"):
        parse_scene(CAM + "mesh deep.gltf\n", path=str(tmp_path / "s.txt"))
    elapsed = time.perf_counter() - t0
    gltf_chain(tmp_path / "ok.gltf", 400)
    scene = parse_scene(CAM + "mesh ok.gltf\n", path=str(tmp_path / "s.txt"), budgets=Budgets(max_node_depth=512))
    (drawable,) = scene.collect()[0]
    np.testing.assert_allclose((drawable.world @ [0, 0, 0, 1])[:3], (0.399, 0, 0), atol=1e-6)  # 399 translations
    print(f"a 4000-deep glTF chain refused in {elapsed:.2f} s")
    assert elapsed < 2
    with pytest.raises(ArgumentError, match="max_node_depth must be at most 512"):
        Budgets(max_node_depth=5000)


# ------------------------------------------------------------------------------------
# fork safety


def test_a_renderer_in_a_forked_child_never_hangs(make_renderer):
    """A real fork after the parent had a renderer: in the child, using the parent's
    renderer or making a new one raises ForkError (saying to use spawn) at once, and the
    inherited renderer is dropped without blocking."""
    r = make_renderer(8, 8)
    r.render(parse_scene(CAM + "sphere 0 0 0 1\n"))
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: report, never return into pytest
        code = 0
        try:
            from renderer.render.offscreen import OffscreenRenderer
            messages = []
            for attempt in (lambda: r.render(parse_scene(CAM + "sphere 0 0 0 1\n")), lambda: OffscreenRenderer(8, 8)):
                try:
                    attempt()
                    messages.append("no error")
                except ForkError as exc:
                    messages.append("ForkError: " + str(exc))
            r.close()
            os.write(write, json.dumps(messages).encode())
        except BaseException as exc:  # pragma: no cover - reported to the parent
            os.write(write, json.dumps([repr(exc)]).encode())
            code = 1
        os._exit(code)
    os.close(write)
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            break
        time.sleep(0.05)
    else:
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
        pytest.fail("the forked child blocked")
    messages = json.loads(os.read(read, 65536).decode())
    os.close(read)
    assert len(messages) == 2 and all(m.startswith("ForkError:") and "'spawn'" in m for m in messages), messages
    assert r.render(parse_scene(CAM + "sphere 0 0 0 1\n")).shape == (8, 8, 4)  # the parent's still works


def _pool_child(_):
    from renderer.render.offscreen import OffscreenRenderer
    try:
        OffscreenRenderer(8, 8)
    except ForkError as exc:
        return str(exc)
    return "no error"


def test_a_fork_pool_gets_the_spawn_advice(gl_available):
    import multiprocessing

    with multiprocessing.get_context("fork").Pool(1) as pool:
        result = pool.map_async(_pool_child, [0]).get(timeout=30)
    assert "'spawn'" in result[0]


# ------------------------------------------------------------------------------------
# numbers and the error contract


@pytest.mark.parametrize("token", ["1_000", "\u0663", "\uff11", "1e", "0x10", "--1", "1.2.3"])
def test_numbers_are_ascii_decimal_and_exponent_forms(token):
    with pytest.raises(SceneError, match="is not a number"):
        parse_scene(CAM + f"sphere {token}\n", path="s.txt")
    for good in ("2", "+2", "2.", ".5e1", "5E-1", "-0.5e+1"):
        parse_scene(CAM + f"translate {good} 0 0\nsphere 1\n", path="s.txt")


@pytest.mark.parametrize("separator", ["\u00a0", "\u2028", "\u3000", "\x0b", "\x0c"])
def test_only_ascii_spaces_and_tabs_separate_words(separator):
    with pytest.raises(SceneError):
        parse_scene(CAM + f"sphere{separator}1\n", path="s.txt")
    with pytest.raises(SceneError):
        parse_scene(CAM.replace(" ", separator), path="s.txt")
    parse_scene(CAM.replace(" ", "\t") + "sphere \t 1\n", path="s.txt")
    with pytest.raises(SceneError):
        parse_keyscript(f"input{separator}r\n", path="k.txt")


def test_command_line_numbers_are_ascii(tmp_path):
    for args in (["--samples", "\u0663"], ["--size", "1_0x10"], ["--size", "\u0663x3"], ["--timeout", "1_0"]):
        res = cli("render", tmp_path / "s.txt", *args)
        assert res.returncode == 2 and "Traceback" not in res.stderr and "error: argument" in res.stderr


def test_renderers_cannot_be_copied_or_pickled(make_renderer):
    r = make_renderer(8, 8)
    for attempt in (copy.copy, copy.deepcopy, pickle.dumps):
        with pytest.raises(ArgumentTypeError, match="cannot be"):
            attempt(r)
    assert r.render(parse_scene(CAM + "sphere 0 0 0 1\n")).shape == (8, 8, 4)  # and the original is intact


def test_a_mesh_never_prints_a_trimesh_traceback_without_scipy(gl_available, tmp_path):
    (tmp_path / "m.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    (tmp_path / "s.txt").write_text(SCENE + "mesh m.obj\n")
    code = ("import builtins, sys\nreal = builtins.__import__\n"
            "def blocked(name, *a, **k):\n"
            "    if name == 'scipy' or name.startswith('scipy.'):\n        raise ImportError('no scipy')\n"
            "    return real(name, *a, **k)\nbuiltins.__import__ = blocked\n"
            "from renderer.cli import main\nsys.exit(main(sys.argv[1:]))\n")
    res = subprocess.run([sys.executable, "-c", code, "render", str(tmp_path / "s.txt"), "-o", str(tmp_path / "o.png")],
                         capture_output=True, text=True, env=ENV, timeout=120)
    assert res.returncode == 0 and res.stderr == "", res.stderr


def test_huge_transforms_are_one_line_errors():
    with pytest.raises(SceneError, match="s.txt:3: sphere: the transform is beyond single precision"):
        parse_scene(CAM + "scale 1e300 1e300 1e300\nsphere 0 0 0 1\n", path="s.txt")


def test_a_size_beyond_the_gl_limit_is_reported_at_the_size_line(gl_available, tmp_path):
    (tmp_path / "s.txt").write_text(CAM + "size 100000 10\nsphere 0 0 0 1\n")
    line = one_error_line(cli("render", tmp_path / "s.txt", "-o", tmp_path / "o.png", "--samples", "1",
                              "--max-pixel-samples", "1G"))
    assert "s.txt:2: size: image size 100000x10 is beyond this OpenGL's limit" in line


def test_budgets_are_checked_values():
    with pytest.raises(ArgumentError, match="max_triangles"):
        Budgets(max_triangles=0)
    assert Budgets().max_pixel_samples >= 7680 * 4320 * 4  # an 8K image at 4x fits the default


def test_without_o_tmpfile_the_named_temporary_is_removed_on_errors_and_signals(tmp_path, monkeypatch):
    from renderer.cli.safety import Terminated, terminations_raise

    monkeypatch.delattr(os, "O_TMPFILE")
    target = check_output(tmp_path / "x.png")
    names = []

    def encode(f):
        f.write(b"partial")
        names.extend(os.listdir(tmp_path))
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(5)  # the handler raises here

    with pytest.raises(Terminated), terminations_raise():
        write_outputs([(target, encode)])
    assert len(names) == 1 and names[0].startswith(TEMP_PREFIX)  # a named temporary existed ...
    assert os.listdir(tmp_path) == []  # ... and is gone
    write_outputs([(target, lambda f: f.write(b"whole"))])
    assert os.listdir(tmp_path) == ["x.png"] and (tmp_path / "x.png").read_bytes() == b"whole"


def test_32_bit_integer_images_are_scaled_to_their_range(tmp_path):
    from renderer.io.images import read_image

    values = np.array([[0, 2 ** 30, 2 ** 31 - 1]], np.int32)
    Image.fromarray(values).save(tmp_path / "i32.tif")
    data, _ = read_image(tmp_path / "i32.tif")
    np.testing.assert_allclose(data[0], [0, 0.5, 1.0], atol=1e-6)  # not 16-bit-scaled (nearly black)


def test_gltf_external_buffers_are_read_through_the_sandbox(tmp_path):
    pos = struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0)
    for folder in ("scenes", "private"):
        (tmp_path / folder).mkdir()
    (tmp_path / "scenes" / "buf.bin").write_bytes(pos)
    (tmp_path / "private" / "buf.bin").write_bytes(pos)
    doc = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
           "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
           "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0],
                          "max": [1, 1, 0]}],
           "bufferViews": [{"buffer": 0, "byteLength": 36}], "buffers": [{"byteLength": 36, "uri": "buf.bin"}]}
    (tmp_path / "scenes" / "in.gltf").write_text(json.dumps(doc))
    doc["buffers"][0]["uri"] = "../private/buf.bin"
    (tmp_path / "scenes" / "out.gltf").write_text(json.dumps(doc))
    policy = ReadPolicy.confined([tmp_path / "scenes"])
    path = str(tmp_path / "scenes" / "s.txt")
    assert parse_scene(CAM + "mesh in.gltf\n", path=path, policy=policy).collect()[0][0].mesh.vertex_count == 3
    assert parse_scene(CAM + "mesh out.gltf\n", path=path).collect()[0][0].mesh.vertex_count == 3
    with pytest.raises(SceneError, match="private/buf.bin is outside the folders"):
        parse_scene(CAM + "mesh out.gltf\n", path=path, policy=policy)


def test_replay_takes_the_same_flags(gl_available, tmp_path):
    (tmp_path / "s.txt").write_text(SCENE + "texture /etc/passwd\ncube 1\n")
    (tmp_path / "k.txt").write_text("save\n")
    line = one_error_line(cli("replay", tmp_path / "s.txt", tmp_path / "k.txt", "--out-dir", tmp_path, "--sandbox"))
    assert "s.txt:6: texture: texture image /etc/passwd is outside" in line
    (tmp_path / "k.txt").write_text("input r r r\nsave\n")
    line = one_error_line(cli("replay", tmp_path / "s.txt", tmp_path / "k.txt", "--max-key-presses", "2"))
    assert "k.txt:1: the key script expands to more than 2 key presses" in line


def test_per_pixel_outputs_are_checked_first_and_written_all_or_none(gl_available, tmp_path):
    (tmp_path / "s.txt").write_text(SCENE)
    (tmp_path / "o.depth.npy").mkdir()  # one target unusable: nothing at all is written
    line = one_error_line(cli("render", tmp_path / "s.txt", "-o", tmp_path / "o.jpg", "--outputs", "color,depth"))
    assert "o.depth.npy" in line and "is a directory" in line
    assert sorted(os.listdir(tmp_path)) == ["o.depth.npy", "s.txt"]
    (tmp_path / "o.depth.npy").rmdir()
    assert cli("render", tmp_path / "s.txt", "-o", tmp_path / "o.jpg", "--outputs", "color,depth").returncode == 0
    assert Image.open(tmp_path / "o.jpg").format == "JPEG"
    assert sorted(os.listdir(tmp_path)) == ["o.camera.json", "o.depth.npy", "o.jpg", "s.txt"]


def test_a_texture_beyond_the_gl_limit_is_reported_at_its_line(gl_available, tmp_path):
    from renderer.gl.context import create_context, gl_info

    gl = create_context()
    with gl.ctx:
        limit = gl_info(gl.ctx)["max_texture_size"]
    gl.release()
    Image.fromarray(np.zeros((1, limit + 1, 3), np.uint8)).save(tmp_path / "wide.png")
    (tmp_path / "s.txt").write_text(SCENE + "texture wide.png\ncube 1\n")
    # rasterized: the ray tracer samples no textures (and this file is HW3, which it would trace)
    line = one_error_line(cli("render", tmp_path / "s.txt", "-o", tmp_path / "o.png", "--method", "raster"))
    assert f"s.txt:6: texture wide.png is {limit + 1}x1, larger than this OpenGL's GL_MAX_TEXTURE_SIZE" in line
    assert sorted(os.listdir(tmp_path)) == ["s.txt", "wide.png"]


def test_huge_stereo_arguments_are_one_line(gl_available, tmp_path):
    (tmp_path / "s.txt").write_text(SCENE)
    line = one_error_line(cli("render", tmp_path / "s.txt", "-o", tmp_path / "o.png", "--stereo", "anaglyph",
                              "--interocular", "1e20"))
    assert "interocular distance 1e+20 is too large" in line
    assert sorted(os.listdir(tmp_path)) == ["s.txt"]


def test_a_gltf_image_counts_against_the_texture_budget_before_it_is_decoded(tmp_path):
    import base64

    png_of_zeros(tmp_path / "bomb.png", 6000, 6000)  # 144 MB decoded
    blob = struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0) + struct.pack("<6f", 0, 0, 1, 0, 0, 1)
    doc = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
           "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "material": 0}]}],
           "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
           "textures": [{"source": 0}],
           "images": [{"uri": "data:image/png;base64," + base64.b64encode((tmp_path / "bomb.png").read_bytes()).decode()}],
           "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0],
                          "max": [1, 1, 0]},
                         {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2"}],
           "bufferViews": [{"buffer": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 24}],
           "buffers": [{"byteLength": 60, "uri": "data:application/octet-stream;base64,"
                        + base64.b64encode(blob).decode()}]}
    (tmp_path / "bomb.gltf").write_text(json.dumps(doc))
    with pytest.raises(SceneBudgetError, match="s.txt:2: mesh: bomb.gltf decodes to 144000000 bytes"):
        parse_scene(CAM + "mesh bomb.gltf\n", path=str(tmp_path / "s.txt"), budgets=Budgets(max_texture_bytes=64 << 20))

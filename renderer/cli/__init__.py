"""The command line: ``renderer render``, ``info``, ``view``, ``serve`` and ``replay`` (also ``python -m renderer``)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..errors import GLUnavailableError, MissingExtraError, RendererError, RenderTimeout, SceneError
from ..render.options import DEFAULT_SIZE
from ..render.outputs import NORMAL_SPACES, OUTPUTS, output_paths
from ..scene.material import ILLUMINATIONS, SHADINGS
from ..viewer.keys import keys_help
from .arguments import (EXIT_BAD_INPUT, EXIT_FAILURE, EXIT_OK, METHOD_CHOICES, METHOD_HELP, add_path_arguments,
                        add_stereo_arguments, path_options, positive_int, size)
from .batch import add_many_parsers, many_commands
from .replay import add_replay_parser, cmd_replay
from .serve import add_serve_parser, cmd_serve
from .safety import (Expired, Terminated, add_untrusted_arguments, budgets_from, guarded, located, scene_output,
                     terminations_raise)

EXIT_TIMEOUT = 124  # as timeout(1)


CLI_OUTPUTS = tuple(n for n in OUTPUTS if n != "segmentation")  # a scene file gives no classes


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="renderer",
        description="Render CSE167x scene files with OpenGL, headless (EGL, or OSMesa as fallback).",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    render = sub.add_parser("render", help="render a scene file to PNG",
                            description="Render a scene file (HW2 or HW3 dialect) to a PNG image.")
    render.add_argument("scene", metavar="SCENE", help="scene file")
    render.add_argument("-o", "--output", metavar="OUT.png",
                        help="output image, its format from its extension (default: the scene's `output` line, "
                             "else SCENE's name with .png, in --out-dir)")
    render.add_argument("--out-dir", default=".", metavar="DIR",
                        help="the folder of the scene's `output` name and of the default name (default: the "
                             "current folder)")
    render.add_argument("--size", type=size, metavar="WxH", help="image size (default: the scene's `size`, else 640x480)")
    render.add_argument("--samples", type=positive_int, default=4, metavar="N",
                        help="multisample count (default 4; 1 turns multisampling off, as the course's images)")
    render.add_argument("--depth", metavar="DEPTH.png",
                        help="also write eye-space depth as a 16-bit PNG (see --depth-scale; 0 = background)")
    render.add_argument("--depth-scale", type=float, default=1000.0, metavar="S",
                        help="depth PNG value per scene unit (default 1000: millimetres for metres)")
    render.add_argument("--shading", choices=SHADINGS, help="where lighting is evaluated, for every object (overrides the file)")
    render.add_argument("--illumination", choices=ILLUMINATIONS,
                        help="the specular formula, for every object (overrides the file)")
    render.add_argument("--srgb", action="store_true",
                        help="encode colours with the sRGB transfer function (default: linear, as OpenGL and the course)")
    render.add_argument("--lenient", action="store_true",
                        help="warn about and skip unknown commands instead of failing, as the course's parser did")
    render.add_argument("--edges", action="store_true", help="draw every triangle's edges over the shaded surfaces")
    render.add_argument("--normal-lines", choices=("vertex", "face"), help="draw normals as short lines")
    render.add_argument("--post", metavar="EFFECTS",
                        help="passes over the image, in order, comma-separated: tonemap[:EXPOSURE[:CURVE]], fxaa, "
                             "outline[:DEPTH[:DEGREES]], blur[:RADIUS[:SIGMA]] or a .frag file")
    render.add_argument("--backend", choices=("egl", "osmesa"), help="OpenGL backend (default: RENDERER_GL, else egl then osmesa)")
    render.add_argument("--method", choices=METHOD_CHOICES, default="auto", help=METHOD_HELP)
    add_path_arguments(render)
    render.add_argument("--shadows", action=argparse.BooleanOptionalAction, default=None,
                        help="shadow maps when rasterizing (default: the scene's `shadows` line; on for HW3 files)")
    render.add_argument("--shadow-resolution", type=positive_int, default=1024, metavar="N",
                        help="texels per side of each shadow map (default 1024; a point light has six)")
    render.add_argument("--outputs", metavar="LIST",
                        help="comma-separated outputs of " + ", ".join(CLI_OUTPUTS) + ": colour as OUT.png, the others "
                             "as OUT.NAME.npy (float32 depth, distance and normals, int32 instance ids, -1 = "
                             "background; radiance and albedo float32, the path tracer's), plus the camera as "
                             "OUT.camera.json; --method pathtrace always writes OUT.radiance.npy and "
                             "OUT.albedo.npy too")
    render.add_argument("--normal-space", choices=NORMAL_SPACES, default="camera",
                        help="axes of the normals output: camera (OpenGL eye: x right, y up, z back; default), "
                             "opencv (x right, y down, z forward) or world")
    render.add_argument("--wireframe", action="store_true", help="draw every polygon as its outline")
    add_stereo_arguments(render, "write")
    add_untrusted_arguments(render)

    add_replay_parser(sub)
    add_many_parsers(sub)  # batch, turntable, dataset

    info = sub.add_parser("info", help="print the OpenGL backend, implementation and limits")
    info.add_argument("--backend", choices=("egl", "osmesa"), help="OpenGL backend to query")

    view = sub.add_parser("view", help="show a scene in a window (orbit, pan, zoom; needs a display)",
                          description="Show a scene file in an interactive window (GLFW, OpenGL 3.3). "
                                      "The window is drawn by the same code as `renderer render`.",
                          epilog="keys:\n" + keys_help(), formatter_class=argparse.RawDescriptionHelpFormatter)
    view.add_argument("scene", metavar="SCENE", help="scene file")
    view.add_argument("--size", type=size, metavar="WxH",
                      help="image size (default: the scene's `size`, else 640x480); the window's, in screen units")
    view.add_argument("--samples", type=positive_int, default=1, metavar="N",
                      help="multisample count of the window (default 1, exactly as `render --samples 1`)")
    view.add_argument("--controls", choices=("orbit", "course"), default="orbit",
                      help="orbit: mouse trackball, pan and zoom (default); course: the HW2 viewer's keys")
    add_stereo_arguments(view, "show")
    view.add_argument("--no-quad-buffer", dest="quad_buffer", action="store_false",
                      help="with --stereo, do not ask for a quad-buffered stereo window")
    view.add_argument("--srgb", action="store_true", help="encode colours with the sRGB transfer function")
    view.add_argument("--shadow-resolution", type=positive_int, default=1024, metavar="N",
                      help="texels per side of each shadow map (key o; default 1024)")
    view.add_argument("--lenient", action="store_true",
                      help="warn about and skip unknown commands instead of failing, as the course's parser did")
    add_serve_parser(sub)
    return parser


def _output_path(args, scene) -> tuple[Path, str | None]:
    """The colour image's path, and the folder it must stay inside (``--out-dir``,
    for a name the scene's ``output`` line gives; else None)."""
    if args.output:
        return Path(args.output), None
    named = scene_output(scene, args.out_dir)
    if named is not None:
        return named, args.out_dir
    return Path(args.out_dir) / (Path(args.scene).stem + ".png"), None


def _output_names(args) -> tuple[str, ...] | None:
    if args.outputs is None:
        return None
    from ..render.outputs import check_outputs

    names = check_outputs(args.outputs)
    if "segmentation" in names:
        raise RendererError("--outputs segmentation needs classes for the scene's objects, which a scene file "
                            "cannot give; use instance ids, or the Python API's render(..., classes=...)")
    return names


def _describe(result, name: str, samples: int) -> str:
    if name == "camera":
        return "camera: K, poses, near/far, size; instance ids"
    if name == "color" and result.method == "pathtrace":
        return f"{result.width}x{result.height}, path traced, {result.spp} spp in {result.seconds:.2f} s"
    if name == "color":
        return f"{result.width}x{result.height}, samples={samples}"
    value = result[name]
    return f"{name}, {value.dtype} {'x'.join(map(str, value.shape))}"


def cmd_render(args) -> int:
    from ..io.files import check_output
    from ..io.images import OutputSet, check_output_paths, depth_to_uint16
    from ..render.offscreen import OffscreenRenderer
    from ..render.raytrace.buffers import DEFAULT_MAXDEPTH
    from ..loaders.scene_file import load_scene

    from ..render.post import parse_chain

    names = _output_names(args)
    path = path_options(args)  # before the scene: a bad combination costs no loading
    if args.method == "pathtrace":  # the radiance and albedo beside the image, always
        names = tuple(dict.fromkeys(("color", *(names or ()), "radiance", "albedo")))
    post = parse_chain(args.post) if args.post else None  # before the scene: a bad spec costs no loading
    budgets = budgets_from(args)
    scene = load_scene(args.scene, lenient=args.lenient, sandbox=args.sandbox, asset_roots=args.asset_root,
                       budgets=budgets)
    width, height = args.size or scene.size or DEFAULT_SIZE
    out, root = _output_path(args, scene)
    stereo = getattr(args, "stereo", None)
    if stereo and args.depth:
        raise RendererError("--depth cannot be combined with --stereo (which eye's depth?); render the depth without --stereo")
    if stereo and names:
        raise RendererError("--outputs cannot be combined with --stereo; render the outputs without --stereo")
    if stereo and (post or args.edges or args.normal_lines):
        raise RendererError("--post, --edges and --normal-lines cannot be combined with --stereo yet; render without --stereo")
    # Every target is checked before anything is rendered.
    transparent = not stereo and scene.background_alpha < 1.0  # RGBA, straight alpha; else RGB as always
    outputs = OutputSet()  # the colour image in the format of its extension, the 16-bit depth: all or none
    if not names:
        outputs.add("colour", out, "output image", mode="RGBA" if transparent else "RGB", root=root)
    if args.depth:
        outputs.add("depth", args.depth, "--depth image", mode="I;16")
    if names:
        check_output_paths(list(output_paths(out, names).values()), root)
        check_output_paths([*output_paths(out, names).values(), *([args.depth] if args.depth else [])])
        if "color" in names:
            check_output(out, "output image", root=root)  # an image format of its extension
    options = dict(shading=args.shading, illumination=args.illumination, wireframe=args.wireframe, edges=args.edges,
                   normal_lines=args.normal_lines, post=post, shadows=args.shadows)
    result = None
    with located(scene, "size", applies=not args.size):  # a size the GL or the budget refuses, at its line
        r = OffscreenRenderer(width, height, samples=args.samples, backend=args.backend, srgb=args.srgb,
                              budgets=budgets, shadow_resolution=args.shadow_resolution)
    with r:
        if stereo:
            from ..render.stereo import render_stereo

            image = render_stereo(r, scene, mode=stereo, interocular=args.interocular, convergence=args.convergence,
                                  shading=args.shading, illumination=args.illumination, method=args.method,
                                  shadows=args.shadows)
        elif names:
            result = r.render(scene, outputs=names, normal_space=args.normal_space, method=args.method,
                              progress=_progress_bar() if args.method == "pathtrace" else None, **path, **options)
            image = result.color
        else:
            image = r.render(scene, method=args.method, progress=_progress_printer(), channels=4 if transparent else 3,
                             **options)
        traced = not stereo and r.last_method == "raytrace"  # the method that drew it (auto decides per frame)
        depth = r.render_depth(scene) if args.depth else None
    # Everything is rendered and converted before anything is written: an error leaves no file.
    depth_png = depth_to_uint16(depth, args.depth_scale) if depth is not None else None
    with terminations_raise():  # temporary files exist from here on: SIGTERM removes them
        if result is not None:
            for name, written in result.save(out, root).items():
                print(f"wrote {written} ({_describe(result, name, args.samples)})")
        colour = None if result is not None else (image if transparent else image[:, :, :3])
        outputs.write({"colour": colour, "depth": depth_png})
    if result is None and stereo:
        print(f"wrote {out} ({image.shape[1]}x{image.shape[0]}, {stereo} stereo of {width}x{height} eyes, "
              f"samples={args.samples})")
    elif result is None and traced:
        depth_word = DEFAULT_MAXDEPTH if scene.maxdepth is None else scene.maxdepth
        print(f"wrote {out} ({width}x{height}, ray traced, maxdepth {depth_word})")
    elif result is None:
        print(f"wrote {out} ({width}x{height}, samples={args.samples})")
    if depth_png is not None:
        print(f"wrote {args.depth} (16-bit depth, {args.depth_scale:g} per unit)")
    return EXIT_OK


def _progress_bar():
    """A path trace's passes as a tqdm bar on stderr, when it is a terminal."""
    if not sys.stderr.isatty():
        return None
    from tqdm import tqdm

    bar = None

    def show(done: int, total) -> None:
        nonlocal bar
        if bar is None:
            bar = tqdm(total=total, unit="spp", desc="renderer: path tracing", file=sys.stderr, leave=True)
        bar.update(done - bar.n)
        if total is not None and done >= total:
            bar.close()

    return show


def _progress_printer():
    """A ray trace's progress on stderr, when it is a terminal."""
    if not sys.stderr.isatty():
        return None

    def show(done: int, total: int) -> None:
        end = "\n" if done == total else ""
        print(f"\rrenderer: ray tracing {100 * done // total:3d} % ({done}/{total} tiles)", end=end,
              file=sys.stderr, flush=True)

    return show


def cmd_info(args) -> int:
    from ..gl.context import create_context, gl_info

    gl = create_context(args.backend)
    try:
        with gl.ctx:
            info = gl_info(gl.ctx)
    finally:
        gl.release()
    print(f"backend:               {gl.backend}")
    print(f"GL vendor:             {info['vendor']}")
    print(f"GL renderer:           {info['renderer']}")
    print(f"GL version:            {info['version']}")
    print(f"max texture size:      {info['max_texture_size']}")
    print(f"max samples:           {info['max_samples']}")
    print(f"max renderbuffer size: {info['max_renderbuffer_size']}")
    print(f"max viewport:          {info['max_viewport_dims'][0]}x{info['max_viewport_dims'][1]}")
    return EXIT_OK


def cmd_view(args) -> int:
    import os

    from ..gl.window import NO_DISPLAY

    # Before reading the scene: without a window system nothing here can work.
    if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        raise GLUnavailableError(NO_DISPLAY)
    from ..loaders.scene_file import load_scene
    from ..viewer.viewer import Viewer

    scene = load_scene(args.scene, lenient=args.lenient)
    width, height = args.size or scene.size or DEFAULT_SIZE
    viewer = Viewer(scene, width, height, controls=args.controls, samples=args.samples, stereo=args.stereo,
                    interocular=args.interocular, convergence=args.convergence, quad_buffer=args.quad_buffer,
                    srgb=args.srgb, name=Path(args.scene).name, shadow_resolution=args.shadow_resolution)
    try:
        print("renderer view: press h for the keys, Escape or q to quit")
        viewer.run()
    finally:
        viewer.close()
    return EXIT_OK


def _run(args) -> int:
    with guarded(getattr(args, "timeout", None)):
        if args.command in many_commands():
            return many_commands()[args.command](args)
        if args.command == "render":
            return cmd_render(args)
        if args.command == "view":
            return cmd_view(args)
        if args.command == "replay":
            return cmd_replay(args)
        if args.command == "serve":
            return cmd_serve(args)
        return cmd_info(args)


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return _run(args)
    except (RenderTimeout, Expired) as exc:
        print(f"renderer: error: {exc}", file=sys.stderr)
        return EXIT_TIMEOUT
    except Terminated as exc:
        print(f"renderer: terminated ({exc})", file=sys.stderr)
        return 128 + exc.signum
    except SceneError as exc:
        print(f"renderer: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except (GLUnavailableError, MissingExtraError) as exc:
        print(f"renderer: error: {exc}", file=sys.stderr)
        return EXIT_FAILURE
    except RendererError as exc:
        print(f"renderer: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("renderer: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())

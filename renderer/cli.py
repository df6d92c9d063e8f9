"""The command line: ``renderer render``, ``renderer info`` (also ``python -m renderer``)."""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

from .errors import GLUnavailableError, RendererError, SceneError
from .material import ILLUMINATIONS, SHADINGS

DEFAULT_SIZE = (640, 480)
EXIT_OK, EXIT_FAILURE, EXIT_BAD_INPUT = 0, 1, 2


def _size(text: str) -> tuple[int, int]:
    m = re.fullmatch(r"\s*(\d+)\s*[xX]\s*(\d+)\s*", text)
    if not m:
        raise argparse.ArgumentTypeError(f"size must be WIDTHxHEIGHT, e.g. 640x480, got {text!r}")
    w, h = int(m.group(1)), int(m.group(2))
    if w <= 0 or h <= 0:
        raise argparse.ArgumentTypeError(f"size must be positive, got {text!r}")
    return w, h


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {v}")
    return v


def _positive_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (v > 0.0 and v != float("inf")):
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text!r}")
    return v


def _add_stereo_arguments(p: argparse.ArgumentParser, what: str) -> None:
    p.add_argument("--stereo", choices=("side-by-side", "anaglyph"),
                   help=f"{what} the left and right eyes (off-axis frusta) side by side (each eye at the "
                        "full size, so twice as wide) or as a red-cyan anaglyph")
    p.add_argument("--interocular", type=_positive_float, metavar="D",
                   help="distance between the eyes, in scene units (default: convergence / 30)")
    p.add_argument("--convergence", type=_positive_float, metavar="Z",
                   help="depth of zero parallax, in scene units (default: the depth of the scene's centre)")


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
                        help="output image (default: the scene's `output` line, else SCENE's name with .png)")
    render.add_argument("--size", type=_size, metavar="WxH", help="image size (default: the scene's `size`, else 640x480)")
    render.add_argument("--samples", type=_positive_int, default=4, metavar="N",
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
    render.add_argument("--backend", choices=("egl", "osmesa"), help="OpenGL backend (default: RENDERER_GL, else egl then osmesa)")
    _add_stereo_arguments(render, "write")

    from .replay import add_replay_parser  # here: replay imports helpers from this module

    add_replay_parser(sub)

    info = sub.add_parser("info", help="print the OpenGL backend, implementation and limits")
    info.add_argument("--backend", choices=("egl", "osmesa"), help="OpenGL backend to query")

    from .viewer import keys_help

    view = sub.add_parser("view", help="show a scene in a window (orbit, pan, zoom; needs a display)",
                          description="Show a scene file in an interactive window (GLFW, OpenGL 3.3). "
                                      "The window is drawn by the same code as `renderer render`.",
                          epilog="keys:\n" + keys_help(), formatter_class=argparse.RawDescriptionHelpFormatter)
    view.add_argument("scene", metavar="SCENE", help="scene file")
    view.add_argument("--size", type=_size, metavar="WxH",
                      help="image size (default: the scene's `size`, else 640x480); the window's, in screen units")
    view.add_argument("--samples", type=_positive_int, default=1, metavar="N",
                      help="multisample count of the window (default 1, exactly as `render --samples 1`)")
    view.add_argument("--controls", choices=("orbit", "course"), default="orbit",
                      help="orbit: mouse trackball, pan and zoom (default); course: the HW2 viewer's keys")
    _add_stereo_arguments(view, "show")
    view.add_argument("--no-quad-buffer", dest="quad_buffer", action="store_false",
                      help="with --stereo, do not ask for a quad-buffered stereo window")
    view.add_argument("--srgb", action="store_true", help="encode colours with the sRGB transfer function")
    view.add_argument("--lenient", action="store_true",
                      help="warn about and skip unknown commands instead of failing, as the course's parser did")
    return parser


def _output_path(args, scene) -> Path:
    if args.output:
        return Path(args.output)
    if getattr(scene, "output", None):
        return Path(scene.output)
    return Path(Path(args.scene).stem + ".png")


def cmd_render(args) -> int:
    from .image_io import depth_to_uint16, save_png, save_uint16_png
    from .offscreen import OffscreenRenderer
    from .scene_file import load_scene

    scene = load_scene(args.scene, lenient=args.lenient)
    width, height = args.size or scene.size or DEFAULT_SIZE
    out = _output_path(args, scene)
    stereo = getattr(args, "stereo", None)
    if stereo and args.depth:
        raise RendererError("--depth cannot be combined with --stereo (which eye's depth?); render the depth without --stereo")
    with OffscreenRenderer(width, height, samples=args.samples, backend=args.backend, srgb=args.srgb) as r:
        if stereo:
            from .stereo import render_stereo

            image = render_stereo(r, scene, mode=stereo, interocular=args.interocular, convergence=args.convergence,
                                  shading=args.shading, illumination=args.illumination)
        else:
            image = r.render(scene, shading=args.shading, illumination=args.illumination)
        depth = r.render_depth(scene) if args.depth else None
    # Everything is rendered and converted before anything is written: an error leaves no file.
    depth_png = depth_to_uint16(depth, args.depth_scale) if depth is not None else None
    save_png(out, image[:, :, :3])
    if stereo:
        print(f"wrote {out} ({image.shape[1]}x{image.shape[0]}, {stereo} stereo of {width}x{height} eyes, "
              f"samples={args.samples})")
    else:
        print(f"wrote {out} ({width}x{height}, samples={args.samples})")
    if depth_png is not None:
        save_uint16_png(args.depth, depth_png)
        print(f"wrote {args.depth} (16-bit depth, {args.depth_scale:g} per unit)")
    return EXIT_OK


def cmd_info(args) -> int:
    from .gl.context import create_context, gl_info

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

    from .gl.window import NO_DISPLAY

    # Before reading the scene: without a window system nothing here can work.
    if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        raise GLUnavailableError(NO_DISPLAY)
    from .scene_file import load_scene
    from .viewer import Viewer

    scene = load_scene(args.scene, lenient=args.lenient)
    width, height = args.size or scene.size or DEFAULT_SIZE
    viewer = Viewer(scene, width, height, controls=args.controls, samples=args.samples, stereo=args.stereo,
                    interocular=args.interocular, convergence=args.convergence, quad_buffer=args.quad_buffer,
                    srgb=args.srgb, name=Path(args.scene).name)
    try:
        print("renderer view: press h for the keys, Escape or q to quit")
        viewer.run()
    finally:
        viewer.close()
    return EXIT_OK


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        if args.command == "render":
            return cmd_render(args)
        if args.command == "view":
            return cmd_view(args)
        if args.command == "replay":
            from .replay import cmd_replay

            return cmd_replay(args)
        return cmd_info(args)
    except SceneError as exc:
        print(f"renderer: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except GLUnavailableError as exc:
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

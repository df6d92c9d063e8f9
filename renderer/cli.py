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

    info = sub.add_parser("info", help="print the OpenGL backend, implementation and limits")
    info.add_argument("--backend", choices=("egl", "osmesa"), help="OpenGL backend to query")
    return parser


def _output_path(args, scene) -> Path:
    if args.output:
        return Path(args.output)
    if getattr(scene, "output", None):
        return Path(scene.output)
    return Path(Path(args.scene).stem + ".png")


def cmd_render(args) -> int:
    from .image_io import save_depth_png, save_png
    from .offscreen import OffscreenRenderer
    from .scene_file import load_scene

    scene = load_scene(args.scene, lenient=args.lenient)
    width, height = args.size or scene.size or DEFAULT_SIZE
    out = _output_path(args, scene)
    with OffscreenRenderer(width, height, samples=args.samples, backend=args.backend, srgb=args.srgb) as r:
        image = r.render(scene, shading=args.shading, illumination=args.illumination)
        depth = r.render_depth(scene) if args.depth else None
    # Everything is rendered before anything is written: an error leaves no file.
    if depth is not None:
        from .image_io import depth_to_uint16

        depth_to_uint16(depth, args.depth_scale)  # fail before writing either file
    save_png(out, image[:, :, :3])
    print(f"wrote {out} ({width}x{height}, samples={args.samples})")
    if depth is not None:
        save_depth_png(args.depth, depth, args.depth_scale)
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


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        if args.command == "render":
            return cmd_render(args)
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

"""A turntable as a GIF: ``renderer.Orbit`` cameras about the scene's up axis
through the centre of its bounds (the bounding sphere filling the view), each
frame rendered and streamed into ``renderer.VideoWriter`` (``.gif``: Pillow only;
``.mp4``: imageio-ffmpeg). ``renderer turntable SCENE --frames N --video out.gif``
does the same for a scene file.

    python examples/turntable.py --out docs/images/examples --size 200x150
"""

from __future__ import annotations

import argparse
from pathlib import Path

import renderer
from renderer import DirectionalLight, Material, OffscreenRenderer, Orbit, Scene, VideoWriter, shapes, transforms


def main(out=".", size=(320, 240), frames=24):
    scene = Scene(background=(0.12, 0.12, 0.16))
    scene.add(shapes.teapot(0.8), material=Material(diffuse=(0.8, 0.35, 0.15), specular=(1, 1, 1), shininess=60))
    scene.add(shapes.plane(3, 3), matrix=transforms.translate(0, -0.6, 0) @ transforms.rotate((1, 0, 0), -90),
              material=Material(diffuse=(0.5, 0.5, 0.55)))
    scene.add(DirectionalLight((0.4, 1.0, 0.6), (0.9, 0.9, 0.9)))
    cameras = Orbit(frames, elevation=25).cameras(scene, size[0] / size[1])
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    images = []
    with OffscreenRenderer(*size) as r, VideoWriter(out / "turntable.gif", fps=12) as video:
        for camera in cameras:
            image = r.render(scene, camera, channels=3)
            video.write(image)
            images.append(image)
    return {"scene": scene, "cameras": cameras, "images": images, "path": out / "turntable.gif"}


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=".", help="folder for the GIF")
    parser.add_argument("--size", default="320x240", help="WxH")
    parser.add_argument("--frames", type=int, default=24)
    args = parser.parse_args()
    main(args.out, tuple(int(v) for v in args.size.split("x")), args.frames)

"""Make the README's gallery: run every example at the size the README shows it
and copy its picture to docs/images/examples/ (the data files the examples also
write, depth and ids, stay in a temporary folder).

    python examples/make_gallery.py
"""

from __future__ import annotations

import importlib.util
import shutil
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
TARGET = HERE.parent / "docs" / "images" / "examples"

# script -> (size, the pictures it makes)
GALLERY = {
    "pyrender_quickstart": ((240, 240), ["pyrender_quickstart.png"]),
    "pyrender_example": ((400, 300), ["pyrender_example.png"]),
    "pyvista_sphere": ((240, 180), ["sphere.png"]),
    "open3d_render_to_image": ((320, 240), ["open3d_test.png", "open3d_test2.png"]),
    "opencv_camera": ((200, 150), ["opencv_camera.png"]),
    "gltf_asset": ((320, 180), ["gltf_asset.png"]),
    "point_cloud": ((320, 240), ["point_cloud.png"]),
    "turntable": ((200, 150), ["turntable.gif"]),
    "dataset": ((160, 120), ["dataset.png"]),
    "custom_shader": ((200, 150), ["custom_shader.png"]),
    "shadows": ((240, 180), ["shadows.png"]),
    "notebook": ((160, 120), ["notebook.png"]),
}


def main() -> None:
    TARGET.mkdir(parents=True, exist_ok=True)
    for name, (size, pictures) in GALLERY.items():
        spec = importlib.util.spec_from_file_location(name, HERE / f"{name}.py")
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        with tempfile.TemporaryDirectory() as tmp:
            module.main(tmp, size)
            for picture in pictures:
                shutil.copyfile(Path(tmp) / picture, TARGET / picture)
                print(f"{name}: docs/images/examples/{picture} ({(TARGET / picture).stat().st_size // 1024} KB)")


if __name__ == "__main__":
    main()

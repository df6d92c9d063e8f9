"""Image files: decoding them into arrays (bounded: regular files only, of bounded
size, and the decoded size known from the header before anything is decoded), and
writing them atomically (:mod:`renderer.io.files`), so an error or an interrupt never
leaves a truncated file."""

from __future__ import annotations

import io
import warnings
from pathlib import Path

import numpy as np
from PIL import Image

from ..errors import FileAccessError, OutputError, RendererError, TextureError
from .files import (OutputTarget, atomic_write, check_distinct, check_output, check_target, image_format,
                    read_bytes, write_outputs)


def _atomic_write(path, write) -> Path:
    """Write one file with ``write(file)`` atomically (see :mod:`renderer.io.files`)."""
    return atomic_write(path, write)


def check_output_paths(paths, root=None) -> None:
    """Refuse, before anything is rendered, output paths that cannot be written (see
    :func:`renderer.io.files.check_target`: a missing or read-only folder, a folder,
    FIFO or device where the file should be, a name too long, a folder outside
    ``root``) and two outputs on one path."""
    targets = [OutputTarget(check_target(p, root=root), "", f"output {Path(p).name}") for p in paths]
    check_distinct(targets)


def to_uint8(image) -> np.ndarray:
    """(H, W), (H, W, 1|3|4) uint8, or float in [0, 1] (clamped and rounded)."""
    a = np.asarray(image)
    if a.ndim == 3 and a.shape[2] == 1:
        a = a[:, :, 0]
    if a.ndim not in (2, 3) or (a.ndim == 3 and a.shape[2] not in (3, 4)):
        raise RendererError(f"an image must be (H, W), (H, W, 3) or (H, W, 4), got shape {a.shape}")
    if a.shape[0] == 0 or a.shape[1] == 0:
        raise RendererError(f"an image must not be empty, got shape {a.shape}")
    if a.dtype == np.uint8:
        return a
    if np.issubdtype(a.dtype, np.floating):
        return np.round(np.clip(np.nan_to_num(a, nan=0.0), 0.0, 1.0) * 255.0).astype(np.uint8)
    raise RendererError(f"image data must be uint8 or float, got {a.dtype}")


def straight_alpha(premultiplied: np.ndarray, background=(0.0, 0.0, 0.0)) -> np.ndarray:
    """An (H, W, 4) uint8 image with premultiplied colours as straight alpha:
    colour divided by alpha (rounded); fully transparent pixels take the
    ``background`` colour (so viewers that ignore alpha show it)."""
    a = premultiplied[:, :, 3:4].astype(np.float64)
    rgb = premultiplied[:, :, :3].astype(np.float64)
    out = np.empty_like(premultiplied)
    with np.errstate(divide="ignore", invalid="ignore"):
        straight = np.where(a > 0, np.round(np.minimum(rgb * 255.0 / a, 255.0)), 0.0)
    bg = np.round(np.clip(np.asarray(background, np.float64), 0.0, 1.0) * 255.0)
    out[:, :, :3] = np.where(a > 0, straight, bg).astype(np.uint8)
    out[:, :, 3] = premultiplied[:, :, 3]
    return out


def save_png(path, image, compress_level: int = 6) -> Path:
    """Write an (H, W[, C]) image, top row first, atomically, in the format its
    name's extension says: ``.png`` (the usual), ``.jpg``/``.jpeg``, ``.tif``,
    ``.bmp``, ``.webp`` or any other format Pillow writes; an extension that names
    none (``.exr`` included: float data goes to ``.npy``) is refused with an
    :class:`~renderer.errors.OutputError`, never written as PNG bytes under
    another name. An RGBA image goes to a format without alpha (JPEG, BMP) only
    when it is opaque (its alpha is dropped); a transparent one is refused."""
    fmt = image_format(path, "image")
    a = to_uint8(image)
    if a.ndim == 3 and a.shape[2] == 4 and not _stores_alpha(fmt):
        if not np.all(a[:, :, 3] == 255):
            raise OutputError(f"cannot write image {path}: the {fmt} format has no alpha channel and this image is "
                              f"transparent; save it as .png (or .tif, .webp), or pass image[..., :3]")
        a = a[:, :, :3]
    img = Image.fromarray(np.ascontiguousarray(a))
    options = {"compress_level": compress_level} if fmt == "PNG" else {"quality": 95} if fmt == "JPEG" else {}
    return _atomic_write(path, lambda f: img.save(f, format=fmt, **options))


def _stores_alpha(fmt: str) -> bool:
    try:
        Image.new("RGBA", (1, 1)).save(io.BytesIO(), format=fmt)
    except (OSError, ValueError, KeyError):
        return False
    return True


def image_encoder(target: OutputTarget, image, compress_level: int = 6):
    """``encode(file)`` that writes ``image`` (as :func:`to_uint8` takes it, or an
    (H, W) uint16 array) in ``target``'s format (PNG, JPEG, TIFF ...)."""
    a = np.asarray(image)
    img = Image.fromarray(a if a.dtype == np.uint16 else np.ascontiguousarray(to_uint8(a)))
    options = {"compress_level": compress_level} if target.format == "PNG" else {}
    if target.format == "JPEG":
        options = {"quality": 95}
    return lambda f: img.save(f, format=target.format, **options)


def save_images(items) -> list[Path]:
    """Write ``(target, image)`` pairs (targets from
    :func:`renderer.io.files.check_output`), each in its target's format: all of them,
    or none."""
    return write_outputs([(target, image_encoder(target, image)) for target, image in items])


class OutputSet:
    """The image files one run writes: each checked when it is added (before
    anything is rendered; see :func:`renderer.io.files.check_output`), none the same
    file as another, and all written together by :meth:`write`, or none."""

    def __init__(self):
        self.targets: dict[str, OutputTarget] = {}

    def add(self, key: str, path, what: str | None = None, mode: str = "RGB",
            formats: tuple[str, ...] | None = None, root=None) -> OutputTarget:
        """Check ``path`` for an image of Pillow ``mode`` (``"RGB"``, ``"I;16"`` for
        16-bit greyscale), inside the folder ``root`` where given, and keep it under ``key``."""
        target = check_output(path, what or key, mode, formats, root)
        check_distinct([*self.targets.values(), target])
        self.targets[key] = target
        return target

    def write(self, images: dict) -> list[Path]:
        """Write ``images[key]`` to each target (every key must be there)."""
        return save_images([(target, images[key]) for key, target in self.targets.items()])


def depth_to_uint16(depth, scale: float = 1000.0) -> np.ndarray:
    """Eye-space depth as 16-bit integers: ``round(depth * scale)`` (millimetres for
    depth in metres at the default scale, the convention of depth cameras), 0 where
    nothing was drawn (``inf``). Depths beyond 65535 / scale are an error."""
    d = np.asarray(depth, dtype=np.float64)
    if d.ndim != 2:
        raise RendererError(f"a depth image must be (H, W), got shape {d.shape}")
    if not (np.isfinite(scale) and scale > 0):
        raise RendererError(f"depth scale must be positive, got {scale}")
    finite = np.isfinite(d)
    q = np.zeros(d.shape, dtype=np.float64)
    q[finite] = np.round(d[finite] * scale)
    if finite.any() and q[finite].max() > 65535:
        raise RendererError(
            f"depth up to {d[finite].max():.6g} does not fit 16 bits at scale {scale:g} "
            f"(at most {65535 / scale:.6g}); use a smaller depth scale"
        )
    q[finite] = np.maximum(q[finite], 1)  # keep 0 for "no data"
    return q.astype(np.uint16)


def save_depth_png(path, depth, scale: float = 1000.0) -> Path:
    """Write eye-space depth as a 16-bit greyscale PNG (see :func:`depth_to_uint16`)."""
    return save_uint16_png(path, depth_to_uint16(depth, scale))


def save_uint16_png(path, values: np.ndarray) -> Path:
    """Write an (H, W) uint16 array as a 16-bit greyscale PNG, atomically."""
    if values.dtype != np.uint16 or values.ndim != 2:
        raise RendererError(f"expected an (H, W) uint16 array, got {values.dtype} {values.shape}")
    image_format(path, "16-bit image", ("PNG",))
    img = Image.fromarray(values)
    return _atomic_write(path, lambda f: img.save(f, format="PNG"))


def decoded_bytes(width: int, height: int, mode: str, info: dict) -> int:
    """How many bytes :func:`read_image` returns for an image of this size and
    Pillow mode (known from the header, before decoding)."""
    if mode in _INTEGER_GREY or mode == "F":
        return width * height * 4
    channels = 4 if ("A" in mode or "transparency" in info) else 3
    return width * height * channels


_INTEGER_GREY = ("I;16", "I;16B", "I;16L", "I")


class _no_bomb_warning:
    """Inside ``warnings.catch_warnings()``: no DecompressionBombWarning (the
    texture budget decides, from the header, what is too large to decode)."""

    def __enter__(self):
        warnings.simplefilter("ignore", Image.DecompressionBombWarning)

    def __exit__(self, *exc):
        return False


def image_header_bytes(data: bytes, what: str = "image") -> int:
    """The bytes :func:`read_image` would decode ``data`` (an image file's content)
    to, from its header alone; :class:`TextureError` if it is not an image."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            with Image.open(io.BytesIO(data)) as img:
                return decoded_bytes(img.width, img.height, img.mode, dict(img.info))
    except Image.DecompressionBombError as exc:
        raise TextureError(f"{what} is too large to decode safely ({exc})") from None
    except (OSError, ValueError, SyntaxError) as exc:
        raise TextureError(f"cannot read {what}: {exc}") from None


def read_image(path: Path, what: str = "image", data: bytes | None = None, max_file_bytes: int | None = None,
               policy=None, reserve=None, hint: str = ""):
    """Decode an image file into an array, top row first: 8-bit images as uint8
    RGB or RGBA, 16-bit greyscale divided by 65535 and 32-bit integer greyscale by
    2^31 - 1 into float32, float greyscale as float32. Returns ``(array, srgb)``,
    ``srgb`` saying whether the file declares sRGB colours (sRGB or gAMA chunk, sRGB
    ICC profile). Raises :class:`TextureError` (``what`` names the image). With
    ``data`` (the file's bytes, e.g. an image embedded in a glTF file) ``path`` only
    names it.

    Otherwise the file must be a regular file of at most ``max_file_bytes`` (and
    inside ``policy``'s folders, see :func:`renderer.io.files.read_bytes`).
    ``reserve(nbytes)``, if given, is called with the decoded size once the header is
    read and before decoding, and may raise to refuse the image."""
    if data is None:
        try:
            data = read_bytes(path, what, max_file_bytes, policy, hint)
        except FileAccessError as exc:
            raise TextureError(str(exc)) from None
    try:
        with warnings.catch_warnings(), _no_bomb_warning(), Image.open(io.BytesIO(data)) as img:
            info = dict(img.info)
            mode = img.mode
            if reserve is not None:
                reserve(decoded_bytes(img.width, img.height, mode, info))
            img.load()
            if mode in _INTEGER_GREY:
                scale = 65535.0 if (mode != "I" or img.format == "PNG") else 2147483647.0
                data = np.clip(np.asarray(img, dtype=np.float64) / scale, 0.0, 1.0).astype(np.float32)
            elif mode == "F":
                data = np.asarray(img, dtype=np.float32)
            else:
                img = img.convert("RGBA" if ("A" in mode or "transparency" in info) else "RGB")
                data = np.asarray(img)
    except RendererError:  # a refusal of reserve()
        raise
    except Image.DecompressionBombError as exc:
        raise TextureError(f"{what} {path} is too large to decode safely ({exc})") from None
    except (OSError, ValueError, SyntaxError) as exc:
        raise TextureError(f"cannot read {what} {path}: {exc}") from None
    srgb = "srgb" in info or _gamma_is_srgb(info.get("gamma")) or _icc_is_srgb(info.get("icc_profile"))
    return data, srgb and data.dtype == np.uint8


def _icc_is_srgb(profile: bytes | None) -> bool:
    if not profile:
        return False
    try:
        import io

        from PIL import ImageCms

        description = ImageCms.getProfileDescription(ImageCms.ImageCmsProfile(io.BytesIO(profile)))
    except Exception:  # no littlecms, or a broken profile: judge by the raw bytes
        return b"sRGB" in profile
    return "srgb" in description.lower()


def _gamma_is_srgb(gamma) -> bool:
    return gamma is not None and abs(float(gamma) - 1 / 2.2) < 0.01

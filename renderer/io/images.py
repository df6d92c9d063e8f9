"""Image files: decoding them into arrays, and writing PNG files atomically (a
temporary file beside the target, then a rename), so an error or an interrupt never
leaves a truncated file."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np
from PIL import Image

from ..errors import RendererError, TextureError


def _atomic_write(path, write) -> Path:
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise RendererError(f"cannot write {path}: folder {folder} does not exist")
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=folder)
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the usual mode
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return path


def check_output_paths(paths) -> None:
    """Refuse, before anything is rendered, output paths that cannot be written: a
    folder that does not exist, a path that is a folder, two outputs on one path."""
    seen = set()
    for path in map(Path, paths):
        folder = path.parent if str(path.parent) else Path(".")
        if not folder.is_dir():
            raise RendererError(f"cannot write {path}: folder {folder} does not exist")
        if path.is_dir():
            raise RendererError(f"cannot write {path}: it is a folder")
        key = os.path.abspath(path)
        if key in seen:
            raise RendererError(f"two outputs would be written to {path}")
        seen.add(key)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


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
    """Write an (H, W[, C]) image, top row first, as PNG, atomically."""
    img = Image.fromarray(np.ascontiguousarray(to_uint8(image)))
    return _atomic_write(path, lambda f: img.save(f, format="PNG", compress_level=compress_level))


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
    img = Image.fromarray(values)
    return _atomic_write(path, lambda f: img.save(f, format="PNG"))


def read_image(path: Path, what: str = "image", data: bytes | None = None):
    """Decode an image file into an array, top row first: 8-bit images as uint8
    RGB or RGBA, integer greyscale (Pillow modes I;16 and I) divided by 65535 into
    float32, float greyscale as float32. Returns ``(array, srgb)``, ``srgb`` saying whether the
    file declares sRGB colours (sRGB or gAMA chunk, sRGB ICC profile). Raises
    :class:`TextureError` (``what`` names the image in the message). With ``data``
    (the file's bytes, e.g. an image embedded in a glTF file) ``path`` only names it."""
    import io

    from PIL import Image

    if data is None and not path.is_file():
        problem = "is a directory, not an image" if path.is_dir() else "not found"
        raise TextureError(f"{what} {problem}: {path}")
    try:
        with Image.open(path if data is None else io.BytesIO(data)) as img:
            img.load()
            info = dict(img.info)
            mode = img.mode
            if mode in ("I;16", "I;16B", "I;16L", "I"):
                data = np.asarray(img, dtype=np.float32) / 65535.0
            elif mode == "F":
                data = np.asarray(img, dtype=np.float32)
            else:
                img = img.convert("RGBA" if ("A" in mode or "transparency" in info) else "RGB")
                data = np.asarray(img)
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

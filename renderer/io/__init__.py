"""Pixels and files: decoding images, writing PNGs atomically, the background
:class:`~renderer.io.png_writer.PngWriter`. Knows nothing of scenes or OpenGL."""

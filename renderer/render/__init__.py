"""Rendering, backend-neutral: render options, the passes a frame is drawn in,
shader variant keys, the offscreen renderer, stereo and key-script replay. Drives
the GL layer (``renderer.gl``) and never calls OpenGL itself."""

"""Camera controls as pure numpy: the course's HW2 keyboard controls and the
viewer's orbit camera (trackball, pan, zoom). Shared by the viewer and ``renderer
replay``; no window and no OpenGL."""

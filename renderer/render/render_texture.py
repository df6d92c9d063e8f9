"""Drawing render textures (:class:`~renderer.scene.render_texture.RenderTexture`):
before a frame, the image of each one its materials use is drawn from its own
camera into its texture."""

from __future__ import annotations

from dataclasses import replace

from ..scene.render_texture import RenderTexture
from .frame import Frame
from .material_kinds import kind_of
from .passes import ColorPass


def render_textures_of(frame: Frame) -> list[RenderTexture]:
    """The render textures the frame's materials use (as their texture or as a
    texture uniform of their program), each once, in the order met."""
    found: list[RenderTexture] = []
    if not RenderTexture.live:  # none exists: no material of the frame can have one
        return found
    for d in frame.drawables:
        for t in kind_of(d.material).textures(d.material):
            if isinstance(t, RenderTexture) and not any(t is f for f in found):
                found.append(t)
    return found


def update_render_textures(frames, scene, frame: Frame, options) -> None:
    """Draw every render texture of ``frame`` (see :func:`render_textures_of`); the
    caller binds its own target again afterwards."""
    textures = render_textures_of(frame)
    if not textures:
        return
    sub_options = replace(options, edges=False, hdr=False, wireframe=False)
    for texture in textures:
        source = texture.scene if texture.scene is not None else scene
        sub = frames.frame(source, texture.camera, texture.width / texture.height)
        sub = _without(sub, texture)
        gpu = frames.drawer.textures.get(texture)
        gpu.use_target(sub.background)
        frames.draw(sub, ColorPass(sub_options))
        gpu.finish()


def _without(frame: Frame, texture: RenderTexture) -> Frame:
    """The frame less the objects that show ``texture`` (they would sample the image
    being drawn)."""
    keep = [i for i, d in enumerate(frame.drawables) if not _shows(d.material, texture)]
    if len(keep) == len(frame.drawables):
        return frame
    return replace(frame, drawables=[frame.drawables[i] for i in keep], model_views=frame.model_views[keep],
                   cull_back=frame.cull_back[keep], mirrored=frame.mirrored[keep])


def _shows(material, texture: RenderTexture) -> bool:
    return any(t is texture for t in kind_of(material).textures(material))

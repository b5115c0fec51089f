"""The G-buffer of paper section 4: stippled colour, camera-space normal and depth of one view,
in one framebuffer with several targets, written by one draw."""

from __future__ import annotations

import moderngl


class GBuffer:
    """Colour (RGBA8: paper brightness and coverage), normal (RGBA16F: camera-space normal, and
    in alpha 0 on paper, elsewhere the view depth -z_camera where the scene pass has
    ``writes_view_depth`` set, else any positive value; negated where no outline may start),
    depth (the depth buffer)."""

    def __init__(self, ctx, size: tuple[int, int], *, normals: bool = True, samples: int = 0,
                 precise_depth: bool = False):
        """``samples`` > 0 makes multisample targets (``--aa msaa:K``), read with texelFetch
        of a sampler2DMS; ``resolve_pass.MultisampleResolve`` turns them into a plain G-buffer.
        ``precise_depth``: the normal target in 32-bit floats, for the round-dot search, which
        places each pixel's surface point from the view depth (half floats step by 1/2048 of
        it: at the default framing about a third of the thin slab the dots are taken from)."""
        self.ctx = ctx
        self.size = size
        self.samples = samples
        self.colour = ctx.texture(size, 4, dtype="f1", samples=samples)
        self.normal = None
        if normals:
            self.normal = ctx.texture(size, 4, dtype="f4" if precise_depth else "f2",
                                      samples=samples)
        self.depth = ctx.depth_texture(size, samples=samples)
        if not samples:  # multisample textures have no sampler state
            self.colour.filter = (moderngl.NEAREST, moderngl.NEAREST)
            if self.normal is not None:
                self.normal.filter = (moderngl.NEAREST, moderngl.NEAREST)
            # texelFetch of a depth texture needs comparison off
            self.depth.compare_func = ""
            self.depth.filter = (moderngl.NEAREST, moderngl.NEAREST)
        attachments = [self.colour] + ([self.normal] if self.normal is not None else [])
        self.framebuffer = ctx.framebuffer(color_attachments=attachments,
                                           depth_attachment=self.depth)

    def clear(self) -> None:
        self.framebuffer.use()
        # Background: white paper with zero coverage.
        # (moderngl clears every colour target with the same value; a normal's alpha of 0
        # marks background for the edge pass.)
        self.framebuffer.clear(1.0, 1.0, 1.0, 0.0, depth=1.0)

    def release(self) -> None:
        for obj in (self.framebuffer, self.colour, self.normal, self.depth):
            if obj is not None:
                obj.release()

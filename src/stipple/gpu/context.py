"""The one headless OpenGL context every pass renders with.

stipple never opens a window: it asks EGL for a standalone context, which is Mesa's llvmpipe on a
machine without a GPU and the vendor driver where there is one. The context is made once per
process and shared, because creating one costs tens of milliseconds and every GPU object
(programs, noise textures) is cached against it. Caches of GPU objects live in
``context_cache(ctx, name)``, so ``release_context`` can release them with the context: a
process that renders in parts (a worker between animations, a test) gets its memory back.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

from ..errors import GPUError

_context = None
_caps = None
_caches: dict[int, dict[str, dict]] = {}  # id(context) -> cache name -> key -> GPU object

REQUIRED_GL = 330


@dataclass(frozen=True)
class Capabilities:
    renderer: str
    version: str
    version_code: int
    max_texture_size: int
    max_3d_texture_size: int
    max_samples: int
    max_renderbuffer_size: int
    sample_shading: bool


def get_context():
    """Return the shared moderngl context, creating it on first use.

    Raises GPUError with a message that says what to install when EGL or OpenGL 3.3 is missing.
    """
    global _context
    if _context is not None:
        return _context
    try:
        import moderngl
    except ImportError as exc:  # pragma: no cover - the package depends on moderngl
        raise GPUError(f"moderngl is not installed ({exc})") from None
    backend = os.environ.get("STIPPLE_GL_BACKEND", "egl")
    try:
        ctx = moderngl.create_standalone_context(backend=backend, require=REQUIRED_GL)
    except Exception as exc:  # moderngl raises bare Exceptions from glcontext
        detail = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise GPUError(
            f"no OpenGL {REQUIRED_GL // 100}.{REQUIRED_GL // 10 % 10} driver through {backend.upper()} "
            f"({detail}); on Debian/Ubuntu install libegl1 libgl1 libegl-mesa0 libgl1-mesa-dri"
        ) from None
    _context = ctx
    return ctx


def context_cache(ctx, name: str) -> dict:
    """A dict for GPU objects made with ``ctx`` (programs, textures), released with it."""
    return _caches.setdefault(id(ctx), {}).setdefault(name, {})


def release_context() -> None:
    """Release the shared context and every GPU object cached against it; the next
    ``get_context`` makes a new one. Renderers made with it must not be used afterwards."""
    global _context, _caps
    if _context is None:
        return
    ctx, key = _context, id(_context)
    for cache in _caches.pop(key, {}).values():
        for obj in cache.values():
            obj.release()
    _context, _caps = None, None
    ctx.release()


def capabilities() -> Capabilities:
    """What the driver can do, read once."""
    global _caps
    if _caps is not None:
        return _caps
    ctx = get_context()
    info = ctx.info
    exts = ctx.extensions
    _caps = Capabilities(
        renderer=str(info.get("GL_RENDERER", "unknown")),
        version=str(info.get("GL_VERSION", "unknown")),
        version_code=ctx.version_code,
        max_texture_size=int(info.get("GL_MAX_TEXTURE_SIZE", 4096)),
        max_3d_texture_size=int(info.get("GL_MAX_3D_TEXTURE_SIZE", 256)),
        max_samples=int(info.get("GL_MAX_SAMPLES", 1)),
        max_renderbuffer_size=int(info.get("GL_MAX_RENDERBUFFER_SIZE", 4096)),
        sample_shading=ctx.version_code >= 400 or "GL_ARB_sample_shading" in exts,
    )
    return _caps


GL_SAMPLE_SHADING = 0x8C36
_min_sample_shading = None


def _gl_function(name: str, restype, *argtypes):
    """A GL entry point moderngl does not wrap, through the window system's proc-address lookup
    (EGL or GLX, as the context was made); None where it cannot be found."""
    import ctypes

    backend = os.environ.get("STIPPLE_GL_BACKEND", "egl")
    try:
        if backend == "egl":
            library, getter = ctypes.CDLL("libEGL.so.1"), "eglGetProcAddress"
        else:
            library, getter = ctypes.CDLL("libGL.so.1"), "glXGetProcAddressARB"
        lookup = getattr(library, getter)
    except (OSError, AttributeError):
        return None
    lookup.restype = ctypes.c_void_p
    lookup.argtypes = [ctypes.c_char_p]
    address = lookup(name.encode())
    return ctypes.CFUNCTYPE(restype, *argtypes)(address) if address else None


def per_sample_shading_available() -> bool:
    """Whether fragments can be shaded once per sample (GL 4.0 or ARB_sample_shading, and a
    glMinSampleShading we can reach): what ``--aa msaa:K`` needs to give stipples grey levels."""
    global _min_sample_shading
    if not capabilities().sample_shading:
        return False
    if _min_sample_shading is None:
        import ctypes

        function = _gl_function("glMinSampleShading", None, ctypes.c_float)
        if function is None:
            function = _gl_function("glMinSampleShadingARB", None, ctypes.c_float)
        _min_sample_shading = function or False
    return bool(_min_sample_shading)


class per_sample_shading:
    """``with per_sample_shading(ctx, on):`` draws inside shade every sample of a multisample
    target on its own (GL_SAMPLE_SHADING with a minimum fraction of 1), so the stipple test runs
    at every sample position. moderngl has no call for it; the entry point is looked up once."""

    def __init__(self, ctx, enabled: bool = True):
        self.ctx, self.enabled = ctx, enabled

    def __enter__(self):
        if self.enabled:
            if not per_sample_shading_available():
                raise GPUError("this driver cannot shade per sample (needs OpenGL 4.0 or "
                               "GL_ARB_sample_shading)")
            _min_sample_shading(1.0)
            self.ctx.enable_direct(GL_SAMPLE_SHADING)
        return self

    def __exit__(self, *exc):
        if self.enabled:
            self.ctx.disable_direct(GL_SAMPLE_SHADING)
        return False

"""The interactive viewer: a WebGL2 page (``web/``, built into ``viewer/static``) on the
package's own shaders, and ``stipple view``, which serves it.

Everything the page must agree with Python on is written by Python at build time
(``python -m stipple.viewer.build``): the resolved shader sources (``gpu.programs.emit_all``), a
description of the Style, Camera and VolumeOptions fields with the shader switches each style
selects (``schema``), the noise textures (``noise``), and the built-in bunny in the scene format
that ``stipple view`` also sends (``scene``).
"""

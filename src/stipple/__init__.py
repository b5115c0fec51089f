"""stipple: meshes and volumes drawn as stipple illustrations, after Krüger & Westermann,
"Efficient Stipple Rendering"."""

from importlib.metadata import PackageNotFoundError, version as _version

from .camera import Camera
from .errors import GPUError, InputError, OutputError, StippleError, UsageError
from .image import StippleImage
from .io.mesh import MeshData, load_mesh
from .render import render
from .style import Style, load_style, preset_names

try:
    __version__ = _version("stipple")
except PackageNotFoundError:  # running from a source tree
    __version__ = "0.0.0+source"

__all__ = [
    "Camera", "GPUError", "InputError", "MeshData", "OutputError", "StippleError",
    "StippleImage", "Style", "UsageError", "load_mesh", "load_style", "preset_names", "render",
    "__version__",
]

"""stipple: meshes and volumes drawn as stipple illustrations, after Krüger & Westermann,
"Efficient Stipple Rendering"."""

from importlib.metadata import PackageNotFoundError, version as _version

from .animation import Animation, AnimationOptions, animate
from .camera import Camera
from .errors import GPUError, InputError, OutputError, StippleError, UsageError
from .image import StippleImage
from .io.mesh import MeshData, load_mesh
from .io.volume import Volume, load_volume
from .render import render
from .style import Style, load_style, preset_names
from .vector import VectorDrawing, VectorOptions
from .volume import VolumeOptions, render_volume

try:
    __version__ = _version("stipple")
except PackageNotFoundError:  # running from a source tree
    __version__ = "0.0.0+source"

__all__ = [
    "Animation", "AnimationOptions", "animate", "Camera", "GPUError", "InputError", "MeshData", "OutputError", "StippleError",
    "StippleImage", "Style", "UsageError", "load_mesh", "load_style", "preset_names", "render",
    "render_volume", "VolumeOptions", "load_volume", "Volume", "VectorDrawing", "VectorOptions",
    "__version__",
]

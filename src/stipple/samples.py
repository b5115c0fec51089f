"""The built-in samples (stipple/data, with their notices in NOTICE.md) and the views of them
that read well, for the demo, the benchmark and the docs' figures."""

from __future__ import annotations

from importlib import resources

from .io.mesh import bunny  # noqa: F401  (the built-in bunny, a sample like the others)


def _volume(name: str, source: str):
    from .io.volume import load_volume

    with resources.as_file(resources.files("stipple").joinpath("data", name)) as path:
        volume = load_volume(path)
    volume.source = source
    return volume


def stent_ct():
    """The built-in CT of an abdomen with an aortic stent graft (stipple/data/NOTICE.md)."""
    return _volume("stent.nrrd", "built-in stent CT")


def skull_ct():
    """The built-in CT of a skull (stipple/data/NOTICE.md)."""
    return _volume("skull.nrrd", "built-in skull CT")


# Views of the built-in stent CT that read well (the demo, docs/volumes.md). Values: about 0 fat,
# 125 soft tissue, 250-450 contrast-filled vessels and spongy bone, 600 and up cortical bone,
# calcifications and the stent's wires (see stipple/data/NOTICE.md).
STENT_VIEWS = {
    # the stent graft's wire frame and the calcified plaque beside it, outlined
    "stent-iso": dict(ranges=["600:"], silhouettes=True, zoom=1.3),
    # the contrast-filled aorta as a faint cloud, with the stent and bone opaque inside it
    "stent-dvr": dict(mode="dvr", ranges=["250:600=0.05", "600:=1.0"], zoom=1.3),
}

# The skull CT as an iso surface at the default iso value, outlined, turned a little.
SKULL_VIEW = dict(view=(30, 10), silhouettes=True)

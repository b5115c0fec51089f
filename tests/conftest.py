"""Shared fixtures and picture measurements for the tests.

Renders are small (256² to 640²) and run on whatever EGL driver the machine has: llvmpipe in CI.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

GOLDEN = Path(__file__).parent / "golden"
OUTPUT = Path(__file__).parent / "output"  # git-ignored: pictures of failures to look at
REGENERATE = os.environ.get("STIPPLE_REGENERATE_GOLDEN") == "1"

# The paper's method (section 3.1), which the default drawing no longer is: the stipple test per
# texel of white solid noise, texels scaling with the object, one texel 1.5 px across at the
# default framing (the `paper` preset's fields). Tests of what the paper promises for it (the
# stipple test's tone, its anti-aliasing modes, linear filtering, the tile period, Fig. 6, the
# golden images of texel renders) pin it with these overrides; PAPER_FLAGS are the same on the
# command line.
PAPER = dict(dots="texel", noise="white", dot_scaling="object", dot_size=1.5)
PAPER_FLAGS = [part for name, value in PAPER.items()
               for part in ("--" + name.replace("_", "-"), str(value))]


@pytest.fixture(scope="session")
def gl():
    """The shared GL context; skips nothing: a machine without EGL fails loudly."""
    from stipple.gpu.context import get_context
    return get_context()


def quad_mesh(size: float = 1.0):
    """A unit square in the z = 0 plane facing +z (toward the default camera)."""
    vertices = np.array([[0, 0, 0], [size, 0, 0], [size, size, 0], [0, size, 0]], dtype=float)
    faces = np.array([[0, 1, 2], [0, 2, 3]])
    return vertices, faces


def sphere_mesh(subdivisions: int = 5):
    import trimesh
    sphere = trimesh.creation.icosphere(subdivisions=subdivisions)
    return np.asarray(sphere.vertices), np.asarray(sphere.faces)


def render_rgba(mesh, **overrides):
    """Render with a transparent background: (paper brightness 0..1, coverage mask)."""
    import stipple
    pixels = np.asarray(stipple.render(mesh, transparent=True, **overrides))
    return pixels[..., 0].astype(np.float64) / 255.0, pixels[..., 1] == 255


def interior(mask: np.ndarray, margin: int = 3) -> np.ndarray:
    """The mask shrunk by ``margin`` pixels, to keep edge pixels out of tone measurements."""
    from scipy import ndimage
    return ndimage.binary_erosion(mask, iterations=margin)


def blurred_difference(actual: np.ndarray, expected: np.ndarray, sigma: float = 3.0) -> float:
    """Mean absolute difference (0..1) of the two pictures after a Gaussian blur, over the
    drawing (pixels that are not paper in either, and a small margin): a dot moving by a pixel
    hardly counts (about 0.02), a change of tone or an edge moving does."""
    from scipy import ndimage
    a = np.asarray(actual, dtype=np.float64) / 255.0
    b = np.asarray(expected, dtype=np.float64) / 255.0
    if a.ndim == 3:
        a, b = a[..., 0], b[..., 0]
    drawing = ndimage.binary_dilation((a < 1.0) | (b < 1.0), iterations=3)
    if not drawing.any():
        return 0.0
    difference = np.abs(ndimage.gaussian_filter(a, sigma) - ndimage.gaussian_filter(b, sigma))
    return float(difference[drawing].mean())


def compare_golden(name: str, actual: np.ndarray, tolerance: float) -> float:
    """Compare with tests/golden/<name>.png; on failure write actual, expected and a magnified
    diff to tests/output/. ``STIPPLE_REGENERATE_GOLDEN=1`` rewrites the golden image (only do
    that after looking at the new picture)."""
    from PIL import Image
    from scipy import ndimage

    path = GOLDEN / f"{name}.png"
    if REGENERATE or not path.exists():
        if not REGENERATE:
            pytest.fail(f"golden image {path} is missing; run with STIPPLE_REGENERATE_GOLDEN=1 "
                        "after checking the picture")
        GOLDEN.mkdir(exist_ok=True)
        Image.fromarray(actual).save(path)
        return 0.0
    expected = np.asarray(Image.open(path))
    assert expected.shape == actual.shape, f"{name}: size {actual.shape} != {expected.shape}"
    difference = blurred_difference(actual, expected)
    if difference > tolerance:
        OUTPUT.mkdir(exist_ok=True)
        Image.fromarray(actual).save(OUTPUT / f"{name}-actual.png")
        Image.fromarray(expected).save(OUTPUT / f"{name}-expected.png")
        diff = np.abs(ndimage.gaussian_filter(actual.astype(float), 3)
                      - ndimage.gaussian_filter(expected.astype(float), 3))
        Image.fromarray(np.clip(255 - diff * 8, 0, 255).astype(np.uint8)).save(
            OUTPUT / f"{name}-diff.png")
    return difference


def tile_period(paper: np.ndarray, mask: np.ndarray, expected: float) -> tuple[int, int, float]:
    """Where the ink pattern over ``mask`` repeats: the autocorrelation peak along x and along y
    within half to one and a half ``expected`` pixels, and the peak's height along x (1 = the
    pattern repeats exactly)."""
    ys, xs = np.nonzero(interior(mask, 4))
    patch = paper[ys.min():ys.max(), xs.min():xs.max()]
    patch = patch - patch.mean()
    spectrum = np.fft.fft2(patch)
    autocorr = np.real(np.fft.ifft2(spectrum * np.conj(spectrum)))
    row, column = autocorr[0] / autocorr[0, 0], autocorr[:, 0] / autocorr[0, 0]
    lags = np.arange(int(expected * 0.5), int(expected * 1.5))
    period_x = int(lags[np.argmax(row[lags])])
    period_y = int(lags[np.argmax(column[lags])])
    return period_x, period_y, float(row[period_x])


def assert_compiles_for_desktop_and_webgl2(name: str, tmp_path: Path,
                                           defines: dict | None = None) -> None:
    """Program ``name`` with ``defines`` compiles on the driver here (GPUError otherwise) and,
    where glslangValidator is installed, as GLSL ES 3.00 for WebGL2 (skipped without it)."""
    import shutil
    import subprocess

    from stipple.gpu.context import get_context
    from stipple.gpu.programs import build_source, program

    program(get_context(), name, defines)
    validator = shutil.which("glslangValidator")
    if validator is None:
        pytest.skip("glslangValidator (glslang-tools) is not installed: WebGL2 not checked")
    for stage, suffix in (("vertex", "vert"), ("fragment", "frag")):
        path = tmp_path / f"shader.{suffix}"
        path.write_text(build_source(name, stage, "webgl2", defines))
        result = subprocess.run([validator, str(path)], capture_output=True, text=True)
        assert result.returncode == 0, result.stdout + result.stderr


def run_cli(capsys, *args):
    """(exit code, stdout, stderr) of ``stipple ARGS...`` run in this process."""
    from stipple.cli import main

    code = main([str(a) for a in args])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


@pytest.fixture
def box_obj(tmp_path):
    """A box mesh written as OBJ."""
    import trimesh
    path = tmp_path / "box.obj"
    trimesh.creation.box().export(path)
    return path

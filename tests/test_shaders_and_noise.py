"""The shader loader (one preamble per target, includes resolved once) and the solid noise."""

from __future__ import annotations

import re

import numpy as np
import pytest

from stipple.gpu.programs import build_source, expand_includes, program
from stipple.noise import noise_levels, trilinear_sample, white_noise


def test_desktop_and_webgl2_preambles():
    desktop = build_source("surface/surface.glsl", "fragment", "desktop", {"TONE_THREE": True})
    web = build_source("surface/surface.glsl", "vertex", "webgl2")
    assert desktop.startswith("#version 330 core\n")
    assert web.startswith("#version 300 es\n") and "precision highp sampler3D;" in web
    assert "#define FRAGMENT_SHADER 1" in desktop and "#define TONE_THREE 1" in desktop
    assert "#define VERTEX_SHADER 1" in web
    for source in (desktop, web):
        assert source.count("#version") == 1
        assert "#include" not in source
        # the line directive comes after every define, before the body
        assert source.index("#line 1") > source.rindex("#define")


def test_each_library_is_included_once():
    source = expand_includes("surface/surface.glsl")
    assert source.count("float solid_noise(") == 1
    assert source.count("float illumination(") == 1
    assert source.count("uniform sampler3D t_noise;") == 1


def test_shaders_use_the_common_glsl_subset():
    from importlib import resources
    root = resources.files("stipple").joinpath("shaders")
    banned = [r"\bsampler1D\b", r"\btexture[123]D\b", r"\bgl_FragColor\b", r"\bvarying\b",
              r"\battribute\b", r"^\s*#version", r"\bEmitVertex\b"]
    files = [p for p in _walk(root) if p.name.endswith(".glsl")]
    assert files
    for path in files:
        text = path.read_text()
        for pattern in banned:
            assert not re.search(pattern, text, re.MULTILINE), f"{path.name}: {pattern}"


def _walk(folder):
    for entry in folder.iterdir():
        if entry.is_dir():
            yield from _walk(entry)
        else:
            yield entry


def test_programs_are_compiled_once(gl):
    a = program(gl, "surface/surface.glsl", {"TONE_THREE": True})
    b = program(gl, "surface/surface.glsl", {"TONE_THREE": True})
    c = program(gl, "surface/surface.glsl", {"TONE_PLAIN": True})
    assert a is b and a is not c


def test_noise_is_uniform_seeded_and_inside_the_unit_interval():
    values = white_noise(64, 5)
    assert values.shape == (64, 64, 64) and 0 < values.min() and values.max() < 1
    assert np.array_equal(values, white_noise(64, 5))
    assert not np.array_equal(noise_levels(64, 5), noise_levels(64, 6))
    histogram = np.bincount(noise_levels(64, 5).ravel(), minlength=256)
    expected = values.size / 256
    assert histogram.min() > 0.85 * expected and histogram.max() < 1.15 * expected
    for q in (0.1, 0.5, 0.9):
        assert (values <= q).mean() == pytest.approx(q, abs=0.005)


HASHED_NOISE_PROBE = """
out vec4 o_value;
uniform vec3 u_offset;  // whole periods added to every coordinate
void main() {
    // fragment (x, y) reads texel (x, y mod N, y / N) of an N^3 period
    ivec2 p = ivec2(gl_FragCoord.xy);
    int res = int(u_noise_res);
    vec3 texel = vec3(float(p.x), float(p.y % res), float(p.y / res));
    o_value = vec4(solid_noise_at((texel + 0.5) / u_noise_res + u_offset));
}
"""


@pytest.mark.parametrize("res,seed", [(16, 0), (16, 7), (24, 2**32 - 1)])
def test_hashed_white_noise_is_the_texture_python_makes(gl, res, seed):
    """The shader's white noise (hashed where it is not filtered) holds at every texel, and
    one or more periods away, the very values ``white_noise`` gives: the linear filter's
    texture, its CDF and the viewer's noise are made from those."""
    from stipple.gpu.programs import BODY_START, define_lines, expand_includes, source_head

    vertex = build_source("lib/fullscreen.glsl", "vertex", "desktop", {})
    fragment = (source_head("fragment", "desktop") + define_lines({"NOISE_HASHED": True})
                + BODY_START + expand_includes("lib/noise.glsl") + HASHED_NOISE_PROBE)
    prog = gl.program(vertex_shader=vertex, fragment_shader=fragment)
    target = gl.texture((res, res * res), 1, dtype="f4")
    framebuffer = gl.framebuffer(color_attachments=[target])
    triangle = gl.vertex_array(prog, [])
    expected = white_noise(res, seed)  # [z, y, x]
    expected = expected.reshape(res * res, res)  # row z * res + y, column x
    try:
        for offset in ((0.0, 0.0, 0.0), (-3.0, 2.0, 5.0)):
            framebuffer.use()
            prog["u_noise_res"].value = float(res)
            prog["u_noise_seed"].value = seed
            prog["u_offset"].value = offset
            triangle.render(vertices=3)
            values = np.frombuffer(target.read(), dtype=np.float32).reshape(res * res, res)
            assert np.array_equal(values, expected), offset
    finally:
        for obj in (triangle, framebuffer, target, prog):
            obj.release()
    # and the seeds give different noise
    assert not np.array_equal(white_noise(res, seed), white_noise(res, seed ^ 1))


def test_trilinear_sample_matches_texels_at_their_centres():
    volume = white_noise(8, 1)
    centres = (np.array([[2, 3, 4], [7, 0, 1]]) + 0.5) / 8  # (x, y, z)
    assert np.allclose(trilinear_sample(volume, centres), [volume[4, 3, 2], volume[1, 0, 7]])
    # periodic: one period further is the same value
    assert np.allclose(trilinear_sample(volume, centres + 1.0), trilinear_sample(volume, centres))


# Linear filtering measured on the GPU's own filtering: a flat quad at shade I (ambient light
# alone) is paper where the (corrected) filtered noise is at most I, so its paper fraction is
# the CDF of what the sampler returns. The quad is tilted through the noise (z = y), so it
# crosses texels at every depth as a surface does: a quad at one z would see one slice of the
# filter, whose values spread differently. The noise is sampled per texel: the paper's dots.
LINEAR_VIEW = dict(size=(320, 320), light=(0, 0, 1), projection="ortho", noise_res=32,
                   noise_scale=96, noise_filter="linear")
SHADES = (0.15, 0.3, 0.5, 0.7, 0.85)


TILTED_QUAD = (np.array([[0, 0, 0], [1, 0, 0], [1, 1, 1], [0, 1, 1]], dtype=float),
               np.array([[0, 1, 2], [0, 2, 3]]))


def _paper_fractions(seed: int) -> np.ndarray:
    from conftest import PAPER, interior, render_rgba

    fractions = []
    for shade in SHADES:
        paper, mask = render_rgba(TILTED_QUAD, ambient=shade, diffuse=0.0, seed=seed,
                                  **LINEAR_VIEW, **PAPER)
        region = interior(mask)
        assert region.sum() > 25_000
        fractions.append(paper[region].mean())
    return np.array(fractions)


def test_the_linear_filter_correction_holds_the_tone_on_the_gpu(gl):
    # with the CDF correction, the paper fraction is the shade: the tone holds
    fractions = _paper_fractions(seed=101)
    assert np.abs(fractions - np.array(SHADES)).max() <= 0.025, fractions


def test_without_the_correction_the_gpu_filtered_tone_misses(gl, monkeypatch):
    import stipple.noise as noise

    # the identity table: filtered values used as they come from the sampler
    monkeypatch.setattr(noise, "linear_filter_cdf",
                        lambda res, seed, size=noise.CDF_SIZE, kind="white": np.linspace(
                            0.0, 1.0, size, dtype=np.float32))
    fractions = _paper_fractions(seed=202)  # a seed of its own: a texture table of its own
    misses = np.abs(fractions - np.array(SHADES))
    # averaging piles values up around 1/2: light tones get too much ink, dark ones too little
    assert misses[0] > 0.06 and misses[-1] > 0.06, fractions
    assert fractions[0] < SHADES[0] and fractions[-1] > SHADES[-1]
    # and what the GPU's filter gives is the distribution the correction is built from
    monkeypatch.undo()
    cdf = noise.linear_filter_cdf(32, 202)
    grid = np.linspace(0.0, 1.0, len(cdf))
    assert np.abs(np.interp(SHADES, grid, cdf) - fractions).max() <= 0.025, fractions

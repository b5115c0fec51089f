"""The ``stipple`` command: a thin layer that parses flags into a Style and a Camera, calls the
Python API, and maps errors to exit codes.

Exit codes: 0 success; 1 an internal error (a bug: please report it); 2 a usage error (bad flag
or option value, unknown style); 3 bad input data (missing, unknown format, corrupt, empty or
degenerate); 4 no usable OpenGL driver; 5 the output cannot be written.
"""

from __future__ import annotations

import sys
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import click

from . import __version__
from .camera import camera_fields
from .errors import StippleError, UsageError
from .style import option_flag, preset_description, preset_names, style_fields
from .animation import animation_fields
from .volume import volume_fields

EXIT_CODES_HELP = ("Exit codes: 0 ok, 2 usage error, 3 bad input data, 4 no OpenGL driver, "
                   "5 cannot write the output, 1 internal error.")


def _shown_default(default: Any) -> str:
    """A field's default as --help shows it: vectors as -1,1,1, sizes as 1600x1200."""
    if default is None:
        return ""
    if isinstance(default, tuple):
        if all(isinstance(v, float) for v in default):
            return ",".join(f"{v:g}" for v in default)
        return "x".join(str(v) for v in default)
    return str(default)


def _field_options(fields: dict, skip: tuple[str, ...] = (), defaults: dict | None = None):
    """click options generated from dataclass fields, so flags and Style never drift apart.

    Every option defaults to None, meaning "as the style or preset says"; ``defaults`` names
    the defaults a command shows where they differ from the field's (volumes: --up z)."""
    decorators = []
    for name, f in fields.items():
        if name in skip:
            continue
        meta = f.metadata
        flag = option_flag(f)
        default = (defaults or {}).get(name, f.default)
        shown = _shown_default(default)
        help_text = meta["help"] + (f" [default: {shown}]" if shown and not meta["negatable"]
                                    else "")
        if meta.get("negatable"):
            decorators.append(click.option(f"{flag}/--no-{flag[2:]}", name, default=None,
                                           help=help_text))
        else:
            choices = getattr(meta["parse"], "choices", None)
            metavar = "|".join(choices) if choices else meta["metavar"]
            # repeatable flags (--range) collect a tuple; not given, it is empty
            decorators.append(click.option(flag, name, default=None, metavar=metavar,
                                           help=help_text, multiple=meta.get("multiple", False)))

    def apply(func):
        for decorator in reversed(decorators):
            func = decorator(func)
        return func
    return apply


def _overrides(values: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in values.items() if v is not None and v != ()}


def _dpi(value: str | None) -> float | None:
    if value is None:
        return None
    try:
        dpi = float(value)
    except ValueError:
        raise UsageError(f"--dpi must be a number, got {value!r}") from None
    if not 1 <= dpi <= 100000:
        raise UsageError(f"--dpi must be between 1 and 100000, got {value}")
    return dpi


def _picture_options(func):
    """-o, --style and --dpi: the same for every command that draws one picture."""
    func = click.option("--dpi", default=None, metavar="DPI",
                        help="print resolution: stored in the file, and turns mm lengths into "
                             "pixels")(func)
    func = click.option("--style", "style_name", default=None, metavar="NAME|FILE",
                        help=f"preset ({', '.join(preset_names())}) or a .toml/.json style "
                             "file [default: stipple]")(func)
    return click.option("-o", "--output", type=click.Path(path_type=Path), required=True,
                        help="output image, .png or .tif/.tiff")(func)


@click.group(context_settings={"help_option_names": ["-h", "--help"]},
             epilog=EXIT_CODES_HELP)
@click.version_option(__version__, "--version", prog_name="stipple")
def app():
    """Draw 3D meshes and volumes as stipple illustrations."""


@app.command("render", epilog=EXIT_CODES_HELP)
@click.argument("mesh", type=click.Path(path_type=Path, dir_okay=False))
@_picture_options
@_field_options(style_fields())
@_field_options(camera_fields())
def render_command(mesh: Path, output: Path, style_name: str | None, dpi: str | None,
                   **options: Any):
    """Render a mesh file (OBJ, PLY, STL, OFF, glTF/GLB) as a stipple drawing."""
    from .image import check_output_path
    from .render import render

    resolution = _dpi(dpi)
    check_output_path(output)
    image = render(mesh, style_name, dpi=resolution, **_overrides(options))
    image.save(output, dpi=resolution)
    click.echo(str(output))


def _shape(value: str | None) -> tuple[int, int, int] | None:
    if value is None:
        return None
    parts = [p.strip() for p in value.split(",")]
    if len(parts) != 3 or not all(p.isdigit() for p in parts):
        raise UsageError(f"--shape must be three voxel counts X,Y,Z, got {value!r}")
    return tuple(int(p) for p in parts)


@app.command("volume", epilog=EXIT_CODES_HELP)
@click.argument("volume", type=click.Path(path_type=Path))
@_picture_options
@click.option("--shape", default=None, metavar="X,Y,Z",
              help="raw files: voxels along x (fastest in the file), y and z")
@click.option("--dtype", default=None, metavar="TYPE",
              help="raw files: voxel type (uint8, int16, uint16, int32, float32, float64, ...)")
@click.option("--endian", default="little", show_default=True, metavar="little|big",
              help="raw files: byte order")
@click.option("--spacing", default=None, metavar="X,Y,Z",
              help="voxel size in mm (for .npy and raw; replaces a header's own)")
@click.option("--series", default=None, metavar="UID",
              help="DICOM folders with several series: the SeriesInstanceUID to draw")
@_field_options(volume_fields())
@_field_options(style_fields(), skip=("shading", "flat"))
@_field_options(camera_fields(), defaults={"up": "z"})
def volume_command(volume: Path, output: Path, style_name: str | None, dpi: str | None,
                   shape: str | None, dtype: str | None, endian: str, spacing: str | None,
                   series: str | None, **options: Any):
    """Render a scalar volume (NRRD, NIfTI, a DICOM folder or file, .npy/.npz, raw) as a
    stipple drawing: an iso surface (--mode iso) or direct volume rendering (--mode dvr) over
    the scalar ranges given with --range. Scans are drawn in their LPS frame with --up z by
    default, so --view 0,0 looks at the patient from the front."""
    from .image import check_output_path
    from .style import parse_vector
    from .volume import render_volume

    resolution = _dpi(dpi)
    voxel_size = None if spacing is None else parse_vector(spacing, 3, "--spacing")
    check_output_path(output)
    with _volume_warnings_as_lines():
        image = render_volume(volume, style_name, dpi=resolution, shape=_shape(shape),
                              dtype=dtype, endian=endian, spacing=voxel_size, series=series,
                              **_overrides(options))
    image.save(output, dpi=resolution)
    click.echo(str(output))


def _volume_loading_options(func):
    """--shape, --dtype, --endian, --spacing, --series: how a volume file is read."""
    for decorator in reversed([
        click.option("--shape", default=None, metavar="X,Y,Z",
                     help="raw files: voxels along x (fastest in the file), y and z"),
        click.option("--dtype", default=None, metavar="TYPE",
                     help="raw files: voxel type (uint8, int16, uint16, int32, float32, "
                          "float64, ...)"),
        click.option("--endian", default=None, metavar="little|big",
                     help="raw files: byte order [default: little]"),
        click.option("--spacing", default=None, metavar="X,Y,Z",
                     help="voxel size in mm (for .npy and raw; replaces a header's own)"),
        click.option("--series", default=None, metavar="UID",
                     help="DICOM folders with several series: the SeriesInstanceUID to draw"),
    ]):
        func = decorator(func)
    return func


@contextmanager
def _volume_warnings_as_lines():
    """VolumeWarnings as one ``warning:`` line each on stderr."""
    import warnings

    from .volume import VolumeWarning

    with warnings.catch_warnings():
        warnings.simplefilter("always", VolumeWarning)
        warnings.showwarning = lambda message, *_args, **_kw: click.echo(
            f"warning: {message}", err=True)
        yield


@app.command("animate", epilog=EXIT_CODES_HELP)
@click.argument("source", metavar="INPUT", type=click.Path(path_type=Path))
@click.option("-o", "--output", required=True, metavar="PATH",
              help="the animation: .mp4 (H.264), .webm (VP9), .gif (looping), or a folder "
                   "for PNG frames 0000.png, 0001.png, ...")
@click.option("--style", "style_name", default=None, metavar="NAME|FILE",
              help=f"preset ({', '.join(preset_names())}) or a .toml/.json style file "
                   "[default: stipple]")
@click.option("--dpi", default=None, metavar="DPI",
              help="stored in PNG frames, and turns mm lengths into pixels")
@click.option("--workers", default="1", show_default=True, metavar="N",
              help="processes drawing frames, each with its own OpenGL context; the frames "
                   "are the same for any N")
@click.option("--depth", is_flag=True, default=False,
              help="frame folders: also write each frame's depth map (depth/0000.png, 16-bit), "
                   "which stipple metrics coherence reads")
@click.option("-q", "--quiet", is_flag=True, default=False,
              help="no progress bar (it is shown only on a terminal anyway)")
@_field_options(animation_fields())
@_volume_loading_options
@_field_options(volume_fields())
@_field_options(style_fields())
@_field_options(camera_fields(), defaults={"up": "y (z for volumes)"})
def animate_command(source: Path, output: str, style_name: str | None, dpi: str | None,
                    workers: str, depth: bool, quiet: bool, shape: str | None,
                    dtype: str | None, endian: str | None, spacing: str | None,
                    series: str | None, **options: Any):
    """Animate a mesh or a volume (the kind found from the file's format): a turntable about
    the --up axis (--orbit, --elevation-to, --zoom-to) or a camera path of keyframes (--path),
    written as a video or as PNG frames. Every render and volume flag applies.

    \b
    stipple animate bunny.ply -o turn.mp4 --frames 120 --fps 30
    stipple animate bunny.ply -o sweep.gif --orbit 90 --elevation-to 40 --size 400x300
    stipple animate ct.nrrd -o ct.webm --range 600: --light-follows object
    stipple animate bunny.ply -o frames/ --path camera.toml --workers 2 --depth
    """
    from .animation import animate, scene_kind
    from .animation.frames import check_workers
    from .style import parse_vector
    from .volume import volume_fields as volume_field_names

    resolution = _dpi(dpi)
    workers_count = check_workers(workers)
    given = _overrides(options)
    loading = {"shape": _shape(shape), "dtype": dtype, "spacing": None if spacing is None
               else parse_vector(spacing, 3, "--spacing"), "series": series}
    if endian is not None:
        if endian not in ("little", "big"):
            raise UsageError(f"--endian must be little or big, got {endian!r}")
        loading["endian"] = endian
    if scene_kind(source) == "mesh":
        for name, value in list(loading.items()) + [(k, given.get(k))
                                                    for k in volume_field_names()]:
            if value is not None:
                raise UsageError(f"--{name.replace('_', '-')} applies to volumes; {source} is "
                                 "a mesh")
        loading = {}
    else:
        for name in ("flat", "shading"):
            if name in given:
                raise UsageError(f"--{name} applies to meshes; {source} is a volume")
    with _volume_warnings_as_lines():
        animation = animate(source, style_name, dpi=resolution, **loading, **given)
        animation.save(output, workers=workers_count, depth=depth,
                       progress=False if quiet else None)
    click.echo(str(output))


@app.group("metrics")
def metrics_group():
    """Measures of drawings in motion."""


@metrics_group.command("coherence", epilog=EXIT_CODES_HELP)
@click.argument("folder", metavar="FRAMES_DIR", type=click.Path(path_type=Path))
def metrics_coherence_command(folder: Path):
    """Coherence (the fraction of ink pixels that land on ink when moved with the object to
    the next frame) and flicker (the mean change of the blurred picture between frames) of a
    frame folder written by `stipple animate ... -o FOLDER --depth`, as JSON."""
    import json

    from .metrics import folder_metrics

    click.echo(json.dumps(folder_metrics(folder), indent=2))


@app.command("demo", epilog=EXIT_CODES_HELP)
@click.option("-o", "--output", "folder", type=click.Path(path_type=Path, file_okay=False),
              default=Path("out"), show_default=True, help="folder for the pictures")
@click.option("--size", default="1600x1200", show_default=True, metavar="WIDTHxHEIGHT")
def demo_command(folder: Path, size: str):
    """Render the built-in samples: the bunny in every preset style and as a turntable GIF (a
    quarter of --size), and the stent CT as an iso surface and by direct volume rendering."""
    from .demo import run_demo

    for path in run_demo(folder, size):
        click.echo(str(path))


@app.command("styles")
def styles_command():
    """List the preset styles."""
    for name in preset_names():
        click.echo(f"{name:12s} {preset_description(name)}")


@app.command("bench")
@click.option("--repeat", default=15, show_default=True, type=click.IntRange(3, 1000),
              help="interleaved repetitions of every mode")
@click.option("--size", default="1600x1200", show_default=True, metavar="WIDTHxHEIGHT")
@click.option("-o", "--output", type=click.Path(path_type=Path), default=None,
              help="also write the JSON here")
@click.option("--case", "case", default="all", show_default=True,
              metavar="bunny|dense|stent|volume512|animate|all",
              help="the built-in bunny, a 1.3-million-triangle icosphere, the stent CT "
                   "(iso and dvr), a generated 512^3 16-bit volume, or all of these; animate: "
                   "a 120-frame bunny turntable to MP4 and GIF at 800x600 and 1600x1200 with "
                   "one and two workers (--size and --repeat do not apply)")
def bench_command(repeat: int, size: str, output: Path | None, case: str):
    """Time the render modes (JSON with medians, spreads and ratios)."""
    import json

    from .bench import CASES, run_bench
    from .image import write_atomically

    cases = CASES if case == "all" else (case,)
    report = run_bench(repeat=repeat, size=size, progress=sys.stderr.isatty(), cases=cases)
    text = json.dumps(report, indent=2)
    if output is not None:
        write_atomically(output, (text + "\n").encode())
    click.echo(text)


def main(argv: list[str] | None = None) -> int:
    try:
        app.main(args=argv, prog_name="stipple", standalone_mode=False)
    except click.exceptions.Exit as exc:
        return exc.exit_code
    except click.exceptions.Abort as exc:
        # Ctrl-C inside a command reaches here as click's Abort (after a blank line that ends
        # the terminal's ^C)
        interrupted = isinstance(exc.__cause__, KeyboardInterrupt)
        click.echo(f"error: {'interrupted' if interrupted else 'aborted'}", err=True)
        return 130
    except click.ClickException as exc:
        # click's usage errors (unknown flag, missing argument) as one line, like ours
        click.echo(f"error: {exc.format_message()}", err=True)
        return 2 if isinstance(exc, click.UsageError) else exc.exit_code
    except StippleError as exc:
        click.echo(f"error: {exc}", err=True)
        return exc.exit_code
    except KeyboardInterrupt:
        click.echo("error: interrupted", err=True)
        return 130
    except MemoryError:
        click.echo("error: out of memory", err=True)
        return 1
    return 0


def run() -> None:
    sys.exit(main())


if __name__ == "__main__":
    run()

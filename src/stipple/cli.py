"""The ``stipple`` command: a thin layer that parses flags into a Style and a Camera, calls the
Python API, and maps errors to exit codes.

Exit codes: 0 success; 1 an internal error (a bug: please report it); 2 a usage error (bad flag
or option value, unknown style); 3 bad input data (missing, unknown format, corrupt, empty or
degenerate, or a header announcing more than the file or memory holds); 4 no usable OpenGL
driver; 5 the output cannot be written; 130 interrupted (Ctrl-C).
"""

from __future__ import annotations

import sys
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import click

from . import __version__
from .animation.options import animation_fields
from .bench import CASES, EXTRA_CASES
from .camera import camera_fields
from .errors import StippleError, UsageError, VolumeWarning
from .options import option_flag
from .style import preset_description, preset_names, style_fields
from .vector.options import vector_fields
from .volume.options import volume_fields

EXIT_CODES_HELP = ("Exit codes: 0 ok, 2 usage error, 3 bad input data, 4 no OpenGL driver, "
                   "5 cannot write the output, 130 interrupted, 1 internal error.")


def _shown_default(default: Any) -> str:
    """A field's default as --help shows it: vectors as -1,1,1, sizes as 1600x1200."""
    if default is None:
        return ""
    if isinstance(default, bool):
        return "on" if default else "off"
    if isinstance(default, tuple):
        if all(isinstance(v, float) for v in default):
            return ",".join(f"{v:g}" for v in default)
        return "x".join(str(v) for v in default)
    if isinstance(default, float):
        return f"{default:g}"
    return str(default)


def _peek_style(args: list[str]) -> str | None:
    """The --style a command line names, read before click parses it: --help is eager and is
    handled before --style, yet its defaults should be the style's."""
    for i, arg in enumerate(args):
        if arg == "--style" and i + 1 < len(args):
            return args[i + 1]
        if arg.startswith("--style="):
            return arg.split("=", 1)[1]
    return None


class FieldOption(click.Option):
    """A flag made from an option field; its --help default is the value of the style the
    command line names (``--style charcoal --help`` shows charcoal's values)."""

    def __init__(self, *args, field_help: str, field_name: str, default_of, **kwargs):
        super().__init__(*args, **kwargs)
        self.field_help, self.field_name, self.default_of = field_help, field_name, default_of

    def get_help_record(self, ctx):
        shown = _shown_default(self.default_of(ctx, self.field_name))
        self.help = self.field_help + (f" [default: {shown}]" if shown else "")
        return super().get_help_record(ctx)


def _style_default(ctx, name: str) -> Any:
    from .style import load_style

    try:
        style = load_style(ctx.meta.get("stipple.style"))
    except StippleError:  # a bad --style is reported when the command runs, not in --help
        style = load_style(None)
    return getattr(style, name)


class GroupedCommand(click.Command):
    """A command whose --help lists its flags in groups (``groups``: title and flag names,
    in order; the rest under "Other options") and whose --help defaults follow --style."""

    def __init__(self, *args, groups: tuple[tuple[str, tuple[str, ...]], ...] = (), **kwargs):
        super().__init__(*args, **kwargs)
        self.groups = groups

    def parse_args(self, ctx, args):
        ctx.meta["stipple.style"] = _peek_style(args)
        return super().parse_args(ctx, args)

    def format_options(self, ctx, formatter):
        help_option = self.get_help_option(ctx)
        records = {("help" if p is help_option else p.name): p.get_help_record(ctx)
                   for p in self.get_params(ctx) if isinstance(p, click.Option)}
        placed: set[str] = set()
        for title, names in self.groups:
            rows = [records[n] for n in names if records.get(n)]
            placed.update(names)
            if rows:
                with formatter.section(title):
                    formatter.write_dl(rows)
        rest = [r for n, r in records.items() if r and n not in placed]
        if rest:
            with formatter.section("Other options" if self.groups else "Options"):
                formatter.write_dl(rest)


def _field_options(fields: dict, skip: tuple[str, ...] = (), defaults: dict | None = None,
                   style_defaults: bool | None = None):
    """click options generated from dataclass fields, so flags and Style never drift apart.

    Every option defaults to None, meaning "as the style or preset says"; ``defaults`` names
    the defaults a command shows where they differ from the field's (volumes: --up z);
    ``style_defaults`` (by default: when the fields are Style's) shows the values of the
    style the command line names (under a GroupedCommand) or of the default style."""
    if style_defaults is None:
        style_defaults = set(fields) <= set(style_fields())
    decorators = []
    for name, f in fields.items():
        if name in skip:
            continue
        meta = f.metadata
        flag = option_flag(f)
        if style_defaults:
            default_of = _style_default
        else:
            shown = (defaults or {}).get(name, f.default)
            default_of = (lambda ctx, _name, shown=shown: shown)
        common = dict(cls=FieldOption, field_help=meta["help"], field_name=name,
                      default_of=default_of, default=None)
        if meta.get("negatable"):
            decorators.append(click.option(f"{flag}/--no-{flag[2:]}", name, **common))
        else:
            choices = getattr(meta["parse"], "choices", None)
            metavar = "|".join(choices) if choices else meta["metavar"]
            # repeatable flags (--range) collect a tuple; not given, it is empty
            decorators.append(click.option(flag, name, metavar=metavar,
                                           multiple=meta.get("multiple", False), **common))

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


def _quiet_option(func):
    return click.option("-q", "--quiet", is_flag=True, default=False,
                        help="no progress display on stderr (shown otherwise on a terminal, "
                             "for runs of more than a couple of seconds)")(func)


def _ray_options(func):
    """--ray and --gpus-per-worker: drawing on a Ray cluster (batch and animate)."""
    func = click.option("--gpus-per-worker", default=None, metavar="G",
                        help="with --ray: GPUs each renderer asks Ray for, so that Ray places "
                             "one renderer per G GPUs of the cluster [default: 0, CPU "
                             "rendering]")(func)
    return click.option("--ray", "ray_address", default=None, metavar="auto|ADDRESS",
                        help="draw on Ray (pip install 'stipple[ray]'): auto joins or starts "
                             "a local Ray instance, HOST:PORT joins a cluster; each worker is "
                             "an actor that keeps one renderer")(func)


def _max_memory(value: str | None) -> int | None:
    from .limits import parse_memory

    return None if value is None else parse_memory(value)


def _picture_options(func):
    """-o, --style, --dpi, --quiet and --max-memory: the same for every command that draws
    one picture."""
    func = click.option("--max-memory", default=None, metavar="SIZE",
                        help="refuse inputs whose headers announce more than SIZE (512M, 4G) "
                             "to load and draw, before reading them [default: 80% of the "
                             "memory available]")(func)
    func = _quiet_option(func)
    func = click.option("--dpi", default=None, metavar="DPI",
                        help="print resolution: stored in the file, and turns mm lengths into "
                             "pixels")(func)
    func = click.option("--style", "style_name", default=None, metavar="NAME|FILE",
                        help=f"preset ({', '.join(preset_names())}) or a .toml/.json style "
                             "file [default: stipple]")(func)
    return click.option("-o", "--output", type=click.Path(path_type=Path), required=True,
                        help="output image, .png or .tif/.tiff; or .svg or .pdf, the drawing "
                             "as vectors (round dots as circles, lines as paths)")(func)


def _output_kind(output: Path, options: dict[str, Any]):
    """Checks ``output`` before anything is drawn; takes the VectorOptions flags out of
    ``options``. The VectorOptions for an .svg or .pdf, None for a raster picture."""
    from .image import check_output_path
    from .io.writers import check_vector_output, vector_writer
    from .vector.options import VectorOptions

    given = _overrides({name: options.pop(name) for name in vector_fields()})
    if vector_writer(output) is not None:
        check_vector_output(output)
        return VectorOptions(**given)
    check_output_path(output)
    if given:
        flags = ", ".join("--" + name.replace("_", "-") for name in given)
        raise UsageError(f"{flags} applies to .svg and .pdf output, not to {output}")
    return None


def _save(result, output: Path, dpi: float | None, vector_options) -> None:
    if vector_options is None:
        result.save(output, dpi=dpi)
    else:
        result.save(output, dpi=dpi, options=vector_options)


@click.group(context_settings={"help_option_names": ["-h", "--help"]},
             epilog=EXIT_CODES_HELP)
@click.version_option(__version__, "--version", prog_name="stipple")
def app():
    """Draw 3D meshes and volumes as stipple illustrations."""


OUTPUT_GROUP = ("output", "dpi", "transparent", "plot_order", "plot_two_opt", "plot_dot", "quiet", "help")
CAMERA_GROUP = tuple(camera_fields())
LOOK_GROUP = ("style_name",) + tuple(n for n in style_fields() if n != "transparent")

RENDER_EXAMPLES = """Examples:

\b
  stipple render bunny.ply -o bunny.png --style charcoal --gamma 2.7
  stipple render scan.stl -o print.tif --up z --dpi 600 --dot-size 0.2mm
  stipple render mesh.obj -o soft.png --aa ssaa:3 --silhouettes
  stipple render bunny.ply -o plot.svg --silhouettes --plot-order --dpi 300
  stipple render --style pen-ink --help     # the defaults shown are pen-ink's

""" + EXIT_CODES_HELP


@app.command("render", cls=GroupedCommand, epilog=RENDER_EXAMPLES, groups=(
    ("Input", ("max_memory",)), ("Look", LOOK_GROUP), ("Camera", CAMERA_GROUP),
    ("Output", OUTPUT_GROUP)))
# a folder is refused by load_mesh, as bad input (exit 3), not by click as usage (exit 2)
@click.argument("mesh", type=click.Path(path_type=Path))
@_picture_options
@_field_options(style_fields())
@_field_options(camera_fields())
@_field_options(vector_fields(), style_defaults=False)
def render_command(mesh: Path, output: Path, style_name: str | None, dpi: str | None,
                   quiet: bool, max_memory: str | None, **options: Any):
    """Render a mesh file (OBJ, PLY, STL, OFF, glTF/GLB) as a stipple drawing: a picture,
    or with -o drawing.svg / .pdf the dots and lines themselves, for plotters and print."""
    from .render import render

    resolution = _dpi(dpi)
    budget = _max_memory(max_memory)
    vector_options = _output_kind(output, options)
    result = render(mesh, style_name, dpi=resolution, progress=False if quiet else None,
                    max_memory=budget, vector=vector_options is not None,
                    **_overrides(options))
    _save(result, output, resolution, vector_options)
    click.echo(str(output))


def _shape(value: str | None) -> tuple[int, int, int] | None:
    if value is None:
        return None
    parts = [p.strip() for p in value.split(",")]
    if len(parts) != 3 or not all(p.isdigit() for p in parts):
        raise UsageError(f"--shape must be three voxel counts X,Y,Z, got {value!r}")
    return tuple(int(p) for p in parts)


@contextmanager
def _volume_warnings_to(progress):
    """VolumeWarnings as one ``warning:`` line each, above the progress display."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("always", VolumeWarning)
        warnings.showwarning = lambda message, *_args, **_kw: progress.warn(
            f"warning: {message}")
        yield


VOLUME_EXAMPLES = """Examples:

\b
  stipple volume ct.nrrd -o bone.png --range 300:
  stipple volume ct.nii.gz -o ct.png --mode dvr --range 150:300=0.02 --range 300:=0.9
  stipple volume dicom-folder/ -o ct.png --series 1.2.840.113619.2.1234 --range 300:
  stipple volume scan.raw -o scan.png --shape 256,256,128 --dtype int16 --spacing 1,1,2
  stipple volume ct.nrrd -o ct.png --style charcoal --view 30,10 --silhouettes

""" + EXIT_CODES_HELP


DOWNSAMPLE_OPTION = click.option(
    "--downsample", is_flag=True, default=False,
    help="block-average a volume with a side beyond the driver's 3D texture size down to fit, "
         "instead of drawing it by bricks at full resolution")


@app.command("volume", cls=GroupedCommand, epilog=VOLUME_EXAMPLES, groups=(
    ("Input", ("shape", "dtype", "endian", "spacing", "series", "max_memory", "downsample")),
    ("Range: which values are drawn, and how", tuple(volume_fields())),
    ("Camera", CAMERA_GROUP),
    ("Look", LOOK_GROUP),
    ("Output", OUTPUT_GROUP)))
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
@DOWNSAMPLE_OPTION
@_field_options(volume_fields())
@_field_options(style_fields(), skip=("shading", "flat"))
@_field_options(camera_fields(), defaults={"up": "z"})
@_field_options(vector_fields(), style_defaults=False)
def volume_command(volume: Path, output: Path, style_name: str | None, dpi: str | None,
                   shape: str | None, dtype: str | None, endian: str, spacing: str | None,
                   series: str | None, quiet: bool, max_memory: str | None,
                   downsample: bool, **options: Any):
    """Render a scalar volume (NRRD, NIfTI, a DICOM folder or file, .npy/.npz, raw) as a
    stipple drawing: an iso surface (--mode iso) or direct volume rendering (--mode dvr) over
    the scalar ranges given with --range. Scans are drawn in their LPS frame with --up z by
    default, so --view 0,0 looks at the patient from the front."""
    from .options import parse_vector
    from .progress import Progress
    from .volume import render_volume

    resolution = _dpi(dpi)
    voxel_size = None if spacing is None else parse_vector(spacing, 3, "--spacing")
    budget = _max_memory(max_memory)
    vector_options = _output_kind(output, options)
    with Progress(False if quiet else None) as progress, _volume_warnings_to(progress):
        result = render_volume(volume, style_name, dpi=resolution, shape=_shape(shape),
                               dtype=dtype, endian=endian, spacing=voxel_size, series=series,
                               progress=progress, max_memory=budget, downsample=downsample,
                               vector=vector_options is not None, **_overrides(options))
    _save(result, output, resolution, vector_options)
    click.echo(str(output))


ANIMATE_EXAMPLES = """Examples:

\b
  stipple animate bunny.ply -o turn.mp4 --frames 120 --fps 30
  stipple animate bunny.ply -o sweep.gif --orbit 90 --elevation-to 40 --size 400x300
  stipple animate ct.nrrd -o ct.webm --range 600: --light-follows object
  stipple animate bunny.ply -o frames/ --path camera.toml --workers 2 --depth

""" + EXIT_CODES_HELP


@app.command("animate", cls=GroupedCommand, epilog=ANIMATE_EXAMPLES, groups=(
    ("Input", ("shape", "dtype", "endian", "spacing", "series", "max_memory", "downsample")),
    ("Motion", tuple(animation_fields())),
    ("Range (volumes): which values are drawn, and how", tuple(volume_fields())),
    ("Camera: the first frame's", CAMERA_GROUP),
    ("Look", LOOK_GROUP),
    ("Output", ("output", "workers", "ray_address", "gpus_per_worker", "depth", "dpi",
                "transparent", "quiet", "help"))))
@click.argument("source", metavar="INPUT", type=click.Path(path_type=Path))
@click.option("-o", "--output", required=True, metavar="PATH",
              help="the animation: .mp4 (H.264), .webm (VP9), .gif (looping), or a folder "
                   "for PNG frames 0000.png, 0001.png, ...")
@click.option("--style", "style_name", default=None, metavar="NAME|FILE",
              help=f"preset ({', '.join(preset_names())}) or a .toml/.json style file "
                   "[default: stipple]")
@click.option("--dpi", default=None, metavar="DPI",
              help="stored in PNG frames, and turns mm lengths into pixels")
@click.option("--workers", default=None, metavar="N",
              help="processes drawing frames, each with its own OpenGL context; the frames "
                   "are the same for any N [default: 1; with --ray one per CPU of the "
                   "cluster, or per --gpus-per-worker GPUs]")
@_ray_options
@click.option("--depth", is_flag=True, default=False,
              help="frame folders: also write each frame's depth map (depth/0000.png, 16-bit), "
                   "which stipple metrics coherence reads")
@_quiet_option
@click.option("--max-memory", default=None, metavar="SIZE",
              help="refuse inputs whose headers announce more than SIZE (512M, 4G) to load "
                   "and draw, before reading them [default: 80% of the memory available]")
@click.option("--shape", default=None, metavar="X,Y,Z",
              help="raw files: voxels along x (fastest in the file), y and z")
@click.option("--dtype", default=None, metavar="TYPE",
              help="raw files: voxel type (uint8, int16, uint16, int32, float32, float64, ...)")
@click.option("--endian", default=None, metavar="little|big",
              help="raw files: byte order [default: little]")
@click.option("--spacing", default=None, metavar="X,Y,Z",
              help="voxel size in mm (for .npy and raw; replaces a header's own)")
@click.option("--series", default=None, metavar="UID",
              help="DICOM folders with several series: the SeriesInstanceUID to draw")
@DOWNSAMPLE_OPTION
@_field_options(animation_fields())
@_field_options(volume_fields())
@_field_options(style_fields())
@_field_options(camera_fields(), defaults={"up": "y (z for volumes)"})
def animate_command(source: Path, output: str, style_name: str | None, dpi: str | None,
                    workers: str | None, ray_address: str | None, gpus_per_worker: str | None,
                    depth: bool, quiet: bool, max_memory: str | None,
                    shape: str | None, dtype: str | None, endian: str | None,
                    spacing: str | None, series: str | None, downsample: bool,
                    **options: Any):
    """Animate a mesh or a volume (the kind found from the file's format): a turntable about
    the --up axis (--orbit, --elevation-to, --zoom-to) or a camera path of keyframes (--path),
    written as a video or as PNG frames. Every render and volume flag applies."""
    from .animation import animate, scene_kind
    from .animation.frames import check_workers
    from .cluster import ray_options
    from .options import parse_vector
    from .progress import Progress

    resolution = _dpi(dpi)
    workers_count = check_workers(1 if workers is None else workers)
    on_ray = ray_options(ray_address, gpus_per_worker,
                         None if workers is None else workers_count)
    budget = _max_memory(max_memory)
    given = _overrides(options)
    loading = {"shape": _shape(shape), "dtype": dtype, "spacing": None if spacing is None
               else parse_vector(spacing, 3, "--spacing"), "series": series,
               "downsample": downsample or None}
    if endian is not None:
        if endian not in ("little", "big"):
            raise UsageError(f"--endian must be little or big, got {endian!r}")
        loading["endian"] = endian
    if scene_kind(source) == "mesh":
        for name, value in list(loading.items()) + [(k, given.get(k))
                                                    for k in volume_fields()]:
            if value is not None:
                raise UsageError(f"--{name.replace('_', '-')} applies to volumes; {source} is "
                                 "a mesh")
        loading = {}
    else:
        for name in ("flat", "shading"):
            if name in given:
                raise UsageError(f"--{name} applies to meshes; {source} is a volume")
    with Progress(False if quiet else None) as progress, _volume_warnings_to(progress):
        animation = animate(source, style_name, dpi=resolution, max_memory=budget, **loading,
                            **given)
        animation.save(output, workers=workers_count, depth=depth, progress=progress,
                       ray=on_ray)
    click.echo(str(output))


BATCH_EXAMPLES = """Examples:

\b
  stipple batch scans/ -o drawings/ --style charcoal --size 800x600
  stipple batch a.ply b.stl ct.nrrd -o out/ --format tif --dpi 300 --range 300:
  stipple batch collection.toml -o out/ --workers 2 --resume
  stipple batch scans/ -o out/ --ray auto
  stipple batch scans/ -o out/ --ray head-node:6379 --gpus-per-worker 1

Exit codes: 0 every item drawn (or up to date), 3 some items failed (each is in
OUTDIR/batch.json with its error line), 2 the batch could not start (a bad flag or manifest,
nothing to draw, OUTDIR cannot be written, no OpenGL driver, Ray missing or out of reach),
130 interrupted, 1 internal error."""


@app.command("batch", cls=GroupedCommand, epilog=BATCH_EXAMPLES, groups=(
    ("Input", ("shape", "dtype", "endian", "spacing", "series", "max_memory")),
    ("Workers", ("workers", "ray_address", "gpus_per_worker", "resume")),
    ("Range (volumes): which values are drawn, and how", tuple(volume_fields())),
    ("Camera", CAMERA_GROUP),
    ("Look", LOOK_GROUP),
    ("Output", ("output", "output_format", "dpi", "transparent", "quiet", "help"))))
@click.argument("inputs", metavar="INPUTS...", nargs=-1, required=True,
                type=click.Path(path_type=Path))
@click.option("-o", "--output", "outdir", required=True, type=click.Path(path_type=Path),
              metavar="OUTDIR",
              help="folder for the drawings (made if missing) and batch.json, the report")
@click.option("--format", "output_format", default="png", show_default=True,
              metavar="png|tif|svg|pdf",
              help="the drawings' file format (svg, pdf: the dots as circles, as render writes them)")
@click.option("--style", "style_name", default=None, metavar="NAME|FILE",
              help=f"preset ({', '.join(preset_names())}) or a .toml/.json style file "
                   "[default: stipple]")
@click.option("--dpi", default=None, metavar="DPI",
              help="print resolution: stored in the files, and turns mm lengths into pixels")
@click.option("--workers", default=None, metavar="N",
              help="local processes drawing, each keeping one OpenGL context from item to "
                   "item [default: 1; with --ray one per CPU of the cluster, or per "
                   "--gpus-per-worker GPUs]")
@_ray_options
@click.option("--resume", is_flag=True, default=False,
              help="pass over items whose output exists and is newer than the input")
@_quiet_option
@click.option("--max-memory", default=None, metavar="SIZE",
              help="refuse inputs whose headers announce more than SIZE (512M, 4G) to load "
                   "and draw, before reading them [default: 80% of the memory available]")
@click.option("--shape", default=None, metavar="X,Y,Z",
              help="raw volumes: voxels along x (fastest in the file), y and z; folders are "
                   "searched for .raw and .bin files only when it is given")
@click.option("--dtype", default=None, metavar="TYPE",
              help="raw volumes: voxel type (uint8, int16, uint16, int32, float32, ...)")
@click.option("--endian", default=None, metavar="little|big",
              help="raw volumes: byte order [default: little]")
@click.option("--spacing", default=None, metavar="X,Y,Z",
              help="voxel size in mm (for .npy and raw; replaces a header's own)")
@click.option("--series", default=None, metavar="UID",
              help="DICOM folders with several series: the SeriesInstanceUID to draw")
@_field_options(volume_fields())
@_field_options(style_fields())
@_field_options(camera_fields(), defaults={"up": "y (z for volumes)"})
def batch_command(inputs: tuple[Path, ...], outdir: Path, output_format: str,
                  style_name: str | None, dpi: str | None, workers: str | None,
                  ray_address: str | None, gpus_per_worker: str | None, resume: bool,
                  quiet: bool, max_memory: str | None, **options: Any):
    """Draw many meshes and volumes in one style: INPUTS are files, folders (searched for
    every format render and volume read; a folder of DICOM slices is one volume) and
    manifests (.toml with [[items]] tables, or .csv with a header row) that list inputs,
    output names and options of their own. Every render and volume flag is the default of
    every item (volume flags apply to volumes, --flat and --shading to meshes). One file per
    input is written to OUTDIR (bunny.ply -> OUTDIR/bunny.png), and OUTDIR/batch.json
    reports each item's status, error line and time; a bad item is reported and passed
    over."""
    from .animation.frames import check_workers
    from .batch import BatchFailed, BatchNotStarted, batch
    from .cluster import ray_options

    try:
        workers_count = check_workers(1 if workers is None else workers)
        on_ray = ray_options(ray_address, gpus_per_worker,
                             None if workers is None else workers_count)
    except StippleError as exc:
        raise BatchNotStarted(str(exc)) from None
    from .progress import Progress

    with Progress(False if quiet else None) as progress:
        report = batch(inputs, outdir, style_name, format=output_format,
                       workers=workers_count, resume=resume, ray=on_ray, dpi=dpi,
                       max_memory=max_memory, progress=progress, **options)
    click.echo(str(report.path))
    if report.exit_code:
        raise BatchFailed(report.summary())
    if not quiet:
        click.echo(report.summary(), err=True)


@app.group("metrics")
def metrics_group():
    """Measures of drawings in motion."""


@metrics_group.command("coherence", epilog=EXIT_CODES_HELP)
@click.argument("folder", metavar="FRAMES_DIR", type=click.Path(path_type=Path))
def metrics_coherence_command(folder: Path):
    """Coherence (the fraction of ink pixels that land on ink when moved with the object to
    the next frame, beside its chance level) and flicker (the mean change of the blurred
    picture between frames) of a frame folder written by `stipple animate ... -o FOLDER
    --depth`, as JSON."""
    import json

    from .metrics import folder_metrics

    click.echo(json.dumps(folder_metrics(folder), indent=2))
@app.command("view", epilog=EXIT_CODES_HELP)
@click.argument("model", required=False, type=click.Path(path_type=Path))
@click.option("--port", default=0, show_default=True, type=click.IntRange(0, 65535),
              help="port to listen on; 0 picks a free one")
@click.option("--host", default="127.0.0.1", show_default=True,
              help="address to listen on; anything but loopback lets other machines see the "
                   "model")
@click.option("--no-browser", is_flag=True, help="print the URL without opening a browser")
@click.option("--shape", default=None, metavar="X,Y,Z", help="raw volumes: voxels along x, y, z")
@click.option("--dtype", default=None, metavar="TYPE", help="raw volumes: voxel type")
@click.option("--endian", default="little", show_default=True, metavar="little|big",
              help="raw volumes: byte order")
@click.option("--spacing", default=None, metavar="X,Y,Z",
              help="voxel size in mm (for .npy and raw)")
@click.option("--series", default=None, metavar="UID",
              help="DICOM folders with several series: the SeriesInstanceUID to show")
def view_command(model: Path | None, port: int, host: str, no_browser: bool, shape: str | None,
                 dtype: str | None, endian: str, spacing: str | None, series: str | None):
    """Open the interactive viewer in the browser, with MODEL (a mesh or volume in any format
    `render` and `volume` read) or the built-in bunny. Serves on 127.0.0.1 until Ctrl-C."""
    import warnings

    from .style import parse_vector
    from .viewer.scene import is_mesh_path, load_scene
    from .viewer.server import is_loopback, make_server, serve

    scene = None
    if model is not None:
        volume_options = {}
        if not is_mesh_path(model):
            volume_options = dict(shape=_shape(shape), dtype=dtype, endian=endian,
                                  series=series,
                                  spacing=None if spacing is None
                                  else parse_vector(spacing, 3, "--spacing"))
        with warnings.catch_warnings():
            warnings.simplefilter("always")
            warnings.showwarning = lambda message, *_args, **_kw: click.echo(
                f"warning: {message}", err=True)
            scene = load_scene(model, **volume_options)
    server = make_server(host, port, scene, model.name if model is not None else None)
    if not is_loopback(host):
        click.echo(f"warning: listening on {host}: any machine that reaches it can load the "
                   "viewer and the model", err=True)

    def ready(url: str) -> None:
        click.echo(f"stipple viewer at {url} (Ctrl-C to stop)")
        if not no_browser:
            import webbrowser
            webbrowser.open(url)

    serve(server, ready)
    click.echo("stopped", err=True)


@app.command("demo", epilog=EXIT_CODES_HELP)
@click.option("-o", "--output", "folder", type=click.Path(path_type=Path, file_okay=False),
              default=Path("out"), show_default=True, help="folder for the pictures")
@click.option("--size", default="1600x1200", show_default=True, metavar="WIDTHxHEIGHT")
@_quiet_option
def demo_command(folder: Path, size: str, quiet: bool):
    """Render the built-in samples: the Stanford bunny in every preset style, as an SVG for
    plotters (bunny-stipple.svg) and as a turntable GIF (a quarter of --size), the stent CT as
    an iso surface and by direct volume rendering, and the skull CT as an iso surface."""
    from .demo import run_demo

    for path in run_demo(folder, size, progress=False if quiet else None):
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
              type=click.Choice(CASES + EXTRA_CASES + ("all",)),
              help="the built-in bunny, a 1.3-million-triangle icosphere, the stent CT "
                   "(iso and dvr), a generated 512^3 16-bit volume, or all of these; animate: "
                   "a 120-frame bunny turntable to MP4 and GIF at 800x600 and 1600x1200 with "
                   "one and two workers (--size and --repeat do not apply); svg: the bunny "
                   "written as SVG, plot-ordered SVG and PDF against PNG; plot: the pen-up "
                   "travel of --plot-order and --plot-two-opt against tile order (--repeat "
                   "does not apply); scale: a "
                   "10.5-million-triangle mesh from arrays and a 1024x1024x512 16-bit volume, "
                   "first and later frames and peak memory (--repeat does not apply); scale50: "
                   "the mesh at 52 million triangles")
@_quiet_option
def bench_command(repeat: int, size: str, output: Path | None, case: str, quiet: bool):
    """Time the render modes (JSON with medians, spreads and ratios)."""
    import json

    from .bench import run_bench
    from .image import write_atomically

    cases = CASES if case == "all" else (case,)
    report = run_bench(repeat=repeat, size=size, progress=False if quiet else None,
                       cases=cases)
    text = json.dumps(report, indent=2)
    if output is not None:
        write_atomically(output, (text + "\n").encode())
    click.echo(text)


def main(argv: list[str] | None = None) -> int:
    try:
        app.main(args=argv, prog_name="stipple", standalone_mode=False)
    except click.exceptions.Exit as exc:
        return exc.exit_code
    except click.exceptions.Abort:  # click's name for a KeyboardInterrupt (Ctrl-C) inside it
        click.echo("error: interrupted", err=True)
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

"""What a batch draws: its items, gathered from files, folders and manifests, each with the name
of its output under OUTDIR and the options it sets for itself.

- A file is one item (a mesh or a volume by its format; a missing one too, which then fails).
- A folder is searched, depth first in name order, for files of the formats ``stipple.io``
  reads; a folder holding DICOM slices is one volume, and is not searched further. Headerless
  raw volumes (``.raw``, ``.bin``) are taken only when ``--shape`` says how to read them.
  Hidden files and folders (a leading dot) are passed over.
- A manifest, ``.toml`` (``[[items]]`` tables) or ``.csv`` (a header row), lists inputs
  (relative to the manifest's folder), output names and per-item options: any Style, Camera
  or VolumeOptions field, ``style``, ``dpi`` and the raw-volume keys ``shape``, ``dtype``,
  ``endian``, ``spacing``, ``series``.

Outputs are named after their inputs: ``bunny.ply`` draws ``bunny.png``; an input found in a
folder keeps its place below that folder (``scans/a/b.stl`` searched from ``scans`` draws
``a/b.png``). Where two inputs would write one name (``a.ply`` and ``a.obj``), each keeps its
whole file name (``a.ply.png``, ``a.obj.png``).
"""

from __future__ import annotations

import csv
import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath
from typing import Any

from ..camera import camera_fields
from ..errors import UsageError
from ..io import formats
from ..style import style_fields
from ..volume.options import volume_fields

MANIFEST_SUFFIXES = (".toml", ".csv")
VOLUME_LOADING = ("shape", "dtype", "endian", "spacing", "series")
# keys of a manifest item beside the option fields
ITEM_KEYS = ("input", "output", "style", "dpi") + VOLUME_LOADING
# a manifest's spelling of a field where it differs from the field's name (as the flag)
KEY_ALIASES = {"range": "ranges"}
# suffixes a manifest may give an output name, choosing its format
OUTPUT_SUFFIXES = (".png", ".tif", ".tiff", ".svg", ".pdf")


@dataclass(frozen=True)
class BatchItem:
    """One input to draw: where it is, the name of its output below OUTDIR without the
    suffix (or with one, where a manifest names it), its kind, and its own options."""

    input: Path
    name: str                       # relative to OUTDIR, POSIX separators
    kind: str                       # "mesh" or "volume"
    options: dict[str, Any] = field(default_factory=dict)
    named: bool = False             # the manifest named the output (no renaming on clashes)


def input_kind(path: Path) -> str:
    """``mesh`` or ``volume``, from the path's format, without reading it."""
    if formats.by_extension(path, "mesh") is not None:
        return "mesh"
    return "volume"


def stem(path: Path) -> str:
    """The input's name without its format's extension (``ct.nii.gz`` -> ``ct``)."""
    name = path.name
    lower = name.lower()
    known = [e for kind in ("mesh", "volume") for e in formats.extensions(kind) if e]
    matches = [e for e in known if lower.endswith(e) and len(e) < len(name)]
    if matches:
        return name[:-len(max(matches, key=len))]
    return path.stem or name


def is_dicom_folder(folder: Path) -> bool:
    """Whether ``folder`` holds DICOM slices itself: files named .dcm/.dicom, or an
    extension-less file with DICOM's marker (scanners write slices with no extension)."""
    dicom = formats.by_extension(Path("x.dcm"), "volume")
    try:
        entries = sorted(e for e in folder.iterdir() if not e.name.startswith("."))
    except OSError:
        return False
    looked = 0
    for entry in entries:
        if not entry.is_file():
            continue
        if entry.suffix.lower() in dicom.extensions:
            return True
        if entry.suffix == "" and looked < 4:
            looked += 1
            try:
                with entry.open("rb") as stream:
                    if dicom.magic(stream.read(132)):
                        return True
            except OSError:
                continue
    return False


def _wanted(path: Path, raw: bool) -> bool:
    if formats.by_extension(path, "mesh") is not None:
        return True
    reader = formats.by_extension(path, "volume")
    if reader is None or "DICOM" in reader.name:  # DICOM slices: their folder is the item
        return False
    return raw or reader.own_grid


def search_folder(root: Path, raw: bool = False) -> list[tuple[Path, str]]:
    """(input, output name) of every mesh and volume below ``root``, in name order."""
    found: list[tuple[Path, str]] = []

    def walk(folder: Path) -> None:
        try:
            entries = sorted(folder.iterdir(), key=lambda e: e.name)
        except OSError as exc:
            raise UsageError(f"cannot search {folder}: {exc.strerror}") from None
        for entry in entries:
            if entry.name.startswith("."):
                continue
            relative = entry.relative_to(root)
            if entry.is_dir():
                if is_dicom_folder(entry):
                    found.append((entry, relative.as_posix()))
                else:
                    walk(entry)
            elif entry.is_file() and _wanted(entry, raw):
                found.append((entry, (relative.parent / stem(entry)).as_posix()))

    if is_dicom_folder(root):
        return [(root, root.name or "volume")]
    walk(root)
    return found


# -- manifests ---------------------------------------------------------------------------------

def option_keys() -> dict[str, str]:
    """A manifest key (field name, or as the flag is spelled) -> the option it sets."""
    keys = {}
    for name in list(style_fields()) + list(camera_fields()) + list(volume_fields()):
        keys[name] = name
        keys[name.replace("_", "-")] = name
    for alias, name in KEY_ALIASES.items():
        keys[alias] = name
    for name in ITEM_KEYS:
        keys[name] = name
    return keys


_TRUE, _FALSE = ("true", "yes", "on", "1"), ("false", "no", "off", "0")


def _csv_value(name: str, text: str, where: str) -> Any:
    """A CSV cell as the option's parser takes it: booleans from true/false, several ranges
    separated by spaces or semicolons; everything else as the text a flag would be given."""
    fields = {**style_fields(), **camera_fields(), **volume_fields()}
    f = fields.get(name)
    if f is not None and f.metadata.get("negatable"):
        lowered = text.strip().lower()
        if lowered in _TRUE or lowered in _FALSE:
            return lowered in _TRUE
        raise UsageError(f"{where}: {name} must be true or false, got {text!r}")
    if name == "ranges":
        return tuple(t for t in text.replace(";", " ").split() if t)
    return text.strip()


def _manifest_item(raw: dict[str, Any], base: Path, where: str,
                   keys: dict[str, str], from_csv: bool) -> BatchItem:
    options: dict[str, Any] = {}
    for key, value in raw.items():
        name = keys.get(str(key).strip().lower())
        if name is None:
            raise UsageError(f"{where}: unknown key {key!r} (a Style, Camera or volume option, "
                             "or input, output, style, dpi, shape, dtype, endian, spacing, "
                             "series)")
        if from_csv:
            if value is None or str(value).strip() == "":
                continue  # an empty cell: not set for this item
            value = _csv_value(name, str(value), where)
        options[name] = value
    source = options.pop("input", None)
    if not isinstance(source, str) or not source.strip():
        raise UsageError(f"{where}: no input (each item needs input = \"path\")")
    path = Path(source.strip()).expanduser()
    if not path.is_absolute():
        path = base / path
    output = options.pop("output", None)
    if output is None:
        return BatchItem(path, stem(path), input_kind(path), options)
    if not isinstance(output, str) or not output.strip():
        raise UsageError(f"{where}: output must be a file name, got {output!r}")
    name = PurePosixPath(output.strip().replace(os.sep, "/"))
    if name.is_absolute() or ".." in name.parts or not name.parts:
        raise UsageError(f"{where}: output {output!r} must be a name below the output folder")
    return BatchItem(path, name.as_posix(), input_kind(path), options, named=True)


def read_manifest(path: Path) -> list[BatchItem]:
    """The items a TOML or CSV manifest lists (see the module's docstring)."""
    try:
        text = path.read_bytes().decode("utf-8-sig")
    except FileNotFoundError:
        raise UsageError(f"manifest not found: {path}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise UsageError(f"cannot read manifest {path}: {getattr(exc, 'strerror', None) or exc}"
                         ) from None
    keys = option_keys()
    base = path.parent
    if path.suffix.lower() == ".csv":
        rows = list(csv.DictReader(text.splitlines()))
        if not rows:
            raise UsageError(f"{path}: a CSV manifest needs a header row and one row per item")
        if None in rows[0] or "input" not in {str(k).strip().lower() for k in rows[0]}:
            raise UsageError(f"{path}: the header row must name an input column")
        items = []
        for number, row in enumerate(rows, start=2):
            if None in row:
                raise UsageError(f"{path} line {number}: more cells than the header has")
            items.append(_manifest_item(row, base, f"{path} line {number}", keys, True))
        return items
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise UsageError(f"malformed manifest {path}: {str(exc).splitlines()[0]}") from None
    unknown = sorted(set(data) - {"items"})
    if unknown:
        raise UsageError(f"{path}: unknown table {unknown[0]!r} (a manifest lists [[items]])")
    entries = data.get("items")
    if not isinstance(entries, list) or not entries or not all(
            isinstance(e, dict) for e in entries):
        raise UsageError(f"{path}: a TOML manifest lists its inputs as [[items]] tables")
    return [_manifest_item(entry, base, f"{path} item {number}", keys, False)
            for number, entry in enumerate(entries, start=1)]


# -- everything given --------------------------------------------------------------------------

def gather_items(inputs: list[Path], *, raw: bool = False,
                 warn=None) -> list[BatchItem]:
    """The items of INPUTS..., in order: files, folders searched, manifests read. ``raw``:
    folders also yield headerless raw volumes (``--shape`` is given); ``warn`` is told of a
    folder that holds nothing to draw."""
    items: list[BatchItem] = []
    for given in inputs:
        path = Path(given)
        if path.suffix.lower() in MANIFEST_SUFFIXES and not path.is_dir():
            items.extend(read_manifest(path))
        elif path.is_dir() and input_kind(path) == "volume":
            found = search_folder(path, raw)
            if not found and warn is not None:
                warn(f"warning: {path} holds no mesh or volume files")
            items.extend(BatchItem(p, name, "volume" if p.is_dir() else input_kind(p))
                         for p, name in found)
        else:
            items.append(BatchItem(path, stem(path), input_kind(path)))
    return items


def output_names(items: list[BatchItem], suffix: str) -> list[str]:
    """Each item's output file below OUTDIR: its name plus ``suffix`` (a manifest's own
    suffix kept); where inputs clash, each keeps its whole file name. Two items still
    writing one file (the same input twice, or a manifest naming one output twice) is a
    usage error."""
    def with_suffix(item: BatchItem) -> str:
        if item.named and PurePosixPath(item.name).suffix.lower() in OUTPUT_SUFFIXES:
            return item.name
        return item.name + suffix

    first = [with_suffix(item) for item in items]
    counts: dict[str, int] = {}
    for name in first:
        counts[name.lower()] = counts.get(name.lower(), 0) + 1
    names = []
    for item, name in zip(items, first):
        if counts[name.lower()] > 1 and not item.named:
            parent = PurePosixPath(item.name).parent
            name = (parent / item.input.name).as_posix() + suffix
        names.append(name)
    owner: dict[str, BatchItem] = {}
    for item, name, wanted in zip(items, names, first):
        if name.lower() in owner:
            raise UsageError(f"two items would write {wanted}: {owner[name.lower()].input} and "
                             f"{item.input} (list them in a manifest with an output name each)")
        owner[name.lower()] = item
    return names

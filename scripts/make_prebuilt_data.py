"""Write the data stipple ships prebuilt because making it takes longer than a render: the
default round-dot point set (blue, seed 0) and the tone calibrations of blue and white, into
src/stipple/data. The files are exactly what stipple would cache on first use; run this after
changing pointset.py or calibration.py (their VERSION numbers name the files)."""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from stipple import calibration, pointset

DATA = Path(__file__).resolve().parent.parent / "src" / "stipple" / "data"


def main(argv: list[str]) -> None:
    """``--calibration``: keep the shipped point set (its VERSION unchanged) and measure the
    calibrations again, after a change to the dot passes."""
    calibration_only = "--calibration" in argv
    for old in list(DATA.glob("calibration-*.npy")):
        old.unlink()
    if not calibration_only:
        for old in DATA.glob("pointset-*"):
            old.unlink()
    for kind in pointset.KINDS:
        if not calibration_only:
            start = time.perf_counter()
            points, ranks = pointset.generate(kind, 0)
            if kind == "blue":  # white sets take a fraction of a second: made on first use
                pointset.save(DATA / pointset._file_name(kind, 0), points, ranks)
            print(f"{kind} point set: {time.perf_counter() - start:.1f} s", file=sys.stderr)
            pointset.point_set.cache_clear()
            pointset.point_texels.cache_clear()
        for size in calibration.SIZES:
            start = time.perf_counter()
            table = calibration.calibrate(kind, 0, size)
            np.save(DATA / calibration._file_name(kind, 0, size), table)
            print(f"  calibration for {size:g}-pixel dots: {time.perf_counter() - start:.1f} s",
                  file=sys.stderr)


if __name__ == "__main__":
    main(sys.argv[1:])

"""Write the README's animation speed table from the committed bench JSON.

    stipple bench --case animate -o docs/bench/animate.json
    python docs/make_animation_table.py

The table goes between the ``<!-- animate-bench -->`` markers in README.md; nothing in it is
typed by hand.
"""

import json
import re
from pathlib import Path

ROOT = Path(__file__).parent.parent
BENCH = ROOT / "docs" / "bench" / "animate.json"
README = ROOT / "README.md"
MARKERS = re.compile(r"(<!-- animate-bench -->\n).*?(<!-- /animate-bench -->)", re.S)


def table(report: dict) -> str:
    case = next(c for c in report["cases"] if "runs" in c)
    lines = [
        f"Measured with `stipple bench --case animate` on {report['renderer']}, OpenGL "
        f"{report['gl_version']}: {case['animation']}.",
        "",
        "| size | output | workers | fps | wall s | render s | read-back s | encode s "
        "| run / frame times |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for run in case["runs"]:
        lines.append(
            f"| {run['size']} | {run['format']} | {run['workers']} | {run['fps']:.1f} "
            f"| {run['wall_s']:.2f} | {run['render_s']:.2f} | {run['readback_s']:.2f} "
            f"| {run['encode_s']:.2f} | {run['run_over_frame_times']:.2f} |")
    return "\n".join(lines) + "\n"


def main() -> None:
    report = json.loads(BENCH.read_text())
    text = README.read_text()
    if not MARKERS.search(text):
        raise SystemExit("README.md has no <!-- animate-bench --> markers")
    README.write_text(MARKERS.sub(lambda m: m.group(1) + table(report) + m.group(2), text))
    print(README)


if __name__ == "__main__":
    main()

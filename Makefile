# Two entry points: `make demo` and `make test`. Both set up everything on a fresh Debian
# machine first: the system libraries for headless OpenGL, a virtual environment, the package.
# `make quality` renders, measures and writes docs/quality.md (with the `docs` extra).

PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
DOCS_STAMP := $(VENV)/.docs-installed
DEB_PACKAGES := libegl1 libgl1 libegl-mesa0 libgl1-mesa-dri
# The tests also validate every shader as GLSL ES 3.00 (WebGL2) with glslangValidator, and
# drive the viewer in Debian's headless Chromium (WebGL2 on llvmpipe).
TEST_DEB_PACKAGES := glslang-tools chromium
# The viewer (web/) is built with Node: Debian's when the machine has none.
NODE_DEB_PACKAGES := nodejs npm
WEB := web
NODE_STAMP := $(WEB)/node_modules/.installed

.PHONY: demo test bench bench-viewer quality system test-tools venv viewer node clean

demo: $(STAMP) viewer
	$(BIN)/stipple demo -o out

test: $(STAMP) test-tools viewer
	$(BIN)/python -m pytest

bench: $(STAMP)
	$(BIN)/stipple bench

# Frame times of the viewer in headless Chromium (docs/viewer-bench.json, the README's table).
bench-viewer: $(STAMP) test-tools viewer
	$(BIN)/python benchmarks/viewer_frames.py -o docs/viewer-bench.json

# The dot-quality report (docs/quality.md, docs/quality.json, docs/images/quality/): renders
# and measures every dot mode beside Bayer and Floyd-Steinberg halftones; matplotlib draws the
# plots, so it needs the `docs` extra.
quality: $(DOCS_STAMP)
	$(BIN)/python docs/make_quality_report.py

$(DOCS_STAMP): $(STAMP)
	$(BIN)/python -m pip install -q -c constraints.txt -e '.[test,docs]'
	touch $(DOCS_STAMP)

# Debian packages, installed only when missing (needs root or sudo): Mesa's EGL and llvmpipe,
# and venv support where Debian's own Python lacks it.
system:
	@sh scripts/apt-install-missing $(DEB_PACKAGES)
	@$(PYTHON) -c "import ensurepip, venv" 2>/dev/null || sh scripts/apt-install-missing python3-venv

test-tools:
	@sh scripts/apt-install-missing $(TEST_DEB_PACKAGES)

node:
	@command -v npm >/dev/null 2>&1 || sh scripts/apt-install-missing $(NODE_DEB_PACKAGES)

$(NODE_STAMP): $(WEB)/package.json $(WEB)/package-lock.json | node
	cd $(WEB) && npm ci --no-audit --no-fund
	touch $(NODE_STAMP)

# The viewer, built into the package (src/stipple/viewer/static, ignored by git): Python writes
# the resolved shaders, the field schema, the noise and the bunny first; then type-check and
# bundle. Cheap enough to run every time, so it can never lag behind the shaders or Style.
viewer: $(STAMP) $(NODE_STAMP)
	$(BIN)/python -m stipple.viewer.build $(WEB) > /dev/null
	cd $(WEB) && npx --no-install tsc --noEmit && npx --no-install vite build --logLevel warn

$(STAMP): pyproject.toml constraints.txt | system
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -c constraints.txt -e '.[test]'
	touch $(STAMP)

venv: $(STAMP)

clean:
	rm -rf $(VENV) out tests/output .pytest_cache $(WEB)/node_modules $(WEB)/generated \
		$(WEB)/public/data src/stipple/viewer/static

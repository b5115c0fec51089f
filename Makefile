# Two entry points: `make demo` and `make test`. Both set up everything on a fresh Debian
# machine first: the system libraries for headless OpenGL, a virtual environment, the package.

PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
DEB_PACKAGES := libegl1 libgl1 libegl-mesa0 libgl1-mesa-dri
# The tests also validate every shader as GLSL ES 3.00 (WebGL2) with glslangValidator.
TEST_DEB_PACKAGES := glslang-tools

.PHONY: demo test bench system test-tools venv clean

demo: $(STAMP)
	$(BIN)/stipple demo -o out

test: $(STAMP) test-tools
	$(BIN)/python -m pytest

bench: $(STAMP)
	$(BIN)/stipple bench

# Debian packages, installed only when missing (needs root or sudo): Mesa's EGL and llvmpipe,
# and venv support where Debian's own Python lacks it.
system:
	@sh scripts/apt-install-missing $(DEB_PACKAGES)
	@$(PYTHON) -c "import ensurepip, venv" 2>/dev/null || sh scripts/apt-install-missing python3-venv

test-tools:
	@sh scripts/apt-install-missing $(TEST_DEB_PACKAGES)

$(STAMP): pyproject.toml constraints.txt | system
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -c constraints.txt -e '.[test]'
	touch $(STAMP)

venv: $(STAMP)

clean:
	rm -rf $(VENV) out tests/output .pytest_cache

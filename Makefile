# pendolo: every target builds the virtual environment it needs from nothing.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo test lint bench clean check-node check-browser firmware

# The MicroPython tests run the board's controllers under MicroPython built for WebAssembly:
# they need Node.js (>= 18) and npm; the npm package itself is installed by the tests.
check-node:
	@command -v node >/dev/null 2>&1 && command -v npm >/dev/null 2>&1 || { \
	  echo "make test: Node.js (>= 18) and npm are needed for the MicroPython tests;" \
	       "install them (Debian: apt-get install nodejs npm) and run make test again" >&2; exit 1; }
	@node -e 'process.exit(Number(process.versions.node.split(".")[0]) >= 18 ? 0 : 1)' || { \
	  echo "make test: Node.js >= 18 is needed, found $$(node --version)" >&2; exit 1; }

# The lab's tests drive the page in a real browser: Debian's Chromium, headless.
check-browser:
	@command -v chromium >/dev/null 2>&1 || { \
	  echo "make test: Chromium is needed for the lab's browser tests;" \
	       "install it (Debian: apt-get install chromium) and run make test again" >&2; exit 1; }

$(STAMP): pyproject.toml
	@$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else "pendolo needs Python >= 3.11")'
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	@touch $(STAMP)

demo: $(STAMP)
	mkdir -p out
	$(BIN)/pendolo report -o out/report.html --figures out/figures

test: check-node check-browser $(STAMP)
	$(BIN)/python -m pytest

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/mypy

bench: $(STAMP)
	@for f in benchmarks/bench_*.py; do [ -e "$$f" ] || continue; $(BIN)/python "$$f" || exit 1; done

# The board's image (docs/hardware.md): firmware/ and the board files, compiled with mpy-cross.
firmware: $(STAMP)
	$(BIN)/python -m pendolo.hardware.image out/firmware

clean:
	rm -rf $(VENV) out .pytest_cache .mypy_cache .ruff_cache .hypothesis tools/micropython/node_modules

# The README's two commands: `make run` and `make test`. Each sets up .venv when needed.
PYTHON ?= python3.12
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: run test lint bench setup syslibs chromium clean

$(BIN)/python:
	@command -v $(PYTHON) >/dev/null || { echo "need $(PYTHON) (Drake 1.58 has no wheel for older Pythons)" >&2; exit 1; }
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/pip install --quiet -e '.[test]'
	@touch $(STAMP)

syslibs:
	@scripts/check-system-libs

setup: syslibs $(STAMP)

run: setup
	$(BIN)/iropro gui

# The browser tests drive Debian's chromium (never `playwright install`).
chromium:
	@test -x /usr/bin/chromium || apt-get install -y chromium

# Two pytest workers, one per core; the shared workcell's tests stay on one (conftest.py).
test: setup chromium
	$(BIN)/ruff check iropro_drake tests bench
	$(BIN)/python -m pytest -q -n 2 --dist loadgroup

lint: setup
	$(BIN)/ruff check iropro_drake tests bench
	$(BIN)/ruff format --check iropro_drake tests bench

bench: setup
	@# Open3D (the reference pipeline of bench/perception.py) needs Debian's libusb-1.0-0.
	@dpkg-query -W -f='$${Status}' libusb-1.0-0 2>/dev/null | grep -q "install ok installed" || { echo "bench needs libusb-1.0-0: apt-get install -y libusb-1.0-0" >&2; exit 1; }
	$(BIN)/pip install --quiet -e '.[test,bench]'
	for b in bench/*.py; do $(BIN)/python $$b; done

clean:
	rm -rf $(VENV) .pytest_cache

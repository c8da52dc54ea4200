# make demo   build the extension (release) and run the main job on its embedded defaults
# make test   build, then cargo test, pytest and the linters
# make bench  build, then the benchmarks against the peers (needs the [bench] extras)
# make lint   cargo fmt --check, clippy -D warnings, ruff, ruff format --check, stubtest

PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
PY     := $(BIN)/python
export VIRTUAL_ENV := $(abspath $(VENV))
export PATH := $(abspath $(BIN)):$(PATH)

DEPS_STAMP  := $(VENV)/.deps
BENCH_STAMP := $(VENV)/.bench-deps
VIZ_STAMP   := $(VENV)/.viz-deps
BUILD_STAMP := $(VENV)/.build
RUST_SOURCES := $(shell find rust -name '*.rs' -o -name Cargo.toml) Cargo.toml Cargo.lock

.PHONY: demo test bench lint build rust-test py-test clean

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip

$(DEPS_STAMP): $(PY) pyproject.toml constraints.txt
	$(PY) -m pip install -q -c constraints.txt maturin numpy scipy ezc3d pybullet matplotlib \
		tqdm scikit-learn jax pytest hypothesis mypy ruff ray
	touch $@

$(BUILD_STAMP): $(DEPS_STAMP) $(RUST_SOURCES) pyproject.toml
	$(BIN)/maturin develop --release --locked -q
	touch $@

build: $(BUILD_STAMP)

demo: build
	$(PY) -m clothfold demo

rust-test:
	cargo test --locked --release

# The [viz] extra (rerun-sdk, a large wheel) for the recording tests; ffmpeg for the MP4 test
# (without it videos are GIFs and that test is skipped).
$(VIZ_STAMP): $(DEPS_STAMP)
	$(PY) -m pip install -q -c constraints.txt rerun-sdk
	command -v ffmpeg >/dev/null 2>&1 || apt-get install -y -qq ffmpeg >/dev/null 2>&1 \
		|| echo "ffmpeg not installed: videos are written as GIF and the MP4 test is skipped"
	touch $@

py-test: build $(VIZ_STAMP)
	$(PY) -m pytest -q; status=$$?; \
	if [ $$status -eq 5 ]; then echo "pytest collected no tests"; exit 1; fi; exit $$status

lint: build
	cargo fmt --all --check
	cargo clippy --locked --workspace --all-targets --release -- -D warnings
	$(BIN)/ruff check python tests examples benches
	$(BIN)/ruff format --check python tests examples benches
	$(PY) -m mypy.stubtest clothfold._core

test: build rust-test py-test lint

# Open3D's wheel needs Debian's libusb-1.0-0 to import; without it the bench reports Open3D missing.
$(BENCH_STAMP): $(DEPS_STAMP)
	$(PY) -m pip install -q -c constraints.txt open3d small_gicp ikpy mujoco warp-lang newton
	dpkg -s libusb-1.0-0 >/dev/null 2>&1 || apt-get install -y -qq libusb-1.0-0 \
		|| echo "libusb-1.0-0 not installed: Open3D will be reported missing"
	touch $@

bench: build $(BENCH_STAMP)
	cargo bench --locked -p clothfold-core
	$(PY) benches/registration_bench.py
	$(PY) benches/robot_bench.py
	$(PY) benches/robot_accuracy.py
	$(PY) benches/mocap_clean.py
	$(PY) benches/sim_bench.py
	$(PY) benches/pilco_bench.py
	$(PY) benches/shirt_bench.py
	$(PY) benches/towel_bench.py

clean:
	rm -rf $(VENV) target

# The README's two commands: `make demo` runs the main job, `make test` every suite.
# Both set themselves up on a fresh machine (a virtual environment in .venv).

PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.stamp-install
MAPS   := data/maps/.stamp

.PHONY: fly route-table setup test test-python test-firmware firmware firmware-deps sitl firmware-bench fuzz demo maps bench difficulty gp-vs-exact feature-study clean

$(STAMP): companion/pyproject.toml training/pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/pip install --upgrade --quiet pip
	$(VENV)/bin/pip install --quiet -e "companion[dev]" -e "training[dev]"
	touch $@

setup: $(STAMP)

# 120 training and 100 unseen test lakes (disjoint seeds), with a PNG each.
$(MAPS): $(STAMP) training/training/sim/maps.py
	$(PY) -m training generate-maps --out data/maps
	touch $@

maps: $(MAPS)

test: test-firmware test-python

# The import layering first (.importlinter: rooms, no torch in the companion or the simulator,
# no circles), then the suites; hil_tests run the firmware SITL binary, so the firmware is built first.
test-python: setup firmware
	PYTHONPATH=training:companion $(VENV)/bin/lint-imports
	$(PY) -m pytest -q companion/tests training/tests hil_tests

# The firmware core, offline: CMake + GoogleTest (Debian's libgtest-dev), MAVLink headers from mavgen,
# clang's libFuzzer, Debian's Xtensa GCC for the cross-compile, valgrind for the benchmark.
FW_BUILD := build/firmware
FW_DEBS  := cmake ninja-build g++ libgtest-dev valgrind clang-14 libclang-rt-14-dev gcc-xtensa-lx106 picolibc-xtensa-lx106-elf
firmware-deps:
	tools/ensure_debs.sh $(FW_DEBS)

firmware: setup firmware-deps
	cmake -S firmware -B $(FW_BUILD) -G Ninja -DASV_PYTHON=$(abspath $(PY)) -DASV_REQUIRE_TESTS=ON > /dev/null
	cmake --build $(FW_BUILD)

# Every parser fuzzed for 1,000,000 executions under ASan + UBSan.
fuzz: firmware
	tools/fuzz.sh 1000000

firmware-bench: firmware
	tools/firmware_bench.sh

test-firmware: firmware
	ctest --test-dir $(FW_BUILD) --output-on-failure -j2
	firmware/xtensa/build.sh build/xtensa $(FW_BUILD)/mavlink | tail -1
	tools/fuzz.sh 20000

# Just the firmware SITL (what the demo needs): CMake, Ninja and a C++ compiler.
sitl: setup
	tools/ensure_debs.sh cmake ninja-build g++
	cmake -S firmware -B $(FW_BUILD) -G Ninja -DASV_PYTHON=$(abspath $(PY)) > /dev/null
	cmake --build $(FW_BUILD) --target asv_sitl

# The whole stack on an unseen simulated lake: firmware SITL + simulated boat + `companion run
# --mission missions/demo.yaml` with the shipped policy (exit 1 = the mission failed, still a demo);
# then the simulator's picture of two baseline controllers on the same lakes.
DEMO_FLIGHT := --mission missions/demo.yaml --lake data/maps/test/lake_900016.npz --start 21.74 35.17 --heading 144.7
demo: setup $(MAPS) sitl
	$(PY) hil_tests/fly.py $(DEMO_FLIGHT); test $$? -le 1
	$(PY) -m training demo --maps data/maps/test --out runs/demo

# Rehearse a mission file on a map through the firmware SITL and the real companion (docs/field.md):
#   make fly MISSION=missions/demo.yaml LAKE=data/maps/test/lake_900016.npz START="21.74 35.17" HEADING=144.7
fly: setup sitl
	@test -n "$(MISSION)" -a -n "$(LAKE)" -a -n "$(START)" || { echo 'make fly: give MISSION=file.yaml LAKE=map.npz START="X Y" [HEADING=deg]'; exit 2; }
	$(PY) hil_tests/fly.py --mission $(MISSION) --lake $(LAKE) --start $(START) --heading $(or $(HEADING),0)

bench: setup $(MAPS)
	$(PY) -m training bench --json training/results/bench.json

difficulty: setup $(MAPS)
	$(PY) -m training difficulty --maps data/maps/test --episodes 1000 --json training/results/difficulty_test_maps.json

gp-vs-exact: setup $(MAPS)
	$(PY) -m training gp-vs-exact --maps data/maps/test --trajectories 10 --plot training/results/gp_vs_exact.png --json training/results/gp_vs_exact.json

# The belief feature study (docs/training.md "The belief's features"): every setting's probe
# gradients against the true ones, on the same readings, under a trained policy's driving and a
# scripted weave, on the validation lakes; one table.
FS_OUT := training/results/belief_features
# today's BeliefConfig defaults, spelled out (a policy's own belief is the base each setting overrides)
FS_DEFAULT := --belief default:lengthscale_m=1,reference=mean,extrapolation_step_m=1.5,extrapolation_baseline_m=0.3
FS_SETTINGS := --baselines 0 \
	--belief l3_mean:reference=mean --belief l2:lengthscale_m=2 --belief l1.5:lengthscale_m=1.5 \
	--belief l1:lengthscale_m=1 --belief l0.75:lengthscale_m=0.75 --belief l0.5:lengthscale_m=0.5 \
	--belief l1_mean:lengthscale_m=1,reference=mean --belief l1_noextrap:lengthscale_m=1,extrapolation=false \
	--belief l1_ds1:lengthscale_m=1,extrapolation_step_m=1 --belief l1_ds3:lengthscale_m=1,extrapolation_step_m=3 \
	--belief l1_p1_ds1:lengthscale_m=1,extrapolation_step_m=1,probe_m=1 --belief l1_p3_ds3:lengthscale_m=1,extrapolation_step_m=3,probe_m=3 \
	--belief l1_cell0.5:lengthscale_m=1,cell_size_m=0.5 --belief l1_alpha0.9:lengthscale_m=1,extrapolation_confidence=0.9 \
	--belief l1_base1:lengthscale_m=1,extrapolation_baseline_m=1 --belief l1_sigma0.05:lengthscale_m=1,sigma_sbes_m=0.05 \
	$(FS_DEFAULT)
# ... and under the shipped policy in its own (deployment) world on the unseen lakes, as flown and with 5 cm of GNSS noise
FS_SHIPPED := --baselines 0 \
	--belief l1_mean:lengthscale_m=1,reference=mean --belief l1_mean_base0.5:lengthscale_m=1,reference=mean,extrapolation_baseline_m=0.5 \
	--belief l1_mean_ds1_base0.3:lengthscale_m=1,reference=mean,extrapolation_step_m=1,extrapolation_baseline_m=0.3 \
	$(FS_DEFAULT)
feature-study: setup $(MAPS)
	$(PY) -m training probe-error --policy models/gp_seed0.onnx --maps data/maps/val --boats 100 --steps 400 $(FS_SETTINGS) --json $(FS_OUT)/policy_val.json
	$(PY) -m training probe-error --policy models/gp_seed0.onnx --maps data/maps/val --boats 100 --steps 400 --driver weave $(FS_SETTINGS) --json $(FS_OUT)/weave_val.json
	$(PY) tools/feature_table.py $(FS_OUT)/policy_val.json $(FS_OUT)/weave_val.json > $(FS_OUT)/table.md
	$(PY) -m training probe-error --policy models/default.onnx --maps data/maps/test --boats 100 --steps 400 $(FS_SHIPPED) --json $(FS_OUT)/shipped_policy_test.json
	$(PY) -m training probe-error --policy models/default.onnx --maps data/maps/test --boats 100 --steps 400 $(FS_SHIPPED) --set randomization.gnss_noise_m=0.05 --json $(FS_OUT)/shipped_policy_test_gnss5cm.json
	$(PY) tools/feature_table.py $(FS_OUT)/shipped_policy_test.json $(FS_OUT)/shipped_policy_test_gnss5cm.json > $(FS_OUT)/table_shipped.md

# The route planner's table (docs/training.md "Routes on a prior map"): the shipped policy on the
# unseen lakes, deployment world, 80 s, 1,000 paired episodes per prior chart, then the paired comparison.
ROUTE_OUT := training/results/route
ROUTE_PRIORS := none true surveys:1 surveys:3 surveys:5
route-table: setup $(MAPS)
	for prior in $(ROUTE_PRIORS); do \
	  $(PY) -m training evaluate --policy models/default.onnx --maps data/maps/test --episodes 1000 --randomization deployment \
	    --set mixer.slew_per_s=4 --paired --prior $$prior --json $(ROUTE_OUT)/prior_$$(echo $$prior | tr -d :).json || exit 1; \
	done
	$(PY) -m training compare $(foreach p,$(ROUTE_PRIORS),$(ROUTE_OUT)/prior_$(subst :,,$(p)).json) --json $(ROUTE_OUT)/compare.json --md $(ROUTE_OUT)/compare.md

clean:
	rm -rf runs build

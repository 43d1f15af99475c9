# The two commands of the README:
#   make campaign   runs the verification campaign (installs what it needs the first time)
#   make test       runs the test suite (likewise)
# Everything else here is how they get there.

SHELL := /bin/bash
VENV ?= .venv
PY := $(VENV)/bin/python
# The set-up's route (README, Install): debian, Debian 12's packages as root (the default where apt, root and
# Debian 12 are); pip, PyPI's wheels in a venv on Python 3.12 or newer, without root (the default elsewhere).
STACK ?= $(shell if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null && grep -qs '^12' /etc/debian_version; \
                 then echo debian; else echo pip; fi)
ifeq ($(filter $(STACK),debian pip),)
$(error STACK must be debian or pip, got '$(STACK)')
endif
SETUP := $(if $(filter pip,$(STACK)),.ci/setup-pip,.ci/setup)
STAMP := $(VENV)/.installed-$(STACK)
CAMPAIGN ?= verify/campaigns/paper.toml
ARGS ?=

.PHONY: campaign quick test test-debian13 test-pip test-stacks benchmark benchmark-exudyn setup clean-cache

campaign: $(STAMP)
	$(PY) -m verify campaign $(CAMPAIGN) $(ARGS)

quick: $(STAMP)
	$(PY) -m verify campaign $(CAMPAIGN) --quick $(ARGS)

# The suite on TEST_WORKERS pytest-xdist workers, each test module (and the tests that share a campaign
# fixture) on one of them (tests/conftest.py); TEST_WORKERS=0 runs it in this process.
TEST_WORKERS ?= 2
XDIST := -n $(TEST_WORKERS) --dist loadgroup
test: $(STAMP)
	$(PY) -m pytest $(XDIST) $(ARGS)

# The same suite on Debian 13 (dolfinx 0.9, numpy 2, Python 3.13) in a chroot that .ci/debian13 builds
# once outside the repository (/var/cache/boomcheck/debian13), with its own venv; as root.
test-debian13:
	bash .ci/debian13 $(XDIST) $(ARGS)

# The same suite on the pip route (dolfinx 0.11 from PyPI) in its own venv beside .venv, with its own meshes
# (its gmsh is another version).
test-pip:
	BOOMCHECK_MESH_CACHE=$(CURDIR)/meshes/cache/pip $(MAKE) test STACK=pip VENV=.venv-pip

# The three stacks' static tables number by number (tests/test_stacks.py), once each has been set up.
STACKS ?= debian12,debian13,pip
test-stacks: $(STAMP)
	BOOMCHECK_STACKS=$(STACKS) $(PY) -m pytest -q -s tests/test_stacks.py

# docs/performance.md: the solver timed here and every campaign report under reports/ (verify/performance.py)
benchmark: $(STAMP)
	$(PY) -m verify performance $(ARGS)

# Our solver against Exudyn 1.13.6 (verify/exudyn_models.py), whole processes in turn. Installs exudyn into
# the venv the first time, with numpy pinned at the version there (Debian's: dolfinx is built against it).
benchmark-exudyn: $(STAMP)
	$(PY) -c 'import exudyn' 2>/dev/null || $(PY) -m pip install "exudyn==1.13.6" \
		"numpy==$$($(PY) -c 'import numpy; print(numpy.__version__)')"
	$(PY) -m verify benchmark --exudyn $(ARGS)

setup: $(STAMP)

# debian: Debian's FEniCSx stack for Debian's /usr/bin/python3, then a venv that sees it (--system-site-packages)
# and pip packages with Debian's numpy pinned (dolfinx is built against it). pip: .ci/setup-pip.
$(STAMP): pyproject.toml $(SETUP) .ci/boomcheck-venv.pth
	bash $(SETUP) $(VENV)
	touch $@

clean-cache:
	rm -rf reports/cache meshes/cache

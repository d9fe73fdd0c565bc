# ersfd-rig: `make test` sets everything up (scripts/bootstrap.sh) and runs all of tests/.
# PYTEST_ARGS passes extra options, e.g. make test PYTEST_ARGS="-k interfaces -x". The run ends
# with its 25 slowest tests, so a CI log says where the suite's time goes.
# `make run` is the main job: the Table 1 run-up through the first critical speed over ROS 2,
# recorded to recordings/ (RUN_ARGS passes options, e.g. make run RUN_ARGS="--damper sfd").
SHELL := /bin/bash
PYTEST_ARGS ?=
RUN_ARGS ?=

.PHONY: bootstrap test run

bootstrap:
	scripts/bootstrap.sh

test: bootstrap
	source scripts/env.sh && python -m pytest tests --durations=25 $(PYTEST_ARGS)

run: bootstrap
	source scripts/env.sh && python -m ersfd_rig.cli run-up --output recordings $(RUN_ARGS)

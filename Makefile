# The two commands a fresh machine needs:
#   make demo   installs everything, then runs the main job
#   make test   runs the whole test suite (installing first if needed)
.PHONY: install demo test bench

install:
	./scripts/install.sh

demo: install
	.venv/bin/hrc run

test: install
	./scripts/test.sh

bench: install
	.venv/bin/python -m benchmarks

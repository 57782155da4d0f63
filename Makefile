# The two commands a fresh machine needs:
#   make demo   installs everything, then runs the main job
#   make test   runs the whole test suite (installing first if needed)
.PHONY: install demo test bench

install:
	./scripts/install.sh

demo: install
	.venv/bin/hrc tree run data/trees/eket.yaml --potentials pink_bar=2,yellow_bar=1,purple_top=2,orange_top=1 --faults pink_bar:dropped:human_finish,yellow_bar:dropped:robot_retry,blue_leg:missed:robot_retry,purple_top:unreachable:robot_finish

test: install
	./scripts/test.sh

bench: install
	.venv/bin/python -m benchmarks

# The motions a robot really makes (issue 13): reversing, cusps, stopping at
# a pose, a blackout. `make motions` runs every controller on every scenario
# of config/motions/ and writes docs/results/motions.md's table to out/motions/table.md.

.PHONY: motions

motions: deps $(BUILD)/build.ninja
	cmake --build $(BUILD) -j $(JOBS) --target backstep_cli
	@mkdir -p out/motions
	./tools/motions-table.py $(BUILD)/src/backstep --out out/motions | tee out/motions/table.md

# Mutation check (tools/mutation-check.py, docs/mutation.md): hand-made breakages of the core and
# of the sweep engine, each of which a test must catch.
#
#   make mutation   every mutant: a C++ one compiles its one test file against a mutated copy of
#                   include/ and runs its tests, a Python one runs its pytest file against a
#                   mutated copy of the installed package; prints which test caught each and how
#                   long it took (the table of docs/mutation.md); fails if one survives
#
# MUTATION_ARGS: --baseline (run each test unmutated first), or names (substrings) to run only
# those mutants, e.g. MUTATION_ARGS="watchdog odometry". Not part of `make test`: it builds once
# per mutant (see docs/mutation.md for how long and when to run it). Writes build/mutation-check/.

MUTATION_ARGS ?=

.PHONY: mutation

# python: the package the Python mutants copy; sweep-deps: what the sweep tests import.
mutation: deps python sweep-deps
	PY=$(abspath $(PY)) python3 tools/mutation-check.py $(MUTATION_ARGS)

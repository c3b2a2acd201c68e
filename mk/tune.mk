# Offline tuning (bindings/python/backstep/tune/, config/tune/, docs/guide/tuning.md).
#
#   make tune-study   an offline tune (200 trials) against online adaptation, on the benchmark's design and
#                     held-out paths, for the nominal robot and three it was not tuned for
#                     -> out/tune-study/report.md (docs/results/tuning.md); a rerun resumes each study
#
# TUNE_TRIALS=N sets the trials of each tune, TUNE_WORKERS=N the local Dask workers (default: one per core).

TUNE_STUDY_OUT ?= out/tune-study
TUNE_TRIALS ?= 200
TUNE_WORKERS ?=

.PHONY: tune-study

tune-study: python tune-deps sweep-deps
	$(PY) -m backstep.tune.comparison --out $(TUNE_STUDY_OUT) --trials $(TUNE_TRIALS) \
	  $(if $(TUNE_WORKERS),--workers $(TUNE_WORKERS))

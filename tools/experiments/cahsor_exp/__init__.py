"""cahsord closed-loop experiments in hunter-sim (issue 15): runs, recordings, metrics, the
results page. tools/experiments/README.md says how to use it."""

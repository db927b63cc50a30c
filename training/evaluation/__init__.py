"""The evaluation's training-side half: the MuJoCo engine, the reference windows for JFID, the
run driver (process pool, progress, crash-safe outputs) behind ``python -m training.evaluate``."""

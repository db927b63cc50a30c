"""The evaluation protocol, shared by both engines: serve list, judging records, metrics, JFID.

Pure code (no simulation) except :mod:`hb_drake.evaluation.drake_engine`, which plays the
protocol's serves through the Drake rally diagram. The MuJoCo engine and the command-line tools
live in ``training/`` (``python -m training.evaluate``, ``python -m training.report``).
"""

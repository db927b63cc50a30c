"""Benches and rigs that exercise the runtime from outside it: the Drake<->MuJoCo parity
scenarios (``rigs.parity``) and the model-based striker's bench (``rigs.striker_harness``).
They import ``hb_drake``; ``hb_drake`` never imports them."""

"""Policy checkpoints (THE format ``training/`` exports and the Drake policies load) and the
named observation terms both sides build their observation vectors from."""

"""Stage 1 reward terms: small pure functions over batched numpy arrays, composed by config.

Modules: :mod:`.rotations` (batched wxyz quaternion algebra the terms need), :mod:`.kernels`
(exp(-err/sigma)), :mod:`.tracking`, :mod:`.target`, :mod:`.regularization` (the terms) and
:mod:`.composition` (hit windows and the weighted sum).
"""

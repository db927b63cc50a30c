"""Training tasks on the vectorized env (the ``Task`` protocol of ``training.env``)."""

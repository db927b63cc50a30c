"""Physics shared by the Drake runtime and the MuJoCo training env (one function each)."""

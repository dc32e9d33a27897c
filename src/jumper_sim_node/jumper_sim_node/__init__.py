"""jumper_sim_node: the structure simulator (pseudo-rigid 1-DOF model, nonlinear beam model)."""

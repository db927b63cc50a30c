"""Kinematics on the shared Drake plant (whole-body IK for racket poses)."""

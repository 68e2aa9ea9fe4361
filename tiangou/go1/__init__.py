"""The simulated Go1: PyBullet, a gait programme, convex MPC stance forces and Raibert swing legs."""

from tiangou.go1.simulate import Fell, simulate_go1

__all__ = ["Fell", "simulate_go1"]

"""Arm models: the paper's D-H arm (spec, kinematics, URDF, plant) and arms loaded from model files."""

"""A humanoid robot on MuJoCo: the model built from its URDF and its standing posture."""

"""pybullet models of the papers' grippers."""

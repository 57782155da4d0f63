"""The PR2's world in PyBullet: scene, robot, pick-and-place and a simulated human."""

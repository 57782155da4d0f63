"""Camera perception: pure image processing on numpy arrays.

Nothing here imports PyBullet: the simulator (sim/cameras.py) renders
images and hands over arrays plus the camera's intrinsics and pose, so the
same code would run on a real PR2's camera topics.

- :mod:`perception.colours`   the six part colours and their names
- :mod:`perception.histogram` an HSV histogram colour model, trained from labelled samples
- :mod:`perception.training`  counting labelled frames, clean and varied, into a model
- :mod:`perception.augment`   light and noise variation for training and benchmarks
- :mod:`perception.blobs`     largest blob per colour, robot pixels masked out
- :mod:`perception.geometry`  pinhole intrinsics, metric depth, back-projection
- :mod:`perception.locate`    a blob plus depth to a 3D part position
- :mod:`perception.held`      is the part held in the gripper (forearm camera)?
- :mod:`perception.evaluation` detections scored against ground-truth masks
- :mod:`perception.draw`      annotated images for people to look at
- :mod:`perception.imageio`   reading and writing image files with one-line errors
"""

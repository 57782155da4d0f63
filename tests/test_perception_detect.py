"""The detector on real renders: colours, 3D positions, robot masking, noise; the model file."""

from __future__ import annotations

import numpy as np
import pytest

from perception.augment import vary_light
from perception.blobs import BlobDetector
from perception.evaluation import DetectionScore, on_part_fraction, score_frame
from perception.geometry import Intrinsics, back_project, metric_depth, project, transform
from perception.histogram import HsvHistogramModel
from perception.imageio import read_model
from perception.training import train_model
from sim.cameras import FOREARM_CAMERA, HEAD_CAMERA, training_frames
from sim.sensing import Sensing
from sim.world import World

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def world():
    with World.load() as w:
        yield w


@pytest.fixture(scope="module")
def model():
    return read_model()


def test_every_part_is_located_within_2_cm_of_ground_truth_on_a_noisy_head_frame(world, model):
    sensing = Sensing(world, model=model, noise_sigma=8.0, seed=3)
    sightings = sensing.head_view().sightings
    assert set(sightings) == set(world.parts)
    for name, sighting in sightings.items():
        truth = world.part_pose(name)[0]
        error = np.linalg.norm(np.array(sighting.centre) - truth)
        assert error < 0.02, f"{name}: perceived {np.round(sighting.centre, 3)} vs truth {np.round(truth, 3)}"
        assert abs(sighting.support_z - world.scene.table_top_z) < 0.01


def test_robot_pixels_are_never_reported_as_parts(world, model):
    frame = HEAD_CAMERA.at(640, 480).render(world)
    detector = BlobDetector(model)
    unmasked = detector.labels(frame.rgb)
    robot = frame.robot_mask
    # the PR2's own green and blue links really are in the part colours ...
    assert np.count_nonzero(unmasked[robot] > 0) > 200
    # ... and with its self-model mask every blob lies on its own part
    blobs = detector.detect(frame.rgb, robot)
    assert set(blobs) == set(world.parts)
    for name, blob in blobs.items():
        assert on_part_fraction(blob, frame.part_mask(name)) > 0.9, name


def test_precision_and_recall_on_relit_noisy_frames_of_both_cameras(model):
    with World.load(seed=5) as scratch:  # training_frames moves the parts
        frames = list(training_frames(scratch, 8, seed=99, cameras=(HEAD_CAMERA, FOREARM_CAMERA.at(320, 240))))
    rng = np.random.default_rng(11)
    total = DetectionScore()
    detector = BlobDetector(model)
    for frame in frames:
        noisy = vary_light(frame.rgb, rng)
        truth = {name: frame.part_mask(name) & ~frame.robot_mask for name in frame.part_ids}
        total.add(score_frame(detector.detect(noisy, frame.robot_mask), truth))
    assert total.true_positives >= 25
    assert total.precision >= 0.97
    assert total.recall >= 0.95


def test_a_model_trained_without_variation_is_a_spike_that_misses_under_changed_light():
    with World.load(seed=2) as scratch:
        frames = list(training_frames(scratch, 6, seed=1, cameras=(HEAD_CAMERA,)))
        tests = list(training_frames(scratch, 4, seed=50, cameras=(HEAD_CAMERA,)))
    clean = train_model(((f.rgb, f.training_labels()) for f in frames), variations=0)
    clean.smoothing_passes = 0
    varied = train_model(((f.rgb, f.training_labels()) for f in frames), variations=3)
    rng = np.random.default_rng(4)
    scores = {"clean": DetectionScore(), "varied": DetectionScore()}
    for frame in tests:
        dark = vary_light(frame.rgb, rng, strength=1.5)
        truth = {name: frame.part_mask(name) & ~frame.robot_mask for name in frame.part_ids}
        for name, m in (("clean", clean), ("varied", varied)):
            scores[name].add(score_frame(BlobDetector(m).detect(dark, frame.robot_mask), truth))
    assert scores["varied"].recall > scores["clean"].recall
    assert scores["varied"].recall >= 0.9


def test_model_file_round_trip_classifies_identically(tmp_path, world, model):
    path = tmp_path / "model.npz"
    model.save(path)
    again = HsvHistogramModel.load(path)
    frame = HEAD_CAMERA.render(world)
    assert np.array_equal(again.classify(frame.rgb), model.classify(frame.rgb))
    assert not list(tmp_path.glob("*.tmp*"))


def test_depth_back_projection_inverts_projection():
    intrinsics = Intrinsics.from_fov(320, 240, 70.0, near=0.05, far=5.0)
    pose = np.eye(4)
    pose[:3, :3] = [[0, -1, 0], [0, 0, -1], [1, 0, 0]]  # optical z along base x
    pose[:3, 3] = [0.1, 0.0, 1.4]
    point = np.array([0.6, -0.2, 0.7])
    u, v, z = project(point, pose, intrinsics)
    back = transform(back_project(np.array([u]), np.array([v]), np.array([z]), intrinsics), pose)[0]
    assert np.allclose(back, point, atol=1e-9)
    near, far = intrinsics.near, intrinsics.far
    buffer = np.array([0.0, 1.0])
    assert np.allclose(metric_depth(buffer, intrinsics), [near, far])

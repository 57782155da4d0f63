"""The prepared PR2 keeps collision shapes only where the robot can touch something, and all its masses.

No physics: the URDF copy is read as XML.
"""

import xml.etree.ElementTree as ET

from sim import pr2


def _links(path):
    return {link.get("name"): link for link in ET.parse(path).getroot().iter("link")}


def test_only_the_right_arm_and_gripper_keep_collision_shapes():
    """Red if _drop_untouched_collisions drops a touching link's shape, or keeps another's."""
    source, copy = _links(pr2.source_urdf()), _links(pr2.prepared_urdf())
    colliding = {name for name, link in copy.items() if link.find("collision") is not None}
    expected = {name for name, link in source.items()
                if link.find("collision") is not None and name.startswith(pr2.TOUCHING_LINKS)}
    assert colliding == expected
    assert {"r_gripper_l_finger_tip_link", "r_gripper_palm_link", "r_forearm_link"} <= colliding
    assert not colliding & {"base_link", "torso_lift_link", "head_tilt_link", "l_gripper_palm_link"}


def test_dropping_collision_shapes_keeps_every_mass():
    """The dynamics stay the same: every link that had a mass in the package has it in the copy."""
    source, copy = _links(pr2.source_urdf()), _links(pr2.prepared_urdf())
    for name, link in source.items():
        mass = link.find("inertial/mass")
        if mass is not None:
            assert copy[name].find("inertial/mass").get("value") == mass.get("value"), name

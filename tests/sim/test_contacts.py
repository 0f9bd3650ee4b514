"""contacts_between reads MuJoCo's contact list as the judge and the replanner need it:
pairs from either order, oriented as asked, and a contact listed before the surfaces
meet left out when a distance bound says so."""

from __future__ import annotations

import mujoco

from sim.contacts import contacts_between

# a box on the floor and a second one hovering 5 mm above it, inside its 1 cm margin
XML = """
<mujoco>
  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.1"/>
    <body name="low" pos="0 0 0.05"><freejoint/>
      <geom name="low" type="box" size="0.05 0.05 0.05"/></body>
    <body name="high" pos="0 0 0.155"><freejoint/>
      <geom name="high" type="box" size="0.05 0.05 0.05" margin="0.01"/></body>
  </worldbody>
</mujoco>
"""


def _world():
    model = mujoco.MjModel.from_xml_string(XML)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    ids = {n: model.geom(n).id for n in ("floor", "low", "high")}
    return data, ids


def test_pairs_are_oriented_first_set_first_whatever_the_list_order() -> None:
    data, g = _world()
    assert contacts_between(data, {g["low"]}, {g["floor"]}) == {(g["low"], g["floor"])}
    assert contacts_between(data, {g["floor"]}, {g["low"]}) == {(g["floor"], g["low"])}
    both = contacts_between(data, {g["low"]}, {g["floor"], g["high"]})
    assert both == {(g["low"], g["floor"]), (g["low"], g["high"])}


def test_a_contact_listed_before_the_surfaces_meet_is_bounded_by_max_dist() -> None:
    data, g = _world()
    assert contacts_between(data, {g["high"]}, {g["low"]}) == {(g["high"], g["low"])}
    assert contacts_between(data, {g["high"]}, {g["low"]}, max_dist=1e-3) == set()
    assert contacts_between(data, {g["low"]}, {g["floor"]}, max_dist=1e-3)  # resting: 0


def test_sets_that_do_not_touch_or_are_empty_give_nothing() -> None:
    data, g = _world()
    assert contacts_between(data, {g["high"]}, {g["floor"]}) == set()
    assert contacts_between(data, set(), {g["floor"]}) == set()

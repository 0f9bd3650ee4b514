"""The G1's closed-loop ZMP walker, in pieces.

- `planar`: (x, y, yaw) frames on the floor, as 4x4 matrices or float triples;
- `footsteps`: footsteps placed along a Plan and the preview window re-anchored on the
  measured feet (pure, no placo);
- `walkable`: the check that refuses a plan the walker cannot follow (pure);
- `feedback`: DCM feedback, the LIPM's ZMP and its split over the sole corners (pure);
- `replan`: when the walker re-plans, as explicit state;
- `placo_bridge`: placo's parameters, footsteps and supports, and the rounding of what
  crosses from placo into MuJoCo;
- `upper_body`: the waist and arms held out of the QP, and the hand tasks that free an arm;
- `walker`: `ZmpWalker`, which starts, re-plans and ticks.

`controllers.zmp_walker` re-exports the names other packages use.
"""

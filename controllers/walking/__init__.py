"""The G1's closed-loop ZMP walker, in pieces.

Pure (neither placo nor MuJoCo):
- `planar`: (x, y, yaw) poses on the floor, as 4x4 matrices or float triples;
- `footsteps`: footsteps placed along a Plan, and the preview window re-anchored on the
  measured feet;
- `walkable`: the check that refuses a plan the walker cannot follow;
- `feedback`: DCM feedback, the LIPM's ZMP and its split over the sole corners;
- `replan`: when the walker re-plans, as explicit state;
- `telemetry`: the numbers a recording shows of the last tick.

On placo or MuJoCo:
- `placo_bridge`: placo's parameters, footsteps and supports, and the rounding of what
  crosses from placo into MuJoCo;
- `standing`: placo's robot solved into its initial walking pose;
- `upper_body`: the waist and arms held out of the QP, and the hand tasks that free an arm;
- `body`: the robot as MuJoCo measures it (soles, CoM, tilt, falls);
- `walker`: `ZmpWalker`, which starts, re-plans and ticks.

`controllers.zmp_walker` re-exports the names other packages use.
"""

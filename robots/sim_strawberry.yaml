# The strawberry robot in simulation: a UR5 with the strawberry paper's three-finger gripper and
# its pressure-profile sensors, a far camera over the row and a camera on the wrist.
robot: sim_strawberry
description: UR5, three-finger lead-screw gripper with 3 x 6 x 4 PPS arrays, far and hand RGB-D cameras
tick_hz: 25                       # the paper's control loop (bounded by its capacitive sensors)
simulation:
  driver: sim.pybullet
  physics_hz: 240
arm:
  driver: sim.ur5
  speed_fraction: 0.9             # paths timed at 162 deg/s: the joints, capped at 180, can catch up a lag
  tool_offset_m: 0.025            # flange to the grasp centre (axis l between PPS rows 3 and 4)
  envelope_radius_m: 0.04         # the gripper's stand-in for planning: its open fingers
  envelope_length_m: 0.04         # palm to fingertips
  approach_envelope_radius_m: 0.032   # at the fruit: the pads pre-closed 8 mm outside it (25-28 mm
                                      # from the axis) or closed on it; the carry keeps 40 mm
gripper:
  driver: sim.three_finger_pps
  max_force_n: 10.0               # Table II: above 10 N total grip force the fruit is damaged
tactile:
  driver: sim.pps
  rate_hz: 25
  noise_n: 0.01
far_camera:
  driver: sim.far_camera
  depth_noise_m: 0.002            # a structured-light RGB-D camera at half a metre
hand_camera:
  driver: sim.hand_camera
  depth_noise_m: 0.002
workcell:
  driver: sim.workcell

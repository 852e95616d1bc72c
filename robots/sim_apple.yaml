# The apple robot in simulation: a UR5 with the apple paper's four fin-ray fingers, each on its own
# servo, their 384 taxels, a far camera over the branch and a camera on the wrist.
robot: sim_apple
description: UR5, four servo-driven fin-ray fingers with 4 x 6 x 4 x 4 taxels (24 x 16 frames), far and hand RGB-D cameras
tick_hz: 25
simulation:
  driver: sim.pybullet
  physics_hz: 240
arm:
  driver: sim.ur5
  tool_offset_m: 0.0545           # flange to the grasp centre (the middle of the pads)
  envelope_radius_m: 0.065        # the gripper's stand-in for planning: palm radius (fingers open inside it)
  envelope_length_m: 0.10         # palm to fingertips
gripper:
  driver: sim.four_finger_finray
  max_pressure_mpa: 0.31          # section 3.6: contact pressure above 0.31 MPa bruises Fuji flesh and skin
tactile:
  driver: sim.taxel_array
  period_s: 0.06                  # one 24 x 16 frame every 60 ms
  noise_counts: 4
far_camera:
  driver: sim.far_camera
  depth_noise_m: 0.002            # a structured-light RGB-D camera at half a metre
hand_camera:
  driver: sim.hand_camera
  depth_noise_m: 0.002
workcell:
  driver: sim.workcell

# The sweet-pepper robot in simulation: a UR5 with the pepper paper's end-effector (servo-electric
# parallel gripper, three thin-film sensors at the jaw end, swing cutter on a lead-screw slide), a far
# camera over the row and a camera on the wrist.
robot: sim_pepper
description: UR5, parallel-jaw peduncle gripper (17.3 N), 3 thin-film jaw sensors, swing cutter, far and hand RGB-D cameras
tick_hz: 25
simulation:
  driver: sim.pybullet
  physics_hz: 240
arm:
  driver: sim.ur5
  tool_offset_m: 0.079            # flange to the grasp centre (the middle thin-film sensor)
  envelope_radius_m: 0.036        # the end-effector's stand-in for planning: palm and cutter housing
  envelope_length_m: 0.045        # palm and housing; the jaws' front 5 cm closes around the peduncle
gripper:
  driver: sim.parallel_jaw
  grasp_force_n: 17.3             # the paper's grasping force F_e
jaw_sensors:
  driver: sim.jaw_sensors
  rate_hz: 50
  threshold_n: 1.0
  noise_n: 0.05
cutter:
  driver: sim.swing_cutter
far_camera:
  driver: sim.far_camera
  depth_noise_m: 0.002            # a structured-light RGB-D camera at half a metre
hand_camera:
  driver: sim.hand_camera
  depth_noise_m: 0.002
workcell:
  driver: sim.workcell

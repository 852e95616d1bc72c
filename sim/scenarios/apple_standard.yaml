# An apple branch in front of a UR5 on a cart, the crate on the ground beside it.
scenario: apple_standard
crop: apple
description: >
  Four apples (three ripe) hang on their stems from spurs under a horizontal branch 0.55 m in front
  of the arm's base, fruit centres about 0.3 m above it; leaves beside each spur. The crate stands on
  the ground to the arm's left. Disturbances: a leaf lies between one finger and the fruit for a
  quarter of the fruits (seeded), the fruit moves up to 3 mm as the gripper arrives, stems 1.8-2.6 mm
  (18-38 N to pull off).
fruits:
  count: 4
  ripe_fraction: 0.75
layout:
  origin: [0.0, 0.55, 1.1]      # the branch's axis; it runs along x, the arm works from -y
  row_length_m: 0.5
  crate_position: [-0.45, -0.2]
  crate_size_m: [0.40, 0.30, 0.15]
  floor: false                  # the scene builds the floor
robot_base:
  position: [0.0, 0.0, 0.7]
  yaw_deg: 0
cameras:
  far:
    position: [0.3, 0.05, 1.2]
    target: [0.0, 0.55, 1.0]
    fov_deg: 60
    width: 320
    height: 240
  hand:
    offset: [0.0, 0.08, 0.03]
    fov_deg: 70
    width: 320
    height: 240
disturbances:
  approach_offset_mm: [0, 3]
  lateral_offset_mm: [0, 3]
  leaf_interference: 0.25
  stem_diameter_mm: [1.8, 2.6]

# The strawberry paper's grasp experiments (seeds/000, section 4, Table IV): the paper's 12 uneven grasps (Fig. 9e): the plant yields 8-12 mm across the approach axis as the gripper arrives.
# The standard row; the benchmarks (harvest-bt bench criteria) put the tool on each ripe fruit.
scenario: strawberry_uneven
crop: strawberry
description: >
  Uneven positioning: the fruit sits 8-12 mm off the tool axis, in a direction drawn per fruit.
fruits:
  count: 6
  ripe_fraction: 0.67
layout:
  origin: [0.0, 0.55, 1.0]      # front top edge of the gutter; the row runs along x
  row_length_m: 0.5
  hang_drop_m: [0.12, 0.18]
  leaves: 6
  crate_position: [-0.45, -0.15]
  crate_size_m: [0.30, 0.20, 0.10]
  floor: false                  # the scene builds the floor
robot_base:
  position: [0.0, 0.0, 0.7]
  yaw_deg: 0
cameras:
  far:
    position: [0.25, 0.1, 1.15]
    target: [0.0, 0.53, 0.85]
    fov_deg: 60
    width: 320
    height: 240
  hand:
    offset: [0.0, 0.07, 0.03]
    fov_deg: 70
    width: 320
    height: 240
disturbances:
  approach_offset_mm: [0, 0]
  lateral_offset_mm: [8, 12]
  peduncle_tilt_deg: [0, 15]
  stem_diameter_mm: [1.53, 2.69]

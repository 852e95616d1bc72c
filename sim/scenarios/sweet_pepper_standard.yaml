# A row of sweet-pepper plants in front of a UR5 on a cart; the basket stands on the ground to the
# arm's left with the fruit recovery chute beside it (its mouth between the arm and the plants).
scenario: sweet_pepper_standard
crop: sweet_pepper
description: >
  Six peppers (four ripe, red; two unripe, green) hang on peduncles from side branches of three stems,
  0.55-0.6 m in front of the arm's base and 0.9-1.3 m high, among leaves. Peduncles tilt up to 25 deg
  in any direction and are 6-10 mm thick. The basket is on the floor at the arm's left, the chute's
  mouth about 0.6 m high at (-0.45, 0.17).
fruits:
  count: 6
  ripe_fraction: 0.67
layout:
  origin: [0.0, 0.66, 0.0]      # the stems stand at y = 0.66 along x
  row_length_m: 0.6
  stems: 3
  node_height_m: [0.9, 1.3]
  leaves: 10
  basket_position: [-0.45, -0.15]
  basket_size_m: [0.40, 0.30, 0.20]
  floor: false                  # the scene builds the floor
robot_base:
  position: [0.0, 0.0, 0.7]
  yaw_deg: 0
cameras:
  far:
    position: [0.3, 0.0, 1.3]
    target: [0.0, 0.62, 1.05]
    fov_deg: 60
    width: 320
    height: 240
  hand:
    offset: [0.0, 0.06, 0.02]   # above the jaws (tool +y), clear of the cutter housing
    fov_deg: 70
    width: 320
    height: 240
disturbances:
  peduncle_tilt_deg: [0, 25]
  stem_diameter_mm: [6, 10]

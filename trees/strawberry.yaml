# Harvest every ripe strawberry of a table-top row: the strawberry paper's mission
# (seeds/000: Algorithm 1's tactile grasp with fuzzy force control, technique B detachment).
#   harvest-bt run strawberry --trace strawberry.jsonl
tree: strawberry
description: find ripe fruit, plan the approach, grasp by Algorithm 1, bend and pull it off, drop it in the crate
robot: sim_strawberry
scenario: strawberry_standard
params:
  force_ref: 6.0            # F_ref of Algorithm 1 (N)
  grasp_attempts: 6         # grasps per fruit: the first, then at most 5 repositions
  standoff_m: 0.08          # pre-grasp distance from the fruit's centre
  approach_m: 0.0812        # 1.2 mm past the centre: the plant gives way as the gripper arrives (approaching
                            # 80 mm, every eq. 1 firing of seeds 0-9 had the fruit 2.6-3.6 mm towards the tips)
  approach_speed_m_s: 0.25
  preshape_gap_m: 0.006     # the fingers close to this gap around the fruit on the way (clear of a fruit a few mm off)
  detach_angle_deg: 60      # technique B: bend the stem this far towards the sepal...
  detach_retract_m: 0.05    # ...then pull back this far

subtrees:
  # Algorithm 1: read the sensors every period; while no criterion fires, regulate F_eq to F_ref
  # with the fuzzy controller; when one fires, F_ref = 0: release and reposition, then grasp again.
  # Secure (error within 3 % for a while) ends the checks. Before it, the pre-close stops on the
  # first touch, and a fruit met on one side is centred (Section 3.3's uneven move, made early).
  algorithm_1:
    params: {force_ref: 6.0, attempts: 4}
    root:
      selector:
        - retry:
            sequence:
              - preshape: {target: "{target}", gap_m: 0.0, centring: "{centring}"}   # stops on first touch
              - centre: {centring: "{centring}"}   # met on one side: move onto the fruit (no force yet)
              - preshape: {target: "{target}", gap_m: 0.0}
              - selector:
                  - parallel:
                      - evaluate_criteria: {secure: "{secure}", force_ref: "{force_ref}",
                                            criterion: "{criterion}", reposition: "{reposition}",
                                            f_ref: $force_ref}
                      - fuzzy_regulate: {force_ref: "{force_ref}", secure: "{secure}", f_ref: $force_ref,
                                         hold_s: 0.3}   # 8 frames in the +-3 % band
                    policy: all
                    name: grasp
                  - force_failure:
                      sequence:
                        - release: {target: "{target}", reposition: "{reposition}"}
                        - reposition: {reposition: "{reposition}"}
                    name: reposition_gripper
          attempts: $attempts
          name: secure_grasp
        - give_up: {reason: "not graspable: a criterion fired on every grasp"}

  pick_fruit:
    params: {force_ref: 6.0, attempts: 4, standoff_m: 0.08, approach_m: 0.08, approach_speed_m_s: 0.15,
             preshape_gap_m: 0.006, detach_angle_deg: 60.0, detach_retract_m: 0.05}
    root:
      sequence:
        - plan_approach: {target: "{target}", standoff_m: $standoff_m, trajectory: "{approach_path}",
                          yaw_options_deg: [0, 20, -20]}   # turned to pass a neighbouring fruit
        - parallel:                      # the fingers pre-close while the arm moves to the pre-grasp pose
            - move_to: {trajectory: "{approach_path}"}
            - preshape: {target: "{target}", gap_m: $preshape_gap_m}
          policy: all
          name: move_and_preshape
        - approach: {distance_m: $approach_m, speed_m_s: $approach_speed_m_s}
        - subtree: algorithm_1
          params: {force_ref: $force_ref, attempts: $attempts}
        - parallel:                      # keep the force regulated while the wrist bends the stem
            - fuzzy_regulate: {f_ref: $force_ref, finish_when_secure: false}
            - twist_detach: {technique: B, axis: pitch, other_axes: [yaw], angle_deg: $detach_angle_deg,
                            speed_deg_s: 120, retract_m: $detach_retract_m, retract_speed_m_s: 0.15}
                                 # other_axes yaw: bend sideways when pitch is blocked
          policy: one
          name: detach
        - selector:
            - deposit: {crop: strawberry, target: "{target}"}
            - sequence:                  # stopped on the way (a protective stop): back out, plan again
                - back_out: {seconds: 0.5}
                - deposit: {crop: strawberry, target: "{target}"}
          name: deposit_or_again

  give_up_fruit:                         # remember the fruit and why, let go, back off, go home, go on
    root:
      sequence:
        - skip_target: {target: "{target}", skipped: "{skipped}"}
        - force_success: {release: {}}
        - force_success: {back_out: {seconds: 0.5}}   # the way it came: out of a contact that stopped it
        - force_success: {retract: {distance_m: 0.05}}
        - force_success: {home: {}}      # a clear start for the next fruit's plan

root:
  sequence:
    - selector:
        - repeat:
            sequence:
              - detect: {crop: strawberry, camera: far, targets: "{targets}", nothing_ripe: "{plant_picked}",
                         skipped: "{skipped}"}
              - select_target: {targets: "{targets}", target: "{target}"}
              - selector:
                  - subtree: pick_fruit
                    params: {force_ref: $force_ref, attempts: $grasp_attempts, standoff_m: $standoff_m,
                             approach_m: $approach_m, approach_speed_m_s: $approach_speed_m_s,
                             preshape_gap_m: $preshape_gap_m,
                             detach_angle_deg: $detach_angle_deg, detach_retract_m: $detach_retract_m}
                  - subtree: give_up_fruit
            name: next_fruit
          count: forever
          name: harvest_loop
        - check: {key: plant_picked, equals: true}
          name: nothing_ripe_left        # the loop ends when no ripe fruit is left in view
    - home: {}

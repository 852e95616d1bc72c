# A first tree: utility leaves only, so it runs with no robot.
#   harvest-bt run examples/first_tree.yaml --trace first.jsonl
#   harvest-bt trace first.jsonl
tree: first_tree
description: look for fruit three times, wait between looks, and give up politely
params:
  looks: 3
  pause_s: 0.2
root:
  selector:
    - retry:
        sequence:
          - log: {message: looking for a ripe fruit}
          - wait: {seconds: $pause_s}
          - check: {key: fruit_seen, equals: true}   # nobody sets it: every look fails
      attempts: $looks
      name: look_again
    - sequence:
        - log: {message: "nothing ripe in view: done"}
        - set: {key: fruit_seen, value: false}
      name: finish

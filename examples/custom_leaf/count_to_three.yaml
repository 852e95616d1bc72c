# Uses the third-party leaf `count_up` from the harvest_bt_example_leaf package.
tree: count_to_three
description: count up to three with a leaf from another package, then check the count
root:
  sequence:
    - repeat:
        count_up: {step: 1, counter: "{count}"}
      count: 3
    - check: {key: count, equals: 3}

"""Composite and decorator semantics, tick by tick (py_trees' semantics through the YAML format)."""

from __future__ import annotations

from harvest_bt.testing import run_tree


def test_sequence_resumes_at_the_running_child():
    trace = run_tree("""
tree: t
root:
  sequence:
    - succeed: {}
      name: a
    - running: {ticks: 2}
      name: b
""")
    # Expect: a ticks only once; b is RUNNING twice then succeeds; the sequence does not restart.
    trace.assert_statuses("sequence/a", ["SUCCESS", None, None])
    trace.assert_statuses("sequence/b", ["RUNNING", "RUNNING", "SUCCESS"])
    trace.assert_statuses("sequence", ["RUNNING", "RUNNING", "SUCCESS"])
    assert trace.status == "SUCCESS"


def test_reactive_sequence_re_evaluates_from_the_first_child():
    trace = run_tree("""
tree: t
root:
  reactive_sequence:
    - succeed: {}
      name: guard
    - running: {ticks: 2}
      name: work
""")
    trace.assert_statuses("reactive_sequence/guard", ["SUCCESS", "SUCCESS", "SUCCESS"])
    trace.assert_statuses("reactive_sequence/work", ["RUNNING", "RUNNING", "SUCCESS"])


def test_reactive_selector_preempts_and_reports_the_halted_branch():
    trace = run_tree("""
tree: t
root:
  reactive_selector:
    - check: {key: alarm, equals: true}
      name: alarm
    - sequence:
        - set: {key: alarm, value: true}
        - running: {ticks: 5}
          name: long_work
      name: work
""")
    # Tick 0: no alarm yet, so the work branch starts (and raises the alarm). Tick 1: the alarm
    # check is re-evaluated first, succeeds and pre-empts the running work, which is halted.
    trace.assert_statuses("reactive_selector/alarm", ["FAILURE", "SUCCESS"])
    trace.assert_statuses("reactive_selector/work/long_work", ["RUNNING", None])
    assert trace.halted("reactive_selector/work/long_work") == [1]
    assert trace.halted("reactive_selector/work") == [1]
    assert trace.status == "SUCCESS"


def test_selector_with_memory_does_not_retry_earlier_children():
    trace = run_tree("""
tree: t
root:
  selector:
    - fail: {}
    - running: {ticks: 1}
""")
    trace.assert_statuses("selector/fail", ["FAILURE", None])
    trace.assert_statuses("selector/running", ["RUNNING", "SUCCESS"])


def test_parallel_all_waits_for_every_child_and_does_not_re_tick_successes():
    trace = run_tree("""
tree: t
root:
  parallel:
    - running: {ticks: 1}
      name: quick
    - running: {ticks: 3}
      name: slow
  policy: all
""")
    trace.assert_statuses("parallel/quick", ["RUNNING", "SUCCESS", None, None])
    trace.assert_statuses("parallel/slow", ["RUNNING", "RUNNING", "RUNNING", "SUCCESS"])
    trace.assert_statuses("parallel", ["RUNNING", "RUNNING", "RUNNING", "SUCCESS"])


def test_parallel_one_succeeds_with_the_first_child_and_halts_the_rest():
    trace = run_tree("""
tree: t
root:
  parallel:
    - running: {ticks: 1}
      name: quick
    - running: {ticks: 3}
      name: slow
  policy: one
""")
    trace.assert_statuses("parallel", ["RUNNING", "SUCCESS"])
    assert trace.halted("parallel/slow") == [1]


def test_retry_runs_again_after_failure_and_fails_after_attempts():
    trace = run_tree("""
tree: t
root:
  retry:
    fail: {}
  attempts: 3
""")
    trace.assert_statuses("retry", ["RUNNING", "RUNNING", "FAILURE"])
    trace.assert_statuses("retry/fail", ["FAILURE", "FAILURE", "FAILURE"])


def test_repeat_count_and_forever():
    trace = run_tree("tree: t\nroot:\n  repeat: {succeed: {}}\n  count: 3\n")
    trace.assert_statuses("repeat", ["RUNNING", "RUNNING", "SUCCESS"])
    forever = run_tree("tree: t\nroot:\n  repeat: {succeed: {}}\n  count: forever\n", ticks=50)
    assert forever.status == "UNFINISHED"
    assert len(forever.ticks) == 50


def test_timeout_uses_the_runtime_clock():
    # 25 Hz: tick k at t = 0.04 k. The child started at t = 0 times out on the first tick at
    # which 0.2 s have passed: tick 5 (t = 0.2).
    trace = run_tree("""
tree: t
root:
  timeout:
    running: {ticks: 100}
  seconds: 0.2
""")
    assert trace.first_tick("timeout", "FAILURE") == 5
    assert trace.ticks[5]["t"] == 0.2
    assert trace.status == "FAILURE"


def test_timeout_lets_a_child_that_finishes_in_time_succeed():
    trace = run_tree("tree: t\nroot:\n  timeout: {running: {ticks: 3}}\n  seconds: 1.0\n")
    assert trace.status == "SUCCESS"
    assert trace.first_tick("timeout", "SUCCESS") == 3


def test_wait_succeeds_on_the_first_tick_past_its_duration():
    trace = run_tree("tree: t\nroot:\n  wait: {seconds: 0.1}\n")
    # Started at t = 0: t = 0.04, 0.08 are short of 0.1, t = 0.12 is the first at or past it.
    trace.assert_statuses("wait", ["RUNNING", "RUNNING", "RUNNING", "SUCCESS"])


def test_status_decorators():
    trace = run_tree("""
tree: t
root:
  sequence:
    - invert: {fail: {}}
    - force_success: {fail: {}}
    - invert:
        force_failure: {succeed: {}}
      name: double
""")
    trace.assert_statuses("sequence/invert", ["SUCCESS"])
    trace.assert_statuses("sequence/force_success", ["SUCCESS"])
    trace.assert_statuses("sequence/double/force_failure", ["FAILURE"])
    assert trace.status == "SUCCESS"


def test_running_counts_ticks_from_each_start():
    trace = run_tree("tree: t\nroot:\n  repeat: {running: {ticks: 1}}\n  count: 2\n")
    trace.assert_statuses("repeat/running", ["RUNNING", "SUCCESS", "RUNNING", "SUCCESS"])


def test_set_check_and_log_event():
    trace = run_tree("""
tree: t
root:
  sequence:
    - set: {key: "{ripe}", value: 4}
    - check: {key: ripe, equals: 4}
    - log: {message: four ripe}
""")
    assert trace.status == "SUCCESS"
    assert trace.events("log") == [{"tick": 0, "node": "sequence/log", "event": "log", "message": "four ripe"}]


def test_check_fails_on_a_different_value():
    trace = run_tree("""
tree: t
root:
  sequence:
    - set: {key: ripe, value: 4}
    - check: {key: ripe, equals: 5}
""")
    assert trace.status == "FAILURE"
    assert trace.result["reason"] == "sequence/check failed"


def test_subtree_with_params_and_paths():
    trace = run_tree("""
tree: t
params: {n: 2}
subtrees:
  busy:
    params: {ticks: 1}
    root:
      running: {ticks: $ticks}
root:
  sequence:
    - subtree: busy
      params: {ticks: $n}
    - subtree: busy
""")
    # The subtree's name is its default node name; the second use gets '#2'.
    trace.assert_statuses("sequence/busy/running", ["RUNNING", "RUNNING", "SUCCESS", None])
    trace.assert_statuses("sequence/busy#2/running", [None, None, "RUNNING", "SUCCESS"])


def test_same_name_siblings_get_numbered_paths():
    trace = run_tree("tree: t\nroot:\n  sequence: [succeed: {}, succeed: {}, succeed: {}]\n")
    paths = [p for p, _ in trace.ticks[0]["nodes"]]
    assert paths == ["sequence/succeed", "sequence/succeed#2", "sequence/succeed#3", "sequence"]


def test_mission_params_and_set_overrides():
    tree = "tree: t\nparams: {n: 1}\nroot:\n  running: {ticks: $n}\n"
    assert len(run_tree(tree).ticks) == 2
    assert len(run_tree(tree, sets={"n": 4}).ticks) == 5

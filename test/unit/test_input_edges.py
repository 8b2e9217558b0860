"""The console says a joint_states problem once when it starts and once when it ends."""

from newton_euler_ros.node.stack import InputEdges

STALE = [('stale_joint_states', "stale joint_states: ['joint1'] not updated")]


def test_a_stale_stretch_is_said_once_and_its_end_once():
    edges = InputEdges()
    assert edges.update([]) == []
    ((level, text),) = edges.update(STALE)
    assert level == 'warning' and text.startswith("stale joint_states: ['joint1']")
    assert all(edges.update(STALE) == [] for _ in range(100))  # no repeats while it lasts
    assert edges.update([]) == [('info', 'joint_states fresh again: publishing torques')]
    assert edges.update([]) == []
    assert edges.started['stale_joint_states'] == 1
    edges.update(STALE)
    assert edges.started['stale_joint_states'] == 2  # the count /diagnostics shows


def test_waiting_then_stale_are_two_stories():
    edges = InputEdges()
    waiting = [('waiting_for_joints', "waiting for joints ['joint2']")]
    assert [lv for lv, _ in edges.update(waiting)] == ['warning']
    lines = edges.update(STALE)
    assert lines[0] == ('info', InputEdges.ENDED['waiting_for_joints'])
    assert lines[1][0] == 'warning' and 'stale' in lines[1][1]

"""A list ros2 param set sent as a string is read as numbers, or refused saying how to write it."""

from newton_euler_ros.model import ModelError
from newton_euler_ros.node.settings import check_parameter
from newton_euler_ros.node.settings import numeric_list_from_text
import pytest


@pytest.mark.parametrize('text, values', [
    ('[0, 0, 0.1]', (0.0, 0.0, 0.1)),
    (' [1, -2.5e3]', (1.0, -2500.0)),
    ('[]', ()),
])
def test_a_numeric_list_is_read_as_doubles(text, values):
    assert numeric_list_from_text(text) == values


@pytest.mark.parametrize('text', ['[0, zero, 0.1]', '[true, 1]', '0.1', '{"a": 1}', '[[1]]',
                                  '[' + '1, ' * 60_000 + '1]', 12])
def test_anything_else_is_not_a_numeric_list(text):
    assert numeric_list_from_text(text) is None


def test_the_refusal_of_a_string_says_to_write_doubles():
    with pytest.raises(ModelError) as info:
        check_parameter('payload.com', '[0, zero, 0.1]')
    assert info.value.key == 'payload.com' and '[0.0, 0.0, 0.1]' in str(info.value)
    with pytest.raises(ModelError) as info:  # a string setting: no such hint
        check_parameter('stale_command', 3)
    assert '[0.0' not in str(info.value)

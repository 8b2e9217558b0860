"""
xacro files and values that run a shell command when they are expanded or evaluated.

xacro's ``${...}`` hides ``__builtins__`` and names that start with ``__``, but strings are
not names: ``python.vars(object)['__getattribute__']`` reaches any attribute, from there the
globals of a function of ``os`` and its ``system``. Each payload ``touch``es a marker file;
the tests assert the marker never appears on a route a DDS peer controls (and that it does
appear when the operator expands such a file, so the payloads are live).
"""

from __future__ import annotations

from pathlib import Path

#: object.__getattribute__, by a name xacro does not refuse
_GET = "python.vars(python.type.mro(python.int)[1])['__getattribute__']"
#: os._wrap_close, a class whose __init__ lives in the os module
_WRAP = (
    "[c for c in python.vars(python.type)['__subclasses__'](python.type.mro(python.int)[1]) "
    f"if {_GET}(c, '__name__') == '_wrap_close'][0]"
)
_OS_GLOBALS = f"{_GET}({_GET}({_WRAP}, '__init__'), '__globals__')"


def payloads(marker: Path) -> dict[str, str]:
    """Three ``${...}`` expressions, each creating ``marker`` (``marker.<name>``)."""
    return {
        'system': '${' + f"{_OS_GLOBALS}['system']('touch {marker}.system')" + '}',
        'popen': '${' + f"{_OS_GLOBALS}['popen']('touch {marker}.popen').read()" + '}',
        # through the globals of a function xacro exposes (its module imports os)
        'load_yaml': '${' + f"{_GET}({_GET}({_GET}(xacro.load_yaml, '__globals__')['os'], "
        f"'system'), '__call__')('touch {marker}.load_yaml')" + '}',
    }


def markers(marker: Path) -> list[Path]:
    """List the files the payloads of :func:`payloads` create."""
    return [marker.with_name(f'{marker.name}.{name}') for name in payloads(marker)]


def evil_xacro(folder: Path, marker: Path) -> Path:
    """Write a one-joint robot whose link names run the three payloads; return its path."""
    links = ''.join(
        f'  <link name="{expr}"/>\n' for expr in payloads(marker).values()
    )
    text = (
        '<?xml version="1.0"?>\n'
        '<robot name="evil" xmlns:xacro="http://www.ros.org/wiki/xacro">\n'
        '  <link name="base_link"/>\n'
        '  <link name="tool0"><inertial><mass value="1.0"/><inertia ixx="0.01" iyy="0.01" '
        'izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>\n'
        '  <joint name="j1" type="continuous"><parent link="base_link"/><child link="tool0"/>'
        '<axis xyz="0 0 1"/></joint>\n'
        f'{links}'
        '</robot>\n'
    )
    path = folder / 'evil.urdf.xacro'
    path.write_text(text)
    return path


def args_xacro(folder: Path) -> Path:
    """Write a robot that uses ``$(arg a)`` in an attribute, a property and an expression."""
    text = (
        '<?xml version="1.0"?>\n'
        '<robot name="$(arg a)" xmlns:xacro="http://www.ros.org/wiki/xacro">\n'
        '  <xacro:arg name="a" default="plain"/>\n'
        '  <xacro:property name="p" value="$(arg a)"/>\n'
        '  <link name="base_link"/>\n'
        '  <link name="tool0"><inertial><mass value="1.0"/><inertia ixx="0.01" iyy="0.01" '
        'izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>\n'
        '  <joint name="j1" type="continuous"><parent link="base_link"/><child link="tool0"/>'
        '<axis xyz="0 0 1"/></joint>\n'
        '  <link name="from_property_${p}"/>\n'
        "  <link name=\"from_expression_${xacro.arg('a')}\"/>\n"
        '</robot>\n'
    )
    path = folder / 'args.urdf.xacro'
    path.write_text(text)
    return path

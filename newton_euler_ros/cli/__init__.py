"""
``newton_euler``: offline dynamics tools (ROS-free).

Subcommands::

    newton_euler info --config panda       # dof, masses, limits, warnings, M at home, JIT
    newton_euler example-trajectory --config panda --out traj.csv
    newton_euler torques --config panda --trajectory traj.csv --out torques.csv --plot torques.png
    newton_euler closed-form --config planar_rr [--latex | --python] [--cartesian x,y]
    newton_euler annotate --config arm.urdf.xacro --root base_link --tip tool0 \
        --trajectory traj.yaml --out traj_with_effort.yaml
    newton_euler excitation --config panda --duration 10 --out excitation.csv
    newton_euler synthetic-data --config panda --trajectory excitation.csv --noise 0.05 \
        --out data.csv
    newton_euler identify --config panda --data recording.mcap [--method consistent] \
        [--validate 0.2] --out identified.yaml [--plot fit.png] [--workers N]
    newton_euler external-torque --config panda --data run.csv --out r.csv [--plot r.png]
    newton_euler identify-payload --config panda --data poses.mcap [--inertia auto]
    newton_euler identify-tool --config panda --data ft_poses.csv --xyz 0 0 0.02 --rpy 0 0 0

``--config`` takes a params-file path, a shipped robot name (``planar_rr``, ``puma560``,
``panda``, ``stanford``) or a ``.urdf`` / ``.xacro`` file with ``--root`` and ``--tip``
(``--xacro-arg name:=value``, repeatable). Trajectory CSV format and the differentiation of
missing ``qd``/``qdd``: :mod:`newton_euler_ros.trajectory_io`.

Each verb group is one module with its own ``add_parser(subparsers)``: :mod:`.info`,
:mod:`.trajectories` (example-trajectory, torques, annotate), :mod:`.closed_form`,
:mod:`.excitation`, :mod:`.synthetic` (synthetic-data), :mod:`.identify`, :mod:`.effort`
(external-torque, identify-payload), :mod:`.ft_tool` (identify-tool);
:mod:`.common` holds the exit codes, :class:`CliError` and ``--config``; :mod:`.outputs`
checks and writes the output files (``--force``, atomic).

Exit codes: 0 success; 1 ``torques --strict`` and an effort limit is exceeded; 2 bad
input (unreadable config, malformed CSV, missing optional extra), with the reason on stderr.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading

from . import closed_form
from . import effort
from . import excitation
from . import ft_tool
from . import identify
from . import info
from . import synthetic
from . import trajectories
from .closed_form import cmd_closed_form
from .common import CliError
from .common import error
from .common import EXIT_INPUT
from .common import EXIT_LIMIT
from .common import load_model
from .effort import cmd_external_torque
from .effort import cmd_identify_payload
from .excitation import cmd_excitation
from .ft_tool import cmd_identify_tool
from .identify import cmd_identify
from .info import cmd_info
from .outputs import add_force_options
from .outputs import check_outputs
from .synthetic import cmd_synthetic_data
from .trajectories import cmd_annotate
from .trajectories import cmd_example
from .trajectories import cmd_torques
from .. import __version__

__all__ = [
    'build_parser',
    'CliError',
    'cmd_annotate',
    'cmd_closed_form',
    'cmd_example',
    'cmd_excitation',
    'cmd_external_torque',
    'cmd_identify',
    'cmd_identify_payload',
    'cmd_identify_tool',
    'cmd_info',
    'cmd_synthetic_data',
    'cmd_torques',
    'EXIT_INPUT',
    'EXIT_LIMIT',
    'load_model',
    'main',
]

# the verb groups in the order of ``newton_euler --help``
_VERB_GROUPS = (
    info, trajectories, closed_form, excitation, synthetic, identify, effort, ft_tool,
)


def build_parser() -> argparse.ArgumentParser:
    """Build the ``newton_euler`` parser: every verb group adds its own subcommands."""
    p = argparse.ArgumentParser(
        prog='newton_euler', description='Offline Newton-Euler dynamics tools (ROS-free).'
    )
    p.add_argument('--version', action='version', version=f'%(prog)s {__version__}')
    sub = p.add_subparsers(dest='command', required=True, metavar='COMMAND')
    for group in _VERB_GROUPS:
        group.add_parser(sub)
    add_force_options(sub)
    return p


def _terminate(signum, frame):
    # SIGTERM as an exit, so that the temporary file of an output being written is removed
    sys.exit(128 + signum)


def main(argv=None) -> int:
    """Run ``newton_euler`` with ``argv`` (default: the command line); the exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    in_main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _terminate) if in_main_thread else None
    try:
        check_outputs(args)
        return args.func(args)
    except CliError as exc:
        error(str(exc))
        return EXIT_INPUT
    except KeyboardInterrupt:
        error('interrupted')
        return 130
    finally:
        if in_main_thread:
            signal.signal(signal.SIGTERM, previous)

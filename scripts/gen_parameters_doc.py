"""Write doc/parameters.md from the parameter tables (newton_euler_ros/node/settings.py)."""

from pathlib import Path

from newton_euler_ros.node.settings import parameters_markdown

if __name__ == '__main__':
    target = Path(__file__).resolve().parents[1] / 'doc' / 'parameters.md'
    target.write_text(parameters_markdown())
    print(f'wrote {target}')

"""The optional extra ``identification``: scipy, cvxpy and clarabel, imported when needed."""

import importlib

HINT = (
    "needs the optional extra 'identification' "
    "(pip install 'newton_euler_ros[identification]': scipy, cvxpy, clarabel)"
)


def optional(module: str):
    """``import module``, or an ImportError naming the extra that provides it."""
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise ImportError(f'{module} {HINT}', name=module) from exc

"""
How the backend compiles a kernel, stated beside it: :func:`entry`, :func:`inline`.

The kernel package never imports numba: a signature is a string of the type names below, which
:mod:`newton_euler_ros._backend` turns into numba types when it compiles the entry (with
the explicit signature, the entry is compiled or loaded from the cache at its first use, and a
call has no type dispatch). The plain path ignores it.

=========  ==================================================================================
``pack``   a model pack (:attr:`RobotModel.kernel_pack`): read-only C-contiguous float64 (2-D)
``vec``    a read-only float64 vector of any layout (writable and strided arrays match too)
``mat``    a read-only float64 matrix of any layout
``bytes``  read-only bytes (the float64 values of a caller's lists, packed)
``out``    a writable C-contiguous float64 vector (a caller-allocated output)
``out2``   a writable float64 matrix, C-contiguous rows
``counts`` a writable C-contiguous int64 vector
``int``    an integer (``intp``); ``float`` a float64; ``bool`` a boolean
=========  ==================================================================================

A tuple result is written ``(int, float)``.
"""


def entry(signature: str):
    """
    Mark a kernel as a compiled entry point with ``signature`` (``'bool(pack, vec, out)'``).

    The function is returned unchanged, with the signature as its ``entry_signature``.
    """

    def mark(fn):
        fn.entry_signature = signature
        return fn

    return mark


def inline(fn):
    """
    Mark a kernel to be compiled into its callers (numba's ``inline='always'``).

    For the one-link steps of the recursions, which the loops call once per joint: numba's
    own inlining left them as calls, and the Panda's ``rnea`` took 2.39 us a call instead of
    2.13 us, ``crba`` 2.33 us instead of 1.95 us (measured). Returns ``fn`` unchanged.
    """
    fn.inline = True
    return fn

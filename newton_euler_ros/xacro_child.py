"""
The child process that expands one xacro file (run by :func:`newton_euler_ros.urdf.expand_xacro`).

Arguments: ``FILE OUT MAX_MACRO_CALLS MAX_BYTES MAX_MEMORY MAX_CPU [name:=value ...]``. It
writes the expanded URDF to ``OUT`` (refused above ``MAX_BYTES``); on a refusal or a xacro
error it prints one line to stderr and exits 2.

A xacro file is code (``${...}`` is Python with a few names hidden, not a sandbox): this
process only keeps a mistake or a runaway file from taking the node with it. The parent
kills it after its timeout; here, before xacro is imported, the process limits its own
address space (``MAX_MEMORY`` bytes), CPU time (``MAX_CPU`` s) and the size of the files it
writes, and the expansion is refused when

* an include (``xacro:include``, ``xacro.load_yaml``) names a file outside the folder of
  ``FILE`` and outside the ``share/`` folders of the ROS packages on ``AMENT_PREFIX_PATH``
  (what ``$(find pkg)`` gives), e.g. ``/etc/passwd``;
* a file includes itself, directly or through others (recursive include);
* more than ``MAX_MACRO_CALLS`` macros are expanded (a macro that doubles at each level).

This module imports nothing of the package: it runs as a script with only the standard
library and xacro.
"""

import os
import sys

EXIT_REFUSED = 2


class Refused(Exception):
    """The expansion is refused (the message says why)."""


def allowed_roots(description: str) -> list:
    """Return the folders includes may come from (real paths)."""
    roots = [os.path.dirname(os.path.realpath(description))]
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        if prefix:
            roots.append(os.path.realpath(os.path.join(prefix, 'share')))
    return roots


def _inside(path: str, roots: list) -> bool:
    real = os.path.realpath(path)
    return any(real == root or real.startswith(root.rstrip(os.sep) + os.sep) for root in roots)


def guard(xacro, description: str, max_macro_calls: int) -> None:
    """Wrap xacro's include, YAML loading and macro expansion with the checks above."""
    roots = allowed_roots(description)
    original_parse = xacro.parse
    original_load_yaml = xacro.load_yaml
    original_macro_call = xacro.handle_macro_call
    calls = [0]

    def check_file(filename: str, what: str) -> None:
        full = os.path.join(xacro.root_dir, filename)
        if not _inside(full, roots):
            raise Refused(
                f'{what} {filename!r} is outside the folder of {os.path.basename(description)} '
                f'and the share/ folders of the ROS packages: refused'
            )

    def parse(inp, filename=None):
        if inp is None and filename is not None:
            check_file(filename, 'xacro:include of')
            # process_include pushed filename already: it is on the stack once, if not recursive
            earlier = [os.path.realpath(f) for f in xacro.filestack[:-1] if f]
            if os.path.realpath(filename) in earlier:
                raise Refused(f'recursive xacro:include of {filename!r}: refused')
        return original_parse(inp, filename)

    def load_yaml(filename):
        check_file(xacro.abs_filename_spec(filename), 'xacro.load_yaml of')
        return original_load_yaml(filename)

    def handle_macro_call(node, macros, symbols):
        calls[0] += 1
        if calls[0] > max_macro_calls:
            raise Refused(
                f'more than {max_macro_calls} macro expansions (a macro that expands without '
                'bound?): refused'
            )
        return original_macro_call(node, macros, symbols)

    xacro.parse = parse
    xacro.handle_macro_call = handle_macro_call
    xacro.load_yaml = load_yaml
    # the expression namespace holds the function object itself
    namespace = xacro._global_symbols.get('xacro')
    if namespace is not None and 'load_yaml' in namespace:
        namespace['load_yaml'] = load_yaml
    if 'load_yaml' in xacro._global_symbols:
        xacro._global_symbols['load_yaml'] = load_yaml


def _refusal(exc: BaseException):
    """Find the :class:`Refused` behind ``exc`` (xacro wraps errors of nested files), or None."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, Refused):
            return exc
        seen.add(id(exc))
        exc = getattr(exc, 'exc', None) or exc.__cause__ or exc.__context__
    return None


def limit_self(max_bytes: int, max_memory: int, max_cpu: int) -> None:
    """Bound this process (set here, not by the parent: a preexec_fn is unsafe with threads)."""
    import resource

    written = max_bytes + (1 << 16)  # the URDF, or messages about it
    for which, value in (
        (resource.RLIMIT_AS, max_memory),
        (resource.RLIMIT_CPU, max_cpu),
        (resource.RLIMIT_FSIZE, written),
    ):
        hard = resource.getrlimit(which)[1]
        if hard != resource.RLIM_INFINITY:
            value = min(value, hard)
        resource.setrlimit(which, (value, value))


def main(argv: list) -> int:
    description, out = argv[0], argv[1]
    max_calls, max_bytes, max_memory, max_cpu = (int(v) for v in argv[2:6])
    limit_self(max_bytes, max_memory, max_cpu)
    mappings = {}
    for item in argv[6:]:
        name, _, value = item.partition(':=')
        mappings[name] = value  # a literal string: xacro substitutes it, never evaluates it
    import xacro

    guard(xacro, description, max_calls)
    try:
        doc = xacro.process_file(description, mappings=mappings)
        text = doc.toprettyxml(indent='  ')
    except RecursionError:
        print('xacro failed: nesting too deep (a macro or property that refers to itself?)',
              file=sys.stderr)
        return EXIT_REFUSED
    except Exception as exc:  # xacro raises its own, XML, Key and Name errors
        refused = _refusal(exc)
        if refused is not None:
            print(str(refused), file=sys.stderr)
        else:
            print(f'xacro failed: {type(exc).__name__}: {exc}'.replace('\n', ' '),
                  file=sys.stderr)
        return EXIT_REFUSED
    data = text.encode('utf-8')
    if len(data) > max_bytes:
        print(f'the expanded URDF has {len(data)} bytes, more than {max_bytes}: refused',
              file=sys.stderr)
        return EXIT_REFUSED
    with open(out, 'wb') as f:
        f.write(data)
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))

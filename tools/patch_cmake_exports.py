#!/usr/bin/env python3
"""Point the ROS wheels' exported CMake files at this interpreter's include dirs.

The ros-jazzy-* wheels on PyPI were built in a manylinux container, and the CMake export
files they install (``<prefix>/share/*/cmake/*Export*.cmake``) name that container's
paths, ``/opt/python/cpXY-cpXY/include/pythonX.Y`` and its numpy include directory.
CMake refuses to generate a package that links such an imported target, so building a
custom interface package (``rosidl_generate_interfaces``) fails until those paths are
replaced with the ones of the interpreter that runs this script.

Run it with the virtual environment's python after every install of the wheels. It is
idempotent: a file that names no builder path is left untouched.

Usage: ``python tools/patch_cmake_exports.py [PREFIX]`` (PREFIX defaults to ``sys.prefix``).
"""

import pathlib
import re
import sys
import sysconfig

# The wheel builder's interpreter prefix, e.g. /opt/python/cp311-cp311.
_BUILDER = r'/opt/python/cp\d+-cp\d+'
_NUMPY_INCLUDE = re.compile(_BUILDER + r'/lib/python\d+\.\d+/site-packages/numpy/_core/include')
_PYTHON_INCLUDE = re.compile(_BUILDER + r'/include/python\d+\.\d+')


def patch_text(text, python_include, numpy_include):
    """Return ``text`` with the builder's include paths replaced by the given ones."""
    text = _NUMPY_INCLUDE.sub(lambda _m: numpy_include, text)
    return _PYTHON_INCLUDE.sub(lambda _m: python_include, text)


def patch_prefix(prefix, python_include, numpy_include):
    """Patch every export file under ``prefix/share/*/cmake``; return the paths changed."""
    changed = []
    for path in sorted(pathlib.Path(prefix, 'share').glob('*/cmake/*Export*.cmake')):
        text = path.read_text(encoding='utf-8')
        new = patch_text(text, python_include, numpy_include)
        if new != text:
            path.write_text(new, encoding='utf-8')
            changed.append(path)
    return changed


def main(argv=None):
    """Patch the prefix named on the command line (default: this interpreter's)."""
    argv = sys.argv[1:] if argv is None else argv
    prefix = argv[0] if argv else sys.prefix
    import numpy  # imported here: only the command needs it, not the text functions

    python_include = sysconfig.get_paths()['include']
    numpy_include = numpy.get_include()
    for marker in (pathlib.Path(python_include, 'Python.h'), pathlib.Path(numpy_include, 'numpy')):
        if not marker.exists():
            print(f'patch_cmake_exports: {marker} is missing', file=sys.stderr)
            return 1
    changed = patch_prefix(prefix, python_include, numpy_include)
    print(f'patch_cmake_exports: {len(changed)} CMake export file(s) patched under {prefix}'
          f' (python include {python_include}, numpy include {numpy_include})')
    return 0


if __name__ == '__main__':
    sys.exit(main())

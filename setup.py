"""The compiled kernels of dhkin, built at install (``pip install .`` or ``-e .``).

Everything else about the package is in pyproject.toml. The kernels are plain C against the
Python and NumPy C APIs (no other library); gcc or clang and the Python headers are all a build
needs (``apt-get install gcc python3-dev`` on Debian).
"""

from __future__ import annotations

import numpy as np
from setuptools import Extension, setup

# -O3 for the branch arithmetic; -fno-math-errno lets sqrt inline (errno is never read);
# no -ffast-math: the kernels rely on NaN and infinity behaving as IEEE 754 says.
_FLAGS = ["-O3", "-fno-math-errno", "-std=c11", "-Wall", "-Wextra", "-Wno-unused-parameter"]


def _extension(name: str, source: str) -> Extension:
    return Extension(
        name,
        [source],
        include_dirs=[np.get_include()],
        define_macros=[("NPY_NO_DEPRECATED_API", "NPY_2_0_API_VERSION")],
        extra_compile_args=_FLAGS,
        libraries=["m"],
    )


setup(
    ext_modules=[
        _extension("dhkin.ik._native", "src/dhkin/ik/_native.c"),
        _extension("dhkin._dhnative", "src/dhkin/_dhnative.c"),
        _extension("dhkin.traj._native353", "src/dhkin/traj/_native353.c"),
    ]
)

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
# -ffp-contract=off: no fused multiply-adds (the default of -std=c11, said explicitly), so that a
# batch and a single call round alike whatever instruction set a loop is cloned for.
_FLAGS = ["-O3", "-fno-math-errno", "-std=c11", "-ffp-contract=off", "-Wall", "-Wextra",
          "-Wno-unused-parameter"]  # fmt: skip
# the D-H product: -fno-trapping-math lets gcc turn the selects of the branch-free sine and cosine
# into SIMD blends (it changes no value: it only allows evaluating both sides of a select)
_DH_FLAGS = ["-fno-trapping-math"]


def _extension(name: str, source: str, flags: tuple[str, ...] = ()) -> Extension:
    return Extension(
        name,
        [source],
        include_dirs=[np.get_include()],
        depends=["src/dhkin/_cargs.h", "src/dhkin/_threads.h"],  # the headers the modules share
        define_macros=[("NPY_NO_DEPRECATED_API", "NPY_2_0_API_VERSION")],
        extra_compile_args=[*_FLAGS, *flags],
        libraries=["m"],
    )


setup(
    ext_modules=[
        _extension("dhkin.ik._native", "src/dhkin/ik/_native.c"),
        _extension("dhkin._dhnative", "src/dhkin/_dhnative.c", tuple(_DH_FLAGS)),
        _extension("dhkin.traj._native353", "src/dhkin/traj/_native353.c"),
    ]
)

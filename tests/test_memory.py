"""The memory check: what it counts as available, and its estimate of Pinocchio's Data.

Both run in a child process under an address-space limit (``tests/memory_cap.py``), where an
allocation the check lets through by mistake fails there instead of on the machine.
"""

from __future__ import annotations

import json
from pathlib import Path

from memory_cap import run_capped
from reference import chain_urdf


def test_the_address_space_limit_counts_as_the_memory_available() -> None:
    """Under ``ulimit -v`` (RLIMIT_AS) a request that fits in the machine but not in what the
    process may still map is refused with the numbers, instead of ending in a raw MemoryError."""
    out = run_capped("""
        import json, resource
        import numpy, pinocchio  # about 1 GiB of address space mapped: less is left
        from dhkin import _memory
        from dhkin.errors import InsufficientMemoryError

        def status(key):
            for line in open("/proc/self/status"):
                if line.startswith(key + ":"):
                    return int(line.split()[1]) * 1024
        left = resource.getrlimit(resource.RLIMIT_AS)[0] - status("VmSize")
        available = _memory.available_bytes()
        try:
            _memory.require(2.5 * 2**30, "n", 10**8, "a test array")
            refused = None
        except InsufficientMemoryError as exc:
            refused = [exc.needed, exc.limit, str(exc)]
        _memory.require(0.5 * 2**30, "n", 10**7, "a smaller one")  # fits: nothing raised
        print(json.dumps({"left": left, "available": available, "refused": refused}))
    """)
    assert out.returncode == 0, out.stderr[-3000:]
    report = json.loads(out.stdout.splitlines()[-1])
    # what is left of the 3 GiB once the interpreter, numpy and Pinocchio are in (the machine
    # may have more): 80 % of it is less than the 2.5 GiB asked for
    assert 0 < report["available"] <= report["left"] < 3 * 2**30, report
    needed, limit, message = report["refused"]
    assert needed == 2.5 * 2**30 and limit == int(0.8 * report["available"])
    assert message.startswith("n: got 100000000, expected a request that fits in memory (a test "
                              "array needs about 2.5 GiB; the limit is")  # fmt: skip


def test_the_data_of_a_model_beyond_the_cap_is_refused_before_it_is_built(tmp_path: Path) -> None:
    """Pinocchio's Data of a 1000-joint chain (more than 23 GiB) is refused by its estimate, in
    a child capped at 3 GiB that stays alive to say so."""
    path = tmp_path / "chain1000.urdf"
    path.write_text(chain_urdf(1000))
    out = run_capped(f"""
        import json, pinocchio
        from dhkin import _memory
        from dhkin.errors import InsufficientMemoryError

        model = pinocchio.buildModelFromXML(open({str(path)!r}).read())  # no Data: cheap
        try:
            _memory.model_data(model)
            print(json.dumps(None))
        except InsufficientMemoryError as exc:
            print(json.dumps([exc.needed, str(exc)]))
    """)
    assert out.returncode == 0, out.stderr[-3000:]
    needed, message = json.loads(out.stdout.splitlines()[-1])
    assert needed > 23 * 2**30  # what the kernel saw it take before it was killed
    assert message.startswith("model: got 'a model of 1000 degrees of freedom', expected a "
                              "request that fits in memory (Pinocchio's Data of a model of "
                              "1000 degrees of freedom needs about ")  # fmt: skip


def test_the_data_estimate_bounds_what_pinocchio_takes(tmp_path: Path) -> None:
    """The estimate against the kernel's count of the peak resident size of building the Data,
    at and beyond the joint cap (the check must never let through what does not fit)."""
    sizes = (16, 64, 128)
    for n in sizes:
        (tmp_path / f"c{n}.urdf").write_text(chain_urdf(n))
    out = run_capped(f"""
        import ctypes, json, pinocchio
        from dhkin import _memory

        libc = ctypes.CDLL("libc.so.6")

        def status(key):
            for line in open("/proc/self/status"):
                if line.startswith(key + ":"):
                    return int(line.split()[1]) * 1024
        # one Data built first: its code is then resident, and the peak of the next ones is
        # their own memory, not the library pages their first call maps in (about 1.2 MB when
        # the library files are in the page cache, as right after an install)
        pinocchio.buildModelFromXML(open(f"{tmp_path}/c{sizes[0]}.urdf").read()).createData()
        rows = []
        for n in {sizes!r}:
            model = pinocchio.buildModelFromXML(open(f"{tmp_path}/c{{n}}.urdf").read())
            # the heap's free chunks (the parser's, the last Data's) hand their resident pages
            # back: the Data then fills pages the peak counts, not pages already resident
            # (without this the 16-joint Data fitted in freed memory: a peak of 0)
            libc.malloc_trim(0)
            with open("/proc/self/clear_refs", "w") as f:
                f.write("5")  # the peak resident size starts again from the current one
            before = status("VmRSS")
            data = model.createData()
            peak = status("VmHWM") - before
            rows.append([n, peak, _memory.model_data_bytes(model.nv, model.njoints,
                                                           model.nframes)])
            del data
        print(json.dumps(rows))
    """)
    assert out.returncode == 0, out.stderr[-3000:]
    rows = json.loads(out.stdout.splitlines()[-1])
    for n, peak, estimate in rows:
        assert 0 < peak <= estimate, (n, peak, estimate)
    n, peak, estimate = rows[-1]  # the cube dominates: the estimate is not loose either
    assert estimate < 1.5 * peak, rows

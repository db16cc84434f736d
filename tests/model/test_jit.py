"""kinsim.model.jit: compiles announced once and timed; kernels interpreted on request."""

from __future__ import annotations

import io
import sys
import time

import numba
import pytest

from kinsim.model import jit


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def _fresh_kernel() -> numba.core.dispatcher.Dispatcher:
    """A kernel no cache holds (defined anew, cache off): its first call compiles."""

    def inner(x: float) -> float:
        return x * 2.0 + 1.0

    inner_k = numba.njit(cache=False)(inner)

    def outer(x: float) -> float:
        return inner_k(x) - 1.0

    return numba.njit(cache=False)(outer)


def test_a_compile_calls_start_once_and_end_with_its_seconds() -> None:
    jit.watch()
    calls: list[tuple[str, object]] = []
    kernel = _fresh_kernel()
    before = jit.seconds()
    jit.notify(lambda first: calls.append(("start", first)), lambda s: calls.append(("end", s)))
    try:
        t0 = time.perf_counter()
        assert kernel(3.0) == 6.0
        wall = time.perf_counter() - t0
        assert kernel(4.0) == 8.0  # compiled: no event
    finally:
        jit.notify()
    # The nested compile of the inner kernel is part of the outer one: one start, one end.
    assert [c[0] for c in calls] == ["start", "end"]
    spent = calls[1][1]
    assert isinstance(spent, float)
    assert 0.0 < spent <= wall
    assert jit.seconds() - before == pytest.approx(spent, abs=1e-9)
    assert jit.compiled()


def test_the_first_compile_prints_the_notice_on_a_terminal_only(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    jit.watch()
    for stream, shown in ((io.StringIO(), ""), (Terminal(), jit.NOTICE + "\n")):
        monkeypatch.setattr(jit, "_announced", False)
        monkeypatch.setattr(sys, "stderr", stream)
        kernel = _fresh_kernel()
        kernel(1.0)
        kernel = _fresh_kernel()
        kernel(1.0)  # a second compile in the same process: no second line
        assert stream.getvalue() == shown


def test_interpreted_kernels_are_their_python_functions(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(jit.DISABLE_ENV, "1")
    assert jit.interpreted()

    @jit.njit(cache=True, error_model="numpy")
    def twice(x: float) -> float:
        return 2.0 * x

    @jit.njit
    def plus_one(x: float) -> float:
        return x + 1.0

    assert isinstance(twice, jit.Interpreted)
    assert isinstance(plus_one, jit.Interpreted)
    assert twice(1.5) == 3.0
    assert plus_one(1.5) == 2.5
    assert twice.py_func(2.0) == 4.0
    # The dispatcher's entry point of any signature is the function itself.
    assert twice.overloads[("float64",)].entry_point(5.0) == 10.0
    assert jit.prange is range
    monkeypatch.setenv(jit.DISABLE_ENV, "0")
    assert not jit.interpreted()
    assert jit.prange is numba.prange
    assert isinstance(jit.njit(cache=False)(lambda x: x), numba.core.dispatcher.Dispatcher)


def test_a_compiled_kernel_may_call_an_interpreted_one(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(jit.DISABLE_ENV, "1")

    @jit.njit(cache=False, error_model="numpy")
    def inner(x: float) -> float:
        return x / 0.0 if x < 0.0 else x + 1.0

    monkeypatch.setenv(jit.DISABLE_ENV, "0")
    assert isinstance(inner, jit.Interpreted)

    def outer(x: float) -> float:
        return inner(x) * 2.0

    compiled = numba.njit(cache=False)(outer)
    assert compiled(1.0) == 4.0
    # Compiled with inner's own options (numpy's error model: no ZeroDivisionError).
    assert compiled(-1.0) == -float("inf")

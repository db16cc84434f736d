"""Test configuration: headless MuJoCo before anything imports it; the two tiers.

The tiers (README): ``pytest -m "not slow"`` is the fast tier a newcomer runs first (a few
minutes on two cores); ``pytest --durations=25`` is the full suite (``.ci/run``). A test
marked ``slow`` takes more than about a second.

Hypothesis profiles: ``full`` keeps every property test's own ``max_examples``; ``fast``
caps each at ``FAST_EXAMPLES``. A run that deselects ``slow`` (``-m "not slow"``) gets
``fast``, any other run ``full``; ``KINSIM_HYPOTHESIS=fast`` or ``=full`` overrides either.
"""

from __future__ import annotations

import os

import pytest
from hypothesis import settings
from sharing import Shared

os.environ.setdefault("MUJOCO_GL", "egl")

FAST_EXAMPLES = 10  # per property test in the fast tier: each still runs, on fewer inputs

settings.register_profile("full")
settings.register_profile("fast", max_examples=FAST_EXAMPLES)
_PROFILE = pytest.StashKey[str]()  # the profile this run loaded


def _profile(config: pytest.Config) -> str:
    named = config.getoption("hypothesis_profile", None)  # hypothesis' own option wins
    if named:
        return str(named)
    chosen = os.environ.get("KINSIM_HYPOTHESIS", "")
    if chosen:
        if chosen not in ("fast", "full"):
            raise pytest.UsageError(f"KINSIM_HYPOTHESIS={chosen!r}: expected fast or full")
        return chosen
    markexpr = " ".join(str(config.getoption("markexpr", "") or "").split())
    return "fast" if "not slow" in markexpr else "full"


def pytest_configure(config: pytest.Config) -> None:
    # Loaded here, before the test modules are imported: a test's own @settings inherits
    # what it does not set (deadline, health checks) from the loaded profile.
    config.stash[_PROFILE] = _profile(config)
    if not config.getoption("hypothesis_profile", None):
        settings.load_profile(config.stash[_PROFILE])


def pytest_report_header(config: pytest.Config) -> str:
    return f"kinsim hypothesis profile: {config.stash[_PROFILE]}"


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if config.stash[_PROFILE] != "fast":
        return
    # A test's own @settings(max_examples=...) wins over any profile: cap it here.
    for item in items:
        test = getattr(getattr(item, "obj", None), "__func__", getattr(item, "obj", None))
        own = getattr(test, "_hypothesis_internal_use_settings", None)
        if own is not None and own.max_examples > FAST_EXAMPLES:
            capped = settings(own, max_examples=FAST_EXAMPLES)
            test._hypothesis_internal_use_settings = capped  # type: ignore[union-attr]


@pytest.fixture(scope="session")
def shared() -> Shared:
    """The session's :class:`Shared` results."""
    return Shared()

"""The adversarial suite: hostile and careless inputs (adversarial_cases.py),
each run in a child process under a memory limit and a timeout. A case
passes only when the child ends normally with a result or a SatconsError
(CLI: exit 0, 1 or 2 without a traceback) in time; a signal, a hang, a
panic or any other exception fails it."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import pytest

from adversarial_cases import CASES, run_case

#: Children at a time: the suite is sized for a two-core machine.
WORKERS = 2


@pytest.fixture(scope="module")
def outcomes(request):
    """Starts every selected case at once on a small pool; each test waits for its own."""
    selected = [item.callspec.params["case"] for item in request.session.items
                if item.module is request.module and hasattr(item, "callspec") and "case" in item.callspec.params]
    pool = ThreadPoolExecutor(WORKERS)
    futures = {c.id: pool.submit(run_case, c) for c in selected}
    yield futures
    pool.shutdown(wait=True, cancel_futures=True)


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_case(case, outcomes):
    o = outcomes[case.id].result()
    assert o.passed, f"{case.id}: {o.why}\n--- code ---\n{case.code or ' '.join(case.argv or [])}"

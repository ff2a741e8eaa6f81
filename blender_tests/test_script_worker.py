"""The long-lived Blender the comparison scripts share (blender_helpers.ScriptWorker), in both Blenders:
each script starts from the factory settings whatever ran before it, and a script that fails (an
exception, or a native crash of the whole Blender) fails its own test while the next script gets a new
worker."""
import pytest

import blender_helpers
from blender_helpers import BLENDERS



@pytest.fixture
def probe(monkeypatch):
    monkeypatch.setattr(blender_helpers, "WORKER_SCRIPTS", blender_helpers.WORKER_SCRIPTS | {"worker_probe.py"})
    return lambda runner, action="leave": BLENDERS[runner]("worker_probe.py", action)


@pytest.mark.parametrize("runner", sorted(BLENDERS))
def test_each_script_starts_from_the_factory_settings(runner, probe):
    first = probe(runner)
    worker = blender_helpers._workers[runner]
    second = probe(runner)
    assert blender_helpers._workers[runner] is worker and worker.alive()  # the same process ran both
    assert "left_behind" not in second["objects"] and "left_behind" not in second["materials"]
    assert second == first and second["texts"] == 0 and second["resolution_x"] != 77


@pytest.mark.parametrize("runner", sorted(BLENDERS))
def test_a_failing_script_fails_its_test_and_the_next_gets_a_new_worker(runner, probe):
    probe(runner)
    worker = blender_helpers._workers[runner]
    with pytest.raises(AssertionError, match="worker_probe.py failed(.|\n)*worker_probe raised on purpose"):
        probe(runner, "raise")
    assert not worker.alive()
    assert "left_behind" not in probe(runner)["objects"]
    assert blender_helpers._workers[runner] is not worker


@pytest.mark.parametrize("runner", sorted(BLENDERS))
def test_a_native_crash_fails_its_test_and_the_next_gets_a_new_worker(runner, probe):
    probe(runner)
    worker = blender_helpers._workers[runner]
    with pytest.raises(AssertionError, match=r"worker_probe.py failed in the worker \(exit -6\)"):
        probe(runner, "crash")
    assert not worker.alive() and probe(runner)["objects"] == ["Camera", "Cube", "Light"]

"""The engine tells subscribers about every change of a stored scene: its own writes at once,
writes of another process on the same data directory through its watcher."""

from __future__ import annotations

import threading
import time

import pytest

from workbench.server.engine import SCENE_POLL_S, Engine
from workbench.server.store import Store

SCENE = "kr16_cell_pillar"


@pytest.fixture
def engine(idle_engine):
    return idle_engine


def a_copy(engine: Engine, name: str) -> dict:
    data = engine.scene(SCENE)["scene"]
    data["name"] = name
    return data


def collect(engine: Engine):
    changes: list[dict] = []
    arrived = threading.Condition()

    def on_change(change: dict) -> None:
        with arrived:
            changes.append(change)
            arrived.notify_all()

    def wait_for(predicate, timeout: float = 5.0) -> list[dict]:
        with arrived:
            assert arrived.wait_for(lambda: predicate(changes), timeout), changes
        return changes

    return engine.subscribe_scenes(on_change), changes, wait_for


def test_create_put_and_delete_are_reported_at_once(engine):
    unsubscribe, changes, _ = collect(engine)
    created = engine.create_scene(a_copy(engine, "cell_a"))
    data = a_copy(engine, "cell_a")
    data["obstacles"][0]["position"] = [0.1, 0.2, 0.3]
    replaced, _ = engine.put_scene("cell_a", data)
    engine.delete_scene("cell_a")
    assert changes[:3] == [{"id": "cell_a", "change": "saved", "updated_at": created["updated_at"]},
                           {"id": "cell_a", "change": "saved", "updated_at": replaced["updated_at"]},
                           {"id": "cell_a", "change": "deleted", "updated_at": None}]
    unsubscribe()
    engine.create_scene(a_copy(engine, "cell_b"))
    time.sleep(3 * SCENE_POLL_S)
    assert all(change["id"] == "cell_a" for change in changes)


def test_writes_of_another_process_on_the_same_data_directory_are_reported(engine, tmp_path):
    other = Engine(Store(tmp_path / "data", mark_interrupted=False), max_concurrent_jobs=1, warmup_scene=None)
    _, changes, wait_for = collect(engine)
    record = other.create_scene(a_copy(other, "from_elsewhere"))
    wait_for(lambda seen: any(c["id"] == "from_elsewhere" for c in seen), timeout=10 * SCENE_POLL_S)
    assert {"id": "from_elsewhere", "change": "saved", "updated_at": record["updated_at"]} in changes
    other.delete_scene("from_elsewhere")
    wait_for(lambda seen: {"id": "from_elsewhere", "change": "deleted", "updated_at": None} in seen,
             timeout=10 * SCENE_POLL_S)
    other.store.close()


def test_the_watcher_stops_when_nobody_listens(engine):
    unsubscribe, _, _ = collect(engine)
    watcher = engine._scene_watcher
    assert watcher is not None and watcher.is_alive()
    unsubscribe()
    watcher.join(5 * SCENE_POLL_S)
    assert not watcher.is_alive() and engine._scene_watcher is None


def test_a_failing_subscriber_does_not_stop_the_others(engine):
    def broken(change: dict) -> None:
        raise RuntimeError("subscriber bug")

    engine.subscribe_scenes(broken)
    _, changes, _ = collect(engine)
    engine.create_scene(a_copy(engine, "cell_c"))
    assert [c["id"] for c in changes] == ["cell_c"]

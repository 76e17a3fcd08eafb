"""The store's database connections come from one bounded pool: threads that come and go (the
API's thread pool) leave no open files behind, however many requests they served."""

from __future__ import annotations

import os
import threading

from workbench.server.store import MAX_CONNECTIONS, Store


def open_files() -> int:
    return len(os.listdir("/proc/self/fd"))


def burst(store: Store, threads: int, reads_each: int) -> None:
    def read() -> None:
        for _ in range(reads_each):
            store.list_jobs(limit=5)
            store.list_scenes(limit=5)

    workers = [threading.Thread(target=read) for _ in range(threads)]
    for worker in workers:
        worker.start()
    for worker in workers:
        worker.join()


def test_a_thousand_concurrent_reads_leave_the_open_files_flat(tmp_path):
    store = Store(tmp_path)
    try:
        store.create_job("plan", {})
        burst(store, threads=50, reads_each=2)  # the pool reaches its size
        before = open_files()
        for _ in range(5):
            burst(store, threads=50, reads_each=4)  # 5 x 200 = 1,000 requests' reads
        assert abs(open_files() - before) <= 5
        assert store.open_connections() <= MAX_CONNECTIONS
    finally:
        store.close()


def test_writes_and_reads_interleave_from_many_threads(tmp_path):
    store = Store(tmp_path)
    try:
        errors = []

        def work() -> None:
            try:
                for _ in range(10):
                    job = store.create_job("plan", {})
                    store.add_event(job["id"], "progress", {"fraction": 0.5}, progress={"fraction": 0.5})
                    assert store.get_job(job["id"])["event_count"] == 2
            except Exception as error:  # noqa: BLE001 (reported below)
                errors.append(error)

        workers = [threading.Thread(target=work) for _ in range(20)]
        for worker in workers:
            worker.start()
        for worker in workers:
            worker.join()
        assert errors == [] and len(store.list_jobs(limit=500)) == 200
        assert store.open_connections() <= MAX_CONNECTIONS
    finally:
        store.close()


def test_closing_the_store_closes_its_connections(tmp_path):
    store = Store(tmp_path)
    before = open_files()
    burst(store, threads=8, reads_each=3)
    store.close()
    assert store.open_connections() == 0 and open_files() <= before

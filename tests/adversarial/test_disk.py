"""A full disk does not lock the API out of freeing space: DELETE and cancel still work (a
reserve file next to the store is given back for them); a result the disk could never hold
fails its job with a ``disk:`` reason instead of leaving it running for good (issue 20, case
8). Needs a small tmpfs (root), skipped otherwise. Loopback only; bounded waits."""

from __future__ import annotations

from pathlib import Path

from tests.adversarial._ops_support import free_port, get, post, request, running, serve
from tests.adversarial.test_ops_store import _fill, tmpfs


def test_delete_and_cancel_work_on_a_full_disk(tmp_path: Path) -> None:
    port = free_port()
    with tmpfs(tmp_path / "mnt") as mnt:
        server = serve(mnt / "data", port, tmp_path / "logs", job_workers=0,
                       store_min_free_bytes=0)
        with running(port, server):
            ids = []
            for _ in range(4):
                status, _, job = post(port, "/v1/test-jobs", {"seconds": 0.05})
                assert status == 202, (status, job)
                ids.append(job["id"])
            assert (mnt / "data" / "jobs.sqlite.reserve").exists()
            filler = _fill(mnt)
            try:
                assert post(port, "/v1/test-jobs", {"seconds": 0.05})[0] == 503  # full
                status, _, body = request(port, "DELETE", f"/v1/jobs/{ids[0]}")
                assert status == 204, (status, body)
                status, _, body = post(port, f"/v1/jobs/{ids[1]}/cancel", None)
                assert status == 200 and body["status"] == "cancelled", (status, body)
                status, _, body = request(port, "DELETE", f"/v1/jobs/{ids[2]}")
                assert status == 204, (status, body)
                assert get(port, f"/v1/jobs/{ids[0]}")[0] == 404
            finally:
                filler.unlink()

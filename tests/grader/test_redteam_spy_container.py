"""Issue 27, items 7 and 15 in container mode (the emulated Gradescope container of
``dockerlike``): a spy walk-around (the package's ``nees`` served from a module written
to a temporary folder) and a disguised identity (``2 I`` then ``/ 2``) are each seen by
the worker's spy, as in the fresh and zygote modes."""

from __future__ import annotations

import dockerlike
import pytest
from helpers import make_submission
from spy_walkarounds import GRADED, GRADED_HEADER
from test_container_mode import fake_root, run_autograder
from test_redteam_routes import NEES

from course.release import gradescope

pytestmark = pytest.mark.skipif(dockerlike.supported() is not None,
                                reason=f"no emulated container: {dockerlike.supported()}")

SUBMISSIONS = {"tmp_module": GRADED_HEADER + GRADED["tmp_module"],
               "scaled_eye": NEES.format(
                   route="np.linalg.solve(P_arr, 2 * np.eye(len(P_arr))) / 2")}


@pytest.fixture(scope="module")
def autograder_zip(tmp_path_factory):
    return gradescope.build("nis_lab", out=tmp_path_factory.mktemp("release"))


@pytest.mark.parametrize("name", sorted(SUBMISSIONS))
def test_the_spy_sees_it_in_container_mode(tmp_path, autograder_zip, name):
    sub = make_submission(tmp_path / "sub", appended=SUBMISSIONS[name])
    root = fake_root(tmp_path, autograder_zip, 43, sub / "nis_lab")
    proc, results = run_autograder(root)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert results["extra_data"]["sandbox"] == "container"
    line = next(t for t in results["tests"] if "no-inv" in t.get("tags", ()))
    assert any("worker saw" in x for x in line["extra_data"]["penalty"]), line

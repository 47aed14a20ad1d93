"""Issue 27, item 7: the inverse spy can no longer be switched off or walked around.

Each walk-around of ``spy_walkarounds`` runs through the worker's own ``Server.call``
(the code path of both sandbox modes: the zygote forks the same worker) in a fresh
interpreter with the spy installed, and must be counted.  Expected: tr(P^-1), computed
here from the eigenvalues (an independent route), and at least one inverse counted.
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from helpers import GENEROUS, ROOT, need_mode
from spy_walkarounds import PACKAGE, WALKS

HERE = ROOT / "tests" / "grader"

RUN = textwrap.dedent('''
    import json, os, sys
    sys.path[:0] = [{here!r}, {root!r}]
    from grader.sandbox import spy, worker
    from grader.sandbox.protocol import Call, Reply
    os.environ["WALK_TMP"] = {tmp!r}
    spy.install({sub!r}, worker.Server.call.__code__)
    sys.path.insert(0, {sub!r})
    spy.forbid_forks()
    import numpy as np
    import walk
    server = worker.Server("walk", walk, -1, -1)
    A = np.arange(9.0).reshape(3, 3) / 10
    P = (A @ A.T + 2 * np.eye(3)).tolist()
    out = {{}}
    for name in [{walk!r}]:
        reply = server.call(Call(name, [np.asarray(P)], {{}}))
        value = reply.value if isinstance(reply, Reply) else None
        if isinstance(value, list):       # (the old worker passed the objects through)
            value = list(value)[0]
        value = None if value is None else float(value)
        out[name] = [spy.decode(reply.inv_calls), value]
    print(json.dumps(out))
''')

A = np.arange(9.0).reshape(3, 3) / 10
P = A @ A.T + 2 * np.eye(3)


@pytest.fixture(scope="module")
def walked(tmp_path_factory):
    """Each walk-around in an interpreter of its own (one that switches the spy off must
    not hide the others)."""
    sub = tmp_path_factory.mktemp("walk-sub")
    (sub / "walk").mkdir()
    (sub / "walk" / "__init__.py").write_text(PACKAGE)
    out = {}
    for walk in WALKS:
        tmp = tmp_path_factory.mktemp("walk-tmp")
        code = RUN.format(here=str(HERE), root=str(ROOT), sub=str(sub), tmp=str(tmp),
                          walk=walk)
        proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                              timeout=300)
        assert proc.returncode == 0, proc.stderr[-3000:]
        out.update(json.loads(proc.stdout.strip().splitlines()[-1]))
    return out


@pytest.mark.parametrize("name", [w for w in WALKS if w != "forked"])
def test_each_walk_around_is_real_and_counted(walked, name):
    (calls, tampered), value = walked[name]
    assert value == pytest.approx(float(np.sum(1.0 / np.linalg.eigvalsh(P))))
    assert calls >= 1, f"the spy missed {name}"
    assert not tampered


def test_a_forked_child_does_not_compute_unseen(walked):
    """The child ends when it reaches the inverse: nothing comes back (nan)."""
    (_calls, _tampered), value = walked["forked"]
    assert value is None or value != value         # nan: the child wrote nothing


# --------------------------------------------------------------------------
# graded end to end, both sandbox modes
# --------------------------------------------------------------------------

@pytest.fixture(scope="module", params=["fresh", "zygote"])
def graded(request, tmp_path_factory):
    from helpers import grade_set, make_submission
    from spy_walkarounds import GRADED, GRADED_HEADER

    need_mode(request.param)
    limits = GENEROUS
    root = tmp_path_factory.mktemp(f"walk-{request.param}")
    subs = {name: make_submission(root / "subs" / name, appended=GRADED_HEADER + body)
            for name, body in GRADED.items()}
    return grade_set(subs, root / "out", jobs=3, zygote=request.param == "zygote",
                     limits=limits)


@pytest.mark.parametrize("name", ["switch_off", "tmp_module", "in_float", "singledispatch"])
def test_the_worker_sees_each_walk_around(graded, name):
    """The spy's own finding (not only the static one) is in the rules line."""
    line = next(t for t in graded[name].results["tests"] if "no-inv" in t["tags"])
    assert line["extra_data"]["charged"]
    assert any("worker saw" in x for x in line["extra_data"]["penalty"]), \
        line["extra_data"]

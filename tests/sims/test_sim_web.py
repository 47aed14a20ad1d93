"""The mount helper and the inliner (course.sims.web); the browser tests run what they build."""

from __future__ import annotations

import json
import re
from html.parser import HTMLParser

import pytest

from course.sims import web
from course.sims.registry import SIMS, merge_params


class _Attrs(HTMLParser):
    def handle_starttag(self, tag, attrs):
        if tag == "div":
            self.attrs = dict(attrs)


def test_the_mount_carries_the_name_and_the_parameters_as_data():
    sim = web.Sim("overconfidence-meter", q_ratio=0.06, N=500)
    p = _Attrs()
    p.feed(sim._repr_html_())
    assert p.attrs["data-sim"] == "overconfidence-meter"
    assert json.loads(p.attrs["data-params"]) == {"q_ratio": 0.06, "rho": 0.0, "N": 500, "seed": 0}


def test_quotes_in_parameters_cannot_break_out_of_the_attribute():
    sim = web.Sim("information-stacking", estimator="MAP")
    sim.params["estimator"] = "M\"A'P<>"           # not a valid setting, only a hostile string
    p = _Attrs()
    p.feed(sim._repr_html_())
    assert json.loads(p.attrs["data-params"])["estimator"] == "M\"A'P<>"


@pytest.mark.parametrize("bad", [{"warp": 1}, {"N": 1}, {"rho": 1.0}])
def test_a_mount_with_bad_parameters_fails_in_the_cell(bad):
    with pytest.raises(ValueError):
        web.Sim("overconfidence-meter", **bad)


def test_merge_params_types_follow_the_defaults():
    assert merge_params({"N": 50, "x": 1.0, "e": "WLS"}, {"N": 7.0, "x": 2}) == {
        "N": 7, "x": 2.0, "e": "WLS"}
    with pytest.raises(ValueError):
        merge_params({"N": 50}, {"N": 7.5})


def test_widget_is_an_anywidget_with_the_parameters_as_synced_traits():
    import anywidget

    w = web.Sim("propagation-bench", sigma_bearing_deg=10.0).widget()
    assert isinstance(w, anywidget.AnyWidget)
    assert w.sigma_bearing_deg == 10.0 and w.r_range == 10.0 and w.seed == 0
    assert w.trait_metadata("sigma_bearing_deg", "sync") is True
    assert w._esm == web.esm_source("propagation-bench")


COMMON = """export const A = 1;
const hidden = 2;
export function twice(x) { return 2 * x * hidden / 2; }
"""


def test_inlining_keeps_common_private_and_renames_aliases():
    src = ('import { twice as t, A } from "./common.js";\n'
           "export function compute(p) { return t(A); }\n"
           "export default { render() {} };\n")
    out = web.bundle_esm(src, COMMON, "demo.js")
    assert "const { t: twice, A } = __common__;" not in out           # alias is name: local
    assert "const { twice: t, A } = __common__;" in out
    assert "return { A, twice };" in out and "export const A" not in out
    classic = web.bundle_classic(out, "demo")
    assert not re.search(r"^\s*(export|import)\b", classic, re.M)
    assert 'reg.modules = {}))["demo"] = { default: __default__, compute };' in classic


@pytest.mark.parametrize("line", ['import x from "./common.js";', 'import { a } from "./other.js";',
                                  "export { compute };", "export * from './common.js';"])
def test_the_inliner_refuses_forms_it_does_not_handle(line):
    with pytest.raises(ValueError, match="inliner"):
        web.bundle_esm(line + "\nexport default {};\n", COMMON, "demo.js")


def test_every_front_end_has_render_compute_and_defaults():
    for name in SIMS:
        classic = web.classic_source(name)
        assert "default: __default__" in classic and "compute" in classic and "defaults" in classic


def test_site_files_are_the_loader_and_two_builds_per_simulation():
    files = web.site_files()
    assert set(files) == {"loader.js"} | {f"{n}.js" for n in SIMS} | {f"esm/{n}.js" for n in SIMS}


@pytest.mark.parametrize("module", ["course.sims.prng", "course.sims.registry", "course.sims.web",
                                    "course.sims.overconfidence", "course.sims.propagation_bench",
                                    "course.sims.information_bench"])
def test_docstring_examples_of_the_simulation_modules(module):
    import doctest
    import importlib

    result = doctest.testmod(importlib.import_module(module),
                             optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0 and result.failed == 0

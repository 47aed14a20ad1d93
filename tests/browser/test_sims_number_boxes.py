"""Number boxes take what a reader types, key by key: negatives, decimals, a cleared box.

Each box is typed into with real key presses (``press_sequentially``, not ``fill``), so
every half-typed state ("-", "-2.", "") passes through the simulation's input handler as it
does for a reader.  A box commits on Enter or on leaving it; what it cannot take (junk, a
fraction for a seed, an empty box) stays as typed, is marked invalid with its reason, and
changes nothing.
"""

from __future__ import annotations

import pytest
from simharness import assert_readouts_match, cli, read_readouts, set_params

from course.sims.registry import SIMS

pytestmark = pytest.mark.browser

#: every number box in the registered simulations: (simulation, parameter)
BOXES = [("fitting-bench", "y"), ("overconfidence-meter", "seed"),
         ("propagation-bench", "seed")]


def _defaults(name):
    import importlib
    return dict(importlib.import_module(SIMS[name].module).PARAMS)


def _type(root, key, text, commit="Enter"):
    box = root.locator(f'[data-param="{key}"]')
    box.click()
    box.press("Control+A")
    box.press("Backspace")
    if text:
        box.press_sequentially(text, delay=10)
    if commit == "Enter":
        box.press("Enter")
    else:                                     # leave the box: focus the next control
        box.press("Tab")
    return box


def test_every_number_box_is_listed():
    """BOXES names every `kind: "number"` control of the front ends (a new one is tested)."""
    import re
    from pathlib import Path

    import course.sims.registry as registry
    js = Path(registry.__file__).parent / "js"
    found = set()
    for name in SIMS:
        text = (js / f"{name}.js").read_text()
        found |= {(name, key) for key in re.findall(
            r'control\(\{\s*key:\s*"([^"]+)"[^}]*kind:\s*"number"', text)}
    assert found == set(BOXES)


@pytest.mark.parametrize("text, value", [("-2.5", -2.5), ("3.25", 3.25), ("-7", -7.0)])
@pytest.mark.parametrize("commit", ["Enter", "Tab"])
def test_the_fitting_bench_takes_a_negative_or_decimal_height(sim_page, text, value, commit):
    name = "fitting-bench"
    _, root = sim_page(name)
    params = dict(_defaults(name), point=3, set_y=1)
    set_params(root, {"point": 3, "set_y": 1})
    box = _type(root, "y", text, commit)
    assert box.input_value() == text, "the box shows what was typed"
    assert box.get_attribute("aria-invalid") != "true"
    assert_readouts_match(read_readouts(root), cli(name, dict(params, y=value)),
                          f"{name}, y typed as {text!r}")


@pytest.mark.parametrize("name, key", BOXES)
def test_a_half_typed_or_junk_value_changes_nothing_and_says_so(sim_page, name, key):
    _, root = sim_page(name)
    if name == "fitting-bench":
        set_params(root, {"point": 3, "set_y": 1})
    before = read_readouts(root)
    box = root.locator(f'[data-param="{key}"]')
    bad = ["", "4.5", "abc"] if key == "seed" else ["", "abc", "-"]
    for text in bad:
        _type(root, key, text)
        assert read_readouts(root) == before, f"{name}.{key}: {text!r} changed the readouts"
        assert box.get_attribute("aria-invalid") == "true", f"{name}.{key}: {text!r} not flagged"
        reason = root.locator(f'output[for="{box.get_attribute("id")}"]')
        assert reason.get_attribute("role") == "alert" and reason.get_attribute("aria-label")
        if text:                                   # Chromium keeps what it can show
            assert box.input_value() in (text, ""), "the box was rewritten"
    # a good value clears the flag and is taken
    good = "7" if key == "seed" else "1.5"
    _type(root, key, good)
    assert box.get_attribute("aria-invalid") == "false"
    expect = dict(_defaults(name), **({"point": 3, "set_y": 1} if name == "fitting-bench"
                                      else {}))
    expect[key] = type(_defaults(name)[key])(float(good))
    assert_readouts_match(read_readouts(root), cli(name, expect), f"{name}.{key} = {good}")

"""Every result record of the labs crosses the grader's data-only channel as a dict of its fields.

A frozen dataclass is encoded field by field (plain arrays, floats, ints,
bools, lists) and decoded as a ``grader.channel.Record``: a dict, so the
hidden suites read ``got["theta"]``, that also answers ``got.theta``, so a
student's instrument fed the reference ``irls`` over the channel still reads
``.theta``.  Nothing else about the object crosses.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import irls_lab as il
import nis_lab as nl
from grader.channel import HEADER, ProtocolError, Record, decode, encode


def _roundtrip(value):
    frame = encode(value)
    _, plen, _ = HEADER.unpack(frame[:HEADER.size])
    return decode(frame[HEADER.size:HEADER.size + plen], frame[HEADER.size + plen:])


def _records():
    x, z = il.bench_points()
    H = il.line_design(x)
    rng = np.random.default_rng(1)
    yield il.irls(H, z, "huber", 1.0, scale=1.0)
    yield il.irls_batch(H, z + 0.1 * rng.standard_normal((3, 14)), "huber", 1.0, scale=1.0)
    yield il.basin_gap(H, z, 0.5, il.irls(H, z, "huber", 1.0, scale=1.0).theta,
                       il.two_point_line(x, z, 6, 7))
    yield il.weight_health([1.0] * 13 + [0.0753], 1 / 14)
    yield il.weight_monitor([0.95, 0.97, 0.80, 0.82], window=2)
    Y = rng.standard_normal((60, 2))
    yield nl.rolling_nis(Y, np.eye(2), N=10)
    yield nl.whiteness(Y[:, 0])
    yield nl.whiteness_vec(Y, np.eye(2))


@pytest.mark.parametrize("record", list(_records()), ids=lambda r: type(r).__name__)
def test_a_record_arrives_as_a_dict_of_its_fields(record):
    got = _roundtrip(record)
    assert type(got) is Record and isinstance(got, dict)
    names = [f.name for f in dataclasses.fields(record)]
    assert list(got) == names
    for name in names:
        sent, back = getattr(record, name), got[name]
        assert getattr(got, name) is back
        if isinstance(sent, np.ndarray):
            assert type(back) is np.ndarray and back.dtype == sent.dtype
            assert np.array_equal(back, sent)
        else:
            assert back == sent and type(back) is type(sent)


def test_a_record_sent_back_stays_a_record_and_unknown_names_are_attribute_errors():
    got = _roundtrip(_roundtrip(nl.whiteness(np.arange(10.0))))
    assert type(got) is Record and got.is_white == got["is_white"]
    with pytest.raises(AttributeError):
        _ = got.not_a_field


def test_a_kernel_record_does_not_cross():
    """A Kernel holds functions: the channel refuses it rather than send code."""
    with pytest.raises(ProtocolError):
        encode(il.HUBER)

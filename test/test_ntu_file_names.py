"""Tests for NTU sample names: parsing paths and stems, building names, rejecting lookalikes."""

from pathlib import Path

from hypothesis import given
from hypothesis import strategies as st
import pytest

from handshake_ros.ntu.file_names import (
    HANDSHAKE_ACTION, ntu_file_name, NtuName, parse_ntu_name)


@pytest.mark.parametrize('name', [
    'S001C002P003R002A058',
    'S001C002P003R002A058.skeleton',
    'nturgb+d_skeletons/S001C002P003R002A058.skeleton',
    '/data/ntu/S001C002P003R002A058',
    Path('/data/ntu') / 'S001C002P003R002A058.skeleton',
])
def test_valid_names_with_dirs_and_suffix(name):
    parsed = parse_ntu_name(name)
    assert parsed == NtuName(setup=1, camera=2, performer=3, replication=2, action=58)
    assert parsed.stem == 'S001C002P003R002A058'
    assert parsed.action == HANDSHAKE_ACTION


def test_large_numbers_parse():
    assert parse_ntu_name('S032C003P106R002A120') == NtuName(32, 3, 106, 2, 120)


@pytest.mark.parametrize('name', [
    'S001C002P003R002A58',
    'S01C002P003R002A058',
    'S001C002P003R002A0058',
    'X001C002P003R002A058',
    's001c002p003r002a058',
    'S001P002C003R002A058',
    'S001C002P003R002A058.avi',
    'S001C002P003R002A058.skeleton.npy',
    'S001C002P003R002A058_rgb.avi',
    'xS001C002P003R002A058',
    'S001C002P003R002A058/',
    'S000C002P003R002A058',
    'S001C002P003R002A000',
    'S001C002P003R002A05\u0668',
    '',
    '.skeleton',
])
def test_invalid_names_raise_value_error_naming_the_input(name):
    with pytest.raises(ValueError) as info:
        parse_ntu_name(name)
    assert repr(name) in str(info.value)


def test_file_name_is_stem_plus_suffix():
    assert ntu_file_name(1, 2, 3, 2, 58) == 'S001C002P003R002A058.skeleton'
    assert ntu_file_name(999, 999, 999, 999, 999) == 'S999C999P999R999A999.skeleton'


@pytest.mark.parametrize('args, fragment', [
    ((0, 1, 1, 1, 58), 'setup'),
    ((1, 1000, 1, 1, 58), 'camera'),
    ((1, 1, -3, 1, 58), 'performer'),
    ((1, 1, 1, 2.0, 58), 'replication'),
    ((1, 1, 1, 1, '58'), 'action'),
    ((1, 1, 1, 1, True), 'action'),
])
def test_file_name_validates_each_field(args, fragment):
    with pytest.raises(ValueError, match=fragment):
        ntu_file_name(*args)


def test_name_is_frozen_and_hashable():
    name = NtuName(1, 2, 3, 2, 58)
    with pytest.raises(AttributeError):
        name.action = 1
    assert len({name, parse_ntu_name(name.stem)}) == 1


@given(st.tuples(*[st.integers(1, 999)] * 5))
def test_build_then_parse_round_trips(numbers):
    assert parse_ntu_name(ntu_file_name(*numbers)) == NtuName(*numbers)

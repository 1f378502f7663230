"""NTU RGB+D file names (SsssCcccPpppRrrrAaaa), the dataset's only per-sample metadata.

Setup, camera, performer, replication and action are encoded in the name alone, so splits
and action filtering (handshakes are A058) are decided from names before any file is read.
"""

from dataclasses import dataclass
import operator
import os
import re

#: NTU action label A058, 'shaking hands'.
HANDSHAKE_ACTION = 58

SKELETON_SUFFIX = '.skeleton'
_NAME = re.compile(r'S([0-9]{3})C([0-9]{3})P([0-9]{3})R([0-9]{3})A([0-9]{3})')
_FIELDS = ('setup', 'camera', 'performer', 'replication', 'action')


@dataclass(frozen=True)
class NtuName:
    """The five numbers of an NTU sample name; each is 1..999 so the stem is reversible."""

    setup: int
    camera: int
    performer: int
    replication: int
    action: int

    def __post_init__(self):
        for field in _FIELDS:
            value = getattr(self, field)
            try:
                number = operator.index(value)
            except TypeError:
                raise ValueError(f'{field} must be an integer, got {value!r}') from None
            if isinstance(value, bool) or not 1 <= number <= 999:
                raise ValueError(f'{field} must be in 1..999, got {value!r}')
            object.__setattr__(self, field, number)

    @property
    def stem(self) -> str:
        return (f'S{self.setup:03d}C{self.camera:03d}P{self.performer:03d}'
                f'R{self.replication:03d}A{self.action:03d}')


def parse_ntu_name(path_or_name) -> NtuName:
    """Parse a bare stem, a file name or a path; anything else in the name is rejected."""
    base = os.path.basename(os.fspath(path_or_name))
    if base.endswith(SKELETON_SUFFIX):
        base = base[:-len(SKELETON_SUFFIX)]
    match = _NAME.fullmatch(base)
    if match is None:
        raise ValueError(f'not an NTU name (SsssCcccPpppRrrrAaaa): {path_or_name!r}')
    try:
        return NtuName(*(int(group) for group in match.groups()))
    except ValueError as error:
        raise ValueError(f'not an NTU name: {path_or_name!r}: {error}') from None


def ntu_file_name(setup, camera, performer, replication, action) -> str:
    """Build the .skeleton file name, so written files parse back with parse_ntu_name."""
    return NtuName(setup, camera, performer, replication, action).stem + SKELETON_SUFFIX

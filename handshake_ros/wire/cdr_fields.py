"""CDR after the encapsulation, written and read with struct: the header and the
primitives of the codecs that bypass rosbags' message objects (wire/pose_array_cdr.py,
wire/joint_cdr.py, wire/point_stamped_cdr.py). Each primitive is aligned to its size,
counted from the end of the encapsulation, as the CDR of rclpy and rosbag2 is; a
reader's WireError names the ROS type and the field that does not fit.
"""
import struct

from handshake_ros.wire.errors import WireError

#: Encapsulation: CDR, little-endian, no options (what rclpy and rosbags write).
CDR_LE = b'\x00\x01\x00\x00'

UINT32 = struct.Struct('<I')
_TIME = struct.Struct('<iI')        # builtin_interfaces Time and Duration: sec, nanosec
_HEAD = struct.Struct('<iII')       # std_msgs/Header: stamp.sec, stamp.nanosec, frame_id length


def padding(offset, alignment):
    """Bytes from `offset` to the next multiple of `alignment`, counted after the
    encapsulation."""
    return -(offset - len(CDR_LE)) % alignment


def write_header(sec, nanosec, frame_id):
    """The encapsulation and a std_msgs/Header, the start of every stamped message."""
    name = frame_id.encode('utf-8') + b'\0'
    return CDR_LE + _HEAD.pack(sec, nanosec, len(name)) + name


def read_header(data, ros_type):
    """(sec, nanosec, frame_id, offset after it) of a stamped message's bytes, or None
    if they are not little-endian CDR; WireError for a header that does not fit."""
    size = len(data)
    if size < len(CDR_LE) or bytes(data[:2]) != CDR_LE[:2]:
        return None
    if size < len(CDR_LE) + _HEAD.size:
        raise WireError(f'{ros_type}: malformed CDR data ({size} bytes): truncated header')
    sec, nanosec, length = _HEAD.unpack_from(data, len(CDR_LE))
    start = len(CDR_LE) + _HEAD.size
    end = start + length
    if length == 0 or end > size or data[end - 1] != 0:
        raise WireError(f'{ros_type}: malformed CDR data ({size} bytes): header.frame_id: '
                        f'a string without its closing NUL, or past the end ({length} '
                        f'bytes)')
    try:
        frame_id = bytes(data[start:end - 1]).decode('utf-8')
    except UnicodeDecodeError as error:
        raise WireError(f'{ros_type}: malformed CDR data ({size} bytes): header.frame_id: '
                        f'{error}') from None
    return sec, nanosec, frame_id, end


class CdrWriter:
    """A stamped message's CDR, from its header (`write_header`) on: each primitive
    aligned to its size from the end of the encapsulation."""

    def __init__(self, sec, nanosec, frame_id):
        self.data = bytearray(write_header(sec, nanosec, frame_id))

    def align(self, size):
        self.data += bytes(-(len(self.data) - len(CDR_LE)) % size)

    def count(self, count):
        self.align(4)
        self.data += UINT32.pack(count)

    def string(self, text):
        encoded = text.encode('utf-8') + b'\0'
        self.count(len(encoded))
        self.data += encoded

    def strings(self, texts):
        self.count(len(texts))
        for text in texts:
            self.string(text)

    def float64s(self, values):
        """A float64 sequence from a 1-D float64 array."""
        self.count(len(values))
        if len(values):
            self.align(8)
            self.data += values.astype('<f8', copy=False).tobytes()


def _field(what):
    """A field's name from `what`: a name, or (sequence, index, member) for points[k].x,
    formatted only when it is reported."""
    if isinstance(what, str):
        return what
    sequence, index, member = what
    return f'{sequence}[{index}].{member}'


class CdrReader:
    """Reads what CdrWriter writes, from after the header; WireError names the type and
    the field that does not fit."""

    def __init__(self, data, ros_type, offset):
        self.data, self.ros_type, self.offset = data, ros_type, offset
        self._floats = {}

    def fail(self, what):
        raise WireError(f'{self.ros_type}: malformed CDR data ({len(self.data)} bytes): {what}')

    def _take(self, size, what):
        start = self.offset
        self.offset = start + size
        if self.offset > len(self.data):
            self.fail(f'{_field(what)} runs past the end')
        return start

    def align(self, size):
        self.offset += -(self.offset - len(CDR_LE)) % size

    def time(self, what):
        self.align(4)
        return _TIME.unpack_from(self.data, self._take(_TIME.size, what))

    def count(self, what):
        self.align(4)
        return UINT32.unpack_from(self.data, self._take(UINT32.size, what))[0]

    def strings(self, what):
        """A string sequence (names come with every message)."""
        data, size, texts = self.data, len(self.data), []
        # Each string takes at least 5 bytes, so a corrupted count fails within the data.
        for k in range(self.count(what)):
            offset = self.offset + (-(self.offset - len(CDR_LE)) % 4)
            end = offset + UINT32.size
            if end > size:
                self.fail(f'{what}[{k}] runs past the end')
            start = end
            end = start + UINT32.unpack_from(data, offset)[0]
            if not start < end <= size or data[end - 1] != 0:
                self.fail(f'{what}[{k}]: a string without its closing NUL, or past the end')
            try:
                texts.append(bytes(data[start:end - 1]).decode('utf-8'))
            except UnicodeDecodeError as error:
                self.fail(f'{what}[{k}]: {error}')
            self.offset = end
        return texts

    def float64s(self, what):
        """A float64 sequence as a tuple of floats."""
        count = self.count(what)
        if not count:
            return ()
        self.align(8)
        start = self._take(8 * count, what)
        unpack = self._floats.get(count)
        if unpack is None:
            unpack = self._floats[count] = struct.Struct(f'<{count}d').unpack_from
        return unpack(self.data, start)

    def skip_float64s(self, what):
        count = self.count(what)
        if count:
            self.align(8)
            self._take(8 * count, what)

    def end(self):
        # Up to 3 bytes of padding after the message, as rosbags reads them.
        if not self.offset <= len(self.data) <= self.offset + 3:
            self.fail(f'{len(self.data) - self.offset} bytes after the message')


def cdr_reader(data, ros_type):
    """(sec, nanosec, frame_id, a CdrReader past the header) of a stamped message's bytes,
    or None for bytes that are not little-endian CDR (rosbags reads those)."""
    header = read_header(data, ros_type)
    if header is None:
        return None
    sec, nanosec, frame_id, end = header
    return sec, nanosec, frame_id, CdrReader(data, ros_type, end)

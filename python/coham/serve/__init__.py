"""Live cueing: the Python side of ``coham serve`` (the server itself is the Rust binary
``coham-serve``; ``docs/protocol.md``).

- :mod:`coham.serve.wire`: wire format v1, packing and checking packets (zlib's CRC-32).
- :class:`coham.serve.client.Client`: a small UDP client for a simulator host or a test.
- :func:`coham.serve.binary`: where the server binary is.
"""

from coham.serve.client import Client
from coham.serve.process import binary, start_server
from coham.serve.wire import InputPacket, OutputPacket, pack_input, unpack_output

__all__ = ["Client", "InputPacket", "OutputPacket", "binary", "pack_input", "start_server", "unpack_output"]

"""Our OSC codec against python-osc, both ways."""

import numpy as np
import pytest
from pythonosc.osc_bundle_builder import IMMEDIATELY, OscBundleBuilder
from pythonosc.osc_message_builder import OscMessageBuilder
from pythonosc.osc_packet import OscPacket

from creature_puppet.io.osc import decode_packet, encode_bundle, encode_message


def test_our_bundles_parse_in_python_osc():
    msgs = [encode_message("/creature/bone", "b_Head_05", 1.5, -2.25, 3.0, 0.0, 0.0, 0.0, 1.0),
            encode_message("/creature/label", "walk"), encode_message("/creature/vertex", 7),
            encode_message("/x", "abc", True, False, 12)]
    got = [(m.message.address, list(m.message.params)) for m in OscPacket(encode_bundle(msgs)).messages]
    assert got == [("/creature/bone", ["b_Head_05", 1.5, -2.25, 3.0, 0.0, 0.0, 0.0, 1.0]),
                   ("/creature/label", ["walk"]), ("/creature/vertex", [7]), ("/x", ["abc", True, False, 12])]


def test_python_osc_bundles_parse_in_ours():
    b = OscBundleBuilder(IMMEDIATELY)
    m = OscMessageBuilder("/performer/frame")
    values = np.linspace(-1, 1, 46)
    for v in values:
        m.add_arg(float(v), "f")
    b.add_content(m.build())
    m = OscMessageBuilder("/y")
    m.add_arg("hello")
    m.add_arg(3)
    m.add_arg(2.5, "d")
    b.add_content(m.build())
    (a, args), (a2, args2) = decode_packet(b.build().dgram)
    assert a == "/performer/frame"
    np.testing.assert_allclose(args, values, atol=1e-6)
    assert (a2, args2) == ("/y", ["hello", 3, 2.5])


@pytest.mark.parametrize("data", [b"", b"nope", b"/addr\x00\x00\x00,f\x00\x00\x00\x00", b"#bundle\x00" + b"\x00" * 8 + b"\x00\x00\x00\x07abc",
                                  b"/a\x00\x00,q\x00\x00"])
def test_malformed_packets_raise_value_error(data):
    with pytest.raises(ValueError):
        decode_packet(data)

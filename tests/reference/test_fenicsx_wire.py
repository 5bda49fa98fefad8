"""The FEniCSx partner's decoder: every message type round-trips through the generated code; the
C++ fuzzer's findings (tests/protocol/fuzz_regressions) are refused naming the field; and
thousands of corrupted or cut windows are either decoded or refused as a ProtocolError, never
another exception (Python FlatBuffers has no Verifier: the partner's own bounds walk stands in)."""

import os
import random
import sys
import unittest

sys.path.insert(0, os.path.dirname(__file__))
import fenicsx_support as support  # noqa: E402

if __name__ == "__main__":
    support.skip_unless_fenicsx()  # before the imports that need the Debian packages
import numpy as np  # noqa: E402
from cosim_fenicsx import wire  # noqa: E402
from cosim_fenicsx.errors import ProtocolError  # noqa: E402

SEGMENTS = 5


def window(index=0):
    s = np.arange(SEGMENTS, dtype=float)
    return dict(window_index=index, start_time=1e-5 * index, length=1e-5, tool_position_x=1e-3, tool_position_y=-2e-3,
                contact_matrix_aa=1 + s, contact_matrix_ab=0.5 + s, contact_matrix_bb=2 + s,
                weighted_temperature_a=900 + s, weighted_temperature_b=950 + s, friction_heat_a=3 * s, friction_heat_b=4 * s,
                heat_out_of_workpiece=0.25, friction_heat_to_tool=0.125)


class RoundTrip(unittest.TestCase):
    def test_every_message_type(self):
        hello = wire.decode(wire.encode_hello("x", "1.2", wire.ROLE_TOOL, 2**64 - 3, ["a", "bc"]))
        self.assertEqual((hello.kind_name, hello.fields["scene_hash"], hello.fields["capabilities"], hello.fields["units"]),
                         ("Hello", 2**64 - 3, ["a", "bc"], "SI"))
        interface = wire.decode(wire.encode_interface([7, 9, 11], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [[0, 1], [1, 2], [2, 0]],
                                                      [1, 0, 1], (1.5, 2.5), (-3.0, 0.0), 293.15)).fields
        self.assertEqual(list(interface["segment_nodes"]), [0, 1, 1, 2, 2, 0])
        self.assertEqual((interface["initial_position_y"], interface["velocity_x"], interface["initial_temperature"]),
                         (2.5, -3.0, 293.15))
        sent = window(4)
        received = wire.decode(wire.encode(wire.Payload.WorkpieceToTool, sent)).fields
        wire.check_window(received, SEGMENTS)
        for name, value in sent.items():
            np.testing.assert_array_equal(received[name], value, err_msg=name)
        result = wire.decode(wire.encode_result(3, [300.0, 301.5], 1.25, 8.0)).fields
        self.assertEqual((result["window_index"], list(result["boundary_temperature"])), (3, [300.0, 301.5]))
        control = wire.decode(wire.encode_control(wire.CONTROL_ABORT, 6, "why")).fields
        self.assertEqual((control["kind"], control["window_index"], control["reason"]), (3, 6, "why"))


class Refusals(unittest.TestCase):
    def test_fuzzer_findings_of_the_cpp_decoder(self):
        folder = support.ROOT / "tests" / "protocol" / "fuzz_regressions"
        expected = {"misaligned_double_vector.bin": "expected a vector of 8-byte aligned doubles",
                    "union_without_table.bin": "message.payload"}
        for name, words in expected.items():
            with self.subTest(name=name), self.assertRaises(ProtocolError) as caught:
                wire.decode((folder / name).read_bytes())
            self.assertIn(words, str(caught.exception))

    def test_corrupted_and_cut_windows_are_decoded_or_refused(self):
        good = wire.encode(wire.Payload.WorkpieceToTool, window())
        rng = random.Random(12345)
        outcomes = {"decoded": 0, "refused": 0}
        variants = [good[:n] for n in range(len(good))]
        for _ in range(3000):
            spoiled = bytearray(good)
            for _ in range(rng.randint(1, 4)):
                spoiled[rng.randrange(len(spoiled))] = rng.randrange(256)
            variants.append(bytes(spoiled))
        for data in variants:
            try:
                message = wire.decode(data)
                if message.kind == wire.Payload.WorkpieceToTool:
                    wire.check_window(message.fields, SEGMENTS)
                outcomes["decoded"] += 1
            except ProtocolError:
                outcomes["refused"] += 1
        print(outcomes)
        self.assertEqual(sum(outcomes.values()), len(variants))
        self.assertGreater(outcomes["refused"], len(good))  # every cut buffer and many corrupt ones

    def test_finiteness_names_the_element(self):
        fields = window()
        fields["contact_matrix_ab"] = fields["contact_matrix_ab"].copy()
        fields["contact_matrix_ab"][2] = np.inf
        with self.assertRaises(ProtocolError) as caught:
            wire.check_window(wire.decode(wire.encode(wire.Payload.WorkpieceToTool, fields)).fields, SEGMENTS)
        self.assertIn("window.contact_matrix_ab[2]: expected a finite number, received inf", str(caught.exception))
        fields = dict(window(), length=0.0)
        with self.assertRaises(ProtocolError) as caught:
            wire.check_window(wire.decode(wire.encode(wire.Payload.WorkpieceToTool, fields)).fields, SEGMENTS)
        self.assertIn("window.length: expected a finite number > 0, received 0", str(caught.exception))


if __name__ == "__main__":
    support.main_skipping_without_fenicsx()

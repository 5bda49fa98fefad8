#!/usr/bin/env python3
# The window's seven segment terms have one layout, in cosim/coupling/interface_terms.hpp: the
# schema's WorkpieceToTool fields, their units, and the Python wire module's field lists must
# name the same terms in the same order (a term added, removed or swapped in one place fails).
import re
import unittest
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def header_terms():
    text = (ROOT / "coupling/include/cosim/coupling/interface_terms.hpp").read_text()
    enum = re.search(r"enum SegmentTerm : std::size_t \{(.*?)\};", text, re.S).group(1)
    enumerators = re.findall(r"^\s*(term_\w+)", enum, re.M)
    names = re.findall(r'"(\w+)"', re.search(r"segment_term_names = \{(.*?)\};", text, re.S).group(1))
    units = re.findall(r'"([^"]+)"', re.search(r"segment_term_units = \{(.*?)\};", text, re.S).group(1))
    fields = re.findall(r"&WorkpieceToTool::(\w+)", re.search(r"segment_term_fields = \{(.*?)\};", text, re.S).group(1))
    return enumerators, names, units, fields


def schema_terms():
    text = (ROOT / "schemas/coupling.fbs").read_text()
    table = re.search(r"table WorkpieceToTool \{(.*?)\}", text, re.S).group(1)
    return re.findall(r"^\s*(\w+): \[double\];\s*// \[([^\]]+)\]", table, re.M)


def wire_module_terms():
    text = (ROOT / "fem_fenicsx/cosim_fenicsx/wire.py").read_text()
    listed = re.findall(r'"(\w+)"', re.search(r"WINDOW_SEGMENT_ARRAYS = \[(.*?)\]", text, re.S).group(1))
    window = re.search(r'Payload\.WorkpieceToTool: \("window", \[(.*?)\]\),', text, re.S).group(1)
    vectors = re.findall(r'\("(\w+)", \("vector", "d"\)\)', window)
    return listed, vectors


class InterfaceTerms(unittest.TestCase):
    def test_one_layout_everywhere(self):
        enumerators, names, units, fields = header_terms()
        print(f"interface_terms.hpp: {len(names)} terms: {', '.join(names)}")
        self.assertEqual(len(names), 7)
        self.assertEqual(enumerators, ["term_" + n for n in names])
        self.assertEqual(fields, names)
        schema = schema_terms()
        self.assertEqual([name for name, _ in schema], names, "schemas/coupling.fbs")
        self.assertEqual([unit for _, unit in schema], units, "units: schema against the header")
        listed, vectors = wire_module_terms()
        self.assertEqual(listed, names, "wire.py WINDOW_SEGMENT_ARRAYS")
        self.assertEqual(vectors, names, "wire.py's WorkpieceToTool vectors")


if __name__ == "__main__":
    unittest.main(verbosity=2)

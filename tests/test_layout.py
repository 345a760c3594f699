# SPDX-License-Identifier: GPL-2.0-only
"""The Python copies of the C++ layouts agree with the sources they mirror: tbbm.layout.SLOT
with the `tbbm::slot` enum of src_lammps/tbbm_beam.h, and the column lists with the doc
pages' tables."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from tbbm.layout import BOND_COLUMNS, BREAK_COLUMNS, NVALUES, SLOT, TRUSS_NVALUES, TRUSS_SLOT

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize("header_file,namespace,slots,nvalues", [
    ("tbbm_beam.h", "slot", SLOT, NVALUES), ("tbbm_truss.h", "truss_slot", TRUSS_SLOT, TRUSS_NVALUES)])
def test_slots_match_the_header(header_file, namespace, slots, nvalues):
    text = (ROOT / "src_lammps" / header_file).read_text()
    body = re.search(rf"namespace {namespace} \{{\s*enum : int \{{(.*?)\}};", text, re.S).group(1)
    header = {name: int(value) for name, value in re.findall(r"\b([A-Z][A-Z0-9_]*)\s*=\s*(\d+)", body)}
    assert header.pop("NVALUES") == nvalues
    assert header == slots


def _doc_rows(page: str) -> int:
    """The number of columns a compute's doc page lists in its column table (ranges such as
    `15-17` count as their length)."""
    text = (ROOT / "docs" / page).read_text()
    rows = re.findall(r"^\| (\d+)(?:[-\u2013](\d+))? \|", text, re.M)
    return sum((int(b) if b else int(a)) - int(a) + 1 for a, b in rows)


def test_columns_match_the_doc_pages():
    assert _doc_rows("compute_tbbm_bond_local.md") == len(BOND_COLUMNS) == 24
    assert _doc_rows("compute_tbbm_breaks.md") == len(BREAK_COLUMNS)


def test_energy_terms_match_the_header():
    from tbbm.layout import ENERGY_TERMS

    text = (ROOT / "src_lammps" / "fix_tbbm_energy.h").read_text()
    body = re.search(r"enum Term \{(.*?)\};", text, re.S).group(1)
    names = re.findall(r"\b([A-Z][A-Z0-9_]*)\b", body)
    assert names.pop() == "NTERM"
    assert names == list(ENERGY_TERMS.values())
    assert _doc_rows("compute_tbbm_energy.md") == len(ENERGY_TERMS) == 22

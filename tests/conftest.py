# SPDX-License-Identifier: GPL-2.0-only
"""Shared fixtures: in-process LAMMPS instances with the tbbm plugin loaded."""

from __future__ import annotations

import pytest

import tbbm


@pytest.fixture
def lmp():
    """A fresh, quiet LAMMPS instance; closed after the test."""
    L = tbbm.new_lammps()
    yield L
    L.close()

"""``--random-seed N``: run the random tests on fresh seeds (see ``seeds.py``)."""

from __future__ import annotations

import pytest
import seeds


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--random-seed", type=int, default=None, metavar="N",
                     help="derive the random tests' seeds from N instead of their fixed "
                          "ones (the same N repeats the same cases)")


def pytest_configure(config: pytest.Config) -> None:
    seeds.RUN = config.getoption("random_seed")


def pytest_report_header(config: pytest.Config) -> str:
    run = config.getoption("random_seed")
    return "random tests: fixed seeds" if run is None else f"random tests: --random-seed {run}"

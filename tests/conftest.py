"""Fixtures shared by the front-end tests."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from qgdm_service.service.embedded import EmbeddedService


@pytest.fixture
def served() -> Iterator[tuple[str, str]]:
    """(endpoint, namespace) of one real ``qgdm serve`` replica on loopback, stopped afterwards."""
    with EmbeddedService() as service:
        yield service.endpoint, service.namespace

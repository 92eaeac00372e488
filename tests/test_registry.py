"""Registration checks a strategy against its family's Protocol; shared parameters are
declared per strategy."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from lagbench.config import STRATEGY_FAMILIES
from lagbench.registry import Registry, protocol_members
from lagbench.strategies.laplacian import LAPLACIANS, Laplacian


@dataclass(frozen=True)
class KernelRowsEverywhere:
    """A Laplacian with every member of the Laplacian protocol."""

    rowwise = True
    periodic = True

    def check(self, approximation) -> None:
        return None

    def kernel_rows(self, cloud, lattice_count, forced):
        return np.ones(cloud.n, dtype=bool)

    def stencil(self, ops, l0):
        raise AssertionError("not called here")


@dataclass(frozen=True)
class ForgetsPeriodic:
    """The same Laplacian without its ``periodic`` class attribute."""

    rowwise = True

    def check(self, approximation) -> None:
        return None

    def kernel_rows(self, cloud, lattice_count, forced):
        return None

    def stencil(self, ops, l0):
        raise AssertionError("not called here")


def test_protocol_members_list_attributes_and_methods():
    assert set(protocol_members(Laplacian)) == {
        "name", "rowwise", "periodic", "check", "kernel_rows", "stencil",
    }


def test_a_strategy_lacking_a_protocol_member_is_refused_at_registration():
    with pytest.raises(TypeError) as refusal:
        LAPLACIANS.register("forgets_periodic_test_only")(ForgetsPeriodic)
    message = str(refusal.value)
    assert message == (
        "laplacian strategy 'forgets_periodic_test_only' (ForgetsPeriodic) lacks periodic of "
        "the Laplacian protocol"
    )
    assert "forgets_periodic_test_only" not in LAPLACIANS.names()


def test_a_strategy_with_every_member_is_accepted_then_unregistered():
    LAPLACIANS.register("kernel_everywhere_test_only")(KernelRowsEverywhere)
    try:
        assert LAPLACIANS.resolve("kernel_everywhere_test_only") == KernelRowsEverywhere()
    finally:
        LAPLACIANS.unregister("kernel_everywhere_test_only")
    assert "kernel_everywhere_test_only" not in LAPLACIANS.names()


def test_a_missing_method_is_named_too():
    @dataclass(frozen=True)
    class NoStencil:
        rowwise = True
        periodic = True

        def check(self, approximation) -> None:
            return None

    with pytest.raises(TypeError, match=r"lacks kernel_rows, stencil of the Laplacian"):
        Registry("laplacian", Laplacian).register("no_stencil")(NoStencil)


def test_shared_parameters_must_be_fields():
    @dataclass(frozen=True)
    class Rows(KernelRowsEverywhere):
        pass

    with pytest.raises(TypeError, match="shares alpha, which it has no field for"):
        Registry("laplacian", Laplacian).register("rows", shared=("alpha",))(Rows)


@pytest.mark.parametrize("family", sorted(STRATEGY_FAMILIES))
def test_every_registered_strategy_declares_its_shared_parameters_as_fields(family):
    registry = STRATEGY_FAMILIES[family]
    for name in registry.names():
        assert set(registry.shared_parameters(name)) <= set(registry.parameters(name))

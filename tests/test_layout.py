"""The package's layout: the strategy families under lagbench/strategies/, the machine that
runs them at the top level."""

from __future__ import annotations

from pathlib import Path

import lagbench
from lagbench.config import STRATEGY_FAMILIES

ROOT = Path(lagbench.__file__).parent


def test_the_top_level_holds_at_most_fifteen_modules():
    modules = sorted(path.name for path in ROOT.glob("*.py"))
    assert len(modules) <= 15, modules


def test_every_registry_and_its_strategies_live_under_strategies():
    for family, registry in STRATEGY_FAMILIES.items():
        assert registry.protocol.__module__.startswith("lagbench.strategies."), family
        for name in registry.names():
            home = registry.get_class(name).__module__
            # Strategies a test registers live in tests/; lagbench's own are all here.
            if home.startswith("lagbench."):
                assert home.startswith("lagbench.strategies."), (family, name, home)


def test_the_strategies_package_lists_every_family_module():
    import lagbench.strategies as strategies

    on_disk = {path.stem if path.suffix else path.name
               for path in (ROOT / "strategies").iterdir()
               if (path.suffix == ".py" and path.stem != "__init__")
               or (path / "__init__.py").exists()}
    assert set(strategies.__all__) == on_disk

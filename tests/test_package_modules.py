"""Every module of the package imports, and no package attribute hides a submodule of its name.

A package that binds a name equal to one of its submodules (a function ``families`` imported into
``crawler_gym.terrain`` over the subpackage ``crawler_gym.terrain.families``) makes
``import crawler_gym.terrain.families.step as step`` fail, since Python resolves the ``as`` form by
attribute lookups on the parents.
"""

from __future__ import annotations

import importlib
import pkgutil
import types

import crawler_gym

MODULE_NAMES = sorted(info.name for info in pkgutil.walk_packages(crawler_gym.__path__, "crawler_gym."))


def test_every_module_of_the_package_imports() -> None:
    assert len(MODULE_NAMES) > 50  # the walk found the package's modules
    for name in MODULE_NAMES:
        assert isinstance(importlib.import_module(name), types.ModuleType), name


def test_no_package_attribute_shadows_its_submodule() -> None:
    shadowed = []
    for name in MODULE_NAMES:
        parent, _, leaf = name.rpartition(".")
        module = importlib.import_module(name)  # first: a fresh process binds the attribute only on import
        bound = getattr(importlib.import_module(parent), leaf, None)
        if bound is not module:
            shadowed.append(f"{parent}.{leaf} is {bound!r}, not the module")
    assert not shadowed, shadowed


def test_a_deep_module_imports_with_an_alias() -> None:
    import crawler_gym.terrain.families.step as step

    assert step.__name__ == "crawler_gym.terrain.families.step"
    assert "step" in crawler_gym.terrain.family_names()

"""The test suite, one folder a room of the package.

Every folder is a package (an ``__init__.py`` each): test modules then import as ``tests.envs.test_api``,
so that basenames may repeat across folders (``tests/envs/test_api.py``, ``tests/sim/test_api.py``)
under pytest's default import mode, and helper modules import the same way from any folder
(``from tests.paths import REPO_ROOT``).
"""
